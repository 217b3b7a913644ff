//! Issue 12: the IOOS compliance-checker at CF-1.11 on every kind of output (run, sweep with
//! its grid and saved cycles, reference, table3, optimize), group by group
//! (`scripts/cf-check` copies each group into a flat netCDF-4 file, since the checker reads
//! only the root group). Needs the checker's venv that `scripts/install-deps` makes
//! (`$WORKLOOP_CF_VENV`, default `~/.cache/workloop/cf-checker`).
//!
//! No group has an error. Time is the coordinate `t` (elapsed s): a dimension named `time`
//! is taken by the checker for a calendar axis (§5.1), which needs units "s since <epoch>"
//! (§4.4), and an invented epoch would make xarray decode elapsed seconds as dates.
//! What remains, asserted exactly so that anything new fails:
//! - warnings (§2.3) for the dotted config-key names of a sweep's varied keys
//!   (`excitation.u_max`) and optimize's parameters (`oscillator.c1`, also as global
//!   attributes), which are kept because they are what `--set` takes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{example, repo, run, text};

fn venv_python() -> PathBuf {
    let venv = std::env::var_os("WORKLOOP_CF_VENV").map_or_else(
        || Path::new(&std::env::var_os("HOME").expect("HOME")).join(".cache/workloop/cf-checker"),
        PathBuf::from,
    );
    let py = venv.join("bin/python");
    assert!(
        py.exists(),
        "no CF checker at {}: run scripts/install-deps (it installs compliance-checker there)",
        py.display()
    );
    py
}

fn ok(dir: &Path, args: &[&str]) {
    let o = run(dir, args);
    assert!(
        matches!(o.status.code(), Some(0 | 5)),
        "{args:?}: {}",
        text(&o.stderr)
    );
}

