//! Calibration: typed parameters fitted to target values of P* (and optionally the work per
//! cycle) measured at listed conditions, as experimentalists fit a model to work-loop data at
//! several frequencies and stimulation levels.
//!
//! The fit minimises the weighted squared log error
//! S(theta) = sum_i w_i ln(y_i(theta) / y_i_target)^2, first by a global search (CMA-ES, on
//! the cycling simulation at loose tolerances, see [`SEARCH_TOLERANCES`]), then by a projected
//! Levenberg-Marquardt polish at the targets' own tolerances. The polish finds each
//! condition's periodic orbit by Newton shooting (warm-started from the previous orbit) and
//! the Jacobian from the exact gradient of P* ([`crate::sim::gradient`]); a parameter the
//! gradient does not cover is differentiated by central differences. At the result, the
//! singular values of the log-scaled Jacobian say which parameter combinations the targets
//! determine ([`Identifiability`]): c1 and f_d, for example, enter the oscillator only as
//! omega_n = 2 pi c1 f_d, so their log-scaled columns are equal and one singular value is
//! zero.
//!
//! A targets file:
//!
//! ```toml
//! base = "root.toml"                 # optional: the base config, relative to this file
//! set = ["oscillator.retune=false"]  # optional: overrides applied to every condition
//!
//! [[parameter]]                      # one fitted, typed parameter and its search box
//! key = "oscillator.c2"
//! bounds = [0.05, 10.0]
//!
//! [[target]]                         # one condition and its measured values
//! name = "1 Hz, u_max 0.1"           # optional (default "target N")
//! set = ["excitation.frequency=1", "excitation.u_max=0.1"]
//! p_star = 1.43                      # W kg-1; and/or work = ... (J per cycle), lh_min and
//!                                    # lh_max = ... (the loop's length range, l/l0), all > 0
//! weight = 1.0                       # optional, > 0, applies to each value of the target
//! # trace = "loop.csv"               # optional: a measured force trace (see below)
//! ```
//!
//! A `trace` is a measured loop (a CSV as `workloop analyze` reads it: `time`, `length` and
//! `force` columns with units, t = 0 at a stimulation on-edge), fitted sample by sample:
//! each sample's residual is (F_model(t) - F_measured(t)) / max |F_measured|, the model's
//! force on its steady cycle at t modulo the period, with weight w / N for the N samples (a
//! trace weighs like one value). The condition must reproduce the recording's length, for
//! example with the `prescribed_length` formulation; a trace condition is simulated by
//! cycling (4000 output samples per cycle, linearly interpolated) and differentiated by
//! central differences.

use super::optimizer::{maximize, Bound};
use crate::config::LoadedConfig;
use crate::error::{Error, NumericalError, Origin};
use crate::model::{Model, Param};
use crate::sim::gradient::gradient;
use crate::sim::period_map::gradient_params;
use crate::sim::shooting::shoot_warm;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::Path;

/// The tolerances of the global search: loose enough to be quick, far below the log errors
/// it ranks (the polish then works at the targets' own tolerances).
pub const SEARCH_TOLERANCES: [&str; 3] = [
    "solver.rtol=1e-8",
    "solver.atol=1e-8",
    "solver.steady_tol=1e-6",
];

/// A log-scaled singular value below this fraction of the largest marks a parameter
/// combination the targets do not determine (far above the solver's noise, about 1e-9 here,
/// and far below any real sensitivity).
pub const UNIDENTIFIABLE: f64 = 1e-6;

/// A quantity a target gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Observable {
    /// The mass-specific power P* of the steady cycle (W kg-1).
    PStar,
    /// The work per steady cycle (J).
    Work,
    /// The shortest normalised length of the steady work loop, l/l0 (the work-loop axis).
    LhMin,
    /// The longest normalised length of the steady work loop.
    LhMax,
}

impl Observable {
    /// The name in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Observable::PStar => "p_star",
            Observable::Work => "work",
            Observable::LhMin => "lh_min",
            Observable::LhMax => "lh_max",
        }
    }
    /// Whether the value needs the cycling simulation (the operating range is measured on
    /// its cycles; P* and the work come from the Newton-converged orbit).
    pub fn needs_cycling(self) -> bool {
        matches!(self, Observable::LhMin | Observable::LhMax)
    }
    /// CF units.
    pub fn units(self) -> &'static str {
        match self {
            Observable::PStar => "W kg-1",
            Observable::Work => "J",
            Observable::LhMin | Observable::LhMax => "1",
        }
    }
}

/// A fitted parameter with its search box [lo, hi].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitParam {
    /// The parameter.
    pub param: Param,
    /// Lower end of the box.
    pub lo: f64,
    /// Upper end of the box.
    pub hi: f64,
}

/// One condition: its config (the base with the common and its own overrides) and values.
#[derive(Clone, Debug)]
pub struct Condition {
    /// Its name (given, or "target N").
    pub name: String,
    /// Its own `KEY=VALUE` overrides.
    pub set: Vec<String>,
    /// The base config with the common and the condition's overrides (the polish's).
    pub config: LoadedConfig,
    /// The same at [`SEARCH_TOLERANCES`] (the global search's).
    pub search: LoadedConfig,
    /// The target values, P* first.
    pub values: Vec<(Observable, f64)>,
    /// The weight of each of its values (and of its trace, as a whole).
    pub weight: f64,
    /// A measured force trace, if given.
    pub trace: Option<Trace>,
}

