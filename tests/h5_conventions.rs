//! Issue 12, the files as analysis tools open them: declared missing values (`_FillValue`) in
//! sweep and optimize files, the root `history` and `Conventions` attributes of every writer,
//! and the reference file's state names as a string coordinate (with `compare` reading new
//! and old-style reference files).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{example, repo, run, text};

fn py(script: &str) -> String {
    let out = Command::new("/usr/bin/python3")
        .args(["-c", script])
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "python failed: {}\n{script}",
        text(&out.stderr)
    );
    text(&out.stdout)
}

fn ok(dir: &Path, args: &[&str]) {
    let o = run(dir, args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
}

/// Four runs: ok, not steady, and two solver failures (as in tests/sweep.rs), by plain
/// cycling (the accelerated default is steady within 2 cycles).
fn failing_spec(dir: &Path) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!(
            "base = {:?}\nset = [\"solver.rtol=1e-8\", \"solver.steady_tol=1e-6\", \"solver.periodic=\\\"cycling\\\"\"]\n\
             [[axis]]\nkey = \"solver.max_steps\"\nvalues = [100000, 3]\n\
             [[axis]]\nkey = \"solver.max_cycles\"\nvalues = [500, 2]\n",
            example().display().to_string()
        ),
    )
    .unwrap();
    p
}

/// Every result column of /runs declares a `_FillValue` of the dataset's own type; xarray
/// masks the failed runs, so `steps.mean()` is the mean of the two runs that have counters
/// (ok and not steady), not one dragged down by the placeholders. The same for a merged file.
#[test]
fn failed_sweep_runs_are_declared_missing() {
    let d = tempfile::tempdir().unwrap();
    let s = failing_spec(d.path());
    let sp = s.to_str().unwrap();
    ok(
        d.path(),
        &["sweep", sp, "-o", "out.h5", "--allow-failures", "-q"],
    );
    for i in ["0", "1"] {
        let name = format!("shard{i}.h5");
        ok(
            d.path(),
            &[
                "sweep",
                sp,
                "-o",
                &name,
                "--shard-index",
                i,
                "--shard-count",
                "2",
                "--allow-failures",
                "-q",
            ],
        );
    }
    ok(
        d.path(),
        &["merge", "-o", "merged.h5", "shard0.h5", "shard1.h5"],
    );
    for f in ["out.h5", "merged.h5"] {
        let got = py(&format!(
            r#"
import h5py, numpy as np, xarray as xr
path = {path:?}
with h5py.File(path, "r") as f:
    g = f["runs"]
    status = [s.decode() if isinstance(s, bytes) else s for s in g["status"][()]]
    good = [i for i, s in enumerate(status) if s != "failed"]
    cols = [n for n in g if n not in ("run", "status", "error", "steady")
            and not n.startswith("solver.")]
    for n in cols:
        ds = g[n]
        fv = ds.attrs["_FillValue"]
        assert fv.dtype == ds.dtype, (n, fv.dtype, ds.dtype)
        assert (np.isnan(fv) if ds.dtype.kind == "f" else fv == -1), (n, fv)
    for n in ("status", "error", "steady", "run"):
        assert "_FillValue" not in g[n].attrs, n
    raw = g["steps"][()]
    expected = raw[good].mean()
    naive = raw.mean()
    p_raw = g["p_star"][()]
ds = xr.open_dataset(path, group="runs", engine="h5netcdf")
assert int(np.isnan(ds.steps.values).sum()) == 2, ds.steps.values
assert float(ds.steps.mean()) == expected, (float(ds.steps.mean()), expected)
assert float(ds.p_star.mean()) == p_raw[good].mean()
print(status, len(cols), float(ds.steps.mean()), expected, naive)
"#,
            path = d.path().join(f).display().to_string()
        ));
        eprintln!("{f}: {got}");
        assert!(
            got.starts_with("['ok', 'not_steady', 'failed', 'failed'] 25 "),
            "{got}"
        );
    }
}

