//! The steady-state strategies against each other and against the C baseline (plain cycling
//! from rest in C99 over the same CVODES, `benches/c/`), at the same tolerances.
//!
//! Cases: the shipped example (examples/root.toml, rtol = atol = 1e-10, steady_tol 1e-8)
//! and the stiff muscle (eps0 = 0.05 1/s, tau_act = 0.025 s).
//!
//! Groups:
//! - `steady/<case>/<method>`: one simulation in process (`workloop::sim`), for plain
//!   cycling, Newton shooting, and the accelerated strategy with several loose tolerances and
//!   Anderson memories (`default` is [`AccelOptions::default`]), and the C program's own
//!   timing of one simulation (`c`);
//! - `process/<case>/{workloop,c}`: whole-process wall time of `workloop simulate CONFIG`
//!   (the release binary, default strategy, summary on stdout) and of the C program doing
//!   one simulation.
//!
//! Then, on stderr, each method's P* and its error against the certified value, cycles and
//! steps, and the whole-process medians with their ratio.

#[path = "c/harness.rs"]
#[allow(dead_code)] // shared with c_baseline, which uses the rest of it
mod harness;

use criterion::Criterion;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use workloop::config::LoadedConfig;
use workloop::model::system::MuscleOscillator;
use workloop::sim::{simulate, simulate_accelerated, AccelOptions, Periodic, Settings};

/// (name, overrides).
const CASES: [(&str, &[&str]); 2] = [
    ("example", &[]),
    (
        "stiff",
        &["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"],
    ),
];

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Case {
    name: &'static str,
    overrides: Vec<String>,
    /// The config with `solver.periodic = "cycling"`, the C program's strategy.
    loaded_c: LoadedConfig,
    model: MuscleOscillator,
    settings: Settings,
}

fn load(name: &'static str, overrides: &[&str]) -> Case {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let loaded = LoadedConfig::from_file(&manifest().join("examples/root.toml"), &overrides)
        .expect("example config");
    let model = loaded.build_root().expect("model");
    let settings = loaded.settings(&model);
    let mut c_overrides = overrides.clone();
    c_overrides.push("solver.periodic=cycling".into());
    let loaded_c = LoadedConfig::from_file(&manifest().join("examples/root.toml"), &c_overrides)
        .expect("example config");
    Case {
        name,
        overrides,
        loaded_c,
        model,
        settings,
    }
}

/// The strategies compared: a name and how to run one simulation.
type Method = (&'static str, Box<dyn Fn(&Case) -> workloop::sim::RunResult>);

fn methods() -> Vec<Method> {
    let with = |p: Periodic| {
        move |c: &Case| {
            let mut s = c.settings.clone();
            s.periodic = p;
            simulate(black_box(&c.model), &s).expect("simulation")
        }
    };
    let accel = |loose_rtol: f64, memory: usize| {
        move |c: &Case| {
            simulate_accelerated(
                black_box(&c.model),
                &c.settings,
                &AccelOptions { loose_rtol, memory },
            )
            .expect("simulation")
        }
    };
    let d = AccelOptions::default();
    vec![
        ("cycling", Box::new(with(Periodic::Cycling))),
        ("shooting", Box::new(with(Periodic::Shooting))),
        ("anderson_m2", Box::new(accel(0.0, 2))),
        ("loose1e-5_m0", Box::new(accel(1e-5, 0))),
        ("loose1e-7_m2", Box::new(accel(1e-7, 2))),
        ("loose1e-6_m2", Box::new(accel(1e-6, 2))),
        ("loose1e-4_m2", Box::new(accel(1e-4, 2))),
        ("default", Box::new(accel(d.loose_rtol, d.memory))),
    ]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The certified P* of a case and its bound, from the reference ladders.
fn certified(case: &Case) -> (f64, f64) {
    use workloop::reference::ladder::{reference, DEFAULT_RTOLS};
    let r = reference(&case.model, &case.settings, &DEFAULT_RTOLS, &[]).expect("reference");
    assert!(r.p_star.converged, "{}: P* not certified", case.name);
    (r.p_star.value, r.p_star.error)
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let cases: Vec<Case> = CASES.iter().map(|(n, o)| load(n, o)).collect();
    let exe = harness::compile(&manifest(), &manifest().join("target/c_baseline"));
    let workloop = PathBuf::from(env!("CARGO_BIN_EXE_workloop"));
    let methods = methods();

    for case in &cases {
        let mut g = c.benchmark_group(format!("steady/{}", case.name));
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        for (name, run) in &methods {
            g.bench_function(*name, |b| b.iter(|| run(case)));
        }
        g.bench_function("c", |b| {
            b.iter_custom(|iters| {
                let out = Command::new(&exe)
                    .args(harness::c_args(&case.loaded_c, iters as usize))
                    .output()
                    .expect("C baseline");
                let s = String::from_utf8_lossy(&out.stdout);
                let ns: f64 = s
                    .lines()
                    .find_map(|l| l.strip_prefix("total_ns="))
                    .expect("total_ns")
                    .parse()
                    .expect("ns");
                Duration::from_nanos(ns as u64)
            })
        });
        g.finish();
    }

    // Whole processes, alternating, so that both see the same machine.
    let mut process = Vec::new();
    for case in &cases {
        let mut wl = Command::new(&workloop);
        wl.arg("simulate")
            .arg(manifest().join("examples/root.toml"));
        for o in &case.overrides {
            wl.args(["--set", o]);
        }
        let mut cc = Command::new(&exe);
        cc.args(harness::c_args(&case.loaded_c, 0));
        let time = |cmd: &mut Command| {
            let t = Instant::now();
            let st = cmd
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .expect("run");
            assert!(st.success(), "{cmd:?} failed");
            t.elapsed().as_secs_f64()
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for _ in 0..30 {
            a.push(time(&mut wl));
            b.push(time(&mut cc));
        }
        let (ma, mb) = (median(a.clone()), median(b.clone()));
        let mut g = c.benchmark_group(format!("process/{}", case.name));
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_secs(2));
        g.bench_function("workloop", |bn| bn.iter(|| time(&mut wl)));
        g.bench_function("c", |bn| bn.iter(|| time(&mut cc)));
        g.finish();
        process.push((case.name, ma, mb));
    }

    eprintln!("\nsteady-state strategies (one run each after the timing):");
    for case in &cases {
        let (p_ref, bound) = certified(case);
        eprintln!("  {}: certified P* = {p_ref:.15} +- {bound:.1e}", case.name);
        for (name, run) in &methods {
            let r = run(case);
            let (loose_cycles, loose_steps) = r
                .acceleration
                .as_ref()
                .map_or((0, 0), |a| (a.loose_cycles, a.loose_stats.steps));
            let sh_periods = r.shooting.as_ref().map_or(0, |s| s.periods);
            eprintln!(
                "    {name:<14} P* {:.13} rel err {:+.2e}  cycles {} (+{loose_cycles} loose, +{sh_periods} shooting periods)  steps {} (+{loose_steps} loose)",
                r.p_star(),
                r.p_star() / p_ref - 1.0,
                r.cycles.len(),
                r.stats.steps,
            );
        }
    }
    eprintln!("\nwhole process, medians of 30 alternating runs:");
    for (name, a, b) in process {
        eprintln!(
            "  {name}: workloop simulate {:.2} ms, C {:.2} ms, ratio C / workloop {:.2}",
            a * 1e3,
            b * 1e3,
            b / a
        );
    }
    c.final_summary();
}
