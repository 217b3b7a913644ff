//! `workloop reference`, `workloop compare` and `simulate` with shooting and gradients, through
//! the real binary.

use std::path::{Path, PathBuf};
use workloop::config::LoadedConfig;
use workloop::io::reference_h5::read_reference;
use workloop::reference::ladder::rung_settings;
use workloop::sim::period_map::trajectory;

mod common;
use common::{example, run, text};

const TIMES: &str = "0,0.05,0.1,0.25,0.5,0.75,1,1.3,1.5,2,2.5";

fn make_reference(dir: &Path) -> PathBuf {
    let ex = example();
    let o = run(
        dir,
        &[
            "reference",
            ex.to_str().unwrap(),
            "-o",
            "ref.h5",
            "--times",
            TIMES,
            "--rtols",
            "1e-7,1e-8,1e-9,1e-10",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("P*") && out.contains("correct digits"),
        "{out}"
    );
    dir.join("ref.h5")
}

fn write_csv(path: &Path, t: &[f64], cols: &[Vec<f64>]) {
    let mut s = String::from("# test integrator\nt,a,x,xdot,extra\n");
    for k in 0..t.len() {
        s += &format!(
            "{:e},{:e},{:e},{:e},1\n",
            t[k], cols[0][k], cols[1][k], cols[2][k]
        );
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn reference_then_compare_csv_and_hdf5() {
    let dir = tempfile::tempdir().unwrap();
    let refp = make_reference(dir.path());
    let r = read_reference(&refp).unwrap();
    assert_eq!(r.names, ["a", "x", "xdot"]);
    assert_eq!(r.t.len(), 11);
    assert!(r.error.iter().all(|e| e.unwrap() < 1e-7));
    // The file states its methods and certificate, and holds the Runge-Kutta ladders.
    {
        let f = hdf5::File::open(&refp).unwrap();
        let read = |name: &str| {
            f.attr(name)
                .unwrap()
                .read_scalar::<hdf5::types::VarLenUnicode>()
                .unwrap()
                .to_string()
        };
        assert!(read("methods").contains("Dormand-Prince 8(5,3)"));
        let cert = read("certificate");
        assert_eq!(cert.lines().count(), 16, "{cert}");
        assert!(cert.lines().all(|l| l.ends_with(": agrees")), "{cert}");
        for g in ["ladder_rk8", "ladder_rk6"] {
            assert_eq!(
                f.dataset(&format!("{g}/rtol"))
                    .unwrap()
                    .read_raw::<f64>()
                    .unwrap()
                    .len(),
                6
            );
        }
    }
    // The file's series is the certified one (the order-8 Runge-Kutta rung's), bit for bit.
    {
        let lc = LoadedConfig::from_file(&example(), &[]).unwrap();
        let model = lc.build_root().unwrap();
        let times: Vec<f64> = TIMES.split(',').map(|t| t.parse().unwrap()).collect();
        let lib = workloop::reference::ladder::reference(
            &model,
            &lc.settings(&model),
            &[1e-7, 1e-8, 1e-9, 1e-10],
            &times,
        )
        .unwrap();
        let tight = &lib.rk8_rungs.last().unwrap().series;
        for (i, col) in r.columns.iter().enumerate() {
            let want: Vec<f64> = tight.iter().map(|y| y[i]).collect();
            assert_eq!(col, &want, "{}", r.names[i]);
        }
    }

    // Against itself (HDF5): zero.
    let o = run(dir.path(), &["compare", "ref.h5", "ref.h5", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for c in v.as_array().unwrap() {
        assert_eq!(c["max_abs"].as_f64().unwrap(), 0.0);
    }

    // A perturbed copy (CSV): exactly the perturbation.
    let mut cols = r.columns.clone();
    cols[0][3] += 1e-3;
    write_csv(&dir.path().join("other.csv"), &r.t, &cols);
    let o = run(dir.path(), &["compare", "ref.h5", "other.csv", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let a = &v[0];
    assert_eq!(a["name"], "a");
    assert!((a["max_abs"].as_f64().unwrap() - 1e-3).abs() < 1e-12);
    assert_eq!(a["t_max"].as_f64().unwrap(), r.t[3]);
    assert!((a["rms"].as_f64().unwrap() - 1e-3 / (11f64).sqrt()).abs() < 1e-12);
    assert!(v[1]["max_abs"].as_f64().unwrap() < 1e-15);

    // A known offset to a whole state (x by 3e-7 m at every time): max and RMS errors are the
    // offset (to the rounding of x + offset), the other states' errors zero.
    let offset = 3e-7;
    let mut cols = r.columns.clone();
    cols[1].iter_mut().for_each(|x| *x += offset);
    write_csv(&dir.path().join("offset.csv"), &r.t, &cols);
    let o = run(dir.path(), &["compare", "ref.h5", "offset.csv", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[1]["name"], "x");
    let ulp = f64::EPSILON * 0.03; // x is at most 0.027 m
    for key in ["max_abs", "rms"] {
        let e = v[1][key].as_f64().unwrap();
        assert!((e - offset).abs() <= ulp, "x {key}: {e:e} vs {offset:e}");
    }
    let max_x = r.columns[1].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let max_rel = v[1]["max_rel"].as_f64().unwrap();
    assert!(
        (max_rel - offset / max_x).abs() <= 2.0 * ulp / max_x,
        "{max_rel:e}"
    );
    for i in [0, 2] {
        assert_eq!(v[i]["max_abs"].as_f64().unwrap(), 0.0, "{}", v[i]["name"]);
    }
    // Digits that agree: 3e-7 of max |x| = 0.027 is 1.1e-5 relative, 4 digits; the exact
    // columns agree to the reference's own certified digits.
    assert_eq!(v[1]["digits"], 4);
    assert_eq!(v[1]["digits_at_reference_limit"], false);
    for i in [0, 2] {
        assert_eq!(v[i]["digits_at_reference_limit"], true, "{}", v[i]["name"]);
    }

    // A looser integrator: its error is resolved by the reference.
    let lc = LoadedConfig::from_file(&example(), &[]).unwrap();
    let model = lc.build_root().unwrap();
    let loose = rung_settings(&model, &lc.settings(&model), 1e-5);
    let y = trajectory(&model, &loose, &[0.0, 0.02, 0.0], &r.t).unwrap();
    let y0 = workloop::model::Model::initial_state(&model);
    assert_eq!(y0, [0.0, 0.02, 0.0]);
    let cols: Vec<Vec<f64>> = (0..3).map(|i| y.iter().map(|s| s[i]).collect()).collect();
    write_csv(&dir.path().join("loose.csv"), &r.t, &cols);
    let o = run(dir.path(), &["compare", "ref.h5", "loose.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("max abs error") && out.lines().count() == 4,
        "{out}"
    );
    // Its errors, as compare reports them, are the differences computed here.
    let o = run(dir.path(), &["compare", "ref.h5", "loose.csv", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for i in 0..3 {
        let d: Vec<f64> = (0..r.t.len())
            .map(|k| (cols[i][k] - r.columns[i][k]).abs())
            .collect();
        let max = d.iter().copied().fold(0.0, f64::max);
        let rms = (d.iter().map(|e| e * e).sum::<f64>() / d.len() as f64).sqrt();
        let (got_max, got_rms) = (
            v[i]["max_abs"].as_f64().unwrap(),
            v[i]["rms"].as_f64().unwrap(),
        );
        eprintln!(
            "rtol 1e-5 against the reference, {}: max {max:e}, rms {rms:e}",
            v[i]["name"]
        );
        assert!(max > 0.0, "{}", v[i]["name"]);
        // To an ulp: serde_json's default float parser is not correctly rounded.
        assert!(
            (got_max - max).abs() <= 2.0 * f64::EPSILON * max,
            "{}: {got_max:e} vs {max:e}",
            v[i]["name"]
        );
        assert!(
            (got_rms - rms).abs() <= 1e-12 * rms,
            "{}: {got_rms:e} vs {rms:e}",
            v[i]["name"]
        );
    }

    // Wrong times are refused, naming the first mismatch.
    let mut t = r.t.clone();
    t[5] += 0.01;
    write_csv(&dir.path().join("bad.csv"), &t, &r.columns);
    let o = run(dir.path(), &["compare", "ref.h5", "bad.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("time 5"), "{}", text(&o.stderr));
}

/// The README's reference for the shipped example: P* = 6.828146755177174e1 W/kg +- 9.2e-13
/// (13 correct digits) and the work 4.547666204943889e-5 J +- 6.1e-19 (13 digits), from the
/// order-8 Runge-Kutta ladder checked by the order-6 one and CVODES. Values to 1e-13 relative
/// (the last digits of another build), the error bounds to their 2 digits. (The previous,
/// CVODES-only reference, 6.828146753011075e1 +- 6.6e-8, was off by 2.2e-8: within its bound.)
#[test]
fn reference_of_the_example_has_the_readmes_digits() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let o = run(dir.path(), &["reference", ex.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["converged"], true);
    for (key, value, error) in [
        ("p_star", 6.305269984055008e1, 9.6e-13),
        ("work", 4.199421050491178e-5, 6.4e-19),
    ] {
        let e = &v[key];
        let (got, err) = (e["value"].as_f64().unwrap(), e["error"].as_f64().unwrap());
        eprintln!(
            "reference {key}: {got:e} +- {err:e}, {} digits",
            e["digits"]
        );
        assert!(
            (got - value).abs() <= 1e-13 * value,
            "{key}: {got:e} vs {value:e}"
        );
        assert_eq!(
            format!("{err:.1e}"),
            format!("{error:.1e}"),
            "{key} error estimate"
        );
        assert_eq!(e["digits"], 13, "{key}");
    }
    // The certificate names the methods that agreed, and by how much.
    let agreement = v["agreement"].as_array().unwrap();
    assert_eq!(agreement.len(), 2 * (2 + 3 + 3));
    for a in agreement {
        assert_eq!(a["agrees"], true, "{a}");
    }
    assert_eq!(v["cvode_method"], "cvodes bdf");
}

#[test]
fn times_from_a_file_and_a_non_converging_ladder_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("times.txt"),
        "# output times\n0.3 0.1\n0.2, 0.6\n",
    )
    .unwrap();
    let ex = example();
    // Rungs too loose to be in the asymptotic regime: the differences do not shrink, which
    // the ladder must not certify.
    let o = run(
        dir.path(),
        &[
            "reference",
            ex.to_str().unwrap(),
            "-o",
            "r.h5",
            "--times",
            "times.txt",
            "--rtols",
            "1e-3,4e-4,1e-4",
        ],
    );
    assert_eq!(o.status.code(), Some(4), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("does not converge"),
        "{}",
        text(&o.stderr)
    );
    assert!(
        text(&o.stdout).contains("NOT CERTIFIED"),
        "{}",
        text(&o.stdout)
    );
    let r = read_reference(&dir.path().join("r.h5")).unwrap();
    assert_eq!(r.t, [0.1, 0.2, 0.3, 0.6]);
    let f = hdf5::File::open(dir.path().join("r.h5")).unwrap();
    assert_eq!(f.attr("converged").unwrap().read_scalar::<u8>().unwrap(), 0);
    // A ladder whose differences cannot measure an error is refused before any work: not
    // decreasing (tightest first, or equal rungs), or too few rungs.
    for rtols in [
        "1e-9,1e-7,1e-5",
        "1e-6,1e-6,1e-6",
        "1e-6,7e-7,1e-8",
        "1e-6,1e-7",
    ] {
        let o = run(
            dir.path(),
            &["reference", ex.to_str().unwrap(), "--rtols", rtols],
        );
        assert_eq!(o.status.code(), Some(2), "{rtols}: {}", text(&o.stderr));
        let err = text(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("workloop: --rtols: "), "{err}");
    }
}

#[test]
fn simulate_with_shooting_and_gradient() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let o = run(
        dir.path(),
        &[
            "simulate",
            ex.to_str().unwrap(),
            "--set",
            "solver.periodic=shooting",
            "--gradient",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["shooting"]["outcome"]["kind"], "converged");
    assert_eq!(v["shooting"]["stable"], true);
    assert_eq!(v["shooting"]["floquet"].as_array().unwrap().len(), 3);
    // The CLI's gradient is the library's, name by name, to the bit.
    let lc = workloop::config::LoadedConfig::from_file(&ex, &["solver.periodic=shooting".into()])
        .unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    let r = workloop::sim::simulate(&model, &settings).unwrap();
    let lib = workloop::sim::gradient::gradient(
        &model,
        &settings,
        &r.last().state_start,
        &lc.param_sens(&model),
    )
    .unwrap();
    let g = v["gradient"].as_object().unwrap();
    let names: Vec<&str> = lib.params.iter().map(|p| p.name).collect();
    assert_eq!(
        names,
        ["c1", "c2", "c3", "f_d", "duty", "u_max", "frequency"]
    );
    for (p, d) in lib.params.iter().zip(&lib.d_p_star) {
        assert_eq!(g[&format!("d_p_star_d_{}", p.name)].as_f64().unwrap(), *d);
    }
    let o = run(dir.path(), &["simulate", ex.to_str().unwrap(), "--json"]);
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (ps, pc) = (v["p_star"].as_f64().unwrap(), c["p_star"].as_f64().unwrap());
    assert!((ps - pc).abs() / pc < 1e-8, "{ps} vs {pc}");
    assert!(c.get("shooting").is_none());
}

/// Independent errors of OTHER against a reference, read with h5py: for each reference state,
/// OTHER's value at the same time (found by nearest time, within 1e-9 s), max |difference|,
/// its time and the RMS. A simulate file's states come from its `/whole_run`: `a` as stored,
/// x = l_tot - l_m and xdot = -v_m (the root model's definitions of l_m and v_m).
const INDEPENDENT_ERRORS: &str = r#"
import sys, json, h5py, numpy as np
ref = h5py.File(sys.argv[1], "r")["series"]
names = ref.attrs["names"].split()
t_ref = ref["t"][...]
f = h5py.File(sys.argv[2], "r")
if "whole_run" in f:
    g = f["whole_run"]
    l_tot = f["parameters/l_tot"][()]
    cols = {"a": g["a"][...], "x": l_tot - g["l_m"][...], "xdot": -g["v_m"][...]}
else:
    g = f["series"]
    cols = {n: g[n][...] for n in names}
t_o = g["t"][...]
idx = np.array([int(np.argmin(np.abs(t_o - t))) for t in t_ref])
assert np.max(np.abs(t_o[idx] - t_ref)) < 1e-9
out = []
for n in names:
    d = np.abs(cols[n][idx] - ref[n][...])
    k = int(np.argmax(d))
    out.append({"name": n, "max_abs": float(d[k]), "t_max": float(t_ref[k]),
                "rms": float(np.sqrt(np.mean(d * d)))})
print(json.dumps(out))
"#;

fn independent_errors(reference: &Path, other: &Path) -> serde_json::Value {
    let o = std::process::Command::new("/usr/bin/python3")
        .args(["-c", INDEPENDENT_ERRORS])
        .arg(reference)
        .arg(other)
        .output()
        .expect("python3 with h5py");
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn assert_same_errors(reported: &serde_json::Value, want: &serde_json::Value) {
    let (r, w) = (reported.as_array().unwrap(), want.as_array().unwrap());
    assert_eq!(r.len(), w.len(), "{reported} vs {want}");
    for (r, w) in r.iter().zip(w) {
        assert_eq!(r["name"], w["name"]);
        for key in ["max_abs", "rms"] {
            let (a, b) = (r[key].as_f64().unwrap(), w[key].as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-12 * b.abs(),
                "{} {key}: compare says {a:e}, h5py {b:e}",
                w["name"]
            );
        }
        assert!((r["t_max"].as_f64().unwrap() - w["t_max"].as_f64().unwrap()).abs() < 1e-12);
    }
}

/// `compare` reads workloop's own HDF5 outputs as OTHER: a `simulate -o` file (its whole run
/// from t = 0, the states recovered from l_m and v_m) and another reference file; its
/// errors are those computed with h5py here. A file without a usable series is refused in one
/// line, exit 2.
#[test]
fn compare_reads_simulate_and_reference_files() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let ex = ex.to_str().unwrap();
    let ok = |args: &[&str]| {
        let o = run(dir.path(), args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
        o
    };
    // The reference at its default times (3 cycles, 200 per cycle).
    ok(&["reference", ex, "-o", "ref.h5"]);
    // (a) A simulate run of the same config at rtol 1e-8, with its whole run stored.
    let sim = [
        "--set",
        "solver.rtol=1e-8",
        "--set",
        "solver.steady_tol=1e-6",
    ];
    let mut args = vec![
        "simulate",
        ex,
        "-o",
        "run.h5",
        "--set",
        "output.whole_run=true",
    ];
    args.extend(sim);
    ok(&args);
    let o = ok(&["compare", "ref.h5", "run.h5", "--json"]);
    let reported: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let want = independent_errors(&dir.path().join("ref.h5"), &dir.path().join("run.h5"));
    assert_same_errors(&reported, &want);
    let names: Vec<&str> = want
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["a", "x", "xdot"]);
    // rtol 1e-8 is that close: every state agrees to better than 1e-6 of its largest value,
    // and is not exact.
    for c in reported.as_array().unwrap() {
        let rel = c["max_rel"].as_f64().unwrap();
        assert!(rel > 1e-12 && rel < 1e-6, "{c}");
    }

    // (b) Another reference file (beta = 0.5): its /series against this one's.
    ok(&["reference", ex, "-o", "ref2.h5", "--set", "muscle.beta=0.5"]);
    let o = ok(&["compare", "ref.h5", "ref2.h5", "--json"]);
    let reported: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let want = independent_errors(&dir.path().join("ref.h5"), &dir.path().join("ref2.h5"));
    assert_same_errors(&reported, &want);
    assert!(want[0]["max_abs"].as_f64().unwrap() > 1e-3, "{want}");

    // (c) Files that name the time `time` (workloop's before it became `t`, and other tools'):
    // the same comparisons, both as the reference and as OTHER.
    for f in ["ref.h5", "ref2.h5"] {
        let old = format!("old-{f}");
        std::fs::copy(dir.path().join(f), dir.path().join(&old)).unwrap();
        let o = std::process::Command::new("/usr/bin/python3")
            .args([
                "-c",
                "import h5py, sys\nh5py.File(sys.argv[1], 'r+')['series'].move('t', 'time')",
            ])
            .arg(dir.path().join(&old))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let o = ok(&["compare", "old-ref.h5", "old-ref2.h5", "--json"]);
    let old: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_same_errors(&old, &want);

    // Refused in one line, exit 2: a simulate file with only its steady cycle (t from 4 s),
    // and a sweep file, which holds no time series at its root, in /series, /whole_run or
    // /steady_cycle.
    let mut args = vec!["simulate", ex, "-o", "steady.h5"];
    args.extend(sim);
    ok(&args);
    std::fs::write(
        dir.path().join("one.toml"),
        format!("base = {ex:?}\n[[axis]]\nkey = \"excitation.u_max\"\nvalues = [1.0]\n"),
    )
    .unwrap();
    ok(&["sweep", "one.toml", "-o", "sweep.h5", "--save-series"]);
    for (file, says) in [
        ("steady.h5", "output.whole_run = true"),
        ("sweep.h5", "no time series to compare"),
    ] {
        let o = run(dir.path(), &["compare", "ref.h5", file]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert_eq!(err.lines().count(), 1, "{file}: {err}");
        assert!(
            err.starts_with("workloop: ") && err.contains(file) && err.contains(says),
            "{err}"
        );
        assert!(o.stdout.is_empty(), "{file}");
    }
}
