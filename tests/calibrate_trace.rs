//! Fitting the model to a measured work loop (issue 16, item 4): a force trace of the
//! prescribed-length drive, made by the model at known muscle parameters (sigma0, tau_act,
//! eps0) and written as the lab's CSV, is fitted by `calibrate` from other values; the
//! parameters come back without noise, and within their standard errors with 1% noise.

use std::path::Path;
use workloop::config::LoadedConfig;
use workloop::fit::calibrate::{calibrate, Targets};

mod common;
use common::{run, text};

const TRUTH: [(&str, f64); 3] = [
    ("muscle.sigma0", 200_000.0),
    ("muscle.tau_act", 0.03),
    ("muscle.strain_rate_max", 8.0),
];

fn base() -> String {
    format!(
        "{}/examples/formulations/prescribed_length.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The steady cycle at TRUTH as the lab's CSV (time from the on-edge, length, force), with
/// force noise `noise(i)` in N.
/// The steady cycle's samples under `periodic` (the steady-state strategy; a fit recovers
/// the parameters to 1e-10 only with the strategy its own simulations use).
fn recorded_loop(noise: &dyn Fn(usize) -> f64, periodic: &str) -> String {
    let sets: Vec<String> = TRUTH
        .iter()
        .map(|(k, v)| format!("{k}={v:?}"))
        .chain([format!("solver.periodic={periodic:?}")])
        .collect();
    let lc = LoadedConfig::from_file(Path::new(&base()), &sets).unwrap();
    let model = lc.build_model().unwrap();
    let r = workloop::sim::simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    let s = &r.steady_series;
    let (l, f) = (s.column("l_m").unwrap(), s.column("F_m").unwrap());
    let t0 = r.last().t_start;
    let mut csv = String::from("time_s,length_m,force_N\n");
    // One cycle's samples (the last repeats the first one period later: left out).
    for i in 0..s.t.len() - 1 {
        csv += &format!(
            "{:.12},{:.12e},{:.12e}\n",
            s.t[i] - t0,
            l[i],
            f[i] + noise(i)
        );
    }
    csv
}

fn targets(dir: &Path, csv: &str) -> Targets {
    std::fs::write(dir.join("loop.csv"), csv).unwrap();
    let text = format!(
        "base = {:?}\n\
         [[parameter]]\nkey = \"muscle.sigma0\"\nbounds = [1e5, 4e5]\n\
         [[parameter]]\nkey = \"muscle.tau_act\"\nbounds = [0.005, 0.1]\n\
         [[parameter]]\nkey = \"muscle.strain_rate_max\"\nbounds = [2.0, 20.0]\n\
         [[target]]\nname = \"measured loop\"\ntrace = \"loop.csv\"\n",
        base()
    );
    Targets::from_text(&text, "loop-targets.toml", dir).unwrap()
}

#[test]
fn recovers_muscle_parameters_from_a_loop_it_made() {
    let dir = tempfile::tempdir().unwrap();
    let t = targets(dir.path(), &recorded_loop(&|_| 0.0, "accelerated"));
    // From the example's values (sigma0 225 kPa, tau_act 0.025 s, eps0 10 1/s).
    let c = calibrate(&t, 1, 60, 40, &|_, _| {}).unwrap();
    for ((k, v), got) in TRUTH.iter().zip(&c.theta) {
        let rel = (got / v - 1.0).abs();
        eprintln!("{k}: {got} (true {v}), relative error {rel:.1e}");
        assert!(rel <= 2e-10, "{k}: {got} against {v}"); // measured <= 6.4e-11
    }
    let tf = &c.traces[0];
    eprintln!(
        "r^2 1 - {:.1e}, {} iterations ({})",
        1.0 - tf.r_squared,
        c.iterations,
        c.stopped
    );
    assert!(1.0 - tf.r_squared <= 1e-12, "{}", tf.r_squared); // measured 0 (to double precision)
    assert!(c.identifiability.unidentifiable.is_empty());
    assert!(c.rms_log_error.is_nan()); // no value targets
}

/// The shipped example's loop: the steady cycle at TRUTH with noise of 1% of the peak force
/// (uniform, from a fixed linear congruential sequence, so sigma is amplitude / sqrt(3)).
/// The shipped example loop was made by plain cycling; its steady cycle differs from the
/// accelerated default's within steady_tol, more than the 1e-9 the file is held to.
const EXAMPLE_STRATEGY: &str = "cycling";

fn example_loop() -> (String, f64) {
    let clean = recorded_loop(&|_| 0.0, EXAMPLE_STRATEGY);
    let peak = clean
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max);
    let amplitude = 0.01 * peak * 3f64.sqrt();
    let noise = move |i: usize| {
        let x = (i as u64)
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (x >> 11) as f64 / (1u64 << 53) as f64;
        amplitude * (2.0 * u - 1.0)
    };
    let header = "# workloop calibrate example (examples/lab/fit-loop.toml): the prescribed-length loop of\n\
                  # examples/formulations/prescribed_length.toml at sigma0 = 200 kPa, tau_act = 0.03 s,\n\
                  # eps0 = 8 1/s, force noise 1% of the peak; written by tests/calibrate_trace.rs\n";
    (
        format!("{header}{}", recorded_loop(&noise, EXAMPLE_STRATEGY)),
        0.01 * peak,
    )
}

/// `examples/lab/model-loop.csv` is what [`example_loop`] makes (numbers to 1e-9: the
/// simulation's last digits may differ between machines); `WORKLOOP_REGENERATE=1` rewrites it.
#[test]
fn the_shipped_example_loop_is_reproducible() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/lab/model-loop.csv");
    let (want, _) = example_loop();
    if std::env::var_os("WORKLOOP_REGENERATE").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).expect("examples/lab/model-loop.csv");
    let numbers = |t: &str| -> Vec<f64> {
        t.lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("time"))
            .flat_map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (a, b) = (numbers(&have), numbers(&want));
    assert_eq!(a.len(), b.len(), "run with WORKLOOP_REGENERATE=1");
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x - y).abs() <= 1e-9 * y.abs().max(1e-12),
            "{x} against {y}"
        );
    }
}

