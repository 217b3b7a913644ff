//! The square-wave excitation: u = u_max while (t mod T) < D T, else 0, T = 1/f.

use crate::model::param::{Domain, Param};

/// f: excitation frequency (Hz); the period is T = 1/f.
pub const FREQUENCY: Param = Param {
    name: "frequency",
    symbol: "f",
    key: "excitation.frequency",
    units: "Hz",
    long_name: "excitation frequency f",
    domain: Domain::Positive,
};
/// D: duty cycle, the on-fraction of each cycle (dimensionless, in (0, 1)).
pub const DUTY: Param = Param {
    name: "duty",
    symbol: "D",
    key: "excitation.duty",
    units: "1",
    long_name: "duty cycle D: on-fraction of each excitation cycle",
    domain: Domain::UnitOpen,
};
/// u_max: excitation amplitude (dimensionless, in [0, 1]).
pub const U_MAX: Param = Param {
    name: "u_max",
    symbol: "u_max",
    key: "excitation.u_max",
    units: "1",
    long_name: "excitation amplitude u_max",
    domain: Domain::UnitClosed,
};

/// The excitation's parameters, in config order.
pub const EXCITATION_PARAMS: [Param; 3] = [FREQUENCY, DUTY, U_MAX];

/// The square wave u(t) (the module's formula).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SquareWave {
    /// f (Hz).
    pub frequency: f64,
    /// D in (0, 1).
    pub duty: f64,
    /// u_max in [0, 1].
    pub u_max: f64,
}

impl SquareWave {
    /// The value of one of [`EXCITATION_PARAMS`] (None for any other parameter).
    pub fn param(&self, p: &Param) -> Option<f64> {
        if *p == FREQUENCY {
            Some(self.frequency)
        } else if *p == DUTY {
            Some(self.duty)
        } else if *p == U_MAX {
            Some(self.u_max)
        } else {
            None
        }
    }

    /// T = 1/f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// The time at phase `phase` (in cycles) of cycle n. Every edge and output time is computed
    /// by this one formula, so that equal phases give bit-identical times.
    #[inline]
    pub fn time(&self, n: u32, phase: f64) -> f64 {
        (n as f64 + phase) * self.period()
    }

    /// Start of the on-phase of cycle n, its end (the falling edge), and the end of the cycle.
    pub fn edges(&self, n: u32) -> (f64, f64, f64) {
        (
            self.time(n, 0.0),
            self.time(n, self.duty),
            self.time(n + 1, 0.0),
        )
    }

    /// u at phase `phase` in [0, 1) of a cycle.
    pub fn at_phase(&self, phase: f64) -> f64 {
        if phase < self.duty {
            self.u_max
        } else {
            0.0
        }
    }
}
