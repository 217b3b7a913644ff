//! `[model.prescribed_length]`: the root muscle with its length prescribed, the lab's work
//! loop ([`crate::model::prescribed_length`]), on the root model's `[muscle]`, `[curves]`
//! and `[scaling]` sections (the `[oscillator]` section is not used). The drive's frequency
//! is the excitation's, `excitation.frequency`.
//!
//! ```toml
//! [model]
//! formulation = "prescribed_length"
//! [model.prescribed_length]
//! waveform = "sine"        # "sine" (default), "sawtooth" or "table"
//! mean_length = 1.0        # L over l0, > 0, L + X <= 100 (default 1); sine and sawtooth
//! amplitude = 0.1          # X over l0, 0 < X < L (default 0.1); sine and sawtooth
//! phase = 0.0              # the length cycle's phase at the on-edge, in cycles, [0, 1]
//! # shortening_fraction = 0.5  # sawtooth only, in (0, 1) (default 0.5)
//! # file = "cycle.csv"        # table only: CSV `t,lh` over one period, t in [0, 1/f)
//! ```
//!
//! The table's file: a header line `t,lh` (comma, tab or semicolon separated, `#` comments;
//! further columns are ignored, [`crate::io::csv_in`]), then rows of the time (s, from the stimulation
//! on-edge, strictly increasing in [0, 1/f)) and the length over l0 (> 0, at most 100); at
//! least 4 rows.
//! A relative path is taken from the config file's directory. `phase` shifts it: lh(t) =
//! spline(t + phase / f).

use crate::config::formulation::{read_choice, read_params, root_of, Formulation, TableError};
use crate::config::LoadedConfig;
use crate::model::prescribed_length::{
    Drive, PeriodicSpline, PrescribedLength, Waveform, DEFAULTS, NAME, PARAMS,
};
use crate::model::{Model, Param};
use std::path::{Path, PathBuf};

/// The formulation.
pub struct PrescribedLengthFormulation;

const WAVEFORMS: [&str; 3] = ["sine", "sawtooth", "table"];
/// The drive's named key and its default (shared with `prescribed_mtu`).
pub const CHOICES: [(&str, &str); 1] = [("waveform", "sine")];

/// The table's string keys besides its numbers.
pub const DRIVE_KEYS: [&str; 2] = ["waveform", "file"];

/// The drive's numbers [L, X, phi, sigma] of a table whose drive parameters are `params`
/// (`prescribed_length`'s, or another formulation's with the same names) and whose other
/// keys, read elsewhere, are `other_keys`.
pub fn drive_values(
    table: &toml::Table,
    params: &[Param; 4],
    other_keys: &[&str],
) -> Result<Vec<f64>, TableError> {
    let mut other = DRIVE_KEYS.to_vec();
    other.extend(other_keys);
    read_params(table, params, &DEFAULTS, &other)
}

fn values(table: &toml::Table) -> Result<Vec<f64>, TableError> {
    drive_values(table, &PARAMS, &[])
}

/// Reads the table's CSV file `path` (t, lh) for frequency `f`: the spline over q = f t.
pub fn read_table(path: &Path, f: f64) -> Result<PeriodicSpline, String> {
    let bytes = crate::io::read::read_limited(path, crate::io::read::DATA_LIMIT)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let period = 1.0 / f;
    let mut q = Vec::new();
    let mut y = Vec::new();
    let records =
        crate::io::csv_in::records(&bytes).map_err(|e| format!("{} {e}", path.display()))?;
    let mut lines = records.into_iter();
    // The header names the columns t and lh (in any order, other columns ignored); comma,
    // tab or semicolon separated.
    let header = lines.next().map(|h| h.fields).unwrap_or_default();
    crate::io::csv_in::check_unique(&header).map_err(|m| format!("{} {m}", path.display()))?;
    let col = |n: &str| crate::io::csv_in::column(&header, n);
    let (Some(tc), Some(lc)) = (col("t"), col("lh")) else {
        return Err(format!(
            "{}: the first line must be `t,lh` (a header naming the columns t and lh; \
             comma, tab or semicolon separated)",
            path.display()
        ));
    };
    for r in lines {
        let bad = |what: &str| format!("{} line {}: {what}", path.display(), r.line);
        if r.fields.len() != header.len() {
            return Err(bad(&format!(
                "expected {} columns as the header ({}), got {}",
                header.len(),
                header.join(","),
                r.fields.len()
            )));
        }
        let (Ok(t), Ok(l)) = (r.fields[tc].parse::<f64>(), r.fields[lc].parse::<f64>()) else {
            return Err(bad("not two numbers t,lh"));
        };
        if !t.is_finite() || !(0.0..period).contains(&t) {
            return Err(bad(&format!(
                "t = {} must be in [0, 1/f) = [0, {period})",
                crate::model::param::fmt_value(t)
            )));
        }
        if !(l.is_finite() && l > 0.0) {
            return Err(bad(&format!(
                "lh = {} must be > 0",
                crate::model::param::fmt_value(l)
            )));
        }
        if let Some(last) = q.last() {
            if !(t * f > *last) {
                return Err(bad("t must increase strictly"));
            }
        }
        q.push(t * f);
        y.push(l);
    }
    if q.len() < 4 {
        return Err(format!(
            "{}: at least 4 samples are needed, found {}",
            path.display(),
            q.len()
        ));
    }
    PeriodicSpline::new(q, y).ok_or_else(|| format!("{}: no periodic spline", path.display()))
}

