//! Every shipped formulation through the commands: each example of `examples/formulations/`
//! is a complete, steady config of the formulation it is named after (`NAME.toml`, or
//! `NAME-VARIANT.toml` for a variant such as `prescribed_length-pulses.toml`), listed in the
//! README's table; the formulation is a sweep axis (a string column) whose runs equal the single
//! simulations; `table3` and `optimize` run on a formulation's config.

mod common;

use workloop::config::formulation::names;
use workloop::config::LoadedConfig;
use workloop::sim::simulate;

fn examples() -> Vec<(String, std::path::PathBuf)> {
    let dir = common::repo("examples/formulations");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            // NAME-VARIANT: a variant of formulation NAME's example.
            let name = stem.split('-').next().unwrap_or(&stem).to_string();
            (name, p)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_formulation_has_a_steady_example_and_a_readme_row() {
    let readme = std::fs::read_to_string(common::repo("README.md")).unwrap();
    let shipped: Vec<String> = examples().into_iter().map(|(n, _)| n).collect();
    for name in names() {
        if name == "root" {
            continue;
        }
        assert!(shipped.iter().any(|s| s == name), "no example for {name}");
        assert!(
            readme.contains(&format!("| `{name}` |")),
            "{name} is not in the README's table"
        );
    }
    for (name, path) in examples() {
        let lc = LoadedConfig::from_file(&path, &[]).unwrap();
        let model = lc.build_model().unwrap();
        assert_eq!(model.name(), name, "{}", path.display());
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        assert!(r.steady, "{name} is not steady");
        assert!(
            r.p_star().is_finite() && r.p_star() > 0.0,
            "{name}: {}",
            r.p_star()
        );
        // The length checked to stay > 0 is a normalised length no longer than the work
        // loop's (a fibre is shorter than its MTU, a chain's shortest segment than the mean),
        // at every sample of the steady cycle: naming a longer one would let the shortest
        // element through zero unseen.
        let k = model.shortest_length().expect("a muscle length");
        let q = model.observables()[k];
        assert!(matches!(q.name, "lh" | "lh_min"), "{name}: {}", q.name);
        assert_eq!(q.units, "1", "{name}: {}", q.name);
        let shortest = r.steady_series.column(q.name).unwrap();
        let whole = &r.steady_series.columns[r.axes.length];
        for (s, w) in shortest.iter().zip(whole) {
            assert!(
                *s > 0.0 && *s <= w + 1e-12,
                "{name}: {} = {s}, length {w}",
                q.name
            );
        }
    }
}

#[test]
fn the_formulation_is_a_sweep_axis() {
    let base = common::example();
    let p = common::sweep_p_star(
        &base,
        "model.formulation",
        "\"root\", \"activation_shift\", \"fibre_types\"",
    );
    for (i, name) in ["root", "activation_shift", "fibre_types"]
        .iter()
        .enumerate()
    {
        let lc =
            LoadedConfig::from_file(&base, &[format!("model.formulation=\"{name}\"")]).unwrap();
        let model = lc.build_model().unwrap();
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        assert_eq!(p[i], r.p_star(), "{name}");
    }
    assert_ne!(p[0], p[1], "the axis changes the model");
}

#[test]
fn table3_and_optimize_run_a_formulation() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::repo("examples/formulations/activation_shift.toml");
    let o = common::run(
        dir.path(),
        &["table3", cfg.to_str().unwrap(), "--json", "-o", "t3"],
    );
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 16);
    // Row 11 (f = 1, eps0 = 10, u_max = 1, lambda = 1) is the example itself, by plain
    // cycling: table3 keeps each row's whole run from rest (Fig 4), which is plain cycling.
    let lc = LoadedConfig::from_file(&cfg, &["solver.periodic=cycling".to_string()]).unwrap();
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    let row = rows
        .iter()
        .find(|r| {
            r["excitation.frequency"] == 1.0
                && r["muscle.strain_rate_max"] == 10.0
                && r["excitation.u_max"] == 1.0
                && r["scaling.lambda"] == 1.0
        })
        .unwrap();
    assert!((row["p_star"].as_f64().unwrap() / r.p_star() - 1.0).abs() < 1e-12);
    // optimize: a short search writes a config of the same formulation.
    let cfg = common::repo("examples/formulations/fibre_types.toml");
    let o = common::run(
        dir.path(),
        &[
            "optimize",
            cfg.to_str().unwrap(),
            "--max-evals",
            "20",
            "--quiet",
            "-o",
            "opt",
        ],
    );
    // 20 evaluations confirm no optimum (exit 5); anything else is a failure.
    assert!(
        o.status.success() || o.status.code() == Some(5),
        "{}",
        common::text(&o.stderr)
    );
    let written = std::fs::read_to_string(dir.path().join("opt/optimized.toml")).unwrap();
    let lc = LoadedConfig::from_text(&written, "optimized.toml", &[]).unwrap();
    assert_eq!(lc.build_model().unwrap().name(), "fibre_types");
}

