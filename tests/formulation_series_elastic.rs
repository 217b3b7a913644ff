//! The muscle with a tendon (formulation "series_elastic") against what it must reduce to
//! and what it must conserve: the root model as the tendon stiffens (with the measured rate),
//! no net work by the tendon spring over a steady cycle (so the fibre's work is the MTU's
//! plus what the tendon damper dissipates), an independent scipy integration of the same
//! equations, its Jacobian and gradient against differences, and its config errors.

mod common;

use workloop::config::LoadedConfig;
use workloop::model::series_elastic::{POWER_CE, POWER_DAMPER, POWER_PE, POWER_TENDON};
use workloop::model::Model;
use workloop::sim::shooting::{shoot, ShootingOptions};
use workloop::sim::{simulate, RunResult};

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=series_elastic".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

fn run(sets: &[&str]) -> (RunResult, Box<dyn Model>, LoadedConfig) {
    let lc = load(sets);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady, "not steady: {sets:?}");
    (r, model, lc)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const TIGHT: [&str; 3] = [
    "solver.rtol=1e-10",
    "solver.atol=1e-10",
    "solver.steady_tol=1e-8",
];

/// As kT grows the tendon's strain, and with it everything the tendon changes, falls as
/// 1/kT: the relative change of P* from the root model's is first order in 1/kT. Measured
/// (default config, slack_ratio 1, rtol = atol = 1e-10): 4.74e-3, 4.43e-4, 4.40e-5,
/// 4.39e-6 at kT = 1e2 ... 1e5, local orders 1.03, 1.003, 1.0003. The geometry (the wall moved out by l_s) makes the limit the root model for
/// any slack ratio; slack_ratio = 0.5 is checked to approach it too.
#[test]
fn stiff_tendon_converges_to_the_root_model_at_first_order() {
    let root = LoadedConfig::from_text("", "test", &TIGHT.map(String::from)).unwrap();
    let rm = root.build_root().unwrap();
    let p_root = simulate(&rm, &root.settings(&rm)).unwrap().p_star();
    let mut errors = Vec::new();
    for k in ["1e2", "1e3", "1e4", "1e5"] {
        let kt = format!("model.series_elastic.k_t={k}");
        let mut sets = vec![kt.as_str()];
        sets.extend(TIGHT);
        let (r, _, _) = run(&sets);
        errors.push(rel(r.p_star(), p_root));
    }
    eprintln!("relative P* change from the root model at kT = 1e2, 1e3, 1e4, 1e5: {errors:?}");
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log10()).collect();
    eprintln!("orders: {orders:?}");
    for o in &orders {
        assert!((o - 1.0).abs() < 0.1, "order {o} ({errors:?})");
    }
    assert!(errors[3] < 1e-5, "{errors:?}");
    let mut sets = vec![
        "model.series_elastic.k_t=1e5",
        "model.series_elastic.slack_ratio=0.5",
    ];
    sets.extend(TIGHT);
    let (r, _, _) = run(&sets);
    assert!(rel(r.p_star(), p_root) < 5e-6, "{} vs {p_root}", r.p_star());
}

/// Over the steady cycle (a Newton-converged orbit) the tendon spring returns what it stores:
/// its net work is zero to the orbit's closure; the parallel elastic element's too. So the
/// contractile element's work is the MTU's plus the tendon damper's dissipation, and the
/// four elements' works add up to the MTU's. Each work is CVODE's quadrature of that
/// element's power over one period (rtol = atol = 1e-10). Measured (default config):
/// W_tendon / W = -1.4e-9, W_pe / W = -1.1e-9, the damper dissipates 0.058 % of W, the sum
/// of the four against W: 5.9e-9.
#[test]
fn tendon_does_no_net_work_over_the_steady_cycle() {
    // Newton at 1e-12 starts from plain cycling's last cycle, as when these figures were
    // measured (1e-12 is near the noise floor of rtol 1e-10: another start may stall there).
    let (r, model, lc) = run(&[TIGHT[0], TIGHT[1], TIGHT[2], "solver.periodic=cycling"]);
    let settings = lc.settings(&*model);
    let sh = shoot(
        &*model,
        &settings,
        &r.last().state_start,
        &ShootingOptions::new(1e-12),
    );
    assert!(sh.converged(), "shooting did not converge");
    let work_of = |index| common::formulation::cycle_work_of(&*model, &settings, &sh.state, index);
    let w = work_of(7);
    let (ce, pe, tendon, damper) = (
        work_of(POWER_CE),
        work_of(POWER_PE),
        work_of(POWER_TENDON),
        work_of(POWER_DAMPER),
    );
    eprintln!(
        "W = {w:e} J; W_ce = {ce:e}, W_pe = {pe:e}, W_tendon = {tendon:e}, W_damper = {damper:e}; \
         W_tendon/W = {:e}, W_damper/W = {:e}, (sum - W)/W = {:e}",
        tendon / w,
        damper / w,
        (ce + pe + tendon + damper - w) / w
    );
    assert!((tendon / w).abs() < 1e-8, "tendon {tendon} of {w}");
    assert!((pe / w).abs() < 1e-8, "pe {pe} of {w}");
    assert!(damper < 0.0 && -damper / w < 1e-2, "damper {damper} of {w}");
    assert!(((ce + pe + tendon + damper) - w).abs() / w < 1e-8);
    assert!(rel(ce, w - damper) < 1e-8, "{ce} vs {}", w - damper);
}

