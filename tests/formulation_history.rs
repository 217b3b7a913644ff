//! Force enhancement and depression (formulation "history"): zero coefficients are the root
//! model to the bit, the Jacobian and gradient hold, config errors are one line, and the
//! enhancement reproduces Herzog & Leonard 2002 (cat soleus, active stretch).

mod common;

use common::herzog_leonard::{self, Experiment};
use workloop::config::LoadedConfig;
use workloop::model::history::DEFAULT_K_FE;
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=history".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

#[test]
fn zero_coefficients_are_the_root_model_exactly() {
    common::formulation::check_is_root_exactly(&[
        "model.formulation=history",
        "model.history.k_fe=0",
        "model.history.k_fd=0",
    ]);
    // Continuity: tiny coefficients (the extra states integrated) give nearly the root's P*,
    // and the defaults change it (a control for the exact reduction).
    let root = LoadedConfig::defaults().build_root().unwrap();
    let rr = simulate(&root, &LoadedConfig::defaults().settings(&root)).unwrap();
    let lc = load(&["model.history.k_fe=1e-9", "model.history.k_fd=1e-9"]);
    let m = lc.build_model().unwrap();
    assert_eq!(m.states().len(), 5);
    let r = simulate(&*m, &lc.settings(&*m)).unwrap();
    assert!(
        (r.p_star() / rr.p_star() - 1.0).abs() < 1e-6,
        "{}",
        r.p_star()
    );
    let lc = load(&[]);
    let m = lc.build_model().unwrap();
    let r = simulate(&*m, &lc.settings(&*m)).unwrap();
    eprintln!("P* defaults {} root {}", r.p_star(), rr.p_star());
    assert!((r.p_star() / rr.p_star() - 1.0).abs() > 1e-3);
}

#[test]
fn jacobian_and_gradient_match_differences() {
    let lc = load(&["model.history.k_fe=0.8", "model.history.k_fd=0.6"]);
    let model = lc.build_model().unwrap();
    let l0 = 0.02;
    for (a, lh, v, e, d) in [(0.4, 0.83, 0.3, 0.05, 0.02), (0.9, 1.17, -0.6, 0.1, 0.2)] {
        let y = [a, 2.0 * l0 - lh * l0, v * l0, e, d];
        common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
    }
    common::formulation::check_gradient(
        &[
            "model.formulation=history",
            "oscillator.c3=0.2",
            "solver.rtol=1e-10",
            "solver.atol=1e-10",
        ],
        1e-4,
    );
}

#[test]
fn bad_tables_are_one_line_errors() {
    for (table, expect) in [
        ("k_fe = -0.1", "model.history.k_fe"),
        ("k_fe = 1000", "model.history.k_fe"),
        ("k_fd = \"big\"", "model.history.k_fd"),
        ("tau_h = 0", "model.history.tau_h"),
        ("tau_h = 1e9", "model.history.tau_h"),
        ("k_f = 0.1", "did you mean"),
    ] {
        common::formulation::check_table_error("history", table, expect);
    }
}

/// r^2 of the isometric trial at 9 mm and the three stretch trials to 9 mm pooled, and of
/// each stretch trial, for k_fe (k_fd = 0: no shortening).
fn fit_quality(k_fe: f64) -> (f64, [f64; 3]) {
    let lc = load(&[
        &format!("model.history.k_fe={k_fe:e}"),
        "model.history.k_fd=0",
    ]);
    herzog_leonard::fit_quality(&*lc.build_model().unwrap(), &|_| 0.0)
}

/// Herzog & Leonard 2002, Fig 7A: stretches of 3, 6 and 9 mm to the same final length at
/// 3 mm/s; the force after the stretch stays above the isometric force at that length, the
/// more the longer the stretch. The root model (k_fe = 0) predicts the isometric force.
#[test]
fn enhancement_reproduces_herzog_and_leonard_2002() {
    let lc = load(&[]);
    let model = lc.build_model().unwrap();
    let ex = Experiment::new(&*model);
    eprintln!("F0 = {:.3} N, l_fibre = {:.2} mm", ex.f0, ex.l_fibre);
    let (root, root_each) = fit_quality(0.0);
    // Best k_fe on a grid of 0.01.
    let (mut best_k, mut best) = (0.0, f64::NEG_INFINITY);
    for i in 1..=150 {
        let k = 0.01 * i as f64;
        let (r2, _) = fit_quality(k);
        if r2 > best {
            best = r2;
            best_k = k;
        }
    }
    let (at_default, each) = fit_quality(DEFAULT_K_FE);
    eprintln!(
        "r2 root {root:.4} {root_each:?}; best k_fe {best_k:.2} r2 {best:.4}; default k_fe \
         {DEFAULT_K_FE} r2 {at_default:.4} {each:?}"
    );
    assert!((best_k - DEFAULT_K_FE).abs() <= 0.015, "refit: {best_k}");
    assert!(at_default > root + 0.1, "{at_default} vs root {root}");
    assert!(at_default > MEASURED_R2 - 0.01, "{at_default}");
}

/// The pooled r^2 measured at the default k_fe (see the README).
const MEASURED_R2: f64 = 0.0849;
