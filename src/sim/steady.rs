//! The choice of steady-state strategy: plain cycling from rest ([`super::cycling`]) or
//! Newton shooting on the period map ([`super::shooting`]) with cycling as the announced
//! fallback.

use super::anderson::Anderson;
use super::cycling::{cycle_from, simulate_from, Prediction};
use super::results::Acceleration;
use super::results::RunResult;
use super::settings::{Periodic, Settings};
use super::shooting::{shoot, ShootingOptions, ShootingOutcome};
use crate::error::{Error, NumericalError};
use crate::model::Model;
use std::time::Instant;

/// Simulates `model` under `settings` until the cycle is steady or the cycle limit is reached
/// (then `steady` is false: the caller decides what that means). With `Periodic::Shooting`
/// the steady cycle's start is found by Newton shooting from the initial state and the
/// records come from cycling from there; if Newton fails, the run falls back to plain cycling
/// from the initial state and says so in `RunResult::shooting`, for the caller to report (the
/// CLI prints it on stderr).
///
/// # Example
///
/// The shipped model at loose tolerances (the `--set` overrides of the CLI) finds the steady
/// cycle and its mass-specific power P* (certified at tight tolerance: 63.0526998 W/kg):
///
/// ```
/// use workloop::config::LoadedConfig;
/// use workloop::sim::simulate;
///
/// let sets = [
///     "solver.rtol=1e-6".to_string(),
///     "solver.atol=1e-6".into(),
///     "solver.steady_tol=1e-4".into(),
/// ];
/// let lc = LoadedConfig::from_text("", "doc", &sets).unwrap();
/// let model = lc.build_model().unwrap();
/// let run = simulate(&*model, &lc.settings(&*model)).unwrap();
/// assert!(run.steady);
/// let p_star = run.p_star(); // W/kg
/// assert!((p_star / 63.0526998 - 1.0).abs() < 1e-3, "P* = {p_star}");
/// ```
pub fn simulate<M: Model + ?Sized>(model: &M, settings: &Settings) -> Result<RunResult, Error> {
    let y0 = model.initial_state();
    match settings.periodic {
        Periodic::Cycling => {
            return simulate_from(model, settings, &y0, model.initial_state_description())
        }
        Periodic::Accelerated => {
            return simulate_accelerated(model, settings, &AccelOptions::default())
        }
        Periodic::Shooting => {}
    }
    let started = Instant::now();
    let opts = ShootingOptions::new(settings.steady_tol);
    let mut sh = shoot(model, settings, &y0, &opts);
    let mut records = None;
    if sh.converged() {
        let mut cycling = settings.clone();
        cycling.min_cycles = cycling.min_cycles.max(2);
        let desc = format!(
            "the periodic orbit's state at cycle start, found by Newton shooting ({} periods) from {}",
            sh.periods,
            model.initial_state_description()
        );
        match simulate_from(model, &cycling, &sh.state, desc) {
            Ok(r) => records = Some(r),
            // A fixed point of the equations where a segment or fibre has gone through zero
            // length is no muscle's orbit: plain cycling from rest instead, announced.
            Err(e @ Error::Numerical(NumericalError::MuscleLengthNotPositive { .. })) => {
                sh.outcome = ShootingOutcome::OutsideDomain { error: e.render() };
            }
            Err(e) => return Err(e),
        }
    }
    let mut result = match records {
        Some(r) => r,
        // The failure is in `result.shooting` (its outcome), for the caller to report.
        None => simulate_from(model, settings, &y0, model.initial_state_description())?,
    };
    result.shooting = Some(sh);
    result.wall_time_s = started.elapsed().as_secs_f64();
    Ok(result)
}

/// The choices of the accelerated strategy ([`Periodic::Accelerated`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelOptions {
    /// The loose phase's rtol (atol scaled by loose_rtol / rtol); no loose phase when the
    /// requested rtol is at least this.
    pub loose_rtol: f64,
    /// Pairs the Anderson accelerator keeps; with 0 the iterates are plain cycling's (the
    /// steady test still uses Aitken's estimate).
    pub memory: usize,
}

impl Default for AccelOptions {
    /// The default, chosen by the steady-state benchmark (`benches/steady.rs`).
    fn default() -> Self {
        AccelOptions {
            loose_rtol: 1e-5,
            memory: 2,
        }
    }
}

/// The accelerated strategy's tight phase alone, from a predicted steady cycle (a warm
/// start, see [`super::warm`]): Anderson-accelerated cycling from `y0` at the requested
/// tolerances, its first cycle compared with `prediction` (see
/// [`super::cycling::simulate_predicted`]). No loose phase, which a start this close does
/// not need, and no fallback: the caller repeats a run that is not steady from rest. With
/// `whole_run`, plain cycling, as [`simulate_accelerated`] does: the whole run is a
/// trajectory, which acceleration's jumps would break.
pub fn simulate_accelerated_from<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    prediction: Option<Prediction>,
    description: String,
) -> Result<RunResult, Error> {
    if settings.whole_run {
        return cycle_from(model, settings, y0, description, None, prediction).map(|(run, _)| run);
    }
    let scales: Vec<f64> = model.states().iter().map(|s| s.scale).collect();
    let opts = AccelOptions::default();
    let mut accel = Anderson::new(&scales, opts.memory, model.clock_states(), y0);
    let (mut run, _) = cycle_from(
        model,
        settings,
        y0,
        description,
        Some(&mut accel),
        prediction,
    )?;
    run.acceleration = Some(Acceleration {
        loose_rtol: None,
        loose_cycles: 0,
        loose_steady: false,
        loose_stats: Default::default(),
        tight_cycles: run.cycles.len() as u32,
        anderson_restarts: accel.restarts(),
        fallback: None,
    });
    Ok(run)
}

