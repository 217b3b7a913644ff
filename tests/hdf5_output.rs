//! The HDF5 output, read back by independent readers: h5dump (hdf5-tools), h5py and xarray
//! over h5netcdf (Debian's /usr/bin/python3), plus the atomic-output rules.
//!
//! Nothing is skipped: a missing reader fails the test with the Debian package to install.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;
use workloop::config::LoadedConfig;
use workloop::io::atomic::AtomicOutput;
use workloop::io::run_h5::write_run;
use workloop::model::system::MuscleOscillator;
use workloop::sim::{RunResult, Settings};
use workloop::Error;

const PYTHON: &str = "/usr/bin/python3";

/// Non-ASCII on purpose: the config text must come back verbatim as a `str`.
const CONFIG_TEXT: &str =
    "# hdf5_output test — UTF-8 survives: λ = 1, µ, ü\n[output]\nsamples_per_cycle = 40\n";

struct Run {
    config: LoadedConfig,
    model: MuscleOscillator,
    settings: Settings,
    result: RunResult,
}

/// One short run (3 cycles, whole run kept), shared by all tests; it need not be steady.
fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let overrides = vec![
            "solver.max_cycles=3".to_string(),
            "output.whole_run=true".to_string(),
        ];
        let config = LoadedConfig::from_text(CONFIG_TEXT, "test", &overrides).expect("config");
        let model = config.build_root().expect("model");
        let settings = config.settings(&model);
        let result = workloop::sim::simulate(&model, &settings).expect("simulation");
        assert_eq!(
            result.cycles.len(),
            3,
            "the test run should stop at solver.max_cycles = 3"
        );
        Run {
            config,
            model,
            settings,
            result,
        }
    })
}

/// Writes `result` to `dir/name` the way the CLI does: prepare, write the tmp file, commit.
fn write(dir: &Path, name: &str, result: &RunResult) -> PathBuf {
    let r = run();
    let path = dir.join(name);
    let out = AtomicOutput::prepare(&path, false).expect("prepare");
    write_run(out.tmp_path(), &r.config, &r.model, &r.settings, result).expect("write_run");
    out.commit().expect("commit");
    path
}

