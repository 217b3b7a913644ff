//! The work-precision picture: the shipped example at rtol 1e-4 ... 1e-12 with BDF and Adams.
//! For each run it records the error of P* against the certified value (`workloop reference`),
//! the time (the median of 5
//! runs) and the RHS evaluations. It writes `target/work-precision/table.md` and
//! `docs/work_precision.{png,svg}`, the plot the README shows.
//!
//! Then the restart and steady-test policy, each measured against the certified P*
//! (issue 14, item 4):
//! - `target/work-precision/restarts.md`: the example and the stiff muscle (eps0 = 0.05),
//!   BDF and Adams, rtol 1e-6 ... 1e-12, restarting at located kinks and turns (the default),
//!   at kinks only (`solver.turn_restart = false`), or at neither (`kink_restart = false` as
//!   well: turns are still located and reported);
//! - `target/work-precision/cycles.md`: plain cycling from rest at the default tolerances, the
//!   error of each cycle's P* and the cycle-to-cycle change the steady test sees, with the
//!   cycle where the default test stops.
//!
//!     cargo bench --bench work_precision
//!
//! Every run of the first two simulates 12 cycles at least (plain cycling), so that the
//! transient has died out: the error is the integrator's, not the steady-state test's.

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

/// Where the integrator is restarted at located roots.
#[derive(Clone, Copy)]
enum Restarts {
    KinksAndTurns,
    KinksOnly,
    Neither,
}

impl Restarts {
    fn sets(self) -> [String; 2] {
        let (kink, turn) = match self {
            Restarts::KinksAndTurns => (true, true),
            Restarts::KinksOnly => (true, false),
            Restarts::Neither => (false, false),
        };
        [
            format!("solver.kink_restart={kink}"),
            format!("solver.turn_restart={turn}"),
        ]
    }

    fn name(self) -> &'static str {
        match self {
            Restarts::KinksAndTurns => "kinks and turns",
            Restarts::KinksOnly => "kinks only",
            Restarts::Neither => "neither",
        }
    }
}

/// The shipped example and the stiff muscle (eps0 = 0.05), as `--set` overrides of it.
fn problems() -> [(&'static str, Vec<String>); 2] {
    let stiff = ["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"];
    [
        ("example", Vec::new()),
        (
            "stiff muscle",
            stiff.iter().map(|s| s.to_string()).collect(),
        ),
    ]
}

fn load(
    extra: &[String],
) -> (
    workloop::model::system::MuscleOscillator,
    workloop::sim::Settings,
) {
    let lc =
        LoadedConfig::from_file(std::path::Path::new("examples/root.toml"), extra).expect("config");
    let model = lc.build_root().expect("model");
    let settings = lc.settings(&model);
    (model, settings)
}

/// The certified P* and its bound (`workloop reference`: the explicit Runge-Kutta ladders,
/// checked against CVODES), whose bound is far below every error measured here.
fn certified(problem: &[String]) -> (f64, f64) {
    let (model, settings) = load(problem);
    let cert = workloop::reference::ladder::reference(
        &model,
        &settings,
        &workloop::reference::ladder::DEFAULT_RTOLS,
        &[],
    )
    .expect("reference")
    .p_star;
    assert!(cert.converged, "the reference P* is not certified");
    (cert.value, cert.error)
}

/// P*, the median time of `reps` runs, the RHS evaluations and the root restarts.
fn run(
    problem: &[String],
    method: &str,
    rtol: f64,
    restarts: Restarts,
    reps: usize,
) -> (f64, f64, i64, u64) {
    let mut sets = problem.to_vec();
    sets.extend([
        format!("solver.method={method}"),
        format!("solver.rtol={rtol:e}"),
        format!("solver.atol={rtol:e}"),
        format!("solver.steady_tol={:e}", (100.0 * rtol).max(1e-10)),
        "solver.min_cycles=12".to_string(),
        "solver.periodic=cycling".to_string(),
    ]);
    sets.extend(restarts.sets());
    let (model, settings) = load(&sets);
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..reps {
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
        times[reps / 2],
        r.stats.rhs_evals + r.stats.rhs_evals_jac,
        r.root_restarts,
    )
}

/// The restart policies against each other (`restarts.md`).
fn restart_policy() {
    let mut table = String::from(
        "| problem | method | rtol | restarts at | relative error of P* | RHS evaluations | root restarts | time (ms) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (problem, sets) in problems() {
        let (reference, bound) = certified(&sets);
        for method in ["bdf", "adams"] {
            for k in 6..=12 {
                let rtol = 10f64.powi(-k);
                for restarts in [
                    Restarts::KinksAndTurns,
                    Restarts::KinksOnly,
                    Restarts::Neither,
                ] {
                    let (p_star, seconds, rhs, root_restarts) =
                        run(&sets, method, rtol, restarts, 3);
                    writeln!(
                        table,
                        "| {problem} | {method} | {rtol:.0e} | {} | {:.1e} | {rhs} | {} | {:.2} |",
                        restarts.name(),
                        ((p_star - reference) / reference).abs(),
                        root_restarts,
                        1e3 * seconds
                    )
                    .unwrap();
                }
            }
        }
        writeln!(
            table,
            "\n{problem}: certified P* = {reference:.14} +- {bound:.1e} W/kg.\n"
        )
        .unwrap();
    }
    std::fs::write("target/work-precision/restarts.md", &table).unwrap();
    print!("{table}");
}

/// Each cycle of plain cycling from rest at the default tolerances (`cycles.md`): does the
/// cycle the steady test asks for improve P*?
fn cycles_policy() {
    let mut table = String::from(
        "| problem | method | cycle | relative error of P* | relative P* change | scaled residual | default test stops here |\n|---|---|---|---|---|---|---|\n",
    );
    for (problem, sets) in problems() {
        let (reference, _) = certified(&sets);
        for method in ["bdf", "adams"] {
            let mut s = sets.clone();
            s.extend([
                format!("solver.method={method}"),
                "solver.periodic=cycling".to_string(),
            ]);
            let (model, settings) = load(&s);
            let stop = workloop::sim::simulate(&model, &settings)
                .expect("simulation")
                .steady_cycle;
            s.push("solver.min_cycles=16".to_string());
            let (model, settings) = load(&s);
            let r = workloop::sim::simulate(&model, &settings).expect("simulation");
            for c in &r.cycles {
                writeln!(
                    table,
                    "| {problem} | {method} | {} | {:.1e} | {:.1e} | {:.1e} | {} |",
                    c.index,
                    ((c.p_star - reference) / reference).abs(),
                    c.p_star_change,
                    c.residual,
                    if Some(c.index) == stop { "yes" } else { "" }
                )
                .unwrap();
            }
        }
    }
    std::fs::write("target/work-precision/cycles.md", &table).unwrap();
    print!("{table}");
}

fn main() {
    let (reference, bound) = certified(&[]);
    let mut points = Vec::new();
    for method in ["bdf", "adams"] {
        for k in 4..=12 {
            let rtol = 10f64.powi(-k);
            let (p_star, seconds, rhs, _) = run(&[], method, rtol, Restarts::KinksAndTurns, 5);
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
    restart_policy();
    cycles_policy();
}