/// The checker's report on `file`: group -> (errors, warnings).
fn check(file: &Path) -> Vec<(String, Vec<String>, Vec<String>)> {
    let o = Command::new(venv_python())
        .arg(repo("scripts/cf-check"))
        .arg(file)
        .output()
        .unwrap();
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "cf-check {}: {}",
        file.display(),
        text(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let strs = |x: &serde_json::Value| -> Vec<String> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    v["groups"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(g, r)| {
            assert!(
                strs(&r["exceptions"]).is_empty(),
                "{}: {g}: checker exceptions {}",
                file.display(),
                r["exceptions"]
            );
            (g.clone(), strs(&r["errors"]), strs(&r["warnings"]))
        })
        .collect()
}

/// The groups of `file` with a time dimension `t` (h5py, independent of the checker).
fn time_groups(file: &Path) -> BTreeSet<String> {
    let o = Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(
            "import h5py, sys\n\
             out = []\n\
             def visit(name, obj):\n\
             \x20   if isinstance(obj, h5py.Dataset) and name.split('/')[-1] == 't' and obj.attrs.get('CLASS') == b'DIMENSION_SCALE':\n\
             \x20       out.append('/' + name.rsplit('/', 1)[0] if '/' in name else '/')\n\
             h5py.File(sys.argv[1], 'r').visititems(visit)\n\
             print('\\n'.join(out))",
        )
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    text(&o.stdout)
        .lines()
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

/// Every group of every output kind: no error, no warning but §2.3 on dotted config keys, at
/// least the groups each layout has, and the time series among them.
#[test]
fn every_output_kind_passes_cf_1_11_but_for_the_stated_warnings() {
    // Fails at once, naming the fix, when the checker is not installed.
    venv_python();
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let ex = example();
    let ex = ex.to_str().unwrap();
    let spec = repo("examples/sweeps/paper.toml");
    ok(dir, &["simulate", ex, "-o", "run.h5"]);
    ok(
        dir,
        &[
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            "sweep.h5",
            "--grid",
            "--save-series",
            "-q",
        ],
    );
    ok(
        dir,
        &[
            "reference",
            ex,
            "-o",
            "ref.h5",
            "--times",
            "0,0.5,1",
            "--rtols",
            "1e-6,1e-7,1e-8",
        ],
    );
    ok(dir, &["table3", "-o", "t3"]);
    ok(
        dir,
        &[
            "continue",
            ex,
            "--param",
            "excitation.frequency",
            "--to",
            "1.05",
            "-o",
            "branch.h5",
        ],
    );
    let start = repo("examples/optimize-start.toml");
    ok(
        dir,
        &[
            "optimize",
            start.to_str().unwrap(),
            "--max-evals",
            "8",
            "--seed",
            "1",
            "-o",
            "opt",
            "--quiet",
        ],
    );
    let fit_loop = repo("examples/lab/fit-loop.toml");
    ok(
        dir,
        &[
            "calibrate",
            fit_loop.to_str().unwrap(),
            "--max-evals",
            "0",
            "--max-iter",
            "1",
            "-o",
            "cal",
        ],
    );
    // (file, groups at least, how many groups lie along a time dimension `t`)
    for (f, min_groups, time_series) in [
        ("cal/calibrate.h5", 4, 1),
        ("run.h5", 8, 1),
        ("sweep.h5", 18, 0),
        ("ref.h5", 3, 1),
        ("t3/table3.h5", 145, 32),
        ("opt/optimize.h5", 2, 0),
        ("branch.h5", 2, 0),
    ] {
        let path = dir.join(f);
        let report = check(&path);
        assert!(report.len() >= min_groups, "{f}: {} groups", report.len());
        let with_time = time_groups(&path);
        assert_eq!(
            with_time.len(),
            time_series,
            "{f}: the groups with a time dimension: {with_time:?}"
        );
        let checked: BTreeSet<&String> = report.iter().map(|(g, _, _)| g).collect();
        assert!(
            with_time.iter().all(|g| checked.contains(g)),
            "{f}: a time series group was not checked"
        );
        for (g, errors, warnings) in &report {
            assert!(errors.is_empty(), "{f}: {g}: {errors:?}");
            for w in warnings {
                // "§2.3 Naming Conventions: <variable|dimension|global attribute> NAME should
                // begin with a letter ...": NAME is a dotted config key.
                let words: Vec<&str> = w.split_whitespace().collect();
                let name = words
                    .iter()
                    .position(|&x| x == "should")
                    .and_then(|i| i.checked_sub(1))
                    .map(|i| words[i]);
                let dotted = w.starts_with("§2.3 Naming Conventions: ")
                    && name.is_some_and(|n| n.contains('.'));
                assert!(dotted, "{f}: {g}: warning {w}");
            }
        }
        eprintln!(
            "{f}: {} groups, {} along t, no error",
            report.len(),
            with_time.len()
        );
    }

    // The check is not blind: a unit udunits does not know is an error.
    let errors = errors_after(
        dir,
        "['cycles/work'].attrs['units'] = 'furlongs per bogus'",
        "/cycles",
    );
    assert!(
        errors.iter().any(|e| e.contains("furlongs per bogus")),
        "{errors:?}"
    );
    // Nor blind to time: `t` with standard_name "time" becomes a calendar axis, whose units
    // "s" lack the "since <epoch>" it then needs (§4.4).
    let errors = errors_after(
        dir,
        "['steady_cycle/t'].attrs['standard_name'] = 'time'",
        "/steady_cycle",
    );
    assert!(errors.iter().any(|e| e.starts_with("§4.4")), "{errors:?}");
}

/// The checker's errors on `group` of a copy of `dir`/run.h5 changed by the h5py statement
/// `File(...)<change>`.
fn errors_after(dir: &Path, change: &str, group: &str) -> Vec<String> {
    let bad = dir.join("bad.h5");
    std::fs::copy(dir.join("run.h5"), &bad).unwrap();
    let o = Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(format!(
            "import h5py, sys\nh5py.File(sys.argv[1], 'r+'){change}"
        ))
        .arg(&bad)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let report = check(&bad);
    report.into_iter().find(|(g, ..)| g == group).unwrap().1
}