fn hex(values: &[f64]) -> String {
    values
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs a Python script under Debian's python3 after checking that `modules` import; prints
/// of the script are one JSON document.
/// A reader process. Tests in this binary write HDF5 files on several threads while others
/// spawn readers; a child inherits the descriptors (and so the flock locks) of files another
/// thread has open at that moment and keeps them until it exits, which can make a third
/// reader's lock fail ("NetCDF: HDF error"). Readers therefore do not lock: a test-harness
/// matter, since the workloop binary writes its files in a process that spawns nothing.
fn reader(program: &str) -> Command {
    let mut c = Command::new(program);
    c.env("HDF5_USE_FILE_LOCKING", "FALSE");
    c
}

fn python(script: &str, args: &[&Path], modules: &[(&str, &str)]) -> Value {
    assert!(
        Path::new(PYTHON).exists(),
        "{PYTHON} not found: install the Debian package python3 (apt-get install python3)"
    );
    for (module, package) in modules {
        let ok = Command::new(PYTHON)
            .args(["-c", &format!("import {module}")])
            .output()
            .unwrap_or_else(|e| panic!("cannot run {PYTHON}: {e}"))
            .status
            .success();
        assert!(
            ok,
            "{PYTHON} cannot import {module}: install the Debian package {package} (apt-get install {package})"
        );
    }
    let out = reader(PYTHON)
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {PYTHON}: {e}"));
    assert!(
        out.status.success(),
        "python script failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "python output is not JSON ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

const H5PY_SCRIPT: &str = r#"
import sys, json, h5py, numpy as np
path = sys.argv[1]
out = {}
with h5py.File(path, "r") as f:
    ds = f["steady_cycle/F_m"]
    out["F_m_dtype"] = str(ds.dtype)
    out["F_m_shape"] = list(ds.shape)
    out["F_m_hex"] = ds[()].astype("<f8").tobytes().hex()
    out["F_m_units"] = ds.attrs["units"]
    out["time_units"] = f["steady_cycle/t"].attrs["units"]
    out["time_hex"] = f["steady_cycle/t"][()].astype("<f8").tobytes().hex()
    out["groups"] = sorted(k for k in f.keys())
    bad = []
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            for a in ("units", "long_name"):
                if not isinstance(obj.attrs.get(a), str):
                    bad.append("%s: %s is %r" % (name, a, obj.attrs.get(a)))
            if obj.ndim == 1 and obj.attrs.get("CLASS") != b"DIMENSION_SCALE" and "DIMENSION_LIST" not in obj.attrs:
                bad.append("%s: no dimension scale attached" % name)
    f.visititems(visit)
    out["bad_datasets"] = bad
    out["root_attr_types"] = {k: type(v).__name__ if isinstance(v, str) else str(v.dtype) for k, v in f.attrs.items()}
    out["solver_attr_types"] = {k: type(v).__name__ if isinstance(v, str) else str(v.dtype) for k, v in f["solver"].attrs.items()}
    out["config"] = {k: f["config"].attrs[k] for k in ("input", "effective", "overrides")}
    out["config_types"] = [type(f["config"].attrs[k]).__name__ for k in ("input", "effective", "overrides")]
    out["steady_cycle_attr"] = int(f.attrs["steady_cycle"])
    out["steady"] = int(f.attrs["steady"])
    out["cycles"] = int(f.attrs["cycles"])
    out["software"] = f.attrs["software"]
    out["sundials_version"] = f.attrs["sundials_version"]
    out["model"] = f.attrs["model"]
    k = f["turns/kind"]
    out["kind_dtype"] = str(k.dtype)
    out["kind_values"] = [int(v) for v in k[()]]
    out["flag_values"] = [int(v) for v in k.attrs["flag_values"]]
    out["flag_values_dtype"] = str(k.attrs["flag_values"].dtype)
    out["flag_meanings"] = k.attrs["flag_meanings"]
    out["parameters"] = {n: float(d[()]) for n, d in f["parameters"].items()}
    out["parameter_units"] = {n: d.attrs["units"] for n, d in f["parameters"].items()}
    out["solver_stats"] = {n: [int(d[()]), str(d.dtype)] for n, d in f["solver"].items()}
    out["cycles_vars"] = sorted(f["cycles"].keys())
    out["x_start_units"] = f["cycles/x_start"].attrs["units"]
print(json.dumps(out))
"#;

/// Opens every group with xarray (h5netcdf engine) and reports dimensions and variables.
const XARRAY_SCRIPT: &str = r#"
import sys, json, struct, h5py, xarray as xr
path = sys.argv[1]
groups = ["/"]
with h5py.File(path, "r") as f:
    f.visititems(lambda n, o: groups.append(n) if isinstance(o, h5py.Group) else None)
res = {"groups": {}}
for g in groups:
    kw = {} if g == "/" else {"group": g}
    # phony_dims="sort" so that an unlabelled axis shows up as phony_dim_N instead of raising.
    with xr.open_dataset(path, engine="h5netcdf", phony_dims="sort", **kw) as ds:
        res["groups"][g] = {
            "dims": {str(k): int(v) for k, v in ds.sizes.items()},
            "vars": {
                str(k): {
                    "dims": [str(d) for d in v.dims],
                    "units": v.attrs.get("units"),
                    "long_name": v.attrs.get("long_name"),
                    "dtype": str(v.dtype),
                    "size": int(v.size),
                }
                for k, v in ds.variables.items()
            },
        }
        if g == "/":
            res["p_star_hex"] = struct.pack("<d", float(ds.attrs["p_star"])).hex()
            res["root_attrs"] = sorted(ds.attrs)
print(json.dumps(res))
"#;

fn h5py_report(path: &Path) -> Value {
    python(
        H5PY_SCRIPT,
        &[path],
        &[("h5py", "python3-h5py"), ("numpy", "python3-numpy")],
    )
}

fn xarray_report(path: &Path) -> Value {
    python(
        XARRAY_SCRIPT,
        &[path],
        &[
            ("h5py", "python3-h5py"),
            ("h5netcdf", "python3-h5netcdf"),
            ("xarray", "python3-xarray"),
        ],
    )
}

fn dims_of(report: &Value, group: &str) -> BTreeMap<String, u64> {
    let g = &report["groups"][group];
    assert!(g.is_object(), "xarray did not open group {group}: {report}");
    g["dims"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
        .collect()
}

/// No phony dimension anywhere, every variable labelled and with CF attributes.
fn check_xarray_everywhere(report: &Value) {
    for (group, g) in report["groups"].as_object().unwrap() {
        for dim in g["dims"].as_object().unwrap().keys() {
            assert!(
                !dim.starts_with("phony_dim"),
                "group {group} has the unlabelled dimension {dim}"
            );
        }
        for (name, v) in g["vars"].as_object().unwrap() {
            for d in v["dims"].as_array().unwrap() {
                assert!(
                    !d.as_str().unwrap().starts_with("phony_dim"),
                    "{group}/{name} has axis {d}"
                );
            }
            assert!(
                v["units"].is_string(),
                "{group}/{name} has no units in xarray: {v}"
            );
            assert!(
                v["long_name"].is_string(),
                "{group}/{name} has no long_name in xarray: {v}"
            );
        }
    }
}

fn set(items: &[&str]) -> BTreeSet<String> {
    items.iter().map(|s| s.to_string()).collect()
}

#[test]
fn h5dump_shows_the_layout() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "run.h5", &run().result);
    let out = match reader("h5dump").arg("-H").arg(&path).output() {
        Ok(out) => out,
        Err(e) => panic!("cannot run h5dump ({e}): install the Debian package hdf5-tools (apt-get install hdf5-tools)"),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "h5dump -H failed: {}\n{text}",
        String::from_utf8_lossy(&out.stderr)
    );
    for g in [
        "config",
        "parameters",
        "curves",
        "force_velocity",
        "active_force_length",
        "passive_force_length",
        "solver",
        "steady_cycle",
        "whole_run",
        "cycles",
        "turns",
    ] {
        assert!(
            text.contains(&format!("GROUP \"{g}\"")),
            "h5dump shows no group {g}:\n{text}"
        );
    }
    for d in ["F_m", "t", "p_star", "kind", "point"] {
        assert!(
            text.contains(&format!("DATASET \"{d}\"")),
            "h5dump shows no dataset {d}"
        );
    }
    for a in [
        "CLASS",
        "NAME",
        "REFERENCE_LIST",
        "DIMENSION_LIST",
        "units",
        "long_name",
    ] {
        assert!(
            text.contains(&format!("ATTRIBUTE \"{a}\"")),
            "h5dump shows no attribute {a}"
        );
    }
    // The header dump has no attribute values: ask for the one that makes `t` a dimension.
    let out = reader("h5dump")
        .args(["-a", "/steady_cycle/t/CLASS"])
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("\"DIMENSION_SCALE\""),
        "h5dump -a CLASS:\n{text}"
    );
}

#[test]
fn h5py_reads_the_exact_values_and_attributes() {
    let r = run();
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "run.h5", &r.result);
    let rep = h5py_report(&path);
    let series = &r.result.steady_series;
    let f_m = series.column("F_m").expect("the model reports F_m");

    assert_eq!(rep["F_m_dtype"], "float64");
    assert_eq!(rep["F_m_shape"], serde_json::json!([f_m.len()]));
    // Bit for bit (0 ulp): the bytes h5py reads are the bytes of the Rust values.
    assert_eq!(
        rep["F_m_hex"].as_str().unwrap(),
        hex(f_m),
        "F_m differs from the Rust values"
    );
    assert_eq!(
        rep["time_hex"].as_str().unwrap(),
        hex(&series.t),
        "time differs from the Rust values"
    );
    assert_eq!(rep["F_m_units"], "N");
    assert_eq!(rep["time_units"], "s");
    assert_eq!(rep["x_start_units"], "m");

    let bad = rep["bad_datasets"].as_array().unwrap();
    assert!(
        bad.is_empty(),
        "datasets without str units/long_name or without a dimension scale: {bad:?}"
    );

    let groups: Vec<&str> = rep["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        groups,
        [
            "config",
            "curves",
            "cycles",
            "parameters",
            "solver",
            "steady_cycle",
            "turns",
            "whole_run"
        ]
    );

    // Attribute types: strings are str (variable-length UTF-8), flags u8, counts i64.
    let types = &rep["root_attr_types"];
    for a in [
        "title",
        "software",
        "sundials_version",
        "model",
        "initial_state",
    ] {
        assert_eq!(types[a], "str", "root attribute {a}");
    }
    assert_eq!(types["steady"], "uint8");
    assert_eq!(types["steady_cycle"], "int64");
    assert_eq!(types["cycles"], "int64");
    assert_eq!(types["p_star"], "float64");
    assert_eq!(types["work"], "float64");
    assert_eq!(types["Conventions"], "str");
    assert_eq!(types["history"], "str");
    assert_eq!(
        types.as_object().unwrap().len(),
        12,
        "unexpected root attributes: {types}"
    );
    let solver_types = &rep["solver_attr_types"];
    assert_eq!(solver_types["method"], "str");
    assert_eq!(solver_types["nonlinear"], "str");
    assert_eq!(solver_types["rtol"], "float64");
    assert_eq!(solver_types["max_steps"], "int64");
    assert_eq!(solver_types["kink_restart"], "uint8");
    assert_eq!(solver_types["turn_restart"], "uint8");

    assert_eq!(
        rep["software"],
        format!("workloop {}", env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(rep["sundials_version"], workloop::ffi::SUNDIALS_VERSION);
    assert_eq!(
        rep["model"],
        "Ross, Nigam & Wakeling 2018, PLoS Comput Biol 14(4): e1006123"
    );
    assert_eq!(rep["steady"], u64::from(r.result.steady));
    assert_eq!(
        rep["steady_cycle_attr"],
        r.result.steady_cycle.map_or(-1, i64::from)
    );
    assert_eq!(rep["cycles"], 3);

    assert_eq!(
        rep["config_types"],
        serde_json::json!(["str", "str", "str"])
    );
    assert_eq!(
        rep["config"]["input"], CONFIG_TEXT,
        "config text not verbatim"
    );
    assert_eq!(rep["config"]["effective"], r.config.effective_toml());
    assert_eq!(
        rep["config"]["overrides"],
        "solver.max_cycles=3\noutput.whole_run=true"
    );

    let kinds: Vec<i64> = r
        .result
        .cycles
        .iter()
        .flat_map(|c| &c.turns)
        .map(|t| match t.kind {
            workloop::sim::TurnKind::ShorteningStart => -1,
            workloop::sim::TurnKind::LengtheningStart => 1,
        })
        .collect();
    assert_eq!(rep["kind_dtype"], "int8");
    assert_eq!(rep["kind_values"], serde_json::json!(kinds));
    assert_eq!(rep["flag_values"], serde_json::json!([-1, 1]));
    assert_eq!(rep["flag_values_dtype"], "int8");
    assert_eq!(rep["flag_meanings"], "shortening_start lengthening_start");

    let params = rep["parameters"].as_object().unwrap();
    let names: BTreeSet<String> = params.keys().cloned().collect();
    assert_eq!(
        names,
        set(&[
            "l0",
            "muscle.l0",
            "l_tot",
            "area",
            "f0",
            "muscle_mass",
            "v_scale",
            "muscle.strain_rate_max",
            "muscle.tau_act",
            "muscle.beta",
            "muscle.sigma0",
            "muscle.rho",
            "muscle.aspect_ratio",
            "scaling.lambda",
            "m",
            "k",
            "b",
            "x0",
            "oscillator.c1",
            "oscillator.c2",
            "oscillator.c3",
            "oscillator.f_d",
            "excitation.frequency",
            "excitation.duty",
            "excitation.u_max"
        ])
    );
    // That the model's own fields are what is written (the layout); that they are the
    // README's formulas is checked against hand arithmetic in tests/model_formulas.rs.
    let g = &r.model.muscle.geometry;
    assert_eq!(params["f0"].as_f64().unwrap(), g.f0);
    assert_eq!(params["muscle_mass"].as_f64().unwrap(), g.mass);
    assert_eq!(params["k"].as_f64().unwrap(), r.model.oscillator.k);
    assert_eq!(params["muscle.tau_act"].as_f64().unwrap(), 0.025);
    // The root model's l0, and the scaled one (lambda l0).
    assert_eq!(
        params["l0"].as_f64().unwrap(),
        params["scaling.lambda"].as_f64().unwrap() * params["muscle.l0"].as_f64().unwrap()
    );
    assert_eq!(rep["parameter_units"]["f0"], "N");
    assert_eq!(rep["parameter_units"]["b"], "N s m-1");

    let stats = rep["solver_stats"].as_object().unwrap();
    assert_eq!(stats.len(), 14, "solver datasets: {stats:?}");
    assert_eq!(
        stats["steps"],
        serde_json::json!([r.result.stats.steps, "int64"])
    );
    assert_eq!(stats["edge_restarts"][0], r.result.edge_restarts);
    assert_eq!(stats["root_restarts"][0], r.result.root_restarts);
    assert_eq!(stats["lingering_roots"][0], r.result.lingering_roots);

    let cycle_vars: BTreeSet<String> = rep["cycles_vars"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        cycle_vars,
        set(&[
            "cycle",
            "t_start",
            "work",
            "p_star",
            "residual",
            "p_star_change",
            "crossings",
            "n_turns",
            "lh_min",
            "lh_max",
            "vh_min",
            "vh_max",
            "a_start",
            "a_end",
            "x_start",
            "x_end",
            "xdot_start",
            "xdot_end"
        ])
    );
}

#[test]
fn xarray_opens_every_group_with_named_dimensions() {
    let r = run();
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "run.h5", &r.result);
    let rep = xarray_report(&path);
    check_xarray_everywhere(&rep);

    let steady = dims_of(&rep, "steady_cycle");
    assert_eq!(steady.keys().cloned().collect::<BTreeSet<_>>(), set(&["t"]));
    assert_eq!(steady["t"], r.result.steady_series.len() as u64);
    let f_m = &rep["groups"]["steady_cycle"]["vars"]["F_m"];
    assert_eq!(f_m["units"], "N");
    assert_eq!(f_m["dims"], serde_json::json!(["t"]));
    assert_eq!(f_m["dtype"], "float64");
    let vars = rep["groups"]["steady_cycle"]["vars"].as_object().unwrap();
    for q in &r.result.steady_series.quantities {
        assert_eq!(vars[q.name]["units"], q.units, "{}", q.name);
        assert_eq!(vars[q.name]["long_name"], q.long_name, "{}", q.name);
    }
    assert!(vars.contains_key("u") && vars.contains_key("cycle") && vars.contains_key("t"));

    let whole = dims_of(&rep, "whole_run");
    assert_eq!(whole.keys().cloned().collect::<BTreeSet<_>>(), set(&["t"]));
    assert_eq!(
        whole["t"],
        r.result.whole_run.as_ref().unwrap().len() as u64
    );

    let cycles = dims_of(&rep, "cycles");
    assert_eq!(
        cycles.keys().cloned().collect::<BTreeSet<_>>(),
        set(&["cycle"])
    );
    assert_eq!(cycles["cycle"], 3);

    let n_turns: usize = r.result.cycles.iter().map(|c| c.turns.len()).sum();
    let turns = dims_of(&rep, "turns");
    assert_eq!(
        turns.keys().cloned().collect::<BTreeSet<_>>(),
        set(&["turn"])
    );
    assert_eq!(turns["turn"], n_turns as u64);
    assert_eq!(rep["groups"]["turns"]["vars"]["kind"]["dtype"], "int8");

    for curve in [
        "force_velocity",
        "active_force_length",
        "passive_force_length",
    ] {
        let d = dims_of(&rep, &format!("curves/{curve}"));
        assert_eq!(
            d.keys().cloned().collect::<BTreeSet<_>>(),
            set(&["point"]),
            "{curve}"
        );
    }
    assert!(dims_of(&rep, "parameters").is_empty());
    assert!(dims_of(&rep, "solver").is_empty());

    assert_eq!(
        rep["p_star_hex"].as_str().unwrap(),
        hex(&[r.result.p_star()]),
        "root p_star"
    );
    let groups: BTreeSet<String> = rep["groups"].as_object().unwrap().keys().cloned().collect();
    assert_eq!(groups.len(), 12, "groups opened: {groups:?}");
}

/// netCDF-C (the strictest reader) through netCDF4-python: every group, its dimensions.
const NETCDF4_SCRIPT: &str = r#"
import sys, json, netCDF4
res = {}
with netCDF4.Dataset(sys.argv[1]) as ds:
    def walk(g, p):
        res[p] = {
            "dims": {k: len(v) for k, v in g.dimensions.items()},
            "vars": {n: list(v.dimensions) for n, v in g.variables.items()},
        }
        for n, c in g.groups.items():
            walk(c, n if p == "/" else p + "/" + n)
    walk(ds, "/")
    ds.set_auto_mask(False)
    f_m = ds["steady_cycle"]["F_m"][:].astype("<f8").tobytes().hex()
print(json.dumps({"groups": res, "F_m_hex": f_m}))
"#;

#[test]
fn netcdf_c_reads_every_group() {
    let r = run();
    let dir = tempfile::tempdir().unwrap();
    let mut no_turns = r.result.clone();
    no_turns.cycles.iter_mut().for_each(|c| c.turns.clear());
    for (name, result) in [("run.h5", &r.result), ("no_turns.h5", &no_turns)] {
        let path = write(dir.path(), name, result);
        let rep = python(NETCDF4_SCRIPT, &[&path], &[("netCDF4", "python3-netcdf4")]);
        let groups = rep["groups"].as_object().unwrap();
        assert_eq!(
            groups.len(),
            12,
            "{name}: groups {:?}",
            groups.keys().collect::<Vec<_>>()
        );
        for (g, v) in groups {
            for (var, dims) in v["vars"].as_object().unwrap() {
                for d in dims.as_array().unwrap() {
                    assert!(
                        !d.as_str().unwrap().starts_with("phony_dim"),
                        "{name}: {g}/{var} axis {d}"
                    );
                }
            }
        }
        assert_eq!(
            dims_of(&rep, "steady_cycle"),
            BTreeMap::from([("t".into(), 40)]),
            "{name}"
        );
        let n_turns: usize = result.cycles.iter().map(|c| c.turns.len()).sum();
        assert_eq!(
            dims_of(&rep, "turns"),
            BTreeMap::from([("turn".into(), n_turns as u64)]),
            "{name}"
        );
        assert_eq!(
            rep["F_m_hex"].as_str().unwrap(),
            hex(r.result.steady_series.column("F_m").unwrap())
        );
    }
}

#[test]
fn empty_dimensions_are_valid() {
    // The same run without turns and without the whole-run series.
    let mut result = run().result.clone();
    for c in &mut result.cycles {
        c.turns.clear();
    }
    result.whole_run = None;
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "no_turns.h5", &result);

    let rep = xarray_report(&path);
    check_xarray_everywhere(&rep);
    assert_eq!(
        dims_of(&rep, "turns"),
        BTreeMap::from([("turn".to_string(), 0)])
    );
    let vars = rep["groups"]["turns"]["vars"].as_object().unwrap();
    assert_eq!(
        vars.keys().cloned().collect::<BTreeSet<_>>(),
        set(&["turn", "t", "cycle", "kind", "lh"])
    );
    for (name, v) in vars {
        assert_eq!(v["dims"], serde_json::json!(["turn"]), "{name}");
        assert_eq!(v["size"], 0, "{name}");
    }
    assert!(
        rep["groups"].get("whole_run").is_none(),
        "whole_run written although absent"
    );

    let h5 = h5py_report(&path);
    assert!(
        h5["bad_datasets"].as_array().unwrap().is_empty(),
        "{}",
        h5["bad_datasets"]
    );
    assert_eq!(h5["kind_values"], serde_json::json!([]));
}

