//! Newton shooting against plain cycling, the monodromy matrix and the P* gradient against
//! central finite differences.

use workloop::config::LoadedConfig;
use workloop::model::system::MuscleOscillator;
use workloop::model::Model;
use workloop::sim::gradient::gradient;
use workloop::sim::period_map::{period_map, period_map_with};
use workloop::sim::shooting::{shoot, ShootingOptions};
use workloop::sim::{simulate, Settings};

fn load(sets: &[&str]) -> (LoadedConfig, MuscleOscillator, Settings) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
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

fn shooting_matches_cycling(extra: &[&'static str]) {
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
    for (i, sv) in model.states().iter().enumerate() {
        let d = (sh.state[i] - start[i]).abs() / sv.scale;
        assert!(d <= 1e-9, "{extra:?}: state {i} differs by {d:e} (scaled)");
    }
    let dp = (sh.p_star - cyc.p_star()).abs() / cyc.p_star().abs();
    assert!(
        dp <= 1e-9,
        "{extra:?}: P* {} vs {} ({dp:e})",
        sh.p_star,
        cyc.p_star()
    );
    let cycled = cyc.cycles.len() as u32;
    eprintln!(
        "{extra:?}: P* {:.12} shooting {} periods (residuals {:?}), cycling {cycled}; multipliers {:?}",
        sh.p_star, sh.periods, sh.residuals, sh.floquet
    );
    assert!(
        sh.periods < cycled,
        "{extra:?}: shooting {} >= cycling {cycled}",
        sh.periods
    );
    assert!(sh.stable);
}

#[test]
fn shooting_matches_cycling_default() {
    shooting_matches_cycling(&[]);
}

#[test]
fn shooting_matches_cycling_slow_muscle_low_excitation() {
    shooting_matches_cycling(&[
        "muscle.strain_rate_max=5",
        "excitation.u_max=0.1",
        "excitation.frequency=0.5",
    ]);
}

#[test]
fn shooting_matches_cycling_stiff() {
    shooting_matches_cycling(&STIFF);
}

#[test]
fn shooting_matches_cycling_fast_drive() {
    shooting_matches_cycling(&[
        "excitation.frequency=2",
        "excitation.duty=0.3",
        "oscillator.c3=0.8",
    ]);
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
    monodromy_vs_fd(&[], true, 1e-6);
    monodromy_vs_fd(&[], false, 1e-6);
}

#[test]
fn monodromy_matches_finite_differences_stiff() {
    monodromy_vs_fd(&STIFF, true, 1e-6);
    monodromy_vs_fd(&STIFF, false, 1e-6);
}

fn p_star_at(sets: &[String], y_guess: &[f64]) -> f64 {
    let lc = LoadedConfig::from_text("", "test", sets).unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    let sh = shoot(&model, &settings, y_guess, &ShootingOptions::new(1e-11));
    assert!(sh.converged(), "{}", sh.outcome);
    sh.p_star
}

fn gradient_vs_fd(extra: &[&'static str]) {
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
        let e = (fd - g.d_p_star[k]).abs() / fd.abs().max(1e-3 * sh.p_star.abs());
        // The same difference as an elasticity, (dP*/P*) / (dtheta/theta): where a component
        // is nearly zero (P* almost stationary in theta) the central difference is limited by
        // the solver's noise, about 1e-7 in these units at rtol 1e-12, not by the gradient.
        let elasticity = (fd - g.d_p_star[k]).abs() * v.abs() / sh.p_star.abs();
        eprintln!(
            "{extra:?}: dP*/d{} = {:.10e} (FD {:.10e}, rel {e:.1e}, elasticity {elasticity:.1e})",
            g.params[k].symbol, g.d_p_star[k], fd
        );
        assert!(
            e <= 1e-5 || elasticity <= 1e-6,
            "{extra:?}: dP*/d{}: {} vs FD {fd} ({e:e}, elasticity {elasticity:e})",
            g.params[k].symbol,
            g.d_p_star[k]
        );
    }
}

#[test]
fn gradient_matches_finite_differences() {
    // u_max = 1 is the upper bound: a central difference needs room on both sides.
    gradient_vs_fd(&["excitation.u_max=0.9"]);
}

#[test]
fn gradient_matches_finite_differences_retuned() {
    gradient_vs_fd(&[
        "oscillator.retune=true",
        "excitation.frequency=1.5",
        "excitation.u_max=0.5",
    ]);
}

#[test]
fn gradient_matches_finite_differences_stiff() {
    gradient_vs_fd(&[STIFF[0], STIFF[1], "excitation.u_max=0.9"]);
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
