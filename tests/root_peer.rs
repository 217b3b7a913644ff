//! The root model against an independent peer: `tests/peers/root.py`, written from the
//! README's "The model as solved" (not from the Rust code), with its own Bézier evaluation,
//! integrated by scipy's Radau at rtol 1e-11, the work as a state, phase by phase. Each case
//! is plain cycling from rest at rtol 1e-12, and the peer integrates as many cycles from the
//! same state: the last cycle's work must agree to the stated tolerance and the end state
//! to 1e-6 of each state's scale. Fails (does not skip) without /usr/bin/python3 and scipy
//! (scripts/install-deps installs python3-scipy).

mod common;

use workloop::config::LoadedConfig;
use workloop::sim::simulate;

/// Runs `config` (a file under the repository, or the built-in defaults for "") with `sets`
/// at rtol 1e-12 by plain cycling, and the peer on the same run.
fn agrees(config: &str, sets: &[&str], work_tol: f64) {
    let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    all.extend(
        [
            "solver.rtol=1e-12",
            "solver.atol=1e-12",
            "solver.steady_tol=1e-9",
            "solver.periodic=cycling",
        ]
        .map(String::from),
    );
    let lc = if config.is_empty() {
        LoadedConfig::from_text("", "defaults", &all).unwrap()
    } else {
        LoadedConfig::from_file(&common::repo(config), &all).unwrap()
    };
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let r = simulate(&*model, &settings).unwrap();
    assert!(r.steady, "{config} {sets:?}: not steady");
    let extra = serde_json::json!({ "l_tot": common::formulation::derived(&*model, "l_tot") });
    common::peer::check_run("root.py", &*model, &settings, &r, extra, work_tol);
}

/// The shipped example (gross work / |W| = 1.38). Measured: the sixth cycle's work agrees
/// to 1.2e-10 relative (P* 63.052699833 against the peer's 63.052699841 W/kg; the certified
/// value is 63.052699840550); the peer takes about 8 s.
#[test]
fn the_example_agrees_with_the_peer() {
    agrees("examples/root.toml", &[], 1e-9);
}

/// The stiff muscle (eps0 = 0.05, tau_act = 0.025), where P* is 0.08 W/kg out of a gross
/// work 25 times the net, so the net work carries 25 times the integrators' relative error.
/// Measured: 1.3e-11 relative over the twelfth cycle; the peer takes about 17 s.
#[test]
fn the_stiff_muscle_agrees_with_the_peer() {
    agrees(
        "examples/root.toml",
        &["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"],
        1e-9,
    );
}

/// Away from the example: a short duty at a higher frequency and a lower u_max, a
/// different oscillator, at lambda = 10, with the hand-made force-velocity curve (its own
/// control points and end rules). Measured: 2.2e-10 relative over the tenth cycle.
#[test]
fn another_regime_and_curve_agree_with_the_peer() {
    agrees(
        "examples/hand-made-fv.toml",
        &[
            "excitation.frequency=1.7",
            "excitation.duty=0.3",
            "excitation.u_max=0.7",
            "oscillator.c1=0.8",
            "oscillator.c3=0.6",
            "scaling.lambda=10",
        ],
        1e-9,
    );
}
