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
//!   magnitude is the rounding level, for P* and W 1e-14 of the gross work where a
//!   Runge-Kutta ladder measures it, since W is a difference of positive and negative works);
//! - the ladder has converged when that estimate is at most half the largest earlier
//!   difference (or at the rounding floor), or when every difference is within
//!   [`ROUNDING_BAND`] floors: the number is at the rounding level from the loosest rung on,
//!   and its error is the band (or the largest difference, if larger). When it has not, the
//!   number is flagged and a warning printed, rather than a digit count the ladder cannot
//!   back;
//! - correct digits = floor(-log10(error / magnitude)).
//!
//! Two more ladders, of an independent integrator ([`super::erk`]: explicit Runge-Kutta in
//! Rust, Dormand-Prince 8(5,3) and Verner 6(5), tolerance 1e-10 to 1e-15, its own periodic orbit by
//! Newton to the rounding level), give the certified values. CVODES alone stops near 1e-12
//! relative in P* even at rtol 1e-14 (measured: its global error is the sum of thousands of
//! local errors, and its period map is noisy at that level), so it is the check, not the
//! source. For every number:
//!
//! - the value is the order-8 ladder's tightest rung;
//! - its bound is the largest of the order-8 ladder's estimate, its difference from the
//!   order-6 ladder's value and the rounding floor;
//! - it is certified only if all three ladders converged and the order-8 value agrees with
//!   each other method's within the sum of their estimates ([`Agreement`]).

use super::dop853::dop853;
use super::erk::{erk_orbit, Erk};
use crate::error::Error;
use crate::ffi::butcher::{load, ButcherTable, ErkTable};
use crate::model::Model;
use crate::sim::period_map::{period_map_with, trajectory};
use crate::sim::shooting::{shoot, ShootingOptions};
use crate::sim::{simulate, Periodic, Settings};
use std::time::Instant;

/// The default ladder: rtol 1e-6 to 1e-12 by decades.
pub const DEFAULT_RTOLS: [f64; 7] = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12];

/// The explicit Runge-Kutta ladders' tolerances (loosest first).
pub const ERK_RTOLS: [f64; 6] = [1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15];

/// Relative rounding floor of an estimate.
pub const FLOOR: f64 = 1e-14;

/// A ladder whose every difference is within this many rounding floors is at the rounding
/// level throughout: its differences are noise and cannot shrink (see [`estimate_with_floor`]).
pub const ROUNDING_BAND: f64 = 10.0;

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
    estimate_with_floor(values, magnitude, FLOOR * magnitude.abs())
}

/// [`estimate`] with the rounding floor `floor` (absolute) given: for P* and W, [`FLOOR`] of
/// the gross work, which can be far above |W| where W is a small difference of large
/// positive and negative works.
pub fn estimate_with_floor(values: &[f64], magnitude: f64, floor: f64) -> Estimate {
    let k = values.len();
    let value = values.last().copied().unwrap_or(f64::NAN);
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
    // A quantity at the rounding level from the loosest rung on (a prescribed drive's clock,
    // which every rung integrates to rounding): its differences are noise about the floor,
    // which cannot shrink. Converged, and known to the band, not to its largest difference:
    // an error common to the rungs at that level is invisible to the ladder (measured with
    // the hand-made force-velocity curve, the default until 2026-12-20: the example's series
    // of a at rtol 1e-10, 1e-11 and 1e-12 within 2.3e-14 of each other, all 6e-14 from the
    // exact solution).
    let largest = earlier.max(last);
    let at_rounding = largest <= ROUNDING_BAND * floor;
    let error = if at_rounding {
        error.max(largest).max(ROUNDING_BAND * floor)
    } else {
        error
    };
    let converged = at_rounding || error <= floor || error <= 0.5 * earlier;
    let digits = digits(error, magnitude);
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
    /// The gross work of the cycle (J, the integral of |power|) where the method measures
    /// it (the Runge-Kutta rungs), else 0: W's rounding scales with it, not with |W|.
    pub gross_work: f64,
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

/// The estimates of one ladder.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Estimates {
    /// P* of the steady cycle (W/kg).
    pub p_star: Estimate,
    /// W of the steady cycle (J).
    pub work: Estimate,
    /// Each state component at the start of the steady cycle.
    pub cycle_start: Vec<Estimate>,
    /// Per state component, the time series' bound (see [`Reference::series_summary`]).
    pub series_summary: Vec<Estimate>,
}

