//! Pseudo-arclength continuation of the steady cycle in one parameter p.
//!
//! The steady cycle is the fixed point y0 of the period map P(y0; p) at cycle start, so the
//! branch is the solution curve of G(y0, p) = P(y0; p) - y0 = 0. In the scaled unknowns
//! X = (y0_i / s_i, p / p_s) (s_i each state's natural scale, p_s = |p_to - p_from|, so that
//! the whole requested range is 1) the Jacobian is [M - I | dP/dp], with the monodromy M
//! from the period map's forward sensitivities, and dP/dp either from its parameter
//! sensitivities (a parameter of [`gradient_params`], the edge terms for D, f, f_p and w included)
//! or from a central difference of P in p ([`Derivative`]).
//!
//! - Predictor: X + ds t, t the unit tangent (the null vector of the Jacobian, oriented as the
//!   previous one).
//! - Corrector: Newton on the bordered system [G; t.(X - X_pred)] = 0 (n + 1 unknowns), to
//!   max_i |G_i| / s_i < `steady_tol` (the steady-state test of shooting).
//! - Step size: grows by 1.5 after at most 2 Newton iterations, halves after 5 or more,
//!   halves and retries after a failure or a turn of the tangent by more than ~25 degrees,
//!   up to `max_step`.
//! - Special points, detected from test functions at consecutive points and refined by
//!   regula falsi (Illinois) on the arclength s of the step (bisection for the integer
//!   one), each refined point a converged point of the branch:
//!   - fold: the p-component of the tangent, dp/ds;
//!   - extremum of P*: dP*/ds = grad P* . t (dP*/dp = 0 where dp/ds is not);
//!   - period doubling: det(M + I) (a real multiplier crosses -1);
//!   - torus (Neimark-Sacker): the product of |mu|^2 - 1 over the complex pairs, while their
//!     number stays the same (a pair crosses the unit circle);
//!   - grazing: the number of located root crossings (curve breakpoints, turns) per period
//!     changes (bisection on that count).
//!
//! The refinement stops when the bracket's span in p, p_s (s_hi - s_lo) max |dp/ds|, is below
//! `refine_tol` max(1, |p|).

use super::excitation::FREQUENCY;
use super::period_map::{gradient_params, period_map_with, ParamSens, PeriodMap};
use super::settings::Settings;
use super::shooting::{floquet_multipliers, shoot, ShootingOptions};
use crate::error::{Error, NumericalError};
use crate::model::{Model, Param};
use nalgebra::{DMatrix, DVector};

/// The corrector's reason when a converged point's orbit leaves the model's domain (an
/// element through zero length): the branch ends there, as at its parameter's domain.
const LEAVES_THE_MODEL: &str = "the orbit leaves the model's domain";

/// The model and settings at one parameter value, with what the gradient differentiates by.
pub struct Member {
    /// The model at p.
    pub model: Box<dyn Model>,
    /// Its settings (the excitation at p when p is one of the excitation's).
    pub settings: Settings,
    /// The parameter sensitivities' options (f_d following f with `oscillator.retune`).
    pub sens: ParamSens,
}

/// A one-parameter family of configurations: the model rebuilt at each value of p through
/// the typed setter (no text parsed).
pub trait Family {
    /// The parameter.
    fn param(&self) -> Param;
    /// The member at p; an error when p is not allowed.
    fn at(&self, p: f64) -> Result<Member, Error>;
}

/// How dG/dp (and dP*/dp at fixed y0) is computed.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Derivative {
    /// The period map's forward sensitivity for parameter `index` of [`gradient_params`].
    Sensitivity {
        /// Index into [`gradient_params`].
        index: usize,
    },
    /// A central difference of the period map in p, step `rel_step` |p| (`rel_step` p_s when
    /// p = 0); one-sided (second order) where p - h or p + h is outside the domain.
    FiniteDifference {
        /// The step relative to |p|.
        rel_step: f64,
    },
}