/// A measured force trace of one condition.
#[derive(Clone, Debug)]
pub struct Trace {
    /// The file, as given.
    pub file: String,
    /// Sample times (s), as recorded.
    pub t: Vec<f64>,
    /// Measured force (N).
    pub force: Vec<f64>,
    /// max |force| (N): residuals are relative to it.
    pub scale: f64,
}

/// A parsed, validated targets file.
#[derive(Clone, Debug)]
pub struct Targets {
    /// The file's name, for messages.
    pub name: String,
    /// The file's text, verbatim (stored in the output).
    pub text: String,
    /// The base config with the common overrides (what the calibrated config is made of).
    pub base: LoadedConfig,
    /// The fitted parameters.
    pub params: Vec<FitParam>,
    /// The conditions.
    pub conditions: Vec<Condition>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTargets {
    base: Option<String>,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    parameter: Vec<RawParam>,
    #[serde(default)]
    target: Vec<RawTarget>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    key: String,
    bounds: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    name: Option<String>,
    #[serde(default)]
    set: Vec<String>,
    p_star: Option<f64>,
    work: Option<f64>,
    lh_min: Option<f64>,
    lh_max: Option<f64>,
    weight: Option<f64>,
    trace: Option<String>,
}

/// The values of `params` in `base`, clamped into their boxes.
fn start_values(base: &LoadedConfig, params: &[FitParam]) -> Vec<f64> {
    params
        .iter()
        .map(|p| {
            // Every key of `LoadedConfig::params` has a value in a validated config.
            base.get(&p.param)
                .expect("a fitted parameter is declared")
                .clamp(p.lo, p.hi)
        })
        .collect()
}

impl Targets {
    /// Reads a targets file and the base config it names (relative to the file's directory;
    /// the built-in defaults without `base`).
    pub fn from_file(path: &Path) -> Result<Targets, Error> {
        let (text, name) = crate::config::read_input(path, "the targets file")?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::from_text(&text, &name, dir)
    }

