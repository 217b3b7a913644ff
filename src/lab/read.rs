//! Readers for measured work loops: CSV and Aurora Scientific DMC `.ddf` files, into a
//! [`Recording`] in SI units (s, m, N).
//!
//! # CSV
//!
//! A header row, then one row per sample; `#` starts a comment line, blank lines are skipped,
//! fields may be separated by commas (the default), tabs or semicolons (whichever the header
//! holds, in that order). Columns are chosen by name or 1-based index (`--time`, `--length`,
//! `--force`, `--stim`); by default the first column named `time`/`t`, `length`/`l`/
//! `position`, `force`/`f`, and (optional) `stim`/`stimulus`, case-insensitively.
//!
//! Every column of time, length and force states its unit, either in its header name
//! (`length_mm`, `length (mm)` or `length [mm]`) or by a flag (`--length-units mm`); when
//! both are given they must agree. Units allowed: time `s`, `ms`; length `m`, `cm`, `mm`,
//! `um`; force `N`, `mN`, `uN`. A stimulus column is unitless: a sample is "on" when its
//! value is above 0.5 (0/1 or TTL volts both work).
//!
//! # DDF (DMC "Data File", text)
//!
//! The layout that workloopR's `read_ddf` reads (rOpenSci workloopR,
//! `R/data_import_functions.R`): a first line matching `DMC… Data File`; header lines, one
//! of them `Sample Frequency (Hz): F`; a `Calibration Data` section of tab-separated rows
//! whose first field is the row's name (`Channel`, `Units`, `Scale (units/V)`,
//! `Offset (volts)`, further rows ignored), ending at the `Comments` line; an optional
//! `Protocol` section (kept as text); and `Test Data in Volts`, then a tab-separated header
//! (`Sample`, the channels such as `AI0`…`AO1`, `Stim`) and one row per sample.
//!
//! A channel is converted from volts exactly as workloopR's `rescale_data` does:
//! `value = (volts + offset) * scale`, with the channel's `Offset` (V) and `Scale`
//! (units/V), then from the channel's `Units` to SI. The length channel is `Lin` if the data
//! has one, else `AI0`; the force channel `Fin`, else `AI1` (workloopR's columns 2 and 3);
//! `--length`/`--force` choose another by name or 1-based index among the data columns. The
//! stimulus is the `Stim` column when present (not rescaled). Time is `Sample / F`
//! (workloopR numbers rows from 1, so its times are later by one sample period, which
//! changes no duration, work or power). A DDF position is the lever's position, not the
//! muscle's length, so a strain needs `--l0`.

use crate::error::Error;
use crate::model::param::fmt_value;
use std::path::{Path, PathBuf};

/// The file formats read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma- (tab-, semicolon-) separated values with a header row.
    Csv,
    /// Aurora Scientific DMC data file (text).
    Ddf,
}

impl Format {
    /// The format's name as the command line takes it.
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Ddf => "ddf",
        }
    }

    /// The format a file name implies: `.ddf` is DDF, anything else CSV.
    pub fn from_path(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("ddf") => Format::Ddf,
            _ => Format::Csv,
        }
    }
}

/// A column chosen by name (case-insensitive; the name with or without its unit) or by
/// 1-based index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ColumnSpec {
    /// A header name.
    Name(String),
    /// A 1-based column index.
    Index(usize),
}

impl ColumnSpec {
    /// Digits are an index, anything else a name.
    pub fn parse(s: &str) -> ColumnSpec {
        let s = s.trim();
        match s.parse::<usize>() {
            Ok(i) => ColumnSpec::Index(i),
            Err(_) => ColumnSpec::Name(s.to_string()),
        }
    }
}

/// What to read and how.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// The format; None: by extension ([`Format::from_path`]).
    pub format: Option<Format>,
    /// The time column (CSV only: a DDF's time is its sample number over its frequency).
    pub time: Option<ColumnSpec>,
    /// The length column (CSV) or channel (DDF).
    pub length: Option<ColumnSpec>,
    /// The force column or channel.
    pub force: Option<ColumnSpec>,
    /// The stimulus column (optional).
    pub stim: Option<ColumnSpec>,
    /// The time unit, when the header does not state it.
    pub time_units: Option<String>,
    /// The length unit, when the header (or calibration) does not state it.
    pub length_units: Option<String>,
    /// The force unit, when the header (or calibration) does not state it.
    pub force_units: Option<String>,
}

