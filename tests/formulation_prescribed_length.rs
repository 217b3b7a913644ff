//! The prescribed-length drive (formulation "prescribed_length", the lab's work loop): no net
//! work without activation, the root model's steady cycle replayed from a table gives its
//! force and P*, the sine's work against an independent quadrature, the turns where the
//! waveform puts them, the Jacobian, and the config errors.

mod common;

use std::f64::consts::PI;
use workloop::config::LoadedConfig;
use workloop::model::prescribed_length::{Drive, PrescribedLength, Waveform};
use workloop::sim::results::TurnKind;
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=prescribed_length".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

const TIGHT: [&str; 3] = [
    "solver.rtol=1e-10",
    "solver.atol=1e-10",
    "solver.steady_tol=1e-8",
];

/// (a) The passive element is elastic: without excitation the net work per cycle is zero,
/// to the quadrature's tolerance.
#[test]
fn no_excitation_no_net_work() {
    for extra in [
        &["model.prescribed_length.amplitude=0.3"][..],
        &[
            "model.prescribed_length.waveform=sawtooth",
            "model.prescribed_length.shortening_fraction=0.25",
            "model.prescribed_length.amplitude=0.35",
            "model.prescribed_length.mean_length=1.2",
            "model.prescribed_length.phase=0.3",
        ][..],
    ] {
        // With W = 0 the driver's P* criterion (relative, with a floor of 100 eps) asks
        // for bit-identical cycles, which the sawtooth does not give: every cycle is checked.
        let mut sets = vec!["excitation.u_max=0", "solver.max_cycles=10"];
        sets.extend(TIGHT);
        sets.extend(extra);
        let lc = load(&sets);
        let model = lc.build_model().unwrap();
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        let scale = model.work_scale();
        let w = r
            .cycles
            .iter()
            .map(|c| c.work)
            .fold(0.0, |m: f64, w| if w.abs() > m.abs() { w } else { m });
        eprintln!(
            "{extra:?}: largest |W| over {} cycles = {w:e} J = {:e} F0 l0",
            r.cycles.len(),
            w / scale
        );
        // The passive force does work: the control that the loop is not trivially zero.
        let fp = r.steady_series.column("FP").unwrap();
        assert!(fp.iter().cloned().fold(0.0, f64::max) > 0.01);
        assert!(w.abs() < 100.0 * 1e-10 * scale, "W = {w:e}");
    }
}

/// The length cycle's phase convention: q = f t + phase, q = 0 mid-lengthening at L; the
/// sine shortens from q = 1/4 to 3/4, the sawtooth from (1 - sigma)/2 to (1 + sigma)/2.
#[test]
fn turns_are_where_the_waveform_puts_them() {
    for (extra, start, end) in [
        (&["model.prescribed_length.phase=0.1"][..], 0.15, 0.65),
        (
            &[
                "model.prescribed_length.waveform=sawtooth",
                "model.prescribed_length.shortening_fraction=0.3",
                "model.prescribed_length.phase=0.05",
            ][..],
            0.30,
            0.60,
        ),
    ] {
        let mut sets = TIGHT.to_vec();
        sets.extend(extra);
        let lc = load(&sets);
        let model = lc.build_model().unwrap();
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        let c = r.last();
        let at = |kind: TurnKind| {
            let t = c.turns.iter().find(|t| t.kind == kind).unwrap();
            t.t - c.t_start
        };
        assert!((at(TurnKind::ShorteningStart) - start).abs() < 1e-8);
        assert!((at(TurnKind::LengtheningStart) - end).abs() < 1e-8);
        let (lo, hi) = c.length_range;
        assert!(
            (lo - 0.9).abs() < 1e-9 && (hi - 1.1).abs() < 1e-9,
            "{lo} {hi}"
        );
    }
}

/// (b) The root model's steady cycle, its muscle length sampled at N points per cycle and
/// replayed through `waveform = "table"` (periodic cubic spline, C2): the same muscle under
/// the same length gives the same force and P*, to the spline's interpolation error
/// (O(h^4) in length, O(h^3) in velocity, h = 1/N; the root's length has a jump in its third
/// derivative at each excitation edge, where the spline is locally O(h^3) in length).
#[test]
fn replayed_root_cycle_gives_the_root_force_and_power() {
    for n in [4000, 16000, 32000, 64000] {
        let (rel, df) = replay(n);
        // P* to 1e-8 at every N (measured: 1.7e-10 to 3.3e-10).
        assert!(rel.abs() < 1e-8, "N = {n}: P* relative difference {rel:e}");
        // The force: O(h^2) near the excitation's falling edge (7.2e-7 F0 at N = 4000,
        // 4.4e-8 at 16000), then a floor near 1e-8 F0 (9.3e-9 at 32000, 1.8e-8 at 64000)
        // where the samples' own error (rtol 1e-12) is amplified by N in the spline's
        // derivative.
        if n >= 16000 {
            assert!(df < 5e-8, "N = {n}: force difference {df:e} F0");
        }
    }
}

