//! The conventions of a command-line tool: one-line usage errors, versions, help with the exit
//! statuses, completions and man pages, the effective config, `-` for standard input,
//! suggestions for misspelt keys, `sweep --json`, and one curve parameter set alone.

mod common;

use common::{example, run, text, BIN};
use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn usage_errors_are_one_line_with_the_prefix() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec![],
        vec!["simulate"],
        vec!["simulate", "x.toml", "--bogus"],
        vec!["nonesuch"],
        vec!["optimize", "--max-evals", "abc"],
        vec!["completions", "nosh"],
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = text(&o.stderr);
        assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
        assert!(e.starts_with("workloop: "), "{args:?}: {e}");
        assert!(text(&o.stdout).is_empty());
    }
}

#[test]
fn version_help_completions_and_man_pages() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &["--version"]);
    assert_eq!(o.status.code(), Some(0));
    let v = text(&o.stdout);
    // HDF5 is the 2.2.0 bundled in hdf5-metno-src, linked statically (not Debian's 1.10).
    assert!(
        v.contains("SUNDIALS 6.4") && v.contains("HDF5 2.2.0"),
        "{v}"
    );
    let o = run(dir.path(), &["--help"]);
    let h = text(&o.stdout);
    assert!(h.contains("Exit status:") && h.contains("130") && h.contains("Examples:"));
    for shell in ["bash", "zsh", "fish"] {
        let o = run(dir.path(), &["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let s = text(&o.stdout);
        assert!(s.contains("simulate") && s.contains("reference"), "{shell}");
    }
    let o = run(dir.path(), &["man"]);
    assert!(text(&o.stdout).starts_with(".ie"), "roff");
    let o = run(dir.path(), &["man", "-o", "man"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for page in ["workloop.1", "workloop-simulate.1", "workloop-sweep.1"] {
        assert!(dir.path().join("man").join(page).is_file(), "{page}");
    }
}

/// Every formulation's named choices and numeric parameters are in `config`'s output with
/// their defaults (a parameter of another mode, a sawtooth's shortening fraction under a
/// sine, stays out),
/// and the output reads back to the same config: its own `config` output is the same text.
#[test]
fn config_fills_in_every_formulations_defaults() {
    let dir = tempfile::tempdir().unwrap();
    for f in workloop::config::formulation::names() {
        let set = format!("model.formulation={f}");
        let o = run(dir.path(), &["config", "--set", &set]);
        assert_eq!(o.status.code(), Some(0), "{f}: {}", text(&o.stderr));
        let eff = text(&o.stdout);
        let lc = workloop::config::LoadedConfig::from_text(&eff, "eff", &[])
            .unwrap_or_else(|e| panic!("{f}: {e:?}\n{eff}"));
        assert_eq!(lc.effective_toml(), eff, "{f}");
        let formulation = lc.formulation();
        for (key, default) in formulation.choices() {
            assert!(
                eff.contains(&format!("\n{key} = \"{default}\"")),
                "{f}: {key}\n{eff}"
            );
        }
        for p in formulation.params() {
            let short = p.key.rsplit('.').next().unwrap();
            let mode_only = short == "shortening_fraction";
            assert_eq!(
                eff.contains(&format!("\n{short} = ")),
                !mode_only,
                "{f}: {short}\n{eff}"
            );
        }
    }
}

#[test]
fn config_prints_the_effective_config_which_reads_back_to_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let o = run(
        dir.path(),
        &["config", ex.to_str().unwrap(), "--set", "scaling.lambda=10"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let eff = text(&o.stdout);
    assert!(
        eff.contains("lambda = 10") && eff.contains("tau_act = 0.025"),
        "{eff}"
    );
    std::fs::write(dir.path().join("eff.toml"), &eff).unwrap();
    let p = |args: &[&str]| -> f64 {
        let o = run(dir.path(), args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["p_star"].as_f64().unwrap()
    };
    let a = p(&["simulate", "eff.toml", "--json"]);
    let b = p(&[
        "simulate",
        ex.to_str().unwrap(),
        "--set",
        "scaling.lambda=10",
        "--json",
    ]);
    assert_eq!(a, b, "the effective config is the same run, bit for bit");
}

#[test]
fn a_dash_is_standard_input_for_a_config_and_refused_as_an_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = std::fs::read_to_string(example()).unwrap();
    let mut child = Command::new(BIN)
        .current_dir(dir.path())
        .args(["simulate", "-", "--json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(cfg.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let from_stdin: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = run(
        dir.path(),
        &["simulate", example().to_str().unwrap(), "--json"],
    );
    let from_file: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(from_stdin["p_star"], from_file["p_star"]);
    let o = run(
        dir.path(),
        &["simulate", example().to_str().unwrap(), "-o", "-"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("standard output cannot take this file"));
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}

#[test]
fn a_misspelt_key_section_or_value_gets_a_suggestion() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    for (set, want) in [
        ("solver.rtl=1e-8", "did you mean `rtol`?"),
        ("solvr.rtol=1e-8", "did you mean `solver`?"),
        ("solver.method=bfd", "did you mean `bdf`?"),
        ("muscle.strain_rate=5", "did you mean `strain_rate_max`?"),
    ] {
        let o = run(
            dir.path(),
            &["simulate", ex.to_str().unwrap(), "--set", set],
        );
        assert_eq!(o.status.code(), Some(2), "{set}");
        let e = text(&o.stderr);
        assert!(e.contains(want), "{set}: {e}");
    }
    // Nothing close: no suggestion.
    let o = run(
        dir.path(),
        &["simulate", ex.to_str().unwrap(), "--set", "solver.zzz=1"],
    );
    assert!(!text(&o.stderr).contains("did you mean"));
}

#[test]
fn sweep_json_is_one_object() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("base.toml"),
        "[solver]\nrtol = 1e-6\natol = 1e-6\nsteady_tol = 1e-4\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "base = \"base.toml\"\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.5, 1.0]\n",
    )
    .unwrap();
    let o = run(dir.path(), &["sweep", "s.toml", "-o", "s.h5", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["runs"], 2);
    assert_eq!(v["ok"], 2);
    assert_eq!(v["failed"], 0);
    assert_eq!(v["interrupted"], false);
}

#[test]
fn one_physiological_curve_parameter_can_be_set_alone() {
    // It used to fail with "missing field `slope_isometric`": the other parameters now are
    // the default curve's.
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        dir.path(),
        &["config", "--set", "curves.force_velocity.f_max=1.6"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let eff = text(&o.stdout);
    assert!(
        eff.contains("f_max = 1.6") && eff.contains("slope_isometric = 4.960858012952982"),
        "{eff}"
    );
    // A value out of range is named.
    let o = run(
        dir.path(),
        &["config", "--set", "curves.force_velocity.f_max=0.9"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("f_max = 0.9"));
    // The parameters (slope 4, curvature 0.75, F_max 1.5, eccentric [0.6, 0.225/0.925]) give
    // the hand-made curve (the default until 2026-12-20, examples/hand-made-fv.toml) back.
    use workloop::config::LoadedConfig;
    use workloop::model::curves::CurveKind;
    use workloop::model::physio::ForceVelocityParams;
    let hand_made_points =
        LoadedConfig::from_file(&common::repo("examples/hand-made-fv.toml"), &[])
            .unwrap()
            .config
            .curves
            .points(CurveKind::ForceVelocity)
            .unwrap();
    let hand_made = ForceVelocityParams {
        slope_isometric: 4.0,
        curvature: 0.75,
        f_max: 1.5,
        eccentric_shape: [0.6, 0.225 / 0.925],
    };
    for (p, q) in hand_made
        .control_points()
        .unwrap()
        .iter()
        .zip(hand_made_points)
    {
        for k in 0..2 {
            assert!((p[k] - q[k]).abs() <= 4.0 * f64::EPSILON, "{p:?} vs {q:?}");
        }
    }
}
