//! Cost per simulation of each formulation against the root model, and of the muscle with
//! mass against its number of segments N, in one criterion run: every run from rest to the
//! steady cycle of the shipped example's settings at rtol 1e-8, steady_tol 1e-6.
//!
//! - `formulation/NAME`: each shipped example of `examples/formulations/` at lambda = 1,
//!   and the root model (`examples/root.toml`);
//! - `muscle_mass/N`: the chain at lambda = 30 with N = 1 ... 16 segments (band solver);
//!   after the criterion runs, one run each for N up to 100 prints the steps and the time
//!   per step, so the cost of a step (linear in N with the band solver) can be read apart
//!   from the number of steps (which grows with N: the chain's internal modes, stiffer and
//!   barely damped, must be resolved);
//! - `muscle_mass_taut/N`: the same with the passive curve that is never slack over the
//!   cycle (`examples/muscle-mass-taut.toml`), where the steps hardly grow with N, so the
//!   cost of a simulation follows the cost of a step; its one-off ladder goes to N = 128;
//! - `muscle_mass_damped/N`: the default chain with a fibre damper in each segment
//!   (`examples/muscle-mass-damped.toml`, beta_f = 0.01), the same measurements.

use criterion::Criterion;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use workloop::config::LoadedConfig;
use workloop::model::Model;
use workloop::sim::{simulate, Settings};

const FAST: [&str; 2] = ["solver.rtol=1e-8", "solver.steady_tol=1e-6"];

fn load(file: &str, extra: &[String]) -> (Box<dyn Model>, Settings) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(file);
    let mut sets: Vec<String> = FAST.iter().map(|s| s.to_string()).collect();
    sets.extend(extra.iter().cloned());
    let lc = LoadedConfig::from_file(&path, &sets).expect("example config");
    let model = lc.build_model().expect("model");
    let settings = lc.settings(&*model);
    (model, settings)
}

const SEGMENTS: [usize; 5] = [1, 2, 4, 8, 16];
/// The chains benchmarked against N: (group, example at lambda = 30, the N of the one-off
/// ladder after the criterion runs).
const CHAINS: [(&str, &str, &[usize]); 3] = [
    (
        "muscle_mass",
        "examples/formulations/muscle_mass.toml",
        &[1, 2, 4, 8, 16, 32, 64, 100],
    ),
    (
        "muscle_mass_taut",
        "examples/muscle-mass-taut.toml",
        &[1, 2, 4, 8, 16, 32, 64, 100, 128],
    ),
    (
        "muscle_mass_damped",
        "examples/muscle-mass-damped.toml",
        &[1, 2, 4, 8, 16, 32, 64, 100, 128],
    ),
];

fn main() {
    let mut c = Criterion::default().without_plots().configure_from_args();
    {
        let mut g = c.benchmark_group("formulation");
        g.sample_size(10).measurement_time(Duration::from_secs(3));
        let mut cases = vec![("root", "examples/root.toml".to_string())];
        for name in [
            "muscle_mass",
            "series_elastic",
            "activation_shift",
            "fibre_types",
            "history",
            "active_titin",
            "prescribed_length",
            "prescribed_mtu",
        ] {
            cases.push((name, format!("examples/formulations/{name}.toml")));
        }
        for (name, file) in &cases {
            let (model, settings) = load(file, &["scaling.lambda=1".into()]);
            g.bench_function(*name, |b| {
                b.iter(|| black_box(simulate(&*model, &settings).expect("runs").p_star()))
            });
        }
        g.finish();
    }
    for (group, file, _) in CHAINS {
        let mut g = c.benchmark_group(group);
        g.sample_size(10).measurement_time(Duration::from_secs(3));
        for n in SEGMENTS {
            let (model, settings) = load(file, &[format!("model.muscle_mass.segments={n}")]);
            g.bench_function(format!("{n}"), |b| {
                b.iter(|| black_box(simulate(&*model, &settings).expect("runs").p_star()))
            });
        }
        g.finish();
    }
    c.final_summary();
    for (group, file, ladder) in CHAINS {
        eprintln!(
            "{group} at lambda = 30: N, P* (W/kg), steps, time per simulation (s), per step (us)"
        );
        for &n in ladder {
            let (model, settings) = load(
                file,
                &[
                    format!("model.muscle_mass.segments={n}"),
                    "solver.max_steps=100000000".into(),
                ],
            );
            let t = Instant::now();
            let r = simulate(&*model, &settings).expect("runs");
            let dt = t.elapsed().as_secs_f64();
            eprintln!(
                "  {n:>3}  {:.6}  {:>7}  {dt:.3}  {:.2}",
                r.p_star(),
                r.stats.steps,
                1e6 * dt / r.stats.steps as f64
            );
        }
    }
}
