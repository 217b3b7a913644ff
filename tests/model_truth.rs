//! The engine against independent truth: analytic solutions, finite differences, invariants
//! and tighter-tolerance runs.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use workloop::config::LoadedConfig;
use workloop::model::bezier::{CompositeCurve, Extension};
use workloop::model::curves::{build_curve, CurveKind};
use workloop::model::system::MuscleOscillator;
use workloop::model::Model;
use workloop::sim::{simulate, RunResult};

fn load(sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_text("", "test", &sets).unwrap()
}

fn run(sets: &[&str]) -> (MuscleOscillator, RunResult) {
    let lc = load(sets);
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    let result = simulate(&model, &settings).unwrap();
    (model, result)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Worst relative error of the activation over 10 excitation cycles against its
/// piecewise-exponential solution, propagated exactly from edge to edge.
fn activation_error(method: &str, rtol: &str) -> f64 {
    let (model, r) = run(&[
        &format!("solver.method={method}"),
        &format!("solver.rtol={rtol}"),
        "solver.atol=1e-16",
        "solver.steady_tol=1e-6",
        "solver.min_cycles=10",
        "solver.max_cycles=10",
        "output.whole_run=true",
        "excitation.frequency=2.0",
        "excitation.duty=0.3",
        "excitation.u_max=0.7",
    ]);
    let act = model.muscle.activation;
    let series = r.whole_run.as_ref().unwrap();
    assert_eq!(r.cycles.len(), 10);
    assert_eq!(series.len(), 10 * 200);
    let (f, d, u_max) = (2.0, 0.3, 0.7);
    let period = 1.0 / f;
    let a = series.column("a").unwrap();
    let mut a_edge = 0.0;
    let mut worst: f64 = 0.0;
    let mut k = 0;
    for n in 0..10 {
        let t0 = n as f64 * period;
        let a_off = act.exact(a_edge, u_max, d * period);
        while k < series.len() && series.cycle[k] == n {
            let t = series.t[k] - t0;
            let exact = if t < d * period {
                act.exact(a_edge, u_max, t)
            } else {
                act.exact(a_off, 0.0, t - d * period)
            };
            if exact > 0.0 {
                worst = worst.max(rel(a[k], exact));
            } else {
                assert_eq!(a[k], 0.0);
            }
            k += 1;
        }
        a_edge = act.exact(a_off, 0.0, (1.0 - d) * period);
        // The state at each cycle end is the solver's own, not a dense-output sample.
        worst = worst.max(rel(r.cycles[n as usize].state_end[0], a_edge));
    }
    assert_eq!(k, series.len());
    eprintln!("activation, {method} at rtol {rtol}: worst relative error {worst:e}");
    worst
}

/// The global error of a multistep method accumulates over the ~10^3 steps of a run: at
/// rtol 1e-11 Adams stays near 1.1e-10, BDF (lower order per step) at 1.3e-9; BDF needs
/// rtol 1e-12 for 2.8e-10. The README quotes these three figures; each bound is about 3x
/// the measured value (re-measured 2026-12-20 with the force-velocity curve fitted to
/// published relations; the hand-made one gave 1.7e-10, 1.9e-9 and 2.1e-10: the activation
/// does not depend on the mechanics, but CVODE's step sizes do).
#[test]
fn activation_matches_piecewise_exponential() {
    let adams = activation_error("adams", "1e-11");
    assert!(adams <= 3.4e-10, "{adams:e}"); // measured 1.13e-10
    let bdf = activation_error("bdf", "1e-11");
    assert!(bdf <= 4e-9, "{bdf:e}"); // measured 1.34e-9
    let bdf_tight = activation_error("bdf", "1e-12");
    assert!(bdf_tight <= 8.4e-10, "{bdf_tight:e}"); // measured 2.78e-10
}

/// With the muscle switched off (u_max = 0, FP = 0) the oscillator is free and critically damped.
#[test]
fn free_oscillator_matches_critically_damped_response() {
    let (model, r) = run(&[
        "excitation.u_max=0.0",
        "curves.passive_force_length.points=[[0.7, 0.0], [1.0, 0.0], [1.3, 0.0], [1.6, 0.0]]",
        "solver.rtol=1e-11",
        "solver.atol=1e-14",
        "solver.steady_tol=1e-6",
        "solver.min_cycles=3",
        "solver.max_cycles=3",
        "output.whole_run=true",
    ]);
    let osc = model.oscillator;
    let g = model.muscle.geometry;
    let s = r.whole_run.as_ref().unwrap();
    let x_init = g.l_tot - g.l0;
    let (lm, vm) = (s.column("l_m").unwrap(), s.column("v_m").unwrap());
    let mut worst_x: f64 = 0.0;
    let mut worst_v: f64 = 0.0;
    for k in 0..s.len() {
        let (x, v) = osc.free_response(x_init, 0.0, s.t[k]);
        worst_x = worst_x.max(((g.l_tot - lm[k]) - x).abs() / g.l0);
        worst_v = worst_v.max((-vm[k] - v).abs() / g.v_scale);
    }
    eprintln!("free oscillator: worst |dx|/l0 {worst_x:e}, |dv|/(l0 eps0) {worst_v:e}");
    // Measured 4.20e-11 of l0 (the README's figure) and 6.88e-11 of l0 eps0 with the default
    // oscillator of 2026-12-20 (4.43e-11 and 6.23e-11 with the one before); bounds about 3x.
    assert!(worst_x <= 1.3e-10, "{worst_x:e}");
    assert!(worst_v <= 1.9e-10, "{worst_v:e}");
    // No muscle force, no work.
    assert!(r.cycles.iter().all(|c| c.work == 0.0));
}

/// The analytic Jacobian against central finite differences at random states away from kinks.
#[test]
fn jacobian_matches_finite_differences() {
    let model = load(&[]).build_root().unwrap();
    let g = model.muscle.geometry;
    let scales: Vec<f64> = model.states().iter().map(|s| s.scale).collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let breaks_l: Vec<f64> = [CurveKind::ActiveForceLength, CurveKind::PassiveForceLength]
        .iter()
        .flat_map(|&k| model.muscle.curves.get(k).breakpoints())
        .collect();
    let breaks_v = model.muscle.curves.force_velocity().breakpoints();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    while checked < 200 {
        let a: f64 = rng.random_range(0.0..1.0);
        let lh: f64 = rng.random_range(0.3..2.0);
        let vh: f64 = rng.random_range(-1.3..1.3);
        let h_rel = 1e-6;
        if breaks_l.iter().any(|b| (lh - b).abs() < 1e-4)
            || breaks_v.iter().any(|b| (vh - b).abs() < 1e-4)
        {
            continue;
        }
        let y = [a, g.l_tot - lh * g.l0, -vh * g.v_scale];
        for u in [0.0, 0.35, 1.0] {
            let mut jac = DMatrix::<f64>::zeros(3, 3);
            model.jacobian(&y, u, &mut jac.as_view_mut());
            for j in 0..3 {
                let h = h_rel * scales[j];
                let (mut yp, mut ym) = (y, y);
                yp[j] += h;
                ym[j] -= h;
                let (mut fp, mut fm) = ([0.0; 3], [0.0; 3]);
                model.rhs(&yp, u, &mut fp);
                model.rhs(&ym, u, &mut fm);
                for i in 0..3 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    // Compare in the scaled variables, where entries are O(1) to O(1e3).
                    let scale = scales[j] / scales[i];
                    let (e_fd, e_an) = (fd * scale, jac[(i, j)] * scale);
                    let err = (e_fd - e_an).abs();
                    worst = worst.max(err / (1.0 + e_an.abs()));
                    assert!(
                        err <= 5e-9 * (1.0 + e_an.abs()), // worst measured 2.12e-9 (1.57e-9 with the hand-made FV curve)
                        "J[{i},{j}] at a={a} lh={lh} vh={vh} u={u}: analytic {e_an:e}, FD {e_fd:e}"
                    );
                }
            }
        }
        checked += 1;
    }
    eprintln!("Jacobian against central differences: worst |error| / (1 + |entry|) {worst:e}");
}

