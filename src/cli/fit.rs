//! `workloop fit`: a curve's physiological parameters fitted to (x, y) data.
//!
//! DATA is a CSV file of two columns, x and y. Lines starting with `#` are comments, and a
//! first line that is not numeric is taken as a header.

use crate::config::points_toml;
use crate::fit::curve_fit::fit_curve;
use crate::io::plot::{self, Figure, Mark, Panel, Series};
use crate::model::bezier::Point;
use crate::model::curves::CurveKind;
use crate::Error;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, clap::ValueEnum)]
enum Curve {
    ForceVelocity,
    ActiveForceLength,
    PassiveForceLength,
}

#[derive(clap::Args)]
pub struct Args {
    /// Which curve to fit.
    #[arg(long, value_enum)]
    curve: Curve,
    /// CSV of x, y (comma, tab or semicolon separated; an optional header row; further
    /// columns ignored).
    data: PathBuf,
    /// The x column: a header name or a 1-based index (default: `x`, else the first).
    #[arg(long, value_name = "COL")]
    x: Option<String>,
    /// The y column: a header name or a 1-based index (default: `y`, else the second).
    #[arg(long, value_name = "COL")]
    y: Option<String>,
    /// Write the plot of data and curve to STEM.png, STEM.svg and STEM.pdf (default: fit-CURVE).
    #[arg(short = 'o', long = "output", value_name = "STEM")]
    output: Option<PathBuf>,
    /// Seed of the global optimiser.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Objective evaluations at most.
    #[arg(long, default_value_t = 20_000)]
    max_evals: usize,
    /// Overwrite existing plot files.
    #[arg(long)]
    force: bool,
}

/// The most evaluations one fit may spend (10^8: hours at the rates measured here).
const MAX_EVALS: usize = 100_000_000;

/// The largest |value| in a data file: curves are of normalised quantities, and the plot's
/// axes must be drawable.
const MAX_DATA: f64 = 1e3;

/// Reads x, y pairs, one row per pair (CSV: comma, tab or semicolon separated, `#`
/// comments, [`crate::io::csv_in`]). An optional header row names the columns; x and y are
/// the columns `x_col` and `y_col` (a header name or a 1-based index), by default those
/// named `x` and `y`, else the first two. Further columns (an SD) are ignored.
pub fn read_csv(
    path: &Path,
    x_col: Option<&str>,
    y_col: Option<&str>,
) -> Result<Vec<Point>, Error> {
    let bytes = crate::io::read::read_limited(path, crate::io::read::DATA_LIMIT)
        .map_err(|e| Error::input_from(path, "cannot read", e))?;
    parse_csv(path, &bytes, x_col, y_col)
}

