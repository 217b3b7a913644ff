//! `workloop table3`: the paper's 16 runs, Table 3 beside the paper's values, one HDF5 file
//! with every run, and Figs 3 and 4 as PNG and SVG.

use crate::io::atomic::AtomicOutput;
use crate::io::plot::{self, Figure, Mark, Panel, Series};
use crate::paper::{self, Row};
use crate::Error;
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Base configuration (default: the shipped defaults).
    config: Option<PathBuf>,
    /// Override a config key of the base: SECTION.KEY=VALUE.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Directory for table3.h5, fig3.{png,svg} and fig4.{png,svg}.
    #[arg(short = 'o', long = "output", default_value = "table3")]
    output: PathBuf,
    /// Print the 16 rows as JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// Overwrite existing files.
    #[arg(long)]
    force: bool,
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
/// rest to the steady cycle, for u_max = 1, f = 1 Hz, eps0 = 5 at lambda = 1 and 10.
fn fig3(rows: &[Row]) -> Figure {
    let pick = |lambda: f64| {
        rows.iter()
            .find(|r| {
                r.u_max == 1.0
                    && r.frequency == 1.0
                    && r.strain_rate_max == 5.0
                    && r.lambda == lambda
            })
            .expect("the grid has the representative runs")
    };
    let mut panels = Vec::new();
    let letters = ["A", "B", "C", "D", "E", "F", "G", "H", "I", "J"];
    let quantities = [
        ("excitation u and activation a", "1"),
        ("force F_m", "N"),
        ("length l_m", "m"),
        ("velocity v_m", "m/s"),
        ("power F_m xdot", "W"),
    ];
    // Row by row: each quantity at lambda = 1 (left) and 10 (right).
    for (qi, (what, unit)) in quantities.iter().enumerate() {
        for (ci, lambda) in [1.0, 10.0].into_iter().enumerate() {
            let r = pick(lambda);
            let t = r
                .result
                .whole_run
                .as_ref()
                .map(|s| s.t.clone())
                .unwrap_or_default();
            let series = match qi {
                0 => {
                    let u = r
                        .result
                        .whole_run
                        .as_ref()
                        .map(|s| s.u.clone())
                        .unwrap_or_default();
                    vec![
                        Series {
                            label: "u".into(),
                            points: xy(&t, &u),
                            mark: Mark::Line,
                            color: 4,
                        },
                        Series {
                            label: "a".into(),
                            points: xy(&t, &col(r, "a")),
                            mark: Mark::Line,
                            color: 0,
                        },
                    ]
                }
                _ => {
                    let name = ["", "F_m", "l_m", "v_m", "power"][qi];
                    vec![Series {
                        label: String::new(),
                        points: xy(&t, &col(r, name)),
                        mark: Mark::Line,
                        color: 0,
                    }]
                }
            };
            let n = r.result.cycles.len();
            panels.push(Panel {
                title: format!(
                    "{}  {what}, lambda = {lambda} (n = 0..{})",
                    letters[2 * qi + ci],
                    n - 1
                ),
                x_label: "time (s)".into(),
                y_label: format!("{what} ({unit})"),
                series,
                log_y: false,
            });
        }
    }
    Figure {
        panels,
        cols: 2,
        panel_size: (560, 260),
    }
}

/// Fig 4: work loops F/F0 against l/l0 of the steady cycle of every run.
fn fig4(rows: &[Row]) -> Figure {
    let mut panels = Vec::new();
    for (letter, (u_max, lambda)) in
        ["A", "B", "C", "D"]
            .iter()
            .zip([(0.1, 1.0), (1.0, 1.0), (0.1, 10.0), (1.0, 10.0)])
    {
        let series = rows
            .iter()
            .filter(|r| r.u_max == u_max && r.lambda == lambda)
            .enumerate()
            .map(|(i, r)| {
                let s = &r.result.steady_series;
                let mut pts = xy(
                    s.column("lh").unwrap_or(&[]),
                    s.column("F_norm").unwrap_or(&[]),
                );
                if let Some(&first) = pts.first() {
                    pts.push(first); // close the loop
                }
                Series {
                    label: format!("f = {} Hz, eps0 = {}", r.frequency, r.strain_rate_max),
                    points: pts,
                    mark: Mark::Line,
                    color: i,
                }
            })
            .collect();
        panels.push(Panel {
            title: format!("{letter}  u_max = {u_max}, lambda = {lambda}"),
            x_label: "normalised length l_m/l0".into(),
            y_label: "normalised force F_m/F0".into(),
            series,
            log_y: false,
        });
    }
    Figure {
        panels,
        cols: 2,
        panel_size: (520, 420),
    }
}

fn dir_ready(dir: &Path) -> Result<(), Error> {
    if !dir.is_dir() {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::output_write(dir, "cannot create directory", e))?;
    }
    Ok(())
}

pub fn run(a: Args) -> Result<(), Error> {
    let base = crate::config::LoadedConfig::from_optional_file(a.config.as_deref(), &a.set)?;
    dir_ready(&a.output)?;
    let h5 = AtomicOutput::prepare(&a.output.join("table3.h5"), a.force)?;
    // Every output is claimed before the work: a refused figure path fails at once.
    let fig3_out = plot::claim(&a.output.join("fig3"), a.force)?;
    let fig4_out = plot::claim(&a.output.join("fig4"), a.force)?;
    let started = std::time::Instant::now();
    let rows = paper::run(&base)?;
    let secs = started.elapsed().as_secs_f64();
    h5.fill(|tmp| crate::io::table3_h5::write_table3(tmp, &rows))?;
    let mut written = vec![a.output.join("table3.h5")];
    written.extend(fig3_out.write(&fig3(&rows))?);
    written.extend(fig4_out.write(&fig4(&rows))?);
    h5.commit()?;
    let unsteady = rows.iter().filter(|r| !r.result.steady).count();
    if a.json {
        let list: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "f": r.frequency,
                    "strain_rate_max": r.strain_rate_max,
                    "u_max": r.u_max,
                    "lambda": r.lambda,
                    "p_star": r.result.p_star(),
                    "paper_p_star": r.paper_p_star,
                    "steady": r.result.steady,
                    "cycles": r.result.cycles.len(),
                })
            })
            .collect();
        outln!("{}", serde_json::Value::Array(list));
    } else {
        outln!("  f (Hz)  eps0 (1/s)  u_max  lambda   P* (W/kg)   paper   cycles");
        for r in &rows {
            outln!(
                "  {:>6}  {:>10}  {:>5}  {:>6}  {:>10.4}  {:>6.2}  {:>3}{}",
                r.frequency,
                r.strain_rate_max,
                r.u_max,
                r.lambda,
                r.result.p_star(),
                r.paper_p_star,
                r.result.cycles.len(),
                if r.result.steady { "" } else { "  NOT STEADY" }
            );
        }
        outln!("16 runs in {secs:.2} s");
    }
    for p in written {
        eprintln!("wrote {}", p.display());
    }
    if unsteady > 0 {
        return Err(crate::error::NumericalError::RunsNotSteady {
            what: "table3",
            unsteady,
            total: rows.len(),
        }
        .into());
    }
    Ok(())
}
