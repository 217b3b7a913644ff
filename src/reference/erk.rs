//! The reference's second, independent integrator: an explicit embedded Runge-Kutta method
//! (ARKODE's published tables, [`crate::ffi::butcher`]) stepped in Rust.
//!
//! It shares with CVODES only the model's right-hand side. Everything that limits CVODES'
//! digits is done differently:
//! - one-step: nothing is carried across an edge or a kink, so a restart costs nothing;
//! - excitation edges (every edge of the schedule, pulses included) and output times are hit
//!   by the step itself (its last step is shortened to land on them): the state there is the
//!   method's own, never an interpolant;
//! - a watched root (curve breakpoint or turn) is located by bisection on the size of the step
//!   that crosses it, each trial a full Runge-Kutta step from the step's start, so the state at
//!   the root is the method's own too, to a few ulp of t;
//! - the work W is a state, in the error test with the others (weights rtol |z| + rtol scale).
//!
//! The periodic orbit is the fixed point of this integrator's period map, found by Newton with
//! a monodromy matrix from CVODES' sensitivities (it only needs to be close: the iteration is
//! then a contraction with rate |I - (M_cv - I)^-1 (M - I)|, about 1e-8), iterated until the
//! scaled residual stops falling (the rounding level).

use crate::error::{Error, NumericalError};
use crate::ffi::butcher::{ButcherTable, Estimator};
use crate::model::Model;
use crate::sim::excitation::SquareWave;
use nalgebra::{DMatrix, DVector};

/// Steps allowed per period map or trajectory (the stiff muscle, eps0 = 0.05, needs about
/// 3,500 per period at 1e-15; a muscle stiff enough to need 500 times that is the multistep
/// methods' problem, and fails with a message rather than running for minutes).
pub const MAX_STEPS: u64 = 2_000_000;

/// An explicit integrator for one model under one excitation.
pub struct Erk<'a, M: Model + ?Sized> {
    model: &'a M,
    table: &'a ButcherTable,
    wave: SquareWave,
    rtol: f64,
    /// Absolute tolerance per component of z = [y, W] (rtol times the natural scale).
    atol: Vec<f64>,
    /// Indices into `model.roots()` that are located.
    watched: Vec<usize>,
    n: usize,
    /// The error weights, once: b - d for an embedded pair, e5 for DOP853.
    err: Vec<f64>,
    /// DOP853's order-3 error weights (Hairer's combined estimate); None for a plain pair.
    err3: Option<Vec<f64>>,
    k: Vec<Vec<f64>>,
    tmp: Vec<f64>,
    /// The last step's increment h sum b_i k_i.
    delta: Vec<f64>,
    /// Compensation of the state's running sum (Kahan): what rounding dropped from z.
    comp: Vec<f64>,
    /// The sum of |increment of W| over the accepted steps of the current cycle: the gross
    /// work (the integral of |power| where the power keeps its sign within each step), the
    /// scale of W's rounding.
    gross: f64,
    g: Vec<f64>,
    /// Steps taken (accepted and rejected) and right-hand side evaluations.
    pub steps: u64,
    /// Right-hand side evaluations.
    pub rhs_evals: u64,
    /// Roots located.
    pub roots: u64,
}

fn failed(t: f64, reason: String) -> Error {
    NumericalError::ErkFailed { t, reason }.into()
}

impl<'a, M: Model + ?Sized> Erk<'a, M> {
    /// The integrator at tolerance `rtol`, locating the roots `watched` (indices into
    /// `model.roots()`).
    pub fn new(
        model: &'a M,
        table: &'a ButcherTable,
        wave: SquareWave,
        rtol: f64,
        watched: Vec<usize>,
    ) -> Self {
        let n = model.states().len();
        let mut atol: Vec<f64> = model.states().iter().map(|s| rtol * s.scale).collect();
        atol.push(rtol * model.work_scale());
        let s = table.b.len();
        let (err, err3) = match &table.estimator {
            Estimator::Embedded => (
                table.b.iter().zip(&table.d).map(|(b, d)| b - d).collect(),
                None,
            ),
            Estimator::Dop853 { e5, e3 } => (e5.clone(), Some(e3.clone())),
        };
        Erk {
            model,
            table,
            wave,
            rtol,
            atol,
            g: vec![0.0; model.roots().len()],
            watched,
            n,
            err,
            err3,
            k: vec![vec![0.0; n + 1]; s],
            tmp: vec![0.0; n + 1],
            delta: vec![0.0; n + 1],
            comp: vec![0.0; n + 1],
            gross: 0.0,
            steps: 0,
            rhs_evals: 0,
            roots: 0,
        }
    }

