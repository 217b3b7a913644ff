//! The fit recovers known parameters from data made by the model's own curves plus noise.

use rand::{Rng, SeedableRng};
use rand_distr_free::normal;
use workloop::fit::curve_fit::{fit_curve, r_squared, CurveParams};
use workloop::model::curves::{build_curve, CurveKind};
use workloop::model::physio::{
    ActiveForceLengthParams, ForceVelocityParams, PassiveForceLengthParams,
};

mod rand_distr_free {
    /// A standard normal deviate (Box-Muller), to avoid another dependency.
    pub fn normal(rng: &mut impl rand::Rng) -> f64 {
        let (u1, u2): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn check(kind: CurveKind, truth: CurveParams, xs: std::ops::Range<f64>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let true_curve = build_curve(kind, &truth.control_points().unwrap()).unwrap();
    let sigma = 0.01;
    let data: Vec<[f64; 2]> = (0..80)
        .map(|_| {
            let x = rng.random_range(xs.clone());
            [x, true_curve.value(x) + sigma * normal(&mut rng)]
        })
        .collect();
    let fit = fit_curve(kind, &data, 1, 20_000).unwrap();
    let r2_truth = r_squared(&true_curve, &data);
    eprintln!(
        "{}: r^2 fit {:.6}, truth {:.6}, {} evaluations; {:?}",
        kind.name(),
        fit.r_squared,
        r2_truth,
        fit.evaluations,
        fit.params
    );
    // A global optimum is at least as good as the truth on the data it was fitted to.
    assert!(
        fit.r_squared >= r2_truth - 1e-6,
        "fit {} < truth {}",
        fit.r_squared,
        r2_truth
    );
    // And the curve is the true one to within the noise, over the data's range.
    let worst = (0..=200)
        .map(|i| xs.start + (xs.end - xs.start) * i as f64 / 200.0)
        .map(|x| (fit.curve.value(x) - true_curve.value(x)).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 3.0 * sigma,
        "{}: worst deviation {worst}",
        kind.name()
    );
    // The parameters the data determine (the ends of the curves, the plateau) come back.
    let near = |a: f64, b: f64| (a - b).abs() < 0.03;
    match (&fit.params, &truth) {
        (CurveParams::ForceVelocity(f), CurveParams::ForceVelocity(t)) => {
            assert!(near(f.f_max, t.f_max))
        }
        (CurveParams::ActiveForceLength(f), CurveParams::ActiveForceLength(t)) => {
            assert!(near(f.l_min, t.l_min) && near(f.l_max, t.l_max))
        }
        (CurveParams::PassiveForceLength(f), CurveParams::PassiveForceLength(t)) => {
            assert!(near(f.l_start, t.l_start))
        }
        _ => unreachable!(),
    }
}

#[test]
fn force_velocity_fit_recovers_the_curve() {
    let truth = ForceVelocityParams {
        slope_isometric: 5.0,
        curvature: 0.7,
        f_max: 1.6,
        eccentric_shape: [0.4, 0.3],
    };
    check(
        CurveKind::ForceVelocity,
        CurveParams::ForceVelocity(truth),
        -1.0..1.0,
    );
}

#[test]
fn active_force_length_fit_recovers_the_curve() {
    let truth = ActiveForceLengthParams {
        l_min: 0.45,
        l_max: 1.75,
        ascending_shape: [0.3, 0.5],
        descending_shape: [0.45, 0.35],
    };
    check(
        CurveKind::ActiveForceLength,
        CurveParams::ActiveForceLength(truth),
        0.4..1.8,
    );
}

#[test]
fn passive_force_length_fit_recovers_the_curve() {
    let truth = PassiveForceLengthParams {
        l_start: 0.9,
        l_end: 1.6,
        f_end: 1.2,
        stiffness: 4.0,
        shape: [0.6, 0.5],
    };
    check(
        CurveKind::PassiveForceLength,
        CurveParams::PassiveForceLength(truth),
        0.8..1.7,
    );
}

#[test]
fn bad_data_is_refused() {
    assert!(
        fit_curve(CurveKind::ForceVelocity, &[[0.0, 1.0], [0.1, 1.0]], 1, 100)
            .unwrap_err()
            .contains("at least 3")
    );
    assert!(fit_curve(
        CurveKind::ForceVelocity,
        &[[0.0, 1.0], [0.1, 1.0], [0.2, 1.0]],
        1,
        100
    )
    .unwrap_err()
    .contains("equal"));
    assert!(fit_curve(
        CurveKind::ForceVelocity,
        &[[0.0, 1.0], [f64::NAN, 1.0], [0.2, 2.0]],
        1,
        100
    )
    .unwrap_err()
    .contains("not finite"));
}
