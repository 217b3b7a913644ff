//! The model: pure Rust, no FFI. Curves, activation, muscle, oscillator and scaling, and the
//! [`Model`] interface through which the simulation drives any formulation.

pub mod activation;
pub mod activation_shift;
pub mod active_titin;
pub mod bezier;
pub mod curves;
pub mod fibre_types;
pub mod history;
pub mod muscle;
pub mod muscle_mass;
pub mod oscillator;
pub mod param;
pub mod physio;
pub mod prescribed_length;
pub mod prescribed_mtu;
pub mod series_elastic;
pub mod system;

pub use param::{Domain, Param};

use nalgebra::DMatrixViewMut;

/// A name made at run time (a state of the n-th segment, say) as the `&'static str` a
/// [`Quantity`] holds. Each distinct name is stored once per process, so building the same
/// model many times (a sweep, an optimiser) does not grow memory.
pub fn interned(name: String) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(s) = set.get(name.as_str()) {
        return s;
    }
    let s: &'static str = Box::leak(name.into_boxed_str());
    set.insert(s);
    s
}

/// A named physical quantity, as it appears in outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantity {
    /// Short name, as used for a column or dataset (e.g. "F_m").
    pub name: &'static str,
    /// Units in UDUNITS form (e.g. "m s-1"; "1" for dimensionless).
    pub units: &'static str,
    /// What the quantity is, in words.
    pub long_name: &'static str,
}

