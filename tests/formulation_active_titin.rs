//! The active titin element (formulation "active_titin", VEXAT's titin-actin bond): no titin
//! is the root model to the bit, a free bond approaches it, the Jacobian and gradient hold,
//! titin's work over a steady cycle is what its bond dissipates, P* is invariant under the
//! geometric scaling, config errors are one line, and the published constants are compared
//! with Herzog & Leonard 2002 (cat soleus, active stretch).

mod common;

use common::herzog_leonard::{self, Experiment};
use workloop::config::LoadedConfig;
use workloop::model::active_titin::{DEFAULT_BETA_ACTIVE, OBSERVABLES};
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=active_titin".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

fn p_star(lc: &LoadedConfig) -> f64 {
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    r.p_star()
}

fn root_p_star(sets: &[&str]) -> f64 {
    let lc = LoadedConfig::from_text(
        "",
        "test",
        &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
    .unwrap();
    let m = lc.build_root().unwrap();
    simulate(&m, &lc.settings(&m)).unwrap().p_star()
}

fn observable(name: &str) -> usize {
    OBSERVABLES.iter().position(|q| q.name == name).unwrap()
}

#[test]
fn no_titin_is_the_root_model_exactly() {
    common::formulation::check_is_root_exactly(&[
        "model.formulation=active_titin",
        "model.active_titin.titin_fraction=0",
    ]);
    // Continuity: a tiny titin share (the state integrated) gives nearly the root's P*, and
    // the defaults change it (a control for the exact reduction).
    let root = root_p_star(&[]);
    let tiny = p_star(&load(&["model.active_titin.titin_fraction=1e-9"]));
    assert!((tiny / root - 1.0).abs() < 1e-7, "{tiny} vs {root}");
    let p = p_star(&load(&[]));
    eprintln!("P* defaults {p} root {root}");
    assert!((p / root - 1.0).abs() > 1e-3);
}

/// With no active bond (beta_A = 0) titin relaxes to its passive equilibrium in a time
/// proportional to beta_P: P* approaches the root model's as beta_P -> 0, at first order
/// once beta_P is small (measured: relative errors 4.9e-2, 9.2e-3, 9.7e-4 at beta_P = 0.1,
/// 0.01, 0.001, orders 0.73 and 0.98).
#[test]
fn a_free_bond_approaches_the_root_model() {
    let base = [
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
    ];
    let root = root_p_star(&base);
    let mut errs = Vec::new();
    for beta_p in [0.1, 0.01, 0.001, 0.0001] {
        let b = format!("model.active_titin.beta_passive={beta_p}");
        let mut sets = vec!["model.active_titin.beta_active=0", b.as_str()];
        sets.extend(base);
        let p = p_star(&load(&sets));
        errs.push((p / root - 1.0).abs());
    }
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log10()).collect();
    eprintln!("free bond: relative errors {errs:?}, orders {orders:?}");
    assert!(orders[0] > 0.5, "{errs:?}");
    for o in &orders[1..] {
        assert!((o - 1.0).abs() < 0.05, "{errs:?}");
    }
}

#[test]
fn jacobian_and_gradient_match_differences() {
    let lc = load(&[]);
    let model = lc.build_model().unwrap();
    let l0 = 0.02;
    // (a, lh, velocity in l0/s, z): the bond free, half engaged (a near A0, lh near the
    // slack length 1.151) and fully engaged on the passive curve's steep part.
    for (a, lh, v, z) in [
        (0.0, 1.3, 0.2, 1.25),
        (0.05, 1.16, -0.4, 1.2),
        (0.9, 1.45, 0.6, 1.3),
        (0.7, 0.9, -0.3, 1.0),
    ] {
        let y = [a, 2.0 * l0 - lh * l0, -v * l0, z];
        common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
    }
    common::formulation::check_gradient(
        &[
            "model.formulation=active_titin",
            "oscillator.c3=0.2",
            "solver.rtol=1e-10",
            "solver.atol=1e-10",
        ],
        1e-4,
    );
}

/// Over a steady cycle titin's springs return what they store, so the work titin delivers
/// is minus what its bond dissipates (both integrated under error control, as the work is).
#[test]
fn titin_work_is_minus_what_its_bond_dissipates() {
    let lc = load(&["solver.rtol=1e-11", "solver.atol=1e-11"]);
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let r = simulate(&*model, &settings).unwrap();
    let y0 = r.last().state_start.clone();
    let w = r.last().work;
    let work =
        |name: &str| common::formulation::cycle_work_of(&*model, &settings, &y0, observable(name));
    let (titin, bond) = (work("power_titin"), work("power_bond"));
    eprintln!("W {w:e} J, titin {titin:e}, bond {bond:e}");
    assert!(bond > 1e-3 * w, "the bond dissipates: {bond:e} of {w:e}");
    assert!((titin + bond).abs() < 1e-8 * w, "{titin:e} + {bond:e}");
}

