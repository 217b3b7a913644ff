//! The muscle with a tendon (formulation "series_elastic"): the root model's contractile and
//! parallel elastic elements (the fibre) in series with a tendon, a series elastic element,
//! the muscle-tendon unit (MTU) driving the root model's oscillator.
//!
//! # Geometry
//!
//! The tendon is inserted between the fixed wall and the fibre, and the wall moved out by the
//! tendon's slack length l_s = slack_ratio l0: the MTU spans l_mtu = l_tot + l_s - x. The
//! oscillator (its position x, resting length x0, k, m, b) and its initial position
//! x = l_tot - l0 are then the root model's, for every slack ratio: with a rigid tendon the
//! fibre length is l_mtu - l_s = l_tot - x, the root muscle's length, and the model is the
//! root model (tests/formulation_series_elastic.rs measures the approach). With the literal
//! l_mtu = l_tot - x instead, the oscillator would start l_s nearer its rest and carry a
//! static load k l_s more than the root model's, and no slack ratio would give the root
//! model in the limit.
//!
//! # Equations
//!
//! State y = [a, l_m, x, xdot] (activation, fibre length, oscillator position and velocity).
//!
//! ```text
//! l_mtu = l_tot + l_s - x,   v_mtu = -xdot           MTU length and velocity
//! l_T = l_mtu - l_m,         v_T = v_mtu - v_m       tendon length and velocity
//! lh = l_m / l0,   vh = v_m / (l0 eps0),   lt = l_T / l_s,   vh_T = v_T / (l0 eps0)
//! fT(lt) = c1 exp(kT (lt - c2)) - c3                 tendon force-length (De Groote 2016)
//! F = F0 (a FA(lh) FV(vh) + FP(lh))                  fibre force
//!   = F0 (fT(lt) + beta_T vh_T)                      tendon force (spring and damper)
//! da/dt    = (u - a (beta + u (1 - beta))) / tau_act
//! dl_m/dt  = v_m = l0 eps0 vh, vh the root of
//!            h(vh) = a FA FV(vh) + FP + beta_T vh - fT(lt) - beta_T v_mtu/(l0 eps0) = 0
//! m xddot  = F - k (x - x0) - b xdot
//! dW/dt    = F xdot                                  work done on the oscillator
//! ```
//!
//! The tendon curve is De Groote, Kinney, Rao & Fregly 2016 (Ann Biomed Eng 44:2922-2936,
//! supplement) with c1 = 0.2 and kT = 35 as published, and c2 = 1, c3 = 0.2 as OpenSim's
//! `DeGrooteFregly2016Muscle` takes them (its comments: the published c2 = 0.995, c3 = 0.25
//! give a negative force at zero strain; with c2 = 1 and c3 = c1 the curve passes through
//! (1, 0), zero force at the slack length). The strain at F = F0 is then ln((1 + c3)/c1)/kT = ln 6/kT: 5.12 %
//! for kT = 35 (OpenSim's default strain of 4.9 % is kT = ln 6/0.049 = 36.57).
//!
//! # The fibre velocity: a damped equilibrium
//!
//! Fibre and tendon are massless and in series, so they carry one force. Inverting the
//! force-velocity curve for the fibre velocity is singular where a FA FV'(vh) = 0 (a = 0 at
//! the start and in every off-phase's tail; FV is flat beyond |vh| = 1), which is why Millard
//! et al. 2013 (J Biomech Eng 135:021005) add a damper. Here the damper (beta_T, in units of
//! F0 per l0 eps0) is in parallel with the tendon spring (a Kelvin-Voigt tendon), not with
//! the fibre: h(vh) then has slope a FA FV' + beta_T >= beta_T > 0 (FV is non-decreasing), so
//! vh is unique and found by safeguarded Newton in a bracket from the bounds of FV, whatever
//! the activation; and the damper acts only on the tendon's stretch rate, which vanishes as
//! 1/kT when the tendon stiffens, so the stiff limit is the root model exactly (a fibre
//! damper would add beta F0 vh to the root model's force for every kT). It dissipates a
//! small part of the fibre's work (the tests measure it); the spring alone stores and
//! returns energy, so its net work over a steady cycle is zero.
//!
//! The state keeps the root model's three components plus the fibre length: the tendon
//! length is l_mtu - l_m, the fibre velocity an algebraic function of the state (option
//! (b) of Millard's family, with the damping moved to the tendon). No fibre mass, no
//! velocity state. The Jacobian follows from the implicit function theorem,
//! d vh / d y_j = -(dh/dy_j) / (dh/dvh).

