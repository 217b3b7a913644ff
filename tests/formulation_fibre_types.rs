//! Two fibre populations (formulation "fibre_types"): each fraction's limit is the root model
//! with the other population's parameters, orderly recruitment is the size principle, and
//! the Jacobian, gradient and config errors hold.

mod common;

use workloop::config::LoadedConfig;
use workloop::sim::simulate;

const TIGHT: [&str; 3] = [
    "solver.rtol=1e-12",
    "solver.atol=1e-12",
    "solver.steady_tol=1e-10",
];

fn p_star(sets: &[String]) -> f64 {
    let mut all: Vec<String> = TIGHT.iter().map(|s| s.to_string()).collect();
    all.extend(sets.iter().cloned());
    let lc = LoadedConfig::from_text("", "test", &all).unwrap();
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady);
    r.p_star()
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// phi = 0: the slow fibres alone, the root model with [muscle]'s eps0 and tau_act; phi = 1:
/// the fast alone, the root model with eps0_f and tau_act_f. Both recruitment rules. (P* to
/// 1e-9: the extra activation state changes CVODE's error norm, so the steps differ.)
#[test]
fn each_fraction_limit_is_the_root_model() {
    for rule in ["simultaneous", "orderly"] {
        let common_sets = [
            "model.formulation=fibre_types".to_string(),
            format!("model.fibre_types.recruitment=\"{rule}\""),
            "muscle.strain_rate_max=5".into(),
            "muscle.tau_act=0.045".into(),
            "model.fibre_types.fast_strain_rate_max=10".into(),
            "model.fibre_types.fast_tau_act=0.025".into(),
            "excitation.u_max=0.6".into(),
        ];
        let slow_root = p_star(&s(&[
            "muscle.strain_rate_max=5",
            "muscle.tau_act=0.045",
            "excitation.u_max=0.6",
        ]));
        let fast_root = p_star(&s(&[
            "muscle.strain_rate_max=10",
            "muscle.tau_act=0.025",
            "excitation.u_max=0.6",
        ]));
        for (phi, expect) in [("0", slow_root), ("1", fast_root)] {
            let mut sets = common_sets.to_vec();
            sets.push(format!("model.fibre_types.fast_fraction={phi}"));
            let p = p_star(&sets);
            // Orderly recruitment at phi = 1 gives the fast fibres u_f = u: the root model.
            assert!(
                (p / expect - 1.0).abs() < 1e-9,
                "{rule}, phi = {phi}: {p} vs {expect}"
            );
        }
        // In between, P* lies between the two (a control: the populations both count).
        let mut sets = common_sets.to_vec();
        sets.push("model.fibre_types.fast_fraction=0.5".into());
        let p = p_star(&sets);
        assert!(p > slow_root.min(fast_root) * 0.5 && (p - slow_root).abs() > 1e-3 * p);
    }
}

/// Orderly recruitment: below u = 1 - phi only slow fibres are excited; above, the slow are
/// saturated (u_s = 1) and the fast take the rest.
#[test]
fn orderly_recruitment_is_the_size_principle() {
    let lc = LoadedConfig::from_text(
        "",
        "test",
        &s(&[
            "model.formulation=fibre_types",
            "model.fibre_types.fast_fraction=0.3",
            "model.fibre_types.recruitment=\"orderly\"",
        ]),
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let y = model.initial_state();
    let mut ydot = vec![0.0; 4];
    let tau_s = lc.tau_act().unwrap();
    for (u, u_s, u_f) in [
        (0.35, 0.5, 0.0),
        (0.7, 1.0, 0.0),
        (0.85, 1.0, 0.5),
        (1.0, 1.0, 1.0),
    ] {
        model.rhs(&y, u, &mut ydot);
        // At a = 0, da/dt = u_pop / tau.
        assert!(
            (ydot[0] * tau_s - u_s).abs() < 1e-12,
            "u = {u}: {}",
            ydot[0] * tau_s
        );
        assert!(
            (ydot[1] * 0.025 - u_f).abs() < 1e-12,
            "u = {u}: {}",
            ydot[1] * 0.025
        );
    }
}

#[test]
fn jacobian_and_gradient_match_differences() {
    let lc = LoadedConfig::from_text(
        "",
        "test",
        &s(&[
            "model.formulation=fibre_types",
            "model.fibre_types.fast_fraction=0.4",
            "muscle.strain_rate_max=5",
        ]),
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let l0 = 0.02;
    for (a_s, a_f, lh, v) in [(0.4, 0.7, 0.83, 0.3), (0.9, 0.2, 1.17, -0.6)] {
        let y = [a_s, a_f, 2.0 * l0 - lh * l0, v * l0];
        common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
    }
    common::formulation::check_gradient(
        &[
            "model.formulation=fibre_types",
            "model.fibre_types.fast_fraction=0.4",
            "muscle.strain_rate_max=5",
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
        ("fast_fraction = 1.2", "model.fibre_types.fast_fraction"),
        (
            "fast_strain_rate_max = 0",
            "model.fibre_types.fast_strain_rate_max",
        ),
        ("fast_tau_act = 1e9", "model.fibre_types.fast_tau_act"),
        ("recruitment = \"random\"", "model.fibre_types.recruitment"),
        ("fast_fration = 0.2", "did you mean `fast_fraction`"),
    ] {
        common::formulation::check_table_error("fibre_types", table, expect);
    }
}
