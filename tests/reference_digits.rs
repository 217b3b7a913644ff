//! The certificate of `workloop reference` against known answers, at every rung of the
//! Runge-Kutta ladders (each truncated ladder is a certificate of its own): the true error is
//! below the stated bound, and where it is above 1e-14 of the quantity's magnitude, the bound
//! is within 100x of it. Known answers: the activation's exact piecewise-exponential solution
//! (it does not depend on the mechanics, so it is exact on the shipped example itself), the
//! free oscillator's critically damped response, and lambda-invariance.

use workloop::config::LoadedConfig;
use workloop::model::system::MuscleOscillator;
use workloop::reference::ladder::{assemble, reference, Estimate, Reference, DEFAULT_RTOLS};
use workloop::sim::Settings;

fn load(sets: &[&str]) -> (MuscleOscillator, Settings) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
    let model = lc.build_root().unwrap();
    let settings = lc.settings(&model);
    (model, settings)
}

/// The CLI's default times: 200 per cycle over 3 cycles.
fn times(s: &Settings) -> Vec<f64> {
    (0..600u32)
        .map(|k| s.wave.time(k / 200, (k % 200) as f64 / 200.0))
        .collect()
}

/// The certificates of the ladders truncated after rung 3, 4, 5 and 6 (rtol 1e-12 to 1e-15),
/// with the tightest rung's series of each.
fn truncations(
    model: &MuscleOscillator,
    s: &Settings,
    times: &[f64],
) -> Vec<(Reference, Vec<Vec<f64>>)> {
    let r = reference(model, s, &DEFAULT_RTOLS, times).unwrap();
    assert!(r.converged, "{:?}", r.warnings);
    (3..=r.rk8_rungs.len())
        .map(|k| {
            let t = assemble(
                model,
                s,
                r.rungs.clone(),
                r.rk8_rungs[..k].to_vec(),
                r.rk6_rungs[..k].to_vec(),
                times,
            );
            let series = r.rk8_rungs[k - 1].series.clone();
            (t, series)
        })
        .collect()
}

/// Checks one bound against one true error; returns bound / true error where the true error
/// is above 1e-14 of the magnitude (else None). A number the truncated ladder does not
/// certify claims nothing (the ladders of 3 and 4 rungs, loosest 1e-10, often do not: the
/// order-8 method's error is irregular there); from 5 rungs (tightest 1e-14) on, every
/// number must be certified.
fn check(what: &str, e: &Estimate, true_err: f64, rtol: f64) -> Option<f64> {
    if !e.converged {
        assert!(rtol > 1e-14, "{what}: not certified");
        eprintln!("{what}: not certified (true error {true_err:.2e})");
        return None;
    }
    assert!(
        true_err <= e.error,
        "{what}: true error {true_err:e} above the bound {:e}",
        e.error
    );
    eprintln!(
        "{what}: bound {:.2e}, true error {true_err:.2e} ({} digits)",
        e.error, e.digits
    );
    (true_err > 1e-14 * e.magnitude).then(|| {
        let ratio = e.error / true_err;
        assert!(ratio <= 100.0, "{what}: bound {ratio:.0}x the true error");
        ratio
    })
}

