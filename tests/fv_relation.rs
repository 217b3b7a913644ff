//! The force-velocity curve from published relations (issue 15, item 4): the relation points
//! shipped in `data/` are the formulas they name, recomputed here; the default curve is the
//! fit of those points (re-run here: the shipped parameters bit for bit, r^2 as the README
//! states); the hand-made curve (the default until 2026-12-20, `examples/hand-made-fv.toml`)
//! against the same relation, and both curves' P* on the example, as the README states them.

use workloop::config::LoadedConfig;
use workloop::fit::curve_fit::{fit_curve, r_squared, CurveParams};
use workloop::model::curves::{build_curve, CurveKind, DEFAULT_FORCE_VELOCITY};

/// The relation's points from the shipped file.
fn points() -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string("data/force_velocity_hill_katz_relation.csv").unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("vh"))
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            [x.parse().unwrap(), y.parse().unwrap()]
        })
        .collect()
}

/// Hill (1938) normalised with a/F0 = b/v_max = 0.25 for shortening; the eccentric hyperbola
/// to F_max = 1.5 leaving (0, 1) with the concentric slope 1 + 1/0.25 = 5.
fn relation(vh: f64) -> f64 {
    let k = 0.25;
    if vh <= 0.0 {
        // (F + a)(v + b) = (F0 + a) b with F0 = 1, v = -vh (shortening), b = k v_max = k.
        (1.0 + k) * k / (-vh + k) - k
    } else {
        let (f_max, k_e) = (1.5, 0.5 / 5.0);
        f_max - (f_max - 1.0) * k_e / (k_e + vh)
    }
}

fn curve_of(config: &str) -> workloop::model::bezier::CompositeCurve {
    let lc = LoadedConfig::from_file(std::path::Path::new(config), &[]).unwrap();
    let p = lc.config.curves.points(CurveKind::ForceVelocity).unwrap();
    build_curve(CurveKind::ForceVelocity, &p).unwrap()
}

#[test]
fn the_shipped_points_are_the_published_relations() {
    let pts = points();
    assert_eq!(pts.len(), 61);
    for [x, y] in &pts {
        assert!(
            (y - relation(*x)).abs() <= 1e-9,
            "vh {x}: {y} against {}",
            relation(*x)
        );
    }
    // Hill's hyperbola in this form passes through (-1, 0) and (0, 1).
    assert!(relation(-1.0).abs() < 1e-15 && (relation(0.0) - 1.0).abs() < 1e-15);
}

#[test]
fn the_default_curve_is_the_fit_of_the_relation() {
    let pts = points();
    let shipped = curve_of("examples/root.toml");
    let r2 = r_squared(&shipped, &pts);
    eprintln!("the default curve against the relation: r^2 = {r2:.7}");
    assert_eq!(format!("{r2:.6}"), "0.999993");
    // The fit itself, re-run (seed 1, as the README says): the shipped parameters, bit for bit.
    let fit = fit_curve(CurveKind::ForceVelocity, &pts, 1, 20_000).unwrap();
    assert_eq!(
        fit.params,
        CurveParams::ForceVelocity(DEFAULT_FORCE_VELOCITY)
    );
    assert_eq!(fit.r_squared.to_bits(), r2.to_bits());
    // Over the whole range, within 0.01 F0 of the relation (measured 0.0063).
    let worst = (0..=400)
        .map(|i| -1.0 + 2.0 * i as f64 / 400.0)
        .map(|x| (shipped.value(x) - relation(x)).abs())
        .fold(0.0, f64::max);
    eprintln!("largest deviation {worst:.4}");
    assert!(worst <= 0.01, "{worst}");
}

#[test]
fn the_hand_made_curve_against_the_relation() {
    let hand_made = curve_of("examples/hand-made-fv.toml");
    let r2 = r_squared(&hand_made, &points());
    eprintln!("the hand-made curve against the relation: r^2 = {r2:.4}");
    assert_eq!(format!("{r2:.4}"), "0.9966");
}

/// The README's first row of the curves' comparison: P* of the shipped example with each
/// curve (the hand-made one with the oscillator optimised for it), by a plain simulation;
/// and the hand-made curve with the default oscillator (the README's 8.6% drop).
#[test]
fn both_curves_give_the_readmes_p_star() {
    use workloop::model::oscillator::{C1, C2, C3, F_D};
    use workloop::sim::excitation::DUTY;
    let load = |config: &str| LoadedConfig::from_file(std::path::Path::new(config), &[]).unwrap();
    let p = |lc: &LoadedConfig| {
        let model = lc.build_model().unwrap();
        let r = workloop::sim::simulate(&*model, &lc.settings(&*model)).unwrap();
        assert!(r.steady);
        format!("{:.4}", r.p_star())
    };
    let (root, hand_made) = (
        load("examples/root.toml"),
        load("examples/hand-made-fv.toml"),
    );
    assert_eq!(p(&root), "63.0527");
    assert_eq!(p(&hand_made), "68.2815");
    // The default curve with the hand-made curve's oscillator and duty cycle.
    let its_oscillator: Vec<_> = [C1, C2, C3, F_D, DUTY]
        .into_iter()
        .map(|k| (k, hand_made.get(&k).unwrap()))
        .collect();
    assert_eq!(p(&root.with_values(&its_oscillator).unwrap()), "62.4364");
}
