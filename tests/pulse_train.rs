//! The pulse-train excitation (`excitation.pulse_frequency`, `excitation.pulse_width`):
//! fused pulses are the square wave, the activation against its exact piecewise-exponential
//! solution under a schedule written out here (independently of the library's), shooting
//! against cycling, the P* gradient against central differences, the reference's
//! certificate against the exact activation, the prescribed-length drive, the config errors
//! and the HDF5 parameters.

mod common;

use std::path::Path;
use workloop::config::LoadedConfig;
use workloop::model::activation::Activation;
use workloop::model::Model;
use workloop::sim::gradient::gradient;
use workloop::sim::shooting::{shoot, ShootingOptions};
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_text("", "test", &sets).unwrap()
}

fn p_star(sets: &[&str]) -> f64 {
    let lc = load(sets);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady, "{sets:?}");
    r.p_star()
}

/// The pulse schedule of one cycle as the README states it, written out here: pulses start at
/// k/f_p for every k/f_p < D T and last w, the last one cut at D T. Returns (start, end) of
/// each pulse, in seconds from the cycle's start.
fn pulses(f: f64, duty: f64, fp: f64, w: f64) -> Vec<(f64, f64)> {
    let window = duty / f;
    (0..)
        .map(|k| k as f64 / fp)
        .take_while(|&s| s < window)
        .map(|s| (s, (s + w).min(window)))
        .collect()
}

/// The exact activation at time `tc` into a cycle from a(0) = a0 under the pulses (tc = T:
/// the cycle's end): piecewise exponentials, [`Activation::exact`] per piece.
fn exact_in_cycle(act: &Activation, a0: f64, u: f64, p: &[(f64, f64)], tc: f64) -> f64 {
    let (mut a, mut t) = (a0, 0.0);
    for &(s, e) in p {
        if tc <= s {
            break;
        }
        a = act.exact(a, 0.0, s - t); // the gap before the pulse (empty for the first)
        a = act.exact(a, u, tc.min(e) - s);
        t = e;
        if tc <= e {
            return a;
        }
    }
    act.exact(a, 0.0, tc - t)
}

/// (a) w = 1/f_p: the pulses touch and the train is the square wave. With a window of a
/// whole number of pulses (D T f_p = 5) and without (D T f_p = 13.1), P* is bit-identical
/// (the schedule has no gaps: the same two pieces per cycle). Just below fusion, with gaps of
/// 1e-6/f_p (1e-7 s), P* moves continuously (measured: 9.3e-7 relative).
#[test]
fn fused_pulses_are_the_square_wave() {
    for (duty, fp, w) in [("0.5", "10", "0.1"), ("0.655", "20", "0.05")] {
        let base = [
            format!("excitation.duty={duty}"),
            "solver.periodic=cycling".into(),
        ];
        let b: Vec<&str> = base.iter().map(|s| s.as_str()).collect();
        let square = p_star(&b);
        let mut with = b.clone();
        let (sf, sw) = (
            format!("excitation.pulse_frequency={fp}"),
            format!("excitation.pulse_width={w}"),
        );
        with.extend([sf.as_str(), sw.as_str()]);
        let fused = p_star(&with);
        eprintln!(
            "D = {duty}, f_p = {fp}, w = {w}: square wave P* {square:.12}, fused train {fused:.12}"
        );
        assert_eq!(fused.to_bits(), square.to_bits());
        // Fused, P* is not differentiable in f_p and w: NaN there, the rest as usual.
        let lc = load(&with);
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let sh = shoot(
            &*model,
            &settings,
            &model.initial_state(),
            &ShootingOptions::new(1e-10),
        );
        let g = gradient(&*model, &settings, &sh.state, &lc.param_sens(&*model)).unwrap();
        for (p, d) in g.params.iter().zip(&g.d_p_star) {
            assert_eq!(
                d.is_nan(),
                p.key.starts_with("excitation.pulse"),
                "{}",
                p.key
            );
        }
    }
    let square = p_star(&["excitation.duty=0.5"]);
    let w = format!("excitation.pulse_width={:e}", 0.1 * (1.0 - 1e-6));
    let near = p_star(&["excitation.duty=0.5", "excitation.pulse_frequency=10", &w]);
    let rel = (near - square).abs() / square;
    eprintln!("gaps of 1e-7 s: P* {near:.12} vs {square:.12} ({rel:e})");
    assert!(rel > 0.0 && rel < 3e-6, "{rel:e}");
}