/// A column as read: its name in the file and the unit its values were in.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ColumnInfo {
    /// The header name (CSV) or channel (DDF).
    pub name: String,
    /// The unit of the file's values (after a DDF's volts are rescaled).
    pub unit: String,
}

/// A recording in SI units, one entry per sample.
#[derive(Clone, Debug)]
pub struct Recording {
    /// The file read.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Time (s), strictly increasing.
    pub t: Vec<f64>,
    /// Length (m): the muscle's length (CSV) or the lever's position (DDF).
    pub length: Vec<f64>,
    /// Force (N).
    pub force: Vec<f64>,
    /// The stimulus column's values (unitless), if there is one.
    pub stim: Option<Vec<f64>>,
    /// Whether `length` is an absolute length (CSV), so that a strain relative to its mean
    /// means something; a DDF position is not.
    pub absolute_length: bool,
    /// The columns read: time, length, force, stimulus.
    pub columns: Columns,
    /// The file line of each sample (1-based), for messages.
    pub lines: Vec<usize>,
    /// A DDF's protocol section, verbatim (empty for CSV).
    pub protocol: String,
}

/// The columns a recording was read from.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Columns {
    /// Time.
    pub time: ColumnInfo,
    /// Length.
    pub length: ColumnInfo,
    /// Force.
    pub force: ColumnInfo,
    /// Stimulus, if any.
    pub stim: Option<ColumnInfo>,
}

/// What a column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Time.
    Time,
    /// Length.
    Length,
    /// Force.
    Force,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Time => "time",
            Quantity::Length => "length",
            Quantity::Force => "force",
        }
    }

    fn flag(self) -> &'static str {
        match self {
            Quantity::Time => "--time-units",
            Quantity::Length => "--length-units",
            Quantity::Force => "--force-units",
        }
    }

    /// The units allowed, with their factor to SI.
    pub fn units(self) -> &'static [(&'static str, f64)] {
        match self {
            Quantity::Time => &[("s", 1.0), ("ms", 1e-3)],
            Quantity::Length => &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("um", 1e-6)],
            Quantity::Force => &[("N", 1.0), ("mN", 1e-3), ("uN", 1e-6)],
        }
    }

    fn allowed(self) -> String {
        self.units()
            .iter()
            .map(|u| u.0)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The factor from `unit` to SI, if `unit` is one of this quantity's.
    pub fn factor(self, unit: &str) -> Option<f64> {
        self.units().iter().find(|u| u.0 == unit).map(|u| u.1)
    }

    fn example(self) -> &'static str {
        match self {
            Quantity::Time => "s",
            Quantity::Length => "mm",
            Quantity::Force => "mN",
        }
    }

    fn default_names(self) -> &'static [&'static str] {
        match self {
            Quantity::Time => &["time", "t"],
            Quantity::Length => &["length", "l", "position"],
            Quantity::Force => &["force", "f"],
        }
    }
}

fn is_any_unit(u: &str) -> bool {
    [Quantity::Time, Quantity::Length, Quantity::Force]
        .iter()
        .any(|q| q.factor(u).is_some())
}

/// A header name split into its base name and the unit it states: `length (mm)`,
/// `length [mm]` and `length_mm` are all ("length", Some("mm")); a `_` suffix counts only if
/// it is a known unit.
pub fn split_unit(name: &str) -> (String, Option<String>) {
    let name = name.trim();
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(inner) = name.strip_suffix(close) {
            if let Some(at) = inner.rfind(open) {
                return (
                    inner[..at].trim().to_string(),
                    Some(inner[at + 1..].trim().to_string()),
                );
            }
        }
    }
    if let Some((base, unit)) = name.rsplit_once('_') {
        if !base.is_empty() && is_any_unit(unit) {
            return (base.to_string(), Some(unit.to_string()));
        }
    }
    (name.to_string(), None)
}

/// Reads `path` as `opts` say; the recording is checked (at least 3 samples, time strictly
/// increasing, every value finite).
pub fn read_recording(path: &Path, opts: &ReadOptions) -> Result<Recording, Error> {
    let bytes = crate::io::read::read_limited(path, crate::io::read::DATA_LIMIT)
        .map_err(|e| Error::input_from(path, "cannot read", e))?;
    let format = opts.format.unwrap_or_else(|| Format::from_path(path));
    let rec = match format {
        Format::Csv => parse_csv(&bytes, path, opts)?,
        Format::Ddf => parse_ddf(&String::from_utf8_lossy(&bytes), path, opts)?,
    };
    check(&rec)?;
    Ok(rec)
}