/// `workloop optimize` declares its -inf placeholder (a failed or unsteady run's P*) as the
/// `_FillValue` of `p_star` and `best_p_star`, and writes `history` and `Conventions`.
fn check_optimize(dir: &Path) {
    let start = repo("examples/optimize-start.toml");
    let o = run(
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
    // Cut short: exit 5 (not confirmed) after writing its files.
    assert!(
        matches!(o.status.code(), Some(0 | 5)),
        "{}",
        text(&o.stderr)
    );
    let got = py(&format!(
        r#"
import h5py, numpy as np
with h5py.File({path:?}, "r") as f:
    for n in ("evaluations/p_star", "history/best_p_star"):
        fv = f[n].attrs["_FillValue"]
        assert fv.dtype == f[n].dtype and fv == -np.inf, (n, fv)
print("ok")
"#,
        path = dir.join("opt/optimize.h5").display().to_string()
    ));
    assert_eq!(got.trim(), "ok");
}

/// Every writer's file has a root `history` line (UTC time, program and version, command
/// line) and `Conventions = "CF-1.11"`, as xarray reads them; SOURCE_DATE_EPOCH fixes the time.
#[test]
fn every_writer_has_history_and_conventions() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let ex = example();
    let ex = ex.to_str().unwrap();
    ok(dir, &["simulate", ex, "-o", "run.h5"]);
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
    let s = failing_spec(dir);
    ok(
        dir,
        &[
            "sweep",
            s.to_str().unwrap(),
            "-o",
            "sweep.h5",
            "--allow-failures",
            "-q",
        ],
    );
    ok(dir, &["table3", "-o", "t3"]);
    check_optimize(dir);
    let version = env!("CARGO_PKG_VERSION");
    for (f, cmd) in [
        ("run.h5", "simulate"),
        ("ref.h5", "reference"),
        ("sweep.h5", "sweep"),
        ("t3/table3.h5", "table3"),
        ("opt/optimize.h5", "optimize"),
    ] {
        let got = py(&format!(
            r#"
import xarray as xr
a = xr.open_dataset({path:?}, engine="h5netcdf").attrs
print(a["Conventions"])
print(a["history"])
"#,
            path = dir.join(f).display().to_string()
        ));
        let lines: Vec<&str> = got.lines().collect();
        assert_eq!(lines[0], "CF-1.11", "{f}");
        let h = lines[1];
        // "YYYY-MM-DDTHH:MM:SSZ workloop <version>: <argv0> <command> ..."
        let (time, rest) = h.split_once(' ').unwrap();
        assert_eq!(time.len(), 20, "{f}: {h}");
        assert!(time.ends_with('Z') && &time[10..11] == "T", "{f}: {h}");
        let prefix = format!("workloop {version}: ");
        assert!(rest.starts_with(&prefix), "{f}: {h}");
        let argv: Vec<&str> = rest[prefix.len()..].split(' ').collect();
        assert!(argv[0].ends_with("workloop"), "{f}: {h}");
        assert_eq!(argv[1], cmd, "{f}: {h}");
    }

    // SOURCE_DATE_EPOCH: the time is the given one.
    let o = Command::new(common::BIN)
        .current_dir(dir)
        .args(["simulate", ex, "-o", "fixed.h5"])
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let got = py(&format!(
        "import h5py\nprint(h5py.File({:?}, 'r').attrs['history'])",
        dir.join("fixed.h5").display().to_string()
    ));
    assert!(got.starts_with("2023-11-14T22:13:20Z workloop "), "{got}");
    assert!(
        got.trim_end()
            .ends_with(&format!("simulate {ex} -o fixed.h5")),
        "{got}"
    );
}

