//! The root model with an activation-dependent optimal length (formulation
//! "activation_shift"): at submaximal activation the active force-length curve peaks at a
//! longer length, l_opt(a) = l0 (1 + gamma (1 - a)) (Lloyd & Besier 2003, J Biomech 36:765,
//! Eq 4, with gamma = 0.15 from the shift Huijing 1996 observed), so
//!
//! ```text
//! F_m = F0 (a FA(l_m / l_opt(a)) FV(vh) + FP(lh))
//! ```
//!
//! and everything else is the root model (state [a, x, xdot]). The passive curve does not
//! shift (Lloyd & Besier shift only the active fibres' optimum). gamma = 0 is the root model
//! exactly: the same operations on the same numbers.

use super::param::{Domain, Param};
use super::system::{obs, MuscleOscillator, OBSERVABLES as ROOT_OBSERVABLES};
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "activation_shift";

/// gamma: the relative lengthening of the optimal length at zero activation.
pub const GAMMA: Param = Param {
    name: "gamma",
    symbol: "gamma",
    key: "model.activation_shift.gamma",
    units: "1",
    long_name: "relative shift gamma of the optimal length at zero activation, l_opt = l0 (1 + gamma (1 - a))",
    domain: Domain::NonNegative,
};

/// The parameters of `[model.activation_shift]`.
pub const PARAMS: [Param; 1] = [GAMMA];

/// Lloyd & Besier's (2003) value of gamma.
pub const DEFAULT_GAMMA: f64 = 0.15;

/// The largest gamma accepted: l_opt at a = 0 at most twice l0 (Lloyd & Besier's 0.15 is
/// well inside).
pub const MAX_GAMMA: f64 = 1.0;

/// The observables: the root model's, then the shifted optimal length and the length the
/// active curve sees.
pub const OBSERVABLES: [Quantity; 13] = {
    let r = ROOT_OBSERVABLES;
    [
        r[0],
        r[1],
        r[2],
        r[3],
        Quantity {
            name: "FA",
            units: "1",
            long_name: "active force-length factor at l_m / l_opt(a)",
        },
        r[5],
        r[6],
        r[7],
        r[8],
        r[9],
        r[10],
        Quantity {
            name: "l_opt",
            units: "m",
            long_name: "activation-dependent optimal length l0 (1 + gamma (1 - a))",
        },
        Quantity {
            name: "lh_active",
            units: "1",
            long_name: "muscle length over the shifted optimal length l_m / l_opt(a)",
        },
    ]
};

/// Indices of `l_opt` and `lh_active` in [`OBSERVABLES`].
const L_OPT: usize = super::index_of(&OBSERVABLES, "l_opt");
const LH_ACTIVE: usize = super::index_of(&OBSERVABLES, "lh_active");

/// The root model with the shift.
pub struct ActivationShift {
    root: MuscleOscillator,
    gamma: f64,
    roots: Vec<RootSpec>,
    /// Root functions: lh_active - c for these c, then lh - c, then vh - c.
    fa_breaks: Vec<f64>,
    fp_breaks: Vec<f64>,
    vh_breaks: Vec<f64>,
}

/// Force and its derivatives at one state.
struct Parts {
    lh_a: f64,
    /// l_opt(a) / l0.
    s: f64,
    fa: f64,
    dfa: f64,
    fv: f64,
    dfv: f64,
    fp: f64,
    dfp: f64,
    force: f64,
}

impl ActivationShift {
    /// The root model with gamma; None unless 0 <= gamma <= [`MAX_GAMMA`].
    pub fn new(root: MuscleOscillator, gamma: f64) -> Option<Self> {
        if !(0.0..=MAX_GAMMA).contains(&gamma) {
            return None;
        }
        let c = &root.muscle.curves;
        let fa_breaks = c.active_force_length().breakpoints();
        // With gamma = 0 both curves see lh: one root function per distinct length, as in
        // the root model.
        let fp_breaks: Vec<f64> = c
            .passive_force_length()
            .breakpoints()
            .into_iter()
            .filter(|b| gamma != 0.0 || !fa_breaks.contains(b))
            .collect();
        let mut vh_breaks = c.force_velocity().breakpoints();
        let mut roots: Vec<RootSpec> = fa_breaks
            .iter()
            .map(|b| RootSpec {
                name: format!("l_m/l_opt(a) = {b} (active_force_length)"),
                turn: false,
            })
            .chain(fp_breaks.iter().map(|b| RootSpec {
                name: format!("lh = {b} (passive_force_length)"),
                turn: false,
            }))
            .chain(vh_breaks.iter().map(|b| RootSpec {
                name: format!("vh = {b} (force_velocity)"),
                turn: *b == 0.0,
            }))
            .collect();
        if !vh_breaks.contains(&0.0) {
            vh_breaks.push(0.0);
            roots.push(RootSpec {
                name: "vh = 0 (turn)".into(),
                turn: true,
            });
        }
        Some(ActivationShift {
            root,
            gamma,
            roots,
            fa_breaks,
            fp_breaks,
            vh_breaks,
        })
    }

