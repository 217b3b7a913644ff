//! The user's output times (`reference --times`).

use crate::error::Error;
use std::path::Path;

/// Parses `--times`: the name of an existing file, or a comma-separated list. A file holds
/// numbers separated by commas, spaces or newlines; `#` starts a comment. The times (s,
/// absolute, from the initial state at t = 0) must be finite and >= 0; they are sorted.
pub fn parse_times(arg: &str) -> Result<Vec<f64>, Error> {
    let path = Path::new(arg);
    let (text, source) = if path.is_file() {
        (
            crate::io::read::read_limited_string(path, crate::io::read::DATA_LIMIT)
                .map_err(|e| Error::input_from(path, "cannot read times", e))?,
            arg.to_string(),
        )
    } else {
        (arg.to_string(), "--times".to_string())
    };
    // From a file, the file is wrong; from the list, the flag's value is.
    let bad = |m: String| {
        if source == "--times" {
            Error::flag("--times", m)
        } else {
            Error::input(&source, m)
        }
    };
    let mut times = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("");
        for tok in line.split(|c: char| c == ',' || c.is_whitespace()) {
            if tok.is_empty() {
                continue;
            }
            let t: f64 = tok
                .parse()
                .map_err(|_| bad(format!("`{tok}` is not a time (a number of seconds)")))?;
            if !t.is_finite() || t < 0.0 {
                return Err(bad(format!("time {tok} must be finite and >= 0")));
            }
            times.push(t);
        }
    }
    if times.is_empty() {
        return Err(bad("no times given".into()));
    }
    times.sort_by(f64::total_cmp);
    // A time given twice would be two samples at one time, which no reader of the series
    // (`compare` among them) takes.
    if let Some(w) = times.windows(2).find(|w| w[0] == w[1]) {
        return Err(bad(format!(
            "time {} is given twice: each output time once",
            crate::model::param::fmt_value(w[1])
        )));
    }
    Ok(times)
}