/// /cycle_start of a reference file carries the state names as the string variable
/// `state_name` along `state` (an auxiliary coordinate), so xarray selects a state by name;
/// `compare` reads the new file and an old-style one (without `state_name`) alike.
#[test]
fn reference_states_are_named_and_compare_reads_old_files() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    ok(
        dir,
        &[
            "reference",
            example().to_str().unwrap(),
            "-o",
            "ref.h5",
            "--times",
            "0,0.25,0.5,1",
            "--rtols",
            "1e-6,1e-7,1e-8",
        ],
    );
    let path = dir.join("ref.h5").display().to_string();
    let old = dir.join("old.h5").display().to_string();
    let got = py(&format!(
        r#"
import shutil, h5py, numpy as np, xarray as xr
ds = xr.open_dataset({path:?}, group="cycle_start", engine="h5netcdf")
assert list(ds.state_name.values) == ["a", "x", "xdot"], ds.state_name.values
assert "state_name" in ds.coords
assert list(ds.state.values) == [0, 1, 2]
by_name = ds.swap_dims(state="state_name")
x = float(by_name.value.sel(state_name="x"))
assert x == float(ds.value[1])
assert float(ds.set_xindex("state_name").value.sel(state_name="xdot")) == float(ds.value[2])
# An old-style file: no state_name, no coordinates attribute.
shutil.copy({path:?}, {old:?})
with h5py.File({old:?}, "r+") as f:
    g = f["cycle_start"]
    del g["state_name"]
    for n in ("value", "error", "digits"):
        del g[n].attrs["coordinates"]
print(x)
"#
    ));
    eprintln!("x at the cycle start: {got}");
    for other in ["ref.h5", "old.h5"] {
        let o = run(dir, &["compare", "ref.h5", other, "--json"]);
        assert_eq!(o.status.code(), Some(0), "{other}: {}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(common::compared_states(&v), ["a", "x", "xdot"], "{other}");
        for c in v.as_array().unwrap() {
            assert_eq!(c["max_abs"].as_f64().unwrap(), 0.0, "{other}");
        }
        let o = run(dir, &["compare", other, "ref.h5", "--json"]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{other} as the reference: {}",
            text(&o.stderr)
        );
    }
}

/// The README's snippet that stacks a sweep's saved cycles, copied from the README and run
/// as written on the paper's grid (16 runs, a zipped axis and two single-key axes): the
/// groups stack into (run, phase) arrays with each run's varied keys as coordinates along
/// `run`; the grid snippet after it gives the same cycles on the grid. Checked against
/// independent reads: every stacked run's keys against its row of `/runs` (h5py), the phase
/// against t f - n, each run's work (the mean power over the phase times T) against its
/// `/runs` work, the netCDF-C engine opening a group alike, each run's cycle at its place
/// on the grid, and the zipped keys as coordinates there.
#[test]
fn the_readme_sweep_series_snippet_stacks_the_runs() {
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    let start = readme
        .find("A sweep's saved cycles (`sweep ... --save-series -o sweep.h5`)")
        .expect("the snippet's paragraph");
    // The first two indented blocks after the paragraph: the stacking, then the grid.
    let mut blocks: Vec<String> = Vec::new();
    let mut lines = readme[start..].lines().peekable();
    while blocks.len() < 2 {
        while lines.peek().is_some_and(|l| !l.starts_with("    ")) {
            lines.next();
        }
        let mut b = String::new();
        while let Some(l) = lines.next_if(|l| l.starts_with("    ")) {
            b.push_str(&l[4..]);
            b.push('\n');
        }
        blocks.push(b);
    }
    let snippet = blocks.concat();
    assert!(blocks[0].contains("xr.concat("), "{snippet}");
    assert!(blocks[1].contains("group=\"grid\""), "{snippet}");
    let d = tempfile::tempdir().unwrap();
    let spec = repo("examples/sweeps/paper.toml");
    ok(
        d.path(),
        &[
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            "sweep.h5",
            "--save-series",
            "--grid",
            "-q",
        ],
    );
    let script = format!(
        r#"
import os
os.chdir({dir:?})
import matplotlib
matplotlib.use("Agg")
{snippet}
import numpy as np
assert dict(series.sizes) == {{"run": 16, "phase": 200}}, dict(series.sizes)
assert list(series.run.values) == list(range(16))
assert list(fast.run.values) == [12, 13, 14, 15], fast.run.values
keys = ["excitation.frequency", "muscle.strain_rate_max", "excitation.u_max", "scaling.lambda"]
with h5py.File("sweep.h5", "r") as f:
    for k in keys:
        assert k in series.coords and series[k].dims == ("run",), k
        assert np.array_equal(series[k].values, f["runs"][k][()]), k
    work = f["runs/work"][()]
    for i, n in enumerate(names):
        grp = f["series"][n]
        assert grp["run"][()] == i
        assert np.array_equal(series.t.values[i], grp["t"][()])
fr = series["excitation.frequency"]
phase = series.t * fr - series.cycle
err_phase = float(abs(phase - series.phase).max())
assert err_phase < 1e-9, err_phase
w = (series.power.mean("phase") / fr).values
err_w = float(abs(w / work - 1).max())
assert err_w < 2e-3, err_w
n4 = xr.open_dataset("sweep.h5", engine="netcdf4", group="series/" + names[5])
assert float(n4["scaling.lambda"]) == float(series["scaling.lambda"][5])
assert np.array_equal(n4.F_norm.values, series.F_norm.sel(run=5).values)
# The grid: run i at its place (the first axis slowest), the zipped keys as coordinates.
assert loops.dims == ("f_eps0", "phase"), loops.dims
assert list(by_f["excitation.frequency"].values) == [0.5, 1.0, 1.0, 2.0]
assert g["muscle.strain_rate_max"].dims == ("f_eps0",) and "muscle.strain_rate_max" in g.F_norm.coords
flat = g.F_norm.values.reshape(16, 200)
for i in range(16):
    assert np.array_equal(flat[i], series.F_norm.sel(run=i).values), i
assert np.array_equal(g.t.values.reshape(16, 200), series.t.values)
print(err_phase, err_w)
"#,
        dir = d.path().display().to_string()
    );
    let got = py(&script);
    eprintln!("phase error, work error: {got}");
}