    /// A targets file from its text; `base` is read relative to `dir`.
    pub fn from_text(text: &str, name: &str, dir: &Path) -> Result<Targets, Error> {
        let bad = |key: Option<&str>, m: String| Error::config(Origin::File(name.into()), key, m);
        let raw: RawTargets = crate::config::parse_spec_file(text, name)?;
        let (base_text, base_name) = match &raw.base {
            Some(b) => {
                let p = dir.join(b);
                let t = crate::io::read::read_limited_string(&p, crate::io::read::TEXT_LIMIT)
                    .map_err(|e| {
                        bad(
                            Some("base"),
                            format!("base = {b:?}: cannot read {}: {e}", p.display()),
                        )
                    })?;
                (t, p.display().to_string())
            }
            None => (String::new(), "(defaults)".to_string()),
        };
        // A bad common override is the targets file's error, with the override named.
        let in_file = |e: Error, what: &str| match e {
            Error::Config { key, message, .. } => bad(key.as_deref(), format!("{what}: {message}")),
            other => bad(None, format!("{what}: {}", other.render())),
        };
        let base = LoadedConfig::from_text(&base_text, &base_name, &raw.set)
            .map_err(|e| in_file(e, "set"))?;
        if raw.parameter.is_empty() {
            return Err(bad(
                Some("parameter"),
                "nothing to fit: give at least one [[parameter]] with key and bounds = [lo, hi]"
                    .into(),
            ));
        }
        let known = base.params();
        let mut params: Vec<FitParam> = Vec::new();
        for (n, rp) in raw.parameter.iter().enumerate() {
            let what = format!("parameter {} ({})", n + 1, rp.key);
            let param = *known.iter().find(|p| p.key == rp.key).ok_or_else(|| {
                let keys: Vec<&str> = known.iter().map(|p| p.key).collect();
                bad(
                    Some("key"),
                    format!(
                        "{what}: not a parameter of this model; one of {}",
                        keys.join(", ")
                    ),
                )
            })?;
            if params.iter().any(|q| q.param == param) {
                return Err(bad(Some("key"), format!("{what}: fitted twice")));
            }
            if !param.domain.is_continuous() {
                return Err(bad(
                    Some("key"),
                    format!(
                        "{what}: an integer (a count), which a continuous fit cannot move through; fix it in set = [...] and calibrate at each value"
                    ),
                ));
            }
            if raw
                .set
                .iter()
                .any(|s| crate::error::override_key(s) == param.key)
            {
                return Err(bad(
                    Some("set"),
                    format!("{what}: both fitted and fixed in set = [...]"),
                ));
            }
            let [lo, hi] = rp.bounds;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(bad(
                    Some("bounds"),
                    format!(
                        "{what}: bounds = [{}, {}]: must be finite with lo < hi",
                        crate::model::param::fmt_value(lo),
                        crate::model::param::fmt_value(hi)
                    ),
                ));
            }
            params.push(FitParam { param, lo, hi });
        }
        // Each end of each box must be a valid config, the other parameters at their start
        // (all are assigned: a fitted tau_act no longer follows a fitted eps0).
        let start: Vec<(Param, f64)> = params
            .iter()
            .zip(start_values(&base, &params))
            .map(|(p, v)| (p.param, v))
            .collect();
        let at_end = |k: usize, v: f64| {
            let mut a = start.clone();
            a[k].1 = v;
            a
        };
        for (k, p) in params.iter().enumerate() {
            for v in [p.lo, p.hi] {
                base.with_values(&at_end(k, v)).map_err(|e| {
                    bad(
                        Some("bounds"),
                        format!(
                            "parameter {} ({}): bounds = [{}, {}]: {}",
                            k + 1,
                            p.param.key,
                            crate::model::param::fmt_value(p.lo),
                            crate::model::param::fmt_value(p.hi),
                            e.render()
                        ),
                    )
                })?;
            }
        }
        if raw.target.is_empty() {
            return Err(bad(
                Some("target"),
                "no targets: give at least one [[target]] with p_star, work, lh_min, lh_max or trace"
                    .into(),
            ));
        }
        let mut conditions = Vec::new();
        for (n, rt) in raw.target.iter().enumerate() {
            let name_n = rt
                .name
                .clone()
                .unwrap_or_else(|| format!("target {}", n + 1));
            let what = format!("target {} ({name_n})", n + 1);
            let mut values = Vec::new();
            for (obs, v) in [
                (Observable::PStar, rt.p_star),
                (Observable::Work, rt.work),
                (Observable::LhMin, rt.lh_min),
                (Observable::LhMax, rt.lh_max),
            ] {
                if let Some(v) = v {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(bad(
                            Some(obs.name()),
                            format!(
                                "{what}: {} = {}: must be a finite number > 0 (the fit is on its logarithm)",
                                obs.name(),
                                crate::model::param::fmt_value(v)
                            ),
                        ));
                    }
                    values.push((obs, v));
                }
            }
            let trace = match &rt.trace {
                Some(file) => Some(read_trace(&dir.join(file), file, &what, &bad)?),
                None => None,
            };
            if values.is_empty() && trace.is_none() {
                return Err(bad(
                    Some("p_star"),
                    format!("{what}: no value: give p_star = ... (W kg-1), work = ... (J), lh_min or lh_max = ... (l/l0), or trace = \"FILE.csv\""),
                ));
            }
            let weight = rt.weight.unwrap_or(1.0);
            if !(weight.is_finite() && weight > 0.0) {
                return Err(bad(
                    Some("weight"),
                    format!(
                        "{what}: weight = {}: must be a finite number > 0",
                        crate::model::param::fmt_value(weight)
                    ),
                ));
            }
            if let Some(p) = params.iter().find(|p| {
                rt.set
                    .iter()
                    .any(|s| crate::error::override_key(s) == p.param.key)
            }) {
                return Err(bad(
                    Some("set"),
                    format!(
                        "{what}: {} is both fitted and set by the target",
                        p.param.key
                    ),
                ));
            }
            let mut sets = raw.set.clone();
            sets.extend(rt.set.iter().cloned());
            if trace.is_some() {
                // Fine output samples: the model's force is interpolated to the trace's times.
                sets.push(format!("output.samples_per_cycle={TRACE_SAMPLES}"));
            }
            let config = LoadedConfig::from_text(&base_text, &base_name, &sets)
                .map_err(|e| in_file(e, &what))?;
            if trace.is_some()
                && !config
                    .build_model()
                    .map_err(|e| in_file(e, &what))?
                    .observables()
                    .iter()
                    .any(|q| q.name == "F_m")
            {
                return Err(bad(
                    Some("trace"),
                    format!("{what}: the model has no muscle force observable F_m to compare with the trace"),
                ));
            }
            if config.config.oscillator.retune
                && params
                    .iter()
                    .any(|p| p.param == crate::model::oscillator::F_D)
            {
                return Err(bad(
                    Some("key"),
                    format!("{what}: f_d is fitted but oscillator.retune = true makes it f; set oscillator.retune=false"),
                ));
            }
            // Each condition must build at both ends of every box.
            for (k, p) in params.iter().enumerate() {
                for v in [p.lo, p.hi] {
                    config
                        .with_values(&at_end(k, v))
                        .and_then(|c| c.build_model().map(|_| ()))
                        .map_err(|e| {
                            in_file(
                                e,
                                &format!(
                                    "{what} at {} = {}",
                                    p.param.key,
                                    crate::model::param::fmt_value(v)
                                ),
                            )
                        })?;
                }
            }
            let mut loose = sets.clone();
            loose.extend(SEARCH_TOLERANCES.iter().map(|s| s.to_string()));
            let search = LoadedConfig::from_text(&base_text, &base_name, &loose)
                .map_err(|e| in_file(e, &what))?;
            conditions.push(Condition {
                name: name_n,
                set: rt.set.clone(),
                config,
                search,
                values,
                weight,
                trace,
            });
        }
        Ok(Targets {
            name: name.into(),
            text: text.into(),
            base,
            params,
            conditions,
        })
    }

    /// Every residual's weight, in residual order (each condition's values, then its trace's
    /// samples at w / N each).
    pub fn residual_weights(&self) -> Vec<f64> {
        self.conditions
            .iter()
            .flat_map(|c| {
                let n = c.trace.as_ref().map_or(0, |t| t.t.len());
                std::iter::repeat_n(c.weight, c.values.len())
                    .chain(std::iter::repeat_n(c.weight / n.max(1) as f64, n))
            })
            .collect()
    }

    /// The parameters' values in the base config (the start of the fit), clamped into their
    /// boxes.
    pub fn start(&self) -> Vec<f64> {
        start_values(&self.base, &self.params)
    }

    fn assigned(&self, theta: &[f64]) -> Vec<(Param, f64)> {
        self.params
            .iter()
            .zip(theta)
            .map(|(p, v)| (p.param, *v))
            .collect()
    }

    /// The value targets' weights, in their order (each condition's values in turn).
    pub fn weights(&self) -> Vec<f64> {
        self.conditions
            .iter()
            .flat_map(|c| c.values.iter().map(|_| c.weight))
            .collect()
    }

    /// The value targets, in their order.
    pub fn target_values(&self) -> Vec<f64> {
        self.conditions
            .iter()
            .flat_map(|c| c.values.iter().map(|v| v.1))
            .collect()
    }

    /// The base config with `theta` (what `calibrated.toml` holds).
    pub fn calibrated(&self, theta: &[f64]) -> Result<LoadedConfig, Error> {
        self.base.with_values(&self.assigned(theta))
    }

    /// The residuals at `theta` by the cycling simulation at [`SEARCH_TOLERANCES`]; None
    /// where a run fails or is not steady.
    fn search_residuals(&self, theta: &[f64]) -> Option<Vec<f64>> {
        let assigned = self.assigned(theta);
        let per: Vec<Option<Vec<f64>>> = self
            .conditions
            .par_iter()
            .map(|c| {
                let lc = c.search.with_values(&assigned).ok()?;
                let (values, force) = simulated(c, &lc).ok()?;
                Some(residuals(c, &values, force.as_deref()))
            })
            .collect();
        per.into_iter()
            .collect::<Option<Vec<_>>>()
            .map(|v| v.concat())
    }
}

