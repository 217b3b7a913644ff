//! The simulation driver: cycles the excitation until the cycle is steady.
//!
//! Each cycle is the smooth pieces of the excitation's schedule
//! ([`super::excitation::SquareWave::pieces`]): for the square wave [nT, nT + DT) with
//! u = u_max and [nT + DT, (n+1)T) with u = 0, for a pulse train each pulse and each gap. The
//! integrator stops exactly on each edge (a stop time, never stepping across it) and is
//! restarted there, since the right-hand side jumps. Inside a segment, root finding
//! locates the curve breakpoints and the turns (v_m = 0); the integrator is restarted at each
//! located crossing as well, so that no multistep formula is carried across a kink.

use super::anderson::Anderson;
use super::results::{CycleRecord, RunResult, TimeSeries, Turn, TurnKind};
use super::roots::{integrate_segment, RootCounts, SegmentHooks, Watch, Watched};
use super::settings::Settings;
use crate::error::Error;
use crate::ffi::cvode::{Cvode, OdeSystem};
use crate::model::{Model, WorkLoopAxes};
use nalgebra::DMatrixViewMut;
use std::time::Instant;

/// The model under a given excitation, as CVODE sees it.
struct Driven<'a, M: Model + ?Sized> {
    model: &'a M,
    u: f64,
    /// The model's root functions CVODE watches: all, or only the turns.
    watch: Watch,
}

impl<M: Model + ?Sized> OdeSystem for Driven<'_, M> {
    fn n_states(&self) -> usize {
        self.model.states().len()
    }
    fn n_quadratures(&self) -> usize {
        1
    }
    fn n_roots(&self) -> usize {
        self.watch.len()
    }
    fn state_name(&self, i: usize) -> String {
        self.model.states()[i].quantity.name.to_string()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        self.model.rhs(y, self.u, ydot)
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut DMatrixViewMut<'_, f64>) {
        self.model.jacobian(y, self.u, jac)
    }
    fn bandwidths(&self) -> Option<(usize, usize)> {
        self.model.bandwidths()
    }
    fn jacobian_band(&mut self, _t: f64, y: &[f64], jac: &mut crate::solver::BandMut<'_>) {
        self.model.jacobian_band(y, self.u, jac)
    }
    fn quadrature_rhs(&mut self, _t: f64, y: &[f64], qdot: &mut [f64]) {
        qdot[0] = self.model.power(y, self.u)
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        self.watch.eval(self.model, y, g)
    }
}

impl<M: Model + ?Sized> Watched for Driven<'_, M> {
    fn watch(&self) -> &Watch {
        &self.watch
    }
    fn watch_mut(&mut self) -> &mut Watch {
        &mut self.watch
    }
}

/// A failed step, with the model's work-loop observables (and the shortest contractile
/// element's length, where that is another) at `y`, the last state CVODE reached, at
/// excitation `u`; a panic stays as it is (a bug, not the model's state).
pub(crate) fn failed_at<M: Model + ?Sized>(model: &M, y: &[f64], u: f64, e: Error) -> Error {
    use crate::ffi::error::CvodeError;
    let failure = match e {
        Error::Solver(f) if !matches!(f, CvodeError::CallbackPanic { .. }) => f,
        other => return other,
    };
    let mut obs = vec![0.0; model.observables().len()];
    model.observe(y, u, &mut obs);
    let axes = model.work_loop();
    let mut shown = vec![axes.length, axes.velocity, axes.force];
    if let Some(k) = model.shortest_length().filter(|k| !shown.contains(k)) {
        shown.insert(0, k);
    }
    let names = model.observables();
    let state = shown
        .iter()
        .map(|&k| format!("{} = {}", names[k].name, short(obs[k])))
        .collect::<Vec<_>>()
        .join(", ");
    Error::SolverAt { failure, state }
}

/// The scaled residual of one period from `start` to `end`: max |end_i - start_i| / scale_i
/// over the states that are not a prescribed drive's clock ([`Model::clock_states`]). The
/// clock starts every cycle at its exact value, so its mismatch at the end is the
/// integrator's error over the period, not a cycle still changing (counted, it kept BDF at
/// rtol 1e-8 on a sawtooth from ever passing the steady test: 1.07 steady_tol every cycle
/// while the activation changed by 1e-11). The steady test's and Newton shooting's.
pub(crate) fn period_residual<M: Model + ?Sized>(model: &M, start: &[f64], end: &[f64]) -> f64 {
    period_change(model, start, end)
        .into_iter()
        .fold(0.0, |m, d| m.max(d.abs()))
}