/// (b) The activation under a pulse train (one config with the last pulse cut by the window,
/// one without) against the exact solution, cycle by cycle (each cycle's start, from rest)
/// and at every output sample of the last cycle, with the recorded u the schedule's. The
/// error is the integrator's (it falls 100x from rtol 1e-10 to 1e-12). Measured worst
/// |a - exact|: 2.4e-9 (cut) and 2.3e-9 (uncut) at rtol 1e-10; 2.8e-11 and 2.0e-11 at 1e-12.
#[test]
fn activation_matches_the_exact_solution() {
    for (duty, fp, w, cut, rtol, bound) in [
        (0.51, 20.0, 0.02, true, "1e-10", 7e-9),
        (0.5, 22.0, 0.03, false, "1e-10", 7e-9),
        (0.51, 20.0, 0.02, true, "1e-12", 1e-10),
        (0.5, 22.0, 0.03, false, "1e-12", 1e-10),
    ] {
        let (rt, at) = (format!("solver.rtol={rtol}"), format!("solver.atol={rtol}"));
        let steady = format!(
            "solver.steady_tol={:e}",
            100.0 * rtol.parse::<f64>().unwrap()
        );
        let (sd, sf, sw) = (
            format!("excitation.duty={duty}"),
            format!("excitation.pulse_frequency={fp}"),
            format!("excitation.pulse_width={w}"),
        );
        let lc = load(&[
            &sd,
            &sf,
            &sw,
            "solver.periodic=cycling",
            &rt,
            &at,
            &steady,
            "solver.min_cycles=6",
        ]);
        let model = lc.build_root().unwrap();
        let settings = lc.settings(&model);
        let p = pulses(1.0, duty, fp, w);
        assert_eq!(p.last().unwrap().1 == duty, cut);
        let act = model.muscle.activation;
        let u = settings.wave.u_max;
        let r = simulate(&model, &settings).unwrap();
        let mut a = model.initial_state()[0];
        let mut worst: f64 = 0.0;
        for c in &r.cycles {
            worst = worst.max((c.state_start[0] - a).abs());
            a = exact_in_cycle(&act, a, u, &p, 1.0);
            worst = worst.max((c.state_end[0] - a).abs());
        }
        let last = r.cycles.last().unwrap();
        let a0 = last.state_start[0];
        let series = &r.steady_series;
        let aa = series.column("a").unwrap();
        for ((t, av), us) in series.t.iter().zip(aa).zip(&series.u) {
            let tc = t - last.t_start;
            worst = worst.max((av - exact_in_cycle(&act, a0, u, &p, tc)).abs());
            // The recorded excitation is the schedule's (away from an edge, where t - t_start
            // rounds either way).
            let near_edge = p
                .iter()
                .any(|&(s, e)| (tc - s).abs() < 1e-12 || (tc - e).abs() < 1e-12);
            let on = p.iter().any(|&(s, e)| s <= tc && tc < e);
            if !near_edge {
                assert_eq!(*us, if on { u } else { 0.0 }, "u at t = {t}");
            }
        }
        eprintln!(
            "D = {duty}, f_p = {fp}, w = {w} ({} pulses, last cut: {cut}), rtol {rtol}: {} cycles, worst |a - exact| = {worst:e}",
            p.len(),
            r.cycles.len()
        );
        assert!(worst < bound, "{worst:e}");
    }
}

const TIGHT: [&str; 10] = [
    "solver.rtol=1e-12",
    "solver.atol=1e-12",
    "solver.steady_tol=1e-10",
    "oscillator.c1=1",
    "oscillator.c2=1",
    "oscillator.c3=0.5",
    "oscillator.f_d=1",
    "excitation.duty=0.5",
    "excitation.u_max=0.9",
    // 11 pulses (the last starts at 10/21 s, cut at D T = 0.5 s after 0.024 s).
    "excitation.pulse_frequency=21",
];
const WIDTH: &str = "excitation.pulse_width=0.03";

