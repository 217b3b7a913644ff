//! The choice of steady-state strategy: plain cycling from rest ([`super::cycling`]) or
//! Newton shooting on the period map ([`super::shooting`]) with cycling as the announced
//! fallback.

use super::cycling::simulate_from;
use super::results::RunResult;
use super::settings::{Periodic, Settings};
use super::shooting::{shoot, ShootingOptions};
use crate::error::Error;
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
/// cycle and its mass-specific power P* (certified at tight tolerance: 68.2814675 W/kg):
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
/// assert!((p_star / 68.28146666 - 1.0).abs() < 1e-3, "P* = {p_star}");
/// ```
pub fn simulate<M: Model + ?Sized>(model: &M, settings: &Settings) -> Result<RunResult, Error> {
    let y0 = model.initial_state();
    if settings.periodic == Periodic::Cycling {
        return simulate_from(model, settings, &y0, model.initial_state_description());
    }
    let started = Instant::now();
    let opts = ShootingOptions::new(settings.steady_tol);
    let sh = shoot(model, settings, &y0, &opts);
    let mut result = if sh.converged() {
        let mut cycling = settings.clone();
        cycling.min_cycles = cycling.min_cycles.max(2);
        let desc = format!(
            "the periodic orbit's state at cycle start, found by Newton shooting ({} periods) from {}",
            sh.periods,
            model.initial_state_description()
        );
        simulate_from(model, &cycling, &sh.state, desc)?
    } else {
        // The failure is in `result.shooting` (its outcome), for the caller to report.
        simulate_from(model, settings, &y0, model.initial_state_description())?
    };
    result.shooting = Some(sh);
    result.wall_time_s = started.elapsed().as_secs_f64();
    Ok(result)
}
