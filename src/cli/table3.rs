//! `workloop table3`: the paper's 16 runs, Table 3 beside the paper's values, one HDF5 file
//! with every run, and Figs 3 and 4 as PNG and SVG.

use crate::io::atomic::AtomicOutput;
use crate::io::plot::{self, Figure, Mark, Panel, Series};
use crate::model::muscle::{LAMBDA, STRAIN_RATE_MAX};
use crate::paper::{self, Row};
use crate::sim::excitation::{FREQUENCY, U_MAX};
use crate::Error;
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Base configuration (default: the shipped defaults).
    config: Option<PathBuf>,
    /// Override a config key of the base: SECTION.KEY=VALUE.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Directory for table3.h5, fig3.{png,svg,pdf} and fig4.{png,svg,pdf}.
    #[arg(short = 'o', long = "output", default_value = "table3")]
    output: PathBuf,
    /// Print the 16 rows as JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// Overwrite existing files.
    #[arg(long)]
    force: bool,
    /// Also certify each row's P* with the reference ladders (`workloop reference`): the
    /// value and its error bound, in the table, the JSON and table3.h5 (a few seconds).
    #[arg(long)]
    certify: bool,
    /// Start each lambda = 10 run but Fig 3's from its lambda = 1 partner's steady cycle,
    /// scaled to lambda = 10, with the partner's P* as the prediction (the same steady test;
    /// a warm run that is not steady is repeated from rest).
    #[arg(long)]
    warm: bool,
}

fn col(r: &Row, name: &str) -> Vec<f64> {
    r.result
        .whole_run
        .as_ref()
        .and_then(|s| s.column(name))
        .map(<[f64]>::to_vec)
        .unwrap_or_default()
}