use super::muscle::Muscle;
use super::param::{Domain, Param};
use super::system::MuscleOscillator;
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "series_elastic";

/// l_s / l0: the tendon's slack length as a multiple of the fibre's optimal length.
pub const SLACK_RATIO: Param = Param {
    name: "slack_ratio",
    symbol: "l_s/l0",
    key: "model.series_elastic.slack_ratio",
    units: "1",
    long_name: "tendon slack length over optimal fibre length, l_s/l0",
    domain: Domain::Positive,
};
/// kT: the tendon curve's exponential stiffness (dimensionless).
pub const K_T: Param = Param {
    name: "k_t",
    symbol: "kT",
    key: "model.series_elastic.k_t",
    units: "1",
    long_name: "tendon stiffness kT of fT = c1 exp(kT (lt - c2)) - c3",
    domain: Domain::Positive,
};
/// beta_T: the tendon damper's coefficient, in F0 per l0 eps0 (dimensionless).
pub const DAMPING: Param = Param {
    name: "damping",
    symbol: "beta_T",
    key: "model.series_elastic.damping",
    units: "1",
    long_name: "tendon damping beta_T (force F0 beta_T v_T/(l0 eps0))",
    domain: Domain::Positive,
};

/// The parameters of `[model.series_elastic]`.
pub const PARAMS: [Param; 3] = [SLACK_RATIO, K_T, DAMPING];

/// Their defaults: l_s = l0, kT = 35 (De Groote et al. 2016), beta_T = 0.1.
pub const DEFAULTS: [f64; 3] = [1.0, 35.0, 0.1];

/// c1 of the tendon curve (De Groote et al. 2016).
pub const TENDON_C1: f64 = 0.2;
/// c2 of the tendon curve (OpenSim's 1.0 for the published 0.995).
pub const TENDON_C2: f64 = 1.0;
/// c3 of the tendon curve (OpenSim's 0.2 for the published 0.25).
pub const TENDON_C3: f64 = 0.2;

const fn q(name: &'static str, units: &'static str, long_name: &'static str) -> Quantity {
    Quantity {
        name,
        units,
        long_name,
    }
}

/// The observables, in order: the root model's (of the fibre; F_m the force the MTU carries,
/// power the MTU's, F_m xdot), then the MTU's and the tendon's, and the power of each element
/// (positive: delivered). power = power_ce + power_pe + power_tendon + power_damper.
pub const OBSERVABLES: [Quantity; 21] = [
    q("a", "1", "muscle activation"),
    q("l_m", "m", "fibre length"),
    q("v_m", "m s-1", "fibre velocity (shortening < 0)"),
    q("F_m", "N", "MTU force (fibre force = tendon force)"),
    q("FA", "1", "active force-length factor of the fibre"),
    q("FV", "1", "force-velocity factor of the fibre"),
    q("FP", "1", "passive force-length factor of the fibre"),
    q(
        "power",
        "W",
        "power delivered by the MTU to the oscillator, F_m xdot",
    ),
    q("lh", "1", "normalised fibre length l_m/l0"),
    q("vh", "1", "normalised fibre velocity v_m/(l0 eps0)"),
    q("F_norm", "1", "normalised MTU force F_m/F0"),
    q("l_mtu", "m", "MTU length l_tot + l_s - x"),
    q("v_mtu", "m s-1", "MTU velocity -xdot (shortening < 0)"),
    q("lh_mtu", "1", "normalised MTU length l_mtu/l0"),
    q("vh_mtu", "1", "normalised MTU velocity v_mtu/(l0 eps0)"),
    q("l_T", "m", "tendon length l_mtu - l_m"),
    q("strain_T", "1", "tendon strain l_T/l_s - 1"),
    q(
        "power_ce",
        "W",
        "power delivered by the contractile element, -F0 a FA FV v_m",
    ),
    q(
        "power_pe",
        "W",
        "power delivered by the parallel elastic element, -F0 FP v_m",
    ),
    q(
        "power_tendon",
        "W",
        "power delivered by the tendon spring, -F0 fT v_T",
    ),
    q(
        "power_damper",
        "W",
        "power delivered by the tendon damper, -F0 beta_T vh_T v_T (<= 0)",
    ),
];