/// Bézier evaluation inverts x(t): y(x(t)) = y(t) and dy/dx = y'(t)/x'(t) for random t.
/// y to 2 ulps of the problem, as tests/curve_inversion.rs counts them: eps (max(1, |y|) +
/// |dy/dx| max(1, |x|)), since x(t) is itself rounded and a steep curve turns that into an
/// error in y. Measured 1.48 at worst (the force-velocity curve's shortening segment near the
/// isometric point, slope 4.96); every other segment 1.0 or less. (The bound was 4 eps
/// (1 + |y|), without the slope term: the hand-made curve, isometric slope 4, reached 3.16
/// of that, the fitted one, slope 4.96, 4.32, on the same segment.)
#[test]
fn bezier_round_trips() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let model = load(&[]).build_root().unwrap();
    for kind in CurveKind::ALL {
        let c = model.muscle.curves.get(kind);
        for seg in c.segments() {
            for _ in 0..2000 {
                let t: f64 = rng.random_range(0.0..=1.0);
                let (p, d) = seg.at(t);
                let (y, s) = c.eval(p[0]);
                let slope = d[1] / d[0];
                let ulp = f64::EPSILON * (p[1].abs().max(1.0) + slope.abs() * p[0].abs().max(1.0));
                assert!(
                    (y - p[1]).abs() <= 2.0 * ulp,
                    "{} t={t}: {y} vs {} ({:.2} ulp)",
                    c.name(),
                    p[1],
                    (y - p[1]).abs() / ulp
                );
                assert!(
                    (s - slope).abs() <= 1e-9 * (1.0 + slope.abs()),
                    "{} t={t}: slope {s} vs {slope}",
                    c.name()
                );
            }
        }
    }
    // A random, strongly curved but monotone segment too.
    for _ in 0..200 {
        let x1: f64 = rng.random_range(0.01..1.0);
        let x2: f64 = rng.random_range(x1..2.0);
        let pts = [
            [0.0, rng.random()],
            [x1, rng.random()],
            [x2, rng.random()],
            [2.0 + rng.random::<f64>(), rng.random()],
        ];
        let c =
            CompositeCurve::new("random", &pts, Extension::Constant, Extension::Constant).unwrap();
        for _ in 0..100 {
            let t: f64 = rng.random();
            let (p, _) = c.segments()[0].at(t);
            assert!((c.value(p[0]) - p[1]).abs() <= 1e-14, "{pts:?} t={t}");
        }
    }
}

