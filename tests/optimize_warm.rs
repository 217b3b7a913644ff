//! `optimize`'s warm starts: an evaluation started from a nearby steady cycle reaches the
//! steady cycle that the run from rest reaches (its P* the same to well inside the steady
//! tolerance), a warm run that fails is repeated from rest and gives the run from rest's value
//! to the bit, and the search does not depend on the order in which its threads finish.

use workloop::config::LoadedConfig;
use workloop::fit::oscillator::{self, Start, FIXED};

mod common;
use common::{repo, run, text};

/// The search's config (the defaults with its fixed settings).
fn search() -> LoadedConfig {
    let fixed: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    oscillator::with_fixed(&LoadedConfig::defaults(), &fixed).unwrap()
}

/// The shipped optimum's values, in the order of `oscillator::bounds()`.
fn shipped(lc: &LoadedConfig) -> Vec<f64> {
    oscillator::bounds()
        .iter()
        .map(|b| lc.get(&b.param).unwrap())
        .collect()
}

/// From the steady cycle of a neighbour (each parameter 2% away, D 0.02), at the optimum and
/// away from it: the same steady cycle as from rest. The steady test stops each run once P*
/// changes by less than steady_tol = 1e-6 (relative) in a cycle, so the two paths' P* may
/// differ by about that times the cycle map's contraction, and at most by about steady_tol.
/// Measured: 3.2e-9 relative at the shipped optimum, 2.3e-9 to 1.6e-7 at the other points (the
/// largest at the search's start, where the cycle contracts most slowly). With the hand-made
/// force-velocity curve (the default until 2026-12-20): 1.8e-10 and 1.7e-14 to 7.0e-8.
#[test]
fn a_warm_start_reaches_the_orbit_the_run_from_rest_reaches() {
    let lc = search();
    let opt = shipped(&lc);
    let points: [Vec<f64>; 4] = [
        opt.clone(),
        vec![1.0, 1.0, 0.5, 1.0, 0.5],
        vec![0.8, 0.4, 0.2, 1.6, 0.6],
        vec![1.5, 0.2, 0.0, 0.9, 0.75],
    ];
    let mut worst = 0.0f64;
    for (k, v) in points.iter().enumerate() {
        let near: Vec<f64> = v
            .iter()
            .enumerate()
            .map(|(i, x)| if i == 4 { x - 0.02 } else { x * 1.02 })
            .collect();
        let from = oscillator::evaluate_from(&lc, &near, None).unwrap();
        assert_eq!(from.start, Start::Rest);
        let state = from.state.as_deref().unwrap();
        let warm = oscillator::evaluate_from(&lc, v, Some((state, None))).unwrap();
        let cold = oscillator::evaluate_from(&lc, v, None).unwrap();
        // With a predicted P* (the default; not with `--no-predict-p-star`), the neighbour's or the exact one: from a
        // state this far the first cycle is not steady, and the run cycles on to the same
        // orbit (measured: the same P* as without, to the bit).
        for p in [from.p_star, cold.p_star] {
            let w = oscillator::evaluate_from(&lc, v, Some((state, Some(p)))).unwrap();
            assert_eq!(w.start, Start::Warm, "{v:?}");
            let rel = (w.p_star / cold.p_star - 1.0).abs();
            eprintln!("{v:?}: predicted P* {p}: warm {} rel {rel:.2e}", w.p_star);
            assert!(rel <= 1e-6, "{v:?}: {rel:e}");
        }
        assert_eq!(warm.start, Start::Warm, "{v:?}");
        assert!(cold.p_star.is_finite(), "{v:?}");
        let rel = (warm.p_star / cold.p_star - 1.0).abs();
        eprintln!(
            "{v:?}: warm {} cold {} rel {rel:.2e}",
            warm.p_star, cold.p_star
        );
        if k == 0 {
            // 1e-9 with the hand-made force-velocity curve (measured 1.8e-10 there); the
            // fitted default contracts more slowly at its optimum (measured 3.2e-9).
            assert!(rel <= 1e-8, "at the optimum: {rel:e}");
        }
        worst = worst.max(rel);
    }
    assert!(worst <= 1e-6, "worst {worst:e}");
}

/// A warm start from a state where the run fails (the load pulls the muscle through zero
/// length at once) is repeated from rest, and the value is the run from rest's, to the bit.
#[test]
fn a_failed_warm_start_gives_the_value_from_rest() {
    let lc = search();
    let v = shipped(&lc);
    let cold = oscillator::evaluate_from(&lc, &v, None).unwrap();
    let l0 = lc.config.muscle.l0;
    // a = 1, x = 3 l0: l_m = l_tot - x = -l0 (l_tot = 2 l0), at rest.
    let bad = [1.0, 3.0 * l0, 0.0];
    let fell = oscillator::evaluate_from(&lc, &v, Some((&bad, None))).unwrap();
    assert_eq!(fell.start, Start::WarmFellBack);
    assert_eq!(fell.p_star.to_bits(), cold.p_star.to_bits());
    assert_eq!(fell.state, cold.state);
}