/// Replays the root's steady cycle sampled at `n` points: (relative P* difference, largest
/// force difference over F0 at the samples).
fn replay(n: u32) -> (f64, f64) {
    let samples = format!("output.samples_per_cycle={n}");
    let tight = [
        "solver.rtol=1e-12",
        "solver.atol=1e-12",
        "solver.steady_tol=1e-10",
    ];
    let mut root_sets: Vec<String> = tight.iter().map(|s| s.to_string()).collect();
    root_sets.push(samples.clone());
    let root = LoadedConfig::from_text("", "test", &root_sets).unwrap();
    let rm = root.build_model().unwrap();
    let rr = simulate(&*rm, &root.settings(&*rm)).unwrap();
    assert!(rr.steady);
    let ts = &rr.steady_series;
    let t0 = rr.last().t_start;
    let lh = ts.column("lh").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cycle.csv");
    let mut csv = String::from("t,lh\n");
    for (t, l) in ts.t.iter().zip(lh) {
        csv.push_str(&format!("{:.17e},{:.17e}\n", t - t0, l));
    }
    std::fs::write(&path, csv).unwrap();

    let mut sets: Vec<String> = tight.iter().map(|s| s.to_string()).collect();
    sets.extend([
        samples,
        "model.formulation=prescribed_length".into(),
        "model.prescribed_length.waveform=table".into(),
        format!("model.prescribed_length.file={:?}", path.to_str().unwrap()),
    ]);
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    let rel = r.p_star() / rr.p_star() - 1.0;
    let worst = |name: &str| {
        let a = ts.column(name).unwrap();
        let b = r.steady_series.column(name).unwrap();
        let (mut m, mut at) = (0.0, 0);
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            if (x - y).abs() > m {
                m = (x - y).abs();
                at = i;
            }
        }
        (m, at as f64 / n as f64)
    };
    let (df, at_f) = worst("F_norm");
    let (dv, at_v) = worst("vh");
    let (dl, _) = worst("lh");
    eprintln!(
        "replay N = {n}: P* {} vs root {}, relative {rel:e}; max |dF/F0| = {df:e} at phase {at_f}, max |dvh| = {dv:e} at phase {at_v}, max |dlh| = {dl:e}",
        r.p_star(),
        rr.p_star()
    );
    (rel, df)
}

/// The activation's exact periodic solution under the square wave (f, D, u_max), from
/// `Activation::exact`: a(T) = a(0), a(t_off) from the on-phase, then decay at u = 0.
fn exact_periodic_activation(
    act: workloop::model::activation::Activation,
    (f, duty, u_max): (f64, f64, f64),
) -> impl Fn(f64) -> f64 {
    let period = 1.0 / f;
    let t_off = duty * period;
    let e_on = act.exact(0.0, u_max, t_off);
    let k_on = act.exact(1.0, u_max, t_off) - e_on; // a(t_off) = e_on + k_on a0
    let k_off = act.exact(1.0, 0.0, period - t_off); // a(T) = k_off a(t_off)
    let a0 = k_off * e_on / (1.0 - k_off * k_on);
    let a_mid = act.exact(a0, u_max, t_off);
    move |t| {
        if t < t_off {
            act.exact(a0, u_max, t)
        } else {
            act.exact(a_mid, 0.0, t - t_off)
        }
    }
}

