//! Polishing an optimum of P* with its exact gradient: projected BFGS with bounds.
//!
//! Meant to follow a global search (which gets near the optimum but converges slowly at the
//! end): from a starting configuration, maximise P* over a subset of the gradient's parameters inside
//! box bounds. Each evaluation finds the periodic orbit by Newton shooting (from the previous
//! orbit) and the gradient by forward sensitivities ([`gradient`]), so one iteration costs a
//! few periods. Variables at a bound whose gradient pushes outward are held there.

use crate::config::LoadedConfig;
use crate::error::{Error, Origin};
use crate::model::Param;
use crate::sim::gradient::gradient;
use crate::sim::period_map::gradient_params;
use crate::sim::shooting::shoot_warm;
use nalgebra::{DMatrix, DVector};

/// Why the polish stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PolishOutcome {
    /// The scaled projected gradient fell below the tolerance.
    Converged,
    /// The line search found no increase of P* (at the resolution of the solver).
    LineSearchFailed,
    /// The iteration limit was reached.
    MaxIterations,
}

impl std::fmt::Display for PolishOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PolishOutcome::Converged => "converged",
            PolishOutcome::LineSearchFailed => {
                "the line search found no increase of P* (at the resolution of the solver)"
            }
            PolishOutcome::MaxIterations => "no convergence within the iteration limit",
        })
    }
}

/// Result of [`polish`].
#[derive(Clone, Debug, serde::Serialize)]
pub struct PolishResult {
    /// The polished parameters.
    pub params: Vec<Param>,
    /// Their values at the start (clamped into the bounds).
    pub start: Vec<f64>,
    /// P* at the start (W kg-1).
    pub p_star_start: f64,
    /// Their values at the end.
    pub theta: Vec<f64>,
    /// P* at the end (W kg-1).
    pub p_star: f64,
    /// dP*/dtheta at `theta`.
    pub gradient: Vec<f64>,
    /// max_i |projected dP*/dtheta_i| * max(|theta_i|, 0.1) / |P*|.
    pub scaled_gradient: f64,
    /// Iterations done.
    pub iterations: u32,
    /// P* and gradient evaluations (each a Newton shooting and a sensitivity period).
    pub evaluations: u32,
    /// Why it stopped.
    pub outcome: PolishOutcome,
}

struct Evaluator<'a> {
    base: &'a LoadedConfig,
    params: Vec<Param>,
    idx: Vec<usize>,
    y_guess: Vec<f64>,
    evaluations: u32,
}

impl Evaluator<'_> {
    /// P* and its gradient (over the chosen parameters) at theta.
    fn eval(&mut self, theta: &[f64]) -> Result<(f64, Vec<f64>), Error> {
        let values: Vec<(Param, f64)> = self
            .params
            .iter()
            .copied()
            .zip(theta.iter().copied())
            .collect();
        let lc = self.base.with_values(&values)?;
        let model = lc.build_model()?;
        let settings = lc.settings(&*model);
        self.evaluations += 1;
        let sh = shoot_warm(
            &*model,
            &settings,
            &self.y_guess,
            &format!(" at theta = {theta:?}"),
        )?;
        self.y_guess = sh.state.clone();
        let g = gradient(&*model, &settings, &sh.state, &lc.param_sens(&*model))?;
        Ok((g.p_star, self.idx.iter().map(|&i| g.d_p_star[i]).collect()))
    }
}

