//! `workloop analyze`: measured work loops from CSV and DMC `.ddf` files (written here, by
//! the tests), cycle selection, work against the exact sinusoid value, and every malformed
//! file as exit 2 with one line.

use std::f64::consts::PI;
use std::path::Path;
use std::process::Output;

mod common;
use common::{repo, run, text};
use workloop::lab::analysis::{analyze, length_maxima, loop_work, AnalysisOptions, CycleBy};
use workloop::lab::read::{read_recording, ReadOptions};

/// `l = L + X sin(ωt)`, `F = F̄ + A sin(ωt + φ)`: the exact work per cycle, `-π A X sin φ`.
fn exact_work(a: f64, x: f64, phi: f64) -> f64 {
    -PI * a * x * phi.sin()
}

/// One period sampled `n` times (and the closing sample), starting at phase `phase0`.
fn sampled(n: usize, phi: f64, phase0: f64) -> (Vec<f64>, Vec<f64>) {
    let (l, x, fbar, a) = (0.01, 0.0005, 0.2, 0.1);
    (0..=n)
        .map(|k| {
            let th = phase0 + 2.0 * PI * k as f64 / n as f64;
            (l + x * th.sin(), fbar + a * (th + phi).sin())
        })
        .unzip()
}

#[test]
fn sinusoid_work_is_minus_pi_a_x_sin_phi_with_second_order_error() {
    let (x, a) = (0.0005, 0.1);
    eprintln!("samples/cycle  phi      W exact        rel error      (1 - sin θ/θ)");
    for &phi in &[
        -PI / 2.0,
        -PI / 4.0,
        -0.3,
        0.3,
        PI / 3.0,
        PI / 2.0,
        2.5,
        -2.5,
    ] {
        let w = exact_work(a, x, phi);
        // The sign: positive when the force lags the length (phi < 0).
        assert_eq!(w > 0.0, phi.sin() < 0.0);
        let mut last_err = f64::NAN;
        for &n in &[25usize, 50, 100, 200, 400, 800, 1600] {
            let (l, f) = sampled(n, phi, 0.37);
            let got = loop_work(&l, &f);
            assert_eq!(got > 0.0, w > 0.0, "sign at phi {phi}, n {n}");
            // The trapezoid in l on the sampled polygon: exactly W sin(θ)/θ, θ = 2π/n.
            let th = 2.0 * PI / n as f64;
            let predicted = w * th.sin() / th;
            assert!(
                ((got - predicted) / w).abs() < 1e-12,
                "phi {phi} n {n}: {got} vs {predicted}"
            );
            let err = ((got - w) / w).abs();
            if phi == -PI / 2.0 {
                eprintln!(
                    "{n:>13}  {phi:+.3}  {w:.6e}  {err:.3e}      {:.3e}",
                    1.0 - th.sin() / th
                );
            }
            if last_err.is_finite() {
                let ratio = last_err / err;
                assert!((3.9..4.1).contains(&ratio), "order: ratio {ratio}");
            }
            last_err = err;
        }
    }
}

#[test]
fn a_counter_clockwise_loop_has_positive_work() {
    // l = cos, F = sin runs counter-clockwise in (l, F): area π r².
    let n = 4000;
    let (l, f): (Vec<f64>, Vec<f64>) = (0..=n)
        .map(|k| {
            let th = 2.0 * PI * k as f64 / n as f64;
            (2.0 * th.cos(), 2.0 * th.sin())
        })
        .unzip();
    let w = loop_work(&l, &f);
    assert!((w - 4.0 * PI).abs() < 1e-5 * 4.0 * PI, "{w}");
    let lr: Vec<f64> = l.iter().rev().copied().collect();
    let fr: Vec<f64> = f.iter().rev().copied().collect();
    assert!((loop_work(&lr, &fr) + w).abs() < 1e-12);
}