/// The column `spec` (or the first with a default name of `q`) among `names`: its index.
fn find_column(
    path: &Path,
    names: &[String],
    spec: Option<&ColumnSpec>,
    defaults: &[&str],
    what: &str,
    flag: &str,
) -> Result<Option<usize>, Error> {
    let listed = || names.join(", ");
    match spec {
        Some(ColumnSpec::Index(i)) => {
            if *i >= 1 && *i <= names.len() {
                Ok(Some(i - 1))
            } else {
                Err(Error::input(
                    path,
                    format!(
                        "{flag} {i}: no such column; indices run from 1 to {} ({})",
                        names.len(),
                        listed()
                    ),
                ))
            }
        }
        Some(ColumnSpec::Name(n)) => {
            let exact = names.iter().position(|h| h.trim().eq_ignore_ascii_case(n));
            let base = || {
                names
                    .iter()
                    .position(|h| split_unit(h).0.eq_ignore_ascii_case(n))
            };
            match exact.or_else(base) {
                Some(i) => Ok(Some(i)),
                None => Err(Error::input(
                    path,
                    format!("{flag} {n}: no such column; the columns are {}", listed()),
                )),
            }
        }
        None => Ok(defaults.iter().find_map(|d| {
            names
                .iter()
                .position(|h| split_unit(h).0.eq_ignore_ascii_case(d))
        }))
        .and_then(|found| match (found, what) {
            (Some(i), _) => Ok(Some(i)),
            (None, "stimulus") => Ok(None),
            (None, _) => Err(Error::input(
                path,
                format!(
                    "no {what} column (none is named {}); the columns are {}; choose one with {flag} NAME or INDEX",
                    defaults
                        .iter()
                        .map(|d| format!("`{d}`"))
                        .collect::<Vec<_>>()
                        .join(" or "),
                    listed()
                ),
            )),
        }),
    }
}

/// The unit of a column of `q` named `column`: the one `stated` (header or calibration),
/// the flag's, or both when they agree. Returns the unit and its factor to SI.
fn resolve_unit(
    path: &Path,
    q: Quantity,
    column: &str,
    stated: Option<&str>,
    flag: Option<&str>,
    source: &str,
) -> Result<(String, f64), Error> {
    let stated = stated.map(str::trim).filter(|s| !s.is_empty());
    if let Some(f) = flag {
        if q.factor(f).is_none() {
            return Err(Error::flag(
                q.flag(),
                format!("`{f}` is not a {} unit; allowed: {}", q.name(), q.allowed()),
            ));
        }
    }
    match (stated, flag) {
        (Some(s), Some(f)) if s != f => Err(Error::input(
            path,
            format!(
                "{} `{column}` is in `{s}` ({source}) but {} says `{f}`; give one or make them agree",
                q.name(),
                q.flag()
            ),
        )),
        (_, Some(f)) => Ok((f.to_string(), q.factor(f).unwrap_or(1.0))),
        (Some(s), None) => match q.factor(s) {
            Some(k) => Ok((s.to_string(), k)),
            None => Err(Error::input(
                path,
                format!(
                    "{} `{column}`: unit `{s}` ({source}) is not a {} unit; allowed: {} (or pass {} to override)",
                    q.name(),
                    q.name(),
                    q.allowed(),
                    q.flag()
                ),
            )),
        },
        (None, None) => Err(Error::input(
            path,
            format!(
                "{} column `{column}` states no unit: name it like `{}_{}` or `{} ({})`, or pass {} (allowed: {})",
                q.name(),
                q.name(),
                q.example(),
                q.name(),
                q.example(),
                q.flag(),
                q.allowed()
            ),
        )),
    }
}

/// A field as a finite number, or an error naming the line and column.
fn number(path: &Path, line: usize, column: &str, field: &str) -> Result<f64, Error> {
    let f = field.trim();
    if f.is_empty() {
        return Err(Error::input(
            path,
            format!("line {line}, column `{column}`: empty cell; a number is needed"),
        ));
    }
    match f.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::input(
            path,
            format!("line {line}, column `{column}`: `{f}` is not a finite number"),
        )),
        Err(_) => Err(Error::input(
            path,
            format!("line {line}, column `{column}`: `{f}` is not a number"),
        )),
    }
}

