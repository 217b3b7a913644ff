//! `workloop compare REFERENCE.h5 OTHER`: another integrator's output against a reference,
//! point for point. The files are read by [`crate::io::series_in`]; everything read is
//! checked ([`StateSeries::check`]) before it is compared.
//!
//! OTHER holds the same run (from the initial state the reference names, at t = 0 the start
//! of an on-phase) at the reference's times, as either
//!
//! - **CSV** (any extension but .h5/.hdf5/.nc): lines starting with `#` are comments; the first
//!   other line is a header of column names separated by commas (or tabs, or semicolons:
//!   [`crate::io::csv_in`]); one row per time after it.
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
//!   above, at the root or in a group `/series` (a reference file itself is accepted), or a
//!   `workloop simulate` file's `/whole_run` (or `/steady_cycle`), whose root-model states
//!   x and xdot are recovered from l_m and v_m
//!   ([`crate::io::reference_h5::read_other_h5`]).
//!
//! The times must be the reference's, in the same order (to 1e-12 relative), or OTHER holds
//! more times among which are all the reference's (only those are compared); states missing
//! from OTHER are skipped (at least one must be present). For each state the comparison gives
//! the maximum and RMS absolute error, the maximum relative to the state's largest |value|,
//! the reference's own certified error bound (a difference below it is not resolved), and
//! how many significant digits agree.

use crate::error::Error;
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
    /// Significant digits of OTHER that agree with the reference: floor(-log10(max_rel)),
    /// at most the reference's own certified digits (beyond them a difference is not
    /// resolved), at most 16.
    pub digits: u32,
    /// `digits` is the reference's own limit: OTHER agrees to at least that.
    pub digits_at_reference_limit: bool,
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

impl StateSeries {
    /// Checks the series against its own sizes and values: every column as long as `t`,
    /// times finite and increasing, values finite. `what` names the file in the message.
    pub fn check(&self, what: &Path) -> Result<(), Error> {
        let bad = |m: String| Error::input(what, m);
        if self.names.len() != self.columns.len() {
            return Err(bad(format!(
                "{} names for {} columns",
                self.names.len(),
                self.columns.len()
            )));
        }
        for (n, c) in self.names.iter().zip(&self.columns) {
            if c.len() != self.t.len() {
                return Err(bad(format!(
                    "state `{n}` has {} values for {} times",
                    c.len(),
                    self.t.len()
                )));
            }
            if let Some(k) = c.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "state `{n}` is {} at time {k} (t = {}): not a finite number",
                    c[k], self.t[k]
                )));
            }
        }
        if let Some(k) = self.t.iter().position(|t| !t.is_finite()) {
            return Err(bad(format!(
                "time {k} is {}: not a finite number",
                self.t[k]
            )));
        }
        if let Some(k) = self.t.windows(2).position(|w| !(w[1] > w[0])) {
            return Err(bad(format!(
                "time {} ({}) does not follow time {k} ({}): times must increase",
                k + 1,
                self.t[k + 1],
                self.t[k]
            )));
        }
        Ok(())
    }
}

fn input_err(path: &Path, message: String) -> Error {
    Error::input(path, message)
}

/// Whether two times are the same (to 1e-12 relative, absolute below 1 s).
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(1.0)
}