/// Every state and force in the model is normalised by l0 and F0 with time unscaled, so P*
/// does not depend on lambda (the paper's invariance, with titin).
#[test]
fn p_star_is_invariant_under_scaling() {
    let p1 = p_star(&load(&[]));
    let p10 = p_star(&load(&["scaling.lambda=10"]));
    eprintln!("P* lambda 1 {p1} lambda 10 {p10}");
    assert!((p10 / p1 - 1.0).abs() < 1e-8, "{p1} vs {p10}");
}

#[test]
fn bad_tables_are_one_line_errors() {
    for (table, expect) in [
        ("titin_fraction = -0.1", "model.active_titin.titin_fraction"),
        ("titin_fraction = 1.5", "model.active_titin.titin_fraction"),
        (
            "proximal_fraction = 1",
            "model.active_titin.proximal_fraction",
        ),
        (
            "proximal_fraction = 0",
            "model.active_titin.proximal_fraction",
        ),
        ("beta_active = -1", "model.active_titin.beta_active"),
        ("beta_active = 1e9", "model.active_titin.beta_active"),
        ("beta_passive = 0", "model.active_titin.beta_passive"),
        ("beta_passive = 1e-5", "[1e-4, 1e6]"),
        ("bond_activation = 0", "model.active_titin.bond_activation"),
        ("bond_activation = 2", "model.active_titin.bond_activation"),
        ("beta_activ = 1", "did you mean"),
    ] {
        common::formulation::check_table_error("active_titin", table, expect);
    }
}

/// The passive force-length curve fitted to the experiment's passive stretch (trial 49, in
/// the model's lh and F0 as the experiment defines them), as a config override: titin's
/// stiffness is the passive curve's, and the root model's default curve (slack at
/// lh = 1.151, fitted to rat fibres) is slack over most of these lengths.
fn passive_override() -> String {
    let root = LoadedConfig::defaults().build_root().unwrap();
    let ex = Experiment::new(&root);
    let data: Vec<[f64; 2]> = ex
        .passive
        .iter()
        .enumerate()
        .filter(|(_, f)| f.is_finite())
        .map(|(k, f)| [1.0 + 0.5 * k as f64 / ex.l_fibre, f / ex.f0])
        .collect();
    let fit = workloop::fit::curve_fit::fit_curve(
        workloop::model::curves::CurveKind::PassiveForceLength,
        &data,
        1,
        4000,
    )
    .unwrap();
    eprintln!(
        "passive curve fitted to trial 49: r2 {:.4} on {} points, {:?}",
        fit.r_squared,
        data.len(),
        fit.curve.points()
    );
    assert!(fit.r_squared > 0.95, "{}", fit.r_squared);
    let pts: Vec<String> = fit
        .curve
        .points()
        .iter()
        .map(|p| format!("[{:e},{:e}]", p[0], p[1]))
        .collect();
    format!("curves.passive_force_length.points=[{}]", pts.join(","))
}

/// r^2 of the isometric trial at 9 mm and the three stretch trials to 9 mm pooled, and of
/// each stretch trial, with `sets` (the muscle active throughout, a = 1; titin in passive
/// equilibrium at each trial's start length).
fn fit_quality(passive: &str, sets: &[&str]) -> (f64, [f64; 3]) {
    let mut all = vec![passive];
    all.extend(sets);
    let lc = load(&all);
    herzog_leonard::fit_quality(&*lc.build_model().unwrap(), &|lh| lh)
}