/// Parses CSV bytes (named `path` in messages); see the module documentation.
pub fn parse_csv(bytes: &[u8], path: &Path, opts: &ReadOptions) -> Result<Recording, Error> {
    // The delimiter is the header line's ([`crate::io::csv_in`]).
    let mut records = crate::io::csv_in::records(bytes)
        .map_err(|e| Error::input(path, e.to_string()))?
        .into_iter();
    let names: Vec<String> = records
        .next()
        .ok_or_else(|| Error::input(path, "no header row (e.g. `time_s,length_mm,force_mN`)"))?
        .fields;
    crate::io::csv_in::check_unique(&names).map_err(|m| Error::input(path, m))?;
    let pick = |spec: Option<&ColumnSpec>, q: Option<Quantity>, flag: &str| {
        let (defaults, what) = match q {
            Some(q) => (q.default_names(), q.name()),
            None => (&["stim", "stimulus"][..], "stimulus"),
        };
        find_column(path, &names, spec, defaults, what, flag)
    };
    let tc = pick(opts.time.as_ref(), Some(Quantity::Time), "--time")?.unwrap_or(0);
    let lc = pick(opts.length.as_ref(), Some(Quantity::Length), "--length")?.unwrap_or(0);
    let fc = pick(opts.force.as_ref(), Some(Quantity::Force), "--force")?.unwrap_or(0);
    let sc = pick(opts.stim.as_ref(), None, "--stim")?;
    let unit = |q: Quantity, c: usize, flag: &Option<String>| {
        resolve_unit(
            path,
            q,
            &names[c],
            split_unit(&names[c]).1.as_deref(),
            flag.as_deref(),
            "its header",
        )
    };
    let (tu, tk) = unit(Quantity::Time, tc, &opts.time_units)?;
    let (lu, lk) = unit(Quantity::Length, lc, &opts.length_units)?;
    let (fu, fk) = unit(Quantity::Force, fc, &opts.force_units)?;
    let mut rec = Recording {
        path: path.to_path_buf(),
        format: Format::Csv,
        t: Vec::new(),
        length: Vec::new(),
        force: Vec::new(),
        stim: sc.map(|_| Vec::new()),
        absolute_length: true,
        columns: Columns {
            time: ColumnInfo {
                name: names[tc].clone(),
                unit: tu,
            },
            length: ColumnInfo {
                name: names[lc].clone(),
                unit: lu,
            },
            force: ColumnInfo {
                name: names[fc].clone(),
                unit: fu,
            },
            stim: sc.map(|c| ColumnInfo {
                name: names[c].clone(),
                unit: "1".into(),
            }),
        },
        lines: Vec::new(),
        protocol: String::new(),
    };
    for rec_line in records {
        let (line, r) = (rec_line.line, rec_line.fields);
        if r.len() != names.len() {
            return Err(Error::input(
                path,
                format!(
                    "line {line}: {} fields, the header has {} ({})",
                    r.len(),
                    names.len(),
                    names.join(", ")
                ),
            ));
        }
        let get = |c: usize| number(path, line, &names[c], &r[c]);
        rec.t.push(get(tc)? * tk);
        rec.length.push(get(lc)? * lk);
        rec.force.push(get(fc)? * fk);
        if let (Some(c), Some(s)) = (sc, rec.stim.as_mut()) {
            s.push(get(c)?);
        }
        rec.lines.push(line);
    }
    Ok(rec)
}

/// The fields of a tab-separated line, trimmed.
fn tabs(line: &str) -> Vec<&str> {
    line.split('\t').map(str::trim).collect()
}

