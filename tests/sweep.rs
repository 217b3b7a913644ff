//! `workloop sweep`, `merge` and `missing` through the real binary: spec errors (exit 2, one
//! line, nothing left behind), a failing run inside a sweep, interruption (kill -9 and
//! Ctrl-C) and resume equal to an uninterrupted sweep, merge refusing duplicates, gaps and
//! foreign shards, xarray reading the table.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{entries, example, run, text, BIN};

fn paper_spec() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/sweeps/paper.toml")
}

/// Writes a spec into `dir` whose base is the example root config.
fn spec(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    let base = example();
    std::fs::write(
        &p,
        format!("base = {:?}\n{body}", base.display().to_string()),
    )
    .unwrap();
    p
}

/// A refused sweep: exit 2, one stderr line containing the needles, only the spec left.
fn assert_refused(out: &Output, dir: &Path, needles: &[&str]) {
    let err = text(&out.stderr);
    eprintln!("stderr: {}", err.trim_end());
    assert_eq!(out.status.code(), Some(2), "exit status; stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("workloop: "), "{err}");
    for n in needles {
        assert!(
            err.to_lowercase().contains(&n.to_lowercase()),
            "`{n}` not in: {err}"
        );
    }
    assert_eq!(entries(dir), vec!["s.toml".to_string()], "left behind");
}

fn bad_spec(body: &str, needles: &[&str]) {
    let d = tempfile::tempdir().unwrap();
    let s = spec(d.path(), "s.toml", body);
    let out = run(d.path(), &["sweep", s.to_str().unwrap(), "-o", "out.h5"]);
    assert_refused(&out, d.path(), needles);
}

#[test]
fn spec_errors_are_one_line_exit_2_and_leave_nothing() {
    // Unknown key in the spec itself, and an unknown config key on an axis.
    bad_spec(
        "[[axis]]\nkey = \"excitation.u_max\"\nvalues = [1.0]\nstep = 2\n",
        &["s.toml", "unknown field `step`"],
    );
    bad_spec(
        "[[axis]]\nkey = \"excitation.frequncy\"\nvalues = [1.0]\n",
        &["s.toml", "excitation.frequncy", "frequncy"],
    );
    // Empty axes.
    bad_spec(
        "[[axis]]\nkey = \"excitation.u_max\"\nvalues = []\n",
        &["excitation.u_max", "empty"],
    );
    bad_spec(
        "[[axis]]\nkey = \"excitation.u_max\"\nlinspace = { start = 0.1, stop = 1, num = 0 }\n",
        &["excitation.u_max", "num = 0", ">= 1"],
    );
    bad_spec("", &["varies nothing"]);
    // Bad ranges.
    bad_spec(
        "[[axis]]\nkey = \"scaling.lambda\"\nlogspace = { start = 0, stop = 10, num = 3 }\n",
        &["scaling.lambda", "logspace", "> 0"],
    );
    bad_spec(
        "[[axis]]\nkey = \"scaling.lambda\"\nlinspace = { start = 1, stop = 10, num = 1 }\n",
        &["scaling.lambda", "start == stop"],
    );
    // A value the config refuses names the run and the key.
    bad_spec(
        "[[axis]]\nkey = \"excitation.duty\"\nlinspace = { start = 0.5, stop = 1.0, num = 3 }\n",
        &["run 2", "excitation.duty", "(0, 1)"],
    );
    // Zipped keys of unequal length; both key and zip; mixed types.
    bad_spec(
        "[[axis]]\nzip = [ { key = \"excitation.frequency\", values = [1, 2] }, { key = \"excitation.u_max\", values = [1] } ]\n",
        &["equal lengths"],
    );
    bad_spec(
        "[[axis]]\nkey = \"excitation.u_max\"\nvalues = [1.0, \"x\"]\n",
        &["mix types"],
    );
    bad_spec(
        "[[axis]]\nkey = \"excitation.u_max\"\nvalues = [1.0]\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.5]\n",
        &["varied twice"],
    );
}

#[test]
fn bad_flags_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let s = spec(
        d.path(),
        "s.toml",
        "[[axis]]\nkey = \"excitation.u_max\"\nvalues = [1.0]\n",
    );
    let s = s.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["--shard-index", "4", "--shard-count", "4"],
            "shard-index",
        ),
        (vec!["--shard-index", "1"], "--shard-count"),
        (vec!["--threads", "0"], "--threads"),
    ] {
        let mut a = vec!["sweep", s, "-o", "out.h5"];
        a.extend(args);
        let out = Command::new(BIN)
            .current_dir(d.path())
            .args(&a)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .output()
            .unwrap();
        assert_refused(&out, d.path(), &[needle]);
    }
}