/// Output samples per cycle of a trace condition's runs.
const TRACE_SAMPLES: u32 = 4000;

/// Reads a trace file (`analyze`'s CSV reader and its checks).
fn read_trace(
    path: &Path,
    file: &str,
    what: &str,
    bad: &dyn Fn(Option<&str>, String) -> Error,
) -> Result<Trace, Error> {
    let rec = crate::lab::read::read_recording(path, &crate::lab::read::ReadOptions::default())
        .map_err(|e| {
            bad(
                Some("trace"),
                format!("{what}: trace = {file:?}: {}", e.render()),
            )
        })?;
    let scale = rec.force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    if rec.t.len() < 10 || !(scale > 0.0) {
        return Err(bad(
            Some("trace"),
            format!(
                "{what}: trace = {file:?}: needs at least 10 samples and a force that is not all zero ({} samples)",
                rec.t.len()
            ),
        ));
    }
    Ok(Trace {
        file: file.into(),
        t: rec.t,
        force: rec.force,
        scale,
    })
}

/// The model's values of `c` (in its order) and its force at the trace's times, by a cycling
/// simulation of `lc`; an unsteady run is an error.
fn simulated(c: &Condition, lc: &LoadedConfig) -> Result<(Vec<f64>, Option<Vec<f64>>), Error> {
    let model = lc.build_model()?;
    let settings = lc.settings(&*model);
    let r = crate::sim::simulate(&*model, &settings)?;
    if !r.steady {
        return Err(r.not_steady(settings.steady_tol).into());
    }
    let values = c
        .values
        .iter()
        .map(|(o, _)| match o {
            Observable::PStar => r.p_star(),
            Observable::Work => r.work(),
            Observable::LhMin => r.last().length_range.0,
            Observable::LhMax => r.last().length_range.1,
        })
        .collect();
    let force = match &c.trace {
        Some(tr) => Some(
            sample_force(&r, 1.0 / lc.config.excitation.frequency, &tr.t).ok_or_else(|| {
                Error::config(
                    Origin::File(c.name.clone()),
                    Some("trace"),
                    "the model has no force observable F_m to compare with the trace".to_string(),
                )
            })?,
        ),
        None => None,
    };
    Ok((values, force))
}

/// The steady cycle's F_m at times `t` modulo the period `period`, linearly interpolated
/// (periodically) between the output samples; None without an F_m observable.
fn sample_force(r: &crate::sim::results::RunResult, period: f64, t: &[f64]) -> Option<Vec<f64>> {
    let s = &r.steady_series;
    let f = s.column("F_m")?;
    let t0 = r.last().t_start;
    let mut pts: Vec<(f64, f64)> =
        s.t.iter()
            .zip(f)
            .map(|(ti, fi)| ((ti - t0).rem_euclid(period), *fi))
            .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    let n = pts.len();
    Some(
        t.iter()
            .map(|&q| {
                let q = q.rem_euclid(period);
                let i = pts.partition_point(|p| p.0 <= q);
                // The bracketing samples, across the cycle's end where needed.
                let (a, b) = match i {
                    0 => ((pts[n - 1].0 - period, pts[n - 1].1), pts[0]),
                    i if i == n => (pts[n - 1], (pts[0].0 + period, pts[0].1)),
                    i => (pts[i - 1], pts[i]),
                };
                a.1 + (b.1 - a.1) * (q - a.0) / (b.0 - a.0)
            })
            .collect(),
    )
}

/// The residuals of `c`: ln(y / target) for its values (-inf where y <= 0), then its trace's
/// (F_model - F_measured) / scale.
fn residuals(c: &Condition, values: &[f64], force: Option<&[f64]>) -> Vec<f64> {
    let mut r: Vec<f64> = values
        .iter()
        .zip(&c.values)
        .map(|(y, (_, t))| {
            if *y > 0.0 {
                (y / t).ln()
            } else {
                f64::NEG_INFINITY
            }
        })
        .collect();
    if let (Some(tr), Some(f)) = (&c.trace, force) {
        r.extend(f.iter().zip(&tr.force).map(|(m, d)| (m - d) / tr.scale));
    }
    r
}

/// S = sum w r^2 (infinite where a residual is).
fn cost(residuals: &[f64], weights: &[f64]) -> f64 {
    residuals
        .iter()
        .zip(weights)
        .map(|(r, w)| {
            if r.is_finite() {
                w * r * r
            } else {
                f64::INFINITY
            }
        })
        .sum()
}

