//! `workloop compare REFERENCE.h5 OTHER`: another integrator's output against a reference,
//! point for point.
//!
//! OTHER holds the same run (from the initial state the reference names, at t = 0 the start
//! of an on-phase) at the reference's times, as either
//!
//! - **CSV** (any extension but .h5/.hdf5/.nc): lines starting with `#` are comments; the first
//!   other line is a header of column names separated by commas; one row per time after it.
//!   The time column is named `t` or `time` (seconds); state columns are named like the
//!   reference's states (`a`, `x` in m, `xdot` in m/s); other columns are ignored. Example:
//!
//!   ```text
//!   # my integrator, rtol 1e-8
//!   t,a,x,xdot
//!   0,0,0.02,0
//!   0.01,0.3451,0.0200012,0.000236
//!   ```
//!
//! - **HDF5** (.h5, .hdf5, .nc): 1-D f64 datasets `t` or `time` and one per state, named as
//!   above, at the root or in a group `/series` (a reference file itself is accepted).
//!
//! The times must be the reference's, in the same order (to 1e-12 relative); states missing
//! from OTHER are skipped (at least one must be present). For each state the comparison gives
//! the maximum and RMS absolute error, the maximum relative to the state's largest |value|,
//! and the reference's own certified error bound (a difference below it is not resolved).

use crate::error::Error;
use crate::io::reference_h5::{read_other_h5, read_reference};
use std::path::Path;

/// Errors of one state column.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ColumnErrors {
    /// The state's name.
    pub name: String,
    /// Maximum absolute error, in the state's units.
    pub max_abs: f64,
    /// Time of the maximum error.
    pub t_max: f64,
    /// Root mean square of the absolute error over the times.
    pub rms: f64,
    /// max_abs / max |reference value|.
    pub max_rel: f64,
    /// The reference's certified error bound for this state, when it has one.
    pub reference_error: Option<f64>,
}

/// A time series of named state columns (a reference's or another integrator's).
#[derive(Clone, Debug, Default)]
pub struct StateSeries {
    /// Times (s).
    pub t: Vec<f64>,
    /// State names, one per column.
    pub names: Vec<String>,
    /// One column of values per name, one value per time.
    pub columns: Vec<Vec<f64>>,
    /// Per column: the certified error bound (references only).
    pub error: Vec<Option<f64>>,
}

fn input_err(path: &Path, message: String) -> Error {
    Error::input(path, message)
}

fn read_csv(path: &Path) -> Result<StateSeries, Error> {
    let text =
        std::fs::read_to_string(path).map_err(|e| input_err(path, format!("cannot read: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| input_err(path, "no header line (t,a,x,xdot)".into()))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    let tcol = names
        .iter()
        .position(|n| n == "t" || n == "time")
        .ok_or_else(|| {
            input_err(
                path,
                format!("no time column `t` or `time` in the header `{header}`"),
            )
        })?;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for (lineno, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(input_err(
                path,
                format!(
                    "line {}: {} fields, the header has {}",
                    lineno + 1,
                    fields.len(),
                    names.len()
                ),
            ));
        }
        for (c, f) in cols.iter_mut().zip(&fields) {
            c.push(f.parse().map_err(|_| {
                input_err(path, format!("line {}: `{f}` is not a number", lineno + 1))
            })?);
        }
    }
    let t = cols[tcol].clone();
    let mut out = StateSeries {
        t,
        ..Default::default()
    };
    for (i, n) in names.iter().enumerate() {
        if i != tcol {
            out.names.push(n.clone());
            out.columns.push(cols[i].clone());
            out.error.push(None);
        }
    }
    Ok(out)
}

/// Reads OTHER (CSV or HDF5 by extension) for the states `wanted`.
pub fn read_other(path: &Path, wanted: &[String]) -> Result<StateSeries, Error> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if matches!(ext.as_str(), "h5" | "hdf5" | "nc") {
        read_other_h5(path, wanted)
    } else {
        read_csv(path)
    }
}

/// Compares two series at the same times.
pub fn compare_series(
    reference: &StateSeries,
    other: &StateSeries,
    other_path: &Path,
) -> Result<Vec<ColumnErrors>, Error> {
    if reference.t.len() != other.t.len() {
        return Err(input_err(
            other_path,
            format!(
                "{} times, the reference has {} (give the reference's times)",
                other.t.len(),
                reference.t.len()
            ),
        ));
    }
    for (k, (a, b)) in reference.t.iter().zip(&other.t).enumerate() {
        if (a - b).abs() > 1e-12 * a.abs().max(1.0) {
            return Err(input_err(
                other_path,
                format!("time {k} is {b}, the reference's is {a}"),
            ));
        }
    }
    let mut out = Vec::new();
    for (i, name) in reference.names.iter().enumerate() {
        let Some(j) = other.names.iter().position(|n| n == name) else {
            continue;
        };
        let (r, o) = (&reference.columns[i], &other.columns[j]);
        let mut max_abs = 0.0;
        let mut t_max = f64::NAN;
        let mut sum2 = 0.0;
        for k in 0..r.len() {
            let d = (o[k] - r[k]).abs();
            if d > max_abs || t_max.is_nan() {
                max_abs = d;
                t_max = reference.t[k];
            }
            sum2 += d * d;
        }
        let mag = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
        out.push(ColumnErrors {
            name: name.clone(),
            max_abs,
            t_max,
            rms: if r.is_empty() {
                0.0
            } else {
                (sum2 / r.len() as f64).sqrt()
            },
            max_rel: if mag > 0.0 { max_abs / mag } else { f64::NAN },
            reference_error: reference.error.get(i).copied().flatten(),
        });
    }
    if out.is_empty() {
        return Err(input_err(
            other_path,
            format!(
                "none of the reference's states ({}) is a column",
                reference.names.join(", ")
            ),
        ));
    }
    Ok(out)
}

/// `workloop compare`: reads both files and compares.
pub fn compare_files(reference: &Path, other: &Path) -> Result<Vec<ColumnErrors>, Error> {
    let r = read_reference(reference)?;
    let o = read_other(other, &r.names)?;
    compare_series(&r, &o, other)
}
