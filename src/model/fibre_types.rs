//! Two fibre populations (formulation "fibre_types"): the root muscle's contractile element
//! split into slow and fast fibres that share the force-length curves and the passive
//! element but have their own maximum strain rate and activation time constant, as in the
//! two-element models of Wakeling et al. 2012 (Ann Biomed Eng 40:1708) and Lee et al. 2013
//! (J Biomech 46:2288), the paper's refs 10-12. State y = [a_s, a_f, x, xdot]:
//!
//! ```text
//! F_m = F0 ((1 - phi) a_s FA(lh) FV(v_m / (l0 eps0)) + phi a_f FA(lh) FV(v_m / (l0 eps0_f)) + FP(lh))
//! da_s/dt = (u_s - a_s (beta + u_s (1 - beta))) / tau_act
//! da_f/dt = (u_f - a_f (beta + u_f (1 - beta))) / tau_act_f
//! ```
//!
//! The slow population is the root model's muscle (`[muscle]` strain_rate_max and tau_act);
//! the fast one's eps0_f and tau_act_f and the fast fraction phi of F0 are the table's.
//! Recruitment: `simultaneous` (u_s = u_f = u) or `orderly` (Henneman's size principle: the
//! slow fibres first, u_s = min(u / (1 - phi), 1), then the fast, u_f = max(u - (1 - phi),
//! 0) / phi). phi = 0 is the root model (its force to the bit; one more state, a_f = 0).

use super::activation::Activation;
use super::param::{Domain, Param};
use super::system::{obs, MuscleOscillator, OBSERVABLES as ROOT_OBSERVABLES};
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "fibre_types";

/// phi: the fast fibres' share of F0.
pub const FAST_FRACTION: Param = Param {
    name: "fast_fraction",
    symbol: "phi",
    key: "model.fibre_types.fast_fraction",
    units: "1",
    long_name: "fast fibres' share phi of the isometric force F0",
    domain: Domain::UnitClosed,
};
/// eps0_f: the fast fibres' maximum strain rate (s-1).
pub const FAST_STRAIN_RATE_MAX: Param = Param {
    name: "fast_strain_rate_max",
    symbol: "eps0_f",
    key: "model.fibre_types.fast_strain_rate_max",
    units: "s-1",
    long_name: "fast fibres' maximum shortening strain rate eps0_f",
    domain: Domain::Positive,
};
/// tau_act_f: the fast fibres' activation time constant (s).
pub const FAST_TAU_ACT: Param = Param {
    name: "fast_tau_act",
    symbol: "tau_act_f",
    key: "model.fibre_types.fast_tau_act",
    units: "s",
    long_name: "fast fibres' activation time constant tau_act_f",
    domain: Domain::Positive,
};

/// The parameters of `[model.fibre_types]`.
pub const PARAMS: [Param; 3] = [FAST_FRACTION, FAST_STRAIN_RATE_MAX, FAST_TAU_ACT];

/// Defaults: half the force from fibres with Table 1's eps0 = 10 s-1 muscle
/// (tau_act = 0.025 s).
pub const DEFAULTS: [f64; 3] = [0.5, 10.0, 0.025];

/// How the excitation recruits the two populations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recruitment {
    /// Both populations see u.
    Simultaneous,
    /// Slow fibres first, then fast (size principle).
    Orderly,
}

impl Recruitment {
    /// The config names, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["simultaneous", "orderly"];

    /// The variant of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "simultaneous" => Some(Recruitment::Simultaneous),
            "orderly" => Some(Recruitment::Orderly),
            _ => None,
        }
    }
}

/// The observables: the root model's (FV is the slow fibres'), then the fast fibres' FV
/// and activation.
pub const OBSERVABLES: [Quantity; 13] = {
    let r = ROOT_OBSERVABLES;
    [
        Quantity {
            name: "a",
            units: "1",
            long_name: "slow fibres' activation a_s",
        },
        r[1],
        r[2],
        r[3],
        r[4],
        Quantity {
            name: "FV",
            units: "1",
            long_name: "slow fibres' force-velocity factor",
        },
        r[6],
        r[7],
        r[8],
        r[9],
        r[10],
        Quantity {
            name: "a_f",
            units: "1",
            long_name: "fast fibres' activation a_f",
        },
        Quantity {
            name: "FV_f",
            units: "1",
            long_name: "fast fibres' force-velocity factor at v_m / (l0 eps0_f)",
        },
    ]
};

