//! Bounded global maximisation by CMA-ES (the `cmaes` crate), shared by curve fitting and the
//! oscillator optimisation.
//!
//! The search runs in the unit cube, mapped linearly onto the bounds. A candidate outside the
//! cube is evaluated at its projection onto the cube, and the squared distance is added as a
//! penalty. The objective is therefore never evaluated out of bounds, and the optimum lies
//! inside them.

use cmaes::{CMAESOptions, DVector};
use std::sync::Mutex;

/// One bounded parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The parameter's name.
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound (> lo).
    pub hi: f64,
}

/// The result of a maximisation.
#[derive(Clone, Debug)]
pub struct Maximum {
    /// The best point found, inside the bounds (coordinates within 1e-6 of the range from a
    /// bound put on it when that is no worse).
    pub x: Vec<f64>,
    /// f at `x`.
    pub value: f64,
    /// Evaluations of f.
    pub evaluations: usize,
    /// Best value so far after each generation.
    pub history: Vec<(usize, f64)>,
    /// Why CMA-ES stopped (the evaluation limit, or one of its convergence tests).
    pub stopped: Vec<cmaes::TerminationReason>,
}

fn project(z: &DVector<f64>) -> (Vec<f64>, f64) {
    let mut penalty = 0.0;
    let zc = z
        .iter()
        .map(|&v| {
            let c = v.clamp(0.0, 1.0);
            penalty += (v - c) * (v - c);
            c
        })
        .collect();
    (zc, penalty)
}

/// `x` in the unit cube of `bounds` (0 at lo, 1 at hi): the coordinates the search runs in.
pub fn to_unit(x: &[f64], bounds: &[Bound]) -> Vec<f64> {
    x.iter()
        .zip(bounds)
        .map(|(v, b)| (v - b.lo) / (b.hi - b.lo))
        .collect()
}

fn to_bounds(z: &[f64], bounds: &[Bound]) -> Vec<f64> {
    z.iter()
        .zip(bounds)
        .map(|(v, b)| b.lo + v * (b.hi - b.lo))
        .collect()
}

/// The bound (0 or 1) that a unit-cube coordinate `u` is within 1e-6 of, if any.
fn near_bound(u: f64) -> Option<f64> {
    if u < 1e-6 {
        Some(0.0)
    } else if u > 1.0 - 1e-6 {
        Some(1.0)
    } else {
        None
    }
}

/// `z` (in the unit cube of the bounds) with every coordinate within 1e-6 of a bound put on
/// it, or None when none is that close.
fn snap_to_bounds(z: &[f64]) -> Option<Vec<f64>> {
    let snapped: Vec<f64> = z.iter().map(|&v| near_bound(v).unwrap_or(v)).collect();
    (snapped != z).then_some(snapped)
}

/// `x` (in the bounds' own coordinates) with every coordinate within 1e-6 of the range from
/// a bound put on it (the others kept to the bit), or None when none is that close.
pub fn snap_into(x: &[f64], bounds: &[Bound]) -> Option<Vec<f64>> {
    let snapped: Vec<f64> = x
        .iter()
        .zip(bounds)
        .zip(to_unit(x, bounds))
        .map(|((&v, b), u)| match near_bound(u) {
            Some(0.0) => b.lo,
            Some(_) => b.hi,
            None => v,
        })
        .collect();
    (snapped != x).then_some(snapped)
}

/// Maximises `f` over the box `bounds` from `start` (inside the box). `scale` sets the size of
/// a penalty unit (about the spread of f expected). With `parallel`, each generation is
/// evaluated on the rayon pool. `on_generation` sees (evaluations, best so far).
// Every argument is an independent setting of the search; a struct would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn maximize<F>(
    f: F,
    bounds: &[Bound],
    start: &[f64],
    seed: u64,
    max_evals: usize,
    scale: f64,
    parallel: bool,
    on_generation: &(dyn Fn(usize, f64) + Sync),
) -> Maximum
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    let z0 = to_unit(start, bounds);
    let best = Mutex::new((f64::NEG_INFINITY, z0.clone(), 0usize));
    // CMA-ES minimises; failures (NaN) count as very bad rather than stopping the search.
    let objective = |z: &DVector<f64>| {
        let (zc, penalty) = project(z);
        let raw = f(&to_bounds(&zc, bounds));
        let v = if raw.is_finite() { raw } else { -1e30 };
        let mut b = best.lock().unwrap();
        b.2 += 1;
        // Only a real value can be the best (a failure's stand-in -1e30 is not a P*).
        if penalty == 0.0 && raw.is_finite() && v > b.0 {
            *b = (v, zc, b.2);
        }
        -(v - scale * 1e3 * penalty)
    };
    let mut history = Vec::new();
    let mut state = CMAESOptions::new(z0, 0.25)
        .seed(seed)
        .max_function_evals(max_evals)
        .tol_fun(1e-14 * scale.max(1e-300))
        .tol_x(1e-12)
        .build(objective)
        .expect("valid CMA-ES options");
    let stopped = loop {
        let done = if parallel {
            state.next_parallel()
        } else {
            state.next()
        };
        let (v, _, n) = best.lock().unwrap().clone();
        history.push((n, v));
        on_generation(n, v);
        if let Some(t) = done {
            break t.reasons;
        }
    };
    drop(state);
    let (mut value, mut z, mut evaluations) = best.into_inner().unwrap();
    // An optimum on a bound is reported as exactly there, when that is no worse.
    if let Some(snapped) = snap_to_bounds(&z) {
        let v = f(&to_bounds(&snapped, bounds));
        evaluations += 1;
        if v >= value {
            (value, z) = (v, snapped);
        }
    }
    Maximum {
        x: to_bounds(&z, bounds),
        value,
        evaluations,
        history,
        stopped,
    }
}
