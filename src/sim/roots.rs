//! The root functions CVODE watches, and the one loop over a smooth segment (between
//! excitation edges) that plain cycling and the period map both integrate through
//! ([`integrate_segment`]): the restarts at located roots, and what each caller does there
//! ([`SegmentHooks`]).
//!
//! A watched function can linger at zero: a fibre velocity that stays at the force-velocity
//! joint vh = 0 while the muscle-tendon unit does not move crosses it by rounding at every
//! step, and a restart there is followed by another one a step or a few later. Such a
//! function is set aside for the rest of its segment (it then reads +1, so CVODE sees no
//! sign change), and its later crossings in that segment are stepped through under error
//! control, as `solver.kink_restart = false` steps through every breakpoint. Each is
//! counted ([`crate::sim::RunResult::lingering_roots`]), and the next segment watches it
//! again.

use super::settings::Settings;
use crate::error::Error;
use crate::ffi::cvode::{Cvode, OdeSystem, StepKind};
use crate::model::Model;
use crate::solver::SolverOptions;

/// A system whose root functions are a [`Watch`]: plain cycling's and the period map's.
pub(crate) trait Watched: OdeSystem {
    /// The watched functions.
    fn watch(&self) -> &Watch;
    /// The same, to set functions aside.
    fn watch_mut(&mut self) -> &mut Watch;
}

/// What one smooth segment's integration ([`integrate_segment`]) hands to its caller, and
/// how the caller restarts the solver at a located root: plain cycling records samples and
/// turns and restarts with the work integral, the period map writes dense output, checks
/// the lengths and restarts the sensitivities with their jumps.
pub(crate) trait SegmentHooks<S: OdeSystem> {
    /// The output owed at times up to `t`: from the last step's interpolant when `dense`,
    /// else the solver's current state (at the segment's start).
    fn until(&mut self, cv: &mut Cvode<S>, t: f64, dense: bool) -> Result<(), Error>;
    /// The solver's current point: the segment's start, every step's end, every refined
    /// root. Nothing by default.
    fn visit(&mut self, _cv: &Cvode<S>) {}
    /// The refined roots `found` (CVODE's directions per watched function), after the
    /// output up to them and before any restart. Nothing by default.
    fn at_roots(&mut self, _cv: &mut Cvode<S>, _found: &[i32]) -> Result<(), Error> {
        Ok(())
    }
    /// Restarts the solver at the root `t_root` from its current state.
    fn restart(&mut self, cv: &mut Cvode<S>, found: &[i32], t_root: f64) -> Result<(), Error>;
    /// A failed step or refinement, with what the caller knows of the state.
    fn failed(&self, cv: &Cvode<S>, e: Error) -> Error;
}

/// Integrates one smooth segment from the solver's current point to `t_end` (a stop time),
/// restarting at every located root where `settings` asks for it (with the refinement of a
/// jump root's crossing, and lingering functions set aside), and counting both in
/// `counts`. One loop for plain cycling and the period map, which differ only in `hooks`.
pub(crate) fn integrate_segment<S: Watched, M: Model + ?Sized, H: SegmentHooks<S>>(
    cv: &mut Cvode<S>,
    model: &M,
    settings: &Settings,
    t_end: f64,
    hooks: &mut H,
    counts: &mut RootCounts,
) -> Result<(), Error> {
    hooks.visit(cv);
    hooks.until(cv, cv.t(), false)?;
    cv.set_stop_time(t_end)?;
    // A tout beyond the stop time: with tout == tstop, SUNDIALS 6.4.1 misreports the stop.
    let tout = t_end + settings.wave.period();
    cv.system_mut().watch_mut().watch_all();
    let mut restarts = SegmentRestarts::new(cv.system().watch().len());
    let mut anchor = Anchor::at(cv, !model.jump_roots().is_empty())?;
    loop {
        let out = cv.step(tout).map_err(|e| hooks.failed(cv, e.into()))?;
        hooks.until(cv, out.t, true)?;
        hooks.visit(cv);
        match out.kind {
            StepKind::Step => set_anchor(&mut anchor, cv)?,
            StepKind::StopTime => break,
            StepKind::Root => {
                let found = cv.roots_found()?;
                let watched = cv.system().watch().watched.clone();
                let span = (out.t, t_end);
                let found = refined_roots(cv, anchor.as_ref(), model, &watched, span, found)
                    .map_err(|e| hooks.failed(cv, e))?;
                hooks.visit(cv);
                let t_root = cv.t();
                // A crossing found again a little later than CVODE first located it leaves
                // output between the two: from the step that ends at it, before a restart.
                hooks.until(cv, t_root, true)?;
                hooks.at_roots(cv, &found)?;
                // Restart at every located root: a multistep history carried across a kink
                // loses accuracy, and a restart also spares CVODE's "root found at and very
                // near t" failure when a watched function lingers at zero. Turns only with
                // `turn_restart` (the work-precision benchmark measures what the restart
                // there buys).
                if !settings.restarts_at(model, &cv.system().watch().watched, &found) {
                    set_anchor(&mut anchor, cv)?;
                    continue;
                }
                let steps = cv.steps_in_segment()?;
                counts.lingering += restarts.book(
                    &settings.solver,
                    model,
                    cv.system_mut().watch_mut(),
                    &found,
                    steps,
                    t_root,
                )?;
                hooks.restart(cv, &found, t_root)?;
                cv.set_stop_time(t_end)?;
                set_anchor(&mut anchor, cv)?;
                counts.restarts += 1;
            }
        }
    }
    Ok(())
}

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
    #[inline]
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
struct SegmentRestarts {
    restarts: u64,
    /// Per watched function: quick restarts at it in this segment.
    quick: Vec<u32>,
    /// Per watched function: the direction of its last crossing in this segment (0: none).
    last_dir: Vec<i32>,
}