fn table_path(config: &LoadedConfig, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    match Path::new(&config.source_name).parent() {
        Some(dir) if Path::new(&config.source_name).is_file() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

/// The longest prescribed length, over l0: a hundred optimal lengths, far past any muscle
/// and the curves' data (below 2 l0), and short of the forces that overflow (the passive
/// curve is extrapolated linearly; at 1e300 l0 a run never ends).
pub const MAX_LENGTH: f64 = 100.0;

/// Reads and checks the drive of a table (`waveform`, `file` and the numbers `params`, as
/// `[model.prescribed_length]` has them), its other keys being `other_keys`: for every
/// formulation with a prescribed length.
pub fn read_drive(
    table: &toml::Table,
    config: &LoadedConfig,
    params: &[Param; 4],
    other_keys: &[&str],
) -> Result<Drive, TableError> {
    let v = drive_values(table, params, other_keys)?;
    let (mean_length, amplitude, phase, sigma) = (v[0], v[1], v[2], v[3]);
    let frequency = config.config.excitation.frequency;
    let kind = read_choice(table, CHOICES[0].0, &WAVEFORMS, CHOICES[0].1)?;
    let given = |k: &str| table.contains_key(k);
    if kind != "sawtooth" && given("shortening_fraction") {
        return Err(TableError::at(
            "shortening_fraction",
            format!("only for waveform = \"sawtooth\" (waveform = \"{kind}\")"),
        ));
    }
    if kind != "table" && given("file") {
        return Err(TableError::at(
            "file",
            format!("only for waveform = \"table\" (waveform = \"{kind}\")"),
        ));
    }
    let waveform = match kind {
        "table" => {
            for k in ["mean_length", "amplitude"] {
                if given(k) {
                    return Err(TableError::at(
                        k,
                        "not used with waveform = \"table\" (the file gives the length)",
                    ));
                }
            }
            let file = match table.get("file") {
                Some(toml::Value::String(s)) => s,
                Some(other) => {
                    return Err(TableError::at(
                        "file",
                        format!("{other}: must be a string, the path of a CSV file `t,lh`"),
                    ))
                }
                None => {
                    return Err(TableError::at(
                        "file",
                        "missing: waveform = \"table\" needs a CSV file `t,lh` over one period",
                    ))
                }
            };
            let sp = read_table(&table_path(config, file), frequency)
                .map_err(|m| TableError::at("file", m))?;
            if sp.range().0 <= 0.0 {
                return Err(TableError::at("file", "the length must stay > 0"));
            }
            if !(sp.range().1 <= MAX_LENGTH) {
                return Err(TableError::at(
                    "file",
                    format!(
                        "the length reaches {}: must stay at most {MAX_LENGTH} l0",
                        crate::config::num(sp.range().1)
                    ),
                ));
            }
            Waveform::Table(sp)
        }
        _ => {
            if !(mean_length + amplitude <= MAX_LENGTH) {
                return Err(TableError::at(
                    "mean_length",
                    format!(
                        "{}: with amplitude = {} the length reaches {}: must stay at most {MAX_LENGTH} l0",
                        crate::config::num(mean_length),
                        crate::config::num(amplitude),
                        crate::config::num(mean_length + amplitude)
                    ),
                )
                .between(&["amplitude"]));
            }
            if amplitude >= mean_length {
                return Err(TableError::at(
                    "amplitude",
                    format!(
                        "{}: must be below mean_length = {} (else the length goes <= 0)",
                        crate::config::num(amplitude),
                        crate::config::num(mean_length)
                    ),
                )
                .between(&["mean_length"]));
            }
            if kind == "sawtooth" {
                Waveform::Sawtooth { sigma }
            } else {
                Waveform::Sine
            }
        }
    };
    Ok(Drive {
        waveform,
        mean_length,
        amplitude,
        phase,
        frequency,
    })
}

impl Formulation for PrescribedLengthFormulation {
    fn choices(&self) -> &'static [(&'static str, &'static str)] {
        &CHOICES
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "the root muscle with its length prescribed (sine, sawtooth or table): the lab's work loop"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let d = read_drive(table, config, &PARAMS, &[])?;
        let root = root_of(config)?;
        Ok(Box::new(PrescribedLength::new(root, d)))
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let v = values(table).ok()?;
        PARAMS.iter().position(|q| q == p).map(|i| v[i])
    }
    fn on_root(&self) -> bool {
        true
    }
    fn uses_oscillator(&self) -> bool {
        false
    }
}
