//! `workloop continue`: the steady cycle followed in one parameter (pseudo-arclength
//! continuation, [`crate::sim::continuation`]), its special points, HDF5 and a figure.

use crate::config::family::ConfigFamily;
use crate::error::NumericalError;
use crate::io::atomic::AtomicOutput;
use crate::io::continuation_h5;
use crate::io::plot::{self, Figure, Mark, Panel, Series};
use crate::model::param::fmt_value;
use crate::sim::continuation::{continuation, Branch, ContinuationOptions, PointKind};
use crate::Error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The TOML configuration; its value of the parameter is the start.
    config: PathBuf,
    /// The parameter, by its config key (excitation.frequency, oscillator.c1, ...).
    #[arg(long, value_name = "KEY")]
    param: String,
    /// The parameter's end value.
    #[arg(long, value_name = "VALUE", allow_negative_numbers = true)]
    to: f64,
    /// Override a config key: SECTION.KEY=VALUE (VALUE is TOML; a bare word is a string).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Write the branch to this HDF5 file, and the figure beside it (same stem, .png, .svg,
    /// .pdf) unless --figure names another stem.
    #[arg(short = 'o', long = "output", value_name = "FILE.h5")]
    output: Option<PathBuf>,
    /// Draw P* against the parameter to STEM.png, STEM.svg and STEM.pdf.
    #[arg(long, value_name = "STEM")]
    figure: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    force: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// First step, in scaled arclength (the whole range of the parameter is 1).
    #[arg(long, default_value_t = 0.02)]
    step: f64,
    /// Largest step, in scaled arclength.
    #[arg(long, default_value_t = 0.05)]
    max_step: f64,
    /// Branch points at most.
    #[arg(long, default_value_t = 1000)]
    max_points: usize,
    /// Relative step of the finite difference in p (parameters without a sensitivity).
    #[arg(long, default_value_t = 1e-4)]
    fd_step: f64,
}

/// A flag's number must lie in [lo, hi]: below lo a step is one the continuation would
/// refuse at once (the smallest step), or a difference lost to rounding.
fn within(flag: &str, v: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if !(v >= lo && v <= hi) {
        return Err(Error::flag(
            flag,
            format!(
                "{} is not allowed: must be a number in [{lo:e}, {hi}]",
                fmt_value(v)
            ),
        ));
    }
    Ok(())
}

pub fn run(a: Args) -> Result<(), Error> {
    let loaded = super::load_single_run(&a.config, &a.set)?;
    let params = loaded.params();
    let Some(param) = params.iter().copied().find(|p| p.key == a.param) else {
        let keys: Vec<&str> = params.iter().map(|p| p.key).collect();
        return Err(Error::flag(
            "--param",
            format!(
                "`{}` is not a parameter of this configuration; allowed: {}",
                a.param,
                keys.join(", ")
            ),
        ));
    };
    if !param.domain.is_continuous() {
        return Err(Error::flag(
            "--param",
            format!(
                "{} is an integer (a count): no branch can follow it continuously; sweep over its values instead",
                param.key
            ),
        ));
    }
    let Some(from) = loaded.get(&param) else {
        return Err(Error::flag(
            "--param",
            format!("{} has no value in this configuration", param.key),
        ));
    };
    if !a.to.is_finite() {
        return Err(Error::flag(
            "--to",
            format!("{} is not allowed: must be a finite number", a.to),
        ));
    }
    if !param.domain.contains(a.to) {
        return Err(Error::flag(
            "--to",
            format!(
                "{} = {} is not allowed: {}",
                param.key,
                fmt_value(a.to),
                param.domain.describe()
            ),
        ));
    }
    if a.to == from {
        return Err(Error::flag(
            "--to",
            format!(
                "{} = {} is the start value (the config's): nothing to continue",
                param.key,
                fmt_value(a.to)
            ),
        ));
    }
    let mut opts = ContinuationOptions::new(a.to);
    within("--step", a.step, opts.min_step, 1.0)?;
    within("--max-step", a.max_step, opts.min_step, 1.0)?;
    // A relative step of 1e-12 still moves p by thousands of ulps.
    within("--fd-step", a.fd_step, 1e-12, 0.1)?;
    if a.step > a.max_step {
        return Err(Error::flag(
            "--step",
            format!("{} is larger than --max-step {}", a.step, a.max_step),
        ));
    }
    if !(2..=100_000).contains(&a.max_points) {
        return Err(Error::flag(
            "--max-points",
            format!("{} is not allowed: must be in [2, 100000]", a.max_points),
        ));
    }
    let family = ConfigFamily {
        config: &loaded,
        param,
    };
    // Both ends must be valid configurations before any work.
    let start = crate::sim::continuation::Family::at(&family, from)?;
    crate::sim::continuation::Family::at(&family, a.to).map_err(|e| e.given_by_flag("--to"))?;
    let out = a
        .output
        .as_deref()
        .map(|p| AtomicOutput::prepare(p, a.force))
        .transpose()?;
    let stem = a
        .figure
        .clone()
        .or_else(|| a.output.as_ref().map(|o| o.with_extension("")));
    let fig_out = stem
        .as_deref()
        .map(|s| plot::claim(s, a.force))
        .transpose()?;
    opts.step = a.step;
    opts.max_step = a.max_step;
    opts.max_points = a.max_points;
    opts.fd_rel_step = a.fd_step;
    let branch = continuation(&family, from, &opts)?;
    if branch.start_fallback {
        errln!("workloop: {}", branch.start);
    }
    if let Some(out) = out {
        out.fill(|tmp| {
            continuation_h5::write_branch(
                tmp,
                &loaded,
                &*start.model,
                &branch,
                a.to,
                opts.refine_tol,
                start.settings.steady_tol,
            )
        })?;
        let path = out.path().to_path_buf();
        out.commit()?;
        if !a.json {
            errln!("wrote {}", path.display());
        }
    }
    if let Some(f) = fig_out {
        for p in f.write(&figure(&branch))? {
            if !a.json {
                errln!("wrote {}", p.display());
            }
        }
    }
    if a.json {
        let mut v = serde_json::to_value(&branch).expect("serialises");
        v["parameter"] = serde_json::json!(param.key);
        v["derivative_method"] = serde_json::json!(branch.derivative.describe());
        v["units"] = serde_json::json!({
            "p": param.units, "p_star": "W kg-1", "work": "J",
            "dp_star_dp": format!("W kg-1 per {}", param.units),
            "state": model_units(&*start.model),
        });
        outln!("{v}");
    } else {
        print_table(&branch);
    }
    if !branch.reached {
        let last = branch.points.last().map_or(from, |p| p.p);
        return Err(NumericalError::ContinuationFailed {
            key: param.key.to_string(),
            value: last,
            reason: format!(
                "the branch stopped before --to {}: {} (the outputs hold its {} points)",
                fmt_value(a.to),
                branch.stop_reason,
                branch.points.len()
            ),
        }
        .into());
    }
    Ok(())
}

