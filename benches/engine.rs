//! Engine benchmarks on the shipped example (examples/root.toml):
//!
//! - `model/rhs`: one right-hand-side evaluation at a mid-on-phase state of the steady cycle;
//! - `model/jacobian`: one analytic Jacobian at the same state (into a pre-zeroed 3x3 view);
//! - `simulate/bdf`, `simulate/adams`: one whole run from rest to the steady cycle at
//!   rtol 1e-8, steady_tol 1e-6.
//!
//! After the criterion runs, the solver statistics and P* of one run per method are printed
//! (stderr) so that they can be quoted next to the timings.

use criterion::Criterion;
use nalgebra::{DMatrix, DMatrixViewMut};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;
use workloop::config::LoadedConfig;
use workloop::io::report;
use workloop::model::system::MuscleOscillator;
use workloop::model::Model;
use workloop::sim::{simulate, Settings};

/// Overrides for the simulation benchmarks.
const FAST: [&str; 2] = ["solver.rtol=1e-8", "solver.steady_tol=1e-6"];

fn example_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/root.toml")
}

/// The shipped example with `extra` overrides, as model and settings.
fn load(extra: &[&str]) -> (MuscleOscillator, Settings) {
    let overrides: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let loaded = LoadedConfig::from_file(&example_path(), &overrides).expect("example config");
    let model = loaded.build_root().expect("example model");
    let settings = loaded.settings(&model);
    (model, settings)
}

/// A representative state: phase 0.2 of the steady cycle (mid on-phase, the muscle active
/// and shortening), recovered from the output samples; with the excitation there.
fn mid_cycle_state(model: &MuscleOscillator, settings: &Settings) -> (Vec<f64>, f64) {
    let run = simulate(model, settings).expect("example runs");
    let s = &run.steady_series;
    let j = (settings.samples_per_cycle / 5) as usize;
    let col = |name: &str| {
        s.column(name)
            .unwrap_or_else(|| panic!("observable {name}"))[j]
    };
    let y = vec![
        col("a"),
        model.muscle.geometry.l_tot - col("l_m"),
        -col("v_m"),
    ];
    (y, s.u[j])
}

fn bench_model(c: &mut Criterion) {
    let (model, settings) = load(&FAST);
    let (y, u) = mid_cycle_state(&model, &settings);
    eprintln!("bench state (phase 0.2 of the steady cycle): y = {y:?}, u = {u}");
    let mut g = c.benchmark_group("model");
    let mut ydot = vec![0.0; 3];
    g.bench_function("rhs", |b| {
        b.iter(|| {
            model.rhs(black_box(&y), black_box(u), black_box(&mut ydot));
        })
    });
    let mut jac = DMatrix::<f64>::zeros(3, 3);
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            jac.fill(0.0);
            let mut view: DMatrixViewMut<'_, f64> = jac.as_view_mut();
            model.jacobian(black_box(&y), black_box(u), black_box(&mut view));
        })
    });
    g.finish();
}

const METHODS: [(&str, &[&str]); 2] = [
    ("bdf", &["solver.method=bdf"]),
    ("adams", &["solver.method=adams"]),
];

fn with_fast(method: &[&'static str]) -> Vec<&'static str> {
    FAST.iter().chain(method).copied().collect()
}

fn bench_simulate(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulate");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (name, method) in METHODS {
        let (model, settings) = load(&with_fast(method));
        g.bench_function(name, |b| {
            b.iter(|| simulate(black_box(&model), black_box(&settings)).expect("simulation"))
        });
    }
    g.finish();
}

/// One run per method, with the numbers worth quoting.
fn print_statistics() {
    for (name, method) in METHODS {
        let (model, settings) = load(&with_fast(method));
        let r = simulate(&model, &settings).expect("simulation");
        // The CLI's own summary, plus the two counters it leaves out.
        eprint!("simulate/{name}:\n{}", report::human_summary(&model, &r));
        eprintln!(
            "          {} nonlinear iterations, {} CVodeReInit restarts",
            r.stats.nonlin_iters, r.stats.reinits
        );
    }
}

fn main() {
    // No plots: with plotters' ab_glyph backend (which the crate uses) criterion's plots
    // would need a registered font.
    let mut c = Criterion::default().without_plots().configure_from_args();
    bench_model(&mut c);
    bench_simulate(&mut c);
    c.final_summary();
    print_statistics();
}