    fn f(&mut self, z: &[f64], u: f64, out: &mut [f64]) {
        let n = self.n;
        self.model.rhs(&z[..n], u, &mut out[..n]);
        out[n] = self.model.power(&z[..n], u);
        self.rhs_evals += 1;
    }

    /// One step of size h from z under u: the new state into `out`, and the scaled
    /// (weighted RMS) error estimate.
    fn step(&mut self, z: &[f64], u: f64, h: f64, out: &mut [f64]) -> f64 {
        let s = self.table.b.len();
        let m = self.n + 1;
        let mut k = std::mem::take(&mut self.k);
        let mut tmp = std::mem::take(&mut self.tmp);
        for i in 0..s {
            for c in 0..m {
                let mut acc = 0.0;
                for (j, a) in self.table.a[i].iter().enumerate() {
                    acc += a * k[j][c];
                }
                tmp[c] = z[c] + h * acc;
            }
            let (_, rest) = k.split_at_mut(i);
            self.f(&tmp, u, &mut rest[0]);
        }
        // Sums of squares of the scaled error estimates (the second only for DOP853).
        let (mut err2, mut err3) = (0.0, 0.0);
        for c in 0..m {
            let acc: f64 = self.table.b.iter().zip(&k).map(|(b, ki)| b * ki[c]).sum();
            self.delta[c] = h * acc;
            out[c] = z[c] + h * acc;
            let w = self.rtol * z[c].abs().max(out[c].abs()) + self.atol[c];
            let weighted =
                |e: &[f64]| h * e.iter().zip(&k).map(|(e, ki)| e * ki[c]).sum::<f64>() / w;
            err2 += weighted(&self.err).powi(2);
            if let Some(e3) = &self.err3 {
                err3 += weighted(e3).powi(2);
            }
        }
        self.k = k;
        self.tmp = tmp;
        match self.err3 {
            None => (err2 / m as f64).sqrt(),
            // Hairer's combination: err5^2 / sqrt(err5^2 + 0.01 err3^2), as an RMS.
            Some(_) if err2 == 0.0 => 0.0,
            Some(_) => err2 / ((err2 + 0.01 * err3) * m as f64).sqrt(),
        }
    }

    /// Accepts the last step: z += delta with compensated (Kahan) summation, so that the
    /// rounding of thousands of small increments does not accumulate in z (it does in W, a
    /// small difference of large positive and negative works on a stiff muscle).
    fn accept(&mut self, z: &mut [f64]) {
        self.gross += self.delta[self.n].abs();
        for ((zc, dc), cc) in z.iter_mut().zip(&self.delta).zip(self.comp.iter_mut()) {
            let d = dc - *cc;
            let s = *zc + d;
            *cc = (s - *zc) - d;
            *zc = s;
        }
    }

    fn roots_at(&mut self, z: &[f64]) -> Vec<f64> {
        self.model.eval_roots(&z[..self.n], &mut self.g);
        self.watched.iter().map(|&i| self.g[i]).collect()
    }