/// The index of the quantity named `name` in `list`, evaluated at compile time where it is a
/// const: an index written as `index_of(&OBSERVABLES, "power_ce")` follows the list, and a
/// name that is not in it fails the build.
pub const fn index_of(list: &[Quantity], name: &str) -> usize {
    let mut i = 0;
    while i < list.len() {
        if str_eq(list[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no quantity of that name in the list");
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// One state component with its natural scale (the unit in which tolerances are expressed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateVar {
    /// Name, units and meaning of the component.
    pub quantity: Quantity,
    /// Natural scale, in the component's units (absolute tolerances are multiples of it).
    pub scale: f64,
}

/// The observables a work loop is measured on, as indices into [`Model::observables`]: the
/// normalised length (its range per cycle, its value at the turns, the loop's x axis), the
/// normalised velocity (its range per cycle) and the normalised force (the loop's y axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkLoopAxes {
    /// Index of the normalised length.
    pub length: usize,
    /// Index of the normalised velocity.
    pub velocity: usize,
    /// Index of the normalised force.
    pub force: usize,
}

/// A curve a formulation is built from, as written to outputs.
#[derive(Clone, Copy, Debug)]
pub struct CurveInfo<'a> {
    /// Name (the config key under `curves.`).
    pub name: &'static str,
    /// What x is (with its symbol).
    pub x_long_name: &'static str,
    /// What y is (with its symbol).
    pub y_long_name: &'static str,
    /// The curve.
    pub curve: &'a bezier::CompositeCurve,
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
///
/// # Example
///
/// The shipped root model (y = [a, x, xdot]) at its initial state, fully excited (u = 1):
///
/// ```
/// use workloop::config::LoadedConfig;
/// use workloop::model::Model;
///
/// let model = LoadedConfig::defaults().build_root().unwrap();
/// let y0 = model.initial_state();
/// // a = 0, x = l_tot - l0 = l0 = 0.02 m, xdot = 0.
/// assert_eq!(y0, [0.0, 0.02, 0.0]);
///
/// let mut ydot = [0.0; 3];
/// model.rhs(&y0, 1.0, &mut ydot);
/// // Eq 9 at a = 0: da/dt = u / tau_act, with tau_act = 0.025 s (Table 1, eps0 = 10 1/s).
/// assert_eq!(ydot[0], 1.0 / 0.025);
/// // dx/dt = xdot = 0.
/// assert_eq!(ydot[1], 0.0);
/// // m xddot = F_m - k (x - x0) - b xdot with F_m = F0 (a FA FV + FP(1)) = 0 and x0 = c3 l0 = 0:
/// // xddot = -omega_n^2 l0, omega_n = 2 pi c1 f_d (the default c1 and f_d).
/// let omega_n = 2.0 * std::f64::consts::PI * 1.237482432147517 * 1.059297317856954;
/// let xddot = -omega_n * omega_n * 0.02;
/// assert!((ydot[2] / xddot - 1.0).abs() < 1e-12, "{} vs {xddot}", ydot[2]);
/// ```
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
    /// The Jacobian's bandwidths (upper, lower), when every entry outside them is zero: the
    /// plain simulation then solves with a band matrix (cost linear in the state's length).
    /// None (dense) by default.
    fn bandwidths(&self) -> Option<(usize, usize)> {
        None
    }
    /// The banded Jacobian (pre-zeroed), for a model that declares
    /// [`Model::bandwidths`]. The default copies the band of [`Model::jacobian`].
    fn jacobian_band(&self, y: &[f64], u: f64, jac: &mut crate::solver::BandMut<'_>) {
        let n = y.len();
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        self.jacobian(y, u, &mut dense.as_view_mut());
        for j in 0..n {
            for i in 0..n {
                if jac.contains(i, j) {
                    jac[(i, j)] = dense[(i, j)];
                }
            }
        }
    }
    /// Power delivered by the muscle (W): the integrand of the work quadrature.
    fn power(&self, y: &[f64], u: f64) -> f64;
    /// Natural scale of the work (J), for the quadrature's absolute tolerance.
    fn work_scale(&self) -> f64;
    /// Muscle mass m_m (kg), for P* = f W / m_m.
    fn muscle_mass(&self) -> f64;
    /// Root functions: where the right-hand side is not smooth, and the turns.
    fn roots(&self) -> &[RootSpec];
    /// The root functions g at state y, in the order of [`Model::roots`].
    fn eval_roots(&self, y: &[f64], g: &mut [f64]);
    /// Derived quantities reported in time series.
    fn observables(&self) -> &[Quantity];
    /// The observables at (y, u), in the order of [`Model::observables`].
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]);
    /// Which observables the work loop is measured on.
    fn work_loop(&self) -> WorkLoopAxes;
    /// The observable that is the shortest contractile element's normalised length (the
    /// muscle's l/l0, a fibre's beside a tendon, a chain's shortest segment), which must stay
    /// positive: the muscle only pulls, and at zero length the model has left its domain (the
    /// simulation stops there with an error). By default the work loop's length; a
    /// formulation whose work-loop length is not that element's names its own, and one with
    /// no muscle length (a displacement about zero) says None.
    fn shortest_length(&self) -> Option<usize> {
        Some(self.work_loop().length)
    }

    /// The formulation's name, as written to outputs.
    fn name(&self) -> &'static str;
    /// The declared input parameters with their values.
    fn parameters(&self) -> Vec<(Param, f64)>;
    /// Quantities derived from the parameters (at the scaled size), with their values.
    fn derived(&self) -> Vec<(Quantity, f64)>;
    /// The curves the formulation is built from. None by default.
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        Vec::new()
    }

    /// State components that are the clock of a prescribed drive (the phase of a prescribed
    /// length), exactly periodic and started at their exact values: their phase is neutral
    /// (a Floquet multiplier 1), so Newton shooting and the gradient hold them at their
    /// values at cycle start instead of solving for them. Empty by default.
    fn clock_states(&self) -> &[usize] {
        &[]
    }
    /// The state components that are solved for, in order: all but [`Model::clock_states`].
    fn solved_states(&self) -> Vec<usize> {
        let clock = self.clock_states();
        (0..self.states().len())
            .filter(|i| !clock.contains(i))
            .collect()
    }
    /// The parameters the right-hand side can be differentiated by (analytically), a subset
    /// of [`Model::parameters`]. Empty by default.
    fn sensitivity_params(&self) -> &[Param] {
        &[]
    }
    /// d(rhs)/d(theta_k) at (y, u), theta_k the k-th of [`Model::sensitivity_params`].
    fn d_rhs_d_param(&self, _k: usize, _y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// d(power)/d(theta_k) at (y, u), the direct dependence of the work's integrand on the
    /// k-th of [`Model::sensitivity_params`]. Zero by default.
    fn d_power_d_param(&self, _k: usize, _y: &[f64], _u: f64) -> f64 {
        0.0
    }
    /// d(power)/du at (y, u), the direct dependence of the work's integrand on the
    /// excitation. Zero by default.
    fn d_power_d_u(&self, _y: &[f64], _u: f64) -> f64 {
        0.0
    }
    /// d(m_m)/d(theta_k), theta_k the k-th of [`Model::sensitivity_params`]: P* = f W / m_m
    /// depends on a parameter through the muscle mass too. Zero by default.
    fn d_muscle_mass_d_param(&self, _k: usize) -> f64 {
        0.0
    }
    /// Whether the right-hand side or the power depends on the excitation frequency f
    /// itself, at a fixed state (a drive whose clock runs at f): then
    /// [`Model::d_rhs_d_frequency`] and [`Model::d_power_d_frequency`] give that dependence
    /// and dP*/df includes it. False by default (the root model sees f only through the
    /// excitation's edges). A model with [`Model::clock_states`] that does not declare it
    /// gets dP*/df = NaN: its clock runs at f, a dependence the period map cannot guess.
    fn depends_on_frequency(&self) -> bool {
        false
    }
    /// d(rhs)/df at (y, u), the explicit dependence on the excitation frequency (see
    /// [`Model::depends_on_frequency`]). Zero by default.
    fn d_rhs_d_frequency(&self, _y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// d(power)/df at (y, u), the explicit dependence of the work's integrand on the
    /// excitation frequency. Zero by default.
    fn d_power_d_frequency(&self, _y: &[f64], _u: f64) -> f64 {
        0.0
    }
    /// Root functions (indices into [`Model::roots`]) at which the right-hand side or the
    /// power itself jumps, not only a derivative (a prescribed sawtooth's corners, where the
    /// velocity reverses at once). At such a root the period map adds the sensitivities'
    /// jump (z'- - z'+) dt*/dtheta, dt*/dtheta = -(dg/dy s)/(dg/dy z'), as it does at the
    /// falling edge: nonzero only for a parameter that moves the root in time. Empty by
    /// default (a root then marks a kink only, across which the sensitivities are
    /// continuous).
    fn jump_roots(&self) -> &[usize] {
        &[]
    }
    /// d(rhs)/du at (y, u), for derivatives by the excitation's amplitude. Zero by default.
    fn d_rhs_d_u(&self, _y: &[f64], _u: f64, out: &mut [f64]) {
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