/// Indices of `a_f` and `FV_f` in [`OBSERVABLES`].
const A_F: usize = super::index_of(&OBSERVABLES, "a_f");
const FV_F: usize = super::index_of(&OBSERVABLES, "FV_f");

/// The root model with two fibre populations.
pub struct FibreTypes {
    root: MuscleOscillator,
    phi: f64,
    eps0_f: f64,
    fast: Activation,
    recruitment: Recruitment,
    /// Velocity scale of the fast fibres l0 eps0_f (m s-1).
    v_scale_f: f64,
    states: [StateVar; 4],
    roots: Vec<RootSpec>,
    lh_breaks: Vec<f64>,
    /// Breakpoints in vh (slow), then in vh_f (fast; without 0, the shared turn).
    vh_breaks: Vec<f64>,
    vhf_breaks: Vec<f64>,
}

struct Parts {
    fa: f64,
    dfa: f64,
    fv: f64,
    dfv: f64,
    fv_f: f64,
    dfv_f: f64,
    dfp: f64,
    force: f64,
}

impl FibreTypes {
    /// The two populations on `root`'s muscle and oscillator; `values` in the order of
    /// [`PARAMS`] (checked against their domains by the caller).
    pub fn new(root: MuscleOscillator, values: [f64; 3], recruitment: Recruitment) -> Self {
        let [phi, eps0_f, tau_f] = values;
        let fast = Activation {
            tau_act: tau_f,
            beta: root.muscle.activation.beta,
        };
        let v_scale_f = root.muscle.geometry.l0 * eps0_f;
        let rs = root.states();
        let states = [
            rs[0],
            StateVar {
                quantity: Quantity {
                    name: "a_f",
                    units: "1",
                    long_name: "fast fibres' activation",
                },
                scale: 1.0,
            },
            rs[1],
            rs[2],
        ];
        let c = &root.muscle.curves;
        let lh_breaks: Vec<f64> = c.length_breakpoints().iter().map(|(b, _)| *b).collect();
        let mut vh_breaks = c.force_velocity().breakpoints();
        let vhf_breaks: Vec<f64> = vh_breaks.iter().copied().filter(|b| *b != 0.0).collect();
        let mut roots: Vec<RootSpec> = lh_breaks
            .iter()
            .map(|b| RootSpec {
                name: format!("lh = {b}"),
                turn: false,
            })
            .chain(vh_breaks.iter().map(|b| RootSpec {
                name: format!("vh = {b} (slow fibres)"),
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
        roots.extend(vhf_breaks.iter().map(|b| RootSpec {
            name: format!("vh_f = {b} (fast fibres)"),
            turn: false,
        }));
        FibreTypes {
            root,
            phi,
            eps0_f,
            fast,
            recruitment,
            v_scale_f,
            states,
            roots,
            lh_breaks,
            vh_breaks,
            vhf_breaks,
        }
    }

    /// The excitations (u_s, u_f) of the two populations, and their derivatives by u.
    fn recruit(&self, u: f64) -> ((f64, f64), (f64, f64)) {
        match self.recruitment {
            Recruitment::Simultaneous => ((u, u), (1.0, 1.0)),
            Recruitment::Orderly => {
                let slow = 1.0 - self.phi;
                let (u_s, d_s) = if u < slow {
                    (u / slow, 1.0 / slow)
                } else {
                    (1.0, 0.0)
                };
                let (u_f, d_f) = if self.phi > 0.0 && u > slow {
                    ((u - slow) / self.phi, 1.0 / self.phi)
                } else {
                    (0.0, 0.0)
                };
                ((u_s, u_f), (d_s, d_f))
            }
        }
    }

    #[inline]
    fn parts(&self, y: &[f64]) -> Parts {
        let m = &self.root.muscle;
        let g = &m.geometry;
        let l_m = g.l_tot - y[2];
        let v_m = -y[3];
        let lh = l_m / g.l0;
        let (fa, dfa) = m.curves.active_force_length().eval(lh);
        let (fv, dfv) = m.curves.force_velocity().eval(v_m / g.v_scale);
        let (fv_f, dfv_f) = m.curves.force_velocity().eval(v_m / self.v_scale_f);
        let (fp, dfp) = m.curves.passive_force_length().eval(lh);
        let slow = 1.0 - self.phi;
        // (1 - phi) a_s FA FV in the root model's order, so phi = 0 gives its bits.
        let active = slow * y[0] * fa * fv + self.phi * y[1] * fa * fv_f;
        Parts {
            fa,
            dfa,
            fv,
            dfv,
            fv_f,
            dfv_f,
            dfp,
            force: g.f0 * (active + fp),
        }
    }

    /// dF/d(a_s, a_f, x, xdot).
    fn d_force(&self, y: &[f64], p: &Parts) -> [f64; 4] {
        let g = &self.root.muscle.geometry;
        let slow = 1.0 - self.phi;
        let (a_s, a_f) = (y[0], y[1]);
        [
            g.f0 * slow * p.fa * p.fv,
            g.f0 * self.phi * p.fa * p.fv_f,
            -g.f0 * ((slow * a_s * p.fv + self.phi * a_f * p.fv_f) * p.dfa + p.dfp) / g.l0,
            -g.f0
                * p.fa
                * (slow * a_s * p.dfv / g.v_scale + self.phi * a_f * p.dfv_f / self.v_scale_f),
        ]
    }
}

impl Model for FibreTypes {
    fn states(&self) -> &[StateVar] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        let r = self.root.initial_state();
        vec![r[0], 0.0, r[1], r[2]]
    }
    fn initial_state_description(&self) -> String {
        "a_s = a_f = 0, l_m = l0 (x = l_tot - l0), xdot = 0 at t = 0, the start of an on-phase"
            .into()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let p = self.parts(y);
        let o = &self.root.oscillator;
        let ((u_s, u_f), _) = self.recruit(u);
        ydot[0] = self.root.muscle.activation.rate(y[0], u_s);
        ydot[1] = self.fast.rate(y[1], u_f);
        ydot[2] = y[3];
        ydot[3] = (p.force - o.k * (y[2] - o.x0) - o.b * y[3]) / o.m;
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let p = self.parts(y);
        let d = self.d_force(y, &p);
        let o = &self.root.oscillator;
        let ((u_s, u_f), _) = self.recruit(u);
        jac[(0, 0)] = self.root.muscle.activation.d_rate_da(u_s);
        jac[(1, 1)] = self.fast.d_rate_da(u_f);
        jac[(2, 3)] = 1.0;
        jac[(3, 0)] = d[0] / o.m;
        jac[(3, 1)] = d[1] / o.m;
        jac[(3, 2)] = (d[2] - o.k) / o.m;
        jac[(3, 3)] = (d[3] - o.b) / o.m;
    }
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        self.parts(y).force * y[3]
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
        let lh = (g.l_tot - y[2]) / g.l0;
        let vh = -y[3] / g.v_scale;
        let vh_f = -y[3] / self.v_scale_f;
        let values = self
            .lh_breaks
            .iter()
            .map(|c| lh - c)
            .chain(self.vh_breaks.iter().map(|c| vh - c))
            .chain(self.vhf_breaks.iter().map(|c| vh_f - c));
        for (o, v) in gout.iter_mut().zip(values) {
            *o = v;
        }
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        let root_y = [y[0], y[2], y[3]];
        self.root.observe(&root_y, u, out);
        let p = self.parts(y);
        let g = &self.root.muscle.geometry;
        out[obs::F_M] = p.force;
        out[obs::POWER] = p.force * y[3];
        out[obs::F_NORM] = p.force / g.f0;
        out[A_F] = y[1];
        out[FV_F] = p.fv_f;
    }
    fn work_loop(&self) -> WorkLoopAxes {
        self.root.work_loop()
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut p = self.root.parameters();
        p.extend(
            PARAMS
                .into_iter()
                .zip([self.phi, self.eps0_f, self.fast.tau_act]),
        );
        p
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        let mut d = self.root.derived();
        d.push((
            Quantity {
                name: "v_scale_f",
                units: "m s-1",
                long_name: "fast fibres' velocity scale l0 eps0_f",
            },
            self.v_scale_f,
        ));
        d
    }
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.root.curves()
    }
    fn sensitivity_params(&self) -> &[Param] {
        self.root.sensitivity_params()
    }
    fn d_rhs_d_u(&self, y: &[f64], u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let (_, (d_s, d_f)) = self.recruit(u);
        let slow = &self.root.muscle.activation;
        out[0] = d_s * (1.0 - y[0] * (1.0 - slow.beta)) / slow.tau_act;
        out[1] = d_f * (1.0 - y[1] * (1.0 - self.fast.beta)) / self.fast.tau_act;
    }
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let force = self.parts(y).force;
        out[3] = self.root.d_accel_d_coefficient(k, y[2], y[3], force, 0.0);
    }
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let p = self.parts(y);
        let d = self.d_force(y, &p);
        for i in 0..4 {
            out[i] = d[i] * y[3];
        }
        out[3] += p.force;
    }
}