/// One naming scheme: a parameter is named by its config key (what `--set` takes) in every
/// writer. table3.h5's /table3 columns, the paper sweep's /runs columns, each table3 run's
/// /parameters and an optimize file's /evaluations all say `excitation.frequency`,
/// `scaling.lambda`, ..., and hold the same values for the same run (read with h5py).
#[test]
fn parameters_have_one_name_in_every_file() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let spec = repo("examples/sweeps/paper.toml");
    ok(
        dir,
        &["sweep", spec.to_str().unwrap(), "-o", "sweep.h5", "-q"],
    );
    ok(dir, &["table3", "-o", "t3"]);
    check_optimize(dir);
    let got = py(&format!(
        r#"
import h5py, numpy as np
keys = ["excitation.frequency", "muscle.strain_rate_max", "excitation.u_max", "scaling.lambda"]
with h5py.File({t3:?}, "r") as t, h5py.File({sw:?}, "r") as s:
    tab = np.array([t["table3"][k][()] for k in keys]).T
    swp = np.array([s["runs"][k][()] for k in keys]).T
    # The same 16 parameter sets, under the same names (the orders differ).
    assert sorted(map(tuple, tab)) == sorted(map(tuple, swp)), (tab, swp)
    p_t = {{tuple(r): p for r, p in zip(tab, t["table3"]["p_star"][()])}}
    p_s = {{tuple(r): p for r, p in zip(swp, s["runs"]["p_star"][()])}}
    worst = max(abs(p_t[k] / p_s[k] - 1) for k in p_t)
    for i, row in enumerate(tab):
        g = t["runs"]["run_%02d" % i]["parameters"]
        for k, v in zip(keys, row):
            assert g[k][()] == v, (i, k)
        assert g["scaling.lambda"].attrs["short_name"] == "lambda"
        assert g["excitation.frequency"].attrs["units"] == t["table3"]["excitation.frequency"].attrs["units"] == "Hz"
    for old in ("f", "lambda", "u_max", "strain_rate_max"):
        assert old not in t["table3"], old
with h5py.File({opt:?}, "r") as o:
    ev = o["evaluations"]
    for k in ("oscillator.c1", "oscillator.c2", "oscillator.c3", "oscillator.f_d", "excitation.duty"):
        assert ev[k].shape == ev["p_star"].shape and k in o.attrs, k
    assert "c1" not in ev
assert worst < 1e-12, worst
print(worst)
"#,
        t3 = dir.join("t3/table3.h5").display().to_string(),
        sw = dir.join("sweep.h5").display().to_string(),
        opt = dir.join("opt/optimize.h5").display().to_string(),
    ));
    eprintln!("largest P* difference table3 vs sweep: {got}");
}

