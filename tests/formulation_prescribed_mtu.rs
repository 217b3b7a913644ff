//! The muscle-tendon unit under a prescribed length (formulation "prescribed_mtu") against
//! what it must reduce to and what it must conserve: `prescribed_length` with the same l(t)
//! as the tendon stiffens (with the measured rate), no net work by the tendon spring over a
//! steady cycle (the fibre's work is the unit's plus what the damper dissipates), without
//! excitation no net work but the damper's, shooting against cycling, the certified
//! reference, a sweep over kT, the gradient (by L, X, D, u_max and f) against central
//! differences, the Jacobian, and the config errors.

mod common;

use common::formulation::PowerOf;
use std::f64::consts::PI;
use workloop::config::LoadedConfig;
use workloop::model::prescribed_mtu::POWER_CE;
use workloop::model::Model;
use workloop::sim::gradient::gradient;
use workloop::sim::shooting::{shoot, ShootingOptions};
use workloop::sim::{simulate, Periodic};

const TIGHT: [&str; 3] = [
    "solver.rtol=1e-10",
    "solver.atol=1e-10",
    "solver.steady_tol=1e-8",
];

/// Newton to 1e-11 needs these: at rtol 1e-10 it stalls near 3e-10 for some orbits (the
/// unexcited sawtooth at damping 0.01).
const TIGHTER: [&str; 3] = [
    "solver.rtol=1e-11",
    "solver.atol=1e-11",
    "solver.steady_tol=1e-9",
];

/// A sine drive with force through most of the cycle (as prescribed_length's shooting test).
const SINE: [&str; 3] = ["excitation.u_max=0.8", "amplitude=0.2", "phase=0.1"];

/// A sawtooth, shortening 60 % of the cycle.
const SAWTOOTH: [&str; 5] = [
    "excitation.u_max=0.8",
    "amplitude=0.2",
    "phase=0.1",
    "waveform=sawtooth",
    "shortening_fraction=0.6",
];