/// The activation on `sets` against its exact solution: cycle start and time series, at every
/// truncation. Returns the worst bound / true error ratio seen (where one is required).
fn activation_exact(sets: &[&str]) -> f64 {
    let (model, s) = load(sets);
    let times = times(&s);
    let act = model.muscle.activation;
    let (u, d, period) = (s.wave.u_max, s.wave.duty, s.wave.period());
    let cycle = |a0: f64| act.exact(act.exact(a0, u, d * period), 0.0, (1.0 - d) * period);
    // The cycle map is affine in a0: its fixed point in closed form.
    let gamma = cycle(0.0);
    let alpha = cycle(1.0) - gamma;
    let a_periodic = gamma / (1.0 - alpha);
    let exact_at = |t: f64| {
        let mut a = 0.0;
        let n = (t / period).floor();
        for _ in 0..n as u32 {
            a = cycle(a);
        }
        let tc = t - n * period;
        if tc < d * period {
            act.exact(a, u, tc)
        } else {
            act.exact(act.exact(a, u, d * period), 0.0, tc - d * period)
        }
    };
    let mut worst: f64 = 0.0;
    for (r, series) in truncations(&model, &s, &times) {
        let rtol = r.rk8_rungs.last().unwrap().rtol;
        let e = &r.cycle_start[0];
        if let Some(q) = check(
            &format!("{sets:?} rtol {rtol:e}: start a"),
            e,
            (e.value - a_periodic).abs(),
            rtol,
        ) {
            worst = worst.max(q);
        }
        let true_err = times
            .iter()
            .zip(&series)
            .map(|(t, y)| (y[0] - exact_at(*t)).abs())
            .fold(0.0, f64::max);
        if let Some(q) = check(
            &format!("{sets:?} rtol {rtol:e}: series a"),
            &r.series_summary[0],
            true_err,
            rtol,
        ) {
            worst = worst.max(q);
        }
    }
    worst
}

#[test]
fn activation_certificate_is_honest_on_the_example() {
    // Measured: at rtol 1e-15, start a within 1.0e-14 (true error 2.0e-17), the series of a
    // within 1.0e-13, the rounding band (true error 1.8e-14); the worst bound / true error
    // ratio 9.3 (asserted <= 100 at every certified number, in `check`).
    let worst = activation_exact(&[]);
    eprintln!("example: worst bound / true error {worst:.1}");
    assert!(worst >= 1.0, "{worst}");
}

#[test]
fn activation_certificate_is_honest_on_the_stiff_muscle() {
    // Measured: the series of a within 1.0e-13 (true error 1.8e-14) at rtol 1e-15; the worst
    // bound / true error ratio 5.6.
    let worst = activation_exact(&["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"]);
    eprintln!("stiff: worst bound / true error {worst:.1}");
    assert!(worst >= 1.0, "{worst}");
}

#[test]
fn free_oscillator_certificate_is_honest() {
    let (model, s) = load(&[
        "excitation.u_max=0.0",
        "curves.passive_force_length.points=[[0.7, 0.0], [1.0, 0.0], [1.3, 0.0], [1.6, 0.0]]",
    ]);
    let times = times(&s);
    let osc = model.oscillator;
    let g = model.muscle.geometry;
    let x_init = g.l_tot - g.l0;
    for (r, series) in truncations(&model, &s, &times) {
        let rtol = r.rk8_rungs.last().unwrap().rtol;
        for (i, name) in [(1, "x"), (2, "xdot")] {
            let true_err = times
                .iter()
                .zip(&series)
                .map(|(t, y)| {
                    let (x, v) = osc.free_response(x_init, 0.0, *t);
                    (y[i] - if i == 1 { x } else { v }).abs()
                })
                .fold(0.0, f64::max);
            check(
                &format!("free oscillator rtol {rtol:e}: series {name}"),
                &r.series_summary[i],
                true_err,
                rtol,
            );
        }
        // No muscle force, no work: exactly.
        assert_eq!(r.p_star.value, 0.0);
    }
}

