//! `workloop curves`: the control points in use, as TOML, and a plot like the paper's Fig 2.

use std::path::PathBuf;
use workloop::config::LoadedConfig;
use workloop::io::plot::{self, Figure, Mark, Panel, Series};
use workloop::model::curves::CurveKind;
use workloop::Error;

#[derive(clap::Args)]
pub struct Args {
    /// The TOML configuration (default: the built-in defaults).
    config: Option<PathBuf>,
    /// Override a config key: SECTION.KEY=VALUE.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Write the plot to STEM.png and STEM.svg.
    #[arg(
        short = 'o',
        long = "output",
        value_name = "STEM",
        default_value = "curves"
    )]
    output: PathBuf,
    /// Overwrite existing plot files.
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<u8, Error> {
    let loaded = LoadedConfig::from_optional_file(a.config.as_deref(), &a.set)?;
    let model = loaded.build_model()?;
    let curves = &model.muscle.curves;
    let mut toml = String::from("# Control points in use (paste into a config)\n");
    let mut panels = Vec::new();
    for kind in CurveKind::ALL {
        let c = curves.get(kind);
        let pts = c.points();
        let list: Vec<String> = pts
            .iter()
            .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
            .collect();
        toml += &format!(
            "\n[curves.{}]\npoints = [{}]\n",
            kind.name(),
            list.join(", ")
        );
        let (lo, hi) = c.domain();
        let margin = 0.15 * (hi - lo);
        // The curve with its extensions, sampled in x.
        let n = 400;
        let curve: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = lo - margin + (hi - lo + 2.0 * margin) * i as f64 / n as f64;
                (x, c.value(x))
            })
            .collect();
        let (title, x_label) = match kind {
            CurveKind::ForceVelocity => ("A  force-velocity", "normalised velocity vh"),
            CurveKind::ActiveForceLength => ("B  active force-length", "normalised length lh"),
            CurveKind::PassiveForceLength => ("C  passive force-length", "normalised length lh"),
        };
        panels.push(Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: "normalised force".into(),
            series: vec![
                Series {
                    label: "curve".into(),
                    points: curve,
                    mark: Mark::Line,
                    color: 0,
                },
                Series {
                    label: "control points".into(),
                    points: pts.iter().map(|p| (p[0], p[1])).collect(),
                    mark: Mark::Points,
                    color: 1,
                },
            ],
            log_y: false,
        });
    }
    print!("{toml}");
    let fig = Figure {
        panels,
        cols: 3,
        panel_size: (420, 360),
    };
    for p in plot::save(&fig, &a.output, a.force)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(0)
}
