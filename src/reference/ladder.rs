//! Accuracy certified by a ladder of tolerances.
//!
//! The steady cycle (Newton shooting; plain cycling where Newton fails) and the run from the
//! initial state at the user's times are solved at each rtol of the ladder (atol = rtol in
//! units of each quantity's natural scale, the work under error control as a state,
//! steady-state tolerance 100 rtol). For every reported number v (P*, the work, each state
//! component at cycle start, each state at each output time) with values v_0 .. v_K from the
//! loosest to the tightest rung and differences d_k = |v_{k+1} - v_k|:
//!
//! - the value is the tightest rung's, v_K;
//! - its estimated error is `max(d_{K-1}, d_{K-2} / 5, floor)`: the difference between the two
//!   tightest rungs is the error of the second-tightest one, which bounds the tightest one's
//!   when the ladder converges at least geometrically with ratio 1/2 (the second term guards
//!   against an accidentally small last difference; `floor` = 1e-14 of the quantity's
//!   magnitude is the rounding level);
//! - the ladder has converged when that estimate is at most half the largest earlier
//!   difference (or at the rounding floor). When it has not, the number is flagged and a
//!   warning printed, rather than a digit count the ladder cannot back;
//! - correct digits = floor(-log10(error / magnitude)).

use crate::error::Error;
use crate::model::Model;
use crate::sim::period_map::trajectory;
use crate::sim::shooting::{shoot, ShootingOptions};
use crate::sim::{simulate, Periodic, Settings};
use std::time::Instant;

/// The default ladder: rtol 1e-6 to 1e-12 by decades.
pub const DEFAULT_RTOLS: [f64; 7] = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12];

/// Relative rounding floor of an estimate.
pub const FLOOR: f64 = 1e-14;

/// A value with its estimated error.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The tightest rung's value.
    pub value: f64,
    /// Estimated absolute error.
    pub error: f64,
    /// Number of correct significant digits, relative to `magnitude`.
    pub digits: u32,
    /// The magnitude digits are counted against (|value|, or the variable's largest |value|).
    pub magnitude: f64,
    /// The ladder converged (see the module's rule); otherwise `digits` certify nothing.
    pub converged: bool,
}

/// The estimate from the values on the ladder (loosest first), digits relative to `magnitude`.
pub fn estimate(values: &[f64], magnitude: f64) -> Estimate {
    let k = values.len();
    let value = values.last().copied().unwrap_or(f64::NAN);
    let floor = FLOOR * magnitude.abs();
    if k < 3 || values.iter().any(|v| !v.is_finite()) {
        return Estimate {
            value,
            error: f64::INFINITY,
            digits: 0,
            magnitude,
            converged: false,
        };
    }
    let d: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let last = d[d.len() - 1];
    let prev = d[d.len() - 2];
    let error = last.max(prev / 5.0).max(floor);
    let earlier = d[..d.len() - 1].iter().copied().fold(0.0, f64::max);
    let converged = error <= floor || error <= 0.5 * earlier;
    let digits = if magnitude.abs() > 0.0 && error > 0.0 {
        (-(error / magnitude.abs()).log10())
            .floor()
            .clamp(0.0, 16.0) as u32
    } else {
        0
    };
    Estimate {
        value,
        error,
        digits,
        magnitude,
        converged,
    }
}

/// One rung of the ladder.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Rung {
    /// The rung's relative tolerance (also atol, in scale units).
    pub rtol: f64,
    /// P* of the steady cycle (W/kg).
    pub p_star: f64,
    /// W of the steady cycle (J).
    pub work: f64,
    /// State at the start of the steady cycle.
    pub cycle_start: Vec<f64>,
    /// "shooting" or "cycling" (Newton failed at this rung).
    pub method: &'static str,
    /// Periods simulated to find the steady cycle.
    pub periods: u32,
    /// The state at each output time of the run from the initial state.
    #[serde(skip)]
    pub series: Vec<Vec<f64>>,
    /// Wall-clock time of the rung (s).
    pub wall_time_s: f64,
}

/// A certified reference solution.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Reference {
    /// The rungs, loosest first.
    pub rungs: Vec<Rung>,
    /// P* of the steady cycle (W/kg).
    pub p_star: Estimate,
    /// W of the steady cycle (J).
    pub work: Estimate,
    /// Each state component at the start of the steady cycle.
    pub cycle_start: Vec<Estimate>,
    /// Output times (s) of the run from the initial state.
    pub times: Vec<f64>,
    /// Per state component: the estimated error bound over all the times (the ladder rule on
    /// the max-norm differences of the whole series between rungs), with digits relative to
    /// the component's largest |value| over the times. The values are the tightest rung's
    /// series, `rungs.last().series`.
    pub series_summary: Vec<Estimate>,
    /// Every estimate converged.
    pub converged: bool,
    /// One line per quantity whose ladder did not converge.
    pub warnings: Vec<String>,
}

/// The smallest ratio between consecutive rungs' tolerances: below it, the difference
/// between two rungs measures noise, not the error of the looser one.
pub const MIN_RUNG_RATIO: f64 = 2.0;

