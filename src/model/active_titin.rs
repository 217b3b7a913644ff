//! The root model with an active titin element (formulation "active_titin"): the titin-actin
//! mechanism of the VEXAT model (Millard, Franklin & Herzog 2024, eLife 12:RP88344, Eqs 17-21
//! and Table 1H-I), which gives residual force enhancement after active stretch, on the root
//! model's Hill-type contractile element.
//!
//! The root model's passive force F0 FP(lh) is split into an extracellular matrix (ECM) part
//! (1 - phi) FP(lh) and titin, phi FP, the titin as two springs in series: a proximal segment
//! (Z-line to the point of the PEVK region that binds to actin) and a distal one (the rest of
//! the PEVK region and the free IgD region, to the thick filament). Each segment is the titin
//! curve phi FP stretched in length by its share of titin's compliance, q and 1 - q, so that
//! with the bond free the two are in equilibrium exactly at the root model's passive force.
//! The bond is an activation-dependent damper between the binding point and actin. With z the
//! proximal segment's length expressed as the muscle length at which it is in passive
//! equilibrium (z = lh with the bond free and at rest):
//!
//! ```text
//! y   = [a, x, xdot, z]                    (z only if phi > 0)
//! f1  = phi FP(z)                          proximal segment
//! f2  = phi FP((lh - q z) / (1 - q))       distal segment
//! uA  = 1 - exp(-(a / A0)^2)               the bond saturates with activation (Eq 19)
//! uS  = 1/2 + 1/2 tanh((lh - lh_s) / (2 R)) no bond below titin's slack length (Eq 17)
//! dz/dt = 2 (f2 - f1) / (q (uA uS beta_A + beta_P))    (Eq 21)
//! F_m = F0 (a FA(lh) FV(vh) + (1 - phi) FP(lh) + f2)   (Eq 15's titin and ECM terms)
//! ```
//!
//! The factor 2: VEXAT's lengths are a half-sarcomere's (in l0) and its dampers act on the
//! half-sarcomere's velocities, while z and lh here are the whole fibre's. With phi = 0 the
//! state z is not integrated and every operation is the root model's, so P* is the root
//! model's to the bit.

use super::muscle::ForceParts;
use super::param::{Domain, Param};
use super::system::{obs, MuscleOscillator, OBSERVABLES as ROOT_OBSERVABLES};
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "active_titin";

/// phi: titin's share of the passive force (VEXAT's 1 - P, P the ECM's share).
pub const TITIN_FRACTION: Param = Param {
    name: "titin_fraction",
    symbol: "phi",
    key: "model.active_titin.titin_fraction",
    units: "1",
    long_name: "titin's share of the passive force FP (the rest is the ECM's)",
    domain: Domain::UnitClosed,
};

/// q: the proximal segment's share of titin's compliance.
pub const PROXIMAL_FRACTION: Param = Param {
    name: "proximal_fraction",
    symbol: "q",
    key: "model.active_titin.proximal_fraction",
    units: "1",
    long_name: "proximal titin segment's share of titin's length (Z-line to the actin bond)",
    domain: Domain::UnitOpen,
};

/// beta_A: the bond's damping coefficient at full activation.
pub const BETA_ACTIVE: Param = Param {
    name: "beta_active",
    symbol: "beta_A",
    key: "model.active_titin.beta_active",
    units: "s",
    long_name: "titin-actin damping at full activation, in F0 per (l0/s) of the half-sarcomere",
    domain: Domain::NonNegative,
};

/// beta_P: the small passive damping at the binding point, always present.
pub const BETA_PASSIVE: Param = Param {
    name: "beta_passive",
    symbol: "beta_P",
    key: "model.active_titin.beta_passive",
    units: "s",
    long_name: "passive titin damping at the binding point, in F0 per (l0/s) of the half-sarcomere",
    domain: Domain::Positive,
};

/// A0: the activation at which the bond saturates.
pub const BOND_ACTIVATION: Param = Param {
    name: "bond_activation",
    symbol: "A0",
    key: "model.active_titin.bond_activation",
    units: "1",
    long_name: "activation scale of the bond's saturation, uA = 1 - exp(-(a/A0)^2)",
    domain: Domain::Positive,
};