/// The overrides for `formulation`, a drive key `k=v` becoming `model.NAME.k=v`.
fn sets(formulation: &str, drive: &[&str], extra: &[&str]) -> Vec<String> {
    let mut v = vec![format!("model.formulation={formulation}")];
    for d in drive {
        let key = d.split('=').next().unwrap_or(d);
        if key.contains('.') {
            v.push(d.to_string());
        } else {
            v.push(format!("model.{formulation}.{d}"));
        }
    }
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn load(sets: &[String]) -> LoadedConfig {
    LoadedConfig::from_text("", "test", sets).unwrap()
}

/// The Newton-converged steady cycle (shooting from cycling's last cycle): model, settings,
/// start, P*.
fn steady(sets: &[String], tol: f64) -> (Box<dyn Model>, workloop::sim::Settings, Vec<f64>, f64) {
    let lc = load(sets);
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    // Newton from cycling's last cycle, steady or not (without excitation the net work is
    // the damper's small dissipation, and cycling's relative P* criterion may not settle).
    let r = simulate(&*model, &settings).unwrap();
    let sh = shoot(
        &*model,
        &settings,
        &r.last().state_start,
        &ShootingOptions::new(tol),
    );
    assert!(sh.converged(), "{sets:?}: {:?}", sh.outcome);
    (model, settings, sh.state, sh.p_star)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// As kT grows, P* approaches prescribed_length's with the same l(t) at first order in 1/kT,
/// for the sine and the sawtooth; slack_ratio = 0.5 approaches it too (the MTU spans
/// l_s + l(t)). Each P* is Newton-converged (rtol = atol = 1e-10).
#[test]
fn stiff_tendon_converges_to_prescribed_length() {
    for drive in [&SINE[..], &SAWTOOTH[..]] {
        // Newton to 1e-9 (at rtol 1e-10; 1e-11 is below its noise at kT = 1e4).
        let p_rigid = steady(&sets("prescribed_length", drive, &TIGHT), 1e-9).3;
        let mut errors = Vec::new();
        for k in ["1e2", "1e3", "1e4", "1e5"] {
            let kt = format!("k_t={k}");
            let mut d = drive.to_vec();
            d.push(&kt);
            let p = steady(&sets("prescribed_mtu", &d, &TIGHT), 1e-9).3;
            errors.push(rel(p, p_rigid));
        }
        let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log10()).collect();
        eprintln!(
            "{drive:?}: prescribed_length P* {p_rigid}; relative P* change at kT = 1e2 .. 1e5: \
             {errors:?}; orders {orders:?}"
        );
        // From kT = 1e3 on, the asymptotic first order (kT = 1e2 to 1e3 is not yet: 0.83
        // for the sine).
        for o in &orders[1..] {
            assert!((o - 1.0).abs() < 0.05, "order {o} ({errors:?})");
        }
        assert!(errors[3] < 1e-5, "{errors:?}");
        let mut d = drive.to_vec();
        d.extend(["k_t=1e5", "slack_ratio=0.5"]);
        let p = steady(&sets("prescribed_mtu", &d, &TIGHT), 1e-9).3;
        eprintln!("slack_ratio 0.5, kT = 1e5: {:e}", rel(p, p_rigid));
        assert!(rel(p, p_rigid) < 2.0 * errors[3], "{p} vs {p_rigid}");
    }
}

/// The works of the four elements over one period from `y0`, and the unit's: each CVODE's
/// quadrature of that observable's power.
fn element_works(
    model: &dyn Model,
    settings: &workloop::sim::Settings,
    y0: &[f64],
) -> (f64, [f64; 4]) {
    let mut settings = settings.clone();
    settings.max_cycles = 1;
    settings.min_cycles = 0;
    settings.periodic = Periodic::Cycling;
    let work_of = |index: usize| {
        let m = PowerOf {
            model,
            index,
            y0: y0.to_vec(),
        };
        simulate(&m, &settings).unwrap().last().work
    };
    (work_of(7), [0, 1, 2, 3].map(|k| work_of(POWER_CE + k)))
}

/// Over the Newton-converged steady cycle the tendon spring and the parallel elastic element
/// return what they store; the contractile element's work is the unit's plus the damper's
/// dissipation; the four add up to the unit's. At rtol = atol = 1e-11 (measured: the
/// sawtooth's works, whose integrands jump at the corners, add up to the unit's to 3.3e-9,
/// at 1e-10 to 3.3e-9 too, at 1e-12 to 1.9e-10).
#[test]
fn tendon_does_no_net_work_over_the_steady_cycle() {
    let tighter = [
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
    ];
    for drive in [&SINE[..], &SAWTOOTH[..]] {
        let (model, settings, y, _) = steady(&sets("prescribed_mtu", drive, &tighter), 1e-11);
        let (w, [ce, pe, tendon, damper]) = element_works(&*model, &settings, &y);
        eprintln!(
            "{drive:?}: W = {w:e} J; W_ce = {ce:e}, W_pe = {pe:e}, W_tendon = {tendon:e}, \
             W_damper = {damper:e}; W_tendon/W = {:e}, W_pe/W = {:e}, W_damper/W = {:e}, \
             (sum - W)/W = {:e}",
            tendon / w,
            pe / w,
            damper / w,
            (ce + pe + tendon + damper - w) / w
        );
        assert!((tendon / w).abs() < 1e-8, "tendon {tendon} of {w}");
        assert!((pe / w).abs() < 1e-8, "pe {pe} of {w}");
        assert!(damper < 0.0 && -damper / w < 1e-2, "damper {damper} of {w}");
        assert!(((ce + pe + tendon + damper) - w).abs() / w < 1e-8);
        assert!(rel(ce, w - damper) < 1e-8, "{ce} vs {}", w - damper);
    }
}

/// Without excitation (u_max = 0) the contractile element does nothing and the elastic
/// elements return what they store: the unit's net work per steady cycle is the damper's
/// dissipation alone, which vanishes with the damping.
#[test]
fn no_excitation_no_net_work_but_the_dampers() {
    for drive in [
        &["amplitude=0.3", "excitation.u_max=0"][..],
        &[
            "waveform=sawtooth",
            "shortening_fraction=0.25",
            "amplitude=0.35",
            "mean_length=1.2",
            "phase=0.3",
            "excitation.u_max=0",
        ][..],
    ] {
        let mut dissipated = Vec::new();
        for beta in ["0.1", "0.01"] {
            let b = format!("damping={beta}");
            let mut d = drive.to_vec();
            d.push(&b);
            let (model, settings, y, _) = steady(&sets("prescribed_mtu", &d, &TIGHTER), 1e-11);
            let (w, [ce, pe, tendon, damper]) = element_works(&*model, &settings, &y);
            let scale = model.work_scale();
            eprintln!(
                "{d:?}: W = {:e} F0 l0; W_ce = {ce:e}, W_pe = {:e}, W_tendon = {:e}, \
                 W_damper = {:e} F0 l0; (W - W_damper)/(F0 l0) = {:e}",
                w / scale,
                pe / scale,
                tendon / scale,
                damper / scale,
                (w - damper) / scale
            );
            // The passive force does work: the control that the loop is not trivially zero.
            let lc = load(&sets("prescribed_mtu", &d, &TIGHTER));
            let r = simulate(&*model, &lc.settings(&*model)).unwrap();
            let fp = r.steady_series.column("FP").unwrap();
            assert!(fp.iter().cloned().fold(0.0, f64::max) > 0.01);
            assert_eq!(ce, 0.0);
            assert!(damper <= 0.0);
            assert!(
                (w - damper).abs() < 100.0 * 1e-10 * scale,
                "W {w:e}, damper {damper:e}"
            );
            dissipated.push(-damper / scale);
        }
        // The dissipation falls with beta_T (the tendon's stretch rate is set by its
        // stiffness, not by the damper, so about in proportion).
        eprintln!("dissipation at beta_T = 0.1, 0.01: {dissipated:?} F0 l0");
        assert!(dissipated[1] < 0.2 * dissipated[0], "{dissipated:?}");
    }
}

/// Newton shooting holds the clock and finds the orbit cycling finds; the gradient by L, X,
/// D, u_max and f matches central differences of Newton-converged P*.
#[test]
fn shooting_and_gradient_match_cycling_and_differences() {
    for drive in [&SINE[..], &SAWTOOTH[..]] {
        let tight = [
            "solver.rtol=1e-11",
            "solver.atol=1e-11",
            "solver.steady_tol=1e-9",
        ];
        let base = sets("prescribed_mtu", drive, &tight);
        let lc = load(&base);
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let cyc = simulate(&*model, &settings).unwrap();
        let sh = shoot(
            &*model,
            &settings,
            &model.initial_state(),
            &ShootingOptions::new(1e-11),
        );
        assert!(sh.converged(), "{:?}", sh.outcome);
        assert_eq!(sh.state[2..], model.initial_state()[2..]);
        let r = rel(sh.p_star, cyc.p_star());
        eprintln!(
            "{drive:?}: shooting P* {} vs cycling {}: {r:e}",
            sh.p_star,
            cyc.p_star()
        );
        assert!(r < 1e-8);
        let g = gradient(&*model, &settings, &sh.state, &lc.param_sens(&*model)).unwrap();
        assert_eq!(g.params.len(), 5);
        for (k, p) in g.params.iter().enumerate() {
            let v = lc.get(p).unwrap();
            let at = |x: f64| {
                let mut s = base.clone();
                s.push(format!("{}={x:e}", p.key));
                steady(&s, 1e-11).3
            };
            // Central differences at steps 3h and h, Richardson-extrapolated (error O(h^4)):
            // the sawtooth's P* scatters between Newton-converged orbits at rtol 1e-11, which
            // a plain difference at a small step amplifies (dP*/dD: -62.42839 at step 1e-4,
            // 2.9e-6 relative off, -62.43281 at 1e-3, -62.46967 at 3e-3, extrapolated
            // -62.42820, the sensitivities' -62.42821).
            let h = 1e-3 * v.abs();
            let diff = |h: f64| (at(v + h) - at(v - h)) / (2.0 * h);
            let fd = (9.0 * diff(h) - diff(3.0 * h)) / 8.0;
            eprintln!(
                "{drive:?}: dP*/d{} = {} vs differences {fd} ({:.1e} relative)",
                p.name,
                g.d_p_star[k],
                rel(g.d_p_star[k], fd)
            );
            assert!(
                (g.d_p_star[k] - fd).abs() < 1e-5 * g.p_star.abs() / v,
                "{}: {} vs {fd}",
                p.name,
                g.d_p_star[k]
            );
        }
    }
}

/// The analytic Jacobian and d(power)/dy against central differences, for the three
/// waveforms, off the unit circle too.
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
    let file = format!("file={:?}", path.to_str().unwrap());
    for drive in [
        vec!["amplitude=0.2"],
        vec!["waveform=sawtooth", "shortening_fraction=0.3"],
        vec!["waveform=table", file.as_str()],
    ] {
        let model = load(&sets("prescribed_mtu", &drive, &["scaling.lambda=10"]))
            .build_model()
            .unwrap();
        let l0 = model.states()[1].scale;
        let mut obs = vec![0.0; model.observables().len()];
        // (a, q, clock radius, tendon strain): the fibre at l_mtu - l_s (1 + strain), so
        // that the tendon carries a force of the fibre's order (slack_ratio 1: l_s = l0).
        for (a, q, r, strain) in [
            (0.4, 0.1, 1.0, 0.02),
            (0.9, 0.55, 1.01, 0.035),
            (0.2, 0.8, 0.98, 0.005),
            (0.0, 0.3, 1.0, 0.01),
        ] {
            let mut y = [a, l0, r * (2.0 * PI * q).cos(), r * (2.0 * PI * q).sin()];
            model.observe(&y, 0.7, &mut obs);
            y[1] = obs[11] - l0 * (1.0 + strain);
            common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
        }
    }
}

