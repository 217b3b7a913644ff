//! The SUNDIALS layer through its public API only.

use std::f64::consts::FRAC_PI_2;

use workloop::ffi::cvode::*;
use workloop::ffi::error::CvodeError;
use workloop::solver::*;

/// y' = -k y, q' = y. Optional panics to exercise the trampolines.
#[derive(Clone, Default)]
struct Decay {
    k: f64,
    panic_rhs_after: Option<f64>,
    panic_jac: bool,
    panic_quad: bool,
}

impl Decay {
    fn new(k: f64) -> Self {
        Decay {
            k,
            ..Default::default()
        }
    }
    fn y(&self, t: f64) -> f64 {
        (-self.k * t).exp()
    }
    fn q(&self, t: f64) -> f64 {
        -(-self.k * t).exp_m1() / self.k
    }
}

impl OdeSystem for Decay {
    fn n_states(&self) -> usize {
        1
    }
    fn n_quadratures(&self) -> usize {
        1
    }
    fn n_roots(&self) -> usize {
        0
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) {
        if let Some(t_bad) = self.panic_rhs_after {
            if t > t_bad {
                panic!("rhs exploded at t = {t}");
            }
        }
        ydot[0] = -self.k * y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut nalgebra::DMatrixViewMut<'_, f64>) {
        if self.panic_jac {
            panic!("jacobian refused");
        }
        jac[(0, 0)] = -self.k;
    }
    fn quadrature_rhs(&mut self, _t: f64, y: &[f64], qdot: &mut [f64]) {
        if self.panic_quad {
            panic!("quadrature refused");
        }
        qdot[0] = y[0];
    }
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
}

/// y0'' = -y0 as (y0, y1); root g = y0.
struct Oscillator {
    panic_roots: bool,
}

impl OdeSystem for Oscillator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_quadratures(&self) -> usize {
        0
    }
    fn n_roots(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        ydot[0] = y[1];
        ydot[1] = -y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut nalgebra::DMatrixViewMut<'_, f64>) {
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -1.0;
    }
    fn quadrature_rhs(&mut self, _t: f64, _y: &[f64], _qdot: &mut [f64]) {}
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        if self.panic_roots {
            panic!("roots refused");
        }
        g[0] = y[0];
    }
}