/// One exact evaluation at theta: the residuals, the model's values and traces, and on
/// request the residuals' Jacobian.
struct Exact {
    residuals: Vec<f64>,
    /// The model's values of the value targets, in their order.
    values: Vec<f64>,
    /// The model's force at each trace condition's times (None for the others).
    forces: Vec<Option<Vec<f64>>>,
    /// Rows: residuals; columns: parameters.
    jacobian: Option<DMatrix<f64>>,
}

/// One condition's evaluation.
struct ConditionEval {
    values: Vec<f64>,
    force: Option<Vec<f64>>,
    /// d residual / d theta, one row per residual (empty without the Jacobian).
    rows: Vec<Vec<f64>>,
    /// The periodic orbit (the guess of the next evaluation; unchanged for a trace).
    orbit: Vec<f64>,
}

/// Exact evaluations, each condition's orbit warm-started from its last one.
struct Evaluator<'a> {
    targets: &'a Targets,
    guesses: Vec<Vec<f64>>,
    evaluations: u32,
}

impl Evaluator<'_> {
    fn new(targets: &Targets) -> Result<Evaluator<'_>, Error> {
        let guesses = targets
            .conditions
            .iter()
            .map(|c| Ok(c.config.build_model()?.initial_state()))
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(Evaluator {
            targets,
            guesses,
            evaluations: 0,
        })
    }

    fn eval(&mut self, theta: &[f64], with_jacobian: bool) -> Result<Exact, Error> {
        self.evaluations += 1;
        let t = self.targets;
        let assigned = t.assigned(theta);
        let np = t.params.len();
        let per: Vec<Result<ConditionEval, Error>> = t
            .conditions
            .par_iter()
            .zip(&self.guesses)
            .map(|(c, guess)| {
                let context = format!(" for {} at {theta:?}", c.name);
                let lc = c.config.with_values(&assigned)?;
                if c.trace.is_some() || c.values.iter().any(|(o, _)| o.needs_cycling()) {
                    return cycling_eval(t, c, &lc, theta, with_jacobian, guess);
                }
                let model = lc.build_model()?;
                let sh = shoot_warm(&*model, &lc.settings(&*model), guess, &context)?;
                let (p, w, y) = (sh.p_star, sh.work, sh.state);
                let values: Vec<f64> = c
                    .values
                    .iter()
                    .map(|(o, _)| match o {
                        Observable::PStar => p,
                        Observable::Work => w,
                        // Routed to cycling_eval above.
                        Observable::LhMin | Observable::LhMax => f64::NAN,
                    })
                    .collect();
                let mut rows = Vec::new();
                if with_jacobian {
                    let d_ln_p = d_ln_p_star(t, &lc, &*model, &y, p, theta, &context)?;
                    // ln W = ln P* + ln m_m - ln f.
                    let d_ln_mf = d_ln_mass_per_frequency(t, &lc, theta)?;
                    for (o, _) in &c.values {
                        rows.push(
                            (0..np)
                                .map(|k| match o {
                                    Observable::PStar => d_ln_p[k],
                                    Observable::Work => d_ln_p[k] + d_ln_mf[k],
                                    Observable::LhMin | Observable::LhMax => f64::NAN,
                                })
                                .collect(),
                        );
                    }
                }
                Ok(ConditionEval {
                    values,
                    force: None,
                    rows,
                    orbit: y,
                })
            })
            .collect();
        let mut out = Exact {
            residuals: Vec::new(),
            values: Vec::new(),
            forces: Vec::new(),
            jacobian: None,
        };
        let mut rows = Vec::new();
        for (i, r) in per.into_iter().enumerate() {
            let e = r?;
            let c = &t.conditions[i];
            out.residuals
                .extend(residuals(c, &e.values, e.force.as_deref()));
            out.values.extend(e.values);
            out.forces.push(e.force);
            rows.extend(e.rows);
            self.guesses[i] = e.orbit;
        }
        out.jacobian = with_jacobian.then(|| DMatrix::from_fn(rows.len(), np, |i, k| rows[i][k]));
        Ok(out)
    }
}

/// A condition with a trace or an operating-range target at `lc`: simulated by cycling, its
/// residuals' Jacobian by central differences of whole simulations.
fn cycling_eval(
    t: &Targets,
    c: &Condition,
    lc: &LoadedConfig,
    theta: &[f64],
    with_jacobian: bool,
    guess: &[f64],
) -> Result<ConditionEval, Error> {
    let (values, force) = simulated(c, lc)?;
    let mut rows = Vec::new();
    if with_jacobian {
        let n = c.values.len() + c.trace.as_ref().map_or(0, |tr| tr.t.len());
        rows = vec![vec![0.0; t.params.len()]; n];
        for (k, fp) in t.params.iter().enumerate() {
            let (a, b) = fd_step(fp, theta[k]);
            let at = |v: f64| -> Result<Vec<f64>, Error> {
                let (vals, f) = simulated(c, &lc.with_values(&[(fp.param, v)])?)?;
                Ok(residuals(c, &vals, f.as_deref()))
            };
            let (ra, rb) = (at(a)?, at(b)?);
            for (i, row) in rows.iter_mut().enumerate() {
                row[k] = (rb[i] - ra[i]) / (b - a);
            }
        }
    }
    Ok(ConditionEval {
        values,
        force,
        rows,
        orbit: guess.to_vec(),
    })
}

/// A parameter's step for central differences: 1e-4 of its scale, inside its box.
fn fd_step(p: &FitParam, v: f64) -> (f64, f64) {
    let h = 1e-4 * v.abs().max(1e-2 * (p.hi - p.lo));
    ((v - h).max(p.lo), (v + h).min(p.hi))
}

