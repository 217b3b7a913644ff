//! `optimize`'s warm starts: an evaluation started from a nearby steady cycle reaches the
//! steady cycle that the run from rest reaches (its P* the same to well inside the steady
//! tolerance), a warm run that fails is repeated from rest and gives the run from rest's value
//! to the bit, and the search does not depend on the order in which its threads finish.

use workloop::config::LoadedConfig;
use workloop::fit::oscillator::{self, Start, FIXED};

/// The search's config (the defaults with its fixed settings).
fn search() -> LoadedConfig {
    let fixed: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    oscillator::with_fixed(&LoadedConfig::defaults(), &fixed).unwrap()
}

/// The shipped optimum's values, in the order of `oscillator::bounds()`.
fn shipped(lc: &LoadedConfig) -> Vec<f64> {
    oscillator::bounds()
        .iter()
        .map(|b| lc.get(&b.param).unwrap())
        .collect()
}

/// From the steady cycle of a neighbour (each parameter 2% away, D 0.02), at the optimum and
/// away from it: the same steady cycle as from rest. The steady test stops each run once P*
/// changes by less than steady_tol = 1e-6 (relative) in a cycle, so the two paths' P* may
/// differ by about that times the cycle map's contraction. Measured: 1.8e-10 relative at the
/// shipped optimum, 1.7e-14 to 7.0e-8 at the other points (the largest at the search's start,
/// where the cycle contracts most slowly).
#[test]
fn a_warm_start_reaches_the_orbit_the_run_from_rest_reaches() {
    let lc = search();
    let opt = shipped(&lc);
    let points: [Vec<f64>; 4] = [
        opt.clone(),
        vec![1.0, 1.0, 0.5, 1.0, 0.5],
        vec![0.8, 0.4, 0.2, 1.6, 0.6],
        vec![1.5, 0.2, 0.0, 0.9, 0.75],
    ];
    let mut worst = 0.0f64;
    for (k, v) in points.iter().enumerate() {
        let near: Vec<f64> = v
            .iter()
            .enumerate()
            .map(|(i, x)| if i == 4 { x - 0.02 } else { x * 1.02 })
            .collect();
        let from = oscillator::evaluate_from(&lc, &near, None).unwrap();
        assert_eq!(from.start, Start::Rest);
        let warm = oscillator::evaluate_from(&lc, v, from.state.as_deref()).unwrap();
        let cold = oscillator::evaluate_from(&lc, v, None).unwrap();
        assert_eq!(warm.start, Start::Warm, "{v:?}");
        assert!(cold.p_star.is_finite(), "{v:?}");
        let rel = (warm.p_star / cold.p_star - 1.0).abs();
        eprintln!(
            "{v:?}: warm {} cold {} rel {rel:.2e}",
            warm.p_star, cold.p_star
        );
        if k == 0 {
            assert!(rel <= 1e-9, "at the optimum: {rel:e}");
        }
        worst = worst.max(rel);
    }
    assert!(worst <= 1e-7, "worst {worst:e}");
}

/// A warm start from a state where the run fails (the load pulls the muscle through zero
/// length at once) is repeated from rest, and the value is the run from rest's, to the bit.
#[test]
fn a_failed_warm_start_gives_the_value_from_rest() {
    let lc = search();
    let v = shipped(&lc);
    let cold = oscillator::evaluate_from(&lc, &v, None).unwrap();
    let l0 = lc.config.muscle.l0;
    // a = 1, x = 3 l0: l_m = l_tot - x = -l0 (l_tot = 2 l0), at rest.
    let bad = [1.0, 3.0 * l0, 0.0];
    let fell = oscillator::evaluate_from(&lc, &v, Some(&bad)).unwrap();
    assert_eq!(fell.start, Start::WarmFellBack);
    assert_eq!(fell.p_star.to_bits(), cold.p_star.to_bits());
    assert_eq!(fell.state, cold.state);
}

/// Two short searches give the same evaluations to the bit, whatever the threads did: each
/// generation starts from the steady cycles of the earlier ones only, which are all finished.
/// From the second generation on every simulation starts warm.
#[test]
fn the_search_does_not_depend_on_the_order_runs_finish() {
    let start = LoadedConfig::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/optimize-start.toml"),
        &[],
    )
    .unwrap();
    let fixed: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    let base = oscillator::with_fixed(&start, &fixed).unwrap();
    let go = || oscillator::optimize(&base, &oscillator::bounds(), 1, 40, true, &|_, _| {});
    let (a, b) = (go(), go());
    assert_eq!(a.evaluations.len(), b.evaluations.len());
    for (x, y) in a.evaluations.iter().zip(&b.evaluations) {
        assert_eq!(x.values, y.values);
        assert_eq!(x.p_star.to_bits(), y.p_star.to_bits());
        assert_eq!(x.start, y.start);
    }
    assert_eq!(a.values, b.values);
    assert_eq!(a.p_star.to_bits(), b.p_star.to_bits());
    let rest = a.evaluations.iter().filter(|e| e.start == Start::Rest);
    assert!(rest.clone().all(|e| e.generation == 0));
    assert_eq!(rest.count(), 8);
}