/// Index of `lh`, the fibre's normalised length, in [`OBSERVABLES`].
pub const LH: usize = super::index_of(&OBSERVABLES, "lh");
/// Index of `power_ce` in [`OBSERVABLES`].
pub const POWER_CE: usize = super::index_of(&OBSERVABLES, "power_ce");
/// Index of `power_pe` in [`OBSERVABLES`].
pub const POWER_PE: usize = super::index_of(&OBSERVABLES, "power_pe");
/// Index of `power_tendon` in [`OBSERVABLES`].
pub const POWER_TENDON: usize = super::index_of(&OBSERVABLES, "power_tendon");
/// Index of `power_damper` in [`OBSERVABLES`].
pub const POWER_DAMPER: usize = super::index_of(&OBSERVABLES, "power_damper");

/// The fibre and tendon at one state: the solved velocity and what the force is made of.
#[derive(Clone, Copy, Debug)]
pub struct Equilibrium {
    /// vh, the normalised fibre velocity.
    pub vh: f64,
    /// lh = l_m / l0.
    pub lh: f64,
    /// lt = l_T / l_s.
    pub lt: f64,
    /// The MTU's normalised velocity v_mtu / (l0 eps0).
    pub vh_mtu: f64,
    /// FA(lh) and its slope.
    pub fa: f64,
    /// dFA/dlh.
    pub dfa: f64,
    /// FV(vh).
    pub fv: f64,
    /// dFV/dvh.
    pub dfv: f64,
    /// FP(lh).
    pub fp: f64,
    /// dFP/dlh.
    pub dfp: f64,
    /// fT(lt).
    pub ft: f64,
    /// dfT/dlt.
    pub dft: f64,
    /// F / F0.
    pub f_norm: f64,
}

/// Derivatives of the equilibrium by (a, l_m, l_mtu, v_mtu) (units 1, m, m, m s-1).
#[derive(Clone, Copy, Debug)]
pub struct EquilibriumDerivatives {
    /// d(vh)/d(a, l_m, l_mtu, v_mtu).
    pub dvh: [f64; 4],
    /// d(F/F0)/d(a, l_m, l_mtu, v_mtu).
    pub df: [f64; 4],
}

/// The tendon (De Groote et al. 2016 curve, slack length, damper) and the fibre's damped
/// equilibrium with it, given the MTU's length and velocity: what `series_elastic` (the MTU
/// on the oscillator) and `prescribed_mtu` (the MTU's length prescribed) share.
#[derive(Clone, Debug)]
pub struct Tendon {
    /// l_s / l0.
    pub slack_ratio: f64,
    /// kT.
    pub k_t: f64,
    /// beta_T.
    pub damping: f64,
    /// l_s (m).
    pub l_s: f64,
    /// Bounds of FV (from its control points: a Bézier curve lies in their hull).
    fv_bounds: (f64, f64),
}