/// Two short searches give the same evaluations to the bit, whatever the threads did: each
/// generation starts from the steady cycles of the earlier ones only, which are all finished.
/// From the second generation on every simulation starts warm. Both with the predicted P* (the
/// default) and without (`--no-predict-p-star`).
#[test]
fn the_search_does_not_depend_on_the_order_runs_finish() {
    let start = LoadedConfig::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/optimize-start.toml"),
        &[],
    )
    .unwrap();
    let fixed: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    let base = oscillator::with_fixed(&start, &fixed).unwrap();
    for warm in [
        oscillator::WarmStarts::State,
        oscillator::WarmStarts::WithPStar,
    ] {
        let go = || oscillator::optimize(&base, &oscillator::bounds(), 1, 40, warm, &|_, _| {});
        let (a, b) = (go(), go());
        assert_eq!(a.evaluations.len(), b.evaluations.len());
        for (x, y) in a.evaluations.iter().zip(&b.evaluations) {
            assert_eq!(x.values, y.values);
            assert_eq!(x.p_star.to_bits(), y.p_star.to_bits());
            assert_eq!(x.start, y.start);
        }
        assert_eq!(a.values, b.values);
        assert_eq!(a.p_star.to_bits(), b.p_star.to_bits());
        let rest = a.evaluations.iter().filter(|e| e.start == Start::Rest);
        assert!(rest.clone().all(|e| e.generation == 0));
        assert_eq!(rest.count(), 8);
    }
}

/// The command: optimize.h5's `/evaluations/start` (CF flags) says where each simulation
/// started, the summary counts them, and `--from-rest` starts all from rest and is named in
/// optimized.toml's first line, which repeats the command, as `--no-predict-p-star` is.
#[test]
fn the_files_say_where_each_simulation_started() {
    let d = tempfile::tempdir().unwrap();
    let start = repo("examples/optimize-start.toml");
    for (rest, state_only) in [(false, false), (true, false), (false, true)] {
        let mut args = vec![
            "optimize",
            start.to_str().unwrap(),
            "--max-evals",
            "24",
            "-o",
            "opt",
            "--force",
            "--quiet",
        ];
        if rest {
            args.push("--from-rest");
        }
        if state_only {
            args.push("--no-predict-p-star");
        }
        let o = run(d.path(), &args);
        let stdout = text(&o.stdout);
        assert!(
            matches!(o.status.code(), Some(0 | 5)),
            "{}",
            text(&o.stderr)
        );
        let f = hdf5::File::open(d.path().join("opt/optimize.h5")).unwrap();
        let ds = f.dataset("evaluations/start").unwrap();
        let starts: Vec<i8> = ds.read_raw().unwrap();
        let flags: Vec<i8> = ds.attr("flag_values").unwrap().read_raw().unwrap();
        assert_eq!(flags, [0, 1, 2]);
        let meanings: hdf5::types::VarLenUnicode =
            ds.attr("flag_meanings").unwrap().read_scalar().unwrap();
        assert_eq!(meanings.as_str(), "rest warm warm_repeated_from_rest");
        let toml = std::fs::read_to_string(d.path().join("opt/optimized.toml")).unwrap();
        let first = toml.lines().next().unwrap();
        assert_eq!(starts.len(), 24);
        if rest {
            assert!(starts.iter().all(|&s| s == 0), "{starts:?}");
            assert!(
                stdout.contains("starts: every simulation from rest"),
                "{stdout}"
            );
            assert!(first.contains(" --from-rest: P* = "), "{first}");
        } else {
            assert!(starts[..8].iter().all(|&s| s == 0), "{starts:?}");
            assert!(starts[8..].iter().all(|&s| s == 1 || s == 2), "{starts:?}");
            let fell = starts.iter().filter(|&&s| s == 2).count();
            let line = format!("warm starts: 16 of 24 simulations started from the state predicted from earlier generations' steady cycles ({fell} of them repeated from rest)");
            assert!(stdout.contains(&line), "{stdout}");
            assert!(!first.contains("--from-rest"), "{first}");
            assert_eq!(
                first.contains(" --no-predict-p-star: P* = "),
                state_only,
                "{first}"
            );
        }
    }
}
