//! Polishing an optimum of P* with its exact gradient, from starts away from the shipped
//! optimum (which is already stationary to the solver's resolution).

use workloop::config::LoadedConfig;
use workloop::model::oscillator::{C1, C2, C3};
use workloop::reference::polish::{polish, PolishOutcome};
use workloop::sim::excitation::DUTY;

#[test]
fn polish_reaches_a_stationary_point_and_raises_p_star() {
    let sets: Vec<String> = [
        "solver.rtol=1e-10",
        "solver.steady_tol=1e-8",
        "oscillator.c3=0.2",
        "excitation.duty=0.6",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let r = polish(&lc, &[C3, DUTY], &[(0.0, 1.5), (0.05, 0.95)], 40, 1e-6).unwrap();
    eprintln!("{r:?}");
    assert_eq!(r.outcome, PolishOutcome::Converged);
    assert!(r.p_star > r.p_star_start);
    assert!(r.scaled_gradient < 1e-6);
}

#[test]
fn polish_four_oscillator_parameters() {
    let sets: Vec<String> = [
        "solver.rtol=1e-10",
        "solver.steady_tol=1e-8",
        "oscillator.c1=0.75",
        "oscillator.c2=0.35",
        "excitation.duty=0.6",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let r = polish(
        &lc,
        &[C1, C2, C3, DUTY],
        &[(0.2, 3.0), (0.05, 5.0), (0.0, 1.5), (0.05, 0.95)],
        60,
        1e-6,
    )
    .unwrap();
    eprintln!("{r:?}");
    assert_eq!(r.outcome, PolishOutcome::Converged);
    assert!(r.p_star > r.p_star_start);
    // It lands on the shipped defaults (the CMA-ES optimum of `workloop optimize`): two
    // independent searches agree on the maximum.
    let d = LoadedConfig::from_text("", "defaults", &[]).unwrap().config;
    let shipped = [
        d.oscillator.c1,
        d.oscillator.c2,
        d.oscillator.c3,
        d.excitation.duty,
    ];
    for (k, (got, want)) in r.theta.iter().zip(shipped).enumerate() {
        assert!(
            (got - want).abs() <= 1e-4 * want.abs().max(1.0),
            "{k}: {got} vs {want}"
        );
    }
}