impl Tendon {
    /// The tendon of slack length `slack_ratio` l0, stiffness `k_t` and damping `damping` in
    /// series with `muscle`.
    pub fn new(
        muscle: &Muscle,
        slack_ratio: f64,
        k_t: f64,
        damping: f64,
    ) -> Result<Self, TendonError> {
        for (key, v) in [
            ("slack_ratio", slack_ratio),
            ("k_t", k_t),
            ("damping", damping),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(TendonError::NotPositive(key, v));
            }
        }
        let fv_bounds = muscle
            .curves
            .force_velocity()
            .points()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        Ok(Tendon {
            slack_ratio,
            k_t,
            damping,
            l_s: slack_ratio * muscle.geometry.l0,
            fv_bounds,
        })
    }

    /// The tendon curve fT(lt) and its slope, c1 exp(kT (lt - c2)) - c3.
    pub fn tendon_force(&self, lt: f64) -> (f64, f64) {
        let e = TENDON_C1 * (self.k_t * (lt - TENDON_C2)).exp();
        (e - TENDON_C3, self.k_t * e)
    }

    /// Normalised tendon length at which fT = f (f > -c3): the inverse of the curve.
    pub fn tendon_length_at(&self, f: f64) -> f64 {
        TENDON_C2 + ((f + TENDON_C3) / TENDON_C1).ln() / self.k_t
    }

    /// Solves h(vh) = a FA FV(vh) + FP + beta_T vh - fT(lt) - beta_T vh_mtu = 0 for the fibre
    /// velocity, the fibre at activation `a` and length `l_m` (m), the MTU at length `l_mtu`
    /// (m) and normalised velocity `vh_mtu`: safeguarded Newton inside the bracket that the
    /// bounds of FV give (h is increasing with slope >= beta_T).
    pub fn solve(&self, muscle: &Muscle, a: f64, l_m: f64, l_mtu: f64, vh_mtu: f64) -> Equilibrium {
        let g = &muscle.geometry;
        let curves = &muscle.curves;
        let lh = l_m / g.l0;
        let lt = (l_mtu - l_m) / self.l_s;
        let (fa, dfa) = curves.active_force_length().eval(lh);
        let (fp, dfp) = curves.passive_force_length().eval(lh);
        let (ft, dft) = self.tendon_force(lt);
        let beta = self.damping;
        let af = a * fa;
        // h(w) = af FV(w) + beta w - r.
        let r = ft - fp + beta * vh_mtu;
        let (p, q) = (af * self.fv_bounds.0, af * self.fv_bounds.1);
        let (mut lo, mut hi) = ((r - p.max(q)) / beta, (r - p.min(q)) / beta);
        // The rigid tendon's answer as the first guess.
        // max/min, not clamp: a non-finite bracket (a state the integrator tried far off)
        // must give a non-finite rhs for CVODE to reject, not a panic.
        let mut w = vh_mtu.max(lo).min(hi);
        let fv_curve = curves.force_velocity();
        let (mut fv, mut dfv) = fv_curve.eval(w);
        // h is a sigmoid (flat where FV is, steep at vh = 0), on which plain Newton can bounce
        // between the two flat tails, each step just inside the bracket, and crawl: 200 such
        // steps once returned a vh with h = 0.1 (a 1e-3 P* error on `prescribed_mtu`). So a
        // Newton step is taken only if it at most halves the last step (rtsafe's rule,
        // Numerical Recipes 9.4), else the bracket is bisected: the steps halve at least,
        // and any finite bracket is resolved within MAX_ITER.
        let mut last = hi - lo;
        let mut converged = false;
        for _ in 0..MAX_ITER {
            let h = af * fv + beta * w - r;
            if h == 0.0 {
                converged = true;
                break;
            }
            if h > 0.0 {
                hi = w;
            } else {
                lo = w;
            }
            let newton = h / (af * dfv + beta);
            let mut next = w - newton;
            if !(next > lo && next < hi && 2.0 * newton.abs() <= last) {
                next = 0.5 * (lo + hi);
            }
            let step = (next - w).abs();
            w = next;
            last = step;
            (fv, dfv) = fv_curve.eval(w);
            if step <= 4.0 * f64::EPSILON * w.abs().max(1e-3) || !(hi - lo > 0.0) {
                converged = true;
                break;
            }
        }
        if !converged {
            // Not a root: a non-finite rhs that CVODE rejects, never a wrong velocity.
            w = f64::NAN;
        }
        Equilibrium {
            vh: w,
            lh,
            lt,
            vh_mtu,
            fa,
            dfa,
            fv,
            dfv,
            fp,
            dfp,
            ft,
            dft,
            f_norm: ft + beta * (vh_mtu - w),
        }
    }

    /// d(vh)/d(a, l_m, l_mtu, v_mtu) and d(F/F0)/d(same) at a solved equilibrium, by the
    /// implicit function theorem: d vh = -(dh) / (dh/dvh).
    pub fn derivatives(&self, muscle: &Muscle, a: f64, s: &Equilibrium) -> EquilibriumDerivatives {
        let g = &muscle.geometry;
        let beta = self.damping;
        let dh_dw = a * s.fa * s.dfv + beta;
        // dlt/dl_m = -1/l_s, dlt/dl_mtu = 1/l_s; dvh_mtu/dv_mtu = 1/v_scale.
        let dh = [
            s.fa * s.fv,
            (a * s.dfa * s.fv + s.dfp) / g.l0 + s.dft / self.l_s,
            -(s.dft / self.l_s),
            -(beta / g.v_scale),
        ];
        let dvh = dh.map(|d| -d / dh_dw);
        // F/F0 = fT(lt) + beta (vh_mtu - vh).
        let df = [
            -beta * dvh[0],
            -s.dft / self.l_s - beta * dvh[1],
            s.dft / self.l_s - beta * dvh[2],
            beta / g.v_scale - beta * dvh[3],
        ];
        EquilibriumDerivatives { dvh, df }
    }

    /// The power (W) delivered by the contractile element, the parallel elastic element, the
    /// tendon spring and the tendon damper, fibre velocity `v_m` and MTU velocity `v_mtu`
    /// (m/s); they add up to -F v_mtu.
    pub fn element_powers(
        &self,
        muscle: &Muscle,
        a: f64,
        s: &Equilibrium,
        v_m: f64,
        v_mtu: f64,
    ) -> [f64; 4] {
        let g = &muscle.geometry;
        let v_t = v_mtu - v_m;
        [
            -g.f0 * a * s.fa * s.fv * v_m,
            -g.f0 * s.fp * v_m,
            -g.f0 * s.ft * v_t,
            -g.f0 * self.damping * (v_t / g.v_scale) * v_t,
        ]
    }

    /// The fibre length (m) in static equilibrium with the tendon, inactive (FP(lh) = fT(lt)),
    /// when the MTU spans `l_mtu` (m) and the fibre alone would be at `l_mtu - l_s` > 0: by
    /// bisection (FP is non-decreasing in lh, fT decreasing in l_m at fixed l_mtu).
    pub fn static_fibre_length(&self, muscle: &Muscle, l_mtu: f64) -> f64 {
        let l0 = muscle.geometry.l0;
        let fp = |l: f64| muscle.curves.passive_force_length().eval(l / l0).0;
        let g = |l: f64| fp(l) - self.tendon_force((l_mtu - l) / self.l_s).0;
        // At hi the tendon is slack (fT = 0 <= FP); at lo it carries FP(hi) >= FP(lo).
        let mut hi = l_mtu - self.l_s;
        let mut lo = l_mtu - self.l_s * self.tendon_length_at(fp(hi));
        if g(hi) <= 0.0 {
            return hi;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if !(mid > lo && mid < hi) {
                break;
            }
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Iterations of [`Tendon::solve`]: the steps at least halve, so a bracket of width W is
/// resolved to 4 eps 1e-3 within log2(W / 1e-18) iterations, 1100 for any finite W.
const MAX_ITER: usize = 1100;

/// The muscle-tendon unit on the root model's oscillator.
pub struct SeriesElastic {
    root: MuscleOscillator,
    tendon: Tendon,
    /// l_tot + l_s (m): the wall's distance from the oscillator's origin.
    span: f64,
    states: [StateVar; 4],
    roots: Vec<RootSpec>,
    lh_breaks: Vec<f64>,
    vh_breaks: Vec<f64>,
}

/// Why the model cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum TendonError {
    /// A parameter is not finite or not positive (the key, and the value).
    NotPositive(&'static str, f64),
}

impl std::fmt::Display for TendonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TendonError::NotPositive(k, v) => write!(
                f,
                "{}: {k} must be finite and > 0",
                super::param::fmt_value(*v)
            ),
        }
    }
}