fn shot(sets: &[String], y_guess: Option<&[f64]>) -> (LoadedConfig, Box<dyn Model>, f64, Vec<f64>) {
    let lc = LoadedConfig::from_text("", "test", sets).unwrap();
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let y0 = y_guess.map_or_else(|| model.initial_state(), |y| y.to_vec());
    let sh = shoot(&*model, &settings, &y0, &ShootingOptions::new(1e-11));
    assert!(sh.converged(), "{sets:?}: {}", sh.outcome);
    (lc, model, sh.p_star, sh.state)
}

fn tight(extra: &[&str]) -> Vec<String> {
    TIGHT.iter().chain(extra).map(|s| s.to_string()).collect()
}

/// (c) Newton shooting finds the orbit plain cycling finds, with stable Floquet multipliers.
/// Measured: P* agrees to 3.9e-11, the state to 7.7e-12 (scaled); |mu| at most 0.023 (5
/// periods of Newton, 9 cycles).
#[test]
fn shooting_matches_cycling() {
    let sets = tight(&[WIDTH, "solver.periodic=cycling"]);
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    let cyc = simulate(&model, &settings).unwrap();
    assert!(cyc.steady);
    let sh = shoot(
        &model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(settings.steady_tol),
    );
    assert!(sh.converged(), "{}", sh.outcome);
    let start = &cyc.last().state_start;
    let worst = model
        .states()
        .iter()
        .enumerate()
        .map(|(i, s)| (sh.state[i] - start[i]).abs() / s.scale)
        .fold(0.0, f64::max);
    let dp = (sh.p_star - cyc.p_star()).abs() / cyc.p_star().abs();
    eprintln!(
        "P* shooting {:.12} ({} periods), cycling {:.12} ({} cycles): {dp:e}; state {worst:e}; multipliers {:?}",
        sh.p_star,
        sh.periods,
        cyc.p_star(),
        cyc.cycles.len(),
        sh.floquet
    );
    assert!(dp < 3e-10 && worst < 1e-10, "{dp:e} {worst:e}");
    assert!(sh.stable);
    assert_eq!(sh.floquet.len(), model.states().len());
    assert!(sh
        .floquet
        .iter()
        .all(|&(re, im)| (re * re + im * im).sqrt() < 1.0));
    // The same through `simulate` with solver.periodic = "shooting".
    let mut s2 = settings.clone();
    s2.periodic = workloop::sim::Periodic::Shooting;
    let via = simulate(&model, &s2).unwrap();
    assert!((via.p_star() / cyc.p_star() - 1.0).abs() < 3e-10);
}

/// (d) dP*/dD, dP*/df, dP*/df_p and dP*/dw against central differences of Newton-converged
/// P*, with the last pulse cut by the window (D moves its end) and, for w, also uncut (w moves
/// every pulse's end; D then moves nothing and dP*/dD = 0 exactly, both ways). Measured: at
/// most 1.1e-7 relative (dP*/dw, cut).
#[test]
fn gradient_matches_central_differences() {
    for width in [WIDTH, "excitation.pulse_width=0.02"] {
        let base = tight(&[width]);
        let (lc, model, p0, y) = shot(&base, None);
        let settings = lc.settings(&*model);
        let g = gradient(&*model, &settings, &y, &lc.param_sens(&*model)).unwrap();
        assert!((g.p_star / p0 - 1.0).abs() < 1e-9);
        let keys: Vec<&str> = g.params.iter().map(|p| p.key).collect();
        let n = keys.len();
        assert_eq!(
            keys[n - 5..],
            [
                "excitation.duty",
                "excitation.u_max",
                "excitation.frequency",
                "excitation.pulse_frequency",
                "excitation.pulse_width"
            ]
        );
        for (k, p) in g.params.iter().enumerate() {
            if !p.key.starts_with("excitation.") || p.key == "excitation.u_max" {
                continue;
            }
            let v = lc.get(p).unwrap();
            let h = 1e-4 * v.abs().min(1.0);
            let at = |x: f64| {
                let mut s = base.clone();
                s.push(format!("{}={x:e}", p.key));
                shot(&s, Some(&y)).2
            };
            let fd = (at(v + h) - at(v - h)) / (2.0 * h);
            let e = (g.d_p_star[k] - fd).abs() / fd.abs().max(1e-3 * p0 / v);
            eprintln!(
                "{width}: dP*/d{} = {:.10e} (central difference {fd:.10e}, rel {e:.1e})",
                p.symbol, g.d_p_star[k]
            );
            assert!(e < 1e-6, "dP*/d{}: {} vs {fd}", p.symbol, g.d_p_star[k]);
        }
    }
}