impl Derivative {
    /// One line: what is used.
    pub fn describe(&self) -> String {
        match self {
            Derivative::Sensitivity { .. } => {
                "CVODES forward sensitivities of the period map (edge terms for D and f)".into()
            }
            Derivative::FiniteDifference { rel_step } => format!(
                "central finite difference of the period map in p, step {rel_step:e} |p| (one-sided, second order, at a domain boundary)"
            ),
        }
    }
}

/// Continuation options.
#[derive(Clone, Copy, Debug)]
pub struct ContinuationOptions {
    /// The end value of p.
    pub to: f64,
    /// First step, in scaled arclength (the whole range of p is 1).
    pub step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Smallest step: below it the continuation fails.
    pub min_step: f64,
    /// Branch points at most.
    pub max_points: usize,
    /// Newton iterations per corrector at most.
    pub max_newton: u32,
    /// Relative step of the finite difference (when it is used).
    pub fd_rel_step: f64,
    /// Special points are refined until p is known to `refine_tol` max(1, |p|).
    pub refine_tol: f64,
}

impl ContinuationOptions {
    /// Defaults for a continuation to `to`.
    pub fn new(to: f64) -> Self {
        ContinuationOptions {
            to,
            step: 0.02,
            max_step: 0.05,
            min_step: 1e-7,
            max_points: 1000,
            max_newton: 8,
            fd_rel_step: 1e-4,
            refine_tol: 1e-8,
        }
    }
}

/// What a branch point is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// An ordinary point.
    Regular = 0,
    /// The first point, at the config's value.
    Start = 1,
    /// The last point, at `--to`.
    End = 2,
    /// A fold (limit point): dp/ds = 0.
    Fold = 3,
    /// A real multiplier at -1.
    PeriodDoubling = 4,
    /// A complex pair of multipliers on the unit circle.
    Torus = 5,
    /// The number of root crossings per period changes.
    Grazing = 6,
    /// An extremum of P* along the branch: dP*/ds = 0.
    Extremum = 7,
}

/// The kinds, in code order, for flag_meanings.
pub const POINT_KINDS: [&str; 8] = [
    "regular",
    "start",
    "end",
    "fold",
    "period_doubling",
    "torus",
    "grazing",
    "extremum",
];

impl PointKind {
    /// The kind's name.
    pub fn name(self) -> &'static str {
        POINT_KINDS[self as usize]
    }
}

/// One converged point of the branch.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BranchPoint {
    /// The parameter.
    pub p: f64,
    /// P* (W/kg).
    pub p_star: f64,
    /// W per cycle (J).
    pub work: f64,
    /// The cycle-start state y0 (the fixed point).
    pub state: Vec<f64>,
    /// Floquet multipliers (eigenvalues of M on the solved components), (re, im), largest
    /// modulus first.
    pub multipliers: Vec<(f64, f64)>,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// dP*/dp along the branch (the total derivative; infinite at a fold).
    pub dp_star_dp: f64,
    /// dp/ds (scaled arclength; the tangent's p-component times p_s).
    pub dp_ds: f64,
    /// dP*/ds.
    pub dp_star_ds: f64,
    /// Located root crossings in the period.
    pub crossings: u64,
    /// Scaled residual max_i |G_i| / s_i.
    pub residual: f64,
    /// Newton iterations of its corrector.
    pub newton_iterations: u32,
    /// What it is.
    pub kind: PointKind,
}

/// A located special point.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SpecialPoint {
    /// What it is.
    pub kind: PointKind,
    /// Index of its point in [`Branch::points`].
    pub point: usize,
    /// p there.
    pub p: f64,
    /// The bracket's span in p when the refinement stopped.
    pub p_uncertainty: f64,
    /// Reached `refine_tol`.
    pub refined: bool,
    /// P* there (W/kg).
    pub p_star: f64,
    /// The test function's value there.
    pub test: f64,
    /// Correctors run to refine it.
    pub iterations: u32,
}