/// A ladder certifies only if its differences can measure an error: at least 3 rungs,
/// every rtol in [1e-14, 1) (below that, double precision cannot deliver it), each at
/// most 1/[`MIN_RUNG_RATIO`] of the one before (loosest first).
pub fn check_ladder(rtols: &[f64]) -> Result<(), Error> {
    let bad = |m: String| Error::flag("--rtols", m);
    if rtols.len() < 3 {
        return Err(bad(format!(
            "{} tolerances: give at least 3, loosest first",
            rtols.len()
        )));
    }
    if let Some(r) = rtols.iter().find(|r| !(**r >= 1e-14 && **r < 1.0)) {
        return Err(bad(format!("{r:e}: each tolerance must be in [1e-14, 1)")));
    }
    if let Some(w) = rtols.windows(2).find(|w| !(w[1] * MIN_RUNG_RATIO <= w[0])) {
        return Err(bad(format!(
            "{:e} after {:e}: each tolerance must be at most 1/{MIN_RUNG_RATIO} of the one before (strictly decreasing, loosest first), so that the differences between rungs measure an error",
            w[1], w[0]
        )));
    }
    Ok(())
}

/// Settings for one rung: rtol = atol (in scale units) = `rtol`, steady tolerance 100 rtol.
pub fn rung_settings<M: Model + ?Sized>(model: &M, base: &Settings, rtol: f64) -> Settings {
    let mut s = base.clone();
    s.solver.rtol = rtol;
    s.solver.quad_rtol = rtol;
    s.solver.atol = model.states().iter().map(|v| rtol * v.scale).collect();
    s.solver.quad_atol = vec![rtol * model.work_scale()];
    s.solver.quad_err_con = true;
    s.steady_tol = 100.0 * rtol;
    s
}

/// Solves one rung.
pub fn rung<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    times: &[f64],
) -> Result<Rung, Error> {
    let started = Instant::now();
    let sh = shoot(
        model,
        settings,
        &model.initial_state(),
        // Tighter than the steady-state tolerance: Newton converges fast, so this costs at
        // most one more period, and the fixed point's error stays at the integration's own
        // level instead of adding 100 rtol of residual.
        &ShootingOptions::new(10.0 * settings.solver.rtol),
    );
    let (p_star, work, cycle_start, method, periods) = if sh.converged() {
        (sh.p_star, sh.work, sh.state, "shooting", sh.periods)
    } else {
        let mut s = settings.clone();
        s.periodic = Periodic::Cycling;
        let r = simulate(model, &s)?;
        (
            r.p_star(),
            r.work(),
            r.last().state_start.clone(),
            "cycling",
            sh.periods + r.cycles.len() as u32,
        )
    };
    let series = trajectory(model, settings, &model.initial_state(), times)?;
    Ok(Rung {
        rtol: settings.solver.rtol,
        p_star,
        work,
        cycle_start,
        method,
        periods,
        series,
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

/// Solves the ladder `rtols` (loosest first) and estimates the errors.
pub fn reference<M: Model + ?Sized>(
    model: &M,
    base: &Settings,
    rtols: &[f64],
    times: &[f64],
) -> Result<Reference, Error> {
    check_ladder(rtols)?;
    let mut rungs = Vec::new();
    for &r in rtols {
        let s = rung_settings(model, base, r);
        rungs.push(rung(model, &s, times)?);
    }
    Ok(assemble(model, rungs, times))
}

/// The estimates from solved rungs (loosest first).
pub fn assemble<M: Model + ?Sized>(model: &M, rungs: Vec<Rung>, times: &[f64]) -> Reference {
    let states = model.states();
    let col = |f: &dyn Fn(&Rung) -> f64| rungs.iter().map(f).collect::<Vec<f64>>();
    let mut warnings = Vec::new();
    let mut check = |name: String, e: &Estimate| {
        if !e.converged {
            warnings.push(format!(
                "{name}: the tolerance ladder does not converge (differences not shrinking); no digits are certified"
            ));
        }
    };
    let pv = col(&|r| r.p_star);
    let p_star = estimate(&pv, pv.last().copied().unwrap_or(0.0).abs());
    check("P*".into(), &p_star);
    let wv = col(&|r| r.work);
    let work = estimate(&wv, wv.last().copied().unwrap_or(0.0).abs());
    check("work".into(), &work);
    let cycle_start: Vec<Estimate> = (0..states.len())
        .map(|i| {
            let v = col(&|r| r.cycle_start[i]);
            let mag = v.last().copied().unwrap_or(0.0).abs().max(states[i].scale);
            let e = estimate(&v, mag);
            check(format!("cycle-start {}", states[i].quantity.name), &e);
            e
        })
        .collect();
    let mut series_summary = Vec::new();
    for (i, sv) in states.iter().enumerate() {
        let tight = rungs.last().map(|r| &r.series);
        let mag = tight
            .map(|s| s.iter().map(|y| y[i].abs()).fold(0.0, f64::max))
            .unwrap_or(0.0)
            .max(f64::MIN_POSITIVE);
        // The ladder of the whole series in the max norm over the times: pointwise
        // differences fluctuate (a point can be hit by an accidental cancellation), their
        // maximum does not. Cumulated as a sequence whose differences are those maxima.
        let mut cum = vec![0.0];
        for w in rungs.windows(2) {
            let d = (0..times.len())
                .map(|k| (w[1].series[k][i] - w[0].series[k][i]).abs())
                .fold(0.0, f64::max);
            let last = *cum.last().expect("nonempty");
            cum.push(last + d);
        }
        let mut summary = estimate(&cum, mag);
        summary.value = f64::NAN;
        if !times.is_empty() {
            check(format!("time series of {}", sv.quantity.name), &summary);
        }
        series_summary.push(summary);
    }
    let converged = warnings.is_empty();
    Reference {
        rungs,
        p_star,
        work,
        cycle_start,
        times: times.to_vec(),
        series_summary,
        converged,
        warnings,
    }
}