/// (e) `workloop reference` certifies a pulse-train config, and its certified error bound on
/// the activation holds against the exact solution (from rest, a(0) = 0, over the times).
/// Measured: P* = 7.391578771232 W/kg +- 5.8e-13 (13 correct digits), every ladder agrees;
/// the bound on a 8.1e-15 against a true error of 2.8e-15.
#[test]
fn reference_certifies_a_pulse_train() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("pulses.toml");
    std::fs::write(
        &cfg,
        "[excitation]\nduty = 0.51\npulse_frequency = 20\npulse_width = 0.02\n",
    )
    .unwrap();
    let times = "0,0.013,0.05,0.1,0.26,0.5,0.505,0.75,1,1.3,1.5,2,2.5";
    let o = common::run(
        dir.path(),
        &[
            "reference",
            cfg.to_str().unwrap(),
            "-o",
            "ref.h5",
            "--times",
            times,
            "--rtols",
            "1e-7,1e-8,1e-9,1e-10",
        ],
    );
    let out = common::text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", common::text(&o.stderr));
    eprintln!("{out}");
    assert!(
        out.contains("P*") && out.contains("correct digits"),
        "{out}"
    );
    let f = hdf5::File::open(dir.path().join("ref.h5")).unwrap();
    let cert = f
        .attr("certificate")
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .to_string();
    assert!(cert.lines().all(|l| l.ends_with(": agrees")), "{cert}");
    let r = workloop::io::reference_h5::read_reference(&dir.path().join("ref.h5")).unwrap();
    assert_eq!(r.names[0], "a");
    let bound = r.error[0].unwrap();
    let lc = LoadedConfig::from_file(&cfg, &[]).unwrap();
    let model = lc.build_root().unwrap();
    let act = model.muscle.activation;
    let p = pulses(1.0, 0.51, 20.0, 0.02);
    let exact_at = |t: f64| {
        let mut a = model.initial_state()[0];
        let n = t.floor();
        for _ in 0..n as u32 {
            a = exact_in_cycle(&act, a, 1.0, &p, 1.0);
        }
        exact_in_cycle(&act, a, 1.0, &p, t - n)
    };
    let worst =
        r.t.iter()
            .zip(&r.columns[0])
            .map(|(t, a)| (a - exact_at(*t)).abs())
            .fold(0.0, f64::max);
    eprintln!("certified bound on a {bound:e}, true error {worst:e}");
    assert!(
        worst <= bound,
        "true error {worst:e} above the bound {bound:e}"
    );
}

