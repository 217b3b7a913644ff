//! The model's formulas against hand arithmetic: the derived quantities the program writes to
//! `/parameters`, the right-hand side at fixed states, the power and P* = f W / m_m, each
//! computed here from the numbers of `examples/root.toml` (read as plain TOML, not through
//! the config code) and the README's equations, at lambda = 1 and lambda = 10.
//!
//!     A = pi/4 (l0/R)^2,  F0 = sigma0 A,  m_m = rho l0 A              (at the scaled size)
//!     m = lambda c2 F0_root,  k = m (2 pi c1 f_d)^2,  b = 4 pi m c1 f_d,  x0 = c3 (l_tot - l0)
//!     da/dt = (u - a (beta + u (1 - beta))) / tau_act
//!     m xddot = F0 (a FA(lh) FV(vh) + FP(lh)) - k (x - x0) - b xdot
//!
//! Only FA, FV and FP come from the program (the curves' own `eval`); the curves are checked
//! on their own in tests/curve_inversion.rs and tests/physio_curves.rs.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use workloop::config::LoadedConfig;
use workloop::model::oscillator::{C1, F_D};
use workloop::model::Model;

mod common;
use common::{example, run, text};

/// The example's numbers, read from its TOML by hand. c3 is given (the example's is 0, which
/// would leave x0 untested).
struct Numbers {
    l0_root: f64,
    sigma0: f64,
    rho: f64,
    aspect_ratio: f64,
    eps0: f64,
    beta: f64,
    tau_act: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    f_d: f64,
    frequency: f64,
}

fn numbers(c3: f64) -> Numbers {
    let t: toml::Table = toml::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    let get = |section: &str, key: &str| {
        t[section][key]
            .as_float()
            .unwrap_or_else(|| panic!("{section}.{key} in examples/root.toml"))
    };
    let eps0 = get("muscle", "strain_rate_max");
    assert_eq!(
        eps0, 10.0,
        "the README's Table 1 tau_act below is for eps0 = 10"
    );
    Numbers {
        l0_root: get("muscle", "l0"),
        sigma0: get("muscle", "sigma0"),
        rho: get("muscle", "rho"),
        aspect_ratio: get("muscle", "aspect_ratio"),
        eps0,
        beta: get("muscle", "beta"),
        tau_act: 0.025, // Table 1 (and the README) for eps0 = 10 1/s
        c1: get("oscillator", "c1"),
        c2: get("oscillator", "c2"),
        c3,
        f_d: get("oscillator", "f_d"),
        frequency: get("excitation", "frequency"),
    }
}

/// The derived quantities by hand, at scale `lambda` (Table 2).
fn derived(n: &Numbers, lambda: f64) -> BTreeMap<&'static str, f64> {
    let area = |l0: f64| PI / 4.0 * (l0 / n.aspect_ratio) * (l0 / n.aspect_ratio);
    let l0 = lambda * n.l0_root;
    let l_tot = 2.0 * l0;
    let a = area(l0);
    let f0 = n.sigma0 * a;
    let f0_root = n.sigma0 * area(n.l0_root);
    let m = lambda * n.c2 * f0_root;
    let omega = 2.0 * PI * n.c1 * n.f_d;
    BTreeMap::from([
        ("l0", l0),
        ("l_tot", l_tot),
        ("area", a),
        ("f0", f0),
        ("muscle_mass", n.rho * l0 * a),
        ("v_scale", l0 * n.eps0),
        ("m", m),
        ("k", m * omega * omega),
        ("b", 4.0 * PI * m * n.c1 * n.f_d),
        ("x0", n.c3 * (l_tot - l0)),
    ])
}

/// |got - want| within `ulps` units of |want|.
fn close(what: &str, got: f64, want: f64, ulps: f64) {
    assert!(
        (got - want).abs() <= ulps * f64::EPSILON * want.abs(),
        "{what}: {got:e} vs {want:e} by hand ({:.1} ulp)",
        (got - want).abs() / (f64::EPSILON * want.abs())
    );
}

fn read_parameters(path: &std::path::Path) -> (BTreeMap<String, f64>, f64, f64) {
    let f = hdf5::File::open(path).unwrap();
    let g = f.group("parameters").unwrap();
    let values = g
        .member_names()
        .unwrap()
        .into_iter()
        .map(|name| {
            let v = g.dataset(&name).unwrap().read_scalar::<f64>().unwrap();
            (name, v)
        })
        .collect();
    let attr = |name: &str| f.attr(name).unwrap().read_scalar::<f64>().unwrap();
    (values, attr("p_star"), attr("work"))
}

