//! Newton shooting for the periodic orbit (the fixed point of the one-period map, with the
//! monodromy matrix from forward sensitivities) and its Floquet multipliers.

use super::period_map::period_map_with;
use super::settings::Settings;
use crate::error::{Error, NumericalError};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// Newton shooting options.
#[derive(Clone, Copy, Debug)]
pub struct ShootingOptions {
    /// Newton iterations at most.
    pub max_iter: u32,
    /// Converged when max_i |y_i(T) - y_i(0)| / scale_i is below this.
    pub tol: f64,
    /// Sensitivities in the error test during the iteration. Off (the default of
    /// [`ShootingOptions::new`]) a Newton period costs about one plain period instead of
    /// two; the monodromy matrix (and so the Floquet multipliers reported) is not guaranteed
    /// by the error test then, but measured as accurate (4.4e-8 on the example, 6.5e-9 on the
    /// stiff muscle, scaled, against central differences at rtol 1e-12:
    /// tests/reference_shooting.rs); the fixed point does not depend on it.
    pub sens_err_con: bool,
}

impl ShootingOptions {
    /// 25 iterations, sensitivities outside the error test.
    pub fn new(tol: f64) -> Self {
        ShootingOptions {
            max_iter: 25,
            tol,
            sens_err_con: false,
        }
    }
}

/// Why Newton shooting stopped.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ShootingOutcome {
    /// The scaled residual fell below the tolerance: the iterate is the periodic orbit.
    Converged,
    /// The iteration limit was reached.
    MaxIterations {
        /// Newton iterations done.
        iterations: u32,
        /// The last scaled residual.
        residual: f64,
        /// The tolerance.
        tol: f64,
    },
    /// The residual is not finite.
    NonFinite,
    /// M - I is singular (a multiplier equals 1): no Newton step.
    Singular,
    /// The period map (the integration) failed at an iterate.
    PeriodMapFailed {
        /// The solver's error.
        error: String,
    },
    /// Newton converged to a periodic orbit of the equations that leaves the model's
    /// physical domain (a contractile element through zero length): no muscle's orbit.
    OutsideDomain {
        /// Why the orbit is outside (the length check's message).
        error: String,
    },
}

impl std::fmt::Display for ShootingOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShootingOutcome::Converged => f.write_str("converged"),
            ShootingOutcome::MaxIterations {
                iterations,
                residual,
                tol,
            } => write!(
                f,
                "no convergence in {iterations} Newton iterations (residual {residual:.3e}, tolerance {tol:.1e})"
            ),
            ShootingOutcome::NonFinite => f.write_str("the residual is not finite"),
            ShootingOutcome::Singular => f.write_str("M - I is singular (a multiplier equals 1)"),
            ShootingOutcome::PeriodMapFailed { error } => {
                write!(f, "the period map failed at an iterate: {error}")
            }
            ShootingOutcome::OutsideDomain { error } => {
                write!(f, "Newton converged to an orbit outside the model's domain: {error}")
            }
        }
    }
}

/// The periodic orbit found by Newton shooting. Serialised (`--json`) with the iterate's
/// fields and `stable` beside the outcome when Newton converged, and under `last_iterate`,
/// without `stable`, when it did not: an unconverged iterate is no orbit, and a stability
/// verdict on it read as one.
#[derive(Clone, Debug)]
pub struct ShootingResult {
    /// Why Newton stopped.
    pub outcome: ShootingOutcome,
    /// State at the start of the steady cycle (the fixed point of the period map).
    pub state: Vec<f64>,
    /// P* of the cycle from `state` (W/kg).
    pub p_star: f64,
    /// W of that cycle (J).
    pub work: f64,
    /// Periods simulated (each with the state sensitivities).
    pub periods: u32,
    /// Scaled residual |y(T) - y(0)| of each iterate.
    pub residuals: Vec<f64>,
    /// The monodromy matrix at the last iterate, row by row.
    pub monodromy: Vec<Vec<f64>>,
    /// The Floquet multipliers as (re, im), largest modulus first: the eigenvalues of the
    /// monodromy matrix on the solved components, without a prescribed drive's clock
    /// ([`Model::clock_states`]), whose phase multiplier is 1 whatever the cycle.
    pub floquet: Vec<(f64, f64)>,
    /// All multipliers inside the unit circle.
    pub stable: bool,
}

impl ShootingResult {
    /// Newton converged: `state` is the periodic orbit's.
    pub fn converged(&self) -> bool {
        self.outcome == ShootingOutcome::Converged
    }
}

/// The iterate's own fields, for serialisation.
#[derive(serde::Serialize)]
struct Iterate<'a> {
    state: &'a [f64],
    p_star: f64,
    work: f64,
    monodromy: &'a [Vec<f64>],
    floquet: &'a [(f64, f64)],
}

impl serde::Serialize for ShootingResult {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct Orbit<'a> {
            outcome: &'a ShootingOutcome,
            periods: u32,
            residuals: &'a [f64],
            #[serde(flatten)]
            orbit: Iterate<'a>,
            stable: bool,
        }
        #[derive(serde::Serialize)]
        struct NoOrbit<'a> {
            outcome: &'a ShootingOutcome,
            periods: u32,
            residuals: &'a [f64],
            last_iterate: Iterate<'a>,
        }
        let iterate = Iterate {
            state: &self.state,
            p_star: self.p_star,
            work: self.work,
            monodromy: &self.monodromy,
            floquet: &self.floquet,
        };
        if self.converged() {
            Orbit {
                outcome: &self.outcome,
                periods: self.periods,
                residuals: &self.residuals,
                orbit: iterate,
                stable: self.stable,
            }
            .serialize(s)
        } else {
            NoOrbit {
                outcome: &self.outcome,
                periods: self.periods,
                residuals: &self.residuals,
                last_iterate: iterate,
            }
            .serialize(s)
        }
    }
}

