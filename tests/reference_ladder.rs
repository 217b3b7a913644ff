//! The CVODES ladder's error estimates are honest: against the certified reference (the
//! Runge-Kutta ladders, about 1e-14), the true error of every value of a loose CVODES ladder
//! is below its estimate.

use workloop::config::LoadedConfig;
use workloop::model::Model;
use workloop::reference::ladder::{
    estimate, estimates, reference, rung, rung_settings, DEFAULT_RTOLS,
};

/// Checks the estimate on `sets` and returns (P*, its error estimate, its true error, the
/// worst true / estimated error over the series).
fn honest(sets: &[&str]) -> (f64, f64, f64, f64) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let model = lc.build_root().unwrap();
    let base = lc.settings(&model);
    let times: Vec<f64> = (0..120)
        .map(|k| k as f64 * 0.0251)
        .chain([0.5, 1.0])
        .collect::<Vec<_>>();
    let mut times = times;
    times.sort_by(f64::total_cmp);
    let rungs: Vec<_> = [1e-6, 1e-7, 1e-8, 1e-9]
        .iter()
        .map(|&rt| rung(&model, &rung_settings(&model, &base, rt), &times).unwrap())
        .collect();
    let r = estimates(&model, &rungs, &times);
    let certified = reference(&model, &base, &DEFAULT_RTOLS, &times).unwrap();
    assert!(certified.converged, "{sets:?}: {:?}", certified.warnings);
    let truth = certified.rk8_rungs.last().unwrap();
    for e in [&r.p_star, &r.work]
        .into_iter()
        .chain(&r.cycle_start)
        .chain(&r.series_summary)
    {
        assert!(e.converged, "{sets:?}: {e:?}");
    }
    let ok = |what: &str, e: &workloop::reference::ladder::Estimate, t: f64| {
        let true_err = (e.value - t).abs();
        assert!(
            true_err <= e.error,
            "{sets:?}: {what}: true error {true_err:e} > estimate {:e}",
            e.error
        );
    };
    ok("P*", &r.p_star, truth.p_star);
    ok("work", &r.work, truth.work);
    eprintln!(
        "{sets:?}: P* = {} +- {:.1e} ({} digits; true error {:.1e})",
        r.p_star.value,
        r.p_star.error,
        r.p_star.digits,
        (r.p_star.value - truth.p_star).abs()
    );
    for g in &rungs {
        eprintln!(
            "{sets:?}: rtol {:e}: P* {} ({} by {} periods)",
            g.rtol, g.p_star, g.method, g.periods
        );
    }
    for (i, e) in r.cycle_start.iter().enumerate() {
        ok(&format!("cycle start {i}"), e, truth.cycle_start[i]);
    }
    let mut worst_ratio: f64 = 0.0;
    let tight = &rungs.last().unwrap().series;
    for (i, e) in r.series_summary.iter().enumerate() {
        for k in 0..times.len() {
            let true_err = (tight[k][i] - truth.series[k][i]).abs();
            assert!(
                true_err <= e.error,
                "{sets:?}: state {i} at t = {}: true error {true_err:e} > estimate {:e}",
                times[k],
                e.error
            );
            worst_ratio = worst_ratio.max(true_err / e.error);
        }
        eprintln!(
            "{sets:?}: series {}: error bound {:.1e} ({} digits)",
            model.states()[i].quantity.name,
            e.error,
            e.digits
        );
    }
    eprintln!("{sets:?}: worst true/estimated error ratio over the series {worst_ratio:.3}");
    (
        r.p_star.value,
        r.p_star.error,
        (r.p_star.value - truth.p_star).abs(),
        worst_ratio,
    )
}

#[test]
fn estimate_is_honest_default() {
    // The README's figures: an estimate of 2.7e-5 (asserted to its 2 digits), a true error of
    // 7.6e-6 against the certified reference, at most 0.1 of the bound over the series
    // (measured 0.062). With the hand-made force-velocity curve and its oscillator (the
    // defaults until 2026-12-20) they were 3.8e-5, 9.4e-6 and 0.093.
    let (_, estimate, true_error, ratio) = honest(&[]);
    assert_eq!(format!("{estimate:.1e}"), "2.7e-5");
    assert!(true_error <= 2.3e-5, "{true_error:e}");
    assert!(ratio <= 0.1, "{ratio}");
}

#[test]
fn estimate_is_honest_stiff() {
    // The README's figures: P* 0.080 W/kg, an estimate of 3.1e-8, a true error of 6.7e-9
    // against the certified reference, at most 0.1 of the bound over the series (measured
    // 0.087). With the hand-made force-velocity curve and its oscillator (the defaults until
    // 2026-12-20) they were 0.087 W/kg, 3.4e-8, 7.2e-11 and 0.057: the true error of this
    // rung is now 90 times larger, still 4.6 times below the estimate, which is what the test
    // is for; the held bound on it is 3x the new measurement.
    let (p, estimate, true_error, ratio) =
        honest(&["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"]);
    assert_eq!(format!("{p:.3}"), "0.080");
    assert_eq!(format!("{estimate:.1e}"), "3.1e-8");
    assert!(true_error <= 2e-8, "{true_error:e}");
    assert!(ratio <= 0.1, "{ratio}");
}

#[test]
fn non_converging_ladder_is_flagged() {
    let e = estimate(&[1.0, 1.001, 0.999, 1.002, 0.998], 1.0);
    assert!(!e.converged);
    let e = estimate(&[1.0, 1.0 + 1e-4, 1.0 + 1.1e-4, 1.0 + 1.11e-4], 1.0);
    assert!(e.converged);
    assert!(e.error >= 1e-6 && e.digits == 5, "{e:?}");
    // Two rungs cannot back anything.
    assert!(!estimate(&[1.0, 1.0], 1.0).converged);
}
