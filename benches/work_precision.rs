//! The work-precision picture: the shipped example at rtol 1e-4 ... 1e-12 with BDF and Adams.
//! For each run it records the error of P* against the certified value (`workloop reference`),
//! the time (the median of 5
//! runs) and the RHS evaluations. It writes `target/work-precision/table.md` and
//! `docs/work_precision.{png,svg}`, the plot the README shows.
//!
//!     cargo bench --bench work_precision
//!
//! Every run simulates 12 cycles at least, so that the transient has died out: the error is
//! the integrator's, not the steady-state test's.

use std::fmt::Write as _;
use std::time::Instant;
use workloop::config::LoadedConfig;
use workloop::io::plot::{self, Figure, Mark, Panel, Series};

struct Point {
    method: &'static str,
    rtol: f64,
    p_star: f64,
    seconds: f64,
    rhs: i64,
}

fn run(method: &str, rtol: f64) -> (f64, f64, i64) {
    let sets = vec![
        format!("solver.method={method}"),
        format!("solver.rtol={rtol:e}"),
        format!("solver.atol={rtol:e}"),
        format!("solver.steady_tol={:e}", (100.0 * rtol).max(1e-10)),
        "solver.min_cycles=12".to_string(),
    ];
    let lc =
        LoadedConfig::from_file(std::path::Path::new("examples/root.toml"), &sets).expect("config");
    let model = lc.build_root().expect("model");
    let settings = lc.settings(&model);
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..5 {
        let t = Instant::now();
        let r = workloop::sim::simulate(&model, &settings).expect("simulation");
        times.push(t.elapsed().as_secs_f64());
        assert!(r.steady, "{method} at rtol {rtol:e} not steady");
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let r = last.unwrap();
    (
        r.p_star(),
        times[2],
        r.stats.rhs_evals + r.stats.rhs_evals_jac,
    )
}

fn main() {
    // The truth: the certified P* (`workloop reference`: the explicit Runge-Kutta ladders,
    // checked against CVODES), whose bound is far below every error plotted.
    let lc =
        LoadedConfig::from_file(std::path::Path::new("examples/root.toml"), &[]).expect("config");
    let model = lc.build_root().expect("model");
    let cert = workloop::reference::ladder::reference(
        &model,
        &lc.settings(&model),
        &workloop::reference::ladder::DEFAULT_RTOLS,
        &[],
    )
    .expect("reference")
    .p_star;
    assert!(cert.converged, "the reference P* is not certified");
    let (reference, bound) = (cert.value, cert.error);
    let mut points = Vec::new();
    for method in ["bdf", "adams"] {
        for k in 4..=12 {
            let rtol = 10f64.powi(-k);
            let (p_star, seconds, rhs) = run(method, rtol);
            points.push(Point {
                method,
                rtol,
                p_star,
                seconds,
                rhs,
            });
        }
    }
    let mut table = String::from("| method | rtol | P* (W/kg) | relative error | time (ms) | RHS evaluations |\n|---|---|---|---|---|---|\n");
    for p in &points {
        let err = ((p.p_star - reference) / reference).abs();
        writeln!(
            table,
            "| {} | {:.0e} | {:.10} | {:.1e} | {:.2} | {} |",
            p.method,
            p.rtol,
            p.p_star,
            err,
            1e3 * p.seconds,
            p.rhs
        )
        .unwrap();
    }
    writeln!(
        table,
        "\nReference: the certified P* = {reference:.14} +- {bound:.1e} W/kg (workloop reference)."
    )
    .unwrap();
    std::fs::create_dir_all("target/work-precision").unwrap();
    std::fs::write("target/work-precision/table.md", &table).unwrap();
    print!("{table}");

    // Each point labelled with its rtol's exponent (-4 ... -12), every other one so that
    // they stay legible.
    let series = |method: &str, color: usize, x: &dyn Fn(&Point) -> f64| {
        let pts: Vec<&Point> = points.iter().filter(|p| p.method == method).collect();
        Series {
            label: method.to_uppercase(),
            points: pts
                .iter()
                .map(|p| (x(p), ((p.p_star - reference) / reference).abs().max(1e-16)))
                .collect(),
            mark: Mark::LinePoints,
            color,
            point_labels: pts
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    if i % 2 == 0 {
                        format!("{}", p.rtol.log10().round())
                    } else {
                        String::new()
                    }
                })
                .collect(),
            ..Default::default()
        }
    };
    let panel = |letter: &str, x_label: &str, x: &dyn Fn(&Point) -> f64| Panel {
        letter: letter.into(),
        title: "error of P* (labels: log₁₀ rtol)".into(),
        x_label: x_label.into(),
        y_label: "relative error of P*".into(),
        series: vec![series("bdf", 0, x), series("adams", 1, x)],
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    let fig = Figure {
        panels: vec![
            panel("A", "time per simulation (ms)", &|p: &Point| {
                1e3 * p.seconds
            }),
            panel("B", "RHS evaluations", &|p: &Point| p.rhs as f64),
        ],
        cols: 2,
        // 180 mm wide.
        panel_size: (255, 200),
    };
    std::fs::create_dir_all("docs").unwrap();
    for f in plot::save(&fig, std::path::Path::new("docs/work_precision"), true).expect("plot") {
        eprintln!("wrote {}", f.display());
    }
}