/// Composite 5-point Gauss-Legendre of `g` over (a, b) in `m` panels.
fn gauss_legendre(g: &impl Fn(f64) -> f64, a: f64, b: f64, m: usize) -> f64 {
    let gl = [
        (0.0, 128.0 / 225.0),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let h = (b - a) / m as f64;
    (0..m)
        .map(|i| {
            let c = a + (i as f64 + 0.5) * h;
            gl.iter()
                .map(|(x, wt)| wt * g(c + 0.5 * h * x))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// (c) Sine: the work per cycle against a quadrature of -F v over the cycle computed here,
/// from the muscle's force function at l(t) = l0 (L + X sin 2 pi (f t + phi)) and the
/// activation's exact periodic piecewise-exponential solution (Activation::exact).
#[test]
fn sine_work_matches_an_independent_quadrature() {
    let (mean, amp, phase) = (1.02, 0.06, 0.2);
    let mut sets = TIGHT.to_vec();
    let given = [
        format!("model.prescribed_length.mean_length={mean}"),
        format!("model.prescribed_length.amplitude={amp}"),
        format!("model.prescribed_length.phase={phase}"),
        "excitation.duty=0.4".into(),
        "excitation.frequency=2".into(),
    ];
    sets.extend(given.iter().map(|s| s.as_str()));
    let lc = load(&sets);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    // The model's muscle (its force function); the trajectory below is the test's own.
    let pl = PrescribedLength::new(
        lc.root_parts().unwrap(),
        Drive {
            waveform: Waveform::Sine,
            mean_length: mean,
            amplitude: amp,
            phase,
            frequency: 2.0,
        },
    );
    let muscle = pl.muscle();
    let (f, duty, u_max) = (2.0, 0.4, 1.0);
    let activation = exact_periodic_activation(muscle.activation, (f, duty, u_max));
    let (period, t_off) = (1.0 / f, duty / f);
    let l0 = muscle.geometry.l0;
    let w = 2.0 * PI * f;
    let integrand = |t: f64| {
        let arg = w * t + 2.0 * PI * phase;
        let l = l0 * (mean + amp * arg.sin());
        let v = l0 * amp * w * arg.cos();
        -muscle.force(activation(t), l, v).force * v
    };
    let quad = |m: usize| {
        gauss_legendre(&integrand, 0.0, t_off, 2 * m)
            + gauss_legendre(&integrand, t_off, period, 3 * m)
    };
    let (w_quad, w_coarse) = (quad(20_000), quad(10_000));
    let rel = r.work() / w_quad - 1.0;
    eprintln!(
        "sine work: model {:e} J, quadrature {w_quad:e} J (halved grid {:e} relative), relative {rel:e}",
        r.work(),
        w_coarse / w_quad - 1.0
    );
    assert!(w_quad.abs() > 1e-3 * model.work_scale());
    assert!(rel.abs() < 1e-7, "relative {rel:e}");
}

/// (c') The shipped sawtooth example's certified reference (issue 16: the order-8 ladder
/// settles on a prescribed drive) against a quadrature computed here: -F v over the cycle
/// from the test's own piecewise-linear l(t) and the exact periodic activation, split at the
/// excitation edge and the two corners (where v jumps), so the quadrature converges at its
/// full order. The reference must be certified to 12 digits, and the quadrature within
/// its bound.
#[test]
fn sawtooth_reference_matches_an_independent_quadrature() {
    let lc = LoadedConfig::from_file(std::path::Path::new(SAWTOOTH_EXAMPLE), &[]).unwrap();
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let r = workloop::reference::ladder::reference(
        &*model,
        &settings,
        &workloop::reference::ladder::DEFAULT_RTOLS,
        &[0.0, 0.5],
    )
    .unwrap();
    let (w_quad, w_coarse) = sawtooth_example_quadrature(&lc);
    let (value, bound) = (r.work.value, r.work.error);
    eprintln!(
        "sawtooth work: reference {value:e} +- {bound:.1e} J ({} digits, P* {} +- {:.1e}), \
         quadrature {w_quad:e} J (halved grid {:.1e} relative), difference {:.1e} relative",
        r.work.digits,
        r.p_star.value,
        r.p_star.error,
        w_coarse / w_quad - 1.0,
        value / w_quad - 1.0
    );
    assert!(r.converged, "{:?}", r.warnings);
    assert!(
        r.p_star.converged && r.p_star.digits >= 12,
        "{:?}",
        r.p_star
    );
    assert!(r.work.converged && r.work.digits >= 12, "{:?}", r.work);
    assert!(
        (w_coarse / w_quad - 1.0).abs() < 1e-13,
        "the quadrature has not converged"
    );
    assert!(
        (value - w_quad).abs() <= bound + 1e-14 * w_quad.abs(),
        "{value:e} vs {w_quad:e}"
    );
}

/// The shipped sawtooth example.
const SAWTOOTH_EXAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/formulations/prescribed_length.toml"
);

/// The sawtooth example's work per steady cycle (J) by Gauss-Legendre quadrature of -F v
/// over the smooth pieces between the edges and the corners, with the activation's exact
/// periodic solution, on 200 000 and on 100 000 panels per cycle.
fn sawtooth_example_quadrature(lc: &LoadedConfig) -> (f64, f64) {
    let path = SAWTOOTH_EXAMPLE;
    // The example's drive and excitation, read from the file itself.
    let file: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let num = |section: &str, key: &str| -> f64 {
        let mut t = &file;
        for part in section.split('.') {
            t = t[part].as_table().unwrap();
        }
        t[key].as_float().unwrap()
    };
    let drive = |key: &str| num("model.prescribed_length", key);
    let (mean, amp, sigma, phase) = (
        drive("mean_length"),
        drive("amplitude"),
        drive("shortening_fraction"),
        drive("phase"),
    );
    let (f, duty, u_max) = (
        num("excitation", "frequency"),
        num("excitation", "duty"),
        num("excitation", "u_max"),
    );
    let pl = PrescribedLength::new(
        lc.root_parts().unwrap(),
        Drive {
            waveform: Waveform::Sawtooth { sigma },
            mean_length: mean,
            amplitude: amp,
            phase,
            frequency: f,
        },
    );
    let muscle = pl.muscle();
    let activation = exact_periodic_activation(muscle.activation, (f, duty, u_max));
    let l0 = muscle.geometry.l0;
    let h = (1.0 - sigma) / 2.0;
    // q = f t + phi in [-h, 1 - h): lengthening at X/h per cycle up to q = h, then shortening.
    let integrand = |t: f64| {
        let q = (f * t + phase + h).rem_euclid(1.0) - h;
        let (lh, slope) = if q < h {
            (mean + amp * q / h, amp / h)
        } else {
            (
                mean + amp * (1.0 - 2.0 * (q - h) / sigma),
                -2.0 * amp / sigma,
            )
        };
        let v = l0 * f * slope;
        -muscle.force(activation(t), l0 * lh, v).force * v
    };
    let corner = |q: f64| (q - phase).rem_euclid(1.0) / f;
    let mut breaks = [0.0, duty / f, corner(h), corner(1.0 - h), 1.0 / f];
    breaks.sort_by(f64::total_cmp);
    let quad = |per_cycle: f64| {
        breaks
            .windows(2)
            .map(|w| {
                gauss_legendre(
                    &integrand,
                    w[0],
                    w[1],
                    ((w[1] - w[0]) * f * per_cycle).ceil() as usize,
                )
            })
            .sum::<f64>()
    };
    (quad(200_000.0), quad(100_000.0))
}

/// (c'') A step that crosses a sawtooth corner, where the power -F v jumps (changes sign),
/// is integrated again up to the located corner: the work there is not the crossing step's
/// interpolant. Before, Adams put 8e-5 of P* into every cycle of the example at rtol 1e-7
/// (830 rtol) and 0.4 % on a pulsed variant at rtol 1e-8, and which cycle passed the steady
/// test was chance. Every method and strategy against the quadrature above, at three
/// tolerances: within 200 rtol relative (measured: Adams 4 to 15 rtol, BDF 28 to 115).
#[test]
fn sawtooth_corners_cost_no_work_error() {
    let lc = LoadedConfig::from_file(std::path::Path::new(SAWTOOTH_EXAMPLE), &[]).unwrap();
    let model = lc.build_model().unwrap();
    let mass = model.muscle_mass();
    let f = lc.settings(&*model).wave.frequency;
    let (w_quad, _) = sawtooth_example_quadrature(&lc);
    let p_quad = f * w_quad / mass;
    for rtol in [1e-6, 1e-7, 1e-8] {
        for method in ["adams", "bdf"] {
            for periodic in ["accelerated", "cycling"] {
                let sets = [
                    format!("solver.rtol={rtol:e}"),
                    format!("solver.atol={rtol:e}"),
                    format!("solver.steady_tol={:e}", 100.0 * rtol),
                    format!("solver.method=\"{method}\""),
                    format!("solver.periodic=\"{periodic}\""),
                ];
                let lc =
                    LoadedConfig::from_file(std::path::Path::new(SAWTOOTH_EXAMPLE), &sets).unwrap();
                let model = lc.build_model().unwrap();
                let r = simulate(&*model, &lc.settings(&*model)).unwrap();
                let err = r.p_star() / p_quad - 1.0;
                eprintln!(
                    "rtol {rtol:e} {method} {periodic}: P* {} ({err:.1e} relative, {:.0} rtol), steady at {:?}",
                    r.p_star(),
                    err.abs() / rtol,
                    r.steady_cycle
                );
                assert!(r.steady);
                assert!(
                    err.abs() <= 200.0 * rtol,
                    "{method} {periodic} at {rtol:e}: {err:e}"
                );
            }
        }
    }
}

/// (c'''') The steady test's residual leaves out the drive's clock, which starts every cycle
/// at its exact value: its end-of-cycle mismatch is the integrator's error over a period.
/// Found by fuzzing: this sawtooth at 7.4 Hz, BDF at rtol 1e-8, was never steady (the
/// clock's mismatch 1.07e-6 against steady_tol 1e-6 in every one of 500 cycles, the
/// activation's 1e-11). Every strategy and method is steady now, within 4 cycles, at the
/// P* of rtol 1e-11 (within 1e-6 relative; measured 2.0e-7 at most).
#[test]
fn the_clock_integration_error_is_no_unsteady_cycle() {
    let case = [
        "model.prescribed_length.waveform=\"sawtooth\"",
        "model.prescribed_length.mean_length=0.9192",
        "model.prescribed_length.amplitude=0.2664",
        "model.prescribed_length.phase=0.7218",
        "model.prescribed_length.shortening_fraction=0.1962",
        "excitation.frequency=7.3978",
        "excitation.duty=0.308",
        "excitation.u_max=0.748",
    ];
    let (truth, runs) = every_strategy_at_1e_8(SAWTOOTH_EXAMPLE, &case);
    for (method, periodic, r) in &runs {
        let rel = r.p_star() / truth - 1.0;
        assert!(
            r.steady && r.steady_cycle.unwrap() <= 4,
            "{method} {periodic}"
        );
        assert!(rel.abs() < 1e-6, "{method} {periodic}: {rel:e}");
    }
}

/// P* at rtol 1e-11 (BDF, the default strategy) of `path` with the overrides `case`, and
/// the runs at rtol 1e-8 (steady_tol 1e-6) by every method and strategy, each printed.
fn every_strategy_at_1e_8(
    path: &str,
    case: &[&str],
) -> (
    f64,
    Vec<(&'static str, &'static str, workloop::sim::RunResult)>,
) {
    let run = |extra: &[&str]| {
        let sets: Vec<String> = case.iter().chain(extra).map(|s| s.to_string()).collect();
        let lc = LoadedConfig::from_file(std::path::Path::new(path), &sets).unwrap();
        let model = lc.build_model().unwrap();
        simulate(&*model, &lc.settings(&*model)).unwrap()
    };
    let tight = run(&[
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
    ]);
    assert!(tight.steady);
    let truth = tight.p_star();
    let mut runs = vec![];
    for method in ["adams", "bdf"] {
        for periodic in ["accelerated", "cycling", "shooting"] {
            let m = format!("solver.method=\"{method}\"");
            let p = format!("solver.periodic=\"{periodic}\"");
            let r = run(&[
                "solver.rtol=1e-8",
                "solver.atol=1e-8",
                "solver.steady_tol=1e-6",
                &m,
                &p,
            ]);
            eprintln!(
                "{method} {periodic}: P* {} ({:.1e} from rtol 1e-11), steady at {:?} of {}",
                r.p_star(),
                r.p_star() / truth - 1.0,
                r.steady_cycle,
                r.cycles.len()
            );
            runs.push((method, periodic, r));
        }
    }
    (truth, runs)
}

/// (c''') The same on a pulsed, short-window variant found by fuzzing: at rtol 1e-8 every
/// strategy agrees with the others within each method (P* within 1e-6 relative), plain
/// cycling is steady within 10 cycles (Adams took 47, BDF passed by a chance dip in the
/// noise), and both methods are within 1e-4 of the tighter-tolerance value (Adams was 0.4 %
/// off under the accelerated default). The drive's clock is held at its exact start at
/// every cycle start in plain cycling too: without that, BDF's phase error (8.5e-7 per
/// cycle) moved P* by 4.6e-6 per cycle and cycling was not steady in 500.
#[test]
fn a_pulsed_sawtooth_is_the_same_cycle_by_every_strategy() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/formulations/prescribed_length-pulses.toml"
    );
    let case = [
        "excitation.u_max=0.32773",
        "excitation.duty=0.01",
        "muscle.tau_act=0.1",
        "model.prescribed_length.mean_length=0.732962",
        "model.prescribed_length.amplitude=0.686777",
        "model.prescribed_length.phase=0.231645",
        "model.prescribed_length.waveform=\"sawtooth\"",
        "model.prescribed_length.shortening_fraction=0.364959",
        "excitation.pulse_frequency=13.6254",
    ];
    let (truth, runs) = every_strategy_at_1e_8(path, &case);
    for (method, periodic, r) in &runs {
        assert!(r.steady);
        if *periodic == "cycling" {
            assert!(r.steady_cycle.unwrap() < 10, "{:?}", r.steady_cycle);
        }
        assert!(
            (r.p_star() / truth - 1.0).abs() < 1e-4,
            "{method} {periodic}"
        );
        let first = runs
            .iter()
            .find(|(m, _, _)| m == method)
            .unwrap()
            .2
            .p_star();
        assert!(
            (r.p_star() / first - 1.0).abs() < 1e-6,
            "{method} {periodic}"
        );
    }
}

/// (c'''') A fuzzed sawtooth on which a corner, found again a little later than CVODE
/// first located it (1.7e-9 s), left an output sample between the two: the restart at the
/// corner then asked for the sample's state outside the step, and every strategy exited 1
/// ("dense_y ... outside the last step"). Now such samples come from the step that ends at
/// the crossing: every method and strategy at rtol 1e-8 runs, is steady, and is within 300
/// rtol of rtol 1e-11 (measured: BDF 1.0e-7, Adams 6.8e-7).
#[test]
fn a_corner_found_again_later_keeps_its_samples() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/formulations/prescribed_length.toml"
    );
    let case = [
        "model.prescribed_length.waveform=sawtooth",
        "model.prescribed_length.mean_length=0.8961",
        "model.prescribed_length.amplitude=0.3957",
        "model.prescribed_length.phase=0.9881",
        "model.prescribed_length.shortening_fraction=0.7662",
        "excitation.frequency=0.7243",
        "excitation.duty=0.7832",
        "excitation.u_max=0.7762",
        "muscle.tau_act=0.0491",
    ];
    let (truth, runs) = every_strategy_at_1e_8(path, &case);
    for (method, periodic, r) in &runs {
        assert!(r.steady, "{method} {periodic}");
        assert!(
            (r.p_star() / truth - 1.0).abs() < 3e-6,
            "{method} {periodic}: {} vs {truth}",
            r.p_star()
        );
        let t = &r.steady_series.t;
        assert!(t.windows(2).all(|w| w[1] > w[0]), "{method} {periodic}");
    }
}

