//! Sweep specifications: a base configuration and axes that vary config keys, as a full
//! factorial product.
//!
//! ```toml
//! base = "../root.toml"            # the base config, relative to this file
//! set = ["solver.rtol=1e-8"]       # optional: fixed overrides applied to every run
//! warm = false                     # optional: true runs the last axis (numbers) as chains,
//!                                  # each run from its predecessors' steady cycles
//!                                  # ([`Sweep::chain`], [`crate::sim::warm`])
//!
//! [[axis]]                         # one key by a list (numbers, strings or booleans)
//! key = "excitation.u_max"
//! values = [0.1, 1.0]
//!
//! [[axis]]                         # num values from start to stop, evenly spaced
//! key = "excitation.duty"
//! linspace = { start = 0.2, stop = 0.8, num = 7 }
//!
//! [[axis]]                         # num values from start to stop (both > 0), evenly
//! key = "scaling.lambda"           # spaced in log: 1, 10, 100 (endpoints are values,
//! logspace = { start = 1, stop = 100, num = 3 }   # not exponents)
//!
//! [[axis]]                         # zipped: several keys stepping together
//! name = "f_eps0"                  # the grid dimension's name (default "axisN")
//! zip = [
//!   { key = "excitation.frequency",   values = [0.5, 1, 1, 2] },
//!   { key = "muscle.strain_rate_max", values = [5, 5, 10, 10] },
//! ]
//! ```
//!
//! Runs are numbered 0..N-1 in row-major order: the first axis varies slowest. Run `i` is the
//! base config with the fixed overrides and then one `KEY=VALUE` override per varied key.

use crate::config::LoadedConfig;
use crate::error::{Error, Origin};
use crate::model::param::{fmt_float, fmt_value};
use serde::Deserialize;
use std::path::Path;
use std::sync::atomic::AtomicBool;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    base: String,
    #[serde(default)]
    set: Vec<String>,
    #[serde(default)]
    warm: bool,
    #[serde(default)]
    axis: Vec<RawAxis>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    name: Option<String>,
    key: Option<String>,
    values: Option<Vec<toml::Value>>,
    linspace: Option<Range>,
    logspace: Option<Range>,
    zip: Option<Vec<RawDim>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDim {
    key: String,
    values: Option<Vec<toml::Value>>,
    linspace: Option<Range>,
    logspace: Option<Range>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Range {
    start: f64,
    stop: f64,
    num: i64,
}

/// The type of a varied key's values, which is the type of its output column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    /// Floating-point numbers (a column of f64).
    Float,
    /// Integers (a column of i64).
    Integer,
    /// Booleans (a column of u8).
    Bool,
    /// Strings (a column of str).
    Str,
}

/// One varied config key and its values along its axis.
#[derive(Clone, Debug)]
pub struct Dim {
    /// The config key, e.g. "excitation.u_max".
    pub key: String,
    /// Its values, in run order.
    pub values: Vec<toml::Value>,
    /// Their type.
    pub kind: ValueKind,
}

impl Dim {
    /// The values as f64 (numbers only).
    pub fn floats(&self) -> Vec<f64> {
        self.values.iter().map(as_f64).collect()
    }
}

/// An axis of the grid: one key, or several zipped keys of equal length.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The grid dimension's name: the given `name`, else the key (one key) or "axisN"
    /// (zipped keys).
    pub name: String,
    /// The keys varied along it (one unless zipped).
    pub dims: Vec<Dim>,
    /// Given with `zip`.
    pub zipped: bool,
}