/// A CSV of the sinusoid with `fs` samples per second, frequency `freq`, over `cycles`
/// periods, in mm and mN, with a stimulus on from 30% to 34% of each period.
fn sine_csv(fs: f64, freq: f64, cycles: f64, phi: f64, header: &str) -> String {
    let mut s = format!("{header}\n");
    let n = (fs * cycles / freq).round() as usize;
    for k in 0..=n {
        let t = k as f64 / fs;
        let th = 2.0 * PI * freq * t;
        let l = 10.0 + 0.5 * th.sin();
        let f = 150.0 + 100.0 * (th + phi).sin();
        // The phase in whole samples, so that onsets are exactly one period apart.
        let per = (fs / freq).round() as usize;
        let stim = u8::from((30 * per..34 * per).contains(&(100 * (k % per))));
        s += &format!("{t:.9},{l:.9},{f:.9},{stim}\n");
    }
    s
}

/// The shipped example, `examples/lab/sine-loop.csv`: 4 Hz, 1 kHz, 1 s, L = 10 mm,
/// X = 0.5 mm, F = 150 + 100 sin(ωt - π/3) mN, a 10 ms stimulus from 30% of each period.
fn example_csv() -> String {
    let mut s = String::from(
        "# workloop analyze example: l = 10 + 0.5 sin(2 pi 4 t) mm, F = 150 + 100 sin(2 pi 4 t - pi/3) mN,\n\
         # stim 1 from 30% to 34% of each 250 ms period; written by tests/analyze.rs (example_csv)\n\
         time_s,length_mm,force_mN,stim\n",
    );
    for k in 0..=1000usize {
        let t = k as f64 / 1000.0;
        let th = 2.0 * PI * 4.0 * t;
        let l = 10.0 + 0.5 * th.sin();
        let f = 150.0 + 100.0 * (th - PI / 3.0).sin();
        let stim = u8::from((300..340).contains(&((k % 250) * 1000 / 250)));
        s += &format!("{t:.3},{l:.6},{f:.4},{stim}\n");
    }
    s
}

#[test]
fn the_shipped_example_is_reproducible() {
    let path = repo("examples/lab/sine-loop.csv");
    let want = example_csv();
    if std::env::var_os("WORKLOOP_REGENERATE").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).expect("examples/lab/sine-loop.csv");
    assert!(
        have == want,
        "examples/lab/sine-loop.csv differs from example_csv(); run with WORKLOOP_REGENERATE=1"
    );
}

fn json(out: &Output) -> serde_json::Value {
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn works(v: &serde_json::Value) -> Vec<f64> {
    v["cycles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["work"].as_f64().unwrap())
        .collect()
}

#[test]
fn csv_named_indexed_columns_and_units() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let phi = -PI / 2.0;
    // 4 Hz at 2 kHz: 500 samples a period; 3 periods give 2 complete cycles by length.
    std::fs::write(
        d.join("named.csv"),
        sine_csv(2000.0, 4.0, 3.0, phi, "time_s,length_mm,force_mN,stim"),
    )
    .unwrap();
    let named = json(&run(d, &["analyze", "named.csv", "--json"]));
    let w = exact_work(0.1, 0.0005, phi);
    let th = 2.0 * PI / 500.0;
    assert_eq!(works(&named).len(), 2);
    for got in works(&named) {
        assert!(((got - w * th.sin() / th) / w).abs() < 1e-7, "{got} vs {w}");
    }
    let c0 = &named["cycles"][0];
    assert!((c0["duration"].as_f64().unwrap() - 0.25).abs() < 1e-12);
    assert!((c0["start"].as_f64().unwrap() - 0.0625).abs() < 1e-12);
    assert!((c0["peak_force"].as_f64().unwrap() - 0.25).abs() < 1e-9);
    let strain = c0["strain"].as_f64().unwrap();
    assert!((strain - 0.05).abs() < 1e-6, "strain {strain}");
    let p = c0["net_power"].as_f64().unwrap();
    assert!((p - c0["work"].as_f64().unwrap() / 0.25).abs() < 1e-15);

    // Indexed columns in another order, units by flags, in m and N.
    let mut s = String::from("F,x,when\n");
    for line in sine_csv(2000.0, 4.0, 3.0, phi, "h").lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        s += &format!("{:.12},{:.12},{}\n", v[2] / 1000.0, v[1] / 1000.0, v[0]);
    }
    std::fs::write(d.join("indexed.csv"), s).unwrap();
    let indexed = json(&run(
        d,
        &[
            "analyze",
            "indexed.csv",
            "--time",
            "3",
            "--length",
            "2",
            "--force",
            "1",
            "--time-units",
            "s",
            "--length-units",
            "m",
            "--force-units",
            "N",
            "--json",
        ],
    ));
    for (a, b) in works(&named).iter().zip(works(&indexed)) {
        assert!(((a - b) / a).abs() < 1e-8, "{a} vs {b}");
    }
    assert_eq!(indexed["columns"]["length"]["name"], "x");
    assert_eq!(indexed["columns"]["length"]["unit"], "m");

    // A named column whose unit is in brackets; --l0 with a unit.
    let s = sine_csv(2000.0, 4.0, 3.0, phi, "header");
    // Times in ms: multiply the first field by 1000.
    let mut ms = String::from("t (ms),len [mm],force (mN),stim\n");
    for line in s.lines().skip(1) {
        let (t, rest) = line.split_once(',').unwrap();
        ms += &format!("{},{rest}\n", t.parse::<f64>().unwrap() * 1000.0);
    }
    std::fs::write(d.join("ms.csv"), ms).unwrap();
    let v = json(&run(
        d,
        &[
            "analyze", "ms.csv", "--length", "len", "--l0", "12.5mm", "--json",
        ],
    ));
    assert!((v["cycles"][0]["duration"].as_f64().unwrap() - 0.25).abs() < 1e-9);
    assert!((v["cycles"][0]["strain"].as_f64().unwrap() - 0.5 / 12.5).abs() < 1e-9);
    assert!((v["l0"].as_f64().unwrap() - 0.0125).abs() < 1e-15);
    assert_eq!(v["input_units"], "time=ms length=mm force=mN");
}