/// Lambda-invariance of the certified P* (issue 18, item 2): the Table 3 row whose simulate
/// runs at lambda 1 and 10 differ most (0.5 Hz, eps0 = 5, u_max = 0.1: 3.8e-12 at rtol 1e-10,
/// from CVODE's step grids) agrees to 1e-12 once certified, and within the two bounds.
///
/// Until 2026-12-20 (the hand-made force-velocity curve and its oscillator) that row was 2 Hz,
/// eps0 = 10, u_max = 0.1 (5.9e-11). With the fitted curve that row is refused at both
/// lambdas, P* itself certified (0.4028156209424945 +- 5.1e-14 at lambda 1) but not the
/// cycle-start xdot, where rk8 and CVODES differ by 1.1e-12 m/s against their estimates' sum
/// 8.8e-13 (1.1e-11 against 8.8e-12 at lambda 10, the same in units of l0 eps0). The fault
/// is the CVODES ladder's own estimate, not rk8's value (rk8 and rk6 agree to 6.8e-17 m/s):
/// against rk8, CVODES' xdot is off by 2.0e-11, 9.9e-12 and 5.5e-12 of l0 eps0 at rtol
/// 1e-10, 1e-11 and 1e-12, halving per rung instead of falling tenfold, so the last
/// difference (4.4e-12) is below the error it should bound. About 1.2e-12 of the 5.5e-12 is
/// Newton's stopping residual (tolerance 10 rtol; one more Newton step leaves 4.4e-12), the
/// rest CVODES' integration error.
#[test]
fn certified_p_star_is_lambda_invariant() {
    let row = [
        "excitation.frequency=0.5",
        "muscle.strain_rate_max=5",
        "excitation.u_max=0.1",
    ];
    let p = |lambda: &str| {
        let sets: Vec<&str> = row.iter().copied().chain([lambda]).collect();
        let (model, s) = load(&sets);
        let r = reference(&model, &s, &DEFAULT_RTOLS, &[]).unwrap();
        assert!(r.converged, "{lambda}: {:?}", r.warnings);
        r.p_star
    };
    let (p1, p10) = (p("scaling.lambda=1"), p("scaling.lambda=10"));
    let d = (p1.value - p10.value).abs();
    eprintln!(
        "lambda 1: P* {} +- {:.1e}; lambda 10: {} +- {:.1e}; relative difference {:.1e}",
        p1.value,
        p1.error,
        p10.value,
        p10.error,
        d / p1.value.abs()
    );
    assert!(d <= p1.error + p10.error, "{d:e}");
    // Measured 9.1e-14 relative (0.06505984269254031 +- 2.4e-14 and 0.06505984269254622
    // +- 3.2e-14) with DOP853 as the order-8 method; on the row before, 5.6e-14 (bounds
    // 5.1e-14 each; with Fehlberg's 7(8) 2.6e-15). The issue asks for 1e-12.
    assert!(d <= 1e-13 * p1.value.abs(), "{:e}", d / p1.value);
}

/// The tables copied from libsundials_arkode are the published explicit pairs: their orders
/// and stage counts, strictly lower-triangular A, the row-sum condition c_i = sum_j a_ij, and
/// weights summing to 1 (each to a few ulp).
#[test]
fn butcher_tables_are_the_published_ones() {
    use workloop::ffi::butcher::{load, ErkTable};
    for (which, q, p, stages) in [
        (ErkTable::Fehlberg78, 8, 7, 13),
        (ErkTable::Verner65, 6, 5, 8),
    ] {
        let t = load(which).unwrap();
        assert_eq!((t.q, t.p, t.b.len()), (q, p, stages), "{}", t.name);
        assert_eq!(t.c.len(), stages);
        for (i, row) in t.a.iter().enumerate() {
            assert_eq!(row.len(), i, "{}", t.name);
            let sum: f64 = row.iter().sum();
            assert!((sum - t.c[i]).abs() <= 1e-14, "{} row {i}", t.name);
        }
        for w in [&t.b, &t.d] {
            assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-14, "{}", t.name);
        }
        assert_ne!(t.b, t.d, "{}: an embedding", t.name);
    }
}

