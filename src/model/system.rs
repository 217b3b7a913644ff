//! The paper's system: a Hill-type muscle in series with a critically damped oscillator.
//!
//! State y = [a, x, xdot]; l_m = l_tot - x, v_m = -xdot.
//!
//! ```text
//! da/dt    = (u - a (beta + u (1 - beta))) / tau_act
//! m xddot  = F_m - k (x - x0) - b xdot,   F_m = F0 (a FA(lh) FV(vh) + FP(lh))
//! dW/dt    = F_m xdot
//! ```

use super::muscle::{Muscle, MUSCLE_PARAMS};
use super::oscillator::{Oscillator, OSCILLATOR_PARAMS};
use super::param::Param;
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The oscillator's coefficients (Eqs 17-23), kept so the right-hand side can be
/// differentiated by them ([`Model::d_rhs_d_param`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OscillatorCoefficients {
    /// c1: natural over driving angular frequency, omega_n = 2 pi c1 f_d (dimensionless).
    pub c1: f64,
    /// c2: oscillator mass per unit root-model isometric force, m = c2 F0 (kg N-1).
    pub c2: f64,
    /// c3: resting length as a fraction of l_tot - l0, x0 = c3 (l_tot - l0) (dimensionless).
    pub c3: f64,
    /// f_d: the frequency the oscillator is tuned to (Hz).
    pub f_d: f64,
}

/// The root model (the formulation "root"): the muscle in series with the oscillator, state
/// y = [a, x, xdot].
pub struct MuscleOscillator {
    /// The Hill-type muscle.
    pub muscle: Muscle,
    /// The oscillator in series with it.
    pub oscillator: Oscillator,
    /// The coefficients the oscillator was built from; None: no parameter derivatives
    /// (only "u").
    pub coefficients: Option<OscillatorCoefficients>,
    states: [StateVar; 3],
    roots: Vec<RootSpec>,
    /// Root functions: g = lh - c for these c, then g = vh - c.
    lh_breaks: Vec<f64>,
    vh_breaks: Vec<f64>,
}

/// The observables of [`Model::observables`], in order.
pub const OBSERVABLES: [Quantity; 11] = [
    Quantity {
        name: "a",
        units: "1",
        long_name: "muscle activation",
    },
    Quantity {
        name: "l_m",
        units: "m",
        long_name: "muscle length",
    },
    Quantity {
        name: "v_m",
        units: "m s-1",
        long_name: "muscle velocity (shortening < 0)",
    },
    Quantity {
        name: "F_m",
        units: "N",
        long_name: "muscle force",
    },
    Quantity {
        name: "FA",
        units: "1",
        long_name: "active force-length factor",
    },
    Quantity {
        name: "FV",
        units: "1",
        long_name: "force-velocity factor",
    },
    Quantity {
        name: "FP",
        units: "1",
        long_name: "passive force-length factor",
    },
    Quantity {
        name: "power",
        units: "W",
        long_name: "power delivered by the muscle, F_m xdot",
    },
    Quantity {
        name: "lh",
        units: "1",
        long_name: "normalised muscle length l_m/l0",
    },
    Quantity {
        name: "vh",
        units: "1",
        long_name: "normalised muscle velocity v_m/(l0 eps0)",
    },
    Quantity {
        name: "F_norm",
        units: "1",
        long_name: "normalised muscle force F_m/F0",
    },
];

/// The formulation's name in outputs.
pub const NAME: &str = "root";

/// Indices into [`OBSERVABLES`], by name: the formulations built on the root model start
/// their observables with the root model's, in its order, and overwrite these.
pub mod obs {
    use super::super::index_of;
    use super::OBSERVABLES;
    /// `F_m`, the muscle force (N).
    pub const F_M: usize = index_of(&OBSERVABLES, "F_m");
    /// `FA`, the active force-length factor.
    pub const FA: usize = index_of(&OBSERVABLES, "FA");
    /// `FP`, the passive force-length factor.
    pub const FP: usize = index_of(&OBSERVABLES, "FP");
    /// `power`, F_m xdot (W).
    pub const POWER: usize = index_of(&OBSERVABLES, "power");
    /// `lh`, l_m / l0.
    pub const LH: usize = index_of(&OBSERVABLES, "lh");
    /// `vh`, v_m / (l0 eps0).
    pub const VH: usize = index_of(&OBSERVABLES, "vh");
    /// `F_norm`, F_m / F0.
    pub const F_NORM: usize = index_of(&OBSERVABLES, "F_norm");
}

const fn q(name: &'static str, units: &'static str, long_name: &'static str) -> Quantity {
    Quantity {
        name,
        units,
        long_name,
    }
}

/// The derived quantities of [`Model::derived`], in order.
pub const DERIVED: [Quantity; 10] = [
    q("l0", "m", "optimal muscle length l0 (at scale lambda)"),
    q(
        "l_tot",
        "m",
        "total length of muscle and oscillator, l_tot = 2 l0",
    ),
    q(
        "area",
        "m2",
        "muscle cross-sectional area A = pi/4 (l0/R)^2",
    ),
    q("f0", "N", "maximum isometric force F0 = sigma0 A"),
    q("muscle_mass", "kg", "muscle mass m_m = rho l0 A"),
    q("v_scale", "m s-1", "velocity scale l0 eps0"),
    q("m", "kg", "oscillator mass m"),
    q("k", "N m-1", "oscillator stiffness k"),
    q("b", "N s m-1", "oscillator damping b (critical)"),
    q("x0", "m", "oscillator resting length x0"),
];