/// d ln P* / d theta at the orbit `y` of `model` (made from `lc`): the exact gradient where it
/// covers a parameter, central differences of Newton-converged P* elsewhere.
fn d_ln_p_star(
    t: &Targets,
    lc: &LoadedConfig,
    model: &dyn Model,
    y: &[f64],
    p: f64,
    theta: &[f64],
    context: &str,
) -> Result<Vec<f64>, Error> {
    let names = gradient_params(model, &lc.settings(model).wave);
    let covered = t.params.iter().any(|fp| names.contains(&fp.param));
    let g = if covered {
        Some(gradient(
            model,
            &lc.settings(model),
            y,
            &lc.param_sens(model),
        )?)
    } else {
        None
    };
    let mut d = Vec::with_capacity(t.params.len());
    for (k, fp) in t.params.iter().enumerate() {
        let exact = g.as_ref().and_then(|g| {
            g.params
                .iter()
                .position(|q| *q == fp.param)
                .map(|i| g.d_p_star[i])
                .filter(|v| v.is_finite())
        });
        let dk = match exact {
            Some(v) => v,
            None => {
                let (a, b) = fd_step(fp, theta[k]);
                let at = |v: f64| -> Result<f64, Error> {
                    let c = lc.with_values(&[(fp.param, v)])?;
                    let m = c.build_model()?;
                    Ok(shoot_warm(&*m, &c.settings(&*m), y, context)?.p_star)
                };
                (at(b)? - at(a)?) / (b - a)
            }
        };
        d.push(dk / p);
    }
    Ok(d)
}

/// d ln(m_m / f) / d theta at `lc` (the muscle mass by central differences of the built
/// model, which is exact arithmetic on its formula; f directly).
fn d_ln_mass_per_frequency(
    t: &Targets,
    lc: &LoadedConfig,
    theta: &[f64],
) -> Result<Vec<f64>, Error> {
    let mass = |c: &LoadedConfig| -> Result<f64, Error> { Ok(c.build_model()?.muscle_mass()) };
    let m0 = mass(lc)?;
    let mut d = Vec::new();
    for (k, fp) in t.params.iter().enumerate() {
        let (a, b) = fd_step(fp, theta[k]);
        let ma = mass(&lc.with_values(&[(fp.param, a)])?)?;
        let mb = mass(&lc.with_values(&[(fp.param, b)])?)?;
        let mut dk = (mb - ma) / (b - a) / m0;
        if fp.param == crate::sim::excitation::FREQUENCY {
            dk -= 1.0 / theta[k];
        }
        d.push(dk);
    }
    Ok(d)
}

/// Why the polish stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PolishStop {
    /// An accepted step lowered the cost by less than 1e-12 of itself (or the cost is 0).
    Converged,
    /// The step fell below 1e-10 of each parameter's scale.
    SmallStep,
    /// No step lowered the cost however strongly damped (the solver's resolution).
    NoDecrease,
    /// The iteration limit was reached.
    MaxIterations,
}

impl std::fmt::Display for PolishStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PolishStop::Converged => "converged (relative decrease of the cost below 1e-12)",
            PolishStop::SmallStep => "converged (step below 1e-10 of each parameter's scale)",
            PolishStop::NoDecrease => "no step lowered the cost (at the resolution of the solver)",
            PolishStop::MaxIterations => "no convergence within the iteration limit",
        })
    }
}

/// The parameter combinations the targets determine, at the fit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Identifiability {
    /// Singular values of the weighted Jacobian of the log residuals with respect to the
    /// log-scaled parameters (d r / d ln theta; d r / (range d theta) for a parameter at 0),
    /// largest first.
    pub singular_values: Vec<f64>,
    /// The right singular vectors, column k for singular value k (components in the order of
    /// the parameters).
    pub directions: Vec<Vec<f64>>,
    /// Indices of the singular values below [`UNIDENTIFIABLE`] times the largest: parameter
    /// combinations along which the targets do not change.
    pub unidentifiable: Vec<usize>,
    /// Standard error of each parameter from the residuals (s^2 = S / (n - p) times the
    /// inverse of J^T W J); NaN where a combination is unidentifiable or n <= p.
    pub std_error: Vec<f64>,
}

impl Identifiability {
    /// A direction as text: its components above 0.05 in size, by parameter symbol.
    pub fn describe(&self, k: usize, params: &[FitParam]) -> String {
        let v = &self.directions[k];
        let parts: Vec<String> = v
            .iter()
            .zip(params)
            .filter(|(c, _)| c.abs() > 0.05)
            .map(|(c, p)| format!("{c:+.3} ln {}", p.param.symbol))
            .collect();
        parts.join(" ")
    }
}