/// `workloop simulate -o` writes the hand-computed quantities to /parameters, at both sizes,
/// and its P* is f W / m_m with the hand-computed muscle mass.
#[test]
fn parameters_written_are_the_hand_computed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let n = numbers(0.5);
    for lambda in [1.0, 10.0] {
        let name = format!("lambda{lambda}.h5");
        let lam = format!("scaling.lambda={lambda}");
        let o = run(
            dir.path(),
            &[
                "simulate",
                ex.to_str().unwrap(),
                "--set",
                "oscillator.c3=0.5",
                "--set",
                &lam,
                "-o",
                &name,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let (written, p_star, work) = read_parameters(&dir.path().join(&name));
        for (key, want) in derived(&n, lambda) {
            let got = *written
                .get(key)
                .unwrap_or_else(|| panic!("/parameters/{key} missing: {written:?}"));
            eprintln!("lambda {lambda}: {key} = {got:e} (by hand {want:e})");
            close(&format!("lambda {lambda}: {key}"), got, want, 4.0);
        }
        // Critical damping, b^2 = 4 m k.
        let (m, k, b) = (written["m"], written["k"], written["b"]);
        close("b^2 = 4 m k", b * b, 4.0 * m * k, 8.0);
        // The declared parameters are the config's numbers, named by their config keys.
        for (key, want) in [
            ("muscle.l0", n.l0_root),
            ("muscle.sigma0", n.sigma0),
            ("muscle.rho", n.rho),
            ("muscle.aspect_ratio", n.aspect_ratio),
            ("muscle.strain_rate_max", n.eps0),
            ("muscle.tau_act", n.tau_act),
            ("muscle.beta", n.beta),
            ("scaling.lambda", lambda),
            ("oscillator.c1", n.c1),
            ("oscillator.c2", n.c2),
            ("oscillator.c3", n.c3),
            ("oscillator.f_d", n.f_d),
            ("excitation.frequency", n.frequency),
        ] {
            assert_eq!(written[key], want, "/parameters/{key}");
        }
        // P* = f W / m_m (W/kg).
        let m_m = derived(&n, lambda)["muscle_mass"];
        close("P* = f W / m_m", p_star, n.frequency * work / m_m, 4.0);
    }
}

/// The right-hand side, the power and the root functions at fixed states against the
/// equations evaluated here with the hand-computed quantities.
#[test]
fn right_hand_side_at_fixed_states_is_the_equations() {
    let n = numbers(0.5);
    for lambda in [1.0, 10.0] {
        let lc = LoadedConfig::from_file(
            &example(),
            &[
                "oscillator.c3=0.5".into(),
                format!("scaling.lambda={lambda}"),
            ],
        )
        .unwrap();
        let model = lc.build_root().unwrap();
        let d = derived(&n, lambda);
        let (l0, l_tot, f0, m, k, b, x0) = (
            d["l0"], d["l_tot"], d["f0"], d["m"], d["k"], d["b"], d["x0"],
        );
        let curves = &model.muscle.curves;
        let mut worst: f64 = 0.0;
        // (a, lh, vh, u): on both limbs, shortening and lengthening, beyond the FV ends, with
        // the excitation off, on and in between.
        for &(a, lh, vh, u) in &[
            (0.0, 1.0, 0.0, 1.0),
            (0.3, 0.7, -0.4, 1.0),
            (0.9, 1.3, 0.2, 0.0),
            (0.55, 1.52, -0.05, 0.35),
            (1.0, 0.62, 0.8, 1.0),
            (0.2, 1.6, -1.2, 0.0),
            (0.7, 1.1, 1.4, 0.6),
        ] {
            let y = [a, l_tot - lh * l0, -vh * l0 * n.eps0];
            // The equations, with lh and vh recomputed from the state.
            let (lh_h, vh_h) = ((l_tot - y[1]) / l0, -y[2] / (l0 * n.eps0));
            let fa = curves.active_force_length().eval(lh_h).0;
            let fv = curves.force_velocity().eval(vh_h).0;
            let fp = curves.passive_force_length().eval(lh_h).0;
            let f_m = f0 * (a * fa * fv + fp);
            let want = [
                (u - a * (n.beta + u * (1.0 - n.beta))) / n.tau_act,
                y[2],
                (f_m - k * (y[1] - x0) - b * y[2]) / m,
            ];
            // The scale of each component's terms, for a relative comparison.
            let scale = [
                (u.abs() + a * (n.beta + u)) / n.tau_act,
                y[2].abs(),
                (f_m.abs() + (k * (y[1] - x0)).abs() + (b * y[2]).abs()) / m,
            ];
            let mut got = [0.0; 3];
            model.rhs(&y, u, &mut got);
            for i in 0..3 {
                let e = (got[i] - want[i]).abs() / scale[i].max(f64::MIN_POSITIVE);
                worst = worst.max(e);
                assert!(
                    e <= 1e-14,
                    "lambda {lambda}, (a, lh, vh, u) = {:?}: ydot[{i}] {} vs {} by hand",
                    (a, lh, vh, u),
                    got[i],
                    want[i]
                );
            }
            // The power, the work's integrand: F_m xdot.
            close("power", model.power(&y, u), f_m * y[2], 4.0);
        }
        eprintln!(
            "lambda {lambda}: right-hand side against the equations, worst {worst:e} of the terms"
        );
    }
}

/// k and b depend on c1 and f_d only through their product: moving c1 by a factor 2 and f_d
/// by 1/2 (exact in binary) leaves P* the same to the bit (the README's ridge c1 f_d =
/// 1.2456 Hz).
#[test]
fn only_the_product_c1_f_d_matters() {
    let lc = LoadedConfig::from_file(&example(), &[]).unwrap();
    let p = |lc: &LoadedConfig| {
        let model = lc.build_root().unwrap();
        workloop::sim::simulate(&model, &lc.settings(&model))
            .unwrap()
            .p_star()
    };
    let (c1, f_d) = (lc.get(&C1).unwrap(), lc.get(&F_D).unwrap());
    assert_eq!(format!("{:.4}", c1 * f_d), "1.3109");
    let moved = lc.with_values(&[(C1, 2.0 * c1), (F_D, 0.5 * f_d)]).unwrap();
    assert_eq!(p(&moved).to_bits(), p(&lc).to_bits());
}
