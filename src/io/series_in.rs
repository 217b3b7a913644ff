//! Time series read from files as [`StateSeries`]: another integrator's output (CSV or HDF5,
//! formats in [`crate::reference::compare`]) and reference files, for `workloop compare`.

use super::reference_h5::{read_other_h5, read_reference};
use crate::error::Error;
use crate::reference::compare::{chosen_states, compare_series, ColumnErrors, StateSeries};
use std::path::Path;

fn input_err(path: &Path, message: String) -> Error {
    Error::input(path, message)
}

fn read_csv(path: &Path) -> Result<StateSeries, Error> {
    let bytes = super::read::read_limited(path, super::read::DATA_LIMIT)
        .map_err(|e| Error::input_from(path, "cannot read", e))?;
    parse_csv(&bytes, path)
}

/// Parses CSV bytes (named `path` in messages) into a series: `#` comments, a header with
/// `t` or `time` and the state columns, one row per time; comma, tab or semicolon
/// separated ([`super::csv_in`]). The series is not yet checked ([`StateSeries::check`]).
pub fn parse_csv(bytes: &[u8], path: &Path) -> Result<StateSeries, Error> {
    let records = super::csv_in::records(bytes).map_err(|e| input_err(path, e.to_string()))?;
    let mut lines = records.into_iter();
    let header = lines
        .next()
        .ok_or_else(|| input_err(path, "no header line (t,a,x,xdot)".into()))?;
    let names = header.fields;
    super::csv_in::check_unique(&names).map_err(|m| input_err(path, m))?;
    let tcol = super::h5::TIME_NAMES
        .into_iter()
        .find_map(|n| names.iter().position(|h| h == n))
        .ok_or_else(|| {
            input_err(
                path,
                format!(
                    "no time column `t` or `time` in the header `{}`",
                    names.join(",")
                ),
            )
        })?;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for r in lines {
        if r.fields.len() != names.len() {
            return Err(input_err(
                path,
                format!(
                    "line {}: {} fields, the header has {}",
                    r.line,
                    r.fields.len(),
                    names.len()
                ),
            ));
        }
        for (c, f) in cols.iter_mut().zip(&r.fields) {
            c.push(
                f.parse().map_err(|_| {
                    input_err(path, format!("line {}: `{f}` is not a number", r.line))
                })?,
            );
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

/// `workloop compare`: reads both files, checks them against their own sizes, and compares
/// the states `only` (all the reference's when None).
pub fn compare_files(
    reference: &Path,
    other: &Path,
    only: Option<&[String]>,
) -> Result<Vec<ColumnErrors>, Error> {
    let r = read_reference(reference)?;
    r.check(reference)?;
    let states = chosen_states(&r, only).map_err(|m| Error::flag("--states", m))?;
    let o = read_other(other, &states)?;
    compare_series(&r, &o, other, &states)
}