/// For each of the reference's times, the index of the same time in `other`. OTHER holds
/// either exactly the reference's times, or more times among which are all the reference's
/// (a simulate file's whole run, 200 samples per cycle over every cycle).
fn matching_times(
    reference: &StateSeries,
    other: &StateSeries,
    other_path: &Path,
) -> Result<Vec<usize>, Error> {
    if reference.t.len() > other.t.len() {
        return Err(input_err(
            other_path,
            format!(
                "{} times, the reference has {} (give the reference's times; a simulate file \
                 holds the run from t = 0 with output.whole_run = true)",
                other.t.len(),
                reference.t.len()
            ),
        ));
    }
    if reference.t.len() == other.t.len() {
        for (k, (a, b)) in reference.t.iter().zip(&other.t).enumerate() {
            if !same_time(*a, *b) {
                return Err(input_err(
                    other_path,
                    format!("time {k} is {b}, the reference's is {a}"),
                ));
            }
        }
        return Ok((0..other.t.len()).collect());
    }
    // Both increase (checked): one pass.
    let mut at = Vec::with_capacity(reference.t.len());
    let mut j = 0;
    for (k, &a) in reference.t.iter().enumerate() {
        while j < other.t.len() && other.t[j] < a && !same_time(a, other.t[j]) {
            j += 1;
        }
        if j == other.t.len() || !same_time(a, other.t[j]) {
            return Err(input_err(
                other_path,
                format!(
                    "the reference's time {k} ({a} s) is not among its {} times ({} to {} s; \
                     a simulate file holds the run from t = 0 with output.whole_run = true)",
                    other.t.len(),
                    other.t[0],
                    other.t[other.t.len() - 1]
                ),
            ));
        }
        at.push(j);
        j += 1;
    }
    Ok(at)
}

/// The reference's states to compare: `only` (each a state of the reference, once), or
/// all of them. The error is the message for the flag `--states`.
pub fn chosen_states(
    reference: &StateSeries,
    only: Option<&[String]>,
) -> Result<Vec<String>, String> {
    let Some(only) = only else {
        return Ok(reference.names.clone());
    };
    if only.is_empty() {
        return Err("give at least one state".into());
    }
    for (k, n) in only.iter().enumerate() {
        if !reference.names.contains(n) {
            return Err(format!(
                "`{n}` is not a state of the reference (its states: {})",
                reference.names.join(", ")
            ));
        }
        if only[..k].contains(n) {
            return Err(format!("`{n}` is given twice"));
        }
    }
    Ok(only.to_vec())
}

/// Compares two series at the reference's times (OTHER may hold more times), on the states
/// `states` (from [`chosen_states`]): each must be a column of OTHER, which a state left
/// out silently would misreport as compared.
pub fn compare_series(
    reference: &StateSeries,
    other: &StateSeries,
    other_path: &Path,
    states: &[String],
) -> Result<Vec<ColumnErrors>, Error> {
    other.check(other_path)?;
    let (present, missing): (Vec<&str>, Vec<&str>) = states
        .iter()
        .map(String::as_str)
        .partition(|n| other.names.iter().any(|m| m == n));
    if !missing.is_empty() {
        return Err(input_err(
            other_path,
            if present.is_empty() {
                format!(
                    "none of the states compared ({}) is a column",
                    states.join(", ")
                )
            } else {
                format!(
                    "no column for the reference's state{} {} (it has {}; compare those alone with --states {})",
                    if missing.len() > 1 { "s" } else { "" },
                    missing.join(", "),
                    present.join(", "),
                    present.join(",")
                )
            },
        ));
    }
    let at = matching_times(reference, other, other_path)?;
    let mut out = Vec::new();
    for (i, name) in reference.names.iter().enumerate() {
        // Every state compared is a column (checked above).
        let Some(j) = other.names.iter().position(|n| n == name) else {
            continue;
        };
        if !states.contains(name) {
            continue;
        }
        let r = &reference.columns[i];
        let o: Vec<f64> = at.iter().map(|&k| other.columns[j][k]).collect();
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
        let max_rel = if mag > 0.0 { max_abs / mag } else { f64::NAN };
        let reference_error = reference.error.get(i).copied().flatten();
        let agree = if max_rel > 0.0 {
            (-max_rel.log10()).floor().clamp(0.0, 16.0) as u32
        } else {
            16
        };
        let limit = reference_error
            .filter(|e| *e > 0.0 && mag > 0.0)
            .map_or(16, |e| crate::reference::ladder::digits(e, mag));
        out.push(ColumnErrors {
            name: name.clone(),
            max_abs,
            t_max,
            rms: if r.is_empty() {
                0.0
            } else {
                (sum2 / r.len() as f64).sqrt()
            },
            max_rel,
            reference_error,
            digits: agree.min(limit),
            digits_at_reference_limit: limit <= agree,
        });
    }
    Ok(out)
}