/// Every parameter of every formulation at hostile values (NaN, infinities, the extremes of
/// f64, zero, negative): never a panic; a refusal is exit 2 with one line that names the key
/// and writes the value readably (no 300-digit numbers); an accepted value runs or fails as
/// a solver or steadiness error, one line.
#[test]
fn hostile_values_of_every_formulation_parameter() {
    let dir = tempfile::tempdir().unwrap();
    for name in names() {
        let f = workloop::config::formulation::find(name).unwrap();
        for p in f.params() {
            for v in ["nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "0", "-1"] {
                let form = format!("model.formulation=\"{name}\"");
                let set = format!("{}={v}", p.key);
                let o = common::run(
                    dir.path(),
                    &[
                        "simulate",
                        "/dev/null",
                        "--set",
                        &form,
                        "--set",
                        &set,
                        "--set",
                        "solver.max_cycles=3",
                        "--set",
                        "solver.max_steps=20000",
                        "--allow-unsteady",
                    ],
                );
                let err = common::text(&o.stderr);
                let code = o.status.code();
                assert!(matches!(code, Some(0..=3)), "{set}: exit {code:?}: {err}");
                if code != Some(0) {
                    assert_eq!(err.trim_end().lines().count(), 1, "{set}: {err}");
                }
                if code == Some(2) {
                    // The key, or (for a conflict between two keys) its name in the message.
                    let short = p.key.rsplit('.').next().unwrap();
                    assert!(err.contains(p.key) || err.contains(short), "{set}: {err}");
                    assert!(
                        !err.contains("0000000000000000"),
                        "{set}: unreadable number: {err}"
                    );
                }
            }
        }
    }
}

/// `scripts/compare_formulations.py`, which writes the README's side-by-side table, reads
/// `table3 --json` as it is now: on two configs' Table 3 it writes one row per run with each
/// config's P* in the printed form (the script once read keys that `table3 --json` had
/// renamed, and failed).
#[test]
fn the_comparison_script_reads_table3_json() {
    let d = tempfile::tempdir().unwrap();
    let names = ["root", "activation_shift"];
    let configs = [
        common::repo("examples/root.toml"),
        common::repo("examples/formulations/activation_shift.toml"),
    ];
    let mut p_star = vec![];
    for (name, config) in names.iter().zip(&configs) {
        let out = d.path().join(name);
        let o = common::run(
            d.path(),
            &[
                "table3",
                config.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--json",
            ],
        );
        assert!(o.status.success(), "{}", common::text(&o.stderr));
        std::fs::write(d.path().join(format!("{name}.json")), &o.stdout).unwrap();
        let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let p: Vec<f64> = rows
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["p_star"].as_f64().unwrap())
            .collect();
        p_star.push(p);
    }
    let o = std::process::Command::new("/usr/bin/python3")
        .arg(common::repo("scripts/compare_formulations.py"))
        .arg(d.path())
        .args(names)
        .output()
        .expect("python3 with h5py and matplotlib (scripts/install-deps)");
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    let md = std::fs::read_to_string(d.path().join("comparison.md")).unwrap();
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 2 + 16, "{md}");
    assert!(rows[0].contains("`root` | `activation_shift`"), "{md}");
    // Run 11: f = 1 Hz, eps0 = 10, u_max = 1, lambda = 1, as `table3` lists it.
    let cells: Vec<&str> = rows[2 + 10].split(" | ").collect();
    assert_eq!(&cells[..4], ["| 1", "10", "1", "1"], "{}", rows[12]);
    for (k, p) in p_star.iter().enumerate() {
        let printed: f64 = cells[5 + k].trim_end_matches(" |").parse().unwrap();
        assert!(
            (printed / p[10] - 1.0).abs() < 5e-4,
            "{printed} vs {}",
            p[10]
        );
    }
    for ext in ["png", "svg"] {
        assert!(d.path().join(format!("comparison.{ext}")).is_file());
    }
}