#[test]
fn cycles_by_length_and_by_stim_and_the_json_shape() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("s.csv"),
        sine_csv(
            1000.0,
            4.0,
            4.0,
            -PI / 3.0,
            "time_s,length_mm,force_mN,stim",
        ),
    )
    .unwrap();
    let by_length = json(&run(d, &["analyze", "s.csv", "--json"]));
    let by_stim = json(&run(
        d,
        &["analyze", "s.csv", "--cycles-by", "stim", "--json"],
    ));
    assert_eq!(by_length["cycles_by"], "length");
    assert_eq!(by_stim["cycles_by"], "stim");
    // Maxima at 0.0625 + k/4 (4 of them in 1 s): 3 cycles; onsets at 0.3 k-periods + ...: 4
    // onsets at 0.075 + k/4, 3 cycles.
    let starts = |v: &serde_json::Value| -> Vec<f64> {
        v["cycles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["start"].as_f64().unwrap())
            .collect()
    };
    let sl = starts(&by_length);
    let ss = starts(&by_stim);
    assert_eq!(sl.len(), 3, "{sl:?}");
    assert_eq!(ss.len(), 3, "{ss:?}");
    for k in 0..3 {
        assert!(
            (sl[k] - (0.0625 + 0.25 * k as f64)).abs() <= 0.0005 + 1e-12,
            "{sl:?}"
        );
        assert!(
            (ss[k] - (0.075 + 0.25 * k as f64)).abs() <= 0.001 + 1e-12,
            "{ss:?}"
        );
    }
    // Same loop, another starting point: the same work to the sampling accuracy.
    let w = exact_work(0.1, 0.0005, -PI / 3.0);
    for x in works(&by_length).iter().chain(&works(&by_stim)) {
        assert!(((x - w) / w).abs() < 1e-3, "{x} vs {w}");
    }
    // The JSON shape.
    for key in [
        "file",
        "format",
        "cycles_by",
        "samples",
        "columns",
        "units",
        "input_units",
        "sign_convention",
        "mean_work",
        "mean_net_power",
        "cycles",
    ] {
        assert!(by_length.get(key).is_some(), "missing {key}");
    }
    assert_eq!(by_length["file"], "s.csv");
    assert_eq!(by_length["format"], "csv");
    assert_eq!(by_length["units"]["work"], "J");
    assert_eq!(by_length["units"]["net_power"], "W");
    let c = &by_length["cycles"][1];
    for key in [
        "index",
        "start",
        "end",
        "duration",
        "work",
        "net_power",
        "strain",
        "length_amplitude",
        "mean_length",
        "peak_force",
        "stim_onset",
        "first_sample",
        "last_sample",
    ] {
        assert!(c.get(key).is_some(), "cycle lacks {key}");
    }
    assert_eq!(c["index"], 1);
    let onset = c["stim_onset"].as_f64().unwrap();
    assert!((onset - 0.325).abs() <= 0.001 + 1e-12, "{onset}");
    // The text table: a header and one row per cycle, plus the mean.
    let out = run(d, &["analyze", "s.csv"]);
    assert_eq!(out.status.code(), Some(0));
    let t = text(&out.stdout);
    assert!(t.contains("3 cycles by length"), "{t}");
    assert_eq!(
        t.lines()
            .filter(|l| l.trim_start().starts_with("mean"))
            .count(),
        1
    );
}