fn opts(n: usize, nq: usize, method: Method, nonlinear: Nonlinear) -> SolverOptions {
    let mut o = SolverOptions::new(n, nq, 1e-11, 1e-14);
    o.method = method;
    o.nonlinear = nonlinear;
    o.quad_err_con = true;
    o
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Steps until the stop time is returned.
fn run_to_stop<S: OdeSystem>(cv: &mut Cvode<S>, tstop: f64) -> Result<(), CvodeError> {
    cv.set_stop_time(tstop)?;
    loop {
        let out = cv.step(tstop + 10.0)?;
        if out.kind == StepKind::StopTime {
            assert_eq!(out.t.to_bits(), tstop.to_bits());
            return Ok(());
        }
        assert!(out.t < tstop);
    }
}

const ALL: [(Method, Nonlinear); 4] = [
    (Method::Bdf, Nonlinear::Newton),
    (Method::Adams, Nonlinear::Newton),
    (Method::Adams, Nonlinear::FixedPoint),
    (Method::Bdf, Nonlinear::FixedPoint),
];

#[test]
fn decay_and_quadrature_match_analytic() {
    for (method, nonlinear) in ALL {
        let sys = Decay::new(1.5);
        let exact = sys.clone();
        let mut cv = Cvode::new(sys, 0.0, &[1.0], &[0.0], &opts(1, 1, method, nonlinear)).unwrap();
        cv.set_stop_time(2.0).unwrap();
        let mut checked = 0;
        loop {
            let out = cv.step(5.0).unwrap();
            assert_eq!(out.t, cv.t());
            assert!(
                rel(cv.y()[0], exact.y(out.t)) < 1e-9,
                "{method:?}/{nonlinear:?} y at {}",
                out.t
            );
            if out.t > 0.1 {
                let q = cv.quadrature().unwrap()[0];
                assert!(
                    rel(q, exact.q(out.t)) < 1e-9,
                    "{method:?}/{nonlinear:?} q at {}: {q}",
                    out.t
                );
                checked += 1;
            }
            if out.kind == StepKind::StopTime {
                break;
            }
        }
        assert!(checked > 10);
        assert_eq!(cv.t(), 2.0);
        assert!(rel(cv.y()[0], exact.y(2.0)) < 1e-9);
        assert!(rel(cv.quadrature().unwrap()[0], exact.q(2.0)) < 1e-9);
        let s = cv.stats().unwrap();
        assert!(s.steps > 10 && s.rhs_evals > s.steps && s.quad_rhs_evals > 0);
        match nonlinear {
            Nonlinear::Newton => assert!(s.jac_evals > 0 && s.lin_setups > 0),
            Nonlinear::FixedPoint => assert_eq!((s.jac_evals, s.lin_setups), (0, 0)),
        }
        assert_eq!(
            s.rhs_evals_jac, 0,
            "analytic Jacobian: no difference quotients"
        );
    }
}

#[test]
fn dense_output_inside_last_step_only() {
    let sys = Decay::new(2.0);
    let exact = sys.clone();
    let mut cv = Cvode::new(
        sys,
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();

    // Before any step only t0 is answered.
    let mut out = [0.0];
    cv.dense_y(0.0, &mut out).unwrap();
    assert_eq!(out[0], 1.0);
    assert!(matches!(
        cv.dense_y(0.1, &mut out),
        Err(CvodeError::OutOfRange { .. })
    ));

    while cv.t() < 0.5 {
        cv.step(10.0).unwrap();
    }
    let (lo, hi) = cv.last_step_range().unwrap();
    assert!(lo < hi && hi == cv.t());
    for frac in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let t = lo + frac * (hi - lo);
        cv.dense_y(t, &mut out).unwrap();
        assert!(rel(out[0], exact.y(t)) < 1e-9, "y at {t}");
        cv.dense_q(t, &mut out).unwrap();
        assert!(rel(out[0], exact.q(t)) < 1e-9, "q at {t}");
    }
    // Dense output did not disturb the state at the last return.
    assert!(rel(cv.y()[0], exact.y(cv.t())) < 1e-9);

    let h = hi - lo;
    for t in [hi + 0.5 * h, lo - 0.5 * h, f64::NAN] {
        match cv.dense_y(t, &mut out) {
            Err(CvodeError::OutOfRange {
                what, lo: l, hi: u, ..
            }) => {
                assert_eq!(what, "dense_y");
                assert_eq!((l, u), (lo, hi));
            }
            other => panic!("expected OutOfRange at {t}, got {other:?}"),
        }
        assert!(matches!(
            cv.dense_q(t, &mut out),
            Err(CvodeError::OutOfRange {
                what: "dense_q",
                ..
            })
        ));
    }
    let err = cv.dense_y(hi + h, &mut out).unwrap_err();
    assert!(err.to_string().contains("outside the last step"), "{err}");
    assert!(matches!(
        cv.dense_y(lo, &mut [0.0, 0.0]),
        Err(CvodeError::Dimension {
            expected: 1,
            got: 2,
            ..
        })
    ));
}

#[test]
fn stop_time_is_exact_and_restart_continues() {
    let sys = Decay::new(1.0);
    let exact = sys.clone();
    let mut cv = Cvode::new(
        sys,
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    for tstop in [0.3, 0.7, 1.0, 1.9] {
        run_to_stop(&mut cv, tstop).unwrap();
        assert_eq!(cv.t().to_bits(), tstop.to_bits());
        assert!(rel(cv.y()[0], exact.y(tstop)) < 1e-9);
        // Dense output exactly at the stop time is inside the last step.
        let mut out = [0.0];
        cv.dense_y(tstop, &mut out).unwrap();
        assert!(rel(out[0], exact.y(tstop)) < 1e-9);
        let y = cv.y().to_vec();
        let q = cv.quadrature().unwrap().to_vec();
        assert!(rel(q[0], exact.q(tstop)) < 1e-9);
        cv.reinit(tstop, &y, &q).unwrap();
        assert_eq!(cv.t(), tstop);
        assert_eq!(cv.y(), &y[..]);
        assert_eq!(cv.quadrature().unwrap(), &q[..]);
    }
    // Without a reinit, a new stop time after a stop return works too.
    run_to_stop(&mut cv, 2.5).unwrap();
    run_to_stop(&mut cv, 3.0).unwrap();
    assert!(rel(cv.y()[0], exact.y(3.0)) < 1e-9);
    assert_eq!(cv.stats().unwrap().reinits, 4);
}

#[test]
fn root_of_cosine_at_half_pi_falling() {
    let mut o = opts(2, 0, Method::Bdf, Nonlinear::Newton);
    o.rtol = 1e-12;
    let mut cv = Cvode::new(Oscillator { panic_roots: false }, 0.0, &[1.0, 0.0], &[], &o).unwrap();
    assert_eq!(cv.roots_found().unwrap(), vec![0]);
    let out = loop {
        let out = cv.step(10.0).unwrap();
        if out.kind == StepKind::Root {
            break out;
        }
        assert!(out.t < 2.0, "no root found before t = 2");
    };
    assert!((out.t - FRAC_PI_2).abs() < 1e-10, "root at {}", out.t);
    assert_eq!(cv.roots_found().unwrap(), vec![-1]);
    assert!(cv.y()[0].abs() < 1e-9 && (cv.y()[1] + 1.0).abs() < 1e-9);
    // The next return is an ordinary one: no root reported any more.
    assert_eq!(cv.step(10.0).unwrap().kind, StepKind::Step);
    assert_eq!(cv.roots_found().unwrap(), vec![0]);
    assert!(cv.stats().unwrap().root_evals > 0);
    assert!(cv.quadrature().unwrap().is_empty());
}

#[test]
fn panicking_callbacks_become_errors() {
    // rhs panicking at t > 0.5.
    let sys = Decay {
        k: 1.0,
        panic_rhs_after: Some(0.5),
        ..Default::default()
    };
    for (method, nonlinear) in ALL {
        let mut cv = Cvode::new(
            sys.clone(),
            0.0,
            &[1.0],
            &[0.0],
            &opts(1, 1, method, nonlinear),
        )
        .unwrap();
        let err = loop {
            match cv.step(10.0) {
                Ok(out) => assert!(out.t <= 0.5 + 1.0),
                Err(e) => break e,
            }
        };
        match &err {
            CvodeError::CallbackPanic {
                callback,
                t,
                message,
            } => {
                assert_eq!(*callback, "rhs");
                assert!(*t > 0.5);
                assert!(message.starts_with("rhs exploded at t = "), "{message}");
            }
            other => panic!("expected CallbackPanic, got {other:?}"),
        }
        assert!(
            err.to_string()
                .starts_with("the rhs callback panicked at t = "),
            "{err}"
        );
        // The solver is still usable: disarm the system and restart.
        cv.system_mut().panic_rhs_after = None;
        cv.reinit(0.0, &[1.0], &[0.0]).unwrap();
        run_to_stop(&mut cv, 1.0).unwrap();
        assert!(rel(cv.y()[0], (-1.0f64).exp()) < 1e-9);
    }

    // Jacobian panicking (Newton only calls it).
    let sys = Decay {
        k: 1.0,
        panic_jac: true,
        ..Default::default()
    };
    let mut cv = Cvode::new(
        sys,
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    match cv.step(1.0) {
        Err(CvodeError::CallbackPanic {
            callback: "jacobian",
            message,
            ..
        }) => {
            assert_eq!(message, "jacobian refused")
        }
        other => panic!("expected a jacobian CallbackPanic, got {other:?}"),
    }

    // Quadrature rhs panicking.
    let sys = Decay {
        k: 1.0,
        panic_quad: true,
        ..Default::default()
    };
    let mut cv = Cvode::new(
        sys,
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    assert!(matches!(
        cv.step(1.0),
        Err(CvodeError::CallbackPanic {
            callback: "quadrature_rhs",
            ..
        })
    ));

    // Root function panicking.
    let o = opts(2, 0, Method::Bdf, Nonlinear::Newton);
    let mut cv = Cvode::new(Oscillator { panic_roots: true }, 0.0, &[1.0, 0.0], &[], &o).unwrap();
    assert!(matches!(
        cv.step(1.0),
        Err(CvodeError::CallbackPanic {
            callback: "roots",
            ..
        })
    ));
}

#[test]
fn max_steps_gives_too_much_work() {
    let mut o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    o.max_steps = 5;
    let mut cv = Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).unwrap();
    let mut ok = 0;
    let err = loop {
        match cv.step(100.0) {
            Ok(_) => ok += 1,
            Err(e) => break e,
        }
        assert!(ok <= 5);
    };
    assert_eq!(ok, 5);
    match &err {
        CvodeError::Flag {
            function,
            flag,
            flag_name,
            t,
            message,
        } => {
            assert_eq!(*function, "CVode");
            assert_eq!(*flag, -1);
            assert_eq!(flag_name, "CV_TOO_MUCH_WORK");
            assert!(t.is_finite() && *t > 0.0 && *t == cv.t());
            assert!(message.contains("mxstep"), "{message}");
        }
        other => panic!("expected Flag, got {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.starts_with("CVode failed with CV_TOO_MUCH_WORK (-1) at t = "),
        "{text}"
    );
    // The limit is per restart segment.
    let (t, y, q) = (cv.t(), cv.y().to_vec(), cv.quadrature().unwrap().to_vec());
    cv.reinit(t, &y, &q).unwrap();
    for _ in 0..5 {
        cv.step(100.0).unwrap();
    }
    assert!(cv.step(100.0).is_err());
}

#[test]
fn sundials_messages_are_captured() {
    // Errors raised inside SUNDIALS carry SUNDIALS's own message: the handler is installed.
    let mut cv = Cvode::new(
        Decay::new(1.0),
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    run_to_stop(&mut cv, 0.5).unwrap();
    cv.step(10.0).unwrap();
    match cv.set_stop_time(0.1) {
        Err(CvodeError::Flag {
            function: "CVodeSetStopTime",
            flag_name,
            message,
            ..
        }) => {
            assert_eq!(flag_name, "CV_ILL_INPUT");
            assert!(message.contains("tstop"), "{message}");
        }
        other => panic!("expected Flag, got {other:?}"),
    }

    let mut o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    o.rtol = -1.0;
    match Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).err() {
        Some(CvodeError::Flag {
            function: "CVodeSVtolerances",
            flag,
            message,
            ..
        }) => {
            assert_eq!(flag, -22);
            assert_eq!(message, "reltol < 0 illegal.");
        }
        other => panic!("expected Flag, got {other:?}"),
    }

    // tout == t0 on the first step: CV_TOO_CLOSE, message from CVODE.
    let mut cv = Cvode::new(
        Decay::new(1.0),
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    match cv.step(0.0) {
        Err(CvodeError::Flag {
            flag_name, message, ..
        }) => {
            assert_eq!(flag_name, "CV_TOO_CLOSE");
            assert!(!message.contains("no message"), "{message}");
        }
        other => panic!("expected Flag, got {other:?}"),
    }
}

/// Failure scenarios run in a child process whose stderr is inspected by
/// `sundials_prints_nothing_to_stderr`; does nothing when run directly.
#[test]
fn stderr_child_scenarios() {
    if std::env::var_os("CVODE_LAYER_STDERR_CHILD").is_none() {
        return;
    }
    let mut o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    o.max_steps = 5;
    let mut cv = Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).unwrap();
    while cv.step(100.0).is_ok() {}
    let _ = cv.set_stop_time(-1.0);
    let _ = cv.step(cv.t() - 1.0);
    let mut o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    o.rtol = -1.0;
    assert!(Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).is_err());
    let o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    let mut cv = Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).unwrap();
    assert!(cv.step(0.0).is_err());
    // A failing Jacobian makes CVODE report a linear-solver setup failure (CVLS + CVODES).
    let sys = Decay {
        k: 1.0,
        panic_jac: true,
        ..Default::default()
    };
    std::panic::set_hook(Box::new(|_| {}));
    let mut cv = Cvode::new(sys, 0.0, &[1.0], &[0.0], &o).unwrap();
    assert!(cv.step(1.0).is_err());
    let sys = Decay {
        k: 1.0,
        panic_rhs_after: Some(0.1),
        ..Default::default()
    };
    let mut cv = Cvode::new(sys, 0.0, &[1.0], &[0.0], &o).unwrap();
    while cv.step(1.0).is_ok() {}
    let _ = std::panic::take_hook();
    println!("CHILD-SCENARIOS-DONE");
}

#[test]
fn sundials_prints_nothing_to_stderr() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args([
            "stderr_child_scenarios",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("CVODE_LAYER_STDERR_CHILD", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed: {stdout}\n{stderr}");
    assert!(
        stdout.contains("CHILD-SCENARIOS-DONE"),
        "child did not run: {stdout}"
    );
    // SUNDIALS's default handler prints "[CVODES ERROR]  CVode" blocks.
    assert!(
        !stderr.contains("ERROR]") && !stderr.contains("WARNING]"),
        "SUNDIALS printed: {stderr}"
    );
}

#[test]
fn stats_are_cumulative_across_reinit() {
    let o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    let exact = Decay::new(1.0);
    let mut cv = Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).unwrap();
    run_to_stop(&mut cv, 1.0).unwrap();
    let s1 = cv.stats().unwrap();
    assert!(s1.steps > 0 && s1.jac_evals > 0 && s1.quad_rhs_evals > 0);
    assert_eq!(s1.reinits, 0);

    let (y, q) = (cv.y().to_vec(), cv.quadrature().unwrap().to_vec());
    cv.reinit(1.0, &y, &q).unwrap();
    // Right after the reinit nothing is counted twice.
    assert_eq!(cv.stats().unwrap(), SolverStats { reinits: 1, ..s1 });
    cv.reinit(1.0, &y, &q).unwrap();
    assert_eq!(cv.stats().unwrap(), SolverStats { reinits: 2, ..s1 });
    run_to_stop(&mut cv, 2.0).unwrap();
    let s2 = cv.stats().unwrap();
    assert!(rel(cv.y()[0], exact.y(2.0)) < 1e-9);

    // The second segment counts exactly what a fresh solver over [1, 2] counts.
    let mut fresh = Cvode::new(Decay::new(1.0), 1.0, &y, &q, &o).unwrap();
    run_to_stop(&mut fresh, 2.0).unwrap();
    let sf = fresh.stats().unwrap();
    assert!(sf.steps > 0 && sf.jac_evals > 0);
    let diff = SolverStats {
        steps: s2.steps - s1.steps,
        rhs_evals: s2.rhs_evals - s1.rhs_evals,
        rhs_evals_jac: s2.rhs_evals_jac - s1.rhs_evals_jac,
        jac_evals: s2.jac_evals - s1.jac_evals,
        lin_setups: s2.lin_setups - s1.lin_setups,
        err_test_fails: s2.err_test_fails - s1.err_test_fails,
        nonlin_iters: s2.nonlin_iters - s1.nonlin_iters,
        nonlin_conv_fails: s2.nonlin_conv_fails - s1.nonlin_conv_fails,
        root_evals: s2.root_evals - s1.root_evals,
        quad_rhs_evals: s2.quad_rhs_evals - s1.quad_rhs_evals,
        reinits: 0,
    };
    assert_eq!(diff, sf);
    assert_eq!(s2.reinits, 2);
}

#[test]
fn dimensions_are_checked() {
    let o = opts(1, 1, Method::Bdf, Nonlinear::Newton);
    let dim = |r: Result<Cvode<Decay>, CvodeError>| match r {
        Err(CvodeError::Dimension {
            what,
            expected,
            got,
        }) => (what, expected, got),
        Err(e) => panic!("expected Dimension, got {e}"),
        Ok(_) => panic!("expected Dimension, got a solver"),
    };
    assert_eq!(
        dim(Cvode::new(Decay::new(1.0), 0.0, &[1.0, 2.0], &[0.0], &o)),
        ("y0", 1, 2)
    );
    assert_eq!(
        dim(Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[], &o)),
        ("q0", 1, 0)
    );
    let mut bad = o.clone();
    bad.atol = vec![];
    assert_eq!(
        dim(Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &bad)),
        ("atol", 1, 0)
    );
    let mut bad = o.clone();
    bad.quad_atol = vec![1.0, 1.0];
    assert_eq!(
        dim(Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &bad)),
        ("quad_atol", 1, 2)
    );
    let mut cv = Cvode::new(Decay::new(1.0), 0.0, &[1.0], &[0.0], &o).unwrap();
    assert!(matches!(
        cv.reinit(0.0, &[], &[0.0]),
        Err(CvodeError::Dimension { what: "y0", .. })
    ));
}