/// The identifiability of `theta` from the Jacobian `j` (of ln y) and the cost.
fn identifiability(
    params: &[FitParam],
    theta: &[f64],
    j: &DMatrix<f64>,
    weights: &[f64],
    cost: f64,
) -> Identifiability {
    let (n, p) = j.shape();
    let scale: Vec<f64> = params
        .iter()
        .zip(theta)
        .map(|(fp, v)| if *v != 0.0 { v.abs() } else { fp.hi - fp.lo })
        .collect();
    let js = DMatrix::from_fn(n, p, |i, k| weights[i].sqrt() * j[(i, k)] * scale[k]);
    // Not decomposable (a non-finite sensitivity): nothing is known to be identifiable.
    let unknown = || Identifiability {
        singular_values: vec![f64::NAN; p],
        directions: vec![vec![f64::NAN; p]; p],
        unidentifiable: (0..p).collect(),
        std_error: vec![f64::NAN; p],
    };
    let Some(svd) = crate::linalg::svd(js.clone(), false, true) else {
        return unknown();
    };
    let v_t = svd.v_t.expect("requested");
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    // A thin SVD of an n < p Jacobian has n values: the missing p - n are zero.
    let mut singular_values: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let mut directions: Vec<Vec<f64>> = order
        .iter()
        .map(|&i| v_t.row(i).iter().copied().collect())
        .collect();
    if singular_values.len() < p {
        // The null space of an underdetermined fit, from the full SVD of J^T J.
        let Some(full) = crate::linalg::svd(js.transpose() * &js, false, true) else {
            return unknown();
        };
        let vt = full.v_t.expect("requested");
        let mut o: Vec<usize> = (0..p).collect();
        o.sort_by(|&a, &b| full.singular_values[a].total_cmp(&full.singular_values[b]));
        for &i in o.iter().take(p - singular_values.len()) {
            singular_values.push(0.0);
            directions.push(vt.row(i).iter().copied().collect());
        }
    }
    let top = singular_values.first().copied().unwrap_or(0.0);
    let unidentifiable: Vec<usize> = (0..p)
        .filter(|&k| !(singular_values[k] >= UNIDENTIFIABLE * top) || top == 0.0)
        .collect();
    let std_error = if unidentifiable.is_empty() && n > p {
        let s2 = cost / (n - p) as f64;
        match (js.transpose() * &js).try_inverse() {
            Some(inv) => (0..p)
                .map(|k| scale[k] * (s2 * inv[(k, k)]).sqrt())
                .collect(),
            None => vec![f64::NAN; p],
        }
    } else {
        vec![f64::NAN; p]
    };
    Identifiability {
        singular_values,
        directions,
        unidentifiable,
        std_error,
    }
}

/// How the fit went.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Calibration {
    /// The parameters' values at the start (clamped into the boxes).
    pub start: Vec<f64>,
    /// The global search's best values (the start when it was skipped).
    pub searched: Vec<f64>,
    /// Evaluations of the global search (each runs every condition).
    pub search_evaluations: usize,
    /// Why CMA-ES stopped (empty when the search was skipped).
    pub search_stopped: Vec<String>,
    /// No point of the search was better than the start (evaluated after it, and counted
    /// in `search_evaluations`), so the polish began at the start.
    pub search_kept_start: bool,
    /// The fitted values.
    pub theta: Vec<f64>,
    /// The model's values of the value targets at `theta`, in their order (Newton-converged
    /// orbits at the targets' tolerances; a trace condition's by cycling).
    pub fitted: Vec<f64>,
    /// The target values, in their order.
    pub targets: Vec<f64>,
    /// The target values' weights.
    pub weights: Vec<f64>,
    /// The traces' fits, in the order of their conditions.
    pub traces: Vec<TraceFit>,
    /// S = sum w r^2 at `theta`, over every residual.
    pub cost: f64,
    /// sqrt(sum w ln(fitted / target)^2 / sum w) over the value targets: the weighted RMS
    /// log error (NaN without value targets).
    pub rms_log_error: f64,
    /// Levenberg-Marquardt iterations.
    pub iterations: u32,
    /// Exact evaluations (each a Newton shooting per condition, most with the gradient).
    pub evaluations: u32,
    /// Why the polish stopped.
    pub stopped: PolishStop,
    /// The identifiability at `theta`.
    pub identifiability: Identifiability,
}

/// A trace's fit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TraceFit {
    /// The condition's index.
    pub condition: usize,
    /// The model's force at the trace's times (N).
    pub model: Vec<f64>,
    /// 1 - SS_res / SS_tot of the measured force.
    pub r_squared: f64,
    /// RMS of F_model - F_measured (N).
    pub rms_error: f64,
}

