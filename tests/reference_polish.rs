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

/// P* by a plain simulation (cycling from rest) of `lc` with `values` set.
fn p_star(lc: &LoadedConfig, values: &[(workloop::model::Param, f64)]) -> f64 {
    let lc = lc.with_values(values).unwrap();
    let model = lc.build_root().unwrap();
    let r = workloop::sim::simulate(&model, &lc.settings(&model)).unwrap();
    assert!(r.steady);
    r.p_star()
}

/// Every parameter started away from the shipped optimum (c1 0.75 against 1.237, c2 0.35
/// against 0.258, c3 0.2 against 0, D 0.6 against 0.669). The polish must land on the
/// shipped c1, c2, c3 and D (the CMA-ES optimum of `workloop optimize`, a different method):
/// measured 1.9e-5, 3.2e-5, exactly (0) and 3.4e-6 relative, asserted to 3x each (6e-5,
/// 1e-4, 0, 1.1e-5). With the hand-made force-velocity curve and its optimum (until
/// 2026-12-20) they were 2.0e-6, 4.1e-6, 0 and 9.2e-7, asserted to 1.5e-5 for all. The
/// larger gaps are the CMA-ES optimum's, not the polish's: P* is that flat about this
/// optimum (the README: the same search from rest ends 3.4e-5 away in c2 and 4.4e-6 in D,
/// with P* 6e-10 relative apart), and the polished c1 f_d = 1.3108868 Hz (f_d is not
/// polished) is 1.4e-6 from that from-rest search's 1.3108887, 1.9e-5 from the shipped
/// 1.3108618. The point
/// it lands on is checked here as a maximum on its own: P* by plain simulation is lower 1%
/// away in every direction it may move (c3 on its bound 0 from inside only), and the
/// gradient there is zero in c1, c2 and D (scaled, below 1e-6; measured 4.4e-7 at most)
/// and points out of the box in c3.
#[test]
fn polish_four_oscillator_parameters_from_away() {
    let sets: Vec<String> = [
        "solver.rtol=1e-10",
        "solver.steady_tol=1e-8",
        "oscillator.c1=0.75",
        "oscillator.c2=0.35",
        "oscillator.c3=0.2",
        "excitation.duty=0.6",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let params = [C1, C2, C3, DUTY];
    let r = polish(
        &lc,
        &params,
        &[(0.2, 3.0), (0.05, 5.0), (0.0, 1.5), (0.05, 0.95)],
        60,
        1e-6,
    )
    .unwrap();
    eprintln!("{r:?}");
    assert_eq!(r.outcome, PolishOutcome::Converged);
    assert_eq!(r.start, [0.75, 0.35, 0.2, 0.6]);
    assert!(r.p_star > r.p_star_start);
    // Two independent searches agree on the maximum.
    let d = LoadedConfig::from_text("", "defaults", &[]).unwrap().config;
    let shipped = [
        d.oscillator.c1,
        d.oscillator.c2,
        d.oscillator.c3,
        d.excitation.duty,
    ];
    let allowed = [6e-5, 1e-4, 0.0, 1.1e-5];
    for (k, (got, want)) in r.theta.iter().zip(shipped).enumerate() {
        eprintln!(
            "{}: polished {got}, shipped {want} ({:.1e} relative)",
            params[k].key,
            (got - want).abs() / want.abs().max(f64::MIN_POSITIVE)
        );
        assert!(
            (got - want).abs() <= allowed[k] * want.abs(),
            "{}: {got} vs {want}",
            params[k].key
        );
    }
    assert_eq!(r.theta[2], 0.0, "c3 ends on its bound");
    // A maximum, by plain simulation: every neighbour inside the box is lower.
    let at: Vec<(workloop::model::Param, f64)> = params
        .iter()
        .copied()
        .zip(r.theta.iter().copied())
        .collect();
    let p0 = p_star(&lc, &at);
    for k in 0..4 {
        let step = if k == 2 { 0.015 } else { 0.01 * r.theta[k] };
        for sign in [-1.0, 1.0] {
            let v = r.theta[k] + sign * step;
            if v < 0.0 {
                continue; // c3 below its bound
            }
            let mut moved = at.clone();
            moved[k].1 = v;
            let p = p_star(&lc, &moved);
            assert!(p < p0, "{} = {v}: P* {p} >= {p0}", params[k].key);
        }
    }
    // The gradient at the result: stationary inside, outward on the bound.
    for (k, g) in r.gradient.iter().enumerate() {
        let scaled = g * r.theta[k].abs().max(0.1) / r.p_star;
        eprintln!("dP*/d{}: {g:e} (scaled {scaled:e})", params[k].key);
        if k == 2 {
            assert!(*g < 0.0, "dP*/dc3 = {g} at c3 = 0");
        } else {
            assert!(scaled.abs() < 1e-6, "{}: {scaled:e}", params[k].key);
        }
    }
}