/// `reference` certifies P*, the work and the cycle start of the sine's steady cycle, and
/// its P* is shooting's within CVODES' tolerance.
#[test]
fn reference_certifies_the_sine() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("c.toml");
    std::fs::write(
        &config,
        "[model]\nformulation = \"prescribed_mtu\"\n[model.prescribed_mtu]\n\
         amplitude = 0.2\nphase = 0.1\n[excitation]\nu_max = 0.8\n",
    )
    .unwrap();
    let out = common::run(
        dir.path(),
        &["reference", config.to_str().unwrap(), "--json"],
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", common::text(&out.stderr)));
    let p = &j["p_star"];
    let (value, error, digits) = (
        p["value"].as_f64().unwrap(),
        p["error"].as_f64().unwrap(),
        p["digits"].as_u64().unwrap(),
    );
    let start: Vec<u64> = j["cycle_start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["digits"].as_u64().unwrap())
        .collect();
    eprintln!(
        "reference P* {value:.15} +- {error:.1e} ({digits} digits), work {} digits, cycle start digits {start:?}",
        j["work"]["digits"]
    );
    assert_eq!(p["converged"], true);
    assert_eq!(j["work"]["converged"], true);
    assert!(digits >= 10, "{digits}");
    for c in j["cycle_start"].as_array().unwrap() {
        assert_eq!(c["converged"], true, "{c}");
    }
    let lc = LoadedConfig::from_file(
        &config,
        &["solver.rtol=1e-11".into(), "solver.atol=1e-11".into()],
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let sh = shoot(
        &*model,
        &lc.settings(&*model),
        &model.initial_state(),
        &ShootingOptions::new(1e-11),
    );
    eprintln!(
        "shooting at rtol 1e-11: {} ({:e} relative)",
        sh.p_star,
        rel(sh.p_star, value)
    );
    assert!(rel(sh.p_star, value) < 1e-8);
}

/// The shipped example, a sawtooth: its velocity, and so the power, jumps at the corners,
/// and the work is nearly a quadrature (issue 16). The reference certifies 12 digits of P*,
/// the work and every cycle-start component (exit 0), all three methods agreeing.
#[test]
fn reference_certifies_the_shipped_sawtooth() {
    let base = common::repo("examples/formulations/prescribed_mtu.toml");
    let lc = LoadedConfig::from_file(&base, &[]).unwrap();
    let model = lc.build_model().unwrap();
    let r = workloop::reference::ladder::reference(
        &*model,
        &lc.settings(&*model),
        &workloop::reference::ladder::DEFAULT_RTOLS,
        &[0.0, 0.25, 0.5],
    )
    .unwrap();
    eprintln!(
        "sawtooth unit: P* {} +- {:.1e} ({} digits), rk8 - rk6 {:.1e}",
        r.p_star.value,
        r.p_star.error,
        r.p_star.digits,
        r.rk8.p_star.value - r.rk6.p_star.value
    );
    assert!(r.converged, "{:?}", r.warnings);
    for e in [&r.p_star, &r.work].into_iter().chain(&r.cycle_start) {
        assert!(e.converged && e.digits >= 12, "{e:?}");
    }
    assert!(r.agreement.iter().all(|a| a.agrees), "{:?}", r.agreement);
}

/// A sweep over kT: its runs are the single simulations.
#[test]
fn sweep_over_the_tendon_stiffness() {
    let base = common::repo("examples/formulations/prescribed_mtu.toml");
    let values = [20.0, 35.0, 200.0];
    let p = common::sweep_p_star(&base, "model.prescribed_mtu.k_t", "20.0, 35.0, 200.0");
    assert_eq!(p.len(), values.len());
    for (k, v) in values.iter().enumerate() {
        let lc =
            LoadedConfig::from_file(&base, &[format!("model.prescribed_mtu.k_t={v}")]).unwrap();
        let model = lc.build_model().unwrap();
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        eprintln!("kT = {v}: sweep P* {} vs simulate {}", p[k], r.p_star());
        assert_eq!(p[k], r.p_star(), "kT = {v}");
    }
    // Stiffer tendon, nearer prescribed_length's 58.088 W/kg: P* is monotone here.
    assert!(p[0] != p[1] && p[1] != p[2]);
}

/// Bad tables: exit 2, one line, naming the key.
#[test]
fn bad_tables_are_one_line_errors() {
    for (table, expect) in [
        ("k_t = 0", "model.prescribed_mtu.k_t"),
        ("k_t = 1e7", "model.prescribed_mtu.k_t"),
        ("damping = nan", "model.prescribed_mtu.damping"),
        ("slack_ratio = -1", "model.prescribed_mtu.slack_ratio"),
        ("slack_ratio = \"long\"", "model.prescribed_mtu.slack_ratio"),
        ("kt = 35", "did you mean `k_t`"),
        ("amplitud = 0.1", "did you mean `amplitude`"),
        ("amplitude = 1.0", "model.prescribed_mtu.amplitude"),
        (
            "shortening_fraction = 0.3",
            "model.prescribed_mtu.shortening_fraction",
        ),
        ("waveform = \"square\"", "model.prescribed_mtu.waveform"),
        ("phase = 1.5", "model.prescribed_mtu.phase"),
        ("waveform = \"table\"", "model.prescribed_mtu.file"),
        ("file = \"x.csv\"", "model.prescribed_mtu.file"),
    ] {
        common::formulation::check_table_error("prescribed_mtu", table, expect);
    }
}

/// A table is samples in seconds over one period of the configured f: at another f it is
/// another trajectory, so dP*/df is not defined by it and is NaN (D and u_max are given).
#[test]
fn a_table_has_no_frequency_derivative() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let mut csv = String::from("t,lh\n");
    for j in 0..40 {
        let t = j as f64 / 40.0;
        csv.push_str(&format!("{t},{}\n", 1.0 + 0.1 * (2.0 * PI * t).sin()));
    }
    std::fs::write(&path, csv).unwrap();
    let file = format!("file={:?}", path.to_str().unwrap());
    let lc = load(&sets("prescribed_mtu", &["waveform=table", &file], &[]));
    let model = lc.build_model().unwrap();
    assert!(!model.depends_on_frequency());
    let settings = lc.settings(&*model);
    let g = gradient(
        &*model,
        &settings,
        &model.initial_state(),
        &lc.param_sens(&*model),
    )
    .unwrap();
    let names: Vec<&str> = g.params.iter().map(|p| p.name).collect();
    assert_eq!(names, ["duty", "u_max", "frequency"]);
    assert!(g.d_p_star[0].is_finite() && g.d_p_star[1].is_finite());
    assert!(g.d_p_star[2].is_nan());
}

/// The replay check for the muscle-tendon unit: `series_elastic`'s steady cycle on
/// the oscillator (rtol = atol = 1e-12), its MTU length sampled at N points per cycle and
/// replayed through `prescribed_mtu` with `waveform = "table"` (the table's lh is
/// (l_mtu - l_s)/l0, the same tendon and muscle), gives the oscillator model's force and
/// P*: the two share one muscle-tendon unit. P* and the force at the samples are asserted to
/// 1e-8 (relative, and of F0; as for the root model's replay in
/// `formulation_prescribed_length.rs`). Measured: N = 16,000: P* 2.9e-10 relative, force
/// 6.6e-10 F0; N = 32,000: 2.1e-10 and 6.4e-10 (the tendon smooths the force, which the
/// root model's replay gets only to 9.3e-9 F0).
#[test]
fn replayed_series_elastic_cycle_gives_its_force_and_power() {
    let tight = [
        "solver.rtol=1e-12",
        "solver.atol=1e-12",
        "solver.steady_tol=1e-10",
    ];
    let tendon = ["slack_ratio=1.0", "k_t=35.0", "damping=0.1"];
    for n in [16000u32, 32000] {
        let samples = format!("output.samples_per_cycle={n}");
        let mut osc_extra: Vec<&str> = tight.to_vec();
        osc_extra.push(&samples);
        let osc = load(&sets("series_elastic", &tendon, &osc_extra));
        let om = osc.build_model().unwrap();
        let or = simulate(&*om, &osc.settings(&*om)).unwrap();
        assert!(or.steady);
        let ts = &or.steady_series;
        let t0 = or.last().t_start;
        let l0 = osc.config.muscle.l0;
        let l_s = 1.0 * l0;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cycle.csv");
        let mut csv = String::from("t,lh\n");
        for (t, l) in ts.t.iter().zip(ts.column("l_mtu").unwrap()) {
            csv.push_str(&format!("{:.17e},{:.17e}\n", t - t0, (l - l_s) / l0));
        }
        std::fs::write(&path, csv).unwrap();

        let file = format!("file={:?}", path.to_str().unwrap());
        let mut drive: Vec<&str> = tendon.to_vec();
        drive.extend(["waveform=table", &file]);
        let mtu = load(&sets("prescribed_mtu", &drive, &osc_extra));
        let mm = mtu.build_model().unwrap();
        let mr = simulate(&*mm, &mtu.settings(&*mm)).unwrap();
        assert!(mr.steady);
        let d_p = rel(mr.p_star(), or.p_star());
        let a = ts.column("F_norm").unwrap();
        let b = mr.steady_series.column("F_norm").unwrap();
        let d_f = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "replay N = {n}: P* {} vs series_elastic {} ({d_p:.1e} relative), max |dF/F0| {d_f:.1e}",
            mr.p_star(),
            or.p_star()
        );
        assert!(d_p < 1e-8, "N = {n}: {d_p:e}");
        assert!(d_f < 1e-8, "N = {n}: {d_f:e}");
    }
}