/// How far two methods' values of one quantity are apart.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Agreement {
    /// The quantity ("P*", "work", "start x", "series x", ...).
    pub quantity: String,
    /// The other method (the first is always the order-8 Runge-Kutta ladder).
    pub other: &'static str,
    /// |difference| (the maximum over the times for a series), in the quantity's units.
    pub difference: f64,
    /// The difference relative to the quantity's magnitude.
    pub relative: f64,
    /// The sum of the two ladders' estimates: the agreement the certificate requires.
    pub allowed: f64,
    /// Within `allowed`.
    pub agrees: bool,
}

/// Name of the order-8 ladder's method.
pub const RK8: &str = "rk8 (Dormand-Prince 8(5,3), Rust)";
/// Name of the order-6 ladder's method.
pub const RK6: &str = "rk6 (Verner 6(5), Rust)";

/// A certified reference solution.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Reference {
    /// The CVODES rungs, loosest first.
    pub rungs: Vec<Rung>,
    /// The order-8 Runge-Kutta rungs (tolerances [`ERK_RTOLS`]).
    pub rk8_rungs: Vec<Rung>,
    /// The order-6 Runge-Kutta rungs.
    pub rk6_rungs: Vec<Rung>,
    /// The CVODES ladder's own estimates.
    pub cvode: Estimates,
    /// The order-8 ladder's own estimates.
    pub rk8: Estimates,
    /// The order-6 ladder's own estimates.
    pub rk6: Estimates,
    /// The order-8 values against the order-6 and CVODES values.
    pub agreement: Vec<Agreement>,
    /// CVODES' method, e.g. "cvodes bdf".
    pub cvode_method: String,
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
    /// the component's largest |value| over the times. The values are the tightest order-8
    /// rung's series, `rk8_rungs.last().series`.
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
            "{} tolerance{} given: give at least 3, loosest first",
            rtols.len(),
            if rtols.len() == 1 { "" } else { "s" }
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
        gross_work: 0.0,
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
    let y_start = rungs.last().expect("3 rungs at least").cycle_start.clone();
    let (rk8, rk6) = erk_ladders(model, base, &y_start, &ERK_RTOLS, times)?;
    Ok(assemble(model, base, rungs, rk8, rk6, times))
}

/// The table of `which`, or an error saying the library does not have it.
fn table(which: ErkTable) -> Result<ButcherTable, Error> {
    load(which).ok_or_else(|| {
        crate::error::NumericalError::ErkFailed {
            t: 0.0,
            reason: format!("libsundials_arkode did not return the Butcher table {which:?}"),
        }
        .into()
    })
}

/// The order-8 and order-6 Runge-Kutta ladders at `rtols`, each rung's periodic orbit found
/// by Newton from the previous one's (the first from `y_start`, CVODES' orbit), with CVODES'
/// monodromy matrix at `y_start` (rtol 1e-10) as Newton's fixed matrix.
pub fn erk_ladders<M: Model + ?Sized>(
    model: &M,
    base: &Settings,
    y_start: &[f64],
    rtols: &[f64],
    times: &[f64],
) -> Result<(Vec<Rung>, Vec<Rung>), Error> {
    let monodromy = period_map_with(
        model,
        &rung_settings(model, base, 1e-10),
        y_start,
        None,
        false,
    )?
    .dy_dy0;
    let mut out = Vec::new();
    for (tab, name) in [(dop853(), "rk8"), (table(ErkTable::Verner65)?, "rk6")] {
        let mut y = y_start.to_vec();
        let mut ladder = Vec::new();
        for &rtol in rtols {
            let started = Instant::now();
            let mut erk = Erk::new(model, &tab, base.wave, rtol, base.watched_roots(model));
            let orbit = erk_orbit(&mut erk, &y, &monodromy)?;
            y = orbit.state.clone();
            let (_, series) = erk.run(&model.initial_state(), 0, times)?;
            ladder.push(Rung {
                rtol,
                p_star: base.wave.frequency * orbit.work / model.muscle_mass(),
                work: orbit.work,
                cycle_start: orbit.state,
                gross_work: orbit.gross_work,
                method: name,
                periods: orbit.periods,
                series,
                wall_time_s: started.elapsed().as_secs_f64(),
            });
        }
        out.push(ladder);
    }
    let rk6 = out.pop().expect("two ladders");
    let rk8 = out.pop().expect("two ladders");
    Ok((rk8, rk6))
}