/// The same equations integrated by scipy (tests/peers/series_elastic.py: its own Bézier
/// evaluation, brentq for the fibre velocity, Radau at rtol 1e-11, the work as a state),
/// from the same initial state for as many cycles as the Rust run took: the last cycle's
/// work agrees to 1e-7 relative (measured: 7.6e-9; P* 62.074097756 against 62.074098228
/// W/kg), the end state to 1e-6 of each scale. The peer takes about 18 s.
/// Fails (does not skip) without /usr/bin/python3 and scipy: scripts/install-deps installs
/// python3-scipy.
#[test]
fn scipy_peer_agrees() {
    // A trajectory from rest, cycle for cycle: plain cycling (accelerated cycles jump).
    let (r, model, lc) = run(&[TIGHT[0], TIGHT[1], TIGHT[2], "solver.periodic=cycling"]);
    let settings = lc.settings(&*model);
    let d = |n: &str| common::formulation::derived(&*model, n);
    let p = |n: &str| common::formulation::parameter(&*model, n);
    let extra = serde_json::json!({
        "l_s": d("l_s"), "span": d("l_span"), "k_t": p("k_t"), "damping": p("damping"),
    });
    common::peer::check_run("series_elastic.py", &*model, &settings, &r, extra, 1e-7);
}

/// The Jacobian (through the implicit fibre velocity) against central differences of the
/// right-hand side, at states in the active and in the passive regime.
#[test]
fn jacobian_matches_central_differences() {
    let lc = load(&["scaling.lambda=10"]);
    let model = lc.build_model().unwrap();
    let n = model.states().len();
    let l0 = 0.2;
    let y0 = model.initial_state();
    for (y, u) in [
        (vec![0.6, 1.07 * l0, y0[2] - 0.04 * l0, -0.8 * l0], 1.0),
        (vec![0.2, 0.93 * l0, y0[2] + 0.02 * l0, 0.5 * l0], 0.0),
        (vec![0.05, 1.2 * l0, y0[2] - 0.25 * l0, 0.3 * l0], 0.0),
    ] {
        // Row by row (the rows have different units), and d(power)/dy by the helper's rule.
        common::formulation::check_jacobian(&*model, &y, u, 1e-6);
        // d(power)/dy, also to 1e-6 of max(|FD|, 1e-3 F0 l0).
        let mut dp = vec![0.0; n];
        model.d_power_dy(&y, u, &mut dp);
        for j in 0..n {
            let h = 1e-6 * model.states()[j].scale;
            let (mut yp, mut ym) = (y.clone(), y.clone());
            yp[j] += h;
            ym[j] -= h;
            let fd = (model.power(&yp, u) - model.power(&ym, u)) / (2.0 * h);
            assert!(
                (dp[j] - fd).abs() < 1e-6 * fd.abs().max(1e-3 * model.work_scale()),
                "dP/dy{j}: {} vs {fd}",
                dp[j]
            );
        }
    }
}

/// dP*/d(c1, c2, c3, f_d) from the sensitivities against central differences of P* from
/// Newton-converged orbits (shooting to 1e-11).
#[test]
fn gradient_matches_central_differences() {
    common::formulation::check_gradient_with(
        &[
            "model.formulation=series_elastic",
            "scaling.lambda=50",
            "oscillator.c3=0.2",
            "solver.rtol=1e-10",
            "solver.atol=1e-10",
        ],
        1e-11,
        1e-4,
        1e-4,
    );
}

/// Each bad value of the table: exit 2, one line naming the key and what is allowed.
#[test]
fn bad_tables_are_one_line_errors() {
    let cases: [(&str, &str); 8] = [
        ("slack_ratio = 0", "model.series_elastic.slack_ratio"),
        ("slack_ratio = -1", "model.series_elastic.slack_ratio"),
        ("slack_ratio = \"long\"", "model.series_elastic.slack_ratio"),
        ("k_t = 0", "model.series_elastic.k_t"),
        ("k_t = inf", "model.series_elastic.k_t"),
        ("damping = 0", "model.series_elastic.damping"),
        ("damping = nan", "model.series_elastic.damping"),
        ("kt = 35", "did you mean `k_t`"),
    ];
    for (table, expect) in cases {
        let err = common::formulation::check_table_error("series_elastic", table, expect);
        assert!(
            err.contains("> 0") || err.contains("expected one of"),
            "{table}: {err}"
        );
    }
}