/// (f) The prescribed-length drive under a pulse train: no net work without excitation; the
/// shipped pulse-train example is steady; shooting agrees with cycling; dP*/df_p and dP*/dw
/// and dP*/df (the drive's clock runs at f: `Model::depends_on_frequency`) against central
/// differences.
/// Measured: |W| <= 1.6e-11 F0 l0 at u_max = 0; the example steady at cycle 1 with P* =
/// 29.588 W/kg; shooting against cycling 1.2e-8; dP*/df_p 1.0e-6, dP*/dw 1.6e-6 and dP*/df
/// 1.4e-6 relative.
#[test]
fn prescribed_length_with_a_pulse_train() {
    let pl = [
        "model.formulation=prescribed_length",
        "model.prescribed_length.amplitude=0.2",
        "excitation.pulse_frequency=25",
        "excitation.pulse_width=0.012",
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
    ];
    let mut zero = pl.to_vec();
    zero.extend(["excitation.u_max=0", "solver.max_cycles=10"]);
    let lc = load(&zero);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    let w = r.cycles.iter().map(|c| c.work.abs()).fold(0.0, f64::max);
    eprintln!("u_max = 0: largest |W| {:e} F0 l0", w / model.work_scale());
    assert!(w < 100.0 * 1e-11 * model.work_scale());

    let lc = LoadedConfig::from_file(
        &common::repo("examples/formulations/prescribed_length-pulses.toml"),
        &[],
    )
    .unwrap();
    assert!(lc.wave().pulses.is_some());
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    eprintln!(
        "shipped example: P* {:.6} W/kg, steady at cycle {:?}",
        r.p_star(),
        r.steady_cycle
    );
    assert!(r.steady && r.p_star() > 0.0);

    let mut sets: Vec<String> = pl.iter().map(|s| s.to_string()).collect();
    sets.push("excitation.u_max=0.8".into());
    let (lc, model, p0, y) = shot(&sets, None);
    let mut cycling = lc.settings(&*model);
    cycling.periodic = workloop::sim::Periodic::Cycling;
    let cyc = simulate(&*model, &cycling).unwrap();
    let rel = (p0 / cyc.p_star() - 1.0).abs();
    eprintln!(
        "prescribed_length: shooting P* {p0:.12} vs cycling {:.12} ({rel:e})",
        cyc.p_star()
    );
    assert!(rel < 2.5e-8);
    let g = gradient(&*model, &lc.settings(&*model), &y, &Default::default()).unwrap();
    for (k, p) in g.params.iter().enumerate() {
        if p.key != "excitation.frequency" && !p.key.starts_with("excitation.pulse") {
            continue;
        }
        let v = lc.get(p).unwrap();
        let h = 1e-4 * v;
        let at = |x: f64| {
            let mut s = sets.clone();
            s.push(format!("{}={x:e}", p.key));
            shot(&s, Some(&y)).2
        };
        let fd = (at(v + h) - at(v - h)) / (2.0 * h);
        let e = (g.d_p_star[k] - fd).abs() / fd.abs();
        eprintln!(
            "prescribed_length: dP*/d{} = {:.10e} vs {fd:.10e} (rel {e:.1e})",
            p.symbol, g.d_p_star[k]
        );
        assert!(e < 1e-5, "{}: {} vs {fd}", p.symbol, g.d_p_star[k]);
    }
}

/// Runs `simulate` with `sets` and checks the refusal: exit 2, nothing on stdout, one line on
/// stderr naming every needle.
fn refused(dir: &Path, sets: &[&str], needles: &[&str]) {
    let ex = common::example();
    let mut args = vec!["simulate", ex.to_str().unwrap(), "-o", "out.h5"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = common::run(dir, &args);
    let err = common::text(&o.stderr);
    eprintln!("{sets:?}: {}", err.trim_end());
    assert_eq!(o.status.code(), Some(2), "{sets:?}: {err}");
    assert!(common::text(&o.stdout).trim().is_empty());
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"));
    for n in needles {
        assert!(err.contains(n), "{sets:?}: `{n}` not in {err}");
    }
    assert!(!dir.join("out.h5").exists());
}

/// (g) Each bad pulse value is a one-line error naming its key (exit 2, no output file).
#[test]
fn bad_pulse_values_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fp = "excitation.pulse_frequency=20";
    let w = "excitation.pulse_width=0.01";
    refused(
        d,
        &[fp],
        &[
            "excitation.pulse_frequency",
            "excitation.pulse_width",
            "both",
        ],
    );
    refused(
        d,
        &[w],
        &[
            "excitation.pulse_width",
            "excitation.pulse_frequency",
            "both",
        ],
    );
    for bad in ["0", "-1", "nan", "inf"] {
        let s = format!("excitation.pulse_frequency={bad}");
        refused(d, &[&s, w], &["excitation.pulse_frequency", "> 0"]);
        let s = format!("excitation.pulse_width={bad}");
        refused(d, &[fp, &s], &["excitation.pulse_width", "> 0"]);
    }
    refused(
        d,
        &[fp, "excitation.pulse_width=0.06"],
        &["excitation.pulse_width", "<= 1/excitation.pulse_frequency"],
    );
    refused(
        d,
        &[
            "excitation.pulse_frequency=1e9",
            "excitation.pulse_width=1e-10",
        ],
        &["excitation.pulse_frequency", "pulses per on-window"],
    );
    refused(
        d,
        &[fp, "excitation.pulse_width=0.04999999999"],
        &["excitation.pulse_width", "a gap between pulses", "1e-9 s"],
    );
    refused(
        d,
        &[fp, "excitation.pulse_width=1e-12"],
        &["excitation.pulse_width", "a pulse ", "1e-9 s"],
    );
    refused(
        d,
        &[fp, w, "excitation.pulse_width=\"x\""],
        &["excitation.pulse_width"],
    );
}