/// The computed branch.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Branch {
    /// The parameter.
    pub param: Param,
    /// How dG/dp was computed.
    pub derivative: Derivative,
    /// Points, in arclength order.
    pub points: Vec<BranchPoint>,
    /// Special points, in arclength order.
    pub special: Vec<SpecialPoint>,
    /// The branch reached `to`.
    pub reached: bool,
    /// Why it stopped.
    pub stop_reason: String,
    /// How the start was found (shooting, or the announced cycling fallback).
    pub start: String,
    /// The start needed the cycling fallback (Newton shooting failed from the initial
    /// state).
    pub start_fallback: bool,
    /// Period maps integrated.
    pub period_maps: u64,
}

/// Everything known at one evaluated X.
#[derive(Clone)]
struct Eval {
    x: DVector<f64>,
    p: f64,
    y: Vec<f64>,
    /// Scaled residual on the free components.
    g: DVector<f64>,
    norm: f64,
    /// [M - I | dP/dp], scaled, m x (m + 1).
    jac: DMatrix<f64>,
    /// grad of P* by X.
    grad_p_star: DVector<f64>,
    p_star: f64,
    work: f64,
    multipliers: Vec<(f64, f64)>,
    crossings: u64,
    /// Where the period from `y` left the model's domain ([`PeriodMap::outside_domain`]).
    outside_domain: Option<String>,
}

/// A converged point with its tangent and test functions.
#[derive(Clone)]
struct Point {
    e: Eval,
    t: DVector<f64>,
    iterations: u32,
}

impl Point {
    fn dp_ds(&self) -> f64 {
        self.t[self.t.len() - 1]
    }
    fn dp_star_ds(&self) -> f64 {
        self.e.grad_p_star.dot(&self.t)
    }
    fn det_pd(&self) -> f64 {
        // det(M + I) = prod (mu + 1): complex pairs contribute |mu + 1|^2 > 0.
        let mut d = 1.0;
        let mut i = 0;
        let mu = &self.e.multipliers;
        while i < mu.len() {
            let (re, im) = mu[i];
            if im != 0.0 {
                d *= (re + 1.0).powi(2) + im * im;
                i += 2;
            } else {
                d *= re + 1.0;
                i += 1;
            }
        }
        d
    }
    fn complex_pairs(&self) -> usize {
        self.e.multipliers.iter().filter(|m| m.1 > 0.0).count()
    }
    fn ns_test(&self) -> f64 {
        self.e
            .multipliers
            .iter()
            .filter(|m| m.1 > 0.0)
            .map(|m| m.0 * m.0 + m.1 * m.1 - 1.0)
            .product()
    }
}

struct Engine<'a, F: Family + ?Sized> {
    family: &'a F,
    derivative: Derivative,
    opts: ContinuationOptions,
    tol: f64,
    /// Scales of the solved (free) components, and their indices.
    scales: Vec<f64>,
    free: Vec<usize>,
    p_scale: f64,
    period_maps: u64,
}

fn solve(a: DMatrix<f64>, b: DVector<f64>) -> Option<DVector<f64>> {
    a.lu().solve(&b).filter(|x| x.iter().all(|v| v.is_finite()))
}