/// The fibre's velocity is the root of the force balance at every state: the fibre force
/// a FA FV(vh) + FP equals the tendon's F_norm = fT + beta_T (vh_mtu - vh), to rounding, on
/// a grid of activations, fibre lengths, tendon strains and MTU velocities, for three sets
/// of (beta_T, eps0, kT, l_s/l0). The balance's h(vh) is a sigmoid (flat where FV is, steep
/// at vh = 0), on which the old safeguarded Newton bounced between the flat tails and, after
/// its 200 iterations, returned a velocity with h = 0.1 (a = 0.1556, lh = 0.7835, strain
/// 0.015, vh_mtu = 0.698, beta_T = 0.0711, eps0 = 4.454: a 1e-3 P* jump in a fuzzed
/// `prescribed_mtu` sawtooth). The grid's first set is that config's; on the old solver the
/// grid fails (an imbalance of 6e-7 at a = 0.3, lh = 1.35, strain 0.04, vh_mtu = -1).
#[test]
fn the_fibre_velocity_balances_the_forces_at_every_state() {
    let index =
        |m: &dyn Model, name: &str| m.observables().iter().position(|q| q.name == name).unwrap();
    let mut worst = 0.0f64;
    let mut count = 0;
    for (damping, eps0, k_t, slack) in [
        ("0.0711", "4.454", "21.47", "0.7971"),
        ("0.01", "10", "35", "1"),
        ("0.3", "5", "60", "2"),
    ] {
        let lc = load(&[
            &format!("model.series_elastic.damping={damping}"),
            &format!("model.series_elastic.k_t={k_t}"),
            &format!("model.series_elastic.slack_ratio={slack}"),
            &format!("muscle.strain_rate_max={eps0}"),
            "muscle.tau_act=0.045",
        ]);
        let model = lc.build_model().unwrap();
        let m = &*model;
        let n_obs = m.observables().len();
        let [fa, fv, fp, f_norm, l_mtu, vh, vh_mtu] =
            ["FA", "FV", "FP", "F_norm", "l_mtu", "vh", "vh_mtu"].map(|k| index(m, k));
        let mut out = vec![0.0; n_obs];
        let y0 = m.initial_state();
        m.observe(&y0, 0.0, &mut out);
        // l_mtu = span - x, v_mtu = -xdot.
        let span = out[l_mtu] + y0[2];
        let l0 = 0.02;
        let v_scale = l0 * eps0.parse::<f64>().unwrap();
        let l_s = slack.parse::<f64>().unwrap() * l0;
        for a in [0.0, 1e-3, 0.05, 0.1556127014385052, 0.3, 0.7, 1.0] {
            for i in 0..=24 {
                let lh = 0.5 + 0.05 * i as f64;
                for strain in [-0.05, -0.01, 0.0, 0.005, 0.0126, 0.02, 0.04, 0.07, 0.1] {
                    for w in [
                        -3.0,
                        -1.0,
                        -0.8,
                        -0.3,
                        0.0,
                        0.3,
                        0.6976219451729773,
                        1.0,
                        3.0,
                    ] {
                        let x = span - (lh * l0 + l_s * (1.0 + strain));
                        let y = [a, lh * l0, x, -w * v_scale];
                        m.observe(&y, 0.0, &mut out);
                        assert!(out[vh].is_finite(), "vh not finite at {y:?}");
                        assert!((out[vh_mtu] - w).abs() < 1e-12, "vh_mtu {}", out[vh_mtu]);
                        let fibre = a * out[fa] * out[fv] + out[fp];
                        let err = (fibre - out[f_norm]).abs() / out[f_norm].abs().max(1.0);
                        worst = worst.max(err);
                        assert!(
                            err < 1e-12,
                            "beta_T {damping}, a {a}, lh {lh}, strain {strain}, vh_mtu {w}: \
                             fibre {fibre} vs tendon {} at vh {}",
                            out[f_norm],
                            out[vh]
                        );
                        count += 1;
                    }
                }
            }
        }
    }
    eprintln!("{count} states, worst force imbalance {worst:.2e} (of max(F_norm, 1))");
}

/// A fuzzed config where Newton shooting does not converge (below).
const NEWTON_FAILS: [&str; 12] = [
    "model.series_elastic.k_t=76.9649",
    "model.series_elastic.slack_ratio=0.5928",
    "model.series_elastic.damping=0.14109",
    "excitation.frequency=2.1385",
    "excitation.duty=0.3222",
    "excitation.u_max=0.9914",
    "muscle.tau_act=0.07262",
    "muscle.strain_rate_max=11.042",
    "solver.rtol=1e-8",
    "solver.atol=1e-8",
    "solver.steady_tol=1e-6",
    "solver.periodic=shooting",
];