/// The root functions of a fibre in series with a tendon: lh at the length curves'
/// breakpoints, vh at the force-velocity curve's, then `turn` (the MTU's turn, last).
/// Returns the specs and the breakpoints (lh, vh).
pub fn fibre_roots(muscle: &Muscle, turn: &str) -> (Vec<RootSpec>, Vec<f64>, Vec<f64>) {
    let c = &muscle.curves;
    let lengths = c.length_breakpoints();
    let lh_breaks: Vec<f64> = lengths.iter().map(|(b, _)| *b).collect();
    let mut roots: Vec<RootSpec> = lengths
        .iter()
        .map(|(b, curve)| RootSpec {
            name: format!("lh = {b} ({curve}, fibre)"),
            turn: false,
        })
        .collect();
    let vh_breaks = c.force_velocity().breakpoints();
    for b in &vh_breaks {
        roots.push(RootSpec {
            name: format!("vh = {b} ({}, fibre)", c.force_velocity().name()),
            turn: false,
        });
    }
    roots.push(RootSpec {
        name: turn.into(),
        turn: true,
    });
    (roots, lh_breaks, vh_breaks)
}

impl SeriesElastic {
    /// The tendon of slack length `slack_ratio` l0, stiffness `k_t` and damping `damping`
    /// in series with `root`'s muscle, on `root`'s oscillator.
    pub fn new(
        root: MuscleOscillator,
        slack_ratio: f64,
        k_t: f64,
        damping: f64,
    ) -> Result<Self, TendonError> {
        let tendon = Tendon::new(&root.muscle, slack_ratio, k_t, damping)?;
        let g = root.muscle.geometry;
        let sv = |name, units, long_name, scale| StateVar {
            quantity: q(name, units, long_name),
            scale,
        };
        let states = [
            sv("a", "1", "muscle activation", 1.0),
            sv("l_m", "m", "fibre length", g.l0),
            sv("x", "m", "oscillator position", g.l0),
            sv("xdot", "m s-1", "oscillator velocity", g.v_scale),
        ];
        let (roots, lh_breaks, vh_breaks) =
            fibre_roots(&root.muscle, "v_mtu = 0 (turn of the MTU)");
        Ok(SeriesElastic {
            span: g.l_tot + tendon.l_s,
            root,
            tendon,
            states,
            roots,
            lh_breaks,
            vh_breaks,
        })
    }

