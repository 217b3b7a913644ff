//! Curves from physiological parameters satisfy the paper's constraints by construction.

use rand::SeedableRng;
use workloop::model::bezier::CompositeCurve;
use workloop::model::curves::{build_curve, CurveKind};
use workloop::model::physio::{
    ActiveForceLengthParams, ForceVelocityParams, PassiveForceLengthParams,
};

mod common;
use common::random_params;

/// dy/dx at the start (t = 0) or end (t = 1) of segment k.
fn slope(c: &CompositeCurve, k: usize, t: f64) -> f64 {
    let (_, d) = c.segments()[k].at(t);
    d[1] / d[0]
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn random_force_velocity_curves_meet_the_constraints() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    for _ in 0..500 {
        let p = random_params::force_velocity(&mut rng);
        let c = build_curve(CurveKind::ForceVelocity, &p.control_points().unwrap()).unwrap();
        // Through (-1, 0), (0, 1), (1, F_max).
        assert_eq!(c.value(-1.0), 0.0);
        assert!(close(c.value(0.0), 1.0));
        assert!(close(c.value(1.0), p.f_max));
        // Concentric part symmetric about F = -v: (x, y) on it implies (-y, -x) on it.
        for i in 0..=50 {
            let (q, _) = c.segments()[0].at(i as f64 / 50.0);
            assert!((c.value(-q[1]) + q[0]).abs() < 1e-12, "{p:?}: {q:?}");
        }
        // C1 at the isometric joint, with the given slope; zero slope at vh = 1; reciprocal at -1.
        assert!(close(slope(&c, 0, 1.0), p.slope_isometric), "{p:?}");
        assert!(close(slope(&c, 1, 0.0), p.slope_isometric), "{p:?}");
        assert!(slope(&c, 1, 1.0).abs() < 1e-12);
        assert!(close(slope(&c, 0, 0.0), 1.0 / p.slope_isometric));
    }
}

#[test]
fn random_force_length_curves_meet_the_constraints() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    for _ in 0..500 {
        let p = random_params::active_force_length(&mut rng);
        let c = build_curve(CurveKind::ActiveForceLength, &p.control_points().unwrap()).unwrap();
        assert_eq!(c.value(p.l_min), 0.0);
        assert!(close(c.value(1.0), 1.0));
        assert_eq!(c.value(p.l_max), 0.0);
        for (k, t) in [(0, 0.0), (0, 1.0), (1, 0.0), (1, 1.0)] {
            assert!(slope(&c, k, t).abs() < 1e-12, "{p:?} segment {k} t {t}");
        }
        let q = random_params::passive_force_length(&mut rng);
        let c = build_curve(CurveKind::PassiveForceLength, &q.control_points().unwrap()).unwrap();
        assert_eq!(c.value(q.l_start), 0.0);
        assert!(slope(&c, 0, 0.0).abs() < 1e-12);
        assert!(close(slope(&c, 0, 1.0), q.stiffness), "{q:?}");
        // The linear continuation keeps value and slope.
        let (y, s) = c.eval(q.l_end + 0.5);
        assert!(close(s, q.stiffness) && close(y, q.f_end + 0.5 * q.stiffness));
        // Passive force is never negative and never decreases.
        let mut last = 0.0;
        for i in 0..=100 {
            let v = c.value(q.l_start + (q.l_end - q.l_start) * i as f64 / 100.0);
            assert!(v >= last - 1e-15 && v >= 0.0, "{q:?}");
            last = v;
        }
    }
}

#[test]
fn impossible_parameters_are_rejected_by_name() {
    let fv = ForceVelocityParams {
        slope_isometric: 4.0,
        curvature: 1.2,
        f_max: 1.5,
        eccentric_shape: [0.5, 0.5],
    };
    assert!(fv.control_points().unwrap_err().contains("curvature = 1.2"));
    let fv = ForceVelocityParams {
        f_max: 0.9,
        curvature: 0.5,
        ..fv
    };
    assert!(fv.control_points().unwrap_err().contains("f_max = 0.9"));
    let fa = ActiveForceLengthParams {
        l_min: 0.4,
        l_max: 1.6,
        ascending_shape: [0.7, 0.5],
        descending_shape: [0.3, 0.3],
    };
    assert!(fa
        .control_points()
        .unwrap_err()
        .contains("ascending_shape = [0.7, 0.5]"));
    let fa = ActiveForceLengthParams {
        l_min: 1.1,
        ascending_shape: [0.3, 0.3],
        ..fa
    };
    assert!(fa.control_points().unwrap_err().contains("l_min = 1.1"));
    let fp = PassiveForceLengthParams {
        l_start: 1.0,
        l_end: 0.9,
        f_end: 1.0,
        stiffness: 2.0,
        shape: [0.5, 0.5],
    };
    assert!(fp.control_points().unwrap_err().contains("l_end = 0.9"));
    let fp = PassiveForceLengthParams {
        l_end: 1.6,
        stiffness: -2.0,
        ..fp
    };
    assert!(fp.control_points().unwrap_err().contains("stiffness = -2"));
}