fn xy(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

/// Fig 3: excitation and activation, force, length, velocity and power against time, from
/// rest to the steady cycle, for u_max = 1, f = 1 Hz, eps0 = 5 at lambda = 1 (left column)
/// and 10 (right column); panel letters run down the columns, as in the paper, and every
/// cycle start is marked with its number.
fn fig3(rows: &[Row]) -> Figure {
    let pick = |lambda: f64| {
        rows.iter()
            .find(|r| r.in_fig3() && r.lambda == lambda)
            .expect("the grid has the representative runs")
    };
    let letters = ["A", "B", "C", "D", "E", "F", "G", "H", "I", "J"];
    // (label, observable, SI unit)
    let quantities = [
        ("excitation, activation", "", ""),
        ("force Fₘ", "F_m", "N"),
        ("length lₘ", "l_m", "m"),
        ("velocity vₘ", "v_m", "m s⁻¹"),
        ("power Fₘẋ", "power", "W"),
    ];
    let mut panels = Vec::new();
    // Row by row (the layout's order): each quantity at lambda = 1 (left) and 10 (right).
    for (qi, (what, name, unit)) in quantities.iter().enumerate() {
        for (ci, lambda) in [1.0, 10.0].into_iter().enumerate() {
            let r = pick(lambda);
            let whole = r.result.whole_run.as_ref();
            let t = whole.map(|s| s.t.clone()).unwrap_or_default();
            let series = if qi == 0 {
                let u = whole.map(|s| s.u.clone()).unwrap_or_default();
                vec![
                    Series {
                        label: "u".into(),
                        points: xy(&t, &u),
                        color: 4,
                        ..Default::default()
                    },
                    Series {
                        label: "a".into(),
                        points: xy(&t, &col(r, "a")),
                        color: 0,
                        ..Default::default()
                    },
                ]
            } else {
                vec![Series {
                    points: xy(&t, &col(r, name)),
                    ..Default::default()
                }]
            };
            let n = r.result.cycles.len();
            let v_marks = (0..n)
                .map(|c| (c as f64 / r.frequency, c.to_string()))
                .collect();
            panels.push(Panel {
                // Down the columns: A-E at lambda = 1, F-J at lambda = 10.
                letter: letters[ci * quantities.len() + qi].into(),
                title: format!("λ = {lambda}"),
                x_label: "time".into(),
                x_unit: "s".into(),
                y_label: (*what).into(),
                y_unit: (*unit).into(),
                series,
                v_marks,
                ..Default::default()
            });
        }
    }
    Figure {
        panels,
        cols: 2,
        // 180 mm wide (a two-column figure), 5 rows of 46 mm.
        panel_size: (255, 130),
    }
}

/// Fig 4: work loops F/F0 against l/l0 of the steady cycle of every run, with arrows in the
/// direction the loop runs and the stimulation's on and off points.
fn fig4(rows: &[Row]) -> Figure {
    let mut panels = Vec::new();
    for (letter, (u_max, lambda)) in
        ["A", "B", "C", "D"]
            .iter()
            .zip([(0.1, 1.0), (1.0, 1.0), (0.1, 10.0), (1.0, 10.0)])
    {
        // The same entries in every panel: one legend, in panel B (the most room).
        let legend = |text: String| if *letter == "B" { text } else { String::new() };
        let mut series: Vec<Series> = Vec::new();
        let (mut on, mut off) = (Vec::new(), Vec::new());
        for (i, r) in rows
            .iter()
            .filter(|r| r.u_max == u_max && r.lambda == lambda)
            .enumerate()
        {
            let s = &r.result.steady_series;
            let mut pts = xy(
                s.column("lh").unwrap_or(&[]),
                s.column("F_norm").unwrap_or(&[]),
            );
            // Stimulation on at the cycle's first sample with u > 0 after u = 0 (or the
            // first sample), off at the first sample with u = 0 after that.
            for (k, w) in s.u.iter().enumerate() {
                let before = if k == 0 { s.u.last() } else { s.u.get(k - 1) };
                let was_on = before.is_some_and(|&b| b > 0.0);
                if *w > 0.0 && !was_on {
                    on.extend(pts.get(k).copied());
                }
                if *w <= 0.0 && was_on {
                    off.extend(pts.get(k).copied());
                }
            }
            if let Some(&first) = pts.first() {
                pts.push(first); // close the loop
            }
            series.push(Series {
                label: legend(format!(
                    "f = {} Hz, ε̇₀ = {} s⁻¹",
                    r.frequency, r.strain_rate_max
                )),
                points: pts,
                color: i,
                arrows: 3,
                ..Default::default()
            });
        }
        series.push(Series {
            label: legend("stimulation on".into()),
            points: on,
            mark: Mark::Dots,
            color: 0,
            ..Default::default()
        });
        series.push(Series {
            label: legend("stimulation off".into()),
            points: off,
            mark: Mark::Rings,
            color: 0,
            ..Default::default()
        });
        panels.push(Panel {
            letter: (*letter).into(),
            title: format!("uₘₐₓ = {u_max}, λ = {lambda}"),
            x_label: "length lₘ/l₀".into(),
            y_label: "force Fₘ/F₀".into(),
            series,
            ..Default::default()
        });
    }
    Figure {
        panels,
        cols: 2,
        // 180 mm wide, 2 rows of 71 mm.
        panel_size: (255, 200),
    }
}

pub fn run(a: Args) -> Result<(), Error> {
    for s in &a.set {
        let key = crate::error::override_key(s);
        if crate::paper::VARIED.contains(&key) {
            return Err(Error::flag(
                "--set",
                format!(
                    "{s}: table3 sets {key} in every run (its grid varies {}); set another key, or run `simulate` for one condition",
                    crate::paper::VARIED.join(", ")
                ),
            ));
        }
    }
    let base = crate::config::LoadedConfig::from_optional_file(a.config.as_deref(), &a.set)?;
    // Removed again (where this run created it) unless the outputs are written.
    let out_dir = crate::io::atomic::OutputDir::create(&a.output)?;
    let h5 = AtomicOutput::prepare(&a.output.join("table3.h5"), a.force)?;
    // Every output is claimed before the work: a refused figure path fails at once.
    let fig3_out = plot::claim(&a.output.join("fig3"), a.force)?;
    let fig4_out = plot::claim(&a.output.join("fig4"), a.force)?;
    let started = std::time::Instant::now();
    let rows = paper::run(&base, a.warm)?;
    let certified = if a.certify {
        Some(paper::certify(&rows)?)
    } else {
        None
    };
    let secs = started.elapsed().as_secs_f64();
    h5.fill(|tmp| crate::io::table3_h5::write_table3(tmp, &rows, certified.as_deref()))?;
    let mut written = vec![a.output.join("table3.h5")];
    written.extend(fig3_out.write(&fig3(&rows))?);
    written.extend(fig4_out.write(&fig4(&rows))?);
    h5.commit()?;
    out_dir.keep();
    let unsteady = rows.iter().filter(|r| !r.result.steady).count();
    if a.json {
        let list: Vec<_> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                // The varied parameters named by their config keys, as in /table3 and a
                // sweep.
                let mut v = json!({
                    FREQUENCY.key: r.frequency,
                    STRAIN_RATE_MAX.key: r.strain_rate_max,
                    U_MAX.key: r.u_max,
                    LAMBDA.key: r.lambda,
                    "p_star": r.result.p_star(),
                    "paper_p_star": r.paper_p_star,
                    "steady": r.result.steady,
                    "cycles": r.result.cycles.len(),
                    "start": r.start.name(),
                });
                if let Some(c) = &certified {
                    v["p_star_certified"] = json!(c[i].value);
                    v["p_star_certified_error"] = json!(c[i].error);
                    v["p_star_certified_digits"] = json!(c[i].digits);
                    v["certified"] = json!(c[i].converged);
                }
                v
            })
            .collect();
        outln!("{}", serde_json::Value::Array(list));
    } else {
        outln!(
            "  f (Hz)  eps0 (1/s)  u_max  lambda   P* (W/kg)   paper   cycles{}",
            if certified.is_some() {
                "   certified P* (W/kg)   +- bound"
            } else {
                ""
            }
        );
        for (i, r) in rows.iter().enumerate() {
            let cert = certified.as_ref().map_or(String::new(), |c| {
                if c[i].converged {
                    format!("   {:>19.15}  {:>8.1e}", c[i].value, c[i].error)
                } else {
                    "   NOT CERTIFIED".to_string()
                }
            });
            outln!(
                "  {:>6}  {:>10}  {:>5}  {:>6}  {:>10.4}  {:>6.2}  {:>3}   {}{}",
                r.frequency,
                r.strain_rate_max,
                r.u_max,
                r.lambda,
                r.result.p_star(),
                r.paper_p_star,
                r.result.cycles.len(),
                cert,
                if r.result.steady { "" } else { "  NOT STEADY" }
            );
        }
        outln!("16 runs in {secs:.2} s");
    }
    for p in written {
        errln!("wrote {}", p.display());
    }
    if unsteady > 0 {
        return Err(crate::error::NumericalError::RunsNotSteady {
            what: "table3",
            unsteady,
            total: rows.len(),
        }
        .into());
    }
    if let Some(c) = &certified {
        let failed = c.iter().filter(|e| !e.converged).count();
        if failed > 0 {
            return Err(crate::error::NumericalError::LadderNotConverged {
                detail: format!("{failed} of the {} rows' P*", rows.len()),
            }
            .into());
        }
    }
    Ok(())
}