/// A fuzzed sawtooth (drive keys short, as `sets` takes them) on which the old fibre
/// solver's bounce moved P* by 1e-3 between rtol 1e-10 and 1e-11.
const FUZZED_FIRST: [&str; 12] = [
    "mean_length=1.083",
    "amplitude=0.2974",
    "phase=0.9501",
    "shortening_fraction=0.4548",
    "excitation.frequency=2.8481",
    "excitation.duty=0.4568",
    "excitation.u_max=0.6526",
    "muscle.tau_act=0.04524",
    "muscle.strain_rate_max=4.454",
    "slack_ratio=0.7971",
    "k_t=21.47",
    "damping=0.0711",
];

/// A fuzzed sawtooth on which Adams at rtol 1e-8 was 3.7e-5 off P* (roots the corner's
/// jump set off, located a rounding before it).
const FUZZED_THIRD: [&str; 10] = [
    "mean_length=1.2453",
    "amplitude=0.7543",
    "phase=0.757",
    "shortening_fraction=0.5338",
    "excitation.frequency=6.7555",
    "excitation.duty=0.4368",
    "excitation.u_max=0.3185",
    "slack_ratio=0.6355",
    "k_t=22.833",
    "damping=0.0498",
];

/// Three fuzzed sawtooth configs. On the first two the fibre's equilibrium solver once
/// returned a velocity that was not a root (Newton bouncing between the flat tails of the
/// force balance; tests/formulation_series_elastic.rs checks the balance itself). On the
/// first, rtol 1e-11 and 1e-12 found P* 1e-3 away from 1e-8 to 1e-10 (a spurious fibre jump
/// during the off-phase); on the second, every tolerance from 1e-7 to 1e-11 failed with
/// CV_TOO_MUCH_WORK in the first cycle. On the third, Adams at 1e-8 was 3.7e-5 off: the
/// fibre's breakpoints, which its velocity jumps across at a corner, were located a rounding
/// before the corner from the interpolant of the step straddling it (now that step is
/// integrated again, as at the corner itself). Now each converges in tolerance: P* at rtol
/// 1e-8 and 1e-10, both methods, within 300 rtol of BDF at rtol 1e-12. Measured, relative,
/// at 1e-8 and 1e-10: BDF 4.8e-7 and 3.2e-9, Adams 9.0e-8 and 1.3e-9 on the first; BDF
/// 2.3e-7 and 1.0e-9, Adams 1.0e-7 and 1.1e-9 on the second; BDF 9.8e-7 and 1.9e-8, Adams
/// 6.8e-7 (3.7e-5 before) and 5.2e-9 on the third.
#[test]
fn fuzzed_sawtooths_converge_in_tolerance() {
    let second = [
        "mean_length=1.0391",
        "amplitude=0.2336",
        "phase=0.8491",
        "shortening_fraction=0.8449",
        "excitation.frequency=2.1704",
        "excitation.duty=0.3221",
        "excitation.u_max=0.5139",
        "slack_ratio=1.2511",
        "k_t=56.609",
        "damping=0.2078",
    ];
    for case in [&FUZZED_FIRST[..], &second[..], &FUZZED_THIRD[..]] {
        let mut drive = case.to_vec();
        drive.extend(["waveform=sawtooth", "solver.periodic=cycling"]);
        let p_star = |method: &str, rtol: f64| {
            let tol = [
                format!("solver.method={method}"),
                format!("solver.rtol={rtol:e}"),
                format!("solver.atol={rtol:e}"),
                format!("solver.steady_tol={:e}", 100.0 * rtol),
            ];
            let tol: Vec<&str> = tol.iter().map(|s| s.as_str()).collect();
            let lc = load(&sets("prescribed_mtu", &drive, &tol));
            let model = lc.build_model().unwrap();
            let r = simulate(&*model, &lc.settings(&*model))
                .unwrap_or_else(|e| panic!("{method} at {rtol:e}: {e}"));
            assert!(r.steady, "{method} at {rtol:e}: not steady");
            r.p_star()
        };
        let p_ref = p_star("bdf", 1e-12);
        for method in ["bdf", "adams"] {
            for rtol in [1e-8, 1e-10] {
                let p = p_star(method, rtol);
                eprintln!("{method} at {rtol:e}: {:.2e} of P* {p_ref}", rel(p, p_ref));
                assert!(
                    rel(p, p_ref) < 300.0 * rtol,
                    "{method} at {rtol:e}: {p} vs {p_ref}"
                );
            }
        }
    }
}

