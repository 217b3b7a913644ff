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

mod common;

/// `workloop fit` on a shipped data file: (r^2, the printed parameter table, evaluations).
fn fit_shipped(curve: &str, file: &str) -> (f64, toml::Table, usize) {
    let dir = tempfile::tempdir().unwrap();
    let data = common::repo(&format!("data/{file}"));
    let out = common::run(
        dir.path(),
        &["fit", "--curve", curve, data.to_str().unwrap(), "-o", "fit"],
    );
    let stdout = common::text(&out.stdout);
    assert!(out.status.success(), "{}", common::text(&out.stderr));
    let r2: f64 = stdout
        .split("r^2 = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no r^2 in {stdout}"));
    let evaluations: usize = stdout
        .split(" evaluations")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no evaluation count in {stdout}"));
    let table: toml::Table = toml::from_str(&stdout).expect("the fit prints TOML");
    let section = curve.replace('-', "_");
    let params = table["curves"][section.as_str()]
        .as_table()
        .unwrap()
        .clone();
    (r2, params, evaluations)
}

/// A shipped data file's (x, y) points, read here (comments, then a header).
fn data(file: &str) -> Vec<[f64; 2]> {
    std::fs::read_to_string(common::repo(&format!("data/{file}")))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            [x.trim().parse().unwrap(), y.trim().parse().unwrap()]
        })
        .collect()
}

/// r^2 of a default curve on a data file, computed here: 1 - SS_res / SS_tot.
fn r2_by_hand(kind: CurveKind, points: &[[f64; 2]]) -> f64 {
    let curve = build_curve(kind, &kind.default_points()).unwrap();
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let ss_tot: f64 = points.iter().map(|p| (p[1] - mean) * (p[1] - mean)).sum();
    let ss_res: f64 = points
        .iter()
        .map(|p| (p[1] - curve.eval(p[0]).0) * (p[1] - curve.eval(p[0]).0))
        .sum();
    1.0 - ss_res / ss_tot
}

/// The x range of a data file, to 2 decimals.
fn range(points: &[[f64; 2]]) -> (String, String) {
    let lo = points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p[0]).fold(0.0, f64::max);
    (format!("{lo:.2}"), format!("{hi:.2}"))
}

fn num(t: &toml::Table, key: &str) -> f64 {
    t[key].as_float().unwrap()
}

fn pair(t: &toml::Table, key: &str) -> [f64; 2] {
    let a = t[key].as_array().unwrap();
    [a[0].as_float().unwrap(), a[1].as_float().unwrap()]
}

/// The default force-length curves are exactly what `workloop fit` makes of the shipped data,
/// and they fit it with r^2 above the paper's 0.87.
#[test]
fn default_force_length_curves_are_the_fits_of_the_shipped_data() {
    use workloop::model::curves::{DEFAULT_ACTIVE_FORCE_LENGTH, DEFAULT_PASSIVE_FORCE_LENGTH};
    let file = "active_force_length_tomalka_2017.csv";
    let (r2, t, evaluations) = fit_shipped("active-force-length", file);
    let points = data(file);
    let hand = r2_by_hand(CurveKind::ActiveForceLength, &points);
    eprintln!("active: r^2 = {r2} (by hand {hand}), {evaluations} evaluations");
    // The README's table: r^2 0.9829 on 24 points covering lh 0.56 to 1.31, well inside the
    // 20,000 evaluations.
    assert!((r2 - hand).abs() <= 5e-7, "printed {r2}, by hand {hand}");
    assert_eq!(format!("{hand:.4}"), "0.9829");
    assert_eq!(points.len(), 24);
    assert_eq!(range(&points), ("0.56".into(), "1.31".into()));
    assert!(evaluations < 5_000, "{evaluations}");
    let fitted = ActiveForceLengthParams {
        l_min: num(&t, "l_min"),
        l_max: num(&t, "l_max"),
        ascending_shape: pair(&t, "ascending_shape"),
        descending_shape: pair(&t, "descending_shape"),
    };
    assert_eq!(fitted, DEFAULT_ACTIVE_FORCE_LENGTH);

    let file = "passive_force_length_stephenson_williams_1982.csv";
    let (r2, t, evaluations) = fit_shipped("passive-force-length", file);
    let points = data(file);
    let hand = r2_by_hand(CurveKind::PassiveForceLength, &points);
    eprintln!("passive: r^2 = {r2} (by hand {hand}), {evaluations} evaluations");
    assert!((r2 - hand).abs() <= 5e-7, "printed {r2}, by hand {hand}");
    assert_eq!(format!("{hand:.4}"), "0.9784"); // the README's table, 27 points
    assert_eq!(points.len(), 27);
    assert!(evaluations < 5_000, "{evaluations}");
    let fitted = PassiveForceLengthParams {
        l_start: num(&t, "l_start"),
        l_end: num(&t, "l_end"),
        f_end: num(&t, "f_end"),
        stiffness: num(&t, "stiffness"),
        shape: pair(&t, "shape"),
    };
    assert_eq!(fitted, DEFAULT_PASSIVE_FORCE_LENGTH);
    // "Two fitted fractions sit on their lower bound 0.01 (the first ascending-limb control
    // point, and the length of the passive curve's last leg)"; none of the others does.
    let a = DEFAULT_ACTIVE_FORCE_LENGTH;
    let p = DEFAULT_PASSIVE_FORCE_LENGTH;
    let fractions = [
        a.ascending_shape[0],
        a.ascending_shape[1],
        a.descending_shape[0],
        a.descending_shape[1],
        p.shape[0],
        p.shape[1],
    ];
    let on_bound: Vec<usize> = (0..6).filter(|&i| fractions[i] == 0.01).collect();
    assert_eq!(on_bound, [0, 5], "{fractions:?}");
    // The end of the descending limb, l_max = 1.745, is beyond the data (an extrapolation).
    assert_eq!(format!("{:.3}", a.l_max), "1.745");
}

/// Stephenson & Williams's active data: lh 0.82 to 1.80, fitted with r^2 0.954 (the README).
#[test]
fn stephenson_williams_active_data_fit() {
    let file = "active_force_length_stephenson_williams_1982.csv";
    let (r2, _, _) = fit_shipped("active-force-length", file);
    eprintln!("Stephenson & Williams active: r^2 = {r2}");
    assert_eq!(format!("{r2:.3}"), "0.954");
    assert_eq!(range(&data(file)), ("0.82".into(), "1.80".into()));
}
