//! The square-wave excitation: u = u_max while (t mod T) < D T, else 0, T = 1/f.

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