    /// Integrates z over `span` = (t0, t1) under u (one smooth segment), recording the state
    /// exactly at each of `times` (sorted, in [t0, t1)) into `out`. `h` is the step size to
    /// try first; returns the size to try next.
    fn segment(
        &mut self,
        z: &mut [f64],
        (t0, t1): (f64, f64),
        u: f64,
        mut h: f64,
        times: &[f64],
        out: &mut Vec<Vec<f64>>,
    ) -> Result<f64, Error> {
        let m = self.n + 1;
        let mut t = t0;
        let mut next = 0;
        let mut znew = vec![0.0; m];
        let mut sign: Vec<f64> = self.roots_at(z).iter().map(|g| g.signum()).collect();
        // The exponent of the step-size controller: the embedded order + 1.
        let expo = 1.0 / (self.table.p.min(self.table.q) as f64 + 1.0);
        let mut rejected = false;
        let mut nonfinite = 0u32;
        while t < t1 {
            while next < times.len() && times[next] <= t {
                out.push(z.to_vec());
                next += 1;
            }
            // The next target: an output time or the segment's end, landed on exactly.
            let target = times.get(next).copied().unwrap_or(t1).min(t1);
            let mut land = false;
            let mut hs = h;
            if t + hs >= target || target - (t + hs) < 1e-3 * hs {
                hs = target - t;
                land = true;
            }
            if self.steps >= MAX_STEPS {
                return Err(failed(
                    t,
                    format!("{MAX_STEPS} steps without reaching {t1}"),
                ));
            }
            self.steps += 1;
            let err = self.step(z, u, hs, &mut znew);
            if !err.is_finite() {
                // A trial step too long for the model's domain (a stage outside it gives a
                // non-finite derivative): shorter, as CVODES does with a recoverable failure,
                // up to 30 times in a row (0.2^30 of the step) before it counts as a failure.
                nonfinite += 1;
                if nonfinite > 30 {
                    return Err(failed(t, "the step's error estimate is not finite".into()));
                }
                h = 0.2 * hs;
                rejected = true;
                continue;
            }
            nonfinite = 0;
            if err > 1.0 {
                h = hs * (0.9 * err.powf(-expo)).clamp(0.2, 1.0);
                rejected = true;
                if h <= 4.0 * f64::EPSILON * t.abs().max(1e-300) {
                    return Err(failed(
                        t,
                        format!("step size {h:e} below the rounding of t"),
                    ));
                }
                continue;
            }
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-expo)).clamp(0.2, 5.0)
            };
            let h_next = hs * if rejected { grow.min(1.0) } else { grow };
            rejected = false;
            // A watched function that changed sign in the step: bisect on the step size, each
            // trial a full step from t, for the earliest crossing.
            let g1 = self.roots_at(&znew);
            let crossed: Vec<usize> = (0..g1.len())
                .filter(|&i| sign[i] != 0.0 && g1[i] * sign[i] < 0.0)
                .collect();
            if !crossed.is_empty() {
                let (mut lo, mut hi) = (0.0, hs);
                let tol = 4.0 * f64::EPSILON * t.abs().max(hs);
                let mut ztry = vec![0.0; m];
                while hi - lo > tol {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    self.step(z, u, mid, &mut ztry);
                    let g = self.roots_at(&ztry);
                    if crossed.iter().any(|&i| g[i] * sign[i] < 0.0) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                // Land just past the crossing (the side with the new sign).
                self.step(z, u, hi, &mut znew);
                self.accept(z);
                let g = self.roots_at(z);
                for i in 0..g.len() {
                    if g[i] * sign[i] < 0.0 {
                        sign[i] = -sign[i];
                        self.roots += 1;
                    } else if sign[i] == 0.0 {
                        sign[i] = g[i].signum();
                    }
                }
                t += hi;
                h = hs.min(h_next);
                continue;
            }
            for i in 0..g1.len() {
                if g1[i] != 0.0 {
                    sign[i] = g1[i].signum();
                }
            }
            t = if land { target } else { t + hs };
            self.accept(z);
            if land && target < t1 {
                // Keep the step the controller wanted, not the shortened one.
                h = h.max(h_next);
            } else {
                h = h_next;
            }
        }
        while next < times.len() && times[next] < t1 {
            out.push(z.to_vec());
            next += 1;
        }
        Ok(h)
    }

    /// z = [y, W] from `y0` at t = 0 (the start of an on-phase, W = 0) through the cycles,
    /// recording each of `times` (sorted, >= 0); stops at the end of the cycle holding the last
    /// time, or of cycle `cycles - 1`, whichever is later. Returns the state and W of the
    /// last cycle (W restarts from 0 at every cycle), and the recorded states.
    pub fn run(
        &mut self,
        y0: &[f64],
        cycles: u32,
        times: &[f64],
    ) -> Result<(Vec<f64>, Vec<Vec<f64>>), Error> {
        let mut z = y0.to_vec();
        z.push(0.0);
        self.comp.iter_mut().for_each(|c| *c = 0.0);
        let mut out = Vec::with_capacity(times.len());
        let t_last = times.last().copied().unwrap_or(0.0);
        // A first step the controller corrects at once (rejections are cheap).
        let mut h = 1e-4 * self.wave.period();
        let mut c = 0u32;
        loop {
            let t_on = self.wave.time(c, 0.0);
            z[self.n] = 0.0;
            self.comp[self.n] = 0.0;
            self.gross = 0.0;
            let mut t_start = t_on;
            for piece in self.wave.pieces(c) {
                let lo = times.partition_point(|&t| t < t_start);
                let hi = times.partition_point(|&t| t < piece.t_end);
                h = self.segment(
                    &mut z,
                    (t_start, piece.t_end),
                    piece.u,
                    h,
                    &times[lo..hi],
                    &mut out,
                )?;
                t_start = piece.t_end;
            }
            c += 1;
            if c >= cycles && t_start > t_last {
                break;
            }
        }
        for o in out.iter_mut() {
            o.truncate(self.n);
        }
        Ok((z, out))
    }

    /// The period map: y(T) and W over the period from y0.
    pub fn period(&mut self, y0: &[f64]) -> Result<(Vec<f64>, f64), Error> {
        let (z, _) = self.run(y0, 1, &[])?;
        Ok((z[..self.n].to_vec(), z[self.n]))
    }

    /// The gross work (J) of the last cycle integrated: the sum of |W's increment| over its
    /// steps.
    pub fn gross_work(&self) -> f64 {
        self.gross
    }
}