#[test]
fn curves_are_rejected_with_their_name_and_points() {
    let e = build_curve(
        CurveKind::ActiveForceLength,
        &[
            [0.44, 0.0],
            [1.2, 0.0],
            [0.3, 1.0],
            [1.0, 1.0],
            [1.3, 1.0],
            [1.3, 0.0],
            [1.8, 0.0],
        ],
    )
    .unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("active_force_length") && m.contains("segment 0") && m.contains("(1.2, 0)"),
        "{m}"
    );
    let e = build_curve(
        CurveKind::PassiveForceLength,
        &[[0.7, 0.0], [1.0, 0.0], [1.5, 1.0]],
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("needs 4 control points, got 3"),
        "{e}"
    );
    let mut fv = CurveKind::ForceVelocity.default_points();
    fv[3] = [0.0, 1.1];
    let e = build_curve(CurveKind::ForceVelocity, &fv).unwrap_err();
    assert!(
        e.to_string().contains("point 3") && e.to_string().contains("(0, 1)"),
        "{e}"
    );
    let mut fv = CurveKind::ForceVelocity.default_points();
    fv[5] = [f64::NAN, 1.5];
    assert!(build_curve(CurveKind::ForceVelocity, &fv)
        .unwrap_err()
        .to_string()
        .contains("not finite"));
    // Control points in order but x(t) folding back (cusp) are rejected too.
    let e = CompositeCurve::new(
        "cusp",
        &[[0.0, 0.0], [2.0, 1.0], [-1.0, 1.0], [1.0, 0.0]],
        Extension::Constant,
        Extension::Constant,
    );
    assert!(e.is_err());
}

