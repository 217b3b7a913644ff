//! Newton shooting against plain cycling, the monodromy matrix and the P* gradient against
//! central finite differences.

use workloop::config::LoadedConfig;
use workloop::model::system::MuscleOscillator;
use workloop::model::Model;
use workloop::sim::gradient::gradient;
use workloop::sim::period_map::{period_map, period_map_with};
use workloop::sim::shooting::{shoot, ShootingOptions};
use workloop::sim::{simulate, Settings};

/// The config with `sets`, by plain cycling unless `sets` says otherwise ("cycling" in this
/// file is plain cycling from rest, the accelerated default's fallback).
fn load(sets: &[&str]) -> (LoadedConfig, MuscleOscillator, Settings) {
    let sets: Vec<String> = std::iter::once("solver.periodic=cycling")
        .chain(sets.iter().copied())
        .map(|s| s.to_string())
        .collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    (lc, model, settings)
}

/// Tight tolerances, and an oscillator pinned inside its bounds (the shipped optimum has
/// c3 on its bound 0, where a central difference in c3 cannot be taken, and makes the stiff
/// muscle's P* a small difference of large works).
const TIGHT: [&str; 7] = [
    "solver.rtol=1e-12",
    "solver.atol=1e-12",
    "solver.steady_tol=1e-10",
    "oscillator.c1=1",
    "oscillator.c2=1",
    "oscillator.c3=0.5",
    "excitation.duty=0.5",
];
const STIFF: [&str; 2] = ["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"];

fn with(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = TIGHT.iter().chain(extra).copied().collect();
    // The pinned tuning frequency, unless the oscillator is retuned to f.
    if !extra.iter().any(|e| e.starts_with("oscillator.retune")) {
        v.insert(TIGHT.len(), "oscillator.f_d=1");
    }
    v
}