/// The first and third fuzzed sawtooths of `fuzzed_sawtooths_converge_in_tolerance` (and
/// the shipped example) against an independent peer, `tests/peers/prescribed_mtu.py`:
/// scipy's Radau at rtol 1e-11 on the README's equations with the exact time as the clock,
/// each piece between an excitation edge and a corner integrated on its own, the fibre
/// velocity by brentq. The same cycles from rest (plain cycling at rtol 1e-11): the last
/// cycle's work agrees to 1e-7 relative, the end state to 1e-6 of each scale (measured:
/// 4.3e-10, 4.5e-9 and 2.2e-9; the peer takes 3 to 8 s each). This is the check of which of
/// the first case's two tolerance-dependent P* was right: -112.73148, not -112.61933. Fails
/// (does not skip) without /usr/bin/python3 and scipy.
#[test]
fn scipy_peer_agrees_on_sawtooths() {
    let cases: [&[&str]; 3] = [&FUZZED_FIRST, &FUZZED_THIRD, &[]];
    use common::formulation::{derived, parameter};
    for case in cases {
        let mut drive = case.to_vec();
        drive.extend(["waveform=sawtooth", "solver.periodic=cycling"]);
        let file = common::repo("examples/formulations/prescribed_mtu.toml");
        let text = std::fs::read_to_string(&file).unwrap();
        let lc = LoadedConfig::from_text(
            &text,
            "prescribed_mtu.toml",
            &sets("prescribed_mtu", &drive, &TIGHTER),
        )
        .unwrap();
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let r = simulate(&*model, &settings).unwrap();
        assert!(r.steady, "{case:?}");
        let m = &*model;
        let y0 = m.initial_state();
        let mut spec = serde_json::json!({
            "f0": derived(m, "f0"), "l0": derived(m, "l0"), "v_scale": derived(m, "v_scale"),
            "muscle_mass": derived(m, "muscle_mass"), "l_s": derived(m, "l_s"),
            "tau_act": parameter(m, "tau_act"), "beta": parameter(m, "beta"),
            "k_t": parameter(m, "k_t"), "damping": parameter(m, "damping"),
            "mean_length": parameter(m, "mean_length"), "amplitude": parameter(m, "amplitude"),
            "phase": parameter(m, "phase"), "sigma": parameter(m, "shortening_fraction"),
            "frequency": settings.wave.frequency, "duty": settings.wave.duty,
            "u_max": settings.wave.u_max, "a0": y0[0], "l_m0": y0[1],
            "cycles": r.cycles.len(), "rtol": 1e-11,
        });
        for (k, v) in common::peer::curves(m).as_object().unwrap() {
            spec[k] = v.clone();
        }
        let (peer, seconds) = common::peer::run("prescribed_mtu.py", &spec);
        let w_peer = peer["work"].as_f64().unwrap();
        let w = r.last().work;
        eprintln!(
            "{case:?}: work of cycle {}: {w:e} vs the peer's {w_peer:e} ({:.1e} relative); \
             P* {} vs {}; the peer took {seconds:.1} s",
            r.cycles.len() - 1,
            rel(w, w_peer),
            r.p_star(),
            peer["p_star"]
        );
        assert!(rel(w, w_peer) < 1e-7, "{w} vs {w_peer}");
        // [a, l_m]: the peer has no clock.
        common::peer::check_end_state(m, &r, &peer, 2);
    }
}