/// Fits `targets`: CMA-ES with `seed` for at most `max_evals` evaluations (none with 0),
/// then the polish for at most `max_iter` iterations. `progress` sees (evaluations, best
/// cost so far) after each CMA-ES generation.
pub fn calibrate(
    targets: &Targets,
    seed: u64,
    max_evals: usize,
    max_iter: u32,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Calibration, Error> {
    let start = targets.start();
    let goal = targets.target_values();
    let weights = targets.residual_weights();
    let (searched, search_evaluations, search_stopped, search_kept_start) = if max_evals > 0 {
        let boxes: Vec<Bound> = targets
            .params
            .iter()
            .map(|p| Bound {
                name: p.param.key.into(),
                lo: p.lo,
                hi: p.hi,
            })
            .collect();
        let f = |theta: &[f64]| {
            targets
                .search_residuals(theta)
                .map_or(f64::NEG_INFINITY, |r| -cost(&r, &weights))
        };
        // Costs are O(0.01-10): a penalty unit of 1 keeps the search inside the box.
        let best = maximize(f, &boxes, &start, seed, max_evals, 1.0, true, &|n, b| {
            progress(n, -b)
        });
        // CMA-ES samples around its start but never evaluates it: a short search from a
        // good start could hand the polish a worse point than the start itself.
        let at_start = f(&start);
        let kept = at_start.is_finite() && !(best.value >= at_start);
        if !kept && !best.value.is_finite() {
            return Err(NumericalError::NoUsableEvaluation {
                evaluations: best.evaluations + 1,
                first: None,
            }
            .into());
        }
        let stopped = best.stopped.iter().map(|r| format!("{r:?}")).collect();
        let x = if kept { start.clone() } else { best.x };
        (x, best.evaluations + 1, stopped, kept)
    } else {
        (start.clone(), 0, Vec::new(), false)
    };

    // The polish, in the scaled coordinates z = theta / s.
    let p = targets.params.len();
    let s: Vec<f64> = targets
        .params
        .iter()
        .zip(&searched)
        .map(|(fp, v)| v.abs().max(1e-2 * (fp.hi - fp.lo)))
        .collect();
    let clamp = |theta: &mut [f64]| {
        for (v, fp) in theta.iter_mut().zip(&targets.params) {
            *v = v.clamp(fp.lo, fp.hi);
        }
    };
    let mut ev = Evaluator::new(targets)?;
    let mut theta = searched.clone();
    let mut at = ev.eval(&theta, true)?;
    let mut c = cost(&at.residuals, &weights);
    let mut mu = 1e-3;
    let mut iterations = 0;
    let stopped = loop {
        if c == 0.0 {
            break PolishStop::Converged;
        }
        if iterations >= max_iter {
            break PolishStop::MaxIterations;
        }
        iterations += 1;
        let j = at.jacobian.as_ref().expect("evaluated with the Jacobian");
        let n = weights.len();
        let r = &at.residuals;
        let js = DMatrix::from_fn(n, p, |i, k| weights[i].sqrt() * j[(i, k)] * s[k]);
        let rw = DVector::from_iterator(n, (0..n).map(|i| weights[i].sqrt() * r[i]));
        let g = js.transpose() * &rw;
        // Parameters on a bound that the gradient pushes outward are held there.
        let free: Vec<usize> = (0..p)
            .filter(|&k| {
                let fp = &targets.params[k];
                !((theta[k] <= fp.lo && g[k] > 0.0) || (theta[k] >= fp.hi && g[k] < 0.0))
            })
            .collect();
        if free.is_empty() {
            break PolishStop::SmallStep;
        }
        let nf = free.len();
        let a = DMatrix::from_fn(nf, nf, |i, k| {
            (0..n)
                .map(|m| js[(m, free[i])] * js[(m, free[k])])
                .sum::<f64>()
        });
        let gf = DVector::from_iterator(nf, free.iter().map(|&k| g[k]));
        let mut accepted = None;
        let mut tiny = false;
        while mu <= 1e12 {
            let mut damped = a.clone();
            for i in 0..nf {
                damped[(i, i)] += mu * a[(i, i)].max(1e-12);
            }
            let Some(delta) = damped.cholesky().map(|ch| ch.solve(&(-&gf))) else {
                mu *= 4.0;
                continue;
            };
            let mut trial = theta.clone();
            for (i, &k) in free.iter().enumerate() {
                trial[k] += s[k] * delta[i];
            }
            clamp(&mut trial);
            let step = (0..p)
                .map(|k| ((trial[k] - theta[k]) / s[k]).abs())
                .fold(0.0, f64::max);
            if step < 1e-10 {
                tiny = true;
                break;
            }
            // Values first; the Jacobian only where the step is taken.
            let residuals = match ev.eval(&trial, false) {
                Ok(e) => e.residuals,
                Err(_) => {
                    mu *= 4.0;
                    continue;
                }
            };
            let ct = cost(&residuals, &weights);
            if ct < c {
                accepted = Some((trial, ct));
                break;
            }
            mu *= 4.0;
        }
        if tiny {
            break PolishStop::SmallStep;
        }
        let Some((trial, ct)) = accepted else {
            break PolishStop::NoDecrease;
        };
        let decrease = (c - ct) / c;
        theta = trial;
        at = ev.eval(&theta, true)?;
        c = cost(&at.residuals, &weights);
        mu = (mu / 3.0).max(1e-12);
        if decrease < 1e-12 {
            break PolishStop::Converged;
        }
    };
    let j = at.jacobian.as_ref().expect("evaluated with the Jacobian");
    let identifiability = identifiability(&targets.params, &theta, j, &weights, c);
    let value_weights = targets.weights();
    let (mut s_log, mut wsum) = (0.0, 0.0);
    for ((y, g), w) in at.values.iter().zip(&goal).zip(&value_weights) {
        s_log += w * (y / g).ln().powi(2);
        wsum += w;
    }
    let traces = targets
        .conditions
        .iter()
        .enumerate()
        .filter_map(|(i, cd)| {
            let (tr, model) = (cd.trace.as_ref()?, at.forces[i].clone()?);
            let mean = tr.force.iter().sum::<f64>() / tr.force.len() as f64;
            let ss_tot: f64 = tr.force.iter().map(|f| (f - mean).powi(2)).sum();
            let ss_res: f64 = tr
                .force
                .iter()
                .zip(&model)
                .map(|(d, m)| (m - d).powi(2))
                .sum();
            Some(TraceFit {
                condition: i,
                r_squared: 1.0 - ss_res / ss_tot,
                rms_error: (ss_res / tr.force.len() as f64).sqrt(),
                model,
            })
        })
        .collect();
    Ok(Calibration {
        start,
        searched,
        search_evaluations,
        search_stopped,
        search_kept_start,
        theta,
        fitted: at.values,
        targets: goal,
        weights: value_weights,
        traces,
        cost: c,
        rms_log_error: if wsum > 0.0 {
            (s_log / wsum).sqrt()
        } else {
            f64::NAN
        },
        iterations,
        evaluations: ev.evaluations,
        stopped,
        identifiability,
    })
}