impl Axis {
    /// Number of values along the axis.
    pub fn len(&self) -> usize {
        self.dims[0].values.len()
    }
    /// Whether the axis has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A parsed, validated sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The spec's text, verbatim.
    pub spec_text: String,
    /// The spec's file name, for messages.
    pub spec_name: String,
    /// The base config's text, verbatim.
    pub base_text: String,
    /// The base config's file name (its path), for messages.
    pub base_name: String,
    /// The fixed `KEY=VALUE` overrides (`set`), applied to every run first.
    pub fixed: Vec<String>,
    /// The axes, in the spec's order (the first varies slowest).
    pub axes: Vec<Axis>,
    /// Number of runs (the product of the axis lengths).
    pub runs: u64,
    /// Identity of the sweep: a hash of the spec and the base config texts (hex).
    pub hash: String,
    /// `warm = true`: runs start from the steady cycles of the runs before them along the
    /// last axis, in chains of at most [`WARM_CHAIN`] runs (see [`Sweep::chain`]).
    pub warm: bool,
}

/// The most runs in one warm chain: a chain is run in order on one thread, so a sweep of n
/// runs along its last axis keeps n / WARM_CHAIN threads busy, and each chain's first run
/// is from rest. A constant, not the thread count, so that the runs' starts, and with them
/// the results, are the same on any machine, shard or resume.
pub const WARM_CHAIN: u64 = 50;

fn as_f64(v: &toml::Value) -> f64 {
    match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        _ => f64::NAN,
    }
}

/// An axis value as `KEY=VALUE` text: a float as a user would write it (1e300, not 301
/// digits; toml's own Display writes every digit), still a TOML float (8.0, not 8), and
/// the same double when read back (Rust's shortest round trip); anything else as toml
/// writes it.
fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) if x.is_finite() => fmt_float(*x),
        other => other.to_string(),
    }
}