    /// The root model it extends.
    pub fn root(&self) -> &MuscleOscillator {
        &self.root
    }

    /// The tendon.
    pub fn tendon(&self) -> &Tendon {
        &self.tendon
    }

    /// The tendon's slack length l_s (m).
    pub fn slack_length(&self) -> f64 {
        self.tendon.l_s
    }

    /// The tendon curve fT(lt) and its slope, c1 exp(kT (lt - c2)) - c3.
    pub fn tendon_force(&self, lt: f64) -> (f64, f64) {
        self.tendon.tendon_force(lt)
    }

    /// Normalised tendon length at which fT = f (f > -c3): the inverse of the curve.
    pub fn tendon_length_at(&self, f: f64) -> f64 {
        self.tendon.tendon_length_at(f)
    }

    fn muscle(&self) -> &Muscle {
        &self.root.muscle
    }

    /// The fibre velocity at state y: the MTU spans l_tot + l_s - x at velocity -xdot.
    fn solve(&self, y: &[f64]) -> Equilibrium {
        let g = &self.muscle().geometry;
        let vh_mtu = -y[3] / g.v_scale;
        self.tendon
            .solve(self.muscle(), y[0], y[1], self.span - y[2], vh_mtu)
    }

    /// d(vh)/dy and d(F/F0)/dy at a solved state (dl_mtu/dx = dv_mtu/dxdot = -1).
    fn derivatives(&self, y: &[f64], s: &Equilibrium) -> ([f64; 4], [f64; 4]) {
        let d = self.tendon.derivatives(self.muscle(), y[0], s);
        let to_state = |v: [f64; 4]| [v[0], v[1], -v[2], -v[3]];
        (to_state(d.dvh), to_state(d.df))
    }