/// (h) HDF5: the pulse parameters are in /parameters beside D, with their units; absent
/// without a pulse train.
#[test]
fn hdf5_holds_the_pulse_parameters() {
    let dir = tempfile::tempdir().unwrap();
    for (pulsed, out) in [(true, "p.h5"), (false, "s.h5")] {
        let ex = common::example();
        let mut args = vec!["simulate", ex.to_str().unwrap(), "-o", out];
        if pulsed {
            args.extend([
                "--set",
                "excitation.pulse_frequency=20",
                "--set",
                "excitation.pulse_width=0.01",
            ]);
        }
        let o = common::run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{}", common::text(&o.stderr));
        let f = hdf5::File::open(dir.path().join(out)).unwrap();
        let g = f.group("parameters").unwrap();
        assert!(g.link_exists("excitation.duty"));
        for (key, v, units) in [
            ("excitation.pulse_frequency", 20.0, "Hz"),
            ("excitation.pulse_width", 0.01, "s"),
        ] {
            assert_eq!(g.link_exists(key), pulsed, "{key}");
            if pulsed {
                let d = g.dataset(key).unwrap();
                assert_eq!(d.read_scalar::<f64>().unwrap(), v);
                let u = d
                    .attr("units")
                    .unwrap()
                    .read_scalar::<hdf5::types::VarLenUnicode>()
                    .unwrap();
                assert_eq!(u.as_str(), units);
            }
        }
    }
}

/// (i) The pulse parameters are typed parameters of a config that has a pulse train (and
/// only then): `--set KEY=VALUE` and the typed setter agree, and the gradient lists them.
#[test]
fn pulse_parameters_are_typed() {
    let square = LoadedConfig::defaults();
    assert!(!square
        .params()
        .iter()
        .any(|p| p.key.starts_with("excitation.pulse")));
    let base = [
        "excitation.pulse_frequency=20",
        "excitation.pulse_width=0.01",
    ];
    let lc = load(&base);
    let keys: Vec<&str> = lc.params().iter().map(|p| p.key).collect();
    assert_eq!(
        keys[keys.len() - 2..],
        ["excitation.pulse_frequency", "excitation.pulse_width"]
    );
    for (p, v) in lc.params().into_iter().rev().take(2).zip([0.015, 30.0]) {
        let mut sets = base.to_vec();
        let s = format!("{}={v:?}", p.key);
        sets.push(&s);
        let by_text = load(&sets);
        assert_eq!(by_text.get(&p), Some(v));
        let typed = lc.with_values(&[(p, v)]).unwrap();
        assert_eq!(typed.config, by_text.config, "{}", p.key);
        assert_eq!(
            lc.settings(&*lc.build_model().unwrap()).wave.param(&p),
            lc.get(&p)
        );
    }
    // A typed value out of range is refused, naming the key.
    let p = lc.params().pop().unwrap();
    let e = lc.with_values(&[(p, 0.06)]).unwrap_err().render();
    assert!(
        e.contains("excitation.pulse_width") && e.contains("<= 1/"),
        "{e}"
    );
}

/// (j) A pulse parameter is a sweep axis: each run's P* is the single simulation's.
#[test]
fn pulse_width_is_a_sweep_axis() {
    let base = common::repo("examples/formulations/prescribed_length-pulses.toml");
    let p = common::sweep_p_star(&base, "excitation.pulse_width", "0.005, 0.015");
    for (i, w) in [0.005, 0.015].iter().enumerate() {
        let lc = LoadedConfig::from_file(&base, &[format!("excitation.pulse_width={w}")]).unwrap();
        let model = lc.build_model().unwrap();
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        eprintln!("w = {w}: P* {} (sweep) vs {} (simulate)", p[i], r.p_star());
        assert_eq!(p[i], r.p_star(), "w = {w}");
    }
    assert_ne!(p[0], p[1]);
}
