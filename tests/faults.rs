//! Faults end to end: a callback that panics or a right-hand side that turns to NaN, inside a
//! whole simulation of the shipped model, and a solver limit hit from the command line. Each
//! becomes an error that names CVODE's flag (or the callback) and the time; nothing crashes.

mod common;

use common::{example, run, text};
use nalgebra::DMatrixViewMut;
use std::sync::atomic::{AtomicUsize, Ordering};
use workloop::config::LoadedConfig;
use workloop::error::Error;
use workloop::ffi::error::CvodeError;
use workloop::model::system::MuscleOscillator;
use workloop::model::{Model, Param, Quantity, RootSpec, StateVar, WorkLoopAxes};
use workloop::sim::{simulate, Settings};

#[derive(Clone, Copy)]
enum Fault {
    Panic,
    NaN,
}

/// The shipped model, with its right-hand side failing from the `after`-th call on.
struct Faulty {
    inner: MuscleOscillator,
    calls: AtomicUsize,
    after: usize,
    fault: Fault,
}

impl Model for Faulty {
    fn states(&self) -> &[StateVar] {
        self.inner.states()
    }
    fn initial_state(&self) -> Vec<f64> {
        self.inner.initial_state()
    }
    fn initial_state_description(&self) -> String {
        self.inner.initial_state_description()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        self.inner.rhs(y, u, ydot);
        if self.calls.fetch_add(1, Ordering::Relaxed) >= self.after {
            match self.fault {
                Fault::Panic => panic!("injected fault after {} rhs calls", self.after),
                Fault::NaN => ydot.fill(f64::NAN),
            }
        }
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        self.inner.jacobian(y, u, jac)
    }
    fn power(&self, y: &[f64], u: f64) -> f64 {
        self.inner.power(y, u)
    }
    fn work_scale(&self) -> f64 {
        self.inner.work_scale()
    }
    fn muscle_mass(&self) -> f64 {
        self.inner.muscle_mass()
    }
    fn roots(&self) -> &[RootSpec] {
        self.inner.roots()
    }
    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        self.inner.eval_roots(y, g)
    }
    fn observables(&self) -> &[Quantity] {
        self.inner.observables()
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        self.inner.observe(y, u, out)
    }
    fn work_loop(&self) -> WorkLoopAxes {
        self.inner.work_loop()
    }
    fn name(&self) -> &'static str {
        "faulty"
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        self.inner.parameters()
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        self.inner.derived()
    }
}

fn example_model() -> (MuscleOscillator, Settings) {
    let loaded = LoadedConfig::from_file(&example(), &[]).expect("example");
    let model = loaded.build_root().expect("model");
    let settings = loaded.settings(&model);
    (model, settings)
}

/// The right-hand side fails after 500 good calls, well inside the run (the healthy example
/// makes about 5 400 calls over its 5 cycles of 1 s), so the error's t must lie in (0, 5).
const AFTER: usize = 500;

fn faulty(fault: Fault) -> (Faulty, Settings) {
    let (inner, settings) = example_model();
    let m = Faulty {
        inner,
        calls: AtomicUsize::new(0),
        after: AFTER,
        fault,
    };
    (m, settings)
}

#[test]
fn a_panicking_rhs_inside_a_simulation_is_an_error_with_its_time() {
    let (m, settings) = faulty(Fault::Panic);
    let err = simulate(&m, &settings).expect_err("the injected panic must fail the run");
    match &err {
        Error::Solver(CvodeError::CallbackPanic {
            callback,
            t,
            message,
        }) => {
            assert_eq!(*callback, "rhs");
            assert!(*t > 0.0 && *t < 5.0, "t = {t}");
            assert!(
                message.contains("injected fault after 500 rhs calls"),
                "{message}"
            );
        }
        other => panic!("expected a CallbackPanic, got {other:?}"),
    }
    let line = err.to_string();
    assert!(
        line.starts_with("solver: the rhs callback panicked at t = ") && !line.contains('\n'),
        "{line}"
    );
    assert_eq!(err.exit_code(), 1);
    // The panic happened after exactly AFTER good calls; CVODE made no call after it (the
    // trampoline returns an unrecoverable failure, so the integrator stops).
    assert_eq!(m.calls.load(Ordering::Relaxed), AFTER + 1);
}

/// NaN derivatives: CVODE fails (error-test or convergence failures, repeated until it
/// gives up), and the error names the flag, the time, the cause (the state component whose
/// rate was not finite) and the model's work-loop observables at the last state reached.
#[test]
fn a_nan_rhs_inside_a_simulation_reports_the_cvode_flag_and_time() {
    let (m, settings) = faulty(Fault::NaN);
    let err = simulate(&m, &settings).expect_err("NaN derivatives must fail the run");
    match &err {
        Error::SolverAt {
            failure:
                CvodeError::NonFiniteRhs {
                    function,
                    flag_name,
                    t,
                    component,
                    value,
                    at,
                    ..
                },
            state,
        } => {
            // The work-loop observables at the last state reached, which is finite.
            assert!(
                state.starts_with("lh = ")
                    && state.contains(", vh = ")
                    && state.contains(", F_norm = ")
                    && !state.contains("NaN"),
                "{state}"
            );
            assert_eq!(*function, "CVode");
            assert!(
                ["CV_ERR_FAILURE", "CV_CONV_FAILURE"].contains(&flag_name.as_str()),
                "{flag_name}"
            );
            assert!(*t > 0.0 && *t < 5.0, "t = {t}");
            // The model's first state, by its name.
            assert_eq!(component, m.states()[0].quantity.name);
            assert!(value.is_nan());
            assert!((*at - *t).abs() < 1.0, "evaluated at {at}, failed at {t}");
        }
        other => panic!("expected a CVODE flag with its cause, got {other:?}"),
    }
    let line = err.to_string();
    assert!(!line.contains('\n'), "{line}");
    assert!(
        line.contains("the right-hand side was not finite (a rate = NaN)"),
        "{line}"
    );
}

#[test]
fn too_many_steps_from_the_command_line_names_the_flag_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let ex = example();
    let out = run(
        dir.path(),
        &[
            "simulate",
            ex.to_str().unwrap(),
            "--set",
            "solver.max_steps=3",
            "-o",
            "run.h5",
        ],
    );
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("workloop: solver: CVode failed with CV_TOO_MUCH_WORK (-1) at t = "),
        "{err}"
    );
    assert!(err.contains("max_steps = 3"), "{err}");
    // No output, not even a temporary file.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