    /// The tendon's static normalised length when the fibre rests at l0, inactive.
    fn static_tendon_length(&self) -> f64 {
        let (fp, _) = self.muscle().curves.passive_force_length().eval(1.0);
        self.tendon_length_at(fp)
    }
}

impl Model for SeriesElastic {
    fn states(&self) -> &[StateVar] {
        &self.states
    }

    fn initial_state(&self) -> Vec<f64> {
        let g = &self.muscle().geometry;
        let l_t = self.tendon.l_s * self.static_tendon_length();
        vec![0.0, g.l0, self.span - g.l0 - l_t, 0.0]
    }

    fn initial_state_description(&self) -> String {
        "a = 0, fibre at l0, tendon at its static length under FP(1) (its slack length when FP(1) = 0, so x = l_tot - l0 as in the root model), at rest, at t = 0, the start of an on-phase".into()
    }

    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let s = self.solve(y);
        let g = &self.muscle().geometry;
        let o = &self.root.oscillator;
        ydot[0] = self.muscle().activation.rate(y[0], u);
        ydot[1] = g.v_scale * s.vh;
        ydot[2] = y[3];
        ydot[3] = (g.f0 * s.f_norm - o.k * (y[2] - o.x0) - o.b * y[3]) / o.m;
    }

    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let s = self.solve(y);
        let (dw, df) = self.derivatives(y, &s);
        let g = &self.muscle().geometry;
        let o = &self.root.oscillator;
        jac[(0, 0)] = self.muscle().activation.d_rate_da(u);
        for j in 0..4 {
            jac[(1, j)] = g.v_scale * dw[j];
            jac[(3, j)] = g.f0 * df[j] / o.m;
        }
        jac[(2, 3)] = 1.0;
        jac[(3, 2)] -= o.k / o.m;
        jac[(3, 3)] -= o.b / o.m;
    }

    fn power(&self, y: &[f64], _u: f64) -> f64 {
        self.muscle().geometry.f0 * self.solve(y).f_norm * y[3]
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

    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        let s = self.solve(y);
        let mut k = 0;
        for b in &self.lh_breaks {
            g[k] = s.lh - b;
            k += 1;
        }
        for b in &self.vh_breaks {
            g[k] = s.vh - b;
            k += 1;
        }
        g[k] = s.vh_mtu;
    }

    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }

    fn observe(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let s = self.solve(y);
        let g = &self.muscle().geometry;
        let f = g.f0 * s.f_norm;
        let v_m = g.v_scale * s.vh;
        let l_mtu = self.span - y[2];
        let v_mtu = -y[3];
        let [ce, pe, tendon, damper] =
            self.tendon
                .element_powers(self.muscle(), y[0], &s, v_m, v_mtu);
        let vals = [
            y[0],
            y[1],
            v_m,
            f,
            s.fa,
            s.fv,
            s.fp,
            f * y[3],
            s.lh,
            s.vh,
            s.f_norm,
            l_mtu,
            v_mtu,
            l_mtu / g.l0,
            s.vh_mtu,
            self.tendon.l_s * s.lt,
            s.lt - 1.0,
            ce,
            pe,
            tendon,
            damper,
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }

    /// The fibre, not the MTU of the work loop: the tendon can hold the unit long while the
    /// fibre goes through zero.
    fn shortest_length(&self) -> Option<usize> {
        Some(LH)
    }

    fn work_loop(&self) -> WorkLoopAxes {
        const AXES: WorkLoopAxes = WorkLoopAxes {
            length: super::index_of(&OBSERVABLES, "lh_mtu"),
            velocity: super::index_of(&OBSERVABLES, "vh_mtu"),
            force: super::index_of(&OBSERVABLES, "F_norm"),
        };
        AXES
    }

    fn name(&self) -> &'static str {
        NAME
    }

    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut p = self.root.parameters();
        p.extend([
            (SLACK_RATIO, self.tendon.slack_ratio),
            (K_T, self.tendon.k_t),
            (DAMPING, self.tendon.damping),
        ]);
        p
    }

    fn derived(&self) -> Vec<(Quantity, f64)> {
        let mut d = self.root.derived();
        d.extend([
            (
                q("l_s", "m", "tendon slack length l_s = slack_ratio l0"),
                self.tendon.l_s,
            ),
            (
                q(
                    "l_span",
                    "m",
                    "distance of the fixed end from the oscillator's origin, l_tot + l_s",
                ),
                self.span,
            ),
            (
                q(
                    "tendon_strain_at_f0",
                    "1",
                    "tendon strain at F = F0, ln((1 + c3)/c1)/kT",
                ),
                self.tendon_length_at(1.0) - 1.0,
            ),
            (
                q(
                    "tendon_stiffness_at_f0",
                    "N m-1",
                    "tendon stiffness dF/dl_T at F = F0, F0 kT (1 + c3)/l_s",
                ),
                self.muscle().geometry.f0 * self.tendon.k_t * (1.0 + TENDON_C3) / self.tendon.l_s,
            ),
        ]);
        d
    }

    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.root.curves()
    }

    fn sensitivity_params(&self) -> &[Param] {
        self.root.sensitivity_params()
    }

    fn d_rhs_d_u(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let act = &self.muscle().activation;
        out[0] = (1.0 - y[0] * (1.0 - act.beta)) / act.tau_act;
    }

    /// xddot = F/m - w^2 (x - x0) - 2 w xdot with w = 2 pi c1 f_d, m proportional to c2 and
    /// x0 = c3 l0, as in the root model (F does not depend on them). k indexes
    /// [c1, c2, c3, f_d].
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let Some(c) = self.root.coefficients else {
            return;
        };
        let o = &self.root.oscillator;
        let w = o.omega_n();
        let d_dw = -2.0 * w * (y[2] - o.x0) - 2.0 * y[3];
        let two_pi = 2.0 * std::f64::consts::PI;
        out[3] = match k {
            0 => d_dw * two_pi * c.f_d,
            1 => -self.muscle().geometry.f0 * self.solve(y).f_norm / (o.m * c.c2),
            2 => w * w * self.muscle().geometry.l0,
            3 => d_dw * two_pi * c.c1,
            _ => 0.0,
        };
    }

    /// power = F xdot.
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let s = self.solve(y);
        let (_, df) = self.derivatives(y, &s);
        let f0 = self.muscle().geometry.f0;
        for j in 0..4 {
            out[j] = f0 * df[j] * y[3];
        }
        out[3] += f0 * s.f_norm;
    }
}