/// A DMC data file of the sinusoid: length on AI0 (mm, scale 2 mm/V, offset 0.1 V), force
/// on AI1 (mN, scale 500 mN/V, offset -0.05 V), a stimulus column; `n` samples at `fs`.
fn ddf_text(fs: f64, n: usize, calibration: bool) -> String {
    let mut s = String::from("DMCv5.3 Data File\n");
    s += &format!("Sample Frequency (Hz): {fs}\nReference Area: NaN sq. mm\n");
    if calibration {
        s += "Calibration Data:\n\
              Channel\tAI0\tAI1\tAI2\tAO0\n\
              Units\tmm\tmN\tTTL\tmm\n\
              Scale (units/V)\t2.000000\t500.000000\t0.200000\t1.000000\n\
              Offset (volts)\t0.100000\t-0.050000\t0.000000\t0.000000\n\
              TADs\t0.000000\t0.000000\t0.000000\t0.000000\n";
    }
    s += "Test Comments:\n\n\nProtocol Array:\n\n\
          0.000000\tStimulus-Train\tStimulator\t.012, 300, 0.2, 4, 28\t\n\
          0.010000\tSine Wave\tLength Out\t4,1,4\t\n\n\n\
          Test Data in Volts:\n\nSample\tAI0\tAI1\tAI2\tAO0\tStim\n";
    for k in 0..n {
        let th = 2.0 * PI * 4.0 * k as f64 / fs;
        let l_mm = 0.5 * th.sin(); // lever position
        let f_mn = 150.0 + 100.0 * (th - PI / 2.0).sin();
        // Volts such that (v + offset) * scale is the value.
        let v_l = l_mm / 2.0 - 0.1;
        let v_f = f_mn / 500.0 + 0.05;
        let stim = u8::from(((k as f64 / fs * 4.0).fract()) < 0.02);
        s += &format!("{k}\t{v_l:.8}\t{v_f:.8}\t0.000100\t0.000000\t{stim}\n");
    }
    s
}