/// Two separate `workloop simulate -o` processes of the same config (the whole run kept, so
/// every cycle is in the file) write the same bytes: nothing time-dependent is stored but the
/// root `history` line (time and command line), whose time SOURCE_DATE_EPOCH fixes, and the
/// simulation itself is deterministic. Same command line: the same output name, in two
/// directories.
#[test]
fn two_simulations_write_the_same_bytes() {
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/root.toml");
    let simulate = |dir: &Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_workloop"))
            .current_dir(dir)
            .arg("simulate")
            .arg(&ex)
            .args(["--set", "output.whole_run=true", "-o", "run.h5"])
            .env("SOURCE_DATE_EPOCH", "1700000000")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        fs::read(dir.join("run.h5")).unwrap()
    };
    let (a, b) = (simulate(dirs[0].path()), simulate(dirs[1].path()));
    assert!(a.len() > 10_000, "{} bytes", a.len());
    assert!(
        a == b,
        "two simulations of the same config differ ({} and {} bytes, first difference at byte {:?})",
        a.len(),
        b.len(),
        a.iter().zip(&b).position(|(x, y)| x != y)
    );
}

/// The writer alone: one result written twice gives the same bytes.
#[test]
fn one_result_written_twice_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.h5", &run().result);
    let b = write(dir.path(), "b.h5", &run().result);
    let (a, b) = (fs::read(a).unwrap(), fs::read(b).unwrap());
    assert!(!a.is_empty());
    assert!(
        a == b,
        "two writes of the same run differ ({} and {} bytes)",
        a.len(),
        b.len()
    );
}