/// The order-8 ladder's table, DOP853 as copied from the published digits: A strictly lower
/// triangular with c_i = sum_j a_ij, and the quadrature order conditions sum b_i c_i^k =
/// 1/(k+1) to order 8, of the order-5 weights to order 5 and of the order-3 ones to order 3.
/// Then the method's order on a nonlinear problem with a known solution, the logistic curve
/// y' = y (1 - y): halving a fixed step divides the error by 2^8 (order within 15% of 8). Last, the reason it
/// replaced Fehlberg's 7(8): on a pure quadrature (stage derivatives g(t + c_i h)),
/// Fehlberg's error weights give exactly 0, DOP853's do not.
#[test]
fn dop853_is_an_order_8_method_whose_estimate_sees_quadratures() {
    use workloop::ffi::butcher::{load, ButcherTable, ErkTable, Estimator};
    use workloop::reference::dop853::dop853;
    let t = dop853();
    let s = t.b.len();
    assert_eq!((t.q, t.p, s, t.c.len()), (8, 7, 12, 12));
    let Estimator::Dop853 { e5, e3 } = &t.estimator else {
        panic!("DOP853's estimator")
    };
    for (i, row) in t.a.iter().enumerate() {
        assert_eq!(row.len(), i);
        assert!((row.iter().sum::<f64>() - t.c[i]).abs() <= 1e-14, "row {i}");
    }
    let moment =
        |w: &[f64], k: i32| -> f64 { w.iter().zip(&t.c).map(|(w, c)| w * c.powi(k)).sum() };
    let b5: Vec<f64> = t.b.iter().zip(e5).map(|(b, e)| b - e).collect();
    let b3: Vec<f64> = t.b.iter().zip(e3).map(|(b, e)| b - e).collect();
    for (w, order, what) in [(&t.b, 8, "b"), (&b5, 5, "order-5"), (&b3, 3, "order-3")] {
        for k in 0..order {
            let m = moment(w, k);
            assert!(
                (m - 1.0 / (k + 1) as f64).abs() <= 2e-14,
                "{what}: sum w c^{k} = {m}"
            );
        }
    }
    // The order-5 weights are not of order 6 (else the estimate would be of another order).
    assert!((moment(&b5, 5) - 1.0 / 6.0).abs() > 1e-6);
    // Fixed-step order on the logistic equation y' = y (1 - y), y(0) = 0.001, to t = 10
    // (from 16 and 32 steps: the errors are 4e-11 and 2e-13, clear of rounding).
    let exact = |tt: f64| 1.0 / (1.0 + 999.0 * (-tt).exp());
    let solve = |tab: &ButcherTable, steps: usize| {
        let h = 10.0 / steps as f64;
        let mut y = 0.001;
        for _ in 0..steps {
            let mut k = vec![0.0; tab.b.len()];
            for i in 0..k.len() {
                let yi = y + h * tab.a[i].iter().zip(&k).map(|(a, k)| a * k).sum::<f64>();
                k[i] = yi * (1.0 - yi);
            }
            y += h * tab.b.iter().zip(&k).map(|(b, k)| b * k).sum::<f64>();
        }
        (y - exact(10.0)).abs()
    };
    let (e1, e2) = (solve(&t, 16), solve(&t, 32));
    let order = (e1 / e2).log2();
    eprintln!("DOP853 on the logistic curve: errors {e1:.2e}, {e2:.2e}, observed order {order:.2}");
    assert!((order - 8.0).abs() < 0.15 * 8.0, "observed order {order}");
    // A quadrature: k_i = g(t0 + c_i h) for a smooth g.
    let g = |x: f64| (3.0 * x).sin() + x.powi(9);
    let fehlberg = load(ErkTable::Fehlberg78).unwrap();
    let estimate = |tab: &ButcherTable, e: &[f64]| -> f64 {
        tab.c.iter().zip(e).map(|(c, e)| e * g(0.3 + c)).sum()
    };
    let fe: Vec<f64> = fehlberg
        .b
        .iter()
        .zip(&fehlberg.d)
        .map(|(b, d)| b - d)
        .collect();
    let (blind, sees) = (estimate(&fehlberg, &fe), estimate(&t, e5));
    eprintln!("error weights on a quadrature: Fehlberg {blind:e}, DOP853 {sees:e}");
    assert!(blind.abs() < 1e-15, "Fehlberg: {blind:e}");
    assert!(sees.abs() > 1e-4, "DOP853: {sees:e}");
}