/// The estimates of one ladder's solved rungs (loosest first).
pub fn estimates<M: Model + ?Sized>(model: &M, rungs: &[Rung], times: &[f64]) -> Estimates {
    let states = model.states();
    let col = |f: &dyn Fn(&Rung) -> f64| rungs.iter().map(f).collect::<Vec<f64>>();
    // The rounding floors of W and P*: FLOOR of the larger of |W| and the gross work.
    let (gross, w_last) = rungs
        .last()
        .map_or((0.0, 0.0), |r| (r.gross_work, r.work.abs()));
    let w_floor = FLOOR * gross.max(w_last);
    let wv = col(&|r| r.work);
    let work = estimate_with_floor(&wv, w_last, w_floor);
    let pv = col(&|r| r.p_star);
    let p_last = pv.last().copied().unwrap_or(0.0).abs();
    let p_floor = if w_last > 0.0 {
        w_floor * p_last / w_last
    } else {
        FLOOR * p_last
    };
    let p_star = estimate_with_floor(&pv, p_last, p_floor);
    let cycle_start: Vec<Estimate> = (0..states.len())
        .map(|i| {
            let v = col(&|r| r.cycle_start[i]);
            let mag = v.last().copied().unwrap_or(0.0).abs().max(states[i].scale);
            estimate(&v, mag)
        })
        .collect();
    let mut series_summary = Vec::new();
    for i in 0..states.len() {
        let mag = series_magnitude(rungs.last().map(|r| r.series.as_slice()), i);
        // The ladder of the whole series in the max norm over the times: pointwise
        // differences fluctuate (a point can be hit by an accidental cancellation), their
        // maximum does not. Cumulated as a sequence whose differences are those maxima.
        let mut cum = vec![0.0];
        for w in rungs.windows(2) {
            let d = series_difference(&w[1].series, &w[0].series, i, times.len());
            let last = *cum.last().expect("nonempty");
            cum.push(last + d);
        }
        let mut summary = estimate(&cum, mag);
        summary.value = f64::NAN;
        if times.is_empty() {
            summary.converged = true;
        }
        series_summary.push(summary);
    }
    Estimates {
        p_star,
        work,
        cycle_start,
        series_summary,
    }
}

fn series_magnitude(series: Option<&[Vec<f64>]>, i: usize) -> f64 {
    series
        .map(|s| s.iter().map(|y| y[i].abs()).fold(0.0, f64::max))
        .unwrap_or(0.0)
        .max(f64::MIN_POSITIVE)
}

fn series_difference(a: &[Vec<f64>], b: &[Vec<f64>], i: usize, n: usize) -> f64 {
    (0..n)
        .map(|k| (a[k][i] - b[k][i]).abs())
        .fold(0.0, f64::max)
}