/// Reads /runs/<name> as text lines through h5dump-free python (h5py).
fn py(script: &str) -> String {
    let out = Command::new("/usr/bin/python3")
        .args(["-c", script])
        .output()
        .expect("python3");
    assert!(out.status.success(), "python failed: {}", text(&out.stderr));
    text(&out.stdout)
}

#[test]
fn a_failing_run_is_recorded_and_the_sweep_goes_on() {
    let d = tempfile::tempdir().unwrap();
    // max_steps = 3 makes CVODE fail (too much work); max_cycles = 2 with a tight tolerance
    // cannot be steady by plain cycling (the accelerated default is, in 2 cycles).
    let s = spec(
        d.path(),
        "s.toml",
        "set = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\", \"solver.periodic=\\\"cycling\\\"\"]\n\
         [[axis]]\nkey = \"solver.max_steps\"\nvalues = [100000, 3]\n\
         [[axis]]\nkey = \"solver.max_cycles\"\nvalues = [500, 2]\n",
    );
    let out = run(d.path(), &["sweep", s.to_str().unwrap(), "-o", "out.h5"]);
    let err = text(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("4 runs, 1 ok, 3 failed (1 not steady, 2 solver errors)"),
        "{err}"
    );
    let f = d.path().join("out.h5");
    let got = py(&format!(
        "import xarray as xr\nds = xr.open_dataset({:?}, group='runs')\n\
         print(list(ds.sizes.items()))\n\
         for i in range(4): print(ds.status.values[i], ds['solver.max_steps'].values[i], ds['solver.max_cycles'].values[i], ds.p_star.values[i] > 0, ds.error.values[i][:40])\n\
         print(ds.p_star.attrs['units'], ds.p_star.attrs['long_name'])",
        f.display().to_string()
    ));
    eprintln!("{got}");
    let lines: Vec<&str> = got.lines().collect();
    assert_eq!(lines[0], "[('run', 4)]");
    assert!(lines[1].starts_with("ok 100000 500 True"), "{got}");
    assert!(
        lines[2].starts_with("not_steady 100000 2 True not steady within 2 cycles"),
        "{got}"
    );
    assert!(lines[3].starts_with("failed 3 500 False solver:"), "{got}");
    assert!(lines[4].starts_with("failed 3 2 False solver:"), "{got}");
    assert!(lines[5].starts_with("W kg-1 P*"), "{got}");
    // --allow-failures: exit 0, same file.
    let out = run(
        d.path(),
        &[
            "sweep",
            s.to_str().unwrap(),
            "-o",
            "b.h5",
            "--allow-failures",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(0));
    assert!(text(&out.stderr).is_empty(), "--quiet prints nothing");
    h5diff(&f, &d.path().join("b.h5"));
}

/// h5diff of `a` and `b` but for the root `history` attribute (the time and command line of
/// the writing process, which differ by design): both have one, and copies without it are
/// compared.
fn h5diff(a: &Path, b: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let (ca, cb) = (dir.path().join("a.h5"), dir.path().join("b.h5"));
    std::fs::copy(a, &ca).unwrap();
    std::fs::copy(b, &cb).unwrap();
    py(&format!(
        "import h5py\nfor p in ({:?}, {:?}):\n    with h5py.File(p, 'r+') as f:\n        assert f.attrs['history'].startswith('20')\n        del f.attrs['history']\n",
        ca.display().to_string(),
        cb.display().to_string()
    ));
    let out = Command::new("h5diff")
        .arg(&ca)
        .arg(&cb)
        .output()
        .expect("h5diff");
    assert!(
        out.status.success(),
        "h5diff {} {}: {}{}",
        a.display(),
        b.display(),
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// A sweep of 120 runs, long enough to be interrupted.
fn long_spec(dir: &Path) -> PathBuf {
    spec(
        dir,
        "long.toml",
        "set = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\"]\n\
         [[axis]]\nkey = \"excitation.frequency\"\nlinspace = { start = 0.5, stop = 2.0, num = 40 }\n\
         [[axis]]\nkey = \"excitation.u_max\"\nlogspace = { start = 0.1, stop = 1.0, num = 3 }\n",
    )
}

fn journal_rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Starts a sweep, waits until `rows` runs are in the journal, sends `signal`, waits for exit.
fn interrupt(dir: &Path, spec: &Path, out: &str, rows: usize, signal: &str) -> Option<i32> {
    let mut child = Command::new(BIN)
        .current_dir(dir)
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            out,
            "--threads",
            "1",
            "-q",
        ])
        .args(["--checkpoint-interval", "0"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = dir.join(format!("{out}.journal"));
    let t0 = Instant::now();
    while journal_rows(&journal) < rows {
        assert!(t0.elapsed() < Duration::from_secs(60), "sweep too slow");
        assert!(
            child.try_wait().unwrap().is_none(),
            "sweep ended before the interruption"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let k = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    child.wait().unwrap().code()
}

#[test]
fn interrupted_sweeps_resume_to_the_uninterrupted_file() {
    let d = tempfile::tempdir().unwrap();
    let s = long_spec(d.path());
    let full = run(
        d.path(),
        &[
            "sweep",
            s.to_str().unwrap(),
            "-o",
            "full.h5",
            "-q",
            "--threads",
            "2",
        ],
    );
    assert_eq!(full.status.code(), Some(0), "{}", text(&full.stderr));

    for (signal, name, code) in [
        ("-KILL", "k.h5", None),
        ("-INT", "i.h5", Some(130)),
        ("-TERM", "t.h5", Some(130)),
    ] {
        assert_eq!(interrupt(d.path(), &s, name, 10, signal), code, "{signal}");
        let part = d.path().join(name);
        // The output is readable after the interruption: a partial file with pending rows.
        let got = py(&format!(
            "import h5py\nf = h5py.File({:?}, 'r')\nst = [s.decode() for s in f['runs/status'][:]]\n\
             print(f.attrs['complete'], len(st), st.count('pending') > 0, st.count('ok') >= 1)",
            part.display().to_string()
        ));
        assert_eq!(got.trim(), "0 120 True True", "{signal}: {got}");
        assert!(d.path().join(format!("{name}.journal")).exists());
        // Without --resume the journal is not silently discarded.
        let again = run(d.path(), &["sweep", s.to_str().unwrap(), "-o", name]);
        assert_eq!(again.status.code(), Some(2));
        assert!(
            text(&again.stderr).contains("--resume"),
            "{}",
            text(&again.stderr)
        );
        let resumed = run(
            d.path(),
            &[
                "sweep",
                s.to_str().unwrap(),
                "-o",
                name,
                "--resume",
                "--threads",
                "2",
            ],
        );
        let err = text(&resumed.stderr);
        assert_eq!(resumed.status.code(), Some(0), "{err}");
        assert!(err.contains("sweep: 120 runs, 120 ok, 0 failed"), "{err}");
        assert!(!d.path().join(format!("{name}.journal")).exists());
        h5diff(&d.path().join("full.h5"), &part);
        // Resuming a finished sweep changes nothing.
        let noop = run(
            d.path(),
            &["sweep", s.to_str().unwrap(), "-o", name, "--resume", "-q"],
        );
        assert_eq!(noop.status.code(), Some(0), "{}", text(&noop.stderr));
        h5diff(&d.path().join("full.h5"), &part);
    }
    // Nothing else is left behind (no temporary files).
    assert_eq!(
        entries(d.path()),
        vec!["full.h5", "i.h5", "k.h5", "long.toml", "t.h5"]
    );
}

#[test]
fn a_torn_journal_line_is_dropped_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let s = spec(
        d.path(),
        "s.toml",
        "set = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\"]\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.2, 0.4, 0.6, 0.8]\n",
    );
    let s = s.to_str().unwrap();
    assert_eq!(
        run(d.path(), &["sweep", s, "-o", "full.h5", "-q"])
            .status
            .code(),
        Some(0)
    );
    // A journal with only its header and a torn row, as a crash in mid-write leaves it.
    let header = r#"{"workloop_sweep_journal":1,"spec_hash":"HASH","runs":4,"shard_index":0,"shard_count":1,"save_series":false}"#;
    let hash = py(&format!(
        "import h5py\nprint(h5py.File({:?}, 'r').attrs['spec_hash'])",
        d.path().join("full.h5").display().to_string()
    ));
    std::fs::write(
        d.path().join("j.h5.journal"),
        format!(
            "{}\n{{\"run\":1,\"status\":\"o",
            header.replace("HASH", hash.trim())
        ),
    )
    .unwrap();
    let out = run(d.path(), &["sweep", s, "-o", "j.h5", "--resume", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    h5diff(&d.path().join("full.h5"), &d.path().join("j.h5"));
    // A damaged last line ending in a newline (a crash, or a disk returning garbage for the
    // last block) is dropped too, without losing the lines before it; a damaged line with
    // more after it is refused, naming its line.
    let good = format!(
        "{}\n{{\"run\":1,\"status\":\"o\n",
        header.replace("HASH", hash.trim())
    );
    std::fs::write(d.path().join("k.h5.journal"), &good).unwrap();
    let out = run(d.path(), &["sweep", s, "-o", "k.h5", "--resume", "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    h5diff(&d.path().join("full.h5"), &d.path().join("k.h5"));
    std::fs::write(
        d.path().join("m.h5.journal"),
        format!("{good}{{\"run\":2}}\n"),
    )
    .unwrap();
    let out = run(d.path(), &["sweep", s, "-o", "m.h5", "--resume", "-q"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("journal line 2 is damaged"));
}

/// A two-run sweep spec in `dir`, run whole to `full.h5` (with its series when
/// `save_series`), and the header line its journal has: for journals written by hand.
fn two_run_sweep(dir: &Path, save_series: bool) -> (String, String) {
    let s = spec(
        dir,
        "s.toml",
        "set = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\"]\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.2, 0.4]\n",
    );
    let s = s.to_str().unwrap().to_string();
    let mut args = vec!["sweep", &s, "-o", "full.h5", "-q"];
    if save_series {
        args.push("--save-series");
    }
    let full = run(dir, &args);
    assert_eq!(full.status.code(), Some(0), "{}", text(&full.stderr));
    let hash = py(&format!(
        "import h5py\nprint(h5py.File({:?}, 'r').attrs['spec_hash'])",
        dir.join("full.h5").display().to_string()
    ));
    let header = format!(
        r#"{{"workloop_sweep_journal":1,"spec_hash":"{}","runs":2,"shard_index":0,"shard_count":1,"save_series":{save_series}}}"#,
        hash.trim()
    );
    (s, header)
}

#[test]
fn a_journal_row_of_the_wrong_size_is_a_damaged_line_not_a_panic() {
    // The journal fuzz target's class: a row that is valid JSON but not of a row's sizes
    // (7 floats where the writer indexes 8, a series in a sweep without them) made
    // `--resume` panic indexing it when it wrote the file. Such a row is a damaged line
    // now: dropped as the last line (the run is done again), refused with anything after it.
    let d = tempfile::tempdir().unwrap();
    let (s, header) = two_run_sweep(d.path(), false);
    let s = s.as_str();
    let ints = vec!["0"; workloop::sweep::row::INT_COLUMNS.len()].join(",");
    let short =
        format!(r#"{{"run":1,"status":"ok","error":"","floats":[0,0,0,0,0,0,0],"ints":[{ints}]}}"#);
    let with_series = format!(
        r#"{{"run":1,"status":"ok","error":"","floats":[0,0,0,0,0,0,0,0],"ints":[{ints}],"series":{{"t":[0],"u":[0],"cycle":[0],"columns":[[0]]}}}}"#
    );
    for (name, row) in [("a", &short), ("b", &with_series)] {
        // The last line: dropped, and the sweep finishes as a fresh one.
        let out_name = format!("{name}.h5");
        std::fs::write(
            d.path().join(format!("{out_name}.journal")),
            format!("{header}\n{row}\n"),
        )
        .unwrap();
        let out = run(d.path(), &["sweep", s, "-o", &out_name, "--resume", "-q"]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        h5diff(&d.path().join("full.h5"), &d.path().join(&out_name));
        // With a line after it: one line naming the journal and the damaged line, exit 2.
        let out_name = format!("{name}-more.h5");
        std::fs::write(
            d.path().join(format!("{out_name}.journal")),
            format!("{header}\n{row}\n{row}\n"),
        )
        .unwrap();
        let out = run(d.path(), &["sweep", s, "-o", &out_name, "--resume", "-q"]);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        let e = text(&out.stderr);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains("journal line 2 is damaged") && e.contains(&format!("{out_name}.journal")),
            "{e}"
        );
    }
}

#[test]
fn a_journal_whose_rows_all_have_the_wrong_series_columns_is_bad_input() {
    // Issue 13's misfiled error: every row with the same wrong number of series columns
    // passed the reader (the rows agreed with each other) and was caught only when the file
    // was written, exit 1 (output). The reader now checks the rows against the sweep's own
    // observables: a damaged line, exit 2, naming the journal and the line.
    let d = tempfile::tempdir().unwrap();
    let (s, header) = two_run_sweep(d.path(), true);
    let s = s.as_str();
    let ints = vec!["0"; workloop::sweep::row::INT_COLUMNS.len()].join(",");
    let row = |run: u32| {
        format!(
            r#"{{"run":{run},"status":"ok","error":"","floats":[0,0,0,0,0,0,0,0],"ints":[{ints}],"series":{{"t":[0],"u":[0],"cycle":[0],"columns":[[0]]}}}}"#
        )
    };
    std::fs::write(
        d.path().join("w.h5.journal"),
        format!("{header}\n{}\n{}\n", row(0), row(1)),
    )
    .unwrap();
    let out = run(
        d.path(),
        &["sweep", s, "-o", "w.h5", "--save-series", "--resume", "-q"],
    );
    let e = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("w.h5.journal")
            && e.contains("journal line 2 is damaged")
            && e.contains("1 series columns"),
        "{e}"
    );
    // As the last line only, it is a torn end: dropped, the run done again, the file equal
    // to the uninterrupted sweep's.
    std::fs::write(
        d.path().join("v.h5.journal"),
        format!("{header}\n{}\n", row(1)),
    )
    .unwrap();
    let out = run(
        d.path(),
        &["sweep", s, "-o", "v.h5", "--save-series", "--resume", "-q"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    h5diff(&d.path().join("full.h5"), &d.path().join("v.h5"));
}

#[test]
fn a_journal_that_is_a_device_is_refused_not_written() {
    // The journal is opened (and, with no content, created and written) before any work. A
    // journal path that is a link to a device was opened and written: the header and every
    // row went to the device (harmless for /dev/null, not for a disk), and the link was
    // removed at the end. Only a regular file is a journal, as only a regular file is
    // replaced by an output.
    let d = tempfile::tempdir().unwrap();
    let s = spec(
        d.path(),
        "s.toml",
        "set = [\"solver.rtol=1e-6\", \"solver.steady_tol=1e-4\"]\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.5]\n",
    );
    let journal = d.path().join("o.h5.journal");
    std::os::unix::fs::symlink("/dev/null", &journal).unwrap();
    for resume in [false, true] {
        let mut args = vec!["sweep", s.to_str().unwrap(), "-o", "o.h5", "-q"];
        if resume {
            args.push("--resume");
        }
        let out = run(d.path(), &args);
        let e = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains("o.h5.journal") && e.contains("not a regular file"),
            "{e}"
        );
        assert!(
            std::fs::symlink_metadata(&journal).is_ok(),
            "the link stays"
        );
        assert!(!d.path().join("o.h5").exists());
    }
}

#[test]
fn a_shard_lock_file_that_is_a_device_is_refused_not_opened() {
    // The shard directory's lock file is opened in place (by writers, and by merge and
    // missing); like the journal, only a regular file is used: a device is never opened.
    let d = tempfile::tempdir().unwrap();
    let s = spec(
        d.path(),
        "s.toml",
        "set = [\"solver.rtol=1e-6\", \"solver.steady_tol=1e-4\"]\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.5, 1.0]\n",
    );
    std::fs::create_dir(d.path().join("sh")).unwrap();
    let lock = d.path().join("sh/.workloop-shards.lock");
    std::os::unix::fs::symlink("/dev/null", &lock).unwrap();
    let spec_arg = s.to_str().unwrap();
    let cases: [&[&str]; 3] = [
        &[
            "sweep",
            spec_arg,
            "-o",
            "sh/a.h5",
            "--shard-count",
            "2",
            "--shard-index",
            "0",
            "-q",
        ],
        &["merge", "-o", "m.h5", "sh/a.h5", "-q"],
        &["missing", spec_arg, "sh", "--shard-count", "2"],
    ];
    for args in cases {
        let out = run(d.path(), args);
        let e = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains(".workloop-shards.lock") && e.contains("not a regular file"),
            "{args:?}: {e}"
        );
        assert!(std::fs::symlink_metadata(&lock).is_ok(), "the link stays");
    }
    assert!(!d.path().join("sh/a.h5").exists() && !d.path().join("m.h5").exists());
}

fn shards(dir: &Path, spec: &Path, k: u64) -> Vec<PathBuf> {
    (0..k)
        .map(|i| {
            let name = format!("shard-{i}.h5");
            let out = run(
                dir,
                &[
                    "sweep",
                    spec.to_str().unwrap(),
                    "-o",
                    &name,
                    "--shard-index",
                    &i.to_string(),
                    "--shard-count",
                    &k.to_string(),
                    "-q",
                ],
            );
            assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
            dir.join(name)
        })
        .collect()
}

fn merge(dir: &Path, out: &str, inputs: &[&Path]) -> Output {
    let mut a: Vec<String> = vec!["merge".into(), "-o".into(), out.into()];
    a.extend(inputs.iter().map(|p| p.display().to_string()));
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    run(dir, &a)
}

fn assert_merge_refused(out: &Output, dir: &Path, merged: &str, needles: &[&str]) {
    let err = text(&out.stderr);
    eprintln!("stderr: {}", err.trim_end());
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in {err}");
    }
    assert!(!dir.join(merged).exists());
    assert!(
        !entries(dir).iter().any(|e| e.contains(".tmp-")),
        "temporary file left"
    );
}

#[test]
fn shards_merge_to_the_single_sweep_and_merge_refuses_bad_sets() {
    let d = tempfile::tempdir().unwrap();
    let spec = paper_spec();
    let single = run(
        d.path(),
        &["sweep", spec.to_str().unwrap(), "-o", "single.h5", "-q"],
    );
    assert_eq!(single.status.code(), Some(0), "{}", text(&single.stderr));
    let dir = d.path().join("shards");
    std::fs::create_dir(&dir).unwrap();
    let s = shards(&dir, &spec, 3);

    // missing: with shard 1 absent, prints "1"; with all present, nothing.
    std::fs::rename(&s[1], d.path().join("away.h5")).unwrap();
    let m = run(
        d.path(),
        &["missing", spec.to_str().unwrap(), dir.to_str().unwrap()],
    );
    assert_eq!(text(&m.stdout), "1\n", "{}", text(&m.stderr));
    let m = run(
        d.path(),
        &[
            "missing",
            spec.to_str().unwrap(),
            dir.to_str().unwrap(),
            "--shard-count",
            "6",
        ],
    );
    // Files of another shard count do not count: every shard of 6 is still to do.
    assert_eq!(text(&m.stdout), "0-5\n");
    // Gap.
    let out = merge(d.path(), "m.h5", &[&s[0], &s[2]]);
    assert_merge_refused(
        &out,
        d.path(),
        "m.h5",
        &["runs 5-9", "in none of the shards"],
    );
    std::fs::rename(d.path().join("away.h5"), &s[1]).unwrap();
    let m = run(
        d.path(),
        &["missing", spec.to_str().unwrap(), dir.to_str().unwrap()],
    );
    assert_eq!(text(&m.stdout), "");
    assert!(text(&m.stderr).contains("all 3 shards are done"));
    // Duplicate.
    let out = merge(d.path(), "m.h5", &[&s[0], &s[1], &s[2], &s[1]]);
    assert_merge_refused(
        &out,
        d.path(),
        "m.h5",
        &["run 5 appears in both", "shard-1.h5"],
    );
    // Foreign shard: the same grid over another base config.
    let other_base = d.path().join("other.toml");
    std::fs::write(
        &other_base,
        std::fs::read_to_string(example())
            .unwrap()
            .replace("beta = 0.6", "beta = 0.7"),
    )
    .unwrap();
    let other_spec = d.path().join("other-spec.toml");
    std::fs::write(
        &other_spec,
        std::fs::read_to_string(&spec).unwrap().replace(
            "\"../root.toml\"",
            &format!("{:?}", other_base.display().to_string()),
        ),
    )
    .unwrap();
    let odir = d.path().join("other");
    std::fs::create_dir(&odir).unwrap();
    let o = shards(&odir, &other_spec, 3);
    let out = merge(d.path(), "m.h5", &[&s[0], &o[1], &s[2]]);
    assert_merge_refused(
        &out,
        d.path(),
        "m.h5",
        &["comes from another sweep", "same spec and base config"],
    );
    // A file that is not a sweep file.
    let out = merge(d.path(), "m.h5", &[&s[0], &spec]);
    assert_merge_refused(&out, d.path(), "m.h5", &["paper.toml"]);
    // The good merge equals the single-process sweep, whatever the order of the inputs.
    let out = merge(d.path(), "m.h5", &[&s[2], &s[0], &s[1]]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    h5diff(&d.path().join("single.h5"), &d.path().join("m.h5"));
}

#[test]
fn paper_grid_reshapes_along_its_axes_and_series_are_optional() {
    let d = tempfile::tempdir().unwrap();
    let spec = paper_spec();
    let out = run(
        d.path(),
        &[
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            "g.h5",
            "--grid",
            "--save-series",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let f = d.path().join("g.h5").display().to_string();
    let got = py(&format!(
        "import xarray as xr\n\
         r = xr.open_dataset({f:?}, group='runs')\n\
         g = xr.open_dataset({f:?}, group='grid')\n\
         print(dict(g.sizes))\n\
         print(list(g.p_star.dims))\n\
         p = g.p_star.sel({{'excitation.u_max': 1.0}})\n\
         print(bool((abs(p.sel({{'scaling.lambda': 1.0}}) - p.sel({{'scaling.lambda': 10.0}})) < 1e-6 * abs(p.sel({{'scaling.lambda': 1.0}}))).all()))\n\
         print(list(g['excitation.frequency'].values), list(g['muscle.strain_rate_max'].dims))\n\
         print(float(g.p_star.values[2, 1, 0]) == float(r.p_star.values[2*4 + 1*2 + 0]))\n\
         s = xr.open_dataset({f:?}, group='series/run_05')\n\
         print(list(s.p_star.dims) if 'p_star' in s else list(s.power.dims), s.sizes['phase'])"
    ));
    eprintln!("{got}");
    let l: Vec<&str> = got.lines().collect();
    assert_eq!(
        l[0],
        "{'f_eps0': 4, 'excitation.u_max': 2, 'scaling.lambda': 2, 'phase': 200}"
    );
    assert_eq!(l[1], "['f_eps0', 'excitation.u_max', 'scaling.lambda']");
    assert_eq!(l[2], "True", "lambda invariance");
    assert_eq!(l[3], "[0.5, 1.0, 1.0, 2.0] ['f_eps0']");
    assert_eq!(l[4], "True");
    assert_eq!(l[5], "['phase'] 200");
    // A shard with --grid is refused (the grid is for whole sweeps).
    let out = run(
        d.path(),
        &[
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            "x.h5",
            "--grid",
            "--shard-index",
            "0",
            "--shard-count",
            "2",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("merge"));
}

#[test]
fn shards_with_series_merge_to_the_single_sweep_with_grid() {
    let d = tempfile::tempdir().unwrap();
    let spec = paper_spec();
    let sp = spec.to_str().unwrap();
    let single = run(
        d.path(),
        &[
            "sweep",
            sp,
            "-o",
            "single.h5",
            "--save-series",
            "--grid",
            "-q",
        ],
    );
    assert_eq!(single.status.code(), Some(0), "{}", text(&single.stderr));
    let mut inputs = Vec::new();
    for i in 0..2 {
        let name = format!("s{i}.h5");
        let out = run(
            d.path(),
            &[
                "sweep",
                sp,
                "-o",
                &name,
                "--save-series",
                "--shard-index",
                &i.to_string(),
                "--shard-count",
                "2",
                "-q",
            ],
        );
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        inputs.push(d.path().join(name));
    }
    let out = run(
        d.path(),
        &[
            "merge",
            "-o",
            "m.h5",
            "--grid",
            inputs[1].to_str().unwrap(),
            inputs[0].to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    h5diff(&d.path().join("single.h5"), &d.path().join("m.h5"));
    // Shards with and without series do not mix.
    let out = run(
        d.path(),
        &[
            "sweep",
            sp,
            "-o",
            "plain1.h5",
            "--shard-index",
            "1",
            "--shard-count",
            "2",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(0));
    let out = run(
        d.path(),
        &[
            "merge",
            "-o",
            "x.h5",
            inputs[0].to_str().unwrap(),
            d.path().join("plain1.h5").to_str().unwrap(),
        ],
    );
    assert_merge_refused(&out, d.path(), "x.h5", &["--save-series"]);
}

/// A warm sweep (chains along the last axis) killed inside a chain resumes to the
/// uninterrupted file: the chain is run again from its first run, its done runs (the same,
/// bit for bit) not written twice.
#[test]
fn an_interrupted_warm_sweep_resumes_to_the_uninterrupted_file() {
    let d = tempfile::tempdir().unwrap();
    let s = spec(
        d.path(),
        "warm.toml",
        "warm = true\nset = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\"]\n\
         [[axis]]\nkey = \"excitation.u_max\"\nvalues = [0.5, 1.0]\n\
         [[axis]]\nkey = \"excitation.frequency\"\nlinspace = { start = 0.8, stop = 1.2, num = 60 }\n",
    );
    let sp = s.to_str().unwrap();
    let full = run(d.path(), &["sweep", sp, "-o", "full.h5", "-q"]);
    assert_eq!(full.status.code(), Some(0), "{}", text(&full.stderr));
    assert_eq!(interrupt(d.path(), &s, "k.h5", 30, "-KILL"), None);
    let done = journal_rows(&d.path().join("k.h5.journal"));
    assert!((30..120).contains(&done), "{done} rows before the resume");
    let resumed = run(d.path(), &["sweep", sp, "-o", "k.h5", "--resume"]);
    let err = text(&resumed.stderr);
    assert_eq!(resumed.status.code(), Some(0), "{err}");
    assert!(err.contains("sweep: 120 runs, 120 ok, 0 failed"), "{err}");
    h5diff(&d.path().join("full.h5"), &d.path().join("k.h5"));
}
