//! The same model written independently in C (`benches/c/workloop_baseline.c`, the baseline of
//! `benches/c_baseline.rs`) against the same CVODES: P* and the work bit for bit, and every
//! solver counter equal, on the shipped example at rtol 1e-10 and 1e-8 and on the stiff
//! muscle (the README's "identical P* (bit for bit) and identical counters").
//!
//! The C file is compiled here as the bench compiles it (`$CC`, default `cc`, `-std=c99 -O2`)
//! into a temporary directory, and given every number the Rust model is built from. A missing
//! C compiler fails the test with one line naming the Debian packages (scripts/install-deps
//! installs them).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use workloop::config::LoadedConfig;

mod common;
#[path = "../benches/c/harness.rs"]
mod harness;
use common::{example, repo, text};

const CASES: [(&str, &[&str]); 3] = [
    ("example, rtol 1e-10", &[]),
    (
        "example, rtol 1e-8",
        &["solver.rtol=1e-8", "solver.steady_tol=1e-6"],
    ),
    (
        "stiff, rtol 1e-10",
        &["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"],
    ),
];

fn compile(dir: &Path) -> PathBuf {
    harness::compile(&repo(""), dir)
}

fn c_args(lc: &LoadedConfig) -> Vec<String> {
    harness::c_args(lc, 0)
}

#[test]
fn c_baseline_gives_the_same_p_star_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let exe = compile(dir.path());
    for (name, sets) in CASES {
        // The C program is plain cycling from rest: the Rust side runs the same strategy.
        let sets: Vec<String> = sets
            .iter()
            .map(|s| s.to_string())
            .chain(["solver.periodic=cycling".to_string()])
            .collect();
        let lc = LoadedConfig::from_file(&example(), &sets).unwrap();
        let out = Command::new(&exe).args(c_args(&lc)).output().unwrap();
        assert!(
            out.status.success(),
            "{name}: C baseline failed: {}",
            text(&out.stderr)
        );
        let c: BTreeMap<String, String> = text(&out.stdout)
            .lines()
            .filter_map(|l| l.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let num = |k: &str| -> f64 {
            c.get(k)
                .unwrap_or_else(|| panic!("{name}: the C program printed no {k}"))
                .parse()
                .unwrap()
        };
        let model = lc.build_root().unwrap();
        let r = workloop::sim::simulate(&model, &lc.settings(&model)).unwrap();
        eprintln!(
            "{name}: P* Rust {:.17e}, C {:.17e}; steps {} / {}",
            r.p_star(),
            num("p_star"),
            r.stats.steps,
            num("steps")
        );
        // %.17g round-trips: equal doubles print and parse to equal doubles.
        assert_eq!(r.p_star().to_bits(), num("p_star").to_bits(), "{name}: P*");
        assert_eq!(r.work().to_bits(), num("work").to_bits(), "{name}: work");
        for (key, rust) in harness::counters(&r) {
            assert_eq!(num(key) as i64, rust, "{name}: {key}");
        }
    }
}