/// The parameters of `[model.active_titin]`.
pub const PARAMS: [Param; 5] = [
    TITIN_FRACTION,
    PROXIMAL_FRACTION,
    BETA_ACTIVE,
    BETA_PASSIVE,
    BOND_ACTIVATION,
];

/// Default phi = 1 - P, P = 56 % the ECM's share (VEXAT Table 1H, from Prado et al. 2005).
pub const DEFAULT_TITIN_FRACTION: f64 = 0.44;
/// Default q: VEXAT's two titin curves (Table 1I, cat soleus) have slack lengths 0.0739 and
/// 0.0454 l0 and toe lengths 0.1590 and 0.0977 l0, both in the ratio 0.6195 : 0.3805, and toe
/// stiffnesses in the inverse ratio (5.17 and 8.42 F0/l0): one curve stretched by q and 1 - q.
pub const DEFAULT_PROXIMAL_FRACTION: f64 = 0.0739 / (0.0739 + 0.0454);
/// Default beta_A: VEXAT's rigid-tendon cat soleus value (the elastic-tendon model has
/// 71.9), tuned there to the force's decay after stretch in Herzog & Leonard 2002.
pub const DEFAULT_BETA_ACTIVE: f64 = 77.7;
/// Default beta_P (VEXAT Table 1H, "E": estimated).
pub const DEFAULT_BETA_PASSIVE: f64 = 0.1;
/// Default A0 (VEXAT Table 1H, from Fukutani & Herzog 2018: the bond saturates at low
/// activation).
pub const DEFAULT_BOND_ACTIVATION: f64 = 0.05;
/// R: the width of the smooth step uS, in half-sarcomere lengths of l0 (VEXAT Table 1H).
pub const STEP_WIDTH: f64 = 0.01;

/// Index of the titin force among the observables (the titin's follow it, in order).
const F_TITIN: usize = super::index_of(&OBSERVABLES, "F_titin");

/// The observables: the root model's (with this model's force), then the titin's state.
pub const OBSERVABLES: [Quantity; 17] = {
    let r = ROOT_OBSERVABLES;
    [
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        r[7],
        r[8],
        r[9],
        r[10],
        Quantity {
            name: "F_titin",
            units: "1",
            long_name: "titin's force f2 (the distal segment's) over F0",
        },
        Quantity {
            name: "F_titin_proximal",
            units: "1",
            long_name: "the proximal titin segment's force f1 over F0",
        },
        Quantity {
            name: "titin_bond",
            units: "1",
            long_name: "the titin-actin bond's engagement uA uS",
        },
        Quantity {
            name: "F_enhancement",
            units: "1",
            long_name: "titin's force above its passive equilibrium, f2 - phi FP(lh), over F0",
        },
        Quantity {
            name: "power_titin",
            units: "W",
            long_name: "power delivered by titin, F0 f2 xdot",
        },
        Quantity {
            name: "power_bond",
            units: "W",
            long_name: "power dissipated in the titin-actin bond, 2 F0 l0 (f2 - f1)^2 / (uA uS beta_A + beta_P)",
        },
    ]
};

/// The coefficients of `[model.active_titin]`, in the order of [`PARAMS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Titin {
    /// phi, in [0, 1].
    pub titin_fraction: f64,
    /// q, in (0, 1).
    pub proximal_fraction: f64,
    /// beta_A (F0 s / l0), >= 0.
    pub beta_active: f64,
    /// beta_P (F0 s / l0), > 0.
    pub beta_passive: f64,
    /// A0, > 0.
    pub bond_activation: f64,
}

impl Default for Titin {
    fn default() -> Self {
        Titin {
            titin_fraction: DEFAULT_TITIN_FRACTION,
            proximal_fraction: DEFAULT_PROXIMAL_FRACTION,
            beta_active: DEFAULT_BETA_ACTIVE,
            beta_passive: DEFAULT_BETA_PASSIVE,
            bond_activation: DEFAULT_BOND_ACTIVATION,
        }
    }
}