/// At least 12 certified digits of every number (issue 17), with the CLI's defaults: P* and W
/// relative to themselves, the cycle-start state relative to max(|value|, the state's scale),
/// the time series relative to the component's largest |value| over the 600 times.
/// Measured, as bound / magnitude, example then stiff muscle: P* 1.5e-14 and 2.5e-13 (the
/// stiff muscle's is the gross-work rounding floor), W the same, cycle start at most 1.0e-14
/// and 1.0e-13, series at most 1.0e-13 and 1.0e-13.
#[test]
fn twelve_certified_digits_on_the_example_and_the_stiff_muscle() {
    for sets in [
        &[][..],
        &["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"][..],
    ] {
        let (model, s) = load(sets);
        let r = reference(&model, &s, &DEFAULT_RTOLS, &times(&s)).unwrap();
        assert!(r.converged, "{sets:?}: {:?}", r.warnings);
        let all: Vec<(String, &Estimate)> =
            [("P*".to_string(), &r.p_star), ("work".into(), &r.work)]
                .into_iter()
                .chain(
                    r.cycle_start
                        .iter()
                        .enumerate()
                        .map(|(i, e)| (format!("start {i}"), e)),
                )
                .chain(
                    r.series_summary
                        .iter()
                        .enumerate()
                        .map(|(i, e)| (format!("series {i}"), e)),
                )
                .collect();
        for (name, e) in all {
            let rel = e.error / e.magnitude;
            eprintln!(
                "{sets:?} {name}: bound {:.1e} = {rel:.1e} of {:.3e}",
                e.error, e.magnitude
            );
            assert!(
                e.converged && rel <= 1e-12 && e.digits >= 12,
                "{sets:?} {name}: {e:?}"
            );
        }
    }
}

/// Methods that disagree certify nothing: the example's own rungs with every P* of the
/// order-6 ladder moved by 1e-10 relative (a bias its own differences cannot see; above both
/// Runge-Kutta estimates) and, separately, every P* of the CVODES ladder by 1e-6 relative
/// (above its estimate, 5.4e-10 relative).
#[test]
fn disagreeing_methods_certify_nothing() {
    let (model, s) = load(&[]);
    let r = reference(&model, &s, &DEFAULT_RTOLS, &[]).unwrap();
    assert!(r.converged, "{:?}", r.warnings);
    let p = r.p_star.value;
    let mut rk6 = r.rk6_rungs.clone();
    rk6.iter_mut().for_each(|g| g.p_star += 1e-10 * p);
    let bad = assemble(&model, &s, r.rungs.clone(), r.rk8_rungs.clone(), rk6, &[]);
    assert!(!bad.converged && !bad.p_star.converged);
    assert!(
        bad.warnings
            .iter()
            .any(|w| w.starts_with("P*: ") && w.contains("rk6") && w.contains("differ by")),
        "{:?}",
        bad.warnings
    );
    // Only P* was moved: the work and the state stay certified.
    assert!(bad.work.converged && bad.cycle_start.iter().all(|e| e.converged));
    let mut cv = r.rungs.clone();
    cv.iter_mut().for_each(|g| g.p_star += 1e-6 * p);
    let bad = assemble(
        &model,
        &s,
        cv,
        r.rk8_rungs.clone(),
        r.rk6_rungs.clone(),
        &[],
    );
    assert!(!bad.p_star.converged);
    let a = bad
        .agreement
        .iter()
        .find(|a| a.quantity == "P*" && a.other == "cvodes")
        .unwrap();
    assert!(!a.agrees && a.relative > 9e-7, "{a:?}");
}

