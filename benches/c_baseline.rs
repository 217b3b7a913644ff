//! Rust against C: the same model, events, restarts and tolerances written in C99 against the
//! same Debian SUNDIALS 6.4.1 CVODES (`benches/c/workloop_baseline.c`), timed the same way.
//!
//! The C file is compiled at run time with the system C compiler (`$CC`, default `cc`, -O2)
//! into `target/c_baseline/`, linked against the four SUNDIALS libraries the crate uses. It
//! reads the model and solver settings from its arguments (taken from the loaded config, so
//! both sides start from the same numbers), runs one untimed simulation, then times K
//! simulations itself with clock_gettime and prints the ns of each plus P* and its solver
//! counters. The Rust side times `workloop::sim::simulate` the same K times with `Instant`.
//!
//! Cases: the shipped example (examples/root.toml) at its default rtol 1e-10 and at rtol 1e-8
//! (steady_tol 1e-6, as in benches/engine.rs), and the stiff muscle (eps0 = 0.05 1/s,
//! tau_act = 0.025 s) at the default tolerances.
//!
//! Output: criterion groups `c_baseline/<case>/{rust,c}` (the C one through `iter_custom`
//! with the C program's own timing), then on stderr a paired table (rounds of K Rust runs and
//! K C runs, alternating, medians per simulation of wall time and of thread CPU time), the
//! ratios Rust / C, and P* and the counters of both with their differences.

#[path = "c/harness.rs"]
mod harness;

use criterion::Criterion;
use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use workloop::config::LoadedConfig;
use workloop::model::system::MuscleOscillator;
use workloop::sim::{simulate, RunResult, Settings};

const CASES: [(&str, &[&str]); 3] = [
    ("example_rtol1e-10", &[]),
    (
        "example_rtol1e-8",
        &["solver.rtol=1e-8", "solver.steady_tol=1e-6"],
    ),
    (
        "stiff_rtol1e-10",
        &["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"],
    ),
];

/// Paired rounds per case, and the wall time aimed at per batch of K simulations.
const ROUNDS: usize = 20;
const BATCH: Duration = Duration::from_millis(100);

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Case {
    name: &'static str,
    loaded: LoadedConfig,
    model: MuscleOscillator,
    settings: Settings,
}

fn load(name: &'static str, overrides: &[&str]) -> Case {
    // The C program is plain cycling from rest: the Rust side runs the same strategy.
    let overrides: Vec<String> = overrides
        .iter()
        .map(|s| s.to_string())
        .chain(["solver.periodic=cycling".to_string()])
        .collect();
    let loaded = LoadedConfig::from_file(&manifest().join("examples/root.toml"), &overrides)
        .expect("example config");
    let model = loaded.build_root().expect("model");
    let settings = loaded.settings(&model);
    Case {
        name,
        loaded,
        model,
        settings,
    }
}

/// Compiles the C baseline into target/c_baseline/ (every run: it takes well under a second).
fn build_c() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest().join("target"));
    harness::compile(&manifest(), &target.join("c_baseline"))
}

/// The C program's arguments for `case` (see [`harness::c_args`]).
fn c_args(case: &Case, reps: usize) -> Vec<String> {
    harness::c_args(&case.loaded, reps)
}

/// What the C program printed: per-repetition ns and the `key=value` results.
struct CReport {
    rep_ns: Vec<f64>,
    rep_cpu_ns: Vec<f64>,
    values: BTreeMap<String, String>,
}

impl CReport {
    fn num(&self, key: &str) -> f64 {
        self.values[key].parse().expect("number")
    }
}

fn run_c(exe: &Path, case: &Case, reps: usize) -> CReport {
    let out = Command::new(exe)
        .args(c_args(case, reps))
        .output()
        .expect("run the C baseline");
    assert!(
        out.status.success(),
        "C baseline failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut values = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some((k, v)) = line.split_once('=') {
            values.insert(k.to_string(), v.to_string());
        }
    }
    let list = |key: &str| -> Vec<f64> {
        values[key]
            .split(',')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().expect("ns"))
            .collect()
    };
    let (rep_ns, rep_cpu_ns) = (list("rep_ns"), list("rep_cpu_ns"));
    CReport {
        rep_ns,
        rep_cpu_ns,
        values,
    }
}