/// Herzog & Leonard 2002, Fig 7A: stretches of 3, 6 and 9 mm to the same final length at
/// 3 mm/s. After the stretch the force stays above the isometric force at that length, the
/// more the longer the stretch, and decays slowly. With the published constants (VEXAT's,
/// fitted there with its own curves to the same experiment) and the passive curve fitted to
/// the experiment's passive stretch, the titin element predicts the enhancement and its
/// decay; the root model (no titin) predicts the isometric force.
#[test]
fn enhancement_against_herzog_and_leonard_2002() {
    let passive = passive_override();
    let (root, root_each) = fit_quality(&passive, &["model.active_titin.titin_fraction=0"]);
    let (published, each) = fit_quality(&passive, &[]);
    // The bond's damping refitted on a grid (the published value was fitted with VEXAT's
    // titin curves, not this passive curve).
    let (mut best_b, mut best) = (0.0, f64::NEG_INFINITY);
    for i in 0..=40 {
        let b = 10f64.powf(0.5 + 0.1 * i as f64);
        let (r2, _) = fit_quality(&passive, &[&format!("model.active_titin.beta_active={b}")]);
        if r2 > best {
            (best, best_b) = (r2, b);
        }
    }
    eprintln!(
        "r2 root {root:.4} {root_each:?}; published beta_A {DEFAULT_BETA_ACTIVE}: \
         {published:.4} {each:?}; best beta_A {best_b:.1}: {best:.4}"
    );
    assert!(published > root + 2.0, "{published} vs root {root}");
    // Per trial: the 6 and 9 mm stretches are followed (0.56, 0.58); the 3 mm one, whose
    // force varies least after its stretch, is not (-0.55).
    assert!(each[1] > 0.5 && each[2] > 0.5, "{each:?}");
    assert!((published - MEASURED_R2).abs() < 0.01, "{published}");
    // The published damping is near the best for this experiment here too (measured: 79.4
    // against 77.7).
    assert!(
        (0.9 * DEFAULT_BETA_ACTIVE..=1.1 * DEFAULT_BETA_ACTIVE).contains(&best_b),
        "{best_b}"
    );
}

/// The pooled r^2 measured at the published constants (see the README).
const MEASURED_R2: f64 = 0.9457;

/// The independent peer `tests/peers/active_titin.py` (scipy Radau at rtol 1e-11, written
/// from the README's equations) integrates the example from rest for as many cycles as
/// plain cycling took here at rtol 1e-11 (8): the last cycle's work agrees to 1e-7 relative
/// and the end state to 1e-6 of each scale (measured: 1.8e-10; P* 60.392259224 against
/// 60.392259213 W/kg; with the peer's factor 2 in dz/dt made 1, 9.4e-3). The peer takes about
/// 12 s. Fails (does not skip) without /usr/bin/python3 and scipy.
#[test]
fn scipy_peer_agrees() {
    let lc = load(&[
        "solver.rtol=1e-11",
        "solver.atol=1e-11",
        "solver.steady_tol=1e-9",
        "solver.periodic=cycling",
    ]);
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let r = simulate(&*model, &settings).unwrap();
    let p = |n: &str| common::formulation::parameter(&*model, n);
    let extra = serde_json::json!({
        "l_tot": common::formulation::derived(&*model, "l_tot"),
        "titin_fraction": p("titin_fraction"), "proximal_fraction": p("proximal_fraction"),
        "beta_active": p("beta_active"), "beta_passive": p("beta_passive"),
        "bond_activation": p("bond_activation"),
    });
    common::peer::check_run("active_titin.py", &*model, &settings, &r, extra, 1e-7);
}

/// A near-neutral mode is no steady cycle (fuzz, 2026-12-21): with beta_passive = 4.2e5 the
/// titin state's multiplier is 0.999997, and plain cycling moved the state by 4.05e-7 per
/// cycle (scaled), below steady_tol 1e-6, so the old test called cycle 6 steady with P*
/// 36.84 W/kg where Newton's orbit has 11.38. Each cycle's change repeats the last one's
/// (r = 0.99999 along it), so the orbit is residual / (1 - r) away: not steady, and the
/// error says the residual still falls, by nearly 1 per cycle.
#[test]
fn a_near_neutral_drift_is_not_steady() {
    let sets: Vec<String> = [
        "model.active_titin.titin_fraction=0.8906",
        "model.active_titin.beta_active=23.8204",
        "model.active_titin.beta_passive=424025.7120256",
        "model.active_titin.bond_activation=0.002173",
        "excitation.frequency=2.1815",
        "excitation.duty=0.453",
        "excitation.u_max=0.5958",
        "solver.rtol=1e-8",
        "solver.atol=1e-8",
        "solver.steady_tol=1e-6",
        "solver.periodic=cycling",
        "solver.max_cycles=40",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let lc = LoadedConfig::from_file(
        &common::repo("examples/formulations/active_titin.toml"),
        &sets,
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let r = simulate(&*model, &settings).unwrap();
    assert!(
        !r.steady,
        "steady at cycle {:?}: P* {}",
        r.steady_cycle,
        r.p_star()
    );
    // Its residual is below steady_tol: only the drift keeps it from passing.
    assert!(r.last().residual < 1e-6, "{}", r.last().residual);
    let e = r.not_steady(settings.steady_tol).to_string();
    assert!(
        e.contains("the residual still falls, by a factor of 0.9999"),
        "{e}"
    );
}