/// The certified P* confirmed by an unrelated integrator at the 1e-12 level (issue 17, item 2):
/// CVODES Adams (variable order up to 12, a multistep code sharing only the right-hand side
/// with the Runge-Kutta stepper) on a ladder down to rtol 1e-14, the CLI's
/// `--set solver.method=adams --rtols 1e-8,...,1e-14`. Its tightest rung must agree with the
/// certified value within the two estimates (the certificate's rule) and to 1e-11 relative on
/// the example and 3e-11 on the stiff muscle. Measured: 1.5e-12 and 4.1e-12.
#[test]
fn cvodes_adams_confirms_the_certified_p_star_near_1e_12() {
    let rtols = [1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14];
    for (sets, allowed) in [
        (&["solver.method=adams"][..], 1e-11),
        (
            &[
                "solver.method=adams",
                "muscle.strain_rate_max=0.05",
                "muscle.tau_act=0.025",
            ][..],
            3e-11,
        ),
    ] {
        let (model, s) = load(sets);
        let r = reference(&model, &s, &rtols, &[]).unwrap();
        assert!(r.converged, "{sets:?}: {:?}", r.warnings);
        assert_eq!(r.cvode_method, "cvodes adams");
        let adams = r.rungs.last().unwrap().p_star;
        let d = (adams - r.p_star.value).abs() / r.p_star.value.abs();
        eprintln!(
            "{sets:?}: certified P* {} +- {:.1e}; CVODES Adams at rtol 1e-14 {adams}: {d:.1e} relative",
            r.p_star.value, r.p_star.error
        );
        assert!(d <= allowed, "{sets:?}: {d:e}");
    }
}

/// A prescribed drive's clock (c, s) against its exact solution (cos 2 pi q, sin 2 pi q),
/// q = f t + phi, at every truncation of the Runge-Kutta ladders: the run from t = 0 of the
/// pulse-train example (a sine drive). The clock is integrated to the rounding level at every
/// rung, so its ladder certifies by the rounding band (`ladder::ROUNDING_BAND`); the bound
/// must still cover the true error. Measured: the truncations at 3 and 4 rungs certify
/// nothing (the order-6 ladder's clock is still moving); at 5 rungs c and s are bounded by
/// 1.3e-12 and 1.0e-12 (true errors 7.3e-15 and 7.7e-15); at 6, by 1.1e-13 and 8.1e-14
/// (true errors 1.6e-14 and 1.5e-14).
#[test]
fn a_prescribed_drives_clock_certificate_is_honest() {
    let lc = LoadedConfig::from_file(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/formulations/prescribed_length-pulses.toml"
        )),
        &[],
    )
    .unwrap();
    let model = lc.build_model().unwrap();
    let s = lc.settings(&*model);
    let times = times(&s);
    let phi = 0.2; // the example's model.prescribed_length.phase
    let f = s.wave.frequency;
    let r = reference(&*model, &s, &DEFAULT_RTOLS, &times).unwrap();
    assert!(r.converged, "{:?}", r.warnings);
    for k in 3..=r.rk8_rungs.len() {
        let t = assemble(
            &*model,
            &s,
            r.rungs.clone(),
            r.rk8_rungs[..k].to_vec(),
            r.rk6_rungs[..k].to_vec(),
            &times,
        );
        let rtol = t.rk8_rungs.last().unwrap().rtol;
        let series = &r.rk8_rungs[k - 1].series;
        for (i, name, exact) in [
            (1, "c", f64::cos as fn(f64) -> f64),
            (2, "s", f64::sin as fn(f64) -> f64),
        ] {
            let true_err = times
                .iter()
                .zip(series)
                .map(|(tk, y)| (y[i] - exact(2.0 * std::f64::consts::PI * (f * tk + phi))).abs())
                .fold(0.0, f64::max);
            check(
                &format!("clock rtol {rtol:e}: series {name}"),
                &t.series_summary[i],
                true_err,
                rtol,
            );
        }
    }
}
