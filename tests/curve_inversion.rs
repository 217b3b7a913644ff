//! The fast curve evaluation (Newton from interpolated knots, stopped by its error bound)
//! agrees with an exhaustive bisection of x(t) = x to about one ulp in y, on the default
//! curves and on random curves from physiological parameters.

use rand::{Rng, SeedableRng};
use workloop::model::bezier::CompositeCurve;
use workloop::model::curves::{build_curve, CurveKind};

mod common;
use common::random_params;

/// y(x) by bisection in t down to adjacent floats, keeping the end with the smaller residual:
/// as exact as x(t) can be evaluated in f64, and independent of the code under test.
fn y_by_bisection(c: &CompositeCurve, x: f64) -> f64 {
    let seg = c
        .segments()
        .iter()
        .find(|s| x <= s.points()[3][0])
        .unwrap_or_else(|| c.segments().last().unwrap());
    let xt = |t: f64| seg.at(t).0[0];
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    loop {
        let mid = lo + 0.5 * (hi - lo);
        if mid <= lo || mid >= hi {
            break;
        }
        if xt(mid) < x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = if (xt(lo) - x).abs() <= (xt(hi) - x).abs() {
        lo
    } else {
        hi
    };
    seg.at(t).0[1]
}

/// Largest |y - y_ref| over the curve's domain, at random x, at the segment ends and at
/// points just beside them, in ulps of the problem: eps (max(1, |y|) + |dy/dx| max(1, |x|)),
/// the change in y from one rounding of y and of x. (Where the curve is steep the second
/// term rules: evaluating x(t) in f64 already leaves t, so y, that uncertain.)
fn worst_ulps(c: &CompositeCurve, rng: &mut impl Rng, n: usize) -> f64 {
    let (lo, hi) = c.domain();
    let mut xs: Vec<f64> = (0..n).map(|_| rng.random_range(lo..=hi)).collect();
    for b in c.breakpoints() {
        xs.extend([b, b * (1.0 - 1e-15), b * (1.0 + 1e-15), b + 1e-9, b - 1e-9]);
    }
    xs.retain(|x| (lo..=hi).contains(x));
    xs.iter()
        .map(|&x| {
            let ((y, slope), y_ref) = (c.eval(x), y_by_bisection(c, x));
            let ulp = f64::EPSILON * (y_ref.abs().max(1.0) + slope.abs() * x.abs().max(1.0));
            (y - y_ref).abs() / ulp
        })
        .fold(0.0, f64::max)
}

fn random_curves(rng: &mut impl Rng) -> [CompositeCurve; 3] {
    let fv = random_params::force_velocity(rng);
    let fa = random_params::active_force_length(rng);
    let fp = random_params::passive_force_length(rng);
    [
        build_curve(CurveKind::ForceVelocity, &fv.control_points().unwrap()).unwrap(),
        build_curve(CurveKind::ActiveForceLength, &fa.control_points().unwrap()).unwrap(),
        build_curve(CurveKind::PassiveForceLength, &fp.control_points().unwrap()).unwrap(),
    ]
}

#[test]
fn default_curves_are_exact_to_an_ulp() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for kind in [
        CurveKind::ForceVelocity,
        CurveKind::ActiveForceLength,
        CurveKind::PassiveForceLength,
    ] {
        let c = build_curve(kind, &kind.default_points()).unwrap();
        let w = worst_ulps(&c, &mut rng, 20_000);
        eprintln!("{}: worst {w:.2} ulp", kind.name());
        assert!(w <= 2.0, "{}: {w} ulp", kind.name());
    }
}

#[test]
fn random_physiological_curves_are_exact_to_an_ulp() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(8);
    let mut worst = [0.0_f64; 3];
    for _ in 0..300 {
        for (w, c) in worst.iter_mut().zip(random_curves(&mut rng)) {
            *w = w.max(worst_ulps(&c, &mut rng, 300));
        }
    }
    eprintln!("worst ulp (fv, fa, fp): {worst:?}");
    for w in worst {
        assert!(w <= 2.0, "{worst:?}");
    }
}