/// Table 2 scaling: every dimensionless output is the same at every lambda. At lambda = 8 (a
/// power of two) every scaled quantity is an exact binary multiple of the root model's, so the
/// run is the same bit for bit. At lambda = 10 the scaled quantities round differently, CVODE's
/// step-size choices (from local error estimates far below the state, so carrying its
/// rounding) differ slightly, and the outputs agree to rounding amplified by the integrator:
/// P* to 2.4e-14 here (the README's figure); see tests/paper_table3.rs for the rows of Table 3.
#[test]
fn lambda_scaling_is_exact() {
    let (_, r1) = run(&[]);
    let (_, r8) = run(&["scaling.lambda=8"]);
    let (_, r10) = run(&["scaling.lambda=10"]);
    assert!(r1.steady && r8.steady && r10.steady);
    let series = |r: &RunResult, name: &str| r.steady_series.column(name).unwrap().to_vec();
    // lambda = 8: exact. Work scales with lambda^3, forces with lambda^2.
    assert_eq!(r8.p_star().to_bits(), r1.p_star().to_bits());
    assert_eq!(r8.work(), 512.0 * r1.work());
    assert_eq!(r8.stats, r1.stats);
    for name in ["lh", "vh", "F_norm", "a"] {
        assert_eq!(series(&r8, name), series(&r1, name), "{name} at lambda 8");
    }
    let f8: Vec<f64> = series(&r1, "F_m").iter().map(|f| 64.0 * f).collect();
    assert_eq!(series(&r8, "F_m"), f8);
    // lambda = 10: rounding, amplified.
    let d = rel(r10.p_star(), r1.p_star());
    let dw = rel(r10.work(), 1000.0 * r1.work());
    eprintln!(
        "lambda 10: P* {} vs {}, relative difference {d:e}; work {dw:e}",
        r1.p_star(),
        r10.p_star()
    );
    assert!(d <= 7e-14, "{d:e}"); // measured 2.43e-14 (2.29e-14 with the hand-made FV curve)
    assert!(dw <= 7e-14, "{dw:e}"); // measured 2.43e-14
                                    // Measured: lh 1.22e-13, vh 1.19e-13, F_norm 1.03e-13, a 1.54e-13 (with the hand-made FV
                                    // curve and its oscillator: 1.06e-13, 5.4e-14, 1.01e-13, 2.38e-13). The bounds were about
                                    // 3x those; vh's is raised from 1.6e-13 to 3x its new value, the others still hold 2.5x
                                    // to 4.5x.
    for (name, bound) in [
        ("lh", 3.2e-13),
        ("vh", 3.6e-13),
        ("F_norm", 3e-13),
        ("a", 7e-13),
    ] {
        let worst = series(&r1, name)
            .iter()
            .zip(series(&r10, name))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!("lambda 10: {name} differs by {worst:e} at most");
        assert!(worst <= bound, "{name}: {worst:e}");
    }
    let f1 = series(&r1, "F_m");
    let f10 = series(&r10, "F_m");
    let f0 = 7.068583470577035e-3; // sigma0 pi/4 (l0/R)^2 at the root size
    let worst = f1
        .iter()
        .zip(&f10)
        .map(|(a, b)| (b - 100.0 * a).abs() / (100.0 * f0))
        .fold(0.0, f64::max);
    eprintln!("lambda 10: F_m / (100 F0) differs by {worst:e} at most");
    assert!(worst <= 3e-13, "F_m: {worst:e}"); // measured 1.03e-13
}

