//! The model: pure Rust, no FFI. Curves, activation, muscle, oscillator and scaling, and the
//! [`Model`] interface through which the simulation drives any formulation.

pub mod activation;
pub mod bezier;
pub mod curves;
pub mod muscle;
pub mod oscillator;
pub mod physio;
pub mod system;

use nalgebra::DMatrixViewMut;

/// A named physical quantity, as it appears in outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantity {
    pub name: &'static str,
    pub units: &'static str,
    pub long_name: &'static str,
}

/// One state component with its natural scale (the unit in which tolerances are expressed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateVar {
    pub quantity: Quantity,
    pub scale: f64,
}

/// A root function the simulation watches.
#[derive(Clone, Debug, PartialEq)]
pub struct RootSpec {
    /// Human-readable, e.g. "vh = -1 (force_velocity)".
    pub name: String,
    /// A turn between shortening and lengthening: g is the muscle velocity, so a rising
    /// crossing starts lengthening and a falling one starts shortening.
    pub turn: bool,
}

/// A muscle formulation driven by an excitation u(t). The simulation needs nothing else, so a
/// formulation with more states (series elasticity, mass segments, history dependence) plugs
/// in without touching the CVODE layer or the driver.
pub trait Model: Send + Sync {
    /// State components, with names, units and natural scales.
    fn states(&self) -> &[StateVar];
    /// State at t = 0 (start of an on-phase).
    fn initial_state(&self) -> Vec<f64>;
    /// A sentence saying what the initial state is, for the outputs.
    fn initial_state_description(&self) -> String;
    /// dy/dt at state y under excitation u.
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]);
    /// Dense Jacobian d(rhs)/dy (column-major, pre-zeroed).
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>);
    /// Power delivered by the muscle (W): the integrand of the work quadrature.
    fn power(&self, y: &[f64], u: f64) -> f64;
    /// Natural scale of the work (J), for the quadrature's absolute tolerance.
    fn work_scale(&self) -> f64;
    /// Muscle mass m_m (kg), for P* = f W / m_m.
    fn muscle_mass(&self) -> f64;
    /// Root functions: where the right-hand side is not smooth, and the turns.
    fn roots(&self) -> &[RootSpec];
    fn eval_roots(&self, y: &[f64], g: &mut [f64]);
    /// Derived quantities reported in time series.
    fn observables(&self) -> &[Quantity];
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]);

    /// Parameters the right-hand side can be differentiated by (analytically), named as in
    /// the config (e.g. "c1"); "u" is the excitation itself. Empty by default.
    fn param_names(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// d(rhs)/d(theta_k) at (y, u), theta_k the k-th of [`Model::param_names`].
    fn d_rhs_d_param(&self, _k: usize, _y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// d(power)/dy at (y, u). The default is a central difference (step 1e-7 of each state's
    /// scale); formulations override it analytically.
    fn d_power_dy(&self, y: &[f64], u: f64, out: &mut [f64]) {
        let mut yp = y.to_vec();
        for (i, sv) in self.states().iter().enumerate() {
            let h = 1e-7 * sv.scale;
            yp[i] = y[i] + h;
            let p = self.power(&yp, u);
            yp[i] = y[i] - h;
            let m = self.power(&yp, u);
            yp[i] = y[i];
            out[i] = (p - m) / (2.0 * h);
        }
    }
}