/// The x, y pairs of `bytes` (the file `path`, named in errors), as [`read_csv`] reads them.
pub fn parse_csv(
    path: &Path,
    bytes: &[u8],
    x_col: Option<&str>,
    y_col: Option<&str>,
) -> Result<Vec<Point>, Error> {
    let bad = |m: String| Error::input(path, m);
    let records = crate::io::csv_in::records(bytes).map_err(|e| bad(e.to_string()))?;
    let numbers = |r: &crate::io::csv_in::Record| -> Option<Vec<f64>> {
        r.fields.iter().map(|f| f.parse::<f64>().ok()).collect()
    };
    // A first row that is not all numbers is the header.
    let header: Option<Vec<String>> = records
        .first()
        .filter(|r| numbers(r).is_none())
        .map(|r| r.fields.clone());
    let width = header
        .as_ref()
        .map(Vec::len)
        .or_else(|| records.first().map(|r| r.fields.len()))
        .unwrap_or(2);
    let names: Vec<String> = header
        .clone()
        .unwrap_or_else(|| (1..=width).map(|i| i.to_string()).collect());
    let pick = |spec: Option<&str>, default_name: &str, default_index: usize, flag: &str| match spec
    {
        Some(s) => crate::io::csv_in::column(&names, s).ok_or_else(|| {
            bad(format!(
                "{flag} {s}: no such column; the columns are {} (a name or a 1-based index)",
                names.join(", ")
            ))
        }),
        None => Ok(header
            .as_ref()
            .and_then(|h| h.iter().position(|n| n.eq_ignore_ascii_case(default_name)))
            .unwrap_or(default_index)),
    };
    if let Some(h) = &header {
        crate::io::csv_in::check_unique(h).map_err(bad)?;
    }
    let xc = pick(x_col, "x", 0, "--x")?;
    let yc = pick(y_col, "y", 1, "--y")?;
    if xc == yc {
        return Err(bad(format!(
            "x and y are both column {} `{}`: give --x and --y two different columns",
            xc + 1,
            names[xc]
        )));
    }
    let mut data = Vec::new();
    for r in records.iter().skip(usize::from(header.is_some())) {
        let line = r.line;
        if r.fields.len() < 2 || r.fields.len() != width || xc.max(yc) >= r.fields.len() {
            return Err(bad(format!(
                "line {line}: expected {} columns (x, y{}), got {}",
                width.max(2),
                if width > 2 { ", ..." } else { "" },
                r.fields.len()
            )));
        }
        let Some(v) = numbers(r) else {
            return Err(bad(format!(
                "line {line}: `{}` is not two numbers",
                r.fields.join(",")
            )));
        };
        let (x, y) = (v[xc], v[yc]);
        if !(x.abs() <= MAX_DATA && y.abs() <= MAX_DATA) {
            return Err(bad(format!(
                "line {line}: ({}, {}): every value must be finite and within +-{MAX_DATA} (normalised lengths, velocities and forces)",
                crate::model::param::fmt_value(x),
                crate::model::param::fmt_value(y)
            )));
        }
        data.push([x, y]);
    }
    Ok(data)
}

pub fn run(a: Args) -> Result<(), Error> {
    let kind = match a.curve {
        Curve::ForceVelocity => CurveKind::ForceVelocity,
        Curve::ActiveForceLength => CurveKind::ActiveForceLength,
        Curve::PassiveForceLength => CurveKind::PassiveForceLength,
    };
    let least = crate::fit::curve_fit::generation_size(kind);
    if !(least..=MAX_EVALS).contains(&a.max_evals) {
        return Err(Error::flag(
            "--max-evals",
            format!(
                "{}: must be in [{least}, {MAX_EVALS}] (a generation of this fit is {least} evaluations)",
                a.max_evals
            ),
        ));
    }
    let data = read_csv(&a.data, a.x.as_deref(), a.y.as_deref())?;
    let fit = fit_curve(kind, &data, a.seed, a.max_evals).map_err(|m| Error::input(&a.data, m))?;
    outln!(
        "# {}: r^2 = {:.6} on {} points ({} evaluations, seed {})",
        kind.name(),
        fit.r_squared,
        data.len(),
        fit.evaluations,
        a.seed
    );
    outln!("[curves.{}]\n{}", kind.name(), fit.params.to_toml());
    outln!(
        "# control points:\n# points = {}",
        points_toml(&fit.curve.points())
    );
    // Over the data and the whole curve, so that an unconstrained part shows as such.
    let (lo, hi) = data
        .iter()
        .fold(fit.curve.domain(), |(l, h), p| (l.min(p[0]), h.max(p[0])));
    let [line, control_points] = plot::curve_series(&fit.curve, "fitted curve", (lo, hi), 300);
    let panel = Panel {
        title: format!("{} (r² = {:.4})", kind.name(), fit.r_squared),
        x_label: plot::curve_x_label(kind).into(),
        y_label: "force F/F₀".into(),
        series: vec![
            Series {
                label: "data".into(),
                points: data.iter().map(|p| (p[0], p[1])).collect(),
                mark: Mark::Points,
                color: 4,
                ..Default::default()
            },
            line,
            control_points,
        ],
        ..Default::default()
    };
    let stem = a
        .output
        .unwrap_or_else(|| PathBuf::from(format!("fit-{}", kind.name())));
    for p in plot::save(
        &Figure {
            panels: vec![panel],
            cols: 1,
            // 85 mm wide (a one-column figure).
            panel_size: (240, 180),
        },
        &stem,
        a.force,
    )? {
        errln!("wrote {}", p.display());
    }
    Ok(())
}
