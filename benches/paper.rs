//! The paper's commands end to end, as a user runs them: `table3` (16 runs, the HDF5 file,
//! Figs 3 and 4) and `optimize` (simulations per second), with warm starts and from rest.

use criterion::{criterion_group, criterion_main, Criterion};
use std::process::Command;
use std::time::Duration;

/// Runs workloop; `ok` lists the exit codes that count as success.
fn workloop(args: &[&str], ok: &[i32]) {
    let out = Command::new(env!("CARGO_BIN_EXE_workloop"))
        .args(args)
        .output()
        .expect("run workloop");
    let code = out.status.code().unwrap_or(-1);
    assert!(
        ok.contains(&code),
        "exit {code}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn paper(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let t3 = dir.path().join("t3");
    let t3 = t3.to_str().unwrap();
    let opt = dir.path().join("opt");
    let opt = opt.to_str().unwrap();
    let mut g = c.benchmark_group("paper");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("table3 end to end", |b| {
        b.iter(|| workloop(&["table3", "-o", t3, "--force", "--json"], &[0]))
    });
    const EVALS: usize = 200;
    // Exit 1 or 5: a short search has not reached a strict maximum yet, expected here.
    for (name, rest) in [("", false), (" --from-rest", true)] {
        g.bench_function(format!("optimize 200 simulations{name}"), |b| {
            let evals = EVALS.to_string();
            let mut args = vec![
                "optimize",
                "--max-evals",
                &evals,
                "-o",
                opt,
                "--force",
                "--quiet",
            ];
            if rest {
                args.push("--from-rest");
            }
            b.iter(|| workloop(&args, &[0, 1, 5]))
        });
    }
    // The README's whole search (3000 simulations from examples/optimize-start.toml), warm
    // starts with the predicted P* (the default) against every simulation from rest and
    // against warm starts without the predicted P*, in the same run.
    let start = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/optimize-start.toml");
    for flag in ["", " --from-rest", " --no-predict-p-star"] {
        g.bench_function(
            format!("optimize 3000 simulations from the start{flag}"),
            |b| {
                let mut args = vec![
                    "optimize", start, "--seed", "1", "-o", opt, "--force", "--quiet",
                ];
                if let Some(f) = flag.strip_prefix(' ') {
                    args.push(f);
                }
                b.iter(|| workloop(&args, &[0]))
            },
        );
    }
    g.finish();
    eprintln!("(optimize: simulations per second = {EVALS} or 3000 / the time above, plus the 10 neighbour checks and 1 or 2 runs from rest at the optimum)");
}

criterion_group! {
    name = benches;
    // No plots: criterion's plots would need a registered font (plotters' ab_glyph backend).
    config = Criterion::default().without_plots();
    targets = paper
}
criterion_main!(benches);