impl SegmentRestarts {
    /// A segment with `n_watched` watched functions and no restart yet.
    pub fn new(n_watched: usize) -> Self {
        SegmentRestarts {
            restarts: 0,
            quick: vec![0; n_watched],
            last_dir: vec![0; n_watched],
        }
    }

    /// Book a restart at the roots `found` (CVODE's directions per watched function), taken
    /// `steps` internal steps after the previous (re)initialisation, at time `t`: sets aside
    /// in `watch` a function that lingers at zero, and returns how many it set aside. One of
    /// [`Model::jump_roots`] (where the right-hand side jumps and a restart is needed) is set
    /// aside only when found again the same way within a few steps of a restart at it: a
    /// corner is crossed once each way, so the restart state was a rounding short of it and
    /// the crossing is done (a sawtooth corner 0.3 ms into the run chattered 100,001 times
    /// there, its function within rounding of zero, in Newton shooting's period map).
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
            if dir == 0 {
                continue;
            }
            let again = self.last_dir[k] == dir;
            self.last_dir[k] = dir;
            if steps > QUICK_STEPS {
                continue;
            }
            let i = watch.watched[k];
            let linger = if model.jump_roots().contains(&i) {
                again
            } else {
                self.quick[k] += 1;
                self.quick[k] >= LINGER_RESTARTS
            };
            if linger && !watch.aside[k] {
                watch.aside[k] = true;
                set_aside += 1;
            }
        }
        Ok(set_aside)
    }
}

/// A point of the trajectory since the segment's last (re)initialisation, at an accepted
/// step's end or a located root: where the step that crossed a jump root
/// ([`Model::jump_roots`]) is integrated again from ([`refine_jump`]). Kept only for a model
/// with jump roots.
struct Anchor {
    t: f64,
    y: Vec<f64>,
    q: Vec<f64>,
    s: Vec<Vec<f64>>,
}

impl Anchor {
    /// An anchor at the solver's current point, or none for a model without jump roots.
    pub fn at<S: OdeSystem>(cv: &mut Cvode<S>, jumps: bool) -> Result<Option<Anchor>, Error> {
        if !jumps {
            return Ok(None);
        }
        let mut a = Anchor {
            t: 0.0,
            y: vec![],
            q: vec![],
            s: vec![],
        };
        a.set(cv)?;
        Ok(Some(a))
    }

    /// Moves the anchor to the solver's current point.
    pub fn set<S: OdeSystem>(&mut self, cv: &mut Cvode<S>) -> Result<(), Error> {
        self.t = cv.t();
        self.y.clear();
        self.y.extend_from_slice(cv.y());
        let q = cv.quadrature()?;
        self.q.clear();
        self.q.extend_from_slice(q);
        if cv.n_sens() > 0 {
            cv.sens_into(&mut self.s)?;
        }
        Ok(())
    }
}

/// Moves `anchor` (if any) to the solver's current point.
fn set_anchor<S: OdeSystem>(anchor: &mut Option<Anchor>, cv: &mut Cvode<S>) -> Result<(), Error> {
    match anchor {
        Some(a) => a.set(cv),
        None => Ok(()),
    }
}

/// The roots CVODE `found` at a root return at `t_root` (its directions per `watched`
/// function), after the crossing step was integrated again ([`refine_jump`]) where the
/// model has an `anchor` and the step crossed one of its jump roots ([`found_jump`]).
/// Where the crossing is not found again (rare: it stays just beyond every stop time
/// tried), `found` is returned with the solver just short of the corner, and CVODE finds it
/// again in the next step.
fn refined_roots<S: OdeSystem, M: Model + ?Sized>(
    cv: &mut Cvode<S>,
    anchor: Option<&Anchor>,
    model: &M,
    watched: &[usize],
    (t_root, t_end): (f64, f64),
    found: Vec<i32>,
) -> Result<Vec<i32>, Error> {
    let Some(a) = anchor else {
        return Ok(found);
    };
    let Some(i) = found_jump(cv, a, model, watched, &found)? else {
        return Ok(found);
    };
    if t_root - a.t <= 16.0 * f64::EPSILON * t_root.abs() {
        // No step to integrate again (CVODE does not report a root at its start).
        return Ok(found);
    }
    let refined = refine_jump(cv, a, t_root, t_end, &found, |y| root_value(model, y, i))?;
    Ok(refined.unwrap_or(found))
}