/// The scaled change over one period, (end_i - start_i) / scale_i, over the solved states
/// ([`Model::solved_states`]): the vector [`period_residual`] is the largest entry of.
fn period_change<M: Model + ?Sized>(model: &M, start: &[f64], end: &[f64]) -> Vec<f64> {
    let states = model.states();
    model
        .solved_states()
        .into_iter()
        .map(|i| (end[i] - start[i]) / states[i].scale)
        .collect()
}

/// Five significant digits, for a message.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (4 - v.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.4e}")
    }
}

/// Per-cycle bookkeeping while integrating.
struct CycleLog {
    turns: Vec<Turn>,
    crossings: u32,
    length: (f64, f64),
    velocity: (f64, f64),
    series: TimeSeries,
}

struct Run<'a, M: Model + ?Sized> {
    cv: Cvode<Driven<'a, M>>,
    model: &'a M,
    settings: &'a Settings,
    obs: Vec<f64>,
    y_tmp: Vec<f64>,
    axes: WorkLoopAxes,
    /// [`Model::shortest_length`]: the observable checked to stay > 0.
    shortest: Option<usize>,
    /// Restarts at located roots, and functions set aside for lingering at zero
    /// ([`super::roots`]).
    counts: RootCounts,
}

/// The shortest element's normalised length (observable k, [`Model::shortest_length`]) at a
/// sample or a turn must be a positive number: below zero (a load that pulls the muscle
/// through zero length) the model computes zero force and a P* of zero, which is not an
/// answer. The turns are the whole muscle's length extrema, so where the shortest element is
/// the muscle its minimum is checked where it is reached; a fibre's or a segment's is checked
/// at the samples and turns.
pub(super) fn positive_length(
    model: &(impl Model + ?Sized),
    k: usize,
    obs: &[f64],
    t: f64,
    cycle: u32,
) -> Result<(), Error> {
    let lh = obs[k];
    if lh > 0.0 && lh.is_finite() {
        return Ok(());
    }
    Err(Error::Numerical(
        crate::error::NumericalError::MuscleLengthNotPositive {
            what: model.observables()[k].long_name,
            lh: crate::model::param::fmt_value(lh),
            t,
            cycle,
        },
    ))
}

impl<M: Model + ?Sized> Run<'_, M> {
    /// Integrates one smooth segment [t_start, t_end) of cycle n under excitation u, emitting
    /// the samples at `sample_times` (all in [t_start, t_end), increasing).
    fn segment(
        &mut self,
        log: &mut CycleLog,
        n: u32,
        t_end: f64,
        u: f64,
        sample_times: &[f64],
    ) -> Result<(), Error> {
        let mut rec = Recorder {
            model: self.model,
            obs: &mut self.obs,
            y_tmp: &mut self.y_tmp,
            axes: self.axes,
            shortest: self.shortest,
            log,
            n,
            u,
            times: sample_times,
            next: 0,
        };
        integrate_segment(
            &mut self.cv,
            self.model,
            self.settings,
            t_end,
            &mut rec,
            &mut self.counts,
        )
    }
}

/// Plain cycling's part of a segment's integration: the samples at their times, the turns
/// and crossings at located roots, the length check at both, and restarts that carry the
/// work integral on.
struct Recorder<'r, M: Model + ?Sized> {
    model: &'r M,
    obs: &'r mut Vec<f64>,
    y_tmp: &'r mut Vec<f64>,
    axes: WorkLoopAxes,
    shortest: Option<usize>,
    log: &'r mut CycleLog,
    n: u32,
    u: f64,
    times: &'r [f64],
    next: usize,
}