impl Titin {
    /// The coefficients in the order of [`PARAMS`].
    pub fn values(&self) -> [f64; 5] {
        [
            self.titin_fraction,
            self.proximal_fraction,
            self.beta_active,
            self.beta_passive,
            self.bond_activation,
        ]
    }
}

/// The root model with an active titin element.
pub struct ActiveTitin {
    root: MuscleOscillator,
    t: Titin,
    /// lh_s: the passive curve's slack length (its first control point), where the bond can
    /// start to form (VEXAT: "equal to the slack length" of the passive curve).
    slack: f64,
    states: Vec<StateVar>,
    roots: Vec<RootSpec>,
    /// The passive curve's breakpoints, watched as roots in z and in the distal argument.
    fp_breaks: Vec<f64>,
    /// The root model's sensitivity parameters, then beta_A and phi (with the state z).
    sensitivity: Vec<Param>,
}

/// Everything the right-hand side and its derivatives need at one state.
struct Parts {
    /// The root muscle's curves at (lh, vh) (its `force` is not this model's).
    m: ForceParts,
    /// f1, df1/dz.
    f1: f64,
    df1: f64,
    /// f2, df2/d(its argument).
    f2: f64,
    df2: f64,
    /// uA and duA/da.
    ua: f64,
    dua: f64,
    /// uS and duS/dlh.
    us: f64,
    dus: f64,
    /// The bond's damping uA uS beta_A + beta_P.
    c: f64,
    force: f64,
}

impl ActiveTitin {
    /// The root model with the titin element; None unless every coefficient is in its
    /// domain.
    pub fn new(root: MuscleOscillator, t: Titin) -> Option<Self> {
        if !PARAMS
            .iter()
            .zip(t.values())
            .all(|(p, v)| p.domain.contains(v))
        {
            return None;
        }
        let fp = root.muscle.curves.passive_force_length();
        let slack = fp.domain().0;
        let fp_breaks = fp.breakpoints();
        let mut states = root.states().to_vec();
        let mut roots = root.roots().to_vec();
        let mut sensitivity = root.sensitivity_params().to_vec();
        if t.titin_fraction > 0.0 {
            states.push(StateVar {
                quantity: Quantity {
                    name: "z",
                    units: "1",
                    long_name: "proximal titin segment's length, as the muscle length lh at which it is in passive equilibrium",
                },
                scale: 1.0,
            });
            for who in ["z", "distal titin argument"] {
                for c in &fp_breaks {
                    roots.push(RootSpec {
                        name: format!("{who} = {c} (passive_force_length)"),
                        turn: false,
                    });
                }
            }
            sensitivity.extend([BETA_ACTIVE, TITIN_FRACTION]);
        }
        Some(ActiveTitin {
            root,
            t,
            slack,
            states,
            roots,
            fp_breaks,
            sensitivity,
        })
    }

    /// The coefficients.
    pub fn titin(&self) -> Titin {
        self.t
    }

    /// Whether the titin state z is integrated (phi > 0).
    fn has_titin(&self) -> bool {
        self.states.len() > 3
    }

    /// The distal segment's argument of FP, (lh - q z)/(1 - q).
    #[inline]
    fn distal(&self, lh: f64, z: f64) -> f64 {
        let q = self.t.proximal_fraction;
        (lh - q * z) / (1.0 - q)
    }

    /// The parts at y (with the titin state: the model without it is the root model's).
    #[inline]
    fn parts(&self, y: &[f64]) -> Parts {
        let muscle = &self.root.muscle;
        let g = &muscle.geometry;
        let a = y[0];
        let m = muscle.force(a, g.l_tot - y[1], -y[2]);
        let lh = m.lh;
        let fpc = muscle.curves.passive_force_length();
        let phi = self.t.titin_fraction;
        let z = y[3];
        let (p1, dp1) = fpc.eval(z);
        let (p2, dp2) = fpc.eval(self.distal(lh, z));
        let (f1, df1, f2, df2) = (phi * p1, phi * dp1, phi * p2, phi * dp2);
        let s = a / self.t.bond_activation;
        let e = (-s * s).exp();
        let ua = 1.0 - e;
        let dua = 2.0 * s * e / self.t.bond_activation;
        let w = (lh - self.slack) / (2.0 * STEP_WIDTH);
        let th = w.tanh();
        let us = 0.5 + 0.5 * th;
        let dus = 0.5 * (1.0 - th * th) / (2.0 * STEP_WIDTH);
        let c = ua * us * self.t.beta_active + self.t.beta_passive;
        let force = g.f0 * (a * m.fa * m.fv + (1.0 - phi) * m.fp + f2);
        Parts {
            m,
            f1,
            df1,
            f2,
            df2,
            ua,
            dua,
            us,
            dus,
            c,
            force,
        }
    }