/// A fuzzed config where Newton shooting does not converge (its residual alternates between
/// 0.12 and 0.71 for 25 iterations; plain cycling is steady in 7 cycles): the run falls back
/// to cycling and says so on stderr, and its outputs give no stability verdict for the last
/// unconverged iterate. Its state, P*, monodromy and multipliers are under `last_iterate` in
/// the JSON (they read `stable: true` and `p_star` -65.2 W/kg beside the run's 8.96), and in
/// the HDF5 file `/shooting` has no `stable` attribute and the multipliers' long names say
/// whose they are (read back by h5py).
#[test]
fn a_failed_newton_gives_no_stability_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let example = common::repo("examples/formulations/series_elastic.toml");
    let h5 = dir.path().join("s.h5");
    let mut args = vec!["simulate", example.to_str().unwrap()];
    for s in NEWTON_FAILS {
        args.extend(["--set", s]);
    }
    let o = common::run(
        dir.path(),
        &[&args[..], &["--json", "-o", h5.to_str().unwrap()]].concat(),
    );
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    assert!(
        common::text(&o.stderr).contains("Newton shooting failed"),
        "{}",
        common::text(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let sh = &v["shooting"];
    assert_eq!(sh["outcome"]["kind"], "max_iterations");
    for k in ["stable", "floquet", "p_star", "state", "monodromy", "work"] {
        assert!(
            sh.get(k).is_none(),
            "{k} beside an unconverged Newton: {sh}"
        );
    }
    assert_eq!(sh["last_iterate"]["floquet"].as_array().unwrap().len(), 4);
    assert!(sh["last_iterate"]["p_star"].as_f64().unwrap().is_finite());
    assert!(v["steady"].as_bool().unwrap());
    let script = "import sys, h5py\n\
                  g = h5py.File(sys.argv[1], 'r')['shooting']\n\
                  print('stable' in g.attrs, int(g.attrs['converged']))\n\
                  print(g['floquet_re'].attrs['long_name'])\n";
    let out = std::process::Command::new("/usr/bin/python3")
        .args(["-c", script, h5.to_str().unwrap()])
        .output()
        .expect("/usr/bin/python3 with h5py");
    let text = common::text(&out.stdout);
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    assert!(text.starts_with("False 0\n"), "{text}");
    assert!(text.contains("of the last Newton iterate"), "{text}");
    // Where the fallback is not steady either (2 cycles), the error's one line says which
    // fallback it was, and no separate note precedes it.
    let o = common::run(
        dir.path(),
        &[&args[..], &["--set", "solver.max_cycles=2"]].concat(),
    );
    let err = common::text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("workloop: not steady after 2 cycles of plain cycling, the fallback after Newton shooting failed (no convergence in 25 Newton iterations"),
        "{err}"
    );
    // The summary on stdout does not say the cycle was found either.
    let summary = common::text(&o.stdout);
    assert!(
        summary.contains("plain cycling from rest was not steady either")
            && !summary.contains("found by plain cycling"),
        "{summary}"
    );
}

/// Plain cycling's steady test on P* allows for slow contraction (fuzz class B, 2026-12-21):
/// on this case the cycles contract by 0.897 per cycle, and a stop at a P* change below
/// steady_tol (1e-6) left P* 1.09e-5 (relative) from the orbit's, at cycle 83. With the
/// change multiplied by Aitken's r / (1 - r) (r = 0.8987 at the stop) the run stops at
/// cycle 103, 3.4e-6 from it. The orbit is Newton shooting's at the same tolerances (Newton
/// to 1e-9); held to 5e-6, which the old test fails.
#[test]
fn slow_cycles_stop_near_the_orbit() {
    let sets: Vec<String> = common::SLOW_SERIES_ELASTIC
        .iter()
        .map(|s| s.to_string())
        .collect();
    let lc = LoadedConfig::from_file(
        &common::repo("examples/formulations/series_elastic.toml"),
        &sets,
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let cycled = simulate(&*model, &settings).unwrap();
    assert!(cycled.steady);
    let sh = shoot(
        &*model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(1e-9),
    );
    assert!(sh.converged(), "{:?}", sh.outcome);
    let mu = sh.floquet[0].0.hypot(sh.floquet[0].1);
    let err = rel(cycled.p_star(), sh.p_star);
    eprintln!(
        "cycling P* {} (steady at cycle {:?}), shooting {}: {err:.2e}; |mu| max {mu:.4}",
        cycled.p_star(),
        cycled.steady_cycle,
        sh.p_star
    );
    assert!(
        (0.85..0.95).contains(&mu),
        "the case contracts slowly: {mu}"
    );
    assert!(err < 5e-6, "{err:.2e}");
}