#[test]
fn solver_is_send_and_options_serialise() {
    fn assert_send<T: Send>() {}
    assert_send::<Cvode<Decay>>();
    // Moving a live solver to another thread and continuing there.
    let mut cv = Cvode::new(
        Decay::new(1.0),
        0.0,
        &[1.0],
        &[0.0],
        &opts(1, 1, Method::Bdf, Nonlinear::Newton),
    )
    .unwrap();
    run_to_stop(&mut cv, 0.5).unwrap();
    let y = std::thread::spawn(move || {
        run_to_stop(&mut cv, 1.0).unwrap();
        cv.y()[0]
    })
    .join()
    .unwrap();
    assert!(rel(y, (-1.0f64).exp()) < 1e-9);

    assert_eq!(serde_json::to_string(&Method::Bdf).unwrap(), "\"bdf\"");
    assert_eq!(
        serde_json::to_string(&Nonlinear::FixedPoint).unwrap(),
        "\"fixed_point\""
    );
    assert_eq!(
        serde_json::from_str::<Method>("\"adams\"").unwrap(),
        Method::Adams
    );
    assert!(workloop::ffi::SUNDIALS_VERSION.starts_with("6."));
}

/// y' = -1 / (2 sqrt(y)), y(0) = 1: y = (1 - 3t/4)^(2/3) reaches zero at t = 4/3 with an
/// infinite slope, and a trial state y < 0 has a rate that is not a number.
struct Collapse;