fn model_units(model: &dyn crate::model::Model) -> Vec<String> {
    model
        .states()
        .iter()
        .map(|s| format!("{} {}", s.quantity.name, s.quantity.units))
        .collect()
}

fn print_table(b: &Branch) {
    let p = &b.param;
    outln!(
        "continuation in {} ({}, {}): {} points, {}",
        p.key,
        p.symbol,
        p.units,
        b.points.len(),
        b.stop_reason
    );
    outln!("dG/dp     {}", b.derivative.describe());
    outln!("start     {}", b.start);
    outln!(
        "{:>5} {:<15} {:>18} {:>16} {:>14} {:>10} {:>6} {:>5}",
        "point",
        "kind",
        p.symbol,
        "P* W/kg",
        "dP*/dp",
        "max|mu|",
        "stable",
        "roots"
    );
    for (i, q) in b.points.iter().enumerate() {
        let mu = q.multipliers.first().map_or(f64::NAN, |m| m.0.hypot(m.1));
        outln!(
            "{i:>5} {:<15} {:>18.12} {:>16.10} {:>14.6e} {:>10.3e} {:>6} {:>5}",
            q.kind.name(),
            q.p,
            q.p_star,
            q.dp_star_dp,
            mu,
            if q.stable { "yes" } else { "NO" },
            q.crossings
        );
    }
    if b.special.is_empty() {
        outln!("special points: none");
    } else {
        outln!("special points:");
        for s in &b.special {
            outln!(
                "  {:<15} {} = {:.12} +- {:.1e}{}  P* = {:.10} W/kg  (point {}, {} correctors)",
                s.kind.name(),
                p.symbol,
                s.p,
                s.p_uncertainty,
                if s.refined { "" } else { " (NOT REFINED)" },
                s.p_star,
                s.point,
                s.iterations
            );
        }
    }
    outln!("period maps integrated: {}", b.period_maps);
}

/// P* against p: stable parts solid, unstable dashed, special points marked.
fn figure(b: &Branch) -> Figure {
    let mut series = Vec::new();
    // Runs of equal stability, each joined to the next run's first point.
    let pts = &b.points;
    let mut i = 0;
    let (mut solid, mut dashed) = (false, false);
    while i < pts.len() {
        let st = pts[i].stable;
        let mut j = i;
        while j + 1 < pts.len() && pts[j + 1].stable == st {
            j += 1;
        }
        let end = (j + 1).min(pts.len() - 1);
        let label = if st && !solid {
            solid = true;
            "stable"
        } else if !st && !dashed {
            dashed = true;
            "unstable"
        } else {
            ""
        };
        series.push(Series {
            label: label.into(),
            points: pts[i..=end].iter().map(|q| (q.p, q.p_star)).collect(),
            mark: if st { Mark::Line } else { Mark::Dashed },
            color: 0,
            ..Default::default()
        });
        i = j + 1;
    }
    let kinds = [
        (PointKind::Fold, 1, Mark::Dots),
        (PointKind::Extremum, 2, Mark::Rings),
        (PointKind::PeriodDoubling, 3, Mark::Points),
        (PointKind::Torus, 5, Mark::Points),
        (PointKind::Grazing, 4, Mark::Rings),
    ];
    for (kind, color, mark) in kinds {
        let s: Vec<_> = b.special.iter().filter(|s| s.kind == kind).collect();
        if s.is_empty() {
            continue;
        }
        series.push(Series {
            label: kind.name().replace('_', " "),
            points: s.iter().map(|s| (s.p, s.p_star)).collect(),
            mark,
            color,
            ..Default::default()
        });
    }
    let p = &b.param;
    Figure {
        panels: vec![Panel {
            title: format!("Steady cycles continued in {}", p.symbol),
            x_label: p.symbol.to_string(),
            x_unit: if p.units == "1" {
                String::new()
            } else {
                p.units.to_string()
            },
            y_label: "P*".into(),
            y_unit: "W kg⁻¹".into(),
            series,
            legend_room: 0.3,
            ..Default::default()
        }],
        cols: 1,
        panel_size: (240, 170),
    }
}