    /// dF/d(a, x, xdot, z).
    fn d_force(&self, y: &[f64], p: &Parts) -> [f64; 4] {
        let g = &self.root.muscle.geometry;
        let a = y[0];
        let phi = self.t.titin_fraction;
        let q = self.t.proximal_fraction;
        // d(distal argument)/dlh = 1/(1 - q), /dz = -q/(1 - q).
        let passive = (1.0 - phi) * p.m.dfp + p.df2 / (1.0 - q);
        [
            g.f0 * p.m.fa * p.m.fv,
            -g.f0 * (a * p.m.dfa * p.m.fv + passive) / g.l0,
            -g.f0 * a * p.m.fa * p.m.dfv / g.v_scale,
            -g.f0 * p.df2 * q / (1.0 - q),
        ]
    }

    /// dz/dt.
    #[inline]
    fn z_rate(&self, p: &Parts) -> f64 {
        2.0 * (p.f2 - p.f1) / (self.t.proximal_fraction * p.c)
    }
}

impl Model for ActiveTitin {
    fn states(&self) -> &[StateVar] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        let mut y = self.root.initial_state();
        if self.has_titin() {
            // The bond free and titin in passive equilibrium at the initial length.
            let g = &self.root.muscle.geometry;
            y.push((g.l_tot - y[1]) / g.l0);
        }
        y
    }
    fn initial_state_description(&self) -> String {
        let mut s = self.root.initial_state_description();
        if self.has_titin() {
            s.push_str("; titin in passive equilibrium (z = lh)");
        }
        s
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        if !self.has_titin() {
            return self.root.rhs(y, u, ydot);
        }
        let p = self.parts(y);
        let o = &self.root.oscillator;
        ydot[0] = self.root.muscle.activation.rate(y[0], u);
        ydot[1] = y[2];
        ydot[2] = (p.force - o.k * (y[1] - o.x0) - o.b * y[2]) / o.m;
        ydot[3] = self.z_rate(&p);
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        if !self.has_titin() {
            return self.root.jacobian(y, u, jac);
        }
        let p = self.parts(y);
        let df = self.d_force(y, &p);
        let o = &self.root.oscillator;
        let g = &self.root.muscle.geometry;
        jac[(0, 0)] = self.root.muscle.activation.d_rate_da(u);
        jac[(1, 2)] = 1.0;
        jac[(2, 0)] = df[0] / o.m;
        jac[(2, 1)] = (df[1] - o.k) / o.m;
        jac[(2, 2)] = (df[2] - o.b) / o.m;
        jac[(2, 3)] = df[3] / o.m;
        // dz/dt = 2 (f2 - f1) / (q c): through c (a and lh) and through f1 and f2.
        let q = self.t.proximal_fraction;
        let rate = self.z_rate(&p);
        let dc_da = p.dua * p.us * self.t.beta_active;
        let dc_dlh = p.ua * p.dus * self.t.beta_active;
        let k = 2.0 / (q * p.c);
        jac[(3, 0)] = -rate * dc_da / p.c;
        let dlh_dx = -1.0 / g.l0;
        jac[(3, 1)] = (k * p.df2 / (1.0 - q) - rate * dc_dlh / p.c) * dlh_dx;
        jac[(3, 3)] = k * (-p.df2 * q / (1.0 - q) - p.df1);
    }
    fn power(&self, y: &[f64], u: f64) -> f64 {
        if !self.has_titin() {
            return self.root.power(y, u);
        }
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
        let n = self.root.roots().len();
        self.root.eval_roots(&y[..3], &mut gout[..n]);
        if self.has_titin() {
            let g = &self.root.muscle.geometry;
            let lh = (g.l_tot - y[1]) / g.l0;
            let distal = self.distal(lh, y[3]);
            let m = self.fp_breaks.len();
            for (i, c) in self.fp_breaks.iter().enumerate() {
                gout[n + i] = y[3] - c;
                gout[n + m + i] = distal - c;
            }
        }
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        self.root.observe(&y[..3], u, out);
        if !self.has_titin() {
            out[F_TITIN..].fill(0.0);
            return;
        }
        let p = self.parts(y);
        let g = &self.root.muscle.geometry;
        out[obs::F_M] = p.force;
        out[obs::POWER] = p.force * y[2];
        out[obs::F_NORM] = p.force / g.f0;
        out[F_TITIN] = p.f2;
        out[F_TITIN + 1] = p.f1;
        out[F_TITIN + 2] = p.ua * p.us;
        out[F_TITIN + 3] = p.f2 - self.t.titin_fraction * p.m.fp;
        out[F_TITIN + 4] = g.f0 * p.f2 * y[2];
        // The bond's force F0 (f2 - f1) times the proximal segment's rate q dz/dt l0.
        out[F_TITIN + 5] = g.f0 * (p.f2 - p.f1) * self.t.proximal_fraction * self.z_rate(&p) * g.l0;
    }
    fn work_loop(&self) -> WorkLoopAxes {
        self.root.work_loop()
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut p = self.root.parameters();
        p.extend(PARAMS.into_iter().zip(self.t.values()));
        p
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        let mut d = self.root.derived();
        d.push((
            Quantity {
                name: "titin_slack_length",
                units: "1",
                long_name: "lh_s: the passive curve's slack length, below which the titin-actin bond does not form",
            },
            self.slack,
        ));
        d
    }
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.root.curves()
    }
    fn sensitivity_params(&self) -> &[Param] {
        &self.sensitivity
    }
    fn d_rhs_d_u(&self, y: &[f64], u: f64, out: &mut [f64]) {
        out.fill(0.0);
        self.root.d_rhs_d_u(&y[..3], u, &mut out[..3])
    }
    fn d_rhs_d_param(&self, k: usize, y: &[f64], u: f64, out: &mut [f64]) {
        if !self.has_titin() {
            return self.root.d_rhs_d_param(k, y, u, out);
        }
        out.fill(0.0);
        let p = self.parts(y);
        if k < self.root.sensitivity_params().len() {
            out[2] = self.root.d_accel_d_coefficient(k, y[1], y[2], p.force, 0.0);
            return;
        }
        let g = &self.root.muscle.geometry;
        let o = &self.root.oscillator;
        let q = self.t.proximal_fraction;
        let rate = self.z_rate(&p);
        if self.sensitivity[k] == BETA_ACTIVE {
            out[3] = -rate * p.ua * p.us / p.c;
        } else {
            // phi: F = F0 (... + (1 - phi) FP(lh) + phi FP(distal)), f1 and f2 linear in phi.
            let phi = self.t.titin_fraction;
            let (p1, p2) = (p.f1 / phi, p.f2 / phi);
            out[2] = g.f0 * (p2 - p.m.fp) / o.m;
            out[3] = 2.0 * (p2 - p1) / (q * p.c);
        }
    }
    fn d_power_d_param(&self, k: usize, y: &[f64], _u: f64) -> f64 {
        // The oscillator's coefficients and beta_A act on the force only through the state.
        if k < self.root.sensitivity_params().len() || self.sensitivity[k] == BETA_ACTIVE {
            return 0.0;
        }
        let p = self.parts(y);
        let g = &self.root.muscle.geometry;
        g.f0 * (p.f2 / self.t.titin_fraction - p.m.fp) * y[2]
    }
    fn d_power_dy(&self, y: &[f64], u: f64, out: &mut [f64]) {
        if !self.has_titin() {
            return self.root.d_power_dy(y, u, out);
        }
        let p = self.parts(y);
        let df = self.d_force(y, &p);
        out[0] = df[0] * y[2];
        out[1] = df[1] * y[2];
        out[2] = df[2] * y[2] + p.force;
        out[3] = df[3] * y[2];
    }
}