/// Shooting against cycling on a pinned config: the fixed point agrees to `state_bound`
/// (worst scaled component) and P* to `p_bound` relative, each about 3x the value measured
/// (the README's "1.6e-10 (P*) and 2.8e-11 (state)" are the worst of the four configs), and
/// Newton takes `periods` periods where cycling takes `cycled` (the README's "3 to 5" and "4 to
/// 14"). Re-measured 2026-12-20 with the force-velocity curve fitted to published relations
/// (the pinned oscillator is the same; the curve is not). Both P* are at rtol 1e-12 and
/// differ from the certified P* (`workloop reference`) by more than from each other: shooting
/// and cycling by 3.1e-10 and 1.5e-10 on the fast drive, -3.8e-10 and -3.2e-10 on the
/// default, 5.0e-10 and 4.5e-10 on the slow muscle.
fn shooting_matches_cycling(
    extra: &[&'static str],
    (periods, cycled): (u32, usize),
    (state_bound, p_bound): (f64, f64),
) {
    let (_, model, settings) = load(&with(extra));
    let cyc = simulate(&model, &settings).unwrap();
    assert!(cyc.steady);
    let sh = shoot(
        &model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(settings.steady_tol),
    );
    assert!(sh.converged(), "{extra:?}: {}", sh.outcome);
    let start = &cyc.last().state_start;
    let mut worst: f64 = 0.0;
    for (i, sv) in model.states().iter().enumerate() {
        let d = (sh.state[i] - start[i]).abs() / sv.scale;
        worst = worst.max(d);
    }
    assert!(
        worst <= state_bound,
        "{extra:?}: state differs by {worst:e} (scaled)"
    );
    let dp = (sh.p_star - cyc.p_star()).abs() / cyc.p_star().abs();
    assert!(
        dp <= p_bound,
        "{extra:?}: P* {} vs {} ({dp:e})",
        sh.p_star,
        cyc.p_star()
    );
    eprintln!(
        "{extra:?}: P* {:.12} shooting {} periods (residuals {:?}), cycling {}; multipliers {:?}; state differs by {worst:e} (scaled), P* by {dp:e}",
        sh.p_star, sh.periods, sh.residuals, cyc.cycles.len(), sh.floquet
    );
    assert_eq!(sh.periods, periods, "{extra:?}: shooting periods");
    assert_eq!(cyc.cycles.len(), cycled, "{extra:?}: cycling periods");
    assert!(sh.stable);
}

#[test]
fn shooting_matches_cycling_default() {
    // Measured: state 2.0e-11, P* 6.2e-11 (hand-made FV curve: 7.2e-12, 4.6e-11).
    shooting_matches_cycling(&[], (4, 10), (5.9e-11, 1.9e-10));
}

#[test]
fn shooting_matches_cycling_slow_muscle_low_excitation() {
    shooting_matches_cycling(
        &[
            "muscle.strain_rate_max=5",
            "excitation.u_max=0.1",
            "excitation.frequency=0.5",
        ],
        (3, 4),
        (3.1e-11, 1.3e-10),
    ); // measured: state 1.03e-11, P* 4.29e-11 (hand-made FV curve: 1.1e-11, 3.05e-10, and 5 cycles)
}

#[test]
fn shooting_matches_cycling_stiff() {
    // Measured: state 2.8e-11, P* 2.8e-11 (hand-made FV curve: 7.6e-11, 4.1e-11, and 8 cycles).
    shooting_matches_cycling(&STIFF, (5, 9), (8.4e-11, 8.4e-11));
}

#[test]
fn shooting_matches_cycling_fast_drive() {
    shooting_matches_cycling(
        &[
            "excitation.frequency=2",
            "excitation.duty=0.3",
            "oscillator.c3=0.8",
        ],
        (4, 14),
        (1.1e-11, 4.8e-10),
    ); // measured: state 3.6e-12, P* 1.59e-10 (hand-made FV curve: 1.9e-12, 1.46e-11, and 13 cycles)
}

/// The README's counts on the shipped example and the stiff muscle with the shipped
/// oscillator, at the default tolerances: shooting 4 periods against cycling 5, and 5 against
/// 11; and the example's Floquet multipliers, -2.55e-3, -8.9e-14 and 8.5e-16. The last is not
/// rounding (as this said before, of the 1.1e-15 it was with the hand-made force-velocity
/// curve and its oscillator, whose first two were -5.3e-4 and -6.3e-11): the activation does
/// not depend on the mechanics, so the monodromy matrix is block triangular and one multiplier
/// is the activation's own, the slope of its affine cycle map, exp(-(D + (1 - D) beta) T /
/// tau_act) = 8.55e-16 in closed form; held to 1% of it. The middle one is not resolved: the
/// mechanical 2x2 block is nearly of rank one, its determinant (2.3e-16) a cancellation of
/// two products of 4.2e-6, and its entries are good to about 4e-8 scaled even at rtol 1e-12
/// (`monodromy_matches_finite_differences`, pinned oscillator), so any |multiplier| below
/// about 1e-7 is consistent with it: held only to that.
#[test]
fn shooting_and_cycling_periods_on_the_shipped_configs() {
    for (extra, periods, cycled) in [(&[][..], 4, 5), (&STIFF[..], 5, 11)] {
        let (_, model, settings) = load(extra);
        let sh = shoot(
            &model,
            &settings,
            &model.initial_state(),
            &ShootingOptions::new(settings.steady_tol),
        );
        let cyc = simulate(&model, &settings).unwrap();
        eprintln!(
            "{extra:?}: shooting {} periods, cycling {}; Floquet multipliers {:?}",
            sh.periods,
            cyc.cycles.len(),
            sh.floquet
        );
        assert!(sh.converged() && sh.stable && cyc.steady, "{extra:?}");
        assert_eq!(
            (sh.periods, cyc.cycles.len()),
            (periods, cycled),
            "{extra:?}"
        );
        if extra.is_empty() {
            let mu: Vec<f64> = sh.floquet.iter().map(|m| m.0).collect();
            assert!(sh.floquet.iter().all(|m| m.1 == 0.0), "{:?}", sh.floquet);
            assert!((mu[0] + 2.55e-3).abs() <= 0.05e-3, "{mu:?}");
            assert!(mu[1].abs() <= 1e-7, "{mu:?}");
            let act = model.muscle.activation;
            let (d, period) = (settings.wave.duty, settings.wave.period());
            let activation = (-(d + (1.0 - d) * act.beta) * period / act.tau_act).exp();
            eprintln!("the activation's multiplier in closed form: {activation:e}");
            assert!(
                (mu[2] / activation - 1.0).abs() <= 0.01,
                "{mu:?} vs {activation:e}"
            );
        }
    }
}

/// The monodromy matrix from the sensitivities against central differences of the period map.
fn monodromy_vs_fd(extra: &[&'static str], err_con: bool, bound: f64) {
    let (_, model, settings) = load(&with(extra));
    let y0 = {
        let sh = shoot(
            &model,
            &settings,
            &model.initial_state(),
            &ShootingOptions::new(1e-8),
        );
        sh.state
    };
    let pm = period_map_with(&model, &settings, &y0, None, err_con).unwrap();
    let n = y0.len();
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let h = 1e-5 * model.states()[j].scale;
        let mut yp = y0.clone();
        yp[j] += h;
        let p = period_map(&model, &settings, &yp, None).unwrap();
        yp[j] = y0[j] - h;
        let m = period_map(&model, &settings, &yp, None).unwrap();
        for i in 0..n {
            let fd = (p.y_end[i] - m.y_end[i]) / (2.0 * h);
            // In scaled units (dy_i/scale_i per dy0_j/scale_j).
            let sc = model.states()[j].scale / model.states()[i].scale;
            let e = (fd - pm.dy_dy0[(i, j)]).abs() * sc;
            worst = worst.max(e);
        }
        let fdw = (p.work - m.work) / (2.0 * h);
        let e = (fdw - pm.dw_dy0[j]).abs() * model.states()[j].scale / model.work_scale();
        worst = worst.max(e);
    }
    eprintln!("{extra:?} (sensitivity error control {err_con}): monodromy vs central differences, worst scaled error {worst:e}");
    assert!(worst < bound, "{extra:?}: monodromy off by {worst:e}");
}

#[test]
fn monodromy_matches_finite_differences() {
    // Measured 1.08e-9 (sensitivities under error control) and 4.36e-8 (not); bounds 3x. With
    // the hand-made force-velocity curve, 6.5e-10 and 1.26e-8 (bounds 2e-9 and 3.8e-8).
    monodromy_vs_fd(&[], true, 3.3e-9);
    monodromy_vs_fd(&[], false, 1.3e-7);
}

#[test]
fn monodromy_matches_finite_differences_stiff() {
    // Measured 2.03e-7 (under error control) and 6.5e-9 (not); bounds 3x (hand-made FV curve:
    // 2.0e-7 and 3.5e-8).
    monodromy_vs_fd(&STIFF, true, 6e-7);
    monodromy_vs_fd(&STIFF, false, 2e-8);
}

fn p_star_at(sets: &[String], y_guess: &[f64]) -> f64 {
    let lc = LoadedConfig::from_text("", "test", sets).unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    let sh = shoot(&model, &settings, y_guess, &ShootingOptions::new(1e-11));
    assert!(sh.converged(), "{}", sh.outcome);
    sh.p_star
}

/// Every component of dP*/dθ against a central difference of P*, relative to the difference:
/// at most `bound`, except the component named in `exception` (symbol, relative bound,
/// elasticity bound), which is nearly zero and limited by the central difference's noise.
fn gradient_vs_fd(extra: &[&'static str], bound: f64, exception: Option<(&str, f64, f64)>) {
    let base: Vec<String> = with(extra).iter().map(|s| s.to_string()).collect();
    let (lc, model, settings) = load(&with(extra));
    let sh = shoot(
        &model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(1e-11),
    );
    assert!(sh.converged());
    let g = gradient(&model, &settings, &sh.state, &lc.param_sens(&model)).unwrap();
    let c = &lc.config;
    let keys = [
        "oscillator.c1",
        "oscillator.c2",
        "oscillator.c3",
        "oscillator.f_d",
        "excitation.duty",
        "excitation.u_max",
        "excitation.frequency",
    ];
    // The gradient's parameters are these keys, in this order.
    let declared: Vec<&str> = g.params.iter().map(|p| p.key).collect();
    assert_eq!(declared, keys);
    let values: Vec<(&str, f64)> = g
        .params
        .iter()
        .map(|p| (p.key, lc.get(p).unwrap()))
        .collect();
    assert_eq!(values[3].1, lc.f_d());
    for (k, (key, v)) in values.iter().enumerate() {
        if c.oscillator.retune && *key == "oscillator.f_d" {
            continue; // f_d = f: not an independent parameter (its term is in d/df)
        }
        let h = 1e-4 * v.abs().max(0.1);
        let mut sp = base.clone();
        sp.push(format!("{key}={:e}", v + h));
        let mut sm = base.clone();
        sm.push(format!("{key}={:e}", v - h));
        let fd = (p_star_at(&sp, &sh.state) - p_star_at(&sm, &sh.state)) / (2.0 * h);
        let e = (fd - g.d_p_star[k]).abs() / fd.abs();
        // The same difference as an elasticity, (dP*/P*) / (dtheta/theta): where a component
        // is nearly zero (P* almost stationary in theta) the central difference is limited by
        // the solver's noise, not by the gradient.
        let elasticity = (fd - g.d_p_star[k]).abs() * v.abs() / sh.p_star.abs();
        eprintln!(
            "{extra:?}: dP*/d{} = {:.10e} (FD {:.10e}, rel {e:.1e}, elasticity {elasticity:.1e})",
            g.params[k].symbol, g.d_p_star[k], fd
        );
        let symbol = g.params[k].symbol;
        let (rel_bound, el_bound) = match exception {
            Some((name, r, el)) if name == symbol => (r, el),
            _ => (bound, f64::INFINITY),
        };
        assert!(
            e <= rel_bound && elasticity <= el_bound,
            "{extra:?}: dP*/d{symbol}: {} vs FD {fd} ({e:e}, elasticity {elasticity:e})",
            g.d_p_star[k]
        );
    }
}

#[test]
fn gradient_matches_finite_differences() {
    // u_max = 1 is the upper bound: a central difference needs room on both sides.
    // Measured: 5.2e-7 at worst (f), 2.4e-8 to 1.2e-7 for the others (hand-made FV curve: 5.3e-7
    // and 8.7e-8 to 4.5e-7).
    gradient_vs_fd(&["excitation.u_max=0.9"], 1.6e-6, None);
}

#[test]
fn gradient_matches_finite_differences_retuned() {
    gradient_vs_fd(
        &[
            "oscillator.retune=true",
            "excitation.frequency=1.5",
            "excitation.u_max=0.5",
        ],
        5e-7,
        None,
    );
    // Measured 1.6e-7 at worst (c1), 1.4e-7 (D), 1.9e-8 to 4.3e-8 for the others. With the
    // hand-made force-velocity curve it was 3.0e-8 at worst (f), and the bound 9e-8. The
    // difference is the central difference's noise, not the gradient's error: d/dc1 by
    // central differences with step h (relative) is off the gradient by 1.4e-4, 1.3e-5,
    // 1.4e-6 at h = 1e-2, 3e-3, 1e-3 (falling as h^2), then 1.1e-7, 1.6e-7, 7e-8, 2.0e-7 at
    // h = 3e-4 to 1e-5: the floor, P*'s noise at rtol 1e-12 (a few 1e-11 relative) over h,
    // divided by the elasticity (2.4 for c1).
    // d/dD alike (1.8e-6 at h = 1e-3, 1.4e-7 to 9e-7 from 3e-4 down). Bound 3x the floor.
}

#[test]
fn gradient_matches_finite_differences_stiff() {
    // Measured: 1.9e-7 (u_max) and 1.5e-7 (D) at worst, c1, c3 and f_d 5.6e-8, 5.1e-8 and
    // 5.6e-8; dP*/df, nearly zero (-1.07e-3 W/kg per Hz at P* = 0.0998 W/kg), 1.8e-5 relative
    // and 1.9e-7 as an elasticity. With the hand-made force-velocity curve: 8.8e-7 (c1, f_d)
    // at worst, and dP*/df 5.2e-6 relative, 1.3e-8 as an elasticity, held to 1.6e-5 and 4e-8.
    // That exception is the central difference's noise: against the gradient, d/df by central
    // differences is off by 1.1e-2, 1.0e-3, 1.2e-4 at h = 1e-2, 3e-3, 1e-3 (as h^2), then
    // 2.2e-5, 1.8e-5, 2.8e-5 and 4.7e-4 at h = 3e-4, 1e-4, 3e-5 and 1e-5 (the floor: P*'s noise,
    // about 2e-11 relative, over h, divided by the small elasticity). Bounds 3x the measured.
    gradient_vs_fd(
        &[STIFF[0], STIFF[1], "excitation.u_max=0.9"],
        2.6e-6,
        Some(("f", 5.5e-5, 6e-7)),
    );
}

#[test]
fn newton_failure_falls_back_to_cycling_and_says_so() {
    let (_, model, mut settings) = load(&["solver.periodic=shooting", "solver.max_cycles=3"]);
    // A residual tolerance below the rounding level: Newton cannot meet it.
    settings.steady_tol = 1e-30;
    let sh = shoot(
        &model,
        &settings,
        &model.initial_state(),
        &ShootingOptions {
            max_iter: 4,
            ..ShootingOptions::new(1e-30)
        },
    );
    assert!(
        matches!(
            sh.outcome,
            workloop::sim::shooting::ShootingOutcome::MaxIterations { iterations: 4, .. }
        ),
        "{}",
        sh.outcome
    );
    let r = simulate(&model, &settings).unwrap();
    let used = r.shooting.as_ref().expect("shooting recorded");
    assert!(!used.converged());
    // The fallback cycled from the initial state, up to the cycle limit.
    assert_eq!(r.cycles.len(), 3);
    assert_eq!(r.initial_state, model.initial_state());
    assert!(!r.steady);
}

#[test]
fn shooting_in_simulate_counts_and_reports() {
    let (_, model, settings) = load(&with(&["solver.periodic=shooting"]));
    let r = simulate(&model, &settings).unwrap();
    let sh = r.shooting.as_ref().unwrap();
    assert!(sh.converged() && sh.stable);
    assert!(r.steady);
    assert_eq!(r.cycles.len(), 2, "two cycles from the fixed point");
    assert!(r.cycles[0].residual < settings.steady_tol);
    assert!(r.initial_state_description.contains("Newton shooting"));
}