impl<F: Family + ?Sized> Engine<'_, F> {
    fn m(&self) -> usize {
        self.free.len()
    }

    fn x_of(&self, y: &[f64], p: f64) -> DVector<f64> {
        let m = self.m();
        DVector::from_fn(m + 1, |i, _| {
            if i < m {
                y[self.free[i]] / self.scales[i]
            } else {
                p / self.p_scale
            }
        })
    }

    fn p_of(&self, x: &DVector<f64>) -> f64 {
        x[self.m()] * self.p_scale
    }

    fn member(&mut self, p: f64) -> Result<Member, Error> {
        let param = self.family.param();
        if !param.domain.contains(p) {
            return Err(NumericalError::ContinuationFailed {
                key: param.key.to_string(),
                value: p,
                reason: format!("the branch leaves the domain ({})", param.domain.describe()),
            }
            .into());
        }
        self.family.at(p)
    }

    /// The full state for X at member `mb` (held components at their start values).
    fn state(&self, mb: &Member, x: &DVector<f64>) -> Vec<f64> {
        let mut y = mb.model.initial_state();
        for (k, &i) in self.free.iter().enumerate() {
            y[i] = x[k] * self.scales[k];
        }
        y
    }

    fn pmap(&mut self, mb: &Member, y: &[f64], params: bool) -> Result<PeriodMap, Error> {
        self.period_maps += 1;
        let ps = params.then_some(&mb.sens);
        period_map_with(&*mb.model, &mb.settings, y, ps, true)
    }

    fn eval(&mut self, x: &DVector<f64>) -> Result<Eval, Error> {
        let p = self.p_of(x);
        let mb = self.member(p)?;
        let y = self.state(&mb, x);
        let m = self.m();
        let f = mb.settings.wave.frequency;
        let mass = mb.model.muscle_mass();
        let (pm, dy_dp, dps_dp) = match self.derivative {
            Derivative::Sensitivity { index } => {
                let pm = self.pmap(&mb, &y, true)?;
                let dy: Vec<f64> = (0..y.len()).map(|i| pm.dy_dtheta[(i, index)]).collect();
                let mut d = f * pm.dw_dtheta[index] / mass;
                let names = gradient_params(&*mb.model, &mb.settings.wave);
                if names[index] == FREQUENCY {
                    d += pm.work / mass;
                }
                if index < mb.model.sensitivity_params().len() {
                    let dm = mb.model.d_muscle_mass_d_param(index);
                    d -= f * pm.work / mass * dm / mass;
                }
                (pm, dy, d)
            }
            Derivative::FiniteDifference { rel_step } => {
                let pm = self.pmap(&mb, &y, false)?;
                let h = if p != 0.0 {
                    rel_step * p.abs()
                } else {
                    rel_step * self.p_scale
                };
                let dom = self.family.param().domain;
                let side = |s: &mut Self, q: f64| -> Result<(Vec<f64>, f64), Error> {
                    let mq = s.member(q)?;
                    let xq = {
                        let mut xq = x.clone();
                        xq[m] = q / s.p_scale;
                        xq
                    };
                    let yq = s.state(&mq, &xq);
                    s.period_maps += 1;
                    let r = period_map_with(&*mq.model, &mq.settings, &yq, None, false)?;
                    let psq = mq.settings.wave.frequency * r.work / mq.model.muscle_mass();
                    Ok((r.y_end, psq))
                };
                let p0 = (pm.y_end.clone(), f * pm.work / mass);
                let (dy, d) = if dom.contains(p - h) && dom.contains(p + h) {
                    let (a, pa) = side(self, p + h)?;
                    let (b, pb) = side(self, p - h)?;
                    let dy = a.iter().zip(&b).map(|(u, v)| (u - v) / (2.0 * h)).collect();
                    (dy, (pa - pb) / (2.0 * h))
                } else {
                    // One-sided, second order, into the domain.
                    let sgn = if dom.contains(p + h) { 1.0 } else { -1.0 };
                    let (a, pa) = side(self, p + sgn * h)?;
                    let (b, pb) = side(self, p + 2.0 * sgn * h)?;
                    let dy = (0..a.len())
                        .map(|i| sgn * (-3.0 * p0.0[i] + 4.0 * a[i] - b[i]) / (2.0 * h))
                        .collect();
                    (dy, sgn * (-3.0 * p0.1 + 4.0 * pa - pb) / (2.0 * h))
                };
                (pm, dy, d)
            }
        };
        let p_star = f * pm.work / mass;
        let g = DVector::from_fn(m, |k, _| {
            let i = self.free[k];
            (pm.y_end[i] - y[i]) / self.scales[k]
        });
        let norm = g.amax();
        let jac = DMatrix::from_fn(m, m + 1, |r, c| {
            let i = self.free[r];
            if c < m {
                let j = self.free[c];
                pm.dy_dy0[(i, j)] * self.scales[c] / self.scales[r] - if r == c { 1.0 } else { 0.0 }
            } else {
                dy_dp[i] * self.p_scale / self.scales[r]
            }
        });
        let grad_p_star = DVector::from_fn(m + 1, |k, _| {
            if k < m {
                f * pm.dw_dy0[self.free[k]] / mass * self.scales[k]
            } else {
                dps_dp * self.p_scale
            }
        });
        let mf = DMatrix::from_fn(m, m, |r, c| pm.dy_dy0[(self.free[r], self.free[c])]);
        Ok(Eval {
            x: x.clone(),
            p,
            y,
            g,
            norm,
            jac,
            grad_p_star,
            p_star,
            work: pm.work,
            multipliers: floquet_multipliers(&mf),
            crossings: pm.root_restarts,
            outside_domain: pm.outside_domain,
        })
    }

    /// Newton on [G(X); c.(X - x_ref) - c0] = 0 from `x`. Ok((converged eval, iterations)).
    fn correct(
        &mut self,
        x: DVector<f64>,
        c: &DVector<f64>,
        x_ref: &DVector<f64>,
        c0: f64,
    ) -> Result<(Eval, u32), String> {
        let m = self.m();
        let mut x = x;
        for it in 0..=self.opts.max_newton {
            let e = self.eval(&x).map_err(|e| e.render())?;
            let h = c.dot(&(&x - x_ref)) - c0;
            if !e.norm.is_finite() {
                return Err("the residual is not finite".into());
            }
            if e.norm < self.tol && h.abs() < 1e-12 {
                // Its iterates may pass outside the model's domain; the point may not.
                if let Some(why) = &e.outside_domain {
                    return Err(format!("{LEAVES_THE_MODEL}: {why}"));
                }
                return Ok((e, it));
            }
            if it == self.opts.max_newton {
                return Err(format!(
                    "no convergence in {} Newton iterations (residual {:.3e}, tolerance {:.1e})",
                    self.opts.max_newton, e.norm, self.tol
                ));
            }
            let mut a = DMatrix::zeros(m + 1, m + 1);
            a.view_mut((0, 0), (m, m + 1)).copy_from(&e.jac);
            for j in 0..=m {
                a[(m, j)] = c[j];
            }
            let mut rhs = DVector::zeros(m + 1);
            for i in 0..m {
                rhs[i] = -e.g[i];
            }
            rhs[m] = -h;
            let Some(dx) = solve(a, rhs) else {
                return Err("the bordered Jacobian is singular".into());
            };
            x += dx;
        }
        unreachable!("the loop returns")
    }

    /// The unit tangent at `e`, oriented along `prev` (prev.t > 0).
    fn tangent(&self, e: &Eval, prev: &DVector<f64>) -> Result<DVector<f64>, String> {
        let m = self.m();
        let mut a = DMatrix::zeros(m + 1, m + 1);
        a.view_mut((0, 0), (m, m + 1)).copy_from(&e.jac);
        for j in 0..=m {
            a[(m, j)] = prev[j];
        }
        let mut rhs = DVector::zeros(m + 1);
        rhs[m] = 1.0;
        let t = solve(a, rhs).ok_or("the tangent's bordered system is singular")?;
        Ok(t.normalize())
    }

    fn point(&self, e: Eval, prev_t: &DVector<f64>, iterations: u32) -> Result<Point, String> {
        let t = self.tangent(&e, prev_t)?;
        Ok(Point { e, t, iterations })
    }

    /// The point at arclength s from `a` along its tangent.
    fn at_arclength(&mut self, a: &Point, s: f64) -> Result<Point, String> {
        let xp = &a.e.x + &a.t * s;
        let (e, it) = self.correct(xp, &a.t.clone(), &a.e.x.clone(), s)?;
        self.point(e, &a.t, it)
    }

    fn fail(&self, p: f64, reason: String) -> Error {
        NumericalError::ContinuationFailed {
            key: self.family.param().key.to_string(),
            value: p,
            reason,
        }
        .into()
    }

    fn p_span(&self, lo: &Point, hi: &Point, ds: f64) -> f64 {
        self.p_scale * ds.abs() * lo.dp_ds().abs().max(hi.dp_ds().abs())
    }

    /// Refines a sign change of `test` (or, `integer`, a change of its value) between `a`
    /// (s = 0) and `b` (s = ds).
    fn refine(
        &mut self,
        a: &Point,
        b: &Point,
        ds: f64,
        test: &dyn Fn(&Point) -> f64,
        integer: bool,
    ) -> (Point, f64, f64, bool, u32) {
        let (mut lo, mut hi) = (a.clone(), b.clone());
        let (mut s_lo, mut s_hi) = (0.0, ds);
        let (mut f_lo, mut f_hi) = (test(a), test(b));
        let mut side = 0i32;
        let mut iterations = 0;
        let mut best = b.clone();
        let mut best_abs = f_hi.abs();
        if f_lo.abs() < best_abs && !integer {
            best = a.clone();
            best_abs = f_lo.abs();
        }
        loop {
            let span = self.p_span(&lo, &hi, s_hi - s_lo);
            let tol = self.opts.refine_tol * best.e.p.abs().max(1.0);
            if span < tol {
                let v = test(&best);
                return (best, v, span, true, iterations);
            }
            if iterations >= 60 || s_hi - s_lo <= 1e-15 * ds.abs() {
                let v = test(&best);
                return (best, v, span, false, iterations);
            }
            let s = if integer {
                0.5 * (s_lo + s_hi)
            } else {
                let s = s_hi - f_hi * (s_hi - s_lo) / (f_hi - f_lo);
                if s.is_finite() && s > s_lo && s < s_hi {
                    s
                } else {
                    0.5 * (s_lo + s_hi)
                }
            };
            iterations += 1;
            let Ok(q) = self.at_arclength(a, s) else {
                let span = self.p_span(&lo, &hi, s_hi - s_lo);
                let v = test(&best);
                return (best, v, span, false, iterations);
            };
            let fq = test(&q);
            let same_as_lo = if integer {
                fq == f_lo
            } else {
                (fq > 0.0) == (f_lo > 0.0)
            };
            if !integer && fq.abs() < best_abs {
                best = q.clone();
                best_abs = fq.abs();
            }
            if same_as_lo {
                lo = q;
                s_lo = s;
                f_lo = fq;
                // Illinois: halve the stale end's value (not for a count, compared exactly).
                if side == -1 && !integer {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                if integer {
                    best = q.clone();
                }
                hi = q;
                s_hi = s;
                f_hi = fq;
                if side == 1 && !integer {
                    f_lo *= 0.5;
                }
                side = 1;
            }
        }
    }

    fn to_branch_point(&self, q: &Point, kind: PointKind) -> BranchPoint {
        let dp_ds = q.dp_ds() * self.p_scale;
        let dps = q.dp_star_ds();
        BranchPoint {
            p: q.e.p,
            p_star: q.e.p_star,
            work: q.e.work,
            state: q.e.y.clone(),
            multipliers: q.e.multipliers.clone(),
            stable: q.e.multipliers.iter().all(|(a, b)| a.hypot(*b) < 1.0),
            dp_star_dp: dps / dp_ds,
            dp_ds,
            dp_star_ds: dps,
            crossings: q.e.crossings,
            residual: q.e.norm,
            newton_iterations: q.iterations,
            kind,
        }
    }
}

