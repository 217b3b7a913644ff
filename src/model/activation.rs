//! First-order activation dynamics (paper Eq 9).
//!
//! ```text
//! da/dt = (u - a (beta + u (1 - beta))) / tau_act
//! ```
//!
//! - `tau_act`: activation time constant (s);
//! - `beta`: ratio of tau_act to the deactivation time constant (dimensionless, in (0, 1]);
//! - `u`: excitation in [0, 1]; `a`: activation in [0, 1].

/// The activation dynamics of Eq 9.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Activation {
    /// tau_act: activation time constant (s).
    pub tau_act: f64,
    /// beta: tau_act over the deactivation time constant (dimensionless, in (0, 1]).
    pub beta: f64,
}

impl Activation {
    /// da/dt.
    #[inline]
    pub fn rate(&self, a: f64, u: f64) -> f64 {
        (u - a * (self.beta + u * (1.0 - self.beta))) / self.tau_act
    }

    /// d(da/dt)/da.
    #[inline]
    pub fn d_rate_da(&self, u: f64) -> f64 {
        -(self.beta + u * (1.0 - self.beta)) / self.tau_act
    }

    /// Exact a(t) for constant u from a(0) = a0: a decays to u/(beta + u(1 - beta)) at the rate
    /// (beta + u(1 - beta))/tau_act. The independent truth the solver is tested against.
    pub fn exact(&self, a0: f64, u: f64, t: f64) -> f64 {
        let k = self.beta + u * (1.0 - self.beta);
        let a_inf = u / k;
        a_inf + (a0 - a_inf) * (-k * t / self.tau_act).exp()
    }
}