/// (c''''') The sawtooth's corner root function changes sign exactly where the velocity
/// jumps, on the clock's unit circle and off it (the integrated clock's radius is off by
/// about rtol): at radius 0.98, 1 and 1.02, on a grid of phases and 1e-9 either side of each
/// corner, the root function is positive exactly where the drive lengthens (v_m > 0). The
/// old function, c - cos pi (1 - sigma), was exact on the circle only; off it, its zero was
/// up to 1e-9 cycles from the jump at a radius error of 1e-9, and a root the jump set off
/// could come first, its straddling step's work unrefined (1.7e-5 of P* in one fuzzed
/// cycle of `prescribed_mtu` with Adams at rtol 1e-8).
#[test]
fn the_corner_root_is_zero_where_the_velocity_jumps() {
    for sigma in [0.2192, 0.5, 0.8] {
        let sf = format!("model.prescribed_length.shortening_fraction={sigma}");
        let model = load(&["model.prescribed_length.waveform=sawtooth", &sf])
            .build_model()
            .unwrap();
        let m = &*model;
        let v_m = m
            .observables()
            .iter()
            .position(|q| q.name == "v_m")
            .unwrap();
        let mut g = vec![0.0; m.roots().len()];
        let mut obs = vec![0.0; m.observables().len()];
        let corner = PI * (1.0 - sigma);
        let mut thetas: Vec<f64> = (0..1000)
            .map(|k| -PI + 2.0 * PI * k as f64 / 1000.0)
            .collect();
        for c in [corner, -corner] {
            for d in [-1e-9, -1e-12, 1e-12, 1e-9] {
                thetas.push(c + 2.0 * PI * d);
            }
        }
        for r in [0.98, 1.0, 1.02] {
            for &th in &thetas {
                let y = [0.5, r * th.cos(), r * th.sin()];
                m.eval_roots(&y, &mut g);
                m.observe(&y, 0.0, &mut obs);
                let turn = *g.last().unwrap();
                if turn == 0.0 {
                    continue; // at a corner itself, either side
                }
                assert_eq!(
                    turn > 0.0,
                    obs[v_m] > 0.0,
                    "sigma {sigma}, radius {r}, theta {th}: root {turn:e}, v_m {}",
                    obs[v_m]
                );
            }
        }
    }
}