/// Maximises P* over `params` (a subset of the model's [`gradient_params`]) within `bounds`,
/// from the values in `base`. Stops when the scaled projected gradient is below `gtol`, or
/// after `max_iter` iterations.
pub fn polish(
    base: &LoadedConfig,
    params: &[Param],
    bounds: &[(f64, f64)],
    max_iter: u32,
    gtol: f64,
) -> Result<PolishResult, Error> {
    let bad = |m: String| Error::config(Origin::Flag("(polish)".into()), None, m);
    if params.len() != bounds.len() || params.is_empty() {
        return Err(bad("give one (lo, hi) bound per parameter".into()));
    }
    let model0 = base.build_model()?;
    let all = gradient_params(&*model0, &base.settings(&*model0).wave);
    let mut idx = Vec::new();
    for p in params {
        let i = all.iter().position(|q| q == p).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|q| q.name).collect();
            bad(format!("unknown parameter {} (one of {names:?})", p.name))
        })?;
        if *p == crate::model::oscillator::F_D && base.config.oscillator.retune {
            return Err(bad(
                "f_d is f with oscillator.retune = true; polish f instead".into(),
            ));
        }
        idx.push(i);
    }
    let k = params.len();
    let clamp = |x: &mut DVector<f64>| {
        for i in 0..k {
            x[i] = x[i].clamp(bounds[i].0, bounds[i].1);
        }
    };
    let mut x = DVector::from_iterator(
        k,
        params
            .iter()
            .map(|p| base.get(p).expect("a gradient parameter is declared")),
    );
    clamp(&mut x);
    let start: Vec<f64> = x.iter().copied().collect();
    let mut ev = Evaluator {
        base,
        params: params.to_vec(),
        idx,
        y_guess: model0.initial_state(),
        evaluations: 0,
    };
    let scale = |x: &DVector<f64>| DVector::from_iterator(k, x.iter().map(|v| v.abs().max(0.1)));
    // Minimise f = -P*.
    let (p0, g0) = ev.eval(x.as_slice())?;
    let mut f = -p0;
    let mut g = -DVector::from_vec(g0);
    let projected = |x: &DVector<f64>, g: &DVector<f64>| {
        DVector::from_iterator(
            k,
            (0..k).map(|i| {
                let at_lo = x[i] <= bounds[i].0 && g[i] > 0.0;
                let at_hi = x[i] >= bounds[i].1 && g[i] < 0.0;
                if at_lo || at_hi {
                    0.0
                } else {
                    g[i]
                }
            }),
        )
    };
    let sg = |x: &DVector<f64>, g: &DVector<f64>, f: f64| {
        let pg = projected(x, g);
        let s = scale(x);
        (0..k).map(|i| (pg[i] * s[i]).abs()).fold(0.0, f64::max) / f.abs().max(1e-300)
    };
    // Initial (and reset) inverse Hessian: a first step along the gradient g of about 1% of
    // each parameter's scale.
    let initial_h = |x: &DVector<f64>, g: &DVector<f64>| {
        let s = scale(x);
        let gmax = (0..k)
            .map(|i| (g[i] * s[i]).abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        DMatrix::from_diagonal(&s.map(|v| 0.01 * v * v / gmax))
    };
    let mut h = initial_h(&x, &g);
    let mut iterations = 0;
    let mut outcome = None;
    let mut active_prev: Vec<bool> = vec![false; k];
    while iterations < max_iter {
        if sg(&x, &g, f) < gtol {
            outcome = Some(PolishOutcome::Converged);
            break;
        }
        iterations += 1;
        let pg = projected(&x, &g);
        // The active set: variables held at a bound (their projected gradient is zero there).
        let active: Vec<bool> = (0..k)
            .map(|i| pg[i] == 0.0 && (x[i] <= bounds[i].0 || x[i] >= bounds[i].1))
            .collect();
        if active != active_prev {
            // The free subspace changed: the curvature learnt so far mixes in held variables.
            h = initial_h(&x, &pg);
            active_prev = active.clone();
        }
        let mut hf = h.clone();
        for (i, &held) in active.iter().enumerate() {
            if held {
                hf.row_mut(i).fill(0.0);
                hf.column_mut(i).fill(0.0);
            }
        }
        let mut d = -(&hf * &pg);
        if d.dot(&pg) >= 0.0 {
            // Not a descent direction: restart from steepest descent.
            h = initial_h(&x, &pg);
            d = -(&h * &pg);
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..20 {
            let mut xn = &x + alpha * &d;
            clamp(&mut xn);
            let step = &xn - &x;
            if step.norm() == 0.0 {
                break;
            }
            let (pn, gn) = ev.eval(xn.as_slice())?;
            let fn_ = -pn;
            if fn_ <= f + 1e-4 * g.dot(&step) {
                accepted = Some((xn, fn_, -DVector::from_vec(gn)));
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, fn_, gn)) = accepted else {
            outcome = Some(PolishOutcome::LineSearchFailed);
            break;
        };
        let s = &xn - &x;
        let mut y = &gn - &g;
        for i in 0..k {
            if active_prev[i] {
                y[i] = 0.0;
            }
        }
        let sy = s.dot(&y);
        if sy > 1e-300 {
            let rho = 1.0 / sy;
            let i = DMatrix::<f64>::identity(k, k);
            let a = &i - rho * &s * y.transpose();
            let b = &i - rho * &y * s.transpose();
            h = &a * &h * &b + rho * &s * s.transpose();
        }
        x = xn;
        f = fn_;
        g = gn;
    }
    let outcome = outcome.unwrap_or(if sg(&x, &g, f) < gtol {
        PolishOutcome::Converged
    } else {
        PolishOutcome::MaxIterations
    });
    Ok(PolishResult {
        params: params.to_vec(),
        start,
        p_star_start: p0,
        theta: x.iter().copied().collect(),
        p_star: -f,
        gradient: g.iter().map(|v| -v).collect(),
        scaled_gradient: sg(&x, &g, f),
        iterations,
        evaluations: ev.evaluations,
        outcome,
    })
}