#[test]
fn ddf_volts_are_rescaled_with_offset_and_scale() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("loop.ddf"), ddf_text(1000.0, 1001, true)).unwrap();
    let rec = read_recording(&d.join("loop.ddf"), &ReadOptions::default()).unwrap();
    assert_eq!(rec.t.len(), 1001);
    assert!((rec.t[250] - 0.25).abs() < 1e-15);
    // (v + offset) * scale, mm -> m and mN -> N.
    let th = 2.0 * PI * 4.0 * 0.1;
    assert!(
        (rec.length[100] - 0.5e-3 * th.sin()).abs() < 1e-10,
        "{}",
        rec.length[100]
    );
    let f = (150.0 + 100.0 * (th - PI / 2.0).sin()) * 1e-3;
    assert!(
        (rec.force[100] - f).abs() < 1e-8,
        "{} vs {f}",
        rec.force[100]
    );
    assert!(rec.protocol.contains("Sine Wave"));
    let a = analyze(
        &rec,
        &AnalysisOptions {
            cycles_by: CycleBy::Length,
            l0: None,
        },
    )
    .unwrap();
    assert_eq!(a.cycles.len(), 3);
    let w = exact_work(0.1, 0.0005, -PI / 2.0);
    for c in &a.cycles {
        assert!(((c.work - w) / w).abs() < 1e-3, "{} vs {w}", c.work);
        assert_eq!(c.strain, None, "a DDF position has no strain without L0");
    }
    // By the CLI: by stim, with L0, and a CSV of the same values agrees.
    let v = json(&run(
        d,
        &[
            "analyze",
            "loop.ddf",
            "--cycles-by",
            "stim",
            "--l0",
            "10mm",
            "--json",
        ],
    ));
    assert_eq!(v["format"], "ddf");
    assert_eq!(v["columns"]["length"]["name"], "AI0");
    assert_eq!(v["input_units"], "time=s length=mm force=mN");
    assert_eq!(v["cycles"].as_array().unwrap().len(), 3);
    let s = v["cycles"][0]["strain"].as_f64().unwrap();
    assert!((s - 0.05).abs() < 1e-4, "{s}");
    // Another channel by index, its calibration used (AO0 is 1 mm/V, offset 0: 0.1 um).
    let out = run(d, &["analyze", "loop.ddf", "--length", "5", "--json"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a constant channel has no cycles"
    );
    assert!(text(&out.stderr).contains("no complete cycle"));
    // Maxima helper on the recording.
    assert_eq!(length_maxima(&rec.length).len(), 4);
}

#[test]
fn hdf5_output_has_cycles_series_units_and_dimension_scales() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("s.csv"),
        sine_csv(
            1000.0,
            4.0,
            4.0,
            -PI / 3.0,
            "time_s,length_mm,force_mN,stim",
        ),
    )
    .unwrap();
    let v = json(&run(
        d,
        &[
            "analyze",
            "s.csv",
            "-o",
            "out.h5",
            "--figure",
            "loops.svg",
            "--json",
        ],
    ));
    assert!(d.join("out.h5").is_file());
    assert!(d.join("loops.svg").is_file() && d.join("loops.png").is_file());
    assert!(std::fs::read(d.join("loops.pdf"))
        .unwrap()
        .starts_with(b"%PDF-"));
    let py = r#"
import sys, json, h5py
f = h5py.File(sys.argv[1], "r")
c = f["cycles"]
s = f["series"]
def dims(ds):
    return [f[r[0]].name for r in ds.attrs["DIMENSION_LIST"]] if "DIMENSION_LIST" in ds.attrs else []