/// (d) The analytic Jacobian and d(power)/dy against central differences, off the unit
/// circle too (where the radial term acts).
#[test]
fn jacobian_matches_differences() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let mut csv = String::from("t,lh\n");
    for j in 0..50 {
        let t = j as f64 / 50.0;
        csv.push_str(&format!(
            "{t},{}\n",
            1.0 + 0.1 * (2.0 * PI * t).sin() + 0.03 * (4.0 * PI * t).cos()
        ));
    }
    std::fs::write(&path, csv).unwrap();
    let file = format!("model.prescribed_length.file={:?}", path.to_str().unwrap());
    for sets in [
        vec!["model.prescribed_length.amplitude=0.2"],
        vec![
            "model.prescribed_length.waveform=sawtooth",
            "model.prescribed_length.shortening_fraction=0.3",
        ],
        vec!["model.prescribed_length.waveform=table", file.as_str()],
    ] {
        let model = load(&sets).build_model().unwrap();
        for (a, q, r) in [(0.4, 0.1, 1.0), (0.9, 0.55, 1.01), (0.2, 0.8, 0.98)] {
            let y = [a, r * (2.0 * PI * q).cos(), r * (2.0 * PI * q).sin()];
            common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
        }
    }
}

/// (e) Bad tables: exit 2, one line, naming the key.
#[test]
fn bad_tables_are_one_line_errors() {
    for (table, expect) in [
        ("amplitude = -0.1", "model.prescribed_length.amplitude"),
        ("amplitude = 0", "model.prescribed_length.amplitude"),
        ("amplitude = 1.0", "model.prescribed_length.amplitude"),
        (
            "mean_length = 0.5\namplitude = 0.6",
            "model.prescribed_length.amplitude",
        ),
        (
            "waveform = \"sawtooth\"\nshortening_fraction = 1.0",
            "model.prescribed_length.shortening_fraction",
        ),
        (
            "waveform = \"sawtooth\"\nshortening_fraction = 0",
            "model.prescribed_length.shortening_fraction",
        ),
        (
            "shortening_fraction = 0.3",
            "model.prescribed_length.shortening_fraction",
        ),
        ("waveform = \"square\"", "model.prescribed_length.waveform"),
        ("waveform = \"sawtoth\"", "did you mean `sawtooth`"),
        ("amplitud = 0.1", "did you mean `amplitude`"),
        ("phase = 1.5", "model.prescribed_length.phase"),
        ("waveform = \"table\"", "model.prescribed_length.file"),
        (
            "waveform = \"table\"\nfile = \"no-such.csv\"",
            "model.prescribed_length.file",
        ),
        (
            "waveform = \"table\"\nfile = \"x.csv\"\namplitude = 0.1",
            "model.prescribed_length.amplitude",
        ),
        ("file = \"x.csv\"", "model.prescribed_length.file"),
    ] {
        common::formulation::check_table_error("prescribed_length", table, expect);
    }
}