/// A fuzzed sawtooth whose drive starts 1.3e-3 cycles before a corner (phase 0.3459,
/// sigma 0.3055: the corner at 0.34725, 0.3 ms into the run). Newton shooting's first period
/// map restarted at that corner 100,001 times, its root function within rounding of zero at
/// every restart state, and failed ("a root function chatters at zero"; the run fell back
/// to cycling after 7.9 s). A corner is crossed once each way: found again the same way
/// within a few steps of a restart at it, it is now set aside for the rest of the segment.
/// Shooting converges, and P* is within 300 rtol of cycling at rtol 1e-11.
#[test]
fn a_corner_at_the_start_does_not_chatter() {
    let drive = [
        "waveform=sawtooth",
        "mean_length=0.9086",
        "amplitude=0.2318",
        "phase=0.3459",
        "shortening_fraction=0.3055",
        "excitation.frequency=4.6724",
        "excitation.duty=0.6603",
        "excitation.u_max=0.3446",
        "muscle.strain_rate_max=5.0",
        "slack_ratio=0.5019",
        "k_t=35.877",
        "damping=0.0215",
    ];
    let run = |extra: &[&str]| {
        let lc = load(&sets("prescribed_mtu", &drive, extra));
        let model = lc.build_model().unwrap();
        simulate(&*model, &lc.settings(&*model)).unwrap()
    };
    let reference = run(&[
        "solver.periodic=cycling",
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
    ]);
    let shot = run(&[
        "solver.periodic=shooting",
        "solver.rtol=1e-8",
        "solver.atol=1e-8",
        "solver.steady_tol=1e-6",
    ]);
    let sh = shot.shooting.as_ref().unwrap();
    assert!(sh.converged(), "{:?}", sh.outcome);
    let err = rel(shot.p_star(), reference.p_star());
    eprintln!(
        "shooting in {} periods: P* {} vs {} ({err:.1e})",
        sh.periods,
        shot.p_star(),
        reference.p_star()
    );
    assert!(err < 3e-6, "{err:e}");
}