print(json.dumps({
  "conventions": f.attrs["Conventions"],
  "cycles_by": f.attrs["cycles_by"],
  "input_units": f.attrs["input_units"],
  "work": c["work"][()].tolist(),
  "work_units": c["work"].attrs["units"],
  "work_dims": dims(c["work"]),
  "cycle_class": c["cycle"].attrs["CLASS"].decode(),
  "n": int(s["t"].shape[0]),
  "length_units": s["length"].attrs["units"],
  "length_max": float(s["length"][()].max()),
  "force_dims": dims(s["force"]),
  "stim_sum": float(s["stim"][()].sum()),
  "names": sorted(c.keys()),
}))
"#;
    let out = std::process::Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(py)
        .arg(d.join("out.h5"))
        .output()
        .expect("python3");
    assert!(out.status.success(), "python: {}", text(&out.stderr));
    let h: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(h["conventions"], "CF-1.11");
    assert_eq!(h["cycles_by"], "length");
    assert_eq!(h["input_units"], "time=s length=mm force=mN");
    assert_eq!(h["work_units"], "J");
    assert_eq!(h["work_dims"], serde_json::json!(["/cycles/cycle"]));
    assert_eq!(h["force_dims"], serde_json::json!(["/series/t"]));
    assert_eq!(h["cycle_class"], "DIMENSION_SCALE");
    assert_eq!(h["n"], 1001);
    assert_eq!(h["length_units"], "m");
    assert!((h["length_max"].as_f64().unwrap() - 0.0105).abs() < 1e-7);
    assert!(h["stim_sum"].as_f64().unwrap() > 0.0);
    let hw: Vec<f64> = h["work"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(hw, works(&v));
    for name in [
        "duration",
        "net_power",
        "peak_force",
        "start",
        "strain",
        "work",
    ] {
        assert!(
            h["names"].as_array().unwrap().iter().any(|n| n == name),
            "{name}"
        );
    }
    // An existing output is refused (exit 2) without --overwrite, and replaced with it.
    let again = run(d, &["analyze", "s.csv", "-o", "out.h5"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        text(&again.stderr).contains("--overwrite"),
        "{}",
        text(&again.stderr)
    );
    let forced = run(d, &["analyze", "s.csv", "-o", "out.h5", "--overwrite"]);
    assert_eq!(forced.status.code(), Some(0));
}

/// Exit 2, one stderr line naming the file with every needle, no panic, no output left.
fn assert_refused(d: &Path, args: &[&str], needles: &[&str]) {
    let mut all = vec!["analyze"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", "never.h5"]);
    let out = run(d, &all);
    let err = text(&out.stderr);
    eprintln!("{}", err.trim_end());
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("workloop: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(text(&out.stdout).trim().is_empty());
    let left: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("never"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn malformed_files_exit_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = sine_csv(1000.0, 4.0, 3.0, -1.0, "time_s,length_mm,force_mN,stim");
    let w = |name: &str, s: &str| std::fs::write(d.join(name), s).unwrap();

    w("nocol.csv", &good.replace("force_mN", "tension_mN"));
    assert_refused(
        d,
        &["nocol.csv"],
        &["nocol.csv", "no force column", "--force"],
    );
    assert_refused(
        d,
        &["nocol.csv", "--force", "grip"],
        &["--force grip", "no such column"],
    );
    assert_refused(d, &["nocol.csv", "--force", "9"], &["--force 9", "1 to 4"]);

    // Line 5 of the file is the 4th data row.
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines[4] = "0.003,abc,150,0".into();
    w("cell.csv", &(lines.join("\n") + "\n"));
    assert_refused(
        d,
        &["cell.csv"],
        &["cell.csv", "line 5", "`length_mm`", "`abc` is not a number"],
    );
    let mut short = lines.clone();
    short[4] = "0.003,10.0".into();
    w("fields.csv", &(short.join("\n") + "\n"));
    assert_refused(d, &["fields.csv"], &["line 5", "2 fields", "header has 4"]);

    w("nounit.csv", &good.replace("length_mm", "length"));
    assert_refused(
        d,
        &["nounit.csv"],
        &["`length` states no unit", "--length-units"],
    );
    assert_refused(
        d,
        &["cell.csv", "--length-units", "furlong"],
        &["--length-units", "`furlong`", "m, cm, mm, um"],
    );
    assert_refused(
        d,
        &["nocol.csv", "--force", "tension", "--force-units", "N"],
        &["`mN`", "--force-units", "`N`"],
    );

    let mut back = good.lines().map(str::to_string).collect::<Vec<_>>();
    back[10] = back[8].clone();
    w("time.csv", &(back.join("\n") + "\n"));
    assert_refused(d, &["time.csv"], &["line 11", "does not increase"]);

    // Zero cycles: a ramp.
    let mut ramp = String::from("time_s,length_mm,force_mN\n");
    for k in 0..100 {
        ramp += &format!("{},{},{}\n", k as f64 * 0.01, 10.0 + k as f64 * 0.01, 100);
    }
    w("ramp.csv", &ramp);
    assert_refused(
        d,
        &["ramp.csv"],
        &["ramp.csv", "no complete cycle found by length"],
    );
    w("nostim.csv", &ramp);
    assert_refused(
        d,
        &["nostim.csv", "--cycles-by", "stim"],
        &["needs a stimulus column"],
    );
    w("empty.csv", "");
    assert_refused(d, &["empty.csv"], &["empty.csv", "no header row"]);
    assert_refused(d, &["missing.csv"], &["missing.csv", "cannot read"]);
    assert_refused(d, &["ramp.csv", "--l0=-3mm"], &["--l0", "positive length"]);

    // DDF: truncated mid-row, no data section, no calibration, not a DMC file, a bad cell.
    let ddf = ddf_text(1000.0, 600, true);
    let cut = ddf.rfind("\t0.000100").unwrap();
    w("cut.ddf", &ddf[..cut]);
    assert_refused(d, &["cut.ddf"], &["cut.ddf", "3 fields", "truncated"]);
    let head = &ddf[..ddf.find("Test Data").unwrap()];
    w("nodata.ddf", head);
    assert_refused(
        d,
        &["nodata.ddf"],
        &["nodata.ddf", "no `Test Data in Volts` section"],
    );
    w("nocal.ddf", &ddf_text(1000.0, 600, false));
    assert_refused(
        d,
        &["nocal.ddf"],
        &["nocal.ddf", "no `Calibration Data` section"],
    );
    w("noscale.ddf", &ddf.replace("Scale (units/V)", "Gain"));
    assert_refused(d, &["noscale.ddf"], &["no `Scale (units/V)` row"]);
    w("notdmc.ddf", &ddf.replacen("DMCv5.3 Data File", "hello", 1));
    assert_refused(d, &["notdmc.ddf"], &["line 1", "DMC data file"]);
    let bad = ddf.replacen("\n10\t", "\n10\tx", 1);
    w("cell.ddf", &bad);
    let at = bad[..bad.find("\n10\tx").unwrap()].lines().count() + 1;
    assert_refused(
        d,
        &["cell.ddf"],
        &[&format!("line {at}"), "`AI0`", "is not a number"],
    );
    assert_refused(
        d,
        &["cut.ddf", "--force", "AI7"],
        &["--force AI7", "no such column"],
    );
    assert_refused(
        d,
        &["cut.ddf", "--force", "AI2", "--force-units", "mN"],
        &["`TTL`", "--force-units"],
    );
    assert_refused(d, &["cut.ddf", "--time", "1"], &["--time", "for CSV"]);
    w("fs.ddf", &ddf.replace("(Hz): 1000", "(Hz): fast"));
    assert_refused(d, &["fs.ddf"], &["line 2", "sample frequency `fast`"]);
}

#[test]
fn the_readme_example_runs() {
    let out = run(
        &repo(""),
        &["analyze", "examples/lab/sine-loop.csv", "--json"],
    );
    let v = json(&out);
    assert_eq!(v["cycles"].as_array().unwrap().len(), 3);
    let w = exact_work(0.1, 0.0005, -PI / 3.0);
    for x in works(&v) {
        assert!(((x - w) / w).abs() < 1e-3, "{x} vs {w}");
    }
}

#[test]
fn ddf_values_that_overflow_in_the_rescaling_are_refused() {
    // Every number in the file is finite, but (volts + offset) * scale, or sample / frequency,
    // is not: the reader returned infinite forces and times (the lab_read fuzz target's
    // class: what a reader returns is finite). One line naming the line and the channel.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = ddf_text(1000.0, 101, true);
    let huge = good
        .replace("500.000000\t0.200000", "1e308\t0.200000")
        .replace("-0.050000\t0.000000", "1e308\t0.000000");
    assert_ne!(huge, good);
    std::fs::write(d.join("huge.ddf"), &huge).unwrap();
    let e = read_recording(&d.join("huge.ddf"), &ReadOptions::default())
        .unwrap_err()
        .render();
    assert!(
        e.contains("huge.ddf") && e.contains("channel `AI1`") && e.contains("not a finite value"),
        "{e}"
    );
    let o = run(d, &["analyze", "huge.ddf", "--l0", "10"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_eq!(text(&o.stderr).lines().count(), 1, "{}", text(&o.stderr));
    // A frequency so small that the third sample's time overflows (0, 1e308, inf).
    let tiny = ddf_text(1000.0, 3, true).replace(
        "Sample Frequency (Hz): 1000",
        "Sample Frequency (Hz): 1e-308",
    );
    std::fs::write(d.join("tiny.ddf"), &tiny).unwrap();
    let e = read_recording(&d.join("tiny.ddf"), &ReadOptions::default())
        .unwrap_err()
        .render();
    assert!(e.contains("not a finite time"), "{e}");
}