/// Floquet multipliers of a monodromy matrix, largest modulus first; NaN (each of them)
/// where the eigenvalues could not be computed ([`crate::linalg::eigenvalues`]: a
/// non-finite entry, or no convergence): no multiplier then reads as inside the unit
/// circle, so the cycle is not called stable.
pub fn floquet_multipliers(m: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let Some(ev) = crate::linalg::eigenvalues(m) else {
        return vec![(f64::NAN, f64::NAN); m.nrows()];
    };
    let mut v: Vec<(f64, f64)> = ev.iter().map(|c| (c.re, c.im)).collect();
    v.sort_by(|a, b| b.0.hypot(b.1).total_cmp(&a.0.hypot(a.1)));
    v
}

/// [`shoot`] from a warm start `guess` (the orbit of a nearby parameter set), then from the
/// model's initial state when the warm start does not converge: the converged orbit, or
/// [`NumericalError::NoPeriodicOrbit`] with `context` (" at theta = [...]") and the second
/// attempt's outcome. Newton's tolerance is the steady-state test's.
pub fn shoot_warm<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    guess: &[f64],
    context: &str,
) -> Result<ShootingResult, Error> {
    let opts = ShootingOptions::new(settings.steady_tol);
    let mut sh = shoot(model, settings, guess, &opts);
    if !sh.converged() {
        sh = shoot(model, settings, &model.initial_state(), &opts);
    }
    if !sh.converged() {
        return Err(NumericalError::NoPeriodicOrbit {
            context: context.to_string(),
            reason: sh.outcome.to_string(),
        }
        .into());
    }
    Ok(sh)
}

/// Newton's method on y0 -> y(T) - y0 = 0 from `y_start`, with the monodromy matrix from the
/// sensitivities. Never fails with an error for a diverging iteration: the outcome says why
/// it stopped.
pub fn shoot<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y_start: &[f64],
    opts: &ShootingOptions,
) -> ShootingResult {
    let n = model.states().len();
    let mut y = y_start.to_vec();
    let mut res = ShootingResult {
        outcome: ShootingOutcome::NonFinite,
        state: y.clone(),
        p_star: f64::NAN,
        work: f64::NAN,
        periods: 0,
        residuals: vec![],
        monodromy: vec![],
        floquet: vec![],
        stable: false,
    };
    for _ in 0..opts.max_iter {
        let pm = match period_map_with(model, settings, &y, None, opts.sens_err_con) {
            Ok(pm) => pm,
            Err(e) => {
                res.outcome = ShootingOutcome::PeriodMapFailed { error: e.render() };
                return res;
            }
        };
        res.periods += 1;
        let r: Vec<f64> = pm.y_end.iter().zip(&y).map(|(e, s)| e - s).collect();
        // A drive's clock (Model::clock_states) is not solved for: its mismatch after a
        // period is the integrator's error, not Newton's.
        let norm = super::cycling::period_residual(model, &y, &pm.y_end);
        res.residuals.push(norm);
        res.state = y.clone();
        res.work = pm.work;
        res.p_star = settings.wave.frequency * pm.work / model.muscle_mass();
        res.monodromy = (0..n)
            .map(|i| (0..n).map(|j| pm.dy_dy0[(i, j)]).collect())
            .collect();
        // The multipliers of the solved components: a drive's clock runs on its own (its
        // rows of M are the clock's alone), so M is block triangular and the clock's two
        // multipliers (1 for its phase, e^{-4 pi} for its radius) say nothing of the cycle.
        let free = model.solved_states();
        let m_free = DMatrix::from_fn(free.len(), free.len(), |i, j| pm.dy_dy0[(free[i], free[j])]);
        res.floquet = floquet_multipliers(&m_free);
        res.stable = res.floquet.iter().all(|(a, b)| a.hypot(*b) < 1.0);
        if !norm.is_finite() {
            res.outcome = ShootingOutcome::NonFinite;
            return res;
        }
        if norm < opts.tol {
            // A fixed point of the equations where an element has gone through zero length
            // is no muscle's orbit (every caller, not only `simulate`, gets the verdict).
            res.outcome = match pm.outside_domain {
                Some(error) => ShootingOutcome::OutsideDomain { error },
                None => ShootingOutcome::Converged,
            };
            return res;
        }
        // Newton on the components that are not a drive's clock (Model::clock_states):
        // the clock is held at its exact start values (its phase is neutral).
        let nf = free.len();
        let a = DMatrix::from_fn(nf, nf, |i, j| {
            pm.dy_dy0[(free[i], free[j])] - if i == j { 1.0 } else { 0.0 }
        });
        let rf = DVector::from_fn(nf, |i, _| -r[free[i]]);
        let Some(dy) = a.lu().solve(&rf) else {
            res.outcome = ShootingOutcome::Singular;
            return res;
        };
        for (k, &i) in free.iter().enumerate() {
            y[i] += dy[k];
        }
    }
    res.outcome = ShootingOutcome::MaxIterations {
        iterations: opts.max_iter,
        residual: res.residuals.last().copied().unwrap_or(f64::NAN),
        tol: opts.tol,
    };
    res
}
