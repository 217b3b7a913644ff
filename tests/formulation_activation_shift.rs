//! The activation-dependent optimal length (formulation "activation_shift"): gamma = 0 is the
//! root model to the bit, the shift is the published one, and its Jacobian, gradient and
//! config errors hold.

mod common;

use workloop::config::LoadedConfig;
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=activation_shift".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

#[test]
fn zero_shift_is_the_root_model_exactly() {
    common::formulation::check_is_root_exactly(&[
        "model.formulation=activation_shift",
        "model.activation_shift.gamma=0",
    ]);
}

/// The force is the root model's with FA evaluated at l_m / (l0 (1 + gamma (1 - a))): at
/// a = 1 no shift, at a = 0.5 the active curve's peak moves to 1 + gamma/2.
#[test]
fn the_shift_is_lloyd_and_besiers() {
    let lc = load(&[]);
    let model = lc.build_model().unwrap();
    let root = LoadedConfig::defaults().build_root().unwrap();
    let names: Vec<&str> = model.observables().iter().map(|q| q.name).collect();
    let at = |name: &str| names.iter().position(|n| *n == name).unwrap();
    let fa_root = |lh: f64| root.muscle.curves.active_force_length().eval(lh).0;
    let mut out = vec![0.0; names.len()];
    for (a, lh) in [(1.0, 0.9), (0.5, 1.2), (0.2, 0.7)] {
        let x = root.muscle.geometry.l_tot - lh * root.muscle.geometry.l0;
        model.observe(&[a, x, 0.0], 1.0, &mut out);
        let l_opt = 1.0 + 0.15 * (1.0 - a);
        assert!((out[at("lh_active")] - lh / l_opt).abs() < 1e-15);
        assert!((out[at("FA")] - fa_root(lh / l_opt)).abs() < 1e-15);
        assert!((out[at("l_opt")] / root.muscle.geometry.l0 - l_opt).abs() < 1e-15);
    }
    // It changes P*: the shift matters (a control for the exact reduction above).
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    let rr = simulate(&root, &LoadedConfig::defaults().settings(&root)).unwrap();
    assert!((r.p_star() / rr.p_star() - 1.0).abs() > 1e-3);
}

#[test]
fn jacobian_and_gradient_match_differences() {
    let lc = load(&["model.activation_shift.gamma=0.3"]);
    let model = lc.build_model().unwrap();
    let l0 = 0.02;
    for (a, lh, v) in [(0.4, 0.83, 0.3), (0.9, 1.17, -0.6)] {
        let y = [a, 2.0 * l0 - lh * l0, v * l0];
        common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
    }
    common::formulation::check_gradient(
        &[
            "model.formulation=activation_shift",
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
        ("gamma = -0.1", "model.activation_shift.gamma"),
        ("gamma = 1.5", "model.activation_shift.gamma"),
        ("gamma = \"big\"", "model.activation_shift.gamma"),
        ("gama = 0.1", "did you mean `gamma`"),
    ] {
        common::formulation::check_table_error("activation_shift", table, expect);
    }
}