#[test]
fn write_run_failure_names_the_path() {
    let r = run();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("missing").join("run.h5");
    let err = write_run(&path, &r.config, &r.model, &r.settings, &r.result).unwrap_err();
    assert!(
        matches!(
            err,
            Error::Output {
                stage: workloop::error::OutputStage::Write,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    assert_eq!(err.exit_code(), 1);
}

#[test]
fn atomic_output_refuses_an_existing_file_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.h5");
    fs::write(&path, b"old").unwrap();

    let err = AtomicOutput::prepare(&path, false).unwrap_err();
    match &err {
        Error::Output {
            path: p,
            message,
            stage,
            ..
        } => {
            assert_eq!(p, &path);
            assert_eq!(*stage, workloop::error::OutputStage::Claim);
            assert_eq!(message, "exists; pass --force to overwrite");
        }
        other => panic!("expected Error::Output, got {other:?}"),
    }
    assert_eq!(err.exit_code(), 2);
    assert_eq!(fs::read(&path).unwrap(), b"old");
    assert_eq!(
        dir_entries(dir.path()),
        ["out.h5"],
        "a refused prepare left a file behind"
    );

    // With force: the temporary file sits next to the output until the commit replaces it.
    let out = AtomicOutput::prepare(&path, true).unwrap();
    let tmp_name = format!(".out.h5.tmp-{}", std::process::id());
    assert_eq!(out.tmp_path(), dir.path().join(&tmp_name));
    assert!(out.tmp_path().is_file());
    assert_eq!(
        fs::read(&path).unwrap(),
        b"old",
        "the old file must survive until the commit"
    );
    fs::write(out.tmp_path(), b"new").unwrap();
    out.commit().unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"new");
    assert_eq!(dir_entries(dir.path()), ["out.h5"]);
}

#[test]
fn atomic_output_fails_early_on_a_missing_directory() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no").join("such").join("out.h5");
    let err = AtomicOutput::prepare(&path, false).unwrap_err();
    assert!(matches!(err, Error::Output { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.starts_with(&format!("{}: ", path.display())), "{msg}");
    assert!(msg.contains("does not exist"), "{msg}");
    assert_eq!(err.exit_code(), 2);

    // A parent that is a file, not a directory.
    let file = dir.path().join("file.txt");
    fs::write(&file, b"").unwrap();
    let path = file.join("out.h5");
    let msg = AtomicOutput::prepare(&path, true).unwrap_err().to_string();
    assert!(
        msg.starts_with(&format!("{}: ", path.display())) && msg.contains("not a directory"),
        "{msg}"
    );

    // A directory is not an output file, even with force.
    let msg = AtomicOutput::prepare(dir.path(), true)
        .unwrap_err()
        .to_string();
    assert!(msg.contains(&dir.path().display().to_string()), "{msg}");
    assert_eq!(dir_entries(dir.path()), ["file.txt"]);
}

#[test]
fn atomic_output_dropped_without_commit_leaves_no_file() {
    let r = run();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.h5");
    {
        let out = AtomicOutput::prepare(&path, false).unwrap();
        write_run(out.tmp_path(), &r.config, &r.model, &r.settings, &r.result).unwrap();
        assert!(fs::metadata(out.tmp_path()).unwrap().len() > 0);
        // Dropped here, as when the run fails after writing.
    }
    assert!(!path.exists());
    assert!(
        dir_entries(dir.path()).is_empty(),
        "left behind: {:?}",
        dir_entries(dir.path())
    );
}

/// The README's xarray snippet, run as written (after `simulate -o root.h5`): the work-loop
/// observables lh and vh are coordinates, so `cyc.F_norm.plot(x="lh")` works; the file says
/// it follows CF-1.11.
#[test]
fn the_readme_xarray_snippet_runs_as_written() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let start = readme
        .find("Open a group, for example:")
        .expect("the snippet");
    let snippet: String = readme[start..]
        .lines()
        .skip(1)
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.starts_with("    "))
        .map(|l| format!("{}\n", &l[4..]))
        .collect();
    assert!(snippet.contains("plot(x=\"lh\")"), "{snippet}");
    let dir = tempfile::tempdir().unwrap();
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/root.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_workloop"))
        .current_dir(dir.path())
        .args(["simulate", ex.to_str().unwrap(), "-o", "root.h5"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let script = format!(
        "import os, sys, json\nos.chdir(sys.argv[1])\nimport matplotlib\nmatplotlib.use('Agg')\n{snippet}\nr = xr.open_dataset('root.h5', engine='h5netcdf')\nprint(json.dumps({{'coords': sorted(str(c) for c in cyc.coords), 'conventions': r.attrs.get('Conventions')}}))\n"
    );
    let rep = python(
        &script,
        &[dir.path()],
        &[
            ("xarray", "python3-xarray"),
            ("h5netcdf", "python3-h5netcdf"),
            ("matplotlib", "python3-matplotlib"),
        ],
    );
    assert_eq!(rep["coords"], serde_json::json!(["lh", "t", "vh"]));
    assert_eq!(rep["conventions"], "CF-1.11");
}
