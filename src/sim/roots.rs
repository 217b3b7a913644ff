//! The root functions CVODE watches, and the restarts at located roots within one smooth
//! segment (between excitation edges), shared by plain cycling and the period map.
//!
//! A watched function can linger at zero: a fibre velocity that stays at the force-velocity
//! joint vh = 0 while the muscle-tendon unit does not move crosses it by rounding at every
//! step, and a restart there is followed by another one a step or a few later. Such a
//! function is set aside for the rest of its segment (it then reads +1, so CVODE sees no
//! sign change), and its later crossings in that segment are stepped through under error
//! control, as `solver.kink_restart = false` steps through every breakpoint. Each is
//! counted ([`crate::sim::RunResult::lingering_roots`]), and the next segment watches it
//! again.

use crate::error::Error;
use crate::model::Model;
use crate::solver::SolverOptions;

/// A restart at a function within this many internal steps of the previous restart is a
/// quick one. A smooth motion crosses a breakpoint after many steps, and at most once soon
/// after an edge; a function lingering at zero is found again after one to a few steps
/// (alternating in direction, or in the same one).
const QUICK_STEPS: i64 = 10;

/// Quick restarts at one function within one segment after which it is set aside.
const LINGER_RESTARTS: u32 = 8;

/// The watched root functions (indices into [`Model::roots`]) and which of them are set
/// aside in the current segment.
pub(crate) struct Watch {
    /// Indices into `model.roots()`, in CVODE's order.
    pub watched: Vec<usize>,
    /// Per watched function: set aside until the segment ends.
    aside: Vec<bool>,
    /// Every root function's value (scratch).
    g_all: Vec<f64>,
}

impl Watch {
    /// Watches `watched` (indices into `model.roots()`, from
    /// [`super::Settings::watched_roots`]), none set aside.
    pub fn new<M: Model + ?Sized>(model: &M, watched: Vec<usize>) -> Self {
        Watch {
            aside: vec![false; watched.len()],
            watched,
            g_all: vec![0.0; model.roots().len()],
        }
    }

    /// How many functions CVODE watches.
    pub fn len(&self) -> usize {
        self.watched.len()
    }

    /// The watched functions at `y` into `g`; one set aside reads +1.
    pub fn eval<M: Model + ?Sized>(&mut self, model: &M, y: &[f64], g: &mut [f64]) {
        if g.len() == self.g_all.len() {
            // Every root function is watched: no selection to copy.
            model.eval_roots(y, g);
        } else {
            model.eval_roots(y, &mut self.g_all);
            for (gk, &i) in g.iter_mut().zip(&self.watched) {
                *gk = self.g_all[i];
            }
        }
        for (gk, &aside) in g.iter_mut().zip(&self.aside) {
            if aside {
                *gk = 1.0;
            }
        }
    }

    /// Watch every function again. Only at the start of a segment, which follows a
    /// (re)initialisation: CVODE then reads every g afresh, so none appears to jump.
    pub fn watch_all(&mut self) {
        self.aside.fill(false);
    }
}

/// A run's restarts at located roots, and the functions it set aside for lingering at zero.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct RootCounts {
    /// Restarts at located roots.
    pub restarts: u64,
    /// Functions set aside, once per segment each.
    pub lingering: u64,
}

/// The restarts at located roots within one smooth segment.
pub(crate) struct SegmentRestarts {
    restarts: u64,
    /// Per watched function: quick restarts at it in this segment.
    quick: Vec<u32>,
}

impl SegmentRestarts {
    /// A segment with `n_watched` watched functions and no restart yet.
    pub fn new(n_watched: usize) -> Self {
        SegmentRestarts {
            restarts: 0,
            quick: vec![0; n_watched],
        }
    }

    /// Book a restart at the roots `found` (CVODE's directions per watched function), taken
    /// `steps` internal steps after the previous (re)initialisation, at time `t`: sets aside
    /// in `watch` a function that lingers at zero (not one of [`Model::jump_roots`], where
    /// the right-hand side jumps and a restart is needed) and returns how many it set aside.
    /// Fails with [`crate::error::NumericalError::RootChatter`] once the segment's restarts
    /// exceed [`SolverOptions::max_root_restarts`].
    pub fn book<M: Model + ?Sized>(
        &mut self,
        solver: &SolverOptions,
        model: &M,
        watch: &mut Watch,
        found: &[i32],
        steps: i64,
        t: f64,
    ) -> Result<u64, Error> {
        self.restarts += 1;
        if let Some(max) = solver.max_root_restarts() {
            if self.restarts > max {
                return Err(crate::error::NumericalError::RootChatter {
                    restarts: self.restarts,
                    t,
                    max_steps: solver.max_steps,
                }
                .into());
            }
        }
        let mut set_aside = 0;
        for (k, &dir) in found.iter().enumerate() {
            if dir == 0 || steps > QUICK_STEPS {
                continue;
            }
            self.quick[k] += 1;
            let i = watch.watched[k];
            if self.quick[k] >= LINGER_RESTARTS
                && !watch.aside[k]
                && !model.jump_roots().contains(&i)
            {
                watch.aside[k] = true;
                set_aside += 1;
            }
        }
        Ok(set_aside)
    }
}
