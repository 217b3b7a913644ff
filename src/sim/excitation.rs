//! The excitation u(t): a square wave, u = u_max while (t mod T) < D T, else 0, T = 1/f; or,
//! with a pulse train, rectangular pulses inside each on-window [0, D T).
//!
//! The pulse train: pulses start at s_k = k / f_p (k = 0, 1, ...) after the cycle's start,
//! for every s_k < D T, and last w each; a pulse that would outlast the window ends at D T
//! (the window cuts it). With w = 1/f_p the pulses touch and the train is the square wave.
//!
//! Every caller (cycling, the period map, the Runge-Kutta reference) reads the excitation
//! through one schedule, [`SquareWave::pieces`]: the smooth pieces of a cycle, each with u
//! and the derivatives of its end time with respect to the parameters that move it.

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
/// f_p: pulse frequency of the pulse train inside the on-window (Hz).
pub const PULSE_FREQUENCY: Param = Param {
    name: "pulse_frequency",
    symbol: "f_p",
    key: "excitation.pulse_frequency",
    units: "Hz",
    long_name: "pulse frequency f_p: pulses start every 1/f_p from the on-edge",
    domain: Domain::Positive,
};
/// w: width of each pulse of the train (s).
pub const PULSE_WIDTH: Param = Param {
    name: "pulse_width",
    symbol: "w",
    key: "excitation.pulse_width",
    units: "s",
    long_name: "pulse width w: duration of each pulse (the last one ends at D T at the latest)",
    domain: Domain::Positive,
};

/// The square wave's parameters, in config order (every excitation has them).
pub const EXCITATION_PARAMS: [Param; 3] = [FREQUENCY, DUTY, U_MAX];

/// The pulse train's parameters, in config order (given both or neither).
pub const PULSE_PARAMS: [Param; 2] = [PULSE_FREQUENCY, PULSE_WIDTH];

/// A pulse train inside each on-window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseTrain {
    /// f_p (Hz).
    pub frequency: f64,
    /// w (s), in (0, 1/f_p].
    pub width: f64,
}

impl PulseTrain {
    /// Whether the pulses touch (w = 1/f_p): no gaps, the square wave.
    pub fn fused(&self) -> bool {
        self.width >= 1.0 / self.frequency
    }
}

/// How far the end of a piece moves with each parameter that moves it: dt/dD, dt/df,
/// dt/df_p, dt/dw (s per unit of each).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeRates {
    /// dt/dD (s).
    pub duty: f64,
    /// dt/df (s Hz^-1).
    pub frequency: f64,
    /// dt/df_p (s Hz^-1).
    pub pulse_frequency: f64,
    /// dt/dw (1).
    pub pulse_width: f64,
}

/// One smooth piece of a cycle: from the previous piece's end (the cycle's start for the
/// first) to `t_end`, at constant u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// The end of the piece (s): an edge of u, or the end of the cycle.
    pub t_end: f64,
    /// Inside a pulse (or the square wave's on-phase): u = u_max; else u = 0.
    pub on: bool,
    /// u in the piece.
    pub u: f64,
    /// d(t_end)/d(D, f, f_p, w).
    pub rates: EdgeRates,
}

/// The excitation u(t) (the module's formula).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SquareWave {
    /// f (Hz).
    pub frequency: f64,
    /// D in (0, 1).
    pub duty: f64,
    /// u_max in [0, 1].
    pub u_max: f64,
    /// The pulse train inside the on-window; None: u = u_max throughout it.
    pub pulses: Option<PulseTrain>,
}

impl SquareWave {
    /// The value of one of [`EXCITATION_PARAMS`] or, with a pulse train, [`PULSE_PARAMS`]
    /// (None for any other parameter).
    pub fn param(&self, p: &Param) -> Option<f64> {
        if *p == FREQUENCY {
            Some(self.frequency)
        } else if *p == DUTY {
            Some(self.duty)
        } else if *p == U_MAX {
            Some(self.u_max)
        } else if *p == PULSE_FREQUENCY {
            self.pulses.map(|t| t.frequency)
        } else if *p == PULSE_WIDTH {
            self.pulses.map(|t| t.width)
        } else {
            None
        }
    }