impl<M: Model + ?Sized> Recorder<'_, M> {
    /// The next sample, at `self.times[self.next]`.
    fn record<S: OdeSystem>(&mut self, cv: &mut Cvode<S>, dense: bool) -> Result<(), Error> {
        let ts = self.times[self.next];
        if dense {
            cv.dense_y(ts, self.y_tmp)?;
        } else {
            self.y_tmp.copy_from_slice(cv.y());
        }
        self.model.observe(self.y_tmp, self.u, self.obs);
        let (l, v) = (self.obs[self.axes.length], self.obs[self.axes.velocity]);
        if let Some(k) = self.shortest {
            positive_length(self.model, k, self.obs, ts, self.n)?;
        }
        let log = &mut *self.log;
        log.length = (log.length.0.min(l), log.length.1.max(l));
        log.velocity = (log.velocity.0.min(v), log.velocity.1.max(v));
        log.series.push(ts, self.u, self.n, self.obs);
        self.next += 1;
        Ok(())
    }
}

impl<'a, M: Model + ?Sized> SegmentHooks<Driven<'a, M>> for Recorder<'_, M> {
    fn until(&mut self, cv: &mut Cvode<Driven<'a, M>>, t: f64, dense: bool) -> Result<(), Error> {
        while self.next < self.times.len() && self.times[self.next] <= t {
            self.record(cv, dense)?;
        }
        Ok(())
    }

    fn at_roots(&mut self, cv: &mut Cvode<Driven<'a, M>>, found: &[i32]) -> Result<(), Error> {
        let t_root = cv.t();
        for (k, dir) in found.iter().enumerate() {
            if *dir == 0 {
                continue;
            }
            if self.model.roots()[cv.system().watch.watched[k]].turn {
                let kind = if *dir > 0 {
                    TurnKind::LengtheningStart
                } else {
                    TurnKind::ShorteningStart
                };
                self.model.observe(cv.y(), self.u, self.obs);
                let length = self.obs[self.axes.length];
                if let Some(k) = self.shortest {
                    positive_length(self.model, k, self.obs, t_root, self.n)?;
                }
                let log = &mut *self.log;
                if length.is_finite() {
                    log.length = (log.length.0.min(length), log.length.1.max(length));
                }
                log.turns.push(Turn {
                    t: t_root,
                    kind,
                    length,
                });
            } else {
                self.log.crossings += 1;
            }
        }
        Ok(())
    }

    fn restart(
        &mut self,
        cv: &mut Cvode<Driven<'a, M>>,
        _found: &[i32],
        t_root: f64,
    ) -> Result<(), Error> {
        let y = cv.y().to_vec();
        let q = cv.quadrature()?.to_vec();
        Ok(cv.reinit(t_root, &y, &q)?)
    }

    fn failed(&self, cv: &Cvode<Driven<'a, M>>, e: Error) -> Error {
        failed_at(self.model, cv.y(), self.u, e)
    }
}

/// Plain cycling from `y0` at t = 0 (the start of an on-phase), described by `description`.
pub fn simulate_from<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    description: String,
) -> Result<RunResult, Error> {
    cycle_from(model, settings, y0, description, None, None).map(|(run, _)| run)
}

/// Plain cycling from a predicted steady cycle (a warm start): `y0` its start and
/// `prediction` its P*, both predicted from nearby steady cycles. The prediction stands in
/// for the cycle before the first, so the steady test can pass at the first cycle: its
/// state residual below `steady_tol` and its P* within `steady_tol` (relative) of the
/// predicted one, the test every later cycle meets against its predecessor.
pub fn simulate_predicted<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    prediction: Prediction,
    description: String,
) -> Result<RunResult, Error> {
    cycle_from(model, settings, y0, description, None, Some(prediction)).map(|(run, _)| run)
}

/// A steady cycle's P* predicted from nearby steady cycles: what a warm start's first
/// cycle is compared with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// The predicted P* (W/kg).
    pub p_star: f64,
}