impl MuscleOscillator {
    /// The system of `muscle` and `oscillator`, with one root function per distinct curve
    /// breakpoint and one for the turns (vh = 0); no parameter derivatives until
    /// [`MuscleOscillator::with_coefficients`].
    pub fn new(muscle: Muscle, oscillator: Oscillator) -> Self {
        let g = muscle.geometry;
        let states = [
            StateVar {
                quantity: Quantity {
                    name: "a",
                    units: "1",
                    long_name: "muscle activation",
                },
                scale: 1.0,
            },
            StateVar {
                quantity: Quantity {
                    name: "x",
                    units: "m",
                    long_name: "oscillator position",
                },
                scale: g.l0,
            },
            StateVar {
                quantity: Quantity {
                    name: "xdot",
                    units: "m s-1",
                    long_name: "oscillator velocity",
                },
                scale: g.v_scale,
            },
        ];
        let lengths = muscle.curves.length_breakpoints();
        let lh_breaks: Vec<f64> = lengths.iter().map(|(c, _)| *c).collect();
        let mut roots: Vec<RootSpec> = lengths
            .iter()
            .map(|(c, curve)| RootSpec {
                name: format!("lh = {c} ({curve})"),
                turn: false,
            })
            .collect();
        let mut vh_breaks = Vec::new();
        for c in muscle.curves.force_velocity().breakpoints() {
            vh_breaks.push(c);
            roots.push(RootSpec {
                name: format!("vh = {c} ({})", muscle.curves.force_velocity().name()),
                turn: c == 0.0,
            });
        }
        if !vh_breaks.contains(&0.0) {
            vh_breaks.push(0.0);
            roots.push(RootSpec {
                name: "vh = 0 (turn)".into(),
                turn: true,
            });
        }
        MuscleOscillator {
            muscle,
            oscillator,
            coefficients: None,
            states,
            roots,
            lh_breaks,
            vh_breaks,
        }
    }

    /// Records the coefficients the oscillator was built from (enables their derivatives).
    pub fn with_coefficients(mut self, c: OscillatorCoefficients) -> Self {
        self.coefficients = Some(c);
        self
    }

    /// d(xddot)/d(theta_k) for the oscillator's coefficients theta = [c1, c2, c3, f_d], with
    /// xddot = (F - m (w^2 (x - x0) + 2 w xdot)) / (m + m_extra): w = 2 pi c1 f_d,
    /// m = lambda c2 F0_root, x0 = c3 l0, and `m_extra` a mass moving with the oscillator's
    /// (0 for the root model). `force` is the muscle force on it. Zero without coefficients.
    pub fn d_accel_d_coefficient(
        &self,
        k: usize,
        x: f64,
        xdot: f64,
        force: f64,
        m_extra: f64,
    ) -> f64 {
        let Some(c) = self.coefficients else {
            return 0.0;
        };
        let o = &self.oscillator;
        let w = o.omega_n();
        let total = o.m + m_extra;
        let r = o.m / total;
        let d_dw = r * (-2.0 * w * (x - o.x0) - 2.0 * xdot);
        let two_pi = 2.0 * std::f64::consts::PI;
        match k {
            0 => d_dw * two_pi * c.f_d,
            1 => {
                // d/dm of (F - m q) / (m + M) = (-q M - F) / (m + M)^2, times dm/dc2 = m/c2.
                if m_extra == 0.0 {
                    // The same expression as ever for the root model (its bits unchanged).
                    return -force / (o.m * c.c2);
                }
                let q = w * w * (x - o.x0) + 2.0 * w * xdot;
                (-q * m_extra - force) / (total * total) * o.m / c.c2
            }
            2 => r * w * w * self.muscle.geometry.l0,
            3 => d_dw * two_pi * c.c1,
            _ => 0.0,
        }
    }

    #[inline]
    fn length_velocity(&self, y: &[f64]) -> (f64, f64) {
        (self.muscle.geometry.l_tot - y[1], -y[2])
    }
}

impl Model for MuscleOscillator {
    fn states(&self) -> &[StateVar] {
        &self.states
    }

    fn initial_state(&self) -> Vec<f64> {
        let g = &self.muscle.geometry;
        vec![0.0, g.l_tot - g.l0, 0.0]
    }

    fn initial_state_description(&self) -> String {
        "a = 0, l_m = l0 (x = l_tot - l0), xdot = 0 at t = 0, the start of an on-phase".into()
    }