/// The shipped example is complete and steady.
#[test]
fn example_is_steady() {
    let lc = LoadedConfig::from_file(
        &common::repo("examples/formulations/prescribed_length.toml"),
        &[],
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    assert_eq!(model.name(), "prescribed_length");
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    assert!(r.p_star() > 0.0);
}

/// Newton shooting holds the drive's clock at its exact start (its phase is neutral, a
/// Floquet multiplier 1) and finds the orbit cycling finds; the gradient by L, X, the duty,
/// u_max and the frequency f matches central differences of Newton-converged P*, for the
/// sine and for the sawtooth (whose corners, where the power jumps, move in time with f).
#[test]
fn shooting_and_gradient_hold_the_clock() {
    shooting_and_gradient(&[]);
    shooting_and_gradient(&[
        "model.prescribed_length.waveform=sawtooth",
        "model.prescribed_length.shortening_fraction=0.6",
    ]);
}

fn shooting_and_gradient(waveform: &[&str]) {
    use workloop::sim::gradient::gradient;
    use workloop::sim::shooting::{shoot, ShootingOptions};
    use workloop::sim::Periodic;
    let mut base = vec![
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
        "excitation.u_max=0.8",
        "model.prescribed_length.amplitude=0.2",
        "model.prescribed_length.phase=0.1",
    ];
    base.extend(waveform);
    let converged = |extra: Option<String>| {
        let mut sets: Vec<&str> = base.to_vec();
        let e = extra.unwrap_or_default();
        if !e.is_empty() {
            sets.push(&e);
        }
        let lc = load(&sets);
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let sh = shoot(
            &*model,
            &settings,
            &model.initial_state(),
            &ShootingOptions::new(1e-11),
        );
        assert!(sh.converged(), "{:?}", sh.outcome);
        (model, settings, sh)
    };
    let (model, settings, sh) = converged(None);
    // The clock is where it started.
    assert_eq!(sh.state[1..], model.initial_state()[1..]);
    // The one Floquet multiplier is the activation's: da/dt is linear in a, at the rate
    // (beta + u (1 - beta)) / tau_act, so a(T) - a*(T) = exp(-(D (beta + u_max (1 - beta))
    // + (1 - D) beta) T / tau_act) (a(0) - a*(0)). The clock's two (1 for its phase,
    // e^{-4 pi} for its radius) are not the cycle's: with them the verdict was "UNSTABLE"
    // whenever rounding put the phase's a hair above 1.
    let act = load(&base).root_parts().unwrap().muscle.activation;
    let (d, u) = (0.6686561136616741, 0.8);
    let exact =
        (-(d * (act.beta + u * (1.0 - act.beta)) + (1.0 - d) * act.beta) / act.tau_act).exp();
    eprintln!(
        "{waveform:?}: Floquet multipliers {:?}, exact {exact:e}",
        sh.floquet
    );
    assert_eq!(sh.floquet.len(), 1);
    // (A multiplier of 1e-14 is a sensitivity that far below atol: measured within 3e-5.)
    assert!((sh.floquet[0].0 / exact - 1.0).abs() < 1e-3 && sh.floquet[0].1 == 0.0);
    assert!(sh.stable);
    let cyc = simulate(&*model, &settings).unwrap();
    let rel = sh.p_star / cyc.p_star() - 1.0;
    eprintln!(
        "{waveform:?}: shooting P* {} vs cycling {}: {rel:e}",
        sh.p_star,
        cyc.p_star()
    );
    assert!(rel.abs() < 1e-8);
    let mut shooting = settings.clone();
    shooting.periodic = Periodic::Shooting;
    let via = simulate(&*model, &shooting).unwrap();
    assert!((via.p_star() / cyc.p_star() - 1.0).abs() < 1e-8);

    let g = gradient(&*model, &settings, &sh.state, &Default::default()).unwrap();
    assert_eq!(g.params.len(), 5);
    for (k, p) in g.params.iter().enumerate() {
        let v = match p.name {
            "duty" => 0.6686561136616741,
            "u_max" => 0.8,
            "mean_length" => 1.0,
            "amplitude" => 0.2,
            "frequency" => 1.0,
            other => panic!("unexpected gradient parameter {other}"),
        };
        let h = 1e-4;
        let at = |x: f64| converged(Some(format!("{}={x:e}", p.key))).2.p_star;
        let fd = (at(v + h) - at(v - h)) / (2.0 * h);
        eprintln!(
            "{waveform:?}: dP*/d{}: {} vs differences {fd} ({:.1e} relative)",
            p.name,
            g.d_p_star[k],
            (g.d_p_star[k] - fd).abs() / fd.abs()
        );
        assert!(
            (g.d_p_star[k] - fd).abs() < 1e-5 * g.p_star.abs() / v,
            "{}: {} vs {fd}",
            p.name,
            g.d_p_star[k]
        );
    }
}

/// An oscillator given to a formulation without one is a warning, one line per source
/// (the file's `[oscillator]` table, each `--set oscillator.*`), and the run goes on; the
/// shipped example, which has none, warns of nothing.
#[test]
fn an_unused_oscillator_is_a_warning_naming_its_source() {
    let d = tempfile::tempdir().unwrap();
    let example =
        std::fs::read_to_string(common::repo("examples/formulations/prescribed_length.toml"))
            .unwrap();
    std::fs::write(d.path().join("plain.toml"), &example).unwrap();
    std::fs::write(
        d.path().join("with.toml"),
        format!("{example}\n[oscillator]\nc1 = 1.1\n"),
    )
    .unwrap();
    let sets = [
        "--set",
        "solver.rtol=1e-6",
        "--set",
        "solver.steady_tol=1e-4",
    ];
    let warnings = |args: &[&str]| {
        let mut all = vec!["simulate"];
        all.extend_from_slice(args);
        all.extend_from_slice(&sets);
        let o = common::run(d.path(), &all);
        assert!(o.status.success(), "{}", common::text(&o.stderr));
        common::text(&o.stderr)
            .lines()
            .filter(|l| l.contains("warning"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert!(warnings(&["plain.toml"]).is_empty());
    let w = warnings(&["with.toml", "--set", "oscillator.c3=0.4"]);
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("with.toml: [oscillator]")
            && w[0].contains("prescribed_length has no oscillator"),
        "{w:?}"
    );
    assert!(w[1].contains("--set oscillator.c3=0.4"), "{w:?}");
    // The table given by --set alone (the file has none): its one line.
    let w = warnings(&["plain.toml", "--set", "oscillator.c1=1.2"]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("--set oscillator.c1=1.2"), "{w:?}");
}