/// Parses the text of a DMC data file (named `path` in messages); see the module
/// documentation.
pub fn parse_ddf(text: &str, path: &Path, opts: &ReadOptions) -> Result<Recording, Error> {
    let lines: Vec<&str> = text.lines().collect();
    let err = |m: String| Error::input(path, m);
    let first = lines.first().copied().unwrap_or("");
    let is_dmc = first
        .find("DMC")
        .is_some_and(|at| first[at..].contains("Data File"));
    if !is_dmc {
        return Err(err(format!(
            "line 1: `{}` is not a DMC data file's first line (e.g. `DMCv5.3 Data File`)",
            first.chars().take(60).collect::<String>()
        )));
    }
    if opts.time.is_some() || opts.time_units.is_some() {
        return Err(Error::flag(
            if opts.time.is_some() {
                "--time"
            } else {
                "--time-units"
            },
            "a DDF file's time is its sample number over its sample frequency; --time and --time-units are for CSV",
        ));
    }
    let find = |from: usize, what: &str| (from..lines.len()).find(|&i| lines[i].contains(what));
    let cal = find(1, "Calibration Data").ok_or_else(|| {
        err("no `Calibration Data` section: the calibration (Units, Scale, Offset per channel) is missing".into())
    })?;
    // The sample frequency, in the header (before the calibration).
    let (fs_line, fs_text) = (1..cal)
        .find(|&i| lines[i].trim_start().starts_with("Sample Frequency"))
        .map(|i| (i, lines[i]))
        .ok_or_else(|| {
            err(format!(
                "no `Sample Frequency (Hz): F` line in the header (lines 2 to {cal})"
            ))
        })?;
    let fs_value = fs_text.rsplit(':').next().unwrap_or("").trim();
    let fs = match fs_value.split_whitespace().next().map(str::parse::<f64>) {
        Some(Ok(f)) if f.is_finite() && f > 0.0 => f,
        _ => {
            return Err(err(format!(
                "line {}: sample frequency `{fs_value}` is not a positive number of Hz",
                fs_line + 1
            )))
        }
    };
    // Calibration rows: from after the section's line to the comments (or the next section).
    let cal_end = (cal + 1..lines.len())
        .find(|&i| {
            let l = lines[i];
            l.contains("Comments")
                || l.contains("Protocol")
                || l.contains("Test Data")
                || l.trim().is_empty()
        })
        .unwrap_or(lines.len());
    let mut rows: Vec<(String, usize, Vec<&str>)> = Vec::new();
    for (i, l) in lines.iter().enumerate().take(cal_end).skip(cal + 1) {
        let f = tabs(l);
        let key = f[0].split_whitespace().next().unwrap_or("").to_string();
        rows.push((key, i + 1, f[1..].to_vec()));
    }
    let row = |key: &str, full: &str| {
        rows.iter()
            .find(|r| r.0.eq_ignore_ascii_case(key))
            .ok_or_else(|| {
                err(format!(
                    "the calibration (lines {} to {}) has no `{full}` row; it needs Channel, Units, Scale (units/V) and Offset (volts)",
                    cal + 1,
                    cal_end
                ))
            })
    };
    let channels = row("Channel", "Channel")?;
    let units = row("Units", "Units")?;
    let scales = row("Scale", "Scale (units/V)")?;
    let offsets = row("Offset", "Offset (volts)")?;
    let protocol = match find(cal_end, "Protocol") {
        Some(p) => {
            let body: Vec<&str> = lines[p + 1..]
                .iter()
                .skip_while(|l| l.trim().is_empty())
                .take_while(|l| !l.trim().is_empty())
                .copied()
                .collect();
            body.join("\n")
        }
        None => String::new(),
    };
    let data = find(cal_end, "Test Data").ok_or_else(|| {
        err(format!(
            "no `Test Data in Volts` section after line {cal_end}: the file is truncated or not a DMC data file"
        ))
    })?;
    let header_at = (data + 1..lines.len())
        .find(|&i| !lines[i].trim().is_empty())
        .ok_or_else(|| {
            err(format!(
                "line {}: `Test Data` has no column header (Sample, AI0, ..., Stim): the file is truncated",
                data + 1
            ))
        })?;
    let names: Vec<String> = tabs(lines[header_at])
        .into_iter()
        .map(str::to_string)
        .collect();
    let has = |n: &str| names.iter().any(|h| h.eq_ignore_ascii_case(n));
    let default_l = if has("Lin") { "Lin" } else { "AI0" };
    let default_f = if has("Fin") { "Fin" } else { "AI1" };
    let lc = find_column(
        path,
        &names,
        Some(
            opts.length
                .as_ref()
                .unwrap_or(&ColumnSpec::Name(default_l.into())),
        ),
        &[],
        "length",
        "--length",
    )?
    .unwrap_or(0);
    let fc = find_column(
        path,
        &names,
        Some(
            opts.force
                .as_ref()
                .unwrap_or(&ColumnSpec::Name(default_f.into())),
        ),
        &[],
        "force",
        "--force",
    )?
    .unwrap_or(0);
    let sc = find_column(
        path,
        &names,
        opts.stim.as_ref(),
        &["stim"],
        "stimulus",
        "--stim",
    )?;
    let sample_col = names.iter().position(|h| h.eq_ignore_ascii_case("Sample"));
    // Calibration of a data column: (scale, offset, unit).
    let calibration = |c: usize, q: Quantity| -> Result<(f64, f64, String, f64), Error> {
        let name = &names[c];
        let k = channels
            .2
            .iter()
            .position(|ch| ch.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                err(format!(
                    "channel `{name}` has no calibration: the Calibration Data (line {}) lists {}",
                    channels.1,
                    channels.2.join(", ")
                ))
            })?;
        let value = |r: &(String, usize, Vec<&str>), what: &str| -> Result<f64, Error> {
            let f = r.2.get(k).copied().unwrap_or("");
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(format!(
                    "line {}: the {what} of channel `{name}` is `{f}`, not a number",
                    r.1
                ))),
            }
        };
        let scale = value(scales, "scale (units/V)")?;
        let offset = value(offsets, "offset (volts)")?;
        let stated = units.2.get(k).copied();
        let flag = match q {
            Quantity::Length => opts.length_units.as_deref(),
            _ => opts.force_units.as_deref(),
        };
        let (unit, factor) = resolve_unit(
            path,
            q,
            name,
            stated,
            flag,
            &format!("Calibration Data Units, line {}", units.1),
        )?;
        Ok((scale, offset, unit, factor))
    };
    let (l_scale, l_offset, lu, lk) = calibration(lc, Quantity::Length)?;
    let (f_scale, f_offset, fu, fk) = calibration(fc, Quantity::Force)?;
    let mut rec = Recording {
        path: path.to_path_buf(),
        format: Format::Ddf,
        t: Vec::new(),
        length: Vec::new(),
        force: Vec::new(),
        stim: sc.map(|_| Vec::new()),
        absolute_length: false,
        columns: Columns {
            time: ColumnInfo {
                name: sample_col.map_or("(row)".into(), |c| names[c].clone()),
                unit: format!("1/({fs} Hz)"),
            },
            length: ColumnInfo {
                name: names[lc].clone(),
                unit: lu,
            },
            force: ColumnInfo {
                name: names[fc].clone(),
                unit: fu,
            },
            stim: sc.map(|c| ColumnInfo {
                name: names[c].clone(),
                unit: "1".into(),
            }),
        },
        lines: Vec::new(),
        protocol,
    };
    let mut row_index = 0usize;
    for (i, l) in lines.iter().enumerate().skip(header_at + 1) {
        if l.trim().is_empty() {
            continue;
        }
        let line = i + 1;
        let f = tabs(l);
        if f.len() != names.len() {
            return Err(err(format!(
                "line {line}: {} fields, the Test Data header (line {}) has {}: the file is truncated or damaged",
                f.len(),
                header_at + 1,
                names.len()
            )));
        }
        let get = |c: usize| number(path, line, &names[c], f[c]);
        let sample = match sample_col {
            Some(c) => get(c)?,
            None => row_index as f64,
        };
        // Finite inputs can still overflow here (a huge scale or offset, a tiny frequency):
        // every value of a recording is finite.
        let t = sample / fs;
        if !t.is_finite() {
            return Err(err(format!(
                "line {line}: sample {sample} at {fs} Hz is at t = {t} s, not a finite time"
            )));
        }
        rec.t.push(t);
        // workloopR, rescale_data: (raw + offset) * scale.
        let rescaled = |c: usize, offset: f64, scale: f64, k: f64, unit: &str| {
            let volts = get(c)?;
            let v = (volts + offset) * scale * k;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(format!(
                    "line {line}, channel `{}`: ({} V + offset {} V) * scale {} {unit}/V = {v}, not a finite value",
                    names[c],
                    fmt_value(volts),
                    fmt_value(offset),
                    fmt_value(scale)
                )))
            }
        };
        rec.length.push(rescaled(
            lc,
            l_offset,
            l_scale,
            lk,
            &rec.columns.length.unit,
        )?);
        rec.force.push(rescaled(
            fc,
            f_offset,
            f_scale,
            fk,
            &rec.columns.force.unit,
        )?);
        if let (Some(c), Some(s)) = (sc, rec.stim.as_mut()) {
            s.push(get(c)?);
        }
        rec.lines.push(line);
        row_index += 1;
    }
    Ok(rec)
}

/// The checks every recording passes: at least 3 samples, time strictly increasing.
fn check(rec: &Recording) -> Result<(), Error> {
    let n = rec.t.len();
    if n < 3 {
        return Err(Error::input(
            &rec.path,
            format!("{n} samples; at least 3 are needed (and a few cycles' worth for an analysis)"),
        ));
    }
    for k in 1..n {
        if !(rec.t[k] > rec.t[k - 1]) {
            return Err(Error::input(
                &rec.path,
                format!(
                    "line {}: time {} s does not increase (the sample before is at {} s); time must increase strictly",
                    rec.lines[k], rec.t[k], rec.t[k - 1]
                ),
            ));
        }
    }
    Ok(())
}