/// The shipped example (1% noise) fitted from the example config's values: each parameter
/// within 3 standard errors of the truth, and the RMS residual is the noise.
#[test]
fn recovers_them_within_their_standard_errors_with_noise() {
    let t = Targets::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/lab/fit-loop.toml"),
    )
    .unwrap();
    let (_, sigma) = example_loop();
    let c = calibrate(&t, 1, 60, 40, &|_, _| {}).unwrap();
    let se = &c.identifiability.std_error;
    for (k, ((name, v), got)) in TRUTH.iter().zip(&c.theta).enumerate() {
        let z = (got - v) / se[k];
        eprintln!("{name}: {got} (true {v}) +- {:.2e}: {z:+.2}", se[k]);
        assert!(se[k].is_finite() && se[k] > 0.0);
        assert!(z.abs() <= 3.0, "{name}: {z} standard errors off"); // measured |z| <= 0.62
    }
    let tf = &c.traces[0];
    eprintln!(
        "r^2 {:.5}, RMS error {:.3e} N (noise {sigma:.3e} N)",
        tf.r_squared, tf.rms_error
    );
    // The residual is the noise: the RMS within 1% of it (measured 0.06%; 199 samples,
    // 3 parameters fitted).
    assert!(
        (tf.rms_error / sigma - 1.0).abs() <= 0.01,
        "{}",
        tf.rms_error
    );
}

/// Through the command line: the trace's fit in the JSON, the overlay figure, and the HDF5
/// group as h5py reads it; a missing trace file is one line naming it, exit 2, no output.
#[test]
fn the_cli_fits_a_trace_and_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let t = targets(dir.path(), &recorded_loop(&|_| 0.0, "accelerated"));
    std::fs::write(dir.path().join("t.toml"), &t.text).unwrap();
    let out = run(
        dir.path(),
        &[
            "calibrate",
            "t.toml",
            "--max-evals",
            "30",
            "--json",
            "-o",
            "cal",
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r2 = v["traces"][0]["r_squared"].as_f64().unwrap();
    assert!(1.0 - r2 <= 1e-12, "{r2}");
    assert_eq!(v["traces"][0]["file"], "loop.csv");
    assert!(v["rms_log_error"].is_null()); // NaN: no value targets
    for f in ["calibrate.h5", "fit.png", "fit.svg", "calibrated.toml"] {
        assert!(dir.path().join("cal").join(f).is_file(), "{f}");
    }
    let py = std::process::Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(
            "import h5py,sys\ng=h5py.File(sys.argv[1],'r')['traces/trace_0']\n\
             print(g['t'].shape[0] == g['model'].shape[0] == g['measured'].shape[0], \
             g['model'].attrs['units'].decode() if isinstance(g['model'].attrs['units'], bytes) else g['model'].attrs['units'], \
             round(float(g.attrs['r_squared']), 9))",
        )
        .arg(dir.path().join("cal/calibrate.h5"))
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&py.stdout).trim(), "True N 1.0");

    let bad = t.text.replace("loop.csv", "missing.csv");
    std::fs::write(dir.path().join("bad.toml"), bad).unwrap();
    let out = run(dir.path(), &["calibrate", "bad.toml", "-o", "cal2"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("missing.csv"),
        "{err}"
    );
    assert!(!dir.path().join("cal2").exists());
}