    #[inline]
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let (l_m, v_m) = self.length_velocity(y);
        let f = self.muscle.force(y[0], l_m, v_m);
        let o = &self.oscillator;
        ydot[0] = self.muscle.activation.rate(y[0], u);
        ydot[1] = y[2];
        ydot[2] = (f.force - o.k * (y[1] - o.x0) - o.b * y[2]) / o.m;
    }

    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let (l_m, v_m) = self.length_velocity(y);
        let f = self.muscle.force(y[0], l_m, v_m);
        let g = &self.muscle.geometry;
        let o = &self.oscillator;
        let a = y[0];
        jac[(0, 0)] = self.muscle.activation.d_rate_da(u);
        jac[(1, 2)] = 1.0;
        // dlh/dx = -1/l0, dvh/dxdot = -1/(l0 eps0).
        jac[(2, 0)] = g.f0 * f.fa * f.fv / o.m;
        jac[(2, 1)] = (-g.f0 * (a * f.dfa * f.fv + f.dfp) / g.l0 - o.k) / o.m;
        jac[(2, 2)] = (-g.f0 * a * f.fa * f.dfv / g.v_scale - o.b) / o.m;
    }

    #[inline]
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        let (l_m, v_m) = self.length_velocity(y);
        self.muscle.force(y[0], l_m, v_m).force * y[2]
    }

    fn work_scale(&self) -> f64 {
        self.muscle.geometry.f0 * self.muscle.geometry.l0
    }

    fn muscle_mass(&self) -> f64 {
        self.muscle.geometry.mass
    }

    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }

    fn eval_roots(&self, y: &[f64], gout: &mut [f64]) {
        let g = &self.muscle.geometry;
        let (l_m, v_m) = self.length_velocity(y);
        let (lh, vh) = (l_m / g.l0, v_m / g.v_scale);
        let n = self.lh_breaks.len();
        for (i, c) in self.lh_breaks.iter().enumerate() {
            gout[i] = lh - c;
        }
        for (i, c) in self.vh_breaks.iter().enumerate() {
            gout[n + i] = vh - c;
        }
    }

    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }

    fn work_loop(&self) -> WorkLoopAxes {
        WorkLoopAxes {
            length: obs::LH,
            velocity: obs::VH,
            force: obs::F_NORM,
        }
    }

    fn name(&self) -> &'static str {
        NAME
    }

    fn parameters(&self) -> Vec<(Param, f64)> {
        let p = &self.muscle.params;
        let act = &self.muscle.activation;
        let muscle = [
            p.l0,
            p.sigma0,
            p.rho,
            p.aspect_ratio,
            p.strain_rate_max,
            act.tau_act,
            act.beta,
            p.lambda,
        ];
        let mut out: Vec<(Param, f64)> = MUSCLE_PARAMS.into_iter().zip(muscle).collect();
        if let Some(c) = self.coefficients {
            out.extend(OSCILLATOR_PARAMS.into_iter().zip([c.c1, c.c2, c.c3, c.f_d]));
        }
        out
    }

    fn derived(&self) -> Vec<(Quantity, f64)> {
        let g = &self.muscle.geometry;
        let o = &self.oscillator;
        let values = [
            g.l0, g.l_tot, g.area, g.f0, g.mass, g.v_scale, o.m, o.k, o.b, o.x0,
        ];
        DERIVED.into_iter().zip(values).collect()
    }

    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.muscle.curve_infos()
    }

    fn sensitivity_params(&self) -> &[Param] {
        if self.coefficients.is_some() {
            &OSCILLATOR_PARAMS
        } else {
            &[]
        }
    }

    /// da/dt depends on u: d(da/dt)/du = (1 - a (1 - beta)) / tau_act.
    fn d_rhs_d_u(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let act = &self.muscle.activation;
        out[0] = (1.0 - y[0] * (1.0 - act.beta)) / act.tau_act;
    }

    /// ydot2 = F/m - w^2 (x - x0) - 2 w xdot with w = 2 pi c1 f_d, m proportional to c2 and
    /// x0 = c3 l0 (scaled l0: l_tot - l0 = l0). k indexes [c1, c2, c3, f_d].
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let (l_m, v_m) = self.length_velocity(y);
        let force = self.muscle.force(y[0], l_m, v_m).force;
        out[2] = self.d_accel_d_coefficient(k, y[1], y[2], force, 0.0);
    }

    /// power = F_m xdot: dF_m/da = F0 FA FV, dF_m/dx = -F0 (a FA' FV + FP') / l0,
    /// dF_m/dxdot = -F0 a FA FV' / (l0 eps0).
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let (l_m, v_m) = self.length_velocity(y);
        let f = self.muscle.force(y[0], l_m, v_m);
        let g = &self.muscle.geometry;
        let a = y[0];
        out[0] = g.f0 * f.fa * f.fv * y[2];
        out[1] = -g.f0 * (a * f.dfa * f.fv + f.dfp) / g.l0 * y[2];
        out[2] = -g.f0 * a * f.fa * f.dfv / g.v_scale * y[2] + f.force;
    }

    fn observe(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let (l_m, v_m) = self.length_velocity(y);
        let f = self.muscle.force(y[0], l_m, v_m);
        let vals = [
            y[0],
            l_m,
            v_m,
            f.force,
            f.fa,
            f.fv,
            f.fp,
            f.force * y[2],
            f.lh,
            f.vh,
            f.force / self.muscle.geometry.f0,
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
}