/// The certificate from the three solved ladders (each loosest first): the order-8 values,
/// bounded by the order-8 estimate and the order-6 difference, certified if every ladder
/// converged and the methods agree (the module's rule).
pub fn assemble<M: Model + ?Sized>(
    model: &M,
    base: &Settings,
    rungs: Vec<Rung>,
    rk8_rungs: Vec<Rung>,
    rk6_rungs: Vec<Rung>,
    times: &[f64],
) -> Reference {
    let states = model.states();
    let cvode = estimates(model, &rungs, times);
    let rk8 = estimates(model, &rk8_rungs, times);
    let rk6 = estimates(model, &rk6_rungs, times);
    let cvode_method = match base.solver.method {
        crate::solver::Method::Bdf => "cvodes bdf",
        crate::solver::Method::Adams => "cvodes adams",
    }
    .to_string();
    let mut warnings = Vec::new();
    let mut agreement = Vec::new();
    // One quantity: the order-8 estimate `e8`, the others' estimates and their differences
    // from the order-8 value.
    let mut combine = |name: String, e8: &Estimate, others: [(&'static str, &Estimate, f64); 2]| {
        let mut e = e8.clone();
        let floor = FLOOR * e8.magnitude.abs();
        e.error = e8.error.max(others[0].2).max(floor);
        e.digits = digits(e.error, e.magnitude);
        let mut ok = e8.converged;
        for (other, eo, d) in others {
            let allowed = e8.error + eo.error;
            let agrees = d <= allowed.max(floor);
            ok &= eo.converged && agrees;
            if !eo.converged {
                warnings.push(format!(
                    "{name}: the {other} ladder does not converge; no digits are certified"
                ));
            } else if !agrees {
                warnings.push(format!(
                    "{name}: {RK8} and {other} differ by {d:.1e}, more than their estimates allow ({allowed:.1e}); no digits are certified"
                ));
            }
            agreement.push(Agreement {
                quantity: name.clone(),
                other,
                difference: d,
                relative: if e8.magnitude > 0.0 {
                    d / e8.magnitude.abs()
                } else {
                    0.0
                },
                allowed,
                agrees,
            });
        }
        if !e8.converged {
            warnings.push(format!(
                "{name}: the tolerance ladder does not converge (differences not shrinking); no digits are certified"
            ));
        }
        e.converged = ok;
        e
    };
    let last = |r: &[Rung]| r.last().cloned().expect("3 rungs at least");
    let (c8, c6, cv) = (last(&rk8_rungs), last(&rk6_rungs), last(&rungs));
    let p_star = combine(
        "P*".into(),
        &rk8.p_star,
        [
            (RK6, &rk6.p_star, (c8.p_star - c6.p_star).abs()),
            ("cvodes", &cvode.p_star, (c8.p_star - cv.p_star).abs()),
        ],
    );
    let work = combine(
        "work".into(),
        &rk8.work,
        [
            (RK6, &rk6.work, (c8.work - c6.work).abs()),
            ("cvodes", &cvode.work, (c8.work - cv.work).abs()),
        ],
    );
    let cycle_start: Vec<Estimate> = (0..states.len())
        .map(|i| {
            combine(
                format!("cycle-start {}", states[i].quantity.name),
                &rk8.cycle_start[i],
                [
                    (
                        RK6,
                        &rk6.cycle_start[i],
                        (c8.cycle_start[i] - c6.cycle_start[i]).abs(),
                    ),
                    (
                        "cvodes",
                        &cvode.cycle_start[i],
                        (c8.cycle_start[i] - cv.cycle_start[i]).abs(),
                    ),
                ],
            )
        })
        .collect();
    let series_summary: Vec<Estimate> = (0..states.len())
        .map(|i| {
            let n = times.len();
            let e = combine(
                format!("time series of {}", states[i].quantity.name),
                &rk8.series_summary[i],
                [
                    (
                        RK6,
                        &rk6.series_summary[i],
                        series_difference(&c8.series, &c6.series, i, n),
                    ),
                    (
                        "cvodes",
                        &cvode.series_summary[i],
                        series_difference(&c8.series, &cv.series, i, n),
                    ),
                ],
            );
            Estimate {
                value: f64::NAN,
                ..e
            }
        })
        .collect();
    let converged = warnings.is_empty();
    Reference {
        rungs,
        rk8_rungs,
        rk6_rungs,
        cvode,
        rk8,
        rk6,
        agreement,
        cvode_method,
        p_star,
        work,
        cycle_start,
        times: times.to_vec(),
        series_summary,
        converged,
        warnings,
    }
}

/// Correct digits of a value with absolute error `error`, relative to `magnitude`.
pub fn digits(error: f64, magnitude: f64) -> u32 {
    if magnitude.abs() > 0.0 && error > 0.0 {
        // A ratio at a power of ten up to rounding (a bound of exactly ten floors) counts as
        // that power, not one digit less.
        (-(error / magnitude.abs()).log10() + 1e-9)
            .floor()
            .clamp(0.0, 16.0) as u32
    } else {
        0
    }
}