/// [`Periodic::Accelerated`] with explicit choices: Anderson-accelerated cycling from the
/// initial state at the loose tolerance until steady there (at 100 loose rtol, the noise
/// floor of its steady test), then at the requested tolerances from the accelerated
/// estimate of the loose orbit, the accelerator's history carried over (its secant model of
/// the cycle map holds for both tolerances). The tight phase's cycles are the records; they
/// meet plain cycling's steady test on the state, and on P* through Aitken's estimate of
/// the distance from the orbit's (accelerated iterates jump: see [`super::cycling`]). When
/// the loose phase fails, or the tight phase fails or is not steady
/// within `max_cycles`, the run is plain cycling from the initial state, and
/// `acceleration.fallback` says why (the CLI prints it).
pub fn simulate_accelerated<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    opts: &AccelOptions,
) -> Result<RunResult, Error> {
    let started = Instant::now();
    let y0 = model.initial_state();
    if settings.whole_run {
        // The whole run is the physical transient from rest, which acceleration skips.
        return simulate_from(model, settings, &y0, model.initial_state_description());
    }
    let scales: Vec<f64> = model.states().iter().map(|s| s.scale).collect();
    let mut accel = Anderson::new(&scales, opts.memory, model.clock_states(), &y0);
    let rtol = settings.solver.rtol;
    let mut report = Acceleration {
        loose_rtol: None,
        loose_cycles: 0,
        loose_steady: false,
        loose_stats: Default::default(),
        tight_cycles: 0,
        anderson_restarts: 0,
        fallback: None,
    };
    let mut start = y0.clone();
    let mut desc = model.initial_state_description();
    let mut failed = None;
    if opts.loose_rtol > rtol {
        let factor = opts.loose_rtol / rtol;
        let mut loose = settings.clone();
        loose.solver.rtol = opts.loose_rtol;
        loose.solver.quad_rtol = settings.solver.quad_rtol * factor;
        loose.solver.atol.iter_mut().for_each(|a| *a *= factor);
        loose.solver.quad_atol.iter_mut().for_each(|a| *a *= factor);
        loose.steady_tol = settings.steady_tol.max(100.0 * opts.loose_rtol);
        loose.min_cycles = 0;
        loose.samples_per_cycle = 0;
        report.loose_rtol = Some(opts.loose_rtol);
        match cycle_from(model, &loose, &y0, String::new(), Some(&mut accel), None) {
            Ok((run, next)) => {
                report.loose_cycles = run.cycles.len() as u32;
                report.loose_steady = run.steady;
                report.loose_stats = run.stats;
                start = next;
                desc = format!(
                    "the Anderson-accelerated estimate of the periodic orbit's state at cycle start at rtol {:e} ({} cycles from {})",
                    opts.loose_rtol,
                    report.loose_cycles,
                    model.initial_state_description()
                );
            }
            Err(e) if e.is_panic() => return Err(e),
            Err(e) => failed = Some((format!("the loose phase failed: {e}"), e)),
        }
    }
    let tight = match failed {
        Some(_) => None,
        None => Some(cycle_from(
            model,
            settings,
            &start,
            desc,
            Some(&mut accel),
            None,
        )),
    };
    report.anderson_restarts = accel.restarts();
    let mut result = match tight {
        Some(Ok((run, _))) if run.steady => {
            report.tight_cycles = run.cycles.len() as u32;
            run
        }
        other => {
            let (why, first) = match (other, failed) {
                (_, Some((why, e))) => (why, Some(e)),
                (Some(Err(e)), None) if e.is_panic() => return Err(e),
                (Some(Err(e)), None) => (format!("the accelerated cycles failed: {e}"), Some(e)),
                (Some(Ok((run, _))), None) => (
                    format!(
                        "the accelerated cycles were not steady in {} cycles",
                        run.cycles.len()
                    ),
                    None,
                ),
                (None, None) => unreachable!("no tight phase only after a failed loose one"),
            };
            report.fallback = Some(why);
            let mut plain = settings.clone();
            plain.periodic = Periodic::Cycling;
            match simulate_from(model, &plain, &y0, model.initial_state_description()) {
                Ok(run) => run,
                // Where the run first failed says more than the repetition from rest, except
                // where the muscle leaves its domain: the accelerated phases start from
                // extrapolated states, plain cycling says when, from rest, it happens.
                Err(e) => {
                    let physical = matches!(
                        e,
                        Error::Numerical(NumericalError::MuscleLengthNotPositive { .. })
                    );
                    return Err(match first {
                        Some(f) if !physical => f,
                        _ => e,
                    });
                }
            }
        }
    };
    result.acceleration = Some(report);
    result.wall_time_s = started.elapsed().as_secs_f64();
    Ok(result)
}