    #[inline]
    fn parts(&self, y: &[f64]) -> Parts {
        let m = &self.root.muscle;
        let g = &m.geometry;
        let a = y[0];
        let l_m = g.l_tot - y[1];
        let s = 1.0 + self.gamma * (1.0 - a);
        let lh_a = l_m / (g.l0 * s);
        let lh = l_m / g.l0;
        let vh = -y[2] / g.v_scale;
        let (fa, dfa) = m.curves.active_force_length().eval(lh_a);
        let (fv, dfv) = m.curves.force_velocity().eval(vh);
        let (fp, dfp) = m.curves.passive_force_length().eval(lh);
        Parts {
            lh_a,
            s,
            fa,
            dfa,
            fv,
            dfv,
            fp,
            dfp,
            force: g.f0 * (a * fa * fv + fp),
        }
    }

    /// dF/d(a, x, xdot).
    fn d_force(&self, y: &[f64], p: &Parts) -> [f64; 3] {
        let g = &self.root.muscle.geometry;
        let a = y[0];
        // d(lh_a)/da = lh_a gamma / s; d(lh_a)/dx = -1 / (l0 s); dlh/dx = -1/l0.
        let dlha_da = p.lh_a * self.gamma / p.s;
        [
            // In the root model's order of operations (gamma = 0 gives its bits).
            g.f0 * p.fa * p.fv + g.f0 * a * p.dfa * p.fv * dlha_da,
            -g.f0 * (a * p.dfa * p.fv / p.s + p.dfp) / g.l0,
            -g.f0 * a * p.fa * p.dfv / g.v_scale,
        ]
    }
}

impl Model for ActivationShift {
    fn states(&self) -> &[StateVar] {
        self.root.states()
    }
    fn initial_state(&self) -> Vec<f64> {
        self.root.initial_state()
    }
    fn initial_state_description(&self) -> String {
        self.root.initial_state_description()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let p = self.parts(y);
        let o = &self.root.oscillator;
        ydot[0] = self.root.muscle.activation.rate(y[0], u);
        ydot[1] = y[2];
        ydot[2] = (p.force - o.k * (y[1] - o.x0) - o.b * y[2]) / o.m;
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let p = self.parts(y);
        let d = self.d_force(y, &p);
        let o = &self.root.oscillator;
        jac[(0, 0)] = self.root.muscle.activation.d_rate_da(u);
        jac[(1, 2)] = 1.0;
        jac[(2, 0)] = d[0] / o.m;
        jac[(2, 1)] = (d[1] - o.k) / o.m;
        jac[(2, 2)] = (d[2] - o.b) / o.m;
    }
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        self.parts(y).force * y[2]
    }
    fn work_scale(&self) -> f64 {
        self.root.work_scale()
    }
    fn muscle_mass(&self) -> f64 {
        self.root.muscle_mass()
    }
    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }
    fn eval_roots(&self, y: &[f64], gout: &mut [f64]) {
        let g = &self.root.muscle.geometry;
        let l_m = g.l_tot - y[1];
        let lh = l_m / g.l0;
        let lh_a = l_m / (g.l0 * (1.0 + self.gamma * (1.0 - y[0])));
        let vh = -y[2] / g.v_scale;
        let values = self
            .fa_breaks
            .iter()
            .map(|c| lh_a - c)
            .chain(self.fp_breaks.iter().map(|c| lh - c))
            .chain(self.vh_breaks.iter().map(|c| vh - c));
        for (o, v) in gout.iter_mut().zip(values) {
            *o = v;
        }
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        self.root.observe(y, u, out);
        let p = self.parts(y);
        let g = &self.root.muscle.geometry;
        // The root's observables with this model's force.
        out[obs::F_M] = p.force;
        out[obs::FA] = p.fa;
        out[obs::FP] = p.fp;
        out[obs::POWER] = p.force * y[2];
        out[obs::F_NORM] = p.force / g.f0;
        out[L_OPT] = g.l0 * p.s;
        out[LH_ACTIVE] = p.lh_a;
    }
    fn work_loop(&self) -> WorkLoopAxes {
        self.root.work_loop()
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut p = self.root.parameters();
        p.push((GAMMA, self.gamma));
        p
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        self.root.derived()
    }
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.root.curves()
    }
    fn sensitivity_params(&self) -> &[Param] {
        self.root.sensitivity_params()
    }
    fn d_rhs_d_u(&self, y: &[f64], u: f64, out: &mut [f64]) {
        self.root.d_rhs_d_u(y, u, out)
    }
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let force = self.parts(y).force;
        out[2] = self.root.d_accel_d_coefficient(k, y[1], y[2], force, 0.0);
    }
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let p = self.parts(y);
        let d = self.d_force(y, &p);
        out[0] = d[0] * y[2];
        out[1] = d[1] * y[2];
        out[2] = d[2] * y[2] + p.force;
    }
}
