//! The critically damped harmonic oscillator in series with the muscle (paper Eqs 17-23).
//!
//! - `c1`: ratio of the natural to the driving angular frequency, omega_n = 2 pi c1 f_d;
//! - `c2`: oscillator mass per unit root-model isometric force, m = c2 F0 (kg/N);
//! - `c3`: resting length of the oscillator as a fraction of l_tot - l0, x0 = c3 (l_tot - l0);
//! - `f_d`: the frequency the oscillator is tuned to (Hz).

use super::param::{Domain, Param};

/// c1: ratio of the natural to the driving angular frequency (dimensionless).
pub const C1: Param = Param {
    name: "c1",
    symbol: "c1",
    key: "oscillator.c1",
    units: "1",
    long_name: "ratio of the oscillator's natural frequency to f_d",
    domain: Domain::Positive,
};
/// c2: oscillator mass per unit root-model isometric force (kg N-1).
pub const C2: Param = Param {
    name: "c2",
    symbol: "c2",
    key: "oscillator.c2",
    units: "kg N-1",
    long_name: "oscillator mass per unit root-model isometric force",
    domain: Domain::Positive,
};
/// c3: the oscillator's resting length as a fraction of l_tot - l0 (dimensionless, in [0, 2):
/// at 2 the rest position leaves the muscle no length).
pub const C3: Param = Param {
    name: "c3",
    symbol: "c3",
    key: "oscillator.c3",
    units: "1",
    long_name: "oscillator resting length as a fraction of l_tot - l0",
    domain: Domain::NonNegative,
};
/// f_d: the frequency the oscillator is tuned to (Hz).
pub const F_D: Param = Param {
    name: "f_d",
    symbol: "f_d",
    key: "oscillator.f_d",
    units: "Hz",
    long_name: "frequency the oscillator is tuned to, f_d",
    domain: Domain::Positive,
};

/// The oscillator's parameters, in config order.
pub const OSCILLATOR_PARAMS: [Param; 4] = [C1, C2, C3, F_D];

/// The oscillator's physical properties, m x'' + b x' + k (x - x0) = F_m (at the scaled
/// size).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Oscillator {
    /// Mass m (kg).
    pub m: f64,
    /// Stiffness k (N/m).
    pub k: f64,
    /// Damping b (N s/m), critical: b = sqrt(4 m k).
    pub b: f64,
    /// Resting length x0 (m).
    pub x0: f64,
}

impl Oscillator {
    /// Eqs 17-23, with the mass taken from `f0_root`, the root model's isometric force, and
    /// scaled by `lambda` (Table 2: m, k, b scale with lambda, x0 with lambda).
    pub fn from_coefficients(
        c1: f64,
        c2: f64,
        c3: f64,
        f_d: f64,
        f0_root: f64,
        l0_root: f64,
        lambda: f64,
    ) -> Self {
        let m_root = c2 * f0_root;
        let omega_n = 2.0 * std::f64::consts::PI * c1 * f_d;
        let k_root = m_root * omega_n * omega_n;
        let b_root = 2.0 * m_root * omega_n; // = 4 pi m c1 f_d
                                             // l_tot = 2 l0, so l_tot - l0 = l0.
        let x0_root = c3 * l0_root;
        Oscillator {
            m: lambda * m_root,
            k: lambda * k_root,
            b: lambda * b_root,
            x0: lambda * x0_root,
        }
    }

    /// Natural angular frequency sqrt(k/m) (rad/s).
    pub fn omega_n(&self) -> f64 {
        (self.k / self.m).sqrt()
    }

    /// Exact free response x(t) of m x'' + b x' + k (x - x0) = 0 (critical damping) from x(0), x'(0).
    pub fn free_response(&self, x_init: f64, v_init: f64, t: f64) -> (f64, f64) {
        let w = self.omega_n();
        let a = x_init - self.x0;
        let b = v_init + w * a;
        let e = (-w * t).exp();
        (self.x0 + (a + b * t) * e, (b - w * (a + b * t)) * e)
    }
}