/// The periodic orbit of an [`Erk`] integrator.
#[derive(Clone, Debug)]
pub struct ErkOrbit {
    /// State at the cycle start.
    pub state: Vec<f64>,
    /// W of the cycle from `state` (J).
    pub work: f64,
    /// The gross work of that cycle (J), [`Erk::gross_work`].
    pub gross_work: f64,
    /// Scaled residual |y(T) - y(0)| of each iterate.
    pub residuals: Vec<f64>,
    /// Periods integrated.
    pub periods: u32,
}

/// Newton on y0 -> y(T) - y0 = 0 for `erk`'s period map from `y_start`, with the fixed
/// approximate monodromy matrix `monodromy` (CVODES', close enough for a fast contraction).
/// Stops when the scaled residual is below 1e-15 or has stopped falling (at most 8 periods);
/// the orbit is the iterate of the smallest residual.
pub fn erk_orbit<M: Model + ?Sized>(
    erk: &mut Erk<'_, M>,
    y_start: &[f64],
    monodromy: &DMatrix<f64>,
) -> Result<ErkOrbit, Error> {
    let model = erk.model;
    let free = model.solved_states();
    let scales: Vec<f64> = model.states().iter().map(|s| s.scale).collect();
    let a = DMatrix::from_fn(free.len(), free.len(), |i, j| {
        monodromy[(free[i], free[j])] - if i == j { 1.0 } else { 0.0 }
    });
    let lu = a.lu();
    let mut y = y_start.to_vec();
    let mut best: Option<(f64, Vec<f64>, f64, f64)> = None;
    let mut residuals = Vec::new();
    for _ in 0..8 {
        let (y_end, work) = erk.period(&y)?;
        let r: Vec<f64> = y_end.iter().zip(&y).map(|(e, s)| e - s).collect();
        let norm = free
            .iter()
            .map(|&i| (r[i] / scales[i]).abs())
            .fold(0.0, f64::max);
        residuals.push(norm);
        if !norm.is_finite() {
            return Err(failed(
                0.0,
                "the period map's residual is not finite".into(),
            ));
        }
        let improved = best.as_ref().is_none_or(|b| norm < 0.5 * b.0);
        if best.as_ref().is_none_or(|b| norm < b.0) {
            best = Some((norm, y.clone(), work, erk.gross_work()));
        }
        if norm < 1e-15 || !improved {
            break;
        }
        let rf = DVector::from_fn(free.len(), |i, _| -r[free[i]]);
        let Some(dy) = lu.solve(&rf) else {
            return Err(NumericalError::SingularMonodromy.into());
        };
        for (k, &i) in free.iter().enumerate() {
            y[i] += dy[k];
        }
    }
    let (_, state, work, gross_work) = best.expect("at least one period");
    Ok(ErkOrbit {
        state,
        work,
        gross_work,
        periods: residuals.len() as u32,
        residuals,
    })
}