/// The jump root (its index into [`Model::roots`]) whose crossing step CVODE's root return
/// lies in: the first of the model's jump roots in `found` (CVODE's directions per watched
/// function), or else a watched jump root whose function changes sign between the `anchor`
/// and the end of the step the roots were found in.
///
/// Why the second: a corner's jump sets off other roots with it (`prescribed_mtu`'s fibre
/// velocity jumps with the drive's, across its force-velocity breakpoints), and CVODE can
/// locate those a rounding before the corner, from the same interpolant of the step that
/// straddles it: the state and the work there are as wrong (on a fuzzed sawtooth, Adams at
/// rtol 1e-8 put 4e-5 of P* into each cycle that way).
fn found_jump<S: OdeSystem, M: Model + ?Sized>(
    cv: &mut Cvode<S>,
    anchor: &Anchor,
    model: &M,
    watched: &[usize],
    found: &[i32],
) -> Result<Option<usize>, Error> {
    let jumps = model.jump_roots();
    if let Some(i) = found
        .iter()
        .zip(watched)
        .find(|(&dir, i)| dir != 0 && jumps.contains(i))
        .map(|(_, &i)| i)
    {
        return Ok(Some(i));
    }
    let (_, t_step_end) = cv.last_step_range()?;
    let mut y = vec![0.0; cv.n_states()];
    cv.dense_y(t_step_end, &mut y)?;
    Ok(jumps.iter().copied().find(|&i| {
        watched.contains(&i)
            && (root_value(model, &anchor.y, i) > 0.0) != (root_value(model, &y, i) > 0.0)
    }))
}

/// Root function `i` of `model` at state `y` (the model's states first).
fn root_value<M: Model + ?Sized>(model: &M, y: &[f64], i: usize) -> f64 {
    let mut g = vec![0.0; model.roots().len()];
    model.eval_roots(&y[..model.states().len()], &mut g);
    g[i]
}

/// Tries to reach the crossing beyond a stop time before giving up on finding it again.
const REFINE_TRIES: u32 = 4;

/// Integrates again from `anchor` the step in which CVODE located a jump root at `t_root`,
/// so that the state and the quadratures at the crossing come from steps that do not
/// straddle it.
///
/// Why: CVODE reports a root inside the step that crossed it and interpolates the state and
/// the quadratures there from that step's polynomial. Where only a derivative is kinked
/// that interpolant is accurate; where the right-hand side or the integrand jumps (a
/// prescribed sawtooth's corner: the power changes sign) it is not, and its error is not
/// what the error test measured (the step's end). On a sawtooth `prescribed_length` with
/// Adams at rtol 1e-8 it put 4e-4 of a segment's work, 0.4 % of P*, into every cycle.
///
/// The same functions are watched from the anchor, with a stop time at `t_root`: the step
/// that now crosses ends there at the latest, a rounding's distance past the crossing. If
/// the integration reaches `t_root` still short of the crossing (its error moved it a
/// little later), the stop time moves past the crossing's secant estimate, at most
/// [`REFINE_TRIES`] times. `jump_g(y)` is the jump root's function at the solver's state y,
/// `crossed` the roots CVODE found at `t_root`. Returns the roots found at the crossing
/// (CVODE's directions), or `None` where it was not found again (the solver then stands at
/// the last stop time, just short of it). The stop time is `t_end` again on return.
fn refine_jump<S: OdeSystem>(
    cv: &mut Cvode<S>,
    anchor: &Anchor,
    t_root: f64,
    t_end: f64,
    crossed: &[i32],
    jump_g: impl Fn(&[f64]) -> f64,
) -> Result<Option<Vec<i32>>, Error> {
    if cv.n_sens() > 0 {
        cv.reinit_sens(anchor.t, &anchor.y, &anchor.q, &anchor.s)?;
    } else {
        cv.reinit(anchor.t, &anchor.y, &anchor.q)?;
    }
    let g_anchor = jump_g(&anchor.y);
    let mut stop = t_root;
    let beyond = t_end + (t_end - anchor.t).abs().max(1.0);
    let mut tries = 0;
    let found = loop {
        cv.set_stop_time(stop)?;
        let out = loop {
            let out = cv.step(beyond)?;
            if out.kind != StepKind::Step {
                break out;
            }
        };
        if out.kind == StepKind::Root {
            break Some(cv.roots_found()?);
        }
        tries += 1;
        let g_stop = jump_g(cv.y());
        if g_stop == 0.0 || (g_stop > 0.0) != (g_anchor > 0.0) {
            // Crossed within a rounding of the stop time, below CVODE's root resolution.
            break Some(crossed.to_vec());
        }
        let slope = (g_stop - g_anchor) / (stop - anchor.t);
        // Twice the secant's distance, and at least a few roundings of t.
        let secant = (2.0 * g_stop / slope).abs();
        let dt = secant.max(16.0 * f64::EPSILON * stop.abs());
        if tries > REFINE_TRIES || !secant.is_finite() || stop + dt >= t_end {
            break None;
        }
        stop += dt;
    };
    cv.set_stop_time(t_end)?;
    Ok(found)
}
