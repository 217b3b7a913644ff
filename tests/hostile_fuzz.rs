//! Hostile input, third round: the defects two fuzz passes found on 2026-12-21 (about 12,000
//! runs of mutated configs, sweep specs, targets files, CSV recordings and flags against the
//! release binary). Each test reproduces one and checks its class: exit 2 with one line
//! naming the thing, before any work, and nothing left behind; and a signal honoured when
//! standard error is closed.

mod common;

use common::{entries, example, refused, repo, run, text};
use std::path::Path;

/// A two-run sweep spec over the example in `dir`, with `axis` as its one axis.
fn spec(dir: &Path, axis: &str) -> String {
    let base = example();
    let text = format!(
        "base = {:?}\nset = [\"solver.rtol=1e-6\", \"solver.steady_tol=1e-4\"]\n[[axis]]\n{axis}\n",
        base.to_str().unwrap()
    );
    std::fs::write(dir.join("spec.toml"), text).unwrap();
    "spec.toml".into()
}

/// An axis named like a result variable of /grid was accepted, every run done, and then the
/// write failed (exit 1, "unknown library error") leaving a partial file and its journal.
#[test]
fn an_axis_named_like_a_result_variable_is_refused_before_any_run() {
    let zip = "zip = [ { key = \"excitation.frequency\", values = [1.0, 1.1] }, { key = \"excitation.duty\", values = [0.5, 0.6] } ]";
    for (name, extra) in [
        ("status", &[][..]),
        ("p_star", &[][..]),
        ("lh_min", &[][..]),
        ("steps", &[][..]),
        // With --save-series, the saved cycles' variables too.
        ("phase", &["--save-series"][..]),
        ("lh", &["--save-series"][..]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let s = spec(dir.path(), &format!("name = \"{name}\"\n{zip}"));
        let mut args = vec!["sweep", &s, "-o", "o.h5", "--grid", "--quiet"];
        args.extend(extra);
        let o = run(dir.path(), &args);
        refused(&o, &["spec.toml", &format!("axis name \"{name}\"")]);
        assert_eq!(entries(dir.path()), ["spec.toml"]);
    }
    // Without --grid the name is only a label: accepted.
    let dir = tempfile::tempdir().unwrap();
    let s = spec(dir.path(), &format!("name = \"status\"\n{zip}"));
    let o = run(dir.path(), &["sweep", &s, "-o", "o.h5", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// `--progress-interval` was checked only when progress was shown; `--threads` had no upper
/// bound (5000 threads took 38 s for two runs, 100000 never finished); a shard run refused
/// for `--grid` left the shard directory's lock file.
#[test]
fn sweep_flags_are_checked_whatever_else_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(dir.path(), "key = \"excitation.duty\"\nvalues = [0.5, 0.6]");
    for v in ["nan", "inf", "86401", "1e300"] {
        let o = run(
            dir.path(),
            &[
                "sweep",
                &s,
                "-o",
                "o.h5",
                "--quiet",
                "--progress-interval",
                v,
            ],
        );
        refused(&o, &["--progress-interval", "[0, 86400]"]);
    }
    for v in ["0", "1025", "100000"] {
        let o = run(dir.path(), &["sweep", &s, "-o", "o.h5", "--threads", v]);
        refused(&o, &["--threads", "1..=1024"]);
    }
    std::fs::create_dir(dir.path().join("shards")).unwrap();
    let o = run(
        dir.path(),
        &[
            "sweep",
            &s,
            "-o",
            "shards/o.h5",
            "--grid",
            "--shard-count",
            "2",
            "--shard-index",
            "0",
        ],
    );
    refused(&o, &["--grid", "needs the whole sweep"]);
    assert!(entries(&dir.path().join("shards")).is_empty());
    assert_eq!(entries(dir.path()), ["shards", "spec.toml"]);
}

/// `continue` followed the oscillator's c1 through a formulation without an oscillator (23
/// points of one P*), `optimize` searched its c1, c2, c3 and f_d, none of which it uses,
/// and a sweep over it gave the same row at every value.
#[test]
fn parameters_the_model_does_not_have_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = repo("examples/formulations/prescribed_length.toml");
    let o = run(
        dir.path(),
        &[
            "continue",
            cfg.to_str().unwrap(),
            "--param",
            "oscillator.c1",
            "--to",
            "2",
            "-o",
            "c.h5",
        ],
    );
    refused(&o, &["--param", "oscillator.c1", "not a parameter"]);
    let o = run(
        dir.path(),
        &[
            "optimize",
            cfg.to_str().unwrap(),
            "--max-evals",
            "8",
            "-o",
            "opt",
        ],
    );
    refused(&o, &["model.formulation", "no oscillator"]);
    // A sweep over it gave one row at every value.
    let spec = format!(
        "base = {:?}\n[[axis]]\nkey = \"oscillator.c1\"\nvalues = [1.0, 1.1]\n",
        cfg.to_str().unwrap()
    );
    std::fs::write(dir.path().join("s.toml"), spec).unwrap();
    let o = run(dir.path(), &["sweep", "s.toml", "-o", "s.h5", "--quiet"]);
    refused(&o, &["s.toml", "key oscillator.c1", "does not use it"]);
    std::fs::remove_file(dir.path().join("s.toml")).unwrap();
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
    // The load's parameters stay with the formulations that have one.
    let lc = workloop::config::LoadedConfig::from_file(
        &repo("examples/formulations/series_elastic.toml"),
        &[],
    )
    .unwrap();
    assert!(lc.params().iter().any(|p| p.key == "oscillator.c1"));
}

/// An optimiser box inside a parameter's domain but not what the config takes (c3 = 3,
/// where c3 < 2) was accepted, and the search spent simulations on points it cannot run.
#[test]
fn optimiser_boxes_must_hold_valid_values() {
    let dir = tempfile::tempdir().unwrap();
    for (bound, want) in [
        ("oscillator.c3=0:3", "the end 3 is not allowed"),
        ("oscillator.f_d=0:4", "each end a finite number > 0"),
        ("excitation.duty=0:1", "each end in (0, 1)"),
    ] {
        let o = run(
            dir.path(),
            &[
                "optimize",
                "--max-evals",
                "8",
                "-o",
                "opt",
                "--bound",
                bound,
            ],
        );
        refused(&o, &["--bound", want]);
        assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
    }
}

/// `--set 'muscle.l0=0.02<newline>sigma0=-1'` was accepted and its second line silently
/// dropped.
#[test]
fn a_set_value_is_one_toml_value() {
    let dir = tempfile::tempdir().unwrap();
    for cmd in ["config", "simulate"] {
        let o = run(
            dir.path(),
            &[
                cmd,
                example().to_str().unwrap(),
                "--set",
                "muscle.l0=0.02\nsigma0=-1",
            ],
        );
        refused(&o, &["more than one TOML value"]);
    }
    // A value that spans lines but is one value is taken.
    let o = run(
        dir.path(),
        &[
            "config",
            example().to_str().unwrap(),
            "--set",
            "excitation.duty=\n0.5",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// A prescribed length of 1e300 l0 never finished; lengths are bounded (100 l0).
#[test]
fn a_prescribed_length_has_an_upper_bound() {
    let dir = tempfile::tempdir().unwrap();
    for (f, key) in [
        ("prescribed_length", "model.prescribed_length.mean_length"),
        ("prescribed_mtu", "model.prescribed_mtu.mean_length"),
    ] {
        let cfg = repo(&format!("examples/formulations/{f}.toml"));
        let o = run(
            dir.path(),
            &[
                "simulate",
                cfg.to_str().unwrap(),
                "--set",
                &format!("{key}=1e300"),
            ],
        );
        refused(&o, &[key, "at most 100 l0"]);
    }
}

/// With standard error closed (its reader gone), SIGTERM was ignored: the handler's message
/// panicked its thread, and the run went on (orphans ran for 16 minutes). The signal must
/// still end the run with the interrupted status and no temporary file.
#[test]
fn a_signal_is_honoured_with_standard_error_closed() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = common::spawn_long_simulate(dir.path());
    drop(child.stderr.take());
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).unwrap();
    let t1 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t1.elapsed().as_secs() > 20 {
            child.kill().unwrap();
            panic!("still running 20 s after SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130));
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// `table3 --set excitation.frequency=3` was accepted and dropped: the grid sets that key in
/// every run.
#[test]
fn table3_refuses_to_set_what_its_grid_varies() {
    let dir = tempfile::tempdir().unwrap();
    for key in workloop::paper::VARIED {
        let set = format!("{key}=1");
        let o = run(dir.path(), &["table3", "--set", &set, "-o", "t3"]);
        refused(&o, &["--set", key, "table3 sets"]);
    }
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// `reference --times 0.5,0.5` wrote a series with one time twice, which `compare` then
/// refused; -0 and 0 are the same time too.
#[test]
fn an_output_time_is_given_once() {
    let dir = tempfile::tempdir().unwrap();
    for times in ["0.5,0.5", "-0.0,0", "1,0.5,1"] {
        let o = run(
            dir.path(),
            &[
                "reference",
                example().to_str().unwrap(),
                "-o",
                "r.h5",
                &format!("--times={times}"),
            ],
        );
        refused(&o, &["--times", "given twice"]);
    }
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// A targets file's `bounds = [0, 1, 1.5]` was read as [0, 1]: the document deserializer
/// dropped the rest of a fixed-length array (sweep specs and targets files share it).
#[test]
fn a_fixed_length_array_in_a_spec_file_has_that_length() {
    let dir = tempfile::tempdir().unwrap();
    let targets = format!(
        "base = {:?}\n[[parameter]]\nkey = \"oscillator.c3\"\nbounds = [0.0, 1.0, 1.5]\n[[target]]\nset = [\"excitation.frequency=1\"]\np_star = 60.0\n",
        example().to_str().unwrap()
    );
    std::fs::write(dir.path().join("t.toml"), targets).unwrap();
    let o = run(
        dir.path(),
        &["calibrate", "t.toml", "-o", "cal", "--max-evals", "8"],
    );
    refused(&o, &["t.toml", "bounds", "invalid length 3"]);
    assert_eq!(entries(dir.path()), ["t.toml"]);
}

/// A CSV header naming two columns alike was read by taking the first (compare, analyze,
/// fit, a prescribed length's table); `fit --x 2 --y 2` fitted a column against itself, and
/// `--max-evals 0` ran a generation anyway.
#[test]
fn csv_columns_are_distinct_and_a_fit_has_a_budget() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("dup.csv"),
        "x,y,Y\n0.5,0.1,0.1\n1,1,1\n1.5,0.2,0.2\n",
    )
    .unwrap();
    let o = run(d, &["fit", "--curve", "active-force-length", "dup.csv"]);
    refused(&o, &["dup.csv", "column 3 `Y` like column 2 `y`"]);
    let data = repo("data/active_force_length_tomalka_2017.csv");
    let data = data.to_str().unwrap();
    let o = run(
        d,
        &[
            "fit",
            "--curve",
            "active-force-length",
            data,
            "--x",
            "2",
            "--y",
            "2",
        ],
    );
    refused(&o, &["both column 2"]);
    for n in ["0", "1", "8"] {
        let o = run(
            d,
            &[
                "fit",
                "--curve",
                "active-force-length",
                data,
                "--max-evals",
                n,
            ],
        );
        refused(
            &o,
            &["--max-evals", "a generation of this fit is 9 evaluations"],
        );
    }
    let lab = std::fs::read_to_string(repo("examples/lab/sine-loop.csv")).unwrap();
    let mut lines: Vec<String> = lab.lines().map(String::from).collect();
    let h = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    let first = lines[h].split(',').next().unwrap().to_string();
    lines[h] = format!("{},{first}", lines[h]);
    for l in lines.iter_mut().skip(h + 1) {
        let v = l.split(',').next().unwrap().to_string();
        *l = format!("{l},{v}");
    }
    std::fs::write(d.join("lab.csv"), lines.join("\n") + "\n").unwrap();
    let o = run(d, &["analyze", "lab.csv"]);
    refused(&o, &["lab.csv", "give each column its own name"]);
    assert_eq!(entries(d), ["dup.csv", "lab.csv"]);
}

/// `analyze --l0 1e-320m` gave an infinite strain in the table and the file (null in JSON).
#[test]
fn analyze_takes_a_muscle_length_for_l0() {
    let dir = tempfile::tempdir().unwrap();
    let lab = repo("examples/lab/sine-loop.csv");
    for l0 in ["1e-320m", "1e-9", "1000m"] {
        let o = run(
            dir.path(),
            &["analyze", lab.to_str().unwrap(), "--l0", l0, "-o", "a.h5"],
        );
        refused(&o, &["--l0", "must be in [1e-6, 100] m"]);
    }
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// `merge --force -o s0.h5 s0.h5 s1.h5` replaced a shard by the merge of itself.
#[test]
fn merge_does_not_write_over_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = spec(d, "key = \"excitation.duty\"\nvalues = [0.5, 0.6]");
    for i in ["0", "1"] {
        let o = run(
            d,
            &[
                "sweep",
                &s,
                "-o",
                &format!("s{i}.h5"),
                "--shard-count",
                "2",
                "--shard-index",
                i,
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    let before = std::fs::read(d.join("s0.h5")).unwrap();
    let o = run(d, &["merge", "--force", "-o", "s0.h5", "s0.h5", "s1.h5"]);
    refused(&o, &["is the input", "s0.h5"]);
    assert_eq!(std::fs::read(d.join("s0.h5")).unwrap(), before);
}

/// `--set muscle.sigma0=1e-300` was refused naming the file and a derived oscillator mass
/// "from oscillator.c1, ... and the muscle": the --set and sigma0 went unnamed.
#[test]
fn a_derived_value_out_of_range_names_the_set_and_its_keys() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        dir.path(),
        &[
            "simulate",
            example().to_str().unwrap(),
            "--set",
            "muscle.sigma0=1e-300",
        ],
    );
    refused(
        &o,
        &["--set muscle.sigma0=1e-300", "derived", "muscle.sigma0"],
    );
}

/// A formulation without the oscillator (`prescribed_length`) was refused for what its
/// unused `[oscillator]` values would give (the derived oscillator mass at sigma0 = 1e-305,
/// an infinite stiffness at c1 = 1e300): the muscle's own derived values are what is
/// checked there, and the oscillator's values change nothing. And an atol that underflows
/// on the work scale named the file's atol where a --set of sigma0 was the cause.
#[test]
fn a_formulation_without_the_oscillator_is_checked_on_its_muscle_alone() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = repo("examples/formulations/prescribed_length.toml");
    let cfg = cfg.to_str().unwrap();
    let quick = ["solver.rtol=1e-6", "solver.steady_tol=1e-4"];
    let sim = |extra: &[&str]| {
        let mut args = vec!["simulate", cfg, "--json"];
        for s in quick.iter().chain(extra) {
            args.extend(["--set", s]);
        }
        run(dir.path(), &args)
    };
    let e = refused(
        &sim(&["muscle.sigma0=1e-305"]),
        &[
            "--set muscle.sigma0=1e-305",
            "isometric force F0",
            "muscle.sigma0",
        ],
    );
    assert!(!e.contains("oscillator"), "{e}");
    // A tolerance that underflows on a scale the --set gave names that --set, not the file.
    refused(
        &sim(&["muscle.sigma0=1e-300"]),
        &[
            "--set muscle.sigma0=1e-300",
            "solver.atol",
            "work scale F0 l0",
        ],
    );
    let p_star = |o: std::process::Output| {
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["p_star"].as_f64().unwrap()
    };
    let plain = sim(&[]);
    assert_eq!(text(&plain.stderr), "", "nothing unused, nothing said");
    let plain = p_star(plain);
    // The oscillator's values change nothing, and each one given is named in a warning.
    let odd = sim(&["oscillator.c1=1e300", "oscillator.c3=3"]);
    let warnings = text(&odd.stderr);
    let lines: Vec<&str> = warnings.lines().collect();
    assert_eq!(lines.len(), 2, "{warnings}");
    for (line, set) in lines.iter().zip(["oscillator.c1=1e300", "oscillator.c3=3"]) {
        assert!(
            line.starts_with(&format!("workloop: warning: --set {set}: "))
                && line.contains("formulation prescribed_length has no oscillator"),
            "{line}"
        );
    }
    let odd = p_star(odd);
    assert_eq!(plain.to_bits(), odd.to_bits(), "{plain} against {odd}");
    // So is an [oscillator] section in the file (a root config turned into a prescribed one).
    let root = repo("examples/root.toml");
    let o = run(
        dir.path(),
        &[
            "simulate",
            root.to_str().unwrap(),
            "--json",
            "--set",
            "model.formulation=\"prescribed_length\"",
        ],
    );
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with("workloop: warning: ")
            && e.contains(
                "root.toml: [oscillator]: formulation prescribed_length has no oscillator"
            ),
        "{e}"
    );
}

/// A sweep value quoted in a message was written by toml's Display, every digit: an axis
/// value of 1e300 made a line of 700 characters. And `continue --to`'s value, refused where
/// the config checks it, was named as a `--set` the user never gave.
#[test]
fn values_in_messages_are_written_as_a_user_would_and_named_by_their_flag() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(
        dir.path(),
        "key = \"excitation.frequency\"\nvalues = [1.0, 1e300]",
    );
    let o = run(dir.path(), &["sweep", &spec, "-o", "s.h5"]);
    let e = refused(&o, &["run 1 (excitation.frequency=1e300)", "shorter phase"]);
    assert!(e.len() < 400, "{} characters: {e}", e.len());
    assert!(!dir.path().join("s.h5").exists());
    let o = run(
        dir.path(),
        &[
            "continue",
            example().to_str().unwrap(),
            "--param",
            "excitation.frequency",
            "--to",
            "1e300",
        ],
    );
    let e = refused(&o, &["workloop: --to: excitation.frequency = 1e300"]);
    assert!(!e.contains("--set"), "{e}");
    // The same class elsewhere: a flag's seconds, a logspace's ends, a fit's data point, a
    // repeated output time.
    let o = run(
        dir.path(),
        &["sweep", &spec, "-o", "s.h5", "--progress-interval", "1e300"],
    );
    refused(&o, &["--progress-interval: 1e300: must be"]);
    let spec = self::spec(
        dir.path(),
        "key = \"muscle.rho\"\nlogspace = { start = -1e300, stop = 2, num = 3 }",
    );
    let o = run(dir.path(), &["sweep", &spec, "-o", "s.h5"]);
    refused(&o, &["logspace start = -1e300, stop = 2"]);
    std::fs::write(dir.path().join("fit.csv"), "x,y\n1e300,1\n0.5,0.5\n1,1\n").unwrap();
    let o = run(
        dir.path(),
        &[
            "fit",
            "--curve",
            "active-force-length",
            "fit.csv",
            "-o",
            "fit",
        ],
    );
    refused(
        &o,
        &["fit.csv: line 2: (1e300, 1): every value must be finite"],
    );
    let o = run(
        dir.path(),
        &[
            "reference",
            example().to_str().unwrap(),
            "-o",
            "r.h5",
            "--times=1e300,1e300",
        ],
    );
    refused(&o, &["--times: time 1e300 is given twice"]);
}

/// A passive muscle on a prescribed length (`u_max = 0`) does no net work, computed as
/// integration noise (about 20 atol F0 l0, changing by 1 % per cycle): its relative P*
/// change never fell below steady_tol, and the run was not steady in 500 cycles (exit 3).
/// A work below 100 atol F0 l0 in two cycles in a row now passes the P* part of the test.
#[test]
fn a_passive_muscle_on_a_prescribed_length_becomes_steady() {
    let dir = tempfile::tempdir().unwrap();
    for example in ["prescribed_length", "prescribed_length-pulses"] {
        let cfg = repo(&format!("examples/formulations/{example}.toml"));
        let o = run(
            dir.path(),
            &[
                "simulate",
                cfg.to_str().unwrap(),
                "--set",
                "excitation.u_max=0",
                "--json",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{example}: {}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["steady"], true, "{example}");
        assert!(
            v["cycles"].as_u64().unwrap() <= 3,
            "{example}: {}",
            v["cycles"]
        );
        // Zero to the quadrature: the unit f F0 l0 / m_m is 212 W/kg, 100 atol of it 2e-6.
        let p = v["p_star"].as_f64().unwrap();
        assert!(p.abs() < 2e-6, "{example}: P* = {p}");
    }
}

/// A rule between two keys named the file's value of whichever key its message is about,
/// where the user had changed the other one by --set (found by the property fuzz of
/// 2026-12-21): the --set is named now, whichever side of the rule it is on.
#[test]
fn a_rule_between_two_keys_names_the_set_that_broke_it() {
    let dir = tempfile::tempdir().unwrap();
    let formulation = |name: &str| {
        repo(&format!("examples/formulations/{name}.toml"))
            .to_str()
            .unwrap()
            .to_string()
    };
    let ex = example().to_str().unwrap().to_string();
    for (cfg, set, needle) in [
        (
            formulation("prescribed_length"),
            "model.prescribed_length.mean_length=0.3",
            "amplitude: 0.41: must be below mean_length = 0.3",
        ),
        (
            formulation("prescribed_mtu"),
            "model.prescribed_mtu.mean_length=0.3",
            "amplitude: 0.41: must be below mean_length = 0.3",
        ),
        (
            formulation("prescribed_length-pulses"),
            "excitation.pulse_frequency=200",
            "excitation.pulse_width = 0.01: must be <= 1/excitation.pulse_frequency",
        ),
        (
            ex.clone(),
            "solver.rtol=1e-5",
            "solver.steady_tol = 1e-8: must be >= 100 * solver.rtol",
        ),
        (
            formulation("muscle_mass"),
            "model.muscle_mass.segments=-1",
            "segments: -1: must be an integer from 1 to 1000",
        ),
    ] {
        let o = run(dir.path(), &["simulate", &cfg, "--set", set]);
        refused(&o, &[&format!("workloop: --set {set}: "), needle]);
    }
    // A count is no parameter to follow continuously, nor to fit.
    let o = run(
        dir.path(),
        &[
            "continue",
            &formulation("muscle_mass"),
            "--param",
            "model.muscle_mass.segments",
            "--to",
            "9",
        ],
    );
    refused(
        &o,
        &["--param: model.muscle_mass.segments is an integer (a count)"],
    );
    std::fs::write(
        dir.path().join("targets.toml"),
        format!(
            "base = {:?}\n[[parameter]]\nkey = \"model.muscle_mass.segments\"\nbounds = [1, 16]\n[[target]]\np_star = 60.0\n",
            formulation("muscle_mass")
        ),
    )
    .unwrap();
    let o = run(dir.path(), &["calibrate", "targets.toml"]);
    refused(&o, &["model.muscle_mass.segments", "an integer (a count)"]);
}