/// Cycling from `y0` as [`simulate_from`], each next cycle starting where `accel` puts it
/// (plain cycling without one): the run, and the start the next cycle would have. With
/// `predicted` (P* of the predicted cycle `y0` starts, see [`simulate_predicted`]) the first
/// cycle is compared with it as later cycles are with their predecessors.
pub(crate) fn cycle_from<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    description: String,
    mut accel: Option<&mut Anderson>,
    predicted: Option<Prediction>,
) -> Result<(RunResult, Vec<f64>), Error> {
    let started = Instant::now();
    let wave = settings.wave;
    let y0 = y0.to_vec();
    let f = wave.frequency;
    let mass = model.muscle_mass();
    let quantities = model.observables();
    let driven = Driven {
        model,
        u: wave.u_max,
        watch: Watch::new(model, settings.watched_roots(model)),
    };
    let cv = Cvode::new(driven, 0.0, &y0, &[0.0], &settings.solver)?;
    let mut run = Run {
        cv,
        model,
        settings,
        obs: vec![0.0; quantities.len()],
        y_tmp: vec![0.0; y0.len()],
        axes: model.work_loop(),
        shortest: model.shortest_length(),
        counts: RootCounts::default(),
    };

    let nsamp = settings.samples_per_cycle;
    let phases: Vec<f64> = (0..nsamp).map(|j| j as f64 / nsamp as f64).collect();

    let mut cycles: Vec<CycleRecord> = Vec::new();
    let mut whole = settings.whole_run.then(|| TimeSeries::new(quantities));
    let mut log = CycleLog {
        turns: vec![],
        crossings: 0,
        length: (f64::INFINITY, f64::NEG_INFINITY),
        velocity: (f64::INFINITY, f64::NEG_INFINITY),
        series: TimeSeries::new(quantities),
    };
    let mut edge_restarts = 0u64;
    let mut steady_cycle = None;
    // The last plain cycle's scaled state change over the solved states (its drift).
    let mut last_drift: Option<Vec<f64>> = None;
    let mut state = y0.clone();
    let exact_start = model.initial_state();

    for n in 0..settings.max_cycles {
        let t_on = wave.time(n, 0.0);
        log.turns.clear();
        log.crossings = 0;
        log.length = (f64::INFINITY, f64::NEG_INFINITY);
        log.velocity = (f64::INFINITY, f64::NEG_INFINITY);
        log.series.clear();
        let times: Vec<f64> = phases.iter().map(|&p| wave.time(n, p)).collect();
        let mut t_start = t_on;
        let mut lo = 0;
        for (i, piece) in wave.pieces(n).iter().enumerate() {
            run.cv.system_mut().u = piece.u;
            if i == 0 {
                // The cycle's start (an on-edge): the work integral restarts from 0.
                if n > 0 {
                    run.cv.reinit(t_on, &state, &[0.0])?;
                    edge_restarts += 1;
                }
            } else {
                // An edge of u inside the cycle: state and work carry on.
                let y = run.cv.y().to_vec();
                let q = run.cv.quadrature()?.to_vec();
                run.cv.reinit(t_start, &y, &q)?;
                edge_restarts += 1;
            }
            let hi = lo + times[lo..].partition_point(|&t| t < piece.t_end);
            run.segment(&mut log, n, piece.t_end, piece.u, &times[lo..hi])?;
            lo = hi;
            t_start = piece.t_end;
        }

        let work = run.cv.quadrature()?[0];
        let end = run.cv.y().to_vec();
        let p_star = f * work / mass;
        let drift = period_change(model, &state, &end);
        let residual = drift.iter().fold(0.0, |m: f64, d| m.max(d.abs()));
        // Plain cycles approach the orbit along the slowest Floquet mode: when this cycle's
        // change repeats a fraction r >= 1/2 of the last one's (its projection on it), the
        // orbit is about residual / (1 - r) away, not residual; with r >= 1 the state drifts
        // and is no orbit however small the residual (a near-neutral mode, multiplier
        // 0.999997 in an active_titin case, moved the state by 4.05e-7 per cycle and
        // passed a steady_tol of 1e-6 with P* 36.84 against its orbit's 11.38). Not below
        // 10 rtol, where the change is the integration's noise, which can repeat by chance.
        let distance = match (&accel, &last_drift) {
            (None, Some(prev)) if residual > 10.0 * settings.solver.rtol => {
                let dot: f64 = drift.iter().zip(prev).map(|(x, y)| x * y).sum();
                let p2: f64 = prev.iter().map(|y| y * y).sum();
                let r = if p2 > 0.0 { dot / p2 } else { 0.0 };
                if r >= 1.0 {
                    f64::INFINITY
                } else if r >= 0.5 {
                    residual / (1.0 - r)
                } else {
                    residual
                }
            }
            _ => residual,
        };
        // The P* this cycle is compared with: its predecessor's, or the prediction's.
        let prev_p_star = cycles
            .last()
            .map(|c| c.p_star)
            .or(predicted.map(|p| p.p_star));
        let p_star_change = match prev_p_star {
            Some(prev) => (p_star - prev).abs() / p_star.abs(),
            None => f64::NAN,
        };
        // P* changes relative to itself, with a floor where P* is rounding: 100 eps of its
        // natural unit f F0 l0 / m_m (else a P* of zero, u_max = 0, never becomes steady).
        let p_floor = 100.0 * f64::EPSILON * f * model.work_scale() / mass;
        // A work below what the quadrature resolves, 100 times its absolute tolerance
        // (atol F0 l0), is zero to the integration, and its relative change is noise: a
        // passive muscle on a prescribed length does no net work, computed as about 20 atol
        // F0 l0 and changing by 1 % per cycle. Two such cycles in a row pass the P* part.
        let w_resolved = 100.0 * settings.solver.quad_atol.first().copied().unwrap_or(0.0);
        let is_steady = distance < settings.steady_tol
            && prev_p_star.is_some_and(|prev_p| {
                if work.abs() <= w_resolved && (prev_p * mass / f).abs() <= w_resolved {
                    return true;
                }
                let mut change = (p_star - prev_p).abs();
                if let (Some(_), Some(prev)) = (accel.as_ref(), cycles.last()) {
                    // Accelerated iterates jump: the change from the previous iterate measures
                    // that iterate's distance, not this one's. With the residual falling by r,
                    // this cycle's P* is about change r / (1 - r) from the orbit's (Aitken's
                    // estimate; the raw change while r >= 1/2).
                    let r = if residual == 0.0 {
                        0.0
                    } else if prev.residual > 0.0 {
                        residual / prev.residual
                    } else {
                        1.0
                    };
                    // (r >= 1/2 includes a residual that grew: r / (1 - r) < 0 there.)
                    change *= if r < 0.5 { r / (1.0 - r) } else { 1.0 };
                } else if let Some(prev) = cycles.last() {
                    // Plain cycles contract by about r per cycle (the ratio of successive P*
                    // changes; the dominant Floquet multiplier's modulus): the P* still to
                    // come is about change r / (1 - r) (Aitken's estimate), more than the
                    // change itself where r > 1/2. A change that grew (r >= 1: not
                    // contracting, or the integration's noise) is taken as it is.
                    let prev_change = (prev.p_star_change * prev.p_star).abs();
                    if prev_change > 0.0 {
                        let r = change / prev_change;
                        if (0.5..1.0).contains(&r) {
                            change *= r / (1.0 - r);
                        }
                    }
                }
                change <= (settings.steady_tol * p_star.abs()).max(p_floor)
            });
        cycles.push(CycleRecord {
            index: n,
            t_start: t_on,
            work,
            p_star,
            residual,
            p_star_change,
            turns: log.turns.clone(),
            crossings: log.crossings,
            state_start: state.clone(),
            state_end: end.clone(),
            length_range: log.length,
            velocity_range: log.velocity,
        });
        if let Some(w) = whole.as_mut() {
            w.append(&log.series);
        }
        last_drift = Some(drift);
        state = match accel.as_deref_mut() {
            Some(a) => a.next(&state, &end),
            None => {
                // A prescribed drive's clock is back at its exact start at every cycle start
                // (t = nT): hold it there, as the accelerated cycles do, so that its phase
                // error (neutral, so it adds up from cycle to cycle) does not move the length
                // against the stimulation and P* with it.
                let mut next = end;
                for &i in model.clock_states() {
                    next[i] = exact_start[i];
                }
                next
            }
        };
        if is_steady && steady_cycle.is_none() {
            steady_cycle = Some(n);
        }
        if steady_cycle.is_some() && n + 1 >= settings.min_cycles {
            break;
        }
    }

    let run = RunResult {
        cycles,
        steady: steady_cycle.is_some(),
        steady_cycle,
        steady_series: log.series,
        whole_run: whole,
        stats: run.cv.stats()?,
        edge_restarts,
        root_restarts: run.counts.restarts,
        lingering_roots: run.counts.lingering,
        initial_state: y0,
        initial_state_description: description,
        shooting: None,
        wall_time_s: started.elapsed().as_secs_f64(),
        axes: run.axes,
        acceleration: None,
    };
    Ok((run, state))
}