    /// The parameters this excitation has: [`EXCITATION_PARAMS`], then [`PULSE_PARAMS`] with a
    /// pulse train.
    pub fn params(&self) -> Vec<Param> {
        let mut v = EXCITATION_PARAMS.to_vec();
        if self.pulses.is_some() {
            v.extend(PULSE_PARAMS);
        }
        v
    }

    /// T = 1/f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// The time at phase `phase` (in cycles) of cycle n. Every square-wave edge and output
    /// time is computed by this one formula, so that equal phases give bit-identical times.
    #[inline]
    pub fn time(&self, n: u32, phase: f64) -> f64 {
        (n as f64 + phase) * self.period()
    }

    /// Start of the on-window of cycle n, its end (the falling edge), and the end of the
    /// cycle.
    pub fn edges(&self, n: u32) -> (f64, f64, f64) {
        (
            self.time(n, 0.0),
            self.time(n, self.duty),
            self.time(n + 1, 0.0),
        )
    }

    /// Pulses per on-window: the k >= 0 with k/f_p < D T (1 for the square wave).
    pub fn pulses_per_cycle(&self) -> u64 {
        match self.pulses {
            None => 1,
            Some(p) if p.fused() => 1,
            Some(p) => {
                let window = self.duty * self.period();
                let estimate = window * p.frequency;
                if !(estimate < 1e15) {
                    // Far beyond any allowed count (config validation rejects it): saturate.
                    return u64::MAX;
                }
                // k/f_p < D T for k < D T f_p; counted by the same test the schedule uses.
                let mut k = estimate.floor().max(0.0) as u64;
                while k > 0 && (k as f64) / p.frequency >= window {
                    k -= 1;
                }
                while (k as f64) / p.frequency < window {
                    k += 1;
                }
                k
            }
        }
    }

    /// The schedule of cycle n: its smooth pieces in order, the last ending at (n+1) T. The
    /// one place that says where u jumps.
    pub fn pieces(&self, n: u32) -> Vec<Piece> {
        let (t_on, t_off, t_next) = self.edges(n);
        let big_t = self.period();
        let f2 = self.frequency * self.frequency;
        let cycle_end = Piece {
            t_end: t_next,
            on: false,
            u: 0.0,
            rates: EdgeRates {
                frequency: -(n as f64 + 1.0) / f2,
                ..EdgeRates::default()
            },
        };
        // The window's end, (n + D) T: moves with D and f.
        let window_end = |on: bool| Piece {
            t_end: t_off,
            on,
            u: if on { self.u_max } else { 0.0 },
            rates: EdgeRates {
                duty: big_t,
                frequency: -(n as f64 + self.duty) / f2,
                ..EdgeRates::default()
            },
        };
        let train = match self.pulses {
            Some(p) if !p.fused() => p,
            _ => return vec![window_end(true), cycle_end],
        };
        let window = self.duty * big_t;
        let k_max = self.pulses_per_cycle();
        let fp2 = train.frequency * train.frequency;
        let mut out = Vec::with_capacity(2 * k_max as usize + 1);
        for k in 0..k_max {
            let s_k = k as f64 / train.frequency;
            if k > 0 {
                // The gap before pulse k ends at its start, t_on + k/f_p.
                out.push(Piece {
                    t_end: t_on + s_k,
                    on: false,
                    u: 0.0,
                    rates: EdgeRates {
                        frequency: -(n as f64) / f2,
                        pulse_frequency: -(k as f64) / fp2,
                        ..EdgeRates::default()
                    },
                });
            }
            if s_k + train.width < window {
                out.push(Piece {
                    t_end: t_on + (s_k + train.width),
                    on: true,
                    u: self.u_max,
                    rates: EdgeRates {
                        frequency: -(n as f64) / f2,
                        pulse_frequency: -(k as f64) / fp2,
                        pulse_width: 1.0,
                        ..EdgeRates::default()
                    },
                });
            } else {
                // The window cuts the pulse: it ends at D T (only the last pulse can, since
                // w < 1/f_p). After an uncut last pulse, u = 0 until the cycle's end: no edge
                // at D T.
                out.push(window_end(true));
            }
        }
        out.push(cycle_end);
        out
    }

    /// u at phase `phase` in [0, 1) of a cycle (from the schedule of cycle 0).
    pub fn at_phase(&self, phase: f64) -> f64 {
        let t = self.time(0, phase);
        self.pieces(0)
            .iter()
            .find(|p| t < p.t_end)
            .map_or(0.0, |p| p.u)
    }
}