/// Follows the steady cycle of `family` from its value `from` to `opts.to`.
pub fn continuation<F: Family + ?Sized>(
    family: &F,
    from: f64,
    opts: &ContinuationOptions,
) -> Result<Branch, Error> {
    let param = family.param();
    let mb0 = family.at(from)?;
    let model = &*mb0.model;
    let clock = model.clock_states();
    let free = model.solved_states();
    let scales: Vec<f64> = free.iter().map(|&i| model.states()[i].scale).collect();
    let grad = gradient_params(model, &mb0.settings.wave);
    // A drive's clock runs at f, a dependence the period map's f-sensitivity holds only when
    // the model gives it (Model::depends_on_frequency).
    let f_sensitivity = clock.is_empty() || model.depends_on_frequency();
    let derivative = match grad.iter().position(|p| *p == param) {
        Some(index) if param != FREQUENCY || f_sensitivity => Derivative::Sensitivity { index },
        _ => Derivative::FiniteDifference {
            rel_step: opts.fd_rel_step,
        },
    };
    let tol = mb0.settings.steady_tol;
    let mut eng = Engine {
        family,
        derivative,
        opts: *opts,
        tol,
        scales,
        free,
        p_scale: (opts.to - from).abs(),
        period_maps: 0,
    };

    // The start: Newton shooting from the initial state, or cycling, announced.
    let shoot_opts = ShootingOptions::new(tol);
    let y_init = model.initial_state();
    let mut sh = shoot(model, &mb0.settings, &y_init, &shoot_opts);
    eng.period_maps += u64::from(sh.periods);
    let (start, start_fallback) = if sh.converged() {
        (
            format!(
                "Newton shooting from {} ({} periods)",
                model.initial_state_description(),
                sh.periods
            ),
            false,
        )
    } else {
        let failed = sh.outcome.to_string();
        let mut cyc = mb0.settings.clone();
        cyc.periodic = super::settings::Periodic::Cycling;
        let run =
            super::cycling::simulate_from(model, &cyc, &y_init, model.initial_state_description())?;
        if !run.steady {
            return Err(eng.fail(
                from,
                format!(
                    "no start: Newton shooting failed ({failed}) and cycling did not become steady"
                ),
            ));
        }
        sh = shoot(model, &mb0.settings, &run.last().state_start, &shoot_opts);
        eng.period_maps += u64::from(sh.periods);
        if !sh.converged() {
            return Err(eng.fail(from, format!("no start: {}", sh.outcome)));
        }
        (
            format!(
                "Newton shooting failed from the initial state ({failed}); plain cycling ({} cycles), then Newton ({} periods)",
                run.cycles.len(),
                sh.periods
            ),
            true,
        )
    };
    let m = eng.m();
    let x0 = eng.x_of(&sh.state, from);
    let mut e_p = DVector::zeros(m + 1);
    e_p[m] = 1.0;
    let (e0, it0) = eng
        .correct(x0.clone(), &e_p, &x0, 0.0)
        .map_err(|r| eng.fail(from, r))?;
    let dir = (opts.to - from).signum();
    let mut t0 = eng.tangent(&e0, &e_p).map_err(|r| eng.fail(from, r))?;
    if t0[m] * dir < 0.0 {
        t0 = -t0;
    }
    let first = Point {
        e: e0,
        t: t0,
        iterations: it0,
    };
    let mut points = vec![eng.to_branch_point(&first, PointKind::Start)];
    let mut special: Vec<SpecialPoint> = Vec::new();
    let mut last = first;
    let mut ds = opts.step;
    let mut reached = false;
    let mut stop_reason = String::new();
    let p_to_scaled = opts.to / eng.p_scale;
    while points.len() < opts.max_points {
        // Land exactly on `to` when the step would pass it.
        let tp = last.dp_ds();
        let mut landing = false;
        let step = if tp * dir > 0.0 && (last.e.x[m] + ds * tp - p_to_scaled) * dir >= 0.0 {
            landing = true;
            (p_to_scaled - last.e.x[m]) / tp
        } else {
            ds
        };
        let xp = &last.e.x + &last.t * step;
        let attempt = if landing {
            let mut xp = xp;
            xp[m] = p_to_scaled;
            let xr = xp.clone();
            eng.correct(xp, &e_p, &xr, 0.0)
        } else {
            eng.correct(xp, &last.t.clone(), &last.e.x.clone(), step)
        };
        let next = attempt.and_then(|(e, it)| {
            let q = eng.point(e, &last.t, it)?;
            if q.t.dot(&last.t) < 0.9 {
                return Err("the tangent turned by more than 25 degrees".into());
            }
            Ok(q)
        });
        let q = match next {
            Ok(q) => q,
            Err(reason) => {
                ds = 0.5 * ds.min(step.abs());
                if ds < opts.min_step {
                    // The corrector's trials left the domain: the branch ends there.
                    if reason.contains("the branch leaves the domain") {
                        stop_reason = format!(
                            "the branch leaves the domain of {} ({}) near p = {}",
                            param.key,
                            param.domain.describe(),
                            last.e.p
                        );
                        break;
                    }
                    // Its orbits leave the model's: the branch ends there too.
                    if let Some(why) = reason.strip_prefix(LEAVES_THE_MODEL) {
                        stop_reason = format!(
                            "the branch's orbits leave the model's domain beyond {} = {}{why}",
                            param.key, last.e.p
                        );
                        break;
                    }
                    return Err(eng.fail(
                        last.e.p,
                        format!("the step fell below {:e} ({reason})", opts.min_step),
                    ));
                }
                continue;
            }
        };
        // The step actually taken, in arclength along last.t.
        let s_taken = last.t.dot(&(&q.e.x - &last.e.x));
        let mut found: Vec<(f64, Point, SpecialPoint)> = Vec::new();
        let mut check = |kind: PointKind,
                         eng: &mut Engine<'_, F>,
                         test: &dyn Fn(&Point) -> f64,
                         integer: bool| {
            let (ta, tb) = (test(&last), test(&q));
            let changed = if integer {
                ta != tb
            } else {
                ta.is_finite() && tb.is_finite() && (ta > 0.0) != (tb > 0.0)
            };
            if !changed {
                return;
            }
            let (r, v, span, refined, its) = eng.refine(&last, &q, s_taken, test, integer);
            let s = last.t.dot(&(&r.e.x - &last.e.x));
            found.push((
                s,
                r.clone(),
                SpecialPoint {
                    kind,
                    point: 0,
                    p: r.e.p,
                    p_uncertainty: span,
                    refined,
                    p_star: r.e.p_star,
                    test: v,
                    iterations: its,
                },
            ));
        };
        check(PointKind::Fold, &mut eng, &|pt| pt.dp_ds(), false);
        check(PointKind::Extremum, &mut eng, &|pt| pt.dp_star_ds(), false);
        check(
            PointKind::PeriodDoubling,
            &mut eng,
            &|pt| pt.det_pd(),
            false,
        );
        if last.complex_pairs() == q.complex_pairs() && q.complex_pairs() > 0 {
            check(PointKind::Torus, &mut eng, &|pt| pt.ns_test(), false);
        }
        check(
            PointKind::Grazing,
            &mut eng,
            &|pt| pt.e.crossings as f64,
            true,
        );
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, r, mut sp) in found {
            sp.point = points.len();
            points.push(eng.to_branch_point(&r, sp.kind));
            special.push(sp);
        }
        let kind = if landing {
            PointKind::End
        } else {
            PointKind::Regular
        };
        points.push(eng.to_branch_point(&q, kind));
        if q.iterations <= 2 {
            ds = (ds * 1.5).min(opts.max_step);
        } else if q.iterations >= 5 {
            ds *= 0.5;
        }
        last = q;
        if landing {
            reached = true;
            stop_reason = format!("reached {} = {}", param.key, opts.to);
            break;
        }
    }
    if !reached && stop_reason.is_empty() {
        stop_reason = format!(
            "{} points (the limit) before reaching {} = {}",
            opts.max_points, param.key, opts.to
        );
    }
    Ok(Branch {
        param,
        derivative,
        points,
        special,
        reached,
        stop_reason,
        start,
        start_fallback,
        period_maps: eng.period_maps,
    })
}