/// BDF and Adams (Newton and fixed point) agree on P* to the tolerance.
#[test]
fn bdf_and_adams_agree() {
    let base = ["solver.rtol=1e-10", "solver.steady_tol=1e-8"];
    let p = |extra: &[&str]| {
        let mut s = base.to_vec();
        s.extend_from_slice(extra);
        let (_, r) = run(&s);
        assert!(r.steady);
        r.p_star()
    };
    let bdf = p(&[]);
    let adams = p(&["solver.method=adams"]);
    let adams_fp = p(&["solver.method=adams", "solver.nonlinear=fixed_point"]);
    eprintln!("BDF {bdf:.12}, Adams {adams:.12}, Adams fixed-point {adams_fp:.12}");
    // Measured 1.04e-8 (the README's 1.0e-8) and 7.8e-9: each method's own error at rtol
    // 1e-10, almost all of it BDF's (BDF 63.052699193933 is 1.03e-8 below the certified
    // 63.05269984055, Adams 63.052699851481 1.7e-10 above it and Adams with fixed-point
    // iteration 63.052699688416 2.4e-9 below; see cli_errors.rs). The bound was 1e-8 against
    // 9.7e-9 measured with the hand-made force-velocity curve, where BDF was 1.3e-8 below and
    // Adams 3.0e-9 below (the same side, so their difference was smaller than BDF's error).
    // It is now 3e-8: 3x the measured difference, and 3x the "about 1e-8" that the README
    // states for BDF at the default tolerances.
    assert!(rel(adams, bdf) <= 3e-8, "{:e}", rel(adams, bdf));
    assert!(rel(adams_fp, bdf) <= 3e-8, "{:e}", rel(adams_fp, bdf));
}

/// P* converges as rtol goes from 1e-6 to 1e-12: the error against a 1e-13 run shrinks.
#[test]
fn p_star_converges_with_rtol() {
    let p = |rtol: f64| {
        let st = (100.0 * rtol).max(1e-10);
        let (_, r) = run(&[
            &format!("solver.rtol={rtol:e}"),
            &format!("solver.atol={rtol:e}"),
            &format!("solver.steady_tol={st:e}"),
            "solver.min_cycles=20",
        ]);
        assert!(r.steady, "rtol {rtol}");
        r.p_star()
    };
    let reference = p(1e-13);
    let errors: Vec<f64> = [1e-6, 1e-8, 1e-10, 1e-12]
        .iter()
        .map(|&t| rel(p(t), reference))
        .collect();
    eprintln!("P* errors at rtol 1e-6, 1e-8, 1e-10, 1e-12 against 1e-13: {errors:?}");
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "{errors:?}");
    }
    // The README's figures: measured 4.56e-5, 3.91e-7, 1.11e-8 and 9.75e-11; bounds 3x (with
    // the hand-made force-velocity curve and its oscillator, until 2026-12-20: 2.93e-5,
    // 1.79e-7, 1.28e-8 and 1.77e-10).
    let bounds = [1.4e-4, 1.2e-6, 3.3e-8, 2.9e-10];
    for (k, (e, b)) in errors.iter().zip(bounds).enumerate() {
        assert!(*e <= b, "rung {k}: {e:e} > {b:e} ({errors:?})");
    }
}

/// The engine's steadiness and turns: two turns per cycle, shortening while on.
#[test]
fn steady_cycle_has_two_turns_and_positive_work() {
    let (_, r) = run(&[]);
    assert!(r.steady);
    let last = r.last();
    assert_eq!(last.turns.len(), 2, "{:?}", last.turns);
    assert!(last.work > 0.0 && last.p_star > 0.0);
    assert!(last.residual < 1e-8);
    // The work integral (a quadrature of F xdot) equals the area of the work loop from the
    // samples (trapezoid on -F dl, a closed loop), to the sampling error.
    let f = r.steady_series.column("F_m").unwrap();
    let l = r.steady_series.column("l_m").unwrap();
    let n = f.len();
    let mut area = 0.0;
    for k in 0..n {
        let k1 = (k + 1) % n;
        area -= 0.5 * (f[k] + f[k1]) * (l[k1] - l[k]);
    }
    // The last interval closes on the cycle end, which equals the start to the residual.
    assert!(
        rel(area, last.work) < 1e-3,
        "loop area {area:e} vs work {:e}",
        last.work
    );
}