fn run_rust(case: &Case) -> RunResult {
    simulate(black_box(&case.model), black_box(&case.settings)).expect("simulation")
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn bench_criterion(c: &mut Criterion, exe: &Path, cases: &[Case]) {
    for case in cases {
        let mut g = c.benchmark_group(format!("c_baseline/{}", case.name));
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        g.bench_function("rust", |b| b.iter(|| run_rust(case)));
        g.bench_function("c", |b| {
            b.iter_custom(|iters| {
                let r = run_c(exe, case, iters as usize);
                Duration::from_nanos(r.num("total_ns") as u64)
            })
        });
        g.finish();
    }
}

/// Alternating rounds of K Rust and K C simulations; medians per simulation, and the check
/// that both sides computed the same thing.
fn paired_table(exe: &Path, cases: &[Case]) {
    let mut rows = Vec::new();
    for case in cases {
        let t0 = Instant::now();
        let r = run_rust(case);
        let one = t0.elapsed();
        let k = ((BATCH.as_secs_f64() / one.as_secs_f64()) as usize).clamp(3, 200);
        let (mut rust_ns, mut c_ns) = (Vec::new(), Vec::new());
        let (mut rust_cpu, mut c_cpu) = (Vec::new(), Vec::new());
        let mut last_c = None;
        for _ in 0..ROUNDS {
            for _ in 0..k {
                let (t, c0) = (Instant::now(), thread_cpu_ns());
                black_box(run_rust(case));
                rust_cpu.push(thread_cpu_ns() - c0);
                rust_ns.push(t.elapsed().as_nanos() as f64);
            }
            let cr = run_c(exe, case, k);
            c_ns.extend_from_slice(&cr.rep_ns);
            c_cpu.extend_from_slice(&cr.rep_cpu_ns);
            last_c = Some(cr);
        }
        let (rcpu, ccpu) = (median(&mut rust_cpu), median(&mut c_cpu));
        let cr = last_c.expect("rounds > 0");
        let (rmin, cmin) = (
            rust_ns.iter().cloned().fold(f64::INFINITY, f64::min),
            c_ns.iter().cloned().fold(f64::INFINITY, f64::min),
        );
        let (rmed, cmed) = (median(&mut rust_ns), median(&mut c_ns));
        eprintln!(
            "\n{}: K = {k} x {ROUNDS} rounds\n  time per simulation: Rust {:.3} ms, C {:.3} ms \
             (medians), ratio {:.3}; minima {:.3} / {:.3} ms, ratio {:.3}",
            case.name,
            rmed * 1e-6,
            cmed * 1e-6,
            rmed / cmed,
            rmin * 1e-6,
            cmin * 1e-6,
            rmin / cmin
        );
        eprintln!(
            "  thread CPU time per simulation: Rust {:.3} ms, C {:.3} ms (medians), ratio {:.3}",
            rcpu * 1e-6,
            ccpu * 1e-6,
            rcpu / ccpu
        );
        let p_rust = r.last().p_star;
        let p_c = cr.num("p_star");
        eprintln!(
            "  P*: Rust {p_rust:.15} W/kg, C {p_c:.15} W/kg, difference {:.3e} (relative {:.3e})",
            p_rust - p_c,
            (p_rust - p_c).abs() / p_rust.abs()
        );
        let pairs = harness::counters(&r);
        for (name, rust) in pairs {
            let c = cr.num(name) as i64;
            eprintln!(
                "  {name:>18}: Rust {rust:>9}  C {c:>9}  {}",
                if rust == c {
                    "same".to_string()
                } else {
                    format!("differ by {}", rust - c)
                }
            );
        }
        rows.push((case.name, rmed, cmed, rcpu, ccpu));
    }
    eprintln!(
        "\n| case | Rust ms | C ms | Rust / C wall | Rust / C thread CPU |\n|---|---|---|---|---|"
    );
    for (name, r, c, rc, cc) in rows {
        eprintln!(
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r * 1e-6,
            c * 1e-6,
            r / c,
            rc / cc
        );
    }
}

/// CPU time of the calling thread (ns): leaves out time the VM or the scheduler gave to
/// others, which wall time on a shared VM does not.
fn thread_cpu_ns() -> f64 {
    let t = nix::time::clock_gettime(nix::time::ClockId::CLOCK_THREAD_CPUTIME_ID)
        .expect("CLOCK_THREAD_CPUTIME_ID");
    t.tv_sec() as f64 * 1e9 + t.tv_nsec() as f64
}

fn main() {
    let exe = build_c();
    let cases: Vec<Case> = CASES.iter().map(|(n, o)| load(n, o)).collect();
    // `C_BASELINE_ARGS=1`: print each case's C command line (one simulation) and stop, for
    // running both sides under callgrind (see scripts/callgrind-baseline).
    if std::env::var_os("C_BASELINE_ARGS").is_some() {
        for case in &cases {
            println!(
                "{} {} {}",
                case.name,
                exe.display(),
                c_args(case, 0).join(" ")
            );
        }
        return;
    }
    // `C_BASELINE_ONE=<case>`: one Rust simulation of that case and nothing else (the Rust
    // side of the callgrind comparison).
    if let Some(name) = std::env::var_os("C_BASELINE_ONE") {
        let case = cases
            .iter()
            .find(|c| *c.name == *name)
            .expect("C_BASELINE_ONE: no such case");
        println!("p_star={:.17e}", run_rust(case).last().p_star);
        return;
    }
    // No plots: criterion's plotters backend would need a registered font.
    let mut c = Criterion::default().without_plots().configure_from_args();
    bench_criterion(&mut c, &exe, &cases);
    c.final_summary();
    // Criterion's profiling mode (`-- --profile-time S FILTER`, e.g. under callgrind): only
    // the selected benchmark runs, nothing else should land in the profile.
    if !std::env::args().any(|a| a == "--profile-time") {
        paired_table(&exe, &cases);
    }
}