/// FNV-1a, 64 bit: a stable identity of the inputs (not a security measure).
fn fnv1a(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain(std::iter::once(0u8)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The most runs a sweep may have: checking every run's config takes about 0.1 ms a run, so
/// this bounds the checks before any work to minutes, and a sweep file's rows to about
/// 300 MB.
pub const MAX_RUNS: u64 = 1_000_000;

/// The block of runs shard `index` of `count` does: [start, stop).
pub fn shard_range(runs: u64, index: u64, count: u64) -> (u64, u64) {
    let r = u128::from(runs);
    let (i, k) = (u128::from(index), u128::from(count));
    ((r * i / k) as u64, (r * (i + 1) / k) as u64)
}

impl Sweep {
    /// Reads a spec file and the base config it names (relative to the spec's directory).
    pub fn from_file(path: &Path) -> Result<Sweep, Error> {
        // `-` is standard input; its base config is then relative to the working directory.
        let (text, name) = crate::config::read_input(path, "the sweep spec")?;
        let raw = parse_raw(&text, &name)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let base_path = dir.join(&raw.base);
        let base_text =
            crate::io::read::read_limited_string(&base_path, crate::io::read::TEXT_LIMIT).map_err(
                |e| {
                    Error::config(
                        Origin::File(name.clone()),
                        Some("base"),
                        format!(
                            "base = {:?}: cannot read {}: {e}",
                            raw.base,
                            base_path.display()
                        ),
                    )
                },
            )?;
        Self::build(raw, text, name, base_text, base_path.display().to_string())
    }

    /// A sweep from the texts of its spec and base config (as stored in sweep files).
    pub fn from_texts(
        spec_text: &str,
        spec_name: &str,
        base_text: &str,
        base_name: &str,
    ) -> Result<Sweep, Error> {
        let raw = parse_raw(spec_text, spec_name)?;
        Self::build(
            raw,
            spec_text.into(),
            spec_name.into(),
            base_text.into(),
            base_name.into(),
        )
    }

    fn build(
        raw: RawSpec,
        spec_text: String,
        spec_name: String,
        base_text: String,
        base_name: String,
    ) -> Result<Sweep, Error> {
        let bad = |message: String| Error::config(Origin::File(spec_name.clone()), None, message);
        if raw.axis.is_empty() {
            return Err(bad(
                "the spec varies nothing: give at least one [[axis]] with a key and values, linspace, logspace or zip".into(),
            ));
        }
        let mut axes = Vec::new();
        for (n, a) in raw.axis.into_iter().enumerate() {
            let what = format!("axis {}", n + 1);
            let axis = match (a.key, a.zip) {
                (Some(key), None) => {
                    let dim = make_dim(&key, a.values, a.linspace, a.logspace).map_err(&bad)?;
                    Axis {
                        name: a.name.unwrap_or_else(|| key.clone()),
                        dims: vec![dim],
                        zipped: false,
                    }
                }
                (None, Some(zip)) => {
                    if a.values.is_some() || a.linspace.is_some() || a.logspace.is_some() {
                        return Err(bad(format!(
                            "{what}: a zip axis takes its values inside zip = [...], not beside it"
                        )));
                    }
                    if zip.is_empty() {
                        return Err(bad(format!("{what}: zip is empty: give at least one {{ key = ..., values = [...] }}")));
                    }
                    let dims = zip
                        .into_iter()
                        .map(|d| make_dim(&d.key, d.values, d.linspace, d.logspace))
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(&bad)?;
                    let n0 = dims[0].values.len();
                    if let Some(d) = dims.iter().find(|d| d.values.len() != n0) {
                        return Err(bad(format!(
                            "{what}: zipped keys must have equal lengths: {} has {n0} values, {} has {}",
                            dims[0].key,
                            d.key,
                            d.values.len()
                        )));
                    }
                    Axis {
                        name: a.name.unwrap_or_else(|| format!("axis{}", n + 1)),
                        dims,
                        zipped: true,
                    }
                }
                (Some(_), Some(_)) => {
                    return Err(bad(format!(
                        "{what}: give either key = ... or zip = [...], not both"
                    )))
                }
                (None, None) => {
                    return Err(bad(format!(
                        "{what}: missing key = \"SECTION.KEY\" (or zip = [...])"
                    )))
                }
            };
            axes.push(axis);
        }
        // Keys and names must be unique, and no varied key may also be fixed.
        let mut keys: Vec<&str> = Vec::new();
        for d in axes.iter().flat_map(|a| &a.dims) {
            if keys.contains(&d.key.as_str()) {
                return Err(bad(format!("key {} is varied twice", d.key)));
            }
            if raw.set.iter().any(|s| {
                s.split_once('=')
                    .is_some_and(|(k, _)| k.trim() == d.key.as_str())
            }) {
                return Err(bad(format!(
                    "key {} is both varied and fixed in set = [...]",
                    d.key
                )));
            }
            keys.push(&d.key);
        }
        let mut names: Vec<&str> = Vec::new();
        for a in &axes {
            if names.contains(&a.name.as_str()) || (a.zipped && keys.contains(&a.name.as_str())) {
                return Err(bad(format!("axis name {} is used twice", a.name)));
            }
            if a.name.is_empty() || a.name.contains('/') {
                return Err(bad(format!(
                    "axis name {:?}: must be non-empty and contain no '/'",
                    a.name
                )));
            }
            names.push(&a.name);
        }
        let mut runs: u64 = 1;
        for a in &axes {
            runs = runs
                .checked_mul(a.len() as u64)
                .filter(|&r| r <= MAX_RUNS)
                .ok_or_else(|| {
                    bad(format!(
                        "the grid has more than {MAX_RUNS} runs (the product of the axis lengths); split it into several sweeps"
                    ))
                })?;
        }
        let hash = fnv1a(&["workloop-sweep-1", &spec_text, &base_text]);
        let sweep = Sweep {
            spec_text,
            spec_name,
            base_text,
            base_name,
            fixed: raw.set,
            axes,
            runs,
            hash,
            warm: raw.warm,
        };
        if sweep.warm {
            let last = sweep.axes.last().expect("at least one axis");
            if let Some(d) = last
                .dims
                .iter()
                .find(|d| !matches!(d.kind, ValueKind::Float | ValueKind::Integer))
            {
                return Err(Error::config(Origin::File(sweep.spec_name.clone()), Some("warm"), format!(
                    "warm = true: the last axis is the one warm runs follow, so its values must be numbers; {} has {}",
                    d.key,
                    d.values.first().map_or("none".into(), |v| v.to_string())
                ),
                ));
            }
        }
        // Each key must exist: build the first run's config (a wrong key or a wrong type fails
        // here with the key named; every value is checked by `check_all`).
        sweep.config(0)?;
        Ok(sweep)
    }

    /// The index along each axis of run `run`.
    pub fn indices(&self, run: u64) -> Vec<usize> {
        let mut rest = run;
        let mut idx = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let n = a.len() as u64;
            idx[k] = (rest % n) as usize;
            rest /= n;
        }
        idx
    }

    /// The warm chain of run `run`: the runs [start, stop) that share every axis value but
    /// the last and are in the same block of [`WARM_CHAIN`] along it. Each starts from the
    /// steady cycles of those before it in the chain; the first from rest.
    pub fn chain(&self, run: u64) -> (u64, u64) {
        let n = self.axes.last().map_or(1, |a| a.len() as u64);
        let line = run - run % n;
        let start = line + (run % n) / WARM_CHAIN * WARM_CHAIN;
        (start, (start + WARM_CHAIN).min(line + n))
    }

    /// The `KEY=VALUE` overrides of run `run` (the fixed ones first).
    pub fn overrides(&self, run: u64) -> Vec<String> {
        let mut o = self.fixed.clone();
        for (a, &j) in self.axes.iter().zip(&self.indices(run)) {
            for d in &a.dims {
                o.push(format!("{}={}", d.key, toml_text(&d.values[j])));
            }
        }
        o
    }

    /// The observables of the sweep's model (the time-series columns).
    pub fn observables(&self) -> Result<Vec<crate::model::Quantity>, Error> {
        Ok(self.config(0)?.build_model()?.observables().to_vec())
    }

    /// The observables the sweep's work loops are measured on: (length, velocity).
    pub fn work_loop(&self) -> Result<(crate::model::Quantity, crate::model::Quantity), Error> {
        let model = self.config(0)?.build_model()?;
        let (q, axes) = (model.observables(), model.work_loop());
        Ok((q[axes.length], q[axes.velocity]))
    }

    /// Every varied key that names a parameter of the root model's sections must be one of
    /// the model's parameters: `oscillator.c1` on a formulation without an oscillator would
    /// give the same row at every value (refused, naming the spec and the key, before any
    /// run; `continue` and `calibrate` refuse it the same way). Not checked when the
    /// formulation itself is varied.
    pub fn check_keys_used(&self) -> Result<(), Error> {
        // With the formulation varied, a key may be used by some runs' models only.
        if self.dims().any(|d| d.key == "model.formulation") {
            return Ok(());
        }
        let config = self.config(0)?;
        let used = config.params();
        for d in self.dims() {
            let declared = LoadedConfig::declared_params().any(|p| p.key == d.key);
            if declared && !used.iter().any(|p| p.key == d.key) {
                return Err(Error::config(
                    Origin::File(self.spec_name.clone()),
                    Some("key"),
                    format!(
                        "key {}: formulation \"{}\" does not use it (every run would be the same); vary one of its parameters",
                        d.key,
                        config.formulation().name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `/grid` holds the axes' dimensions beside the result variables (and, with
    /// `save_series`, the saved cycles' variables): an axis named like one of them is refused,
    /// naming the spec and the axis, before any run (HDF5 would refuse the second dataset
    /// only when the file is written, after every run).
    pub fn check_grid_names(&self, save_series: bool) -> Result<(), Error> {
        let (length, velocity) = self.work_loop()?;
        let mut taken: Vec<String> = ["status", "error", "steady"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        taken.extend(crate::sweep::row::float_column_names(
            length.name,
            velocity.name,
        ));
        taken.extend(
            crate::sweep::row::INT_COLUMNS
                .iter()
                .map(|(n, _)| n.to_string()),
        );
        if save_series {
            taken.extend(["phase", crate::io::h5::TIME, "u", "cycle"].map(String::from));
            taken.extend(self.observables()?.iter().map(|q| q.name.to_string()));
        }
        match self.axes.iter().find(|a| taken.contains(&a.name)) {
            Some(a) => Err(Error::config(
                Origin::File(self.spec_name.clone()),
                Some("name"),
                format!(
                    "axis name {:?}: /grid already has a result variable of that name (with --grid); choose another, not one of {}",
                    a.name,
                    taken.join(", ")
                ),
            )),
            None => Ok(()),
        }
    }

    /// The configuration of run `run`; an error names the spec, the run and its varied values.
    pub fn config(&self, run: u64) -> Result<LoadedConfig, Error> {
        let o = self.overrides(run);
        LoadedConfig::from_text(&self.base_text, &self.base_name, &o).map_err(|e| {
            let varied = &o[self.fixed.len()..];
            let (key, message) = match e {
                Error::Config {
                    origin: Origin::Set(o),
                    key,
                    message,
                } => {
                    let from = if self.fixed.contains(&o) {
                        "set"
                    } else {
                        "axis"
                    };
                    (
                        key,
                        format!("run {run} ({}): {from} {o}: {message}", varied.join(", ")),
                    )
                }
                Error::Config { ref key, .. } => (
                    key.clone(),
                    format!("run {run} ({}): {}", varied.join(", "), e.render()),
                ),
                other => (
                    None,
                    format!("run {run} ({}): {}", varied.join(", "), other.render()),
                ),
            };
            Error::config(
                Origin::File(self.spec_name.clone()),
                key.as_deref(),
                message,
            )
        })
    }

    /// Builds the config and model of every run in [start, stop) (in parallel on the current
    /// rayon pool); the first bad one (by run index) is the error.
    pub fn check_all(&self, start: u64, stop: u64) -> Result<(), Error> {
        self.check_all_with(start, stop, &AtomicBool::new(false), &|_| {})
    }

    /// [`Sweep::check_all`], answering `stop` (an interruption) and reporting the runs
    /// checked so far to `progress` about every 10 000 runs.
    pub fn check_all_with(
        &self,
        start: u64,
        stop: u64,
        stop_flag: &AtomicBool,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(), Error> {
        use rayon::prelude::*;
        use std::sync::atomic::{AtomicU64, Ordering};
        let checked = AtomicU64::new(0);
        let bad = (start..stop)
            .into_par_iter()
            .filter_map(|i| {
                if stop_flag.load(Ordering::Relaxed) {
                    return None;
                }
                let n = checked.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_multiple_of(10_000) {
                    progress(n);
                }
                self.config(i)
                    .and_then(|c| c.build_model().map(drop))
                    .err()
                    .map(|e| (i, e))
            })
            .min_by_key(|(i, _)| *i);
        if stop_flag.load(Ordering::Relaxed) {
            return Err(Error::Interrupted {
                what: format!(
                    "while checking the runs' configs ({} of {} checked); nothing was written",
                    checked.load(Ordering::Relaxed),
                    stop - start
                ),
            });
        }
        match bad {
            Some((_, e)) => Err(e),
            None => Ok(()),
        }
    }

    /// Every varied key, in axis order.
    pub fn dims(&self) -> impl Iterator<Item = &Dim> {
        self.axes.iter().flat_map(|a| &a.dims)
    }
}

fn parse_raw(text: &str, name: &str) -> Result<RawSpec, Error> {
    crate::config::parse_spec_file(text, name)
}

fn kind_of(v: &toml::Value) -> Option<ValueKind> {
    match v {
        toml::Value::Float(_) => Some(ValueKind::Float),
        toml::Value::Integer(_) => Some(ValueKind::Integer),
        toml::Value::Boolean(_) => Some(ValueKind::Bool),
        toml::Value::String(_) => Some(ValueKind::Str),
        _ => None,
    }
}

fn make_dim(
    key: &str,
    values: Option<Vec<toml::Value>>,
    linspace: Option<Range>,
    logspace: Option<Range>,
) -> Result<Dim, String> {
    let valid_key = key.split('.').count() >= 2
        && key
            .split('.')
            .all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !valid_key {
        return Err(format!(
            "key {key:?}: expected SECTION.KEY, e.g. excitation.frequency"
        ));
    }
    let given = [values.is_some(), linspace.is_some(), logspace.is_some()]
        .iter()
        .filter(|&&b| b)
        .count();
    if given != 1 {
        return Err(format!(
            "{key}: give exactly one of values = [...], linspace = {{...}}, logspace = {{...}}"
        ));
    }
    let values = if let Some(v) = values {
        v
    } else {
        let (r, log) = match (linspace, logspace) {
            (Some(r), _) => (r, false),
            (_, Some(r)) => (r, true),
            _ => unreachable!(),
        };
        range_values(key, r, log)?
            .into_iter()
            .map(toml::Value::Float)
            .collect()
    };
    if values.is_empty() {
        return Err(format!("{key}: the axis is empty: give at least one value"));
    }
    let mut kind = None;
    for v in &values {
        let k = kind_of(v)
            .ok_or_else(|| format!("{key}: value {v} is not a number, string or boolean"))?;
        if let toml::Value::Float(x) = v {
            if !x.is_finite() {
                return Err(format!("{key}: value {x} is not finite"));
            }
        }
        kind = Some(match (kind, k) {
            (None, k) => k,
            (Some(a), b) if a == b => a,
            (
                Some(ValueKind::Float | ValueKind::Integer),
                ValueKind::Float | ValueKind::Integer,
            ) => ValueKind::Float,
            _ => {
                return Err(format!(
                    "{key}: values mix types (numbers, strings, booleans); give one type"
                ))
            }
        });
    }
    let kind = kind.expect("non-empty");
    // An integer column stays integer; a mixed one becomes float.
    let values = if kind == ValueKind::Float {
        values
            .into_iter()
            .map(|v| toml::Value::Float(as_f64(&v)))
            .collect()
    } else {
        values
    };
    Ok(Dim {
        key: key.into(),
        values,
        kind,
    })
}

fn range_values(key: &str, r: Range, log: bool) -> Result<Vec<f64>, String> {
    let which = if log { "logspace" } else { "linspace" };
    if r.num < 1 {
        return Err(format!(
            "{key}: {which}.num = {}: the axis is empty; num must be >= 1",
            r.num
        ));
    }
    if !r.start.is_finite() || !r.stop.is_finite() {
        return Err(format!("{key}: {which}: start and stop must be finite"));
    }
    if log && !(r.start > 0.0 && r.stop > 0.0) {
        return Err(format!(
            "{key}: logspace start = {}, stop = {}: both must be > 0 (they are the end values, not exponents)",
            fmt_value(r.start),
            fmt_value(r.stop)
        ));
    }
    if r.num == 1 {
        if r.start != r.stop {
            return Err(format!(
                "{key}: {which}.num = 1 needs start == stop (got {} and {})",
                fmt_value(r.start),
                fmt_value(r.stop)
            ));
        }
        return Ok(vec![r.start]);
    }
    if r.num > 100_000_000 {
        return Err(format!(
            "{key}: {which}.num = {} is too large (at most 1e8)",
            r.num
        ));
    }
    let n = r.num as usize;
    let last = (n - 1) as f64;
    Ok((0..n)
        .map(|i| {
            if i == 0 {
                r.start
            } else if i == n - 1 {
                r.stop
            } else if log {
                let (a, b) = (r.start.log10(), r.stop.log10());
                10f64.powf(a + (b - a) * i as f64 / last)
            } else {
                r.start + (r.stop - r.start) * i as f64 / last
            }
        })
        .collect())
}

/// Which block of the sweep a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: u64,
    /// The number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };
    /// The runs [start, stop) of this shard of a sweep of `runs` runs.
    pub fn range(self, runs: u64) -> (u64, u64) {
        shard_range(runs, self.index, self.count)
    }
}