impl OdeSystem for Collapse {
    fn n_states(&self) -> usize {
        1
    }
    fn n_quadratures(&self) -> usize {
        0
    }
    fn n_roots(&self) -> usize {
        0
    }
    fn state_name(&self, _i: usize) -> String {
        "height".to_string()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        ydot[0] = -0.5 / y[0].sqrt();
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut nalgebra::DMatrixViewMut<'_, f64>) {
        jac[(0, 0)] = 0.25 * y[0].powf(-1.5);
    }
    fn quadrature_rhs(&mut self, _t: f64, _y: &[f64], _qdot: &mut [f64]) {}
    fn roots(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
}

/// A step that fails after the right-hand side was not finite says so, naming the state
/// (CVODE's own message, a corrector failure or an error test at h near zero, does not say
/// that the system left its domain); before, the steps agree with the exact solution.
#[test]
fn a_non_finite_rhs_is_named_as_the_cause() {
    for (method, nonlinear) in ALL {
        let o = opts(1, 0, method, nonlinear);
        let mut cv = Cvode::new(Collapse, 0.0, &[1.0], &[], &o).unwrap();
        let err = loop {
            match cv.step(2.0) {
                Ok(out) => {
                    assert!(
                        out.t < 4.0 / 3.0,
                        "{method:?}: past the collapse at {}",
                        out.t
                    );
                    if out.t < 1.3 {
                        let exact = (1.0 - 0.75 * out.t).powf(2.0 / 3.0);
                        assert!((cv.y()[0] - exact).abs() < 1e-6, "{method:?} at {}", out.t);
                    }
                }
                Err(e) => break e,
            }
        };
        match &err {
            CvodeError::NonFiniteRhs {
                function,
                component,
                value,
                at,
                ..
            } => {
                assert_eq!(*function, "CVode");
                assert_eq!(component, "height");
                assert!(!value.is_finite());
                assert!((1.3..=4.0 / 3.0 + 1e-9).contains(at), "{at}");
            }
            other => panic!("{method:?} {nonlinear:?}: expected NonFiniteRhs, got {other:?}"),
        }
        assert!(
            err.to_string()
                .contains("the right-hand side was not finite (height rate = NaN)"),
            "{err}"
        );
    }
}
