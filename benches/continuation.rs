//! Continuation benchmarks on the shipped example (examples/root.toml, rtol = atol = 1e-10,
//! steady_tol = 1e-8), each a whole `sim::continuation` run from the start's shooting on:
//!
//! - `f_1_to_1.1`: f from 1 to 1.1 Hz with forward sensitivities for dG/df (the extremum of
//!   P* at 1.0965 Hz located on the way);
//! - `beta_0.6_to_0.9`: the activation's beta from 0.6 to 0.9, a parameter without
//!   sensitivities (central differences: two more periods per Newton iteration).
//!
//! Before the timings, each run's points, special points and period maps are printed
//! (stderr).

use criterion::Criterion;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;
use workloop::config::family::ConfigFamily;
use workloop::config::LoadedConfig;
use workloop::model::Param;
use workloop::sim::continuation::{continuation, ContinuationOptions};

fn main() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/root.toml");
    let lc = LoadedConfig::from_file(&path, &[]).expect("the example loads");
    let key = |k: &str| -> Param {
        lc.params()
            .into_iter()
            .find(|p| p.key == k)
            .expect("a parameter")
    };
    let cases = [
        ("f_1_to_1.1", key("excitation.frequency"), 1.0, 1.1),
        ("beta_0.6_to_0.9", key("muscle.beta"), 0.6, 0.9),
    ];
    // No plots: criterion's plotters backend needs system fonts this machine may not have.
    let mut c = Criterion::default()
        .without_plots()
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .configure_from_args();
    let mut g = c.benchmark_group("continuation");
    for (name, param, from, to) in cases {
        let fam = ConfigFamily { config: &lc, param };
        let opts = ContinuationOptions::new(to);
        let b = continuation(&fam, from, &opts).expect("the branch");
        eprintln!(
            "{name}: {} points, {} special ({:?}), {} period maps, {}",
            b.points.len(),
            b.special.len(),
            b.special.iter().map(|s| s.kind.name()).collect::<Vec<_>>(),
            b.period_maps,
            b.derivative.describe()
        );
        g.bench_function(name, |bench| {
            bench.iter(|| black_box(continuation(&fam, from, &opts).expect("the branch")))
        });
    }
    g.finish();
    c.final_summary();
}