/// `solver.turn_restart = false` (with `kink_restart = false`: no restart at any located
/// root) still locates and reports every turn, at the same times, and restarts nowhere; P*
/// stays within the integration error of the default run. Plain cycling, 12 cycles, so both
/// runs record the same cycles; the turn times of the last cycle agree to 1e-9 s.
#[test]
fn turns_are_located_without_restarting_there() {
    let p = |restart: bool| {
        let r = run(&[
            "solver.periodic=cycling",
            "solver.min_cycles=12",
            &format!("solver.kink_restart={restart}"),
            &format!("solver.turn_restart={restart}"),
        ])
        .1;
        assert!(r.steady);
        r
    };
    let (with, without) = (p(true), p(false));
    assert!(with.root_restarts > 0);
    assert_eq!(without.root_restarts, 0);
    let turns = |r: &RunResult| r.last().turns.iter().map(|t| t.t).collect::<Vec<f64>>();
    let (a, b) = (turns(&with), turns(&without));
    assert_eq!(a.len(), 2, "{a:?}");
    assert_eq!(a.len(), b.len(), "{a:?} {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-9, "{a:?} {b:?}");
    }
    // Measured: 1.3e-8 and 2.5e-9 from the certified value (the work-precision benchmark).
    let d = rel(with.p_star(), without.p_star());
    assert!(d <= 5e-8, "{d:e}");
}

/// The stiff, slow muscle (eps0 = 0.05 1/s) lengthens past vh = 1, the end of the FV curve:
/// the crossings are located and restarted at, and P* converges as on smooth problems.
/// The oscillator is pinned (c1 = c2 = 1, c3 = 0.5, f_d = 1 Hz, D = 0.5): on it, stepping
/// through the kinks instead leaves a 1.5x larger error at rtol 1e-10. (With
/// the shipped oscillator P* of this muscle is a small difference of large works, 0.080 W/kg,
/// and its relative error is dominated by that cancellation, with or without restarts.)
#[test]
fn kinks_are_located_and_accuracy_kept() {
    let p = |rtol: &str, restart: bool| {
        let (_, r) = run(&[
            "muscle.strain_rate_max=0.05",
            "muscle.tau_act=0.025",
            "oscillator.c1=1",
            "oscillator.c2=1",
            "oscillator.c3=0.5",
            "oscillator.f_d=1",
            "excitation.duty=0.5",
            &format!("solver.rtol={rtol}"),
            &format!("solver.atol={rtol}"),
            "solver.steady_tol=1e-6",
            "solver.min_cycles=12",
            &format!("solver.kink_restart={restart}"),
        ]);
        assert!(r.steady);
        r
    };
    let reference = p("1e-12", true);
    let last = reference.last();
    assert!(
        last.velocity_range.1 > 1.0,
        "vh range {:?}",
        last.velocity_range
    );
    assert!(last.crossings >= 2, "crossings {}", last.crossings);
    let with = rel(p("1e-10", true).p_star(), reference.p_star());
    let without = rel(p("1e-10", false).p_star(), reference.p_star());
    eprintln!(
        "eps0 = 0.05: P* error at rtol 1e-10 with restarts {with:e}, stepping through {without:e}"
    );
    // The README's figures: measured 1.33e-9 with restarts, 2.01e-9 without (with the
    // hand-made force-velocity curve, the default until 2026-12-20: 8.84e-10 and 2.26e-9).
    assert!(with <= 2.5e-9, "{with:e}");
    assert!(without <= 6.5e-9, "{without:e}");
    // The restarts' benefit at this tolerance: measured 1.51x. This asserted 2x, against the
    // 2.56x measured with the hand-made curve; but the ratio at one tolerance scatters (the
    // README's restart table): on this config, against the rtol 1e-12 run, at rtol 1e-9,
    // 3e-10, 1e-10, 3e-11 and 1e-11 it is 3.04, 0.09, 1.51, 1.91 and 1.44 with the fitted
    // curve, and 2.19, 1.13, 2.85, 0.87 and 0.01 with the hand-made one (2026-12-20), so a
    // 2x at rtol 1e-10 was the old curve's number, not a property. What is held: restarting
    // is not worse here.
    assert!(without > with, "with {with:e}, without {without:e}");
}