/// The venv's python (`scripts/install-deps`: `$WORKLOOP_CF_VENV`, default
/// `~/.cache/workloop/cf-checker`), which has an xarray with `open_datatree`.
fn venv_python() -> PathBuf {
    let venv = std::env::var_os("WORKLOOP_CF_VENV").map_or_else(
        || Path::new(&std::env::var_os("HOME").expect("HOME")).join(".cache/workloop/cf-checker"),
        PathBuf::from,
    );
    let py = venv.join("bin/python");
    let has = Command::new(&py)
        .args(["-c", "import xarray, h5netcdf, h5py; xarray.open_datatree"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        has,
        "no xarray with open_datatree (and h5netcdf) in {}: run scripts/install-deps",
        venv.display()
    );
    py
}

/// The README's `open_datatree` snippet, copied from the README and run as written with the
/// venv's python on the paper sweep (`--save-series --grid`) and a run of the shipped
/// example; each value it computes is checked against h5py's raw read of the same file.
#[test]
fn the_readme_open_datatree_snippet_opens_whole_files() {
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    let start = readme
        .find("A whole file opens as one tree with `xr.open_datatree`")
        .expect("the snippet's paragraph");
    let mut lines = readme[start..].lines().peekable();
    while lines.peek().is_some_and(|l| !l.starts_with("    ")) {
        lines.next();
    }
    let mut snippet = String::new();
    while let Some(l) = lines.next_if(|l| l.starts_with("    ")) {
        snippet.push_str(&l[4..]);
        snippet.push('\n');
    }
    assert!(
        snippet.contains("xr.open_datatree(\"sweep.h5\""),
        "{snippet}"
    );
    assert!(
        snippet.contains("xr.open_datatree(\"root.h5\""),
        "{snippet}"
    );
    let d = tempfile::tempdir().unwrap();
    let spec = repo("examples/sweeps/paper.toml");
    ok(
        d.path(),
        &[
            "sweep",
            spec.to_str().unwrap(),
            "-o",
            "sweep.h5",
            "--save-series",
            "--grid",
            "-q",
        ],
    );
    let ex = example();
    ok(
        d.path(),
        &["simulate", ex.to_str().unwrap(), "-o", "root.h5"],
    );
    let script = format!(
        r#"
import os
os.chdir({dir:?})
{snippet}
import h5py, numpy as np
assert set(["/runs", "/grid", "/series", "/series/run_05"]) <= set(tree.groups), tree.groups
with h5py.File("sweep.h5", "r") as f:
    raw = f["runs/steps"][()]
    want = raw[raw != -1].mean()
    assert float(steps) == want, (float(steps), want)
    assert np.array_equal(run5.values, f["series/run_05/F_norm"][()])
    assert run5.dims == ("phase",), run5.dims
with h5py.File("root.h5", "r") as f:
    assert p_star == f.attrs["p_star"], (p_star, f.attrs["p_star"])
    assert float(peak) == f["steady_cycle/F_norm"][()].max()
print(float(steps), float(p_star), float(peak))
"#,
        dir = d.path().display().to_string()
    );
    let out = Command::new(venv_python())
        .args(["-c", &script])
        .output()
        .expect("the venv's python");
    assert!(
        out.status.success(),
        "python failed: {}\n{script}",
        text(&out.stderr)
    );
    eprintln!("steps, P*, peak F_norm: {}", text(&out.stdout));
}
