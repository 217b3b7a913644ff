//! Polishing an optimum of P* with its exact gradient: projected BFGS with bounds.
//!
//! Meant to follow a global search (which gets near the optimum but converges slowly at the
//! end): from a starting configuration, maximise P* over a subset of [`GRADIENT_PARAMS`] inside
//! box bounds. Each evaluation finds the periodic orbit by Newton shooting (from the previous
//! orbit) and the gradient by forward sensitivities ([`gradient`]), so one iteration costs a
//! few periods. Variables at a bound whose gradient pushes outward are held there.

use crate::config::LoadedConfig;
use crate::error::Error;
use crate::model::Model;
use crate::sim::gradient::gradient;
use crate::sim::period_map::{ParamSens, GRADIENT_PARAMS};
use crate::sim::shooting::{shoot, ShootingOptions};
use nalgebra::{DMatrix, DVector};

/// The config key of a gradient parameter.
pub fn config_key(param: &str) -> Option<&'static str> {
    Some(match param {
        "c1" => "oscillator.c1",
        "c2" => "oscillator.c2",
        "c3" => "oscillator.c3",
        "f_d" => "oscillator.f_d",
        "D" => "excitation.duty",
        "u_max" => "excitation.u_max",
        "f" => "excitation.frequency",
        _ => return None,
    })
}

/// Result of [`polish`].
#[derive(Clone, Debug, serde::Serialize)]
pub struct PolishResult {
    pub names: Vec<String>,
    pub start: Vec<f64>,
    pub p_star_start: f64,
    pub theta: Vec<f64>,
    pub p_star: f64,
    /// dP*/dtheta at `theta`.
    pub gradient: Vec<f64>,
    /// max_i |projected dP*/dtheta_i| * max(|theta_i|, 0.1) / |P*|.
    pub scaled_gradient: f64,
    pub iterations: u32,
    pub evaluations: u32,
    pub converged: bool,
    pub message: String,
}

struct Evaluator<'a> {
    base: &'a LoadedConfig,
    names: Vec<String>,
    idx: Vec<usize>,
    y_guess: Vec<f64>,
    evaluations: u32,
}

impl Evaluator<'_> {
    /// P* and its gradient (over the chosen parameters) at theta.
    fn eval(&mut self, theta: &[f64]) -> Result<(f64, Vec<f64>), Error> {
        let mut sets = self.base.overrides.clone();
        for (n, v) in self.names.iter().zip(theta) {
            sets.push(format!("{}={v:e}", config_key(n).expect("checked")));
        }
        let lc = LoadedConfig::from_text(&self.base.source_text, &self.base.source_name, &sets)?;
        let model = lc.build_model()?;
        let settings = lc.settings(&model);
        self.evaluations += 1;
        let mut sh = shoot(
            &model,
            &settings,
            &self.y_guess,
            &ShootingOptions::new(settings.steady_tol),
        );
        if !sh.converged {
            sh = shoot(
                &model,
                &settings,
                &model.initial_state(),
                &ShootingOptions::new(settings.steady_tol),
            );
        }
        if !sh.converged {
            return Err(Error::Config {
                file: "(polish)".into(),
                message: format!("no periodic orbit at theta = {theta:?}: {}", sh.message),
            });
        }
        self.y_guess = sh.state.clone();
        let g = gradient(
            &model,
            &settings,
            &sh.state,
            ParamSens {
                retune: lc.config.oscillator.retune,
            },
        )?;
        Ok((g.p_star, self.idx.iter().map(|&i| g.d_p_star[i]).collect()))
    }
}

/// Maximises P* over `names` (a subset of [`GRADIENT_PARAMS`]) within `bounds`, from the values
/// in `base`. Stops when the scaled projected gradient is below `gtol`, or after `max_iter`
/// iterations.
pub fn polish(
    base: &LoadedConfig,
    names: &[&str],
    bounds: &[(f64, f64)],
    max_iter: u32,
    gtol: f64,
) -> Result<PolishResult, Error> {
    let bad = |m: String| Error::Config {
        file: "(polish)".into(),
        message: m,
    };
    if names.len() != bounds.len() || names.is_empty() {
        return Err(bad("give one (lo, hi) bound per parameter".into()));
    }
    let mut idx = Vec::new();
    for n in names {
        let i = GRADIENT_PARAMS.iter().position(|p| p == n).ok_or_else(|| {
            bad(format!(
                "unknown parameter {n} (one of {GRADIENT_PARAMS:?})"
            ))
        })?;
        if *n == "f_d" && base.config.oscillator.retune {
            return Err(bad(
                "f_d is f with oscillator.retune = true; polish f instead".into(),
            ));
        }
        idx.push(i);
    }
    let c = &base.config;
    let value = |n: &str| match n {
        "c1" => c.oscillator.c1,
        "c2" => c.oscillator.c2,
        "c3" => c.oscillator.c3,
        "f_d" => base.f_d(),
        "D" => c.excitation.duty,
        "u_max" => c.excitation.u_max,
        _ => c.excitation.frequency,
    };
    let k = names.len();
    let clamp = |x: &mut DVector<f64>| {
        for i in 0..k {
            x[i] = x[i].clamp(bounds[i].0, bounds[i].1);
        }
    };
    let mut x = DVector::from_iterator(k, names.iter().map(|n| value(n)));
    clamp(&mut x);
    let start: Vec<f64> = x.iter().copied().collect();
    let model0 = base.build_model()?;
    let mut ev = Evaluator {
        base,
        names: names.iter().map(|s| s.to_string()).collect(),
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
    let mut message = String::new();
    let mut converged = false;
    let mut active_prev: Vec<bool> = vec![false; k];
    while iterations < max_iter {
        if sg(&x, &g, f) < gtol {
            converged = true;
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
        for i in 0..k {
            if active[i] {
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
            message =
                "the line search found no increase of P* (at the resolution of the solver)".into();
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
    if !converged && message.is_empty() {
        if sg(&x, &g, f) < gtol {
            converged = true;
        } else {
            message = format!("no convergence in {max_iter} iterations");
        }
    }
    Ok(PolishResult {
        names: names.iter().map(|s| s.to_string()).collect(),
        start,
        p_star_start: p0,
        theta: x.iter().copied().collect(),
        p_star: -f,
        gradient: g.iter().map(|v| -v).collect(),
        scaled_gradient: sg(&x, &g, f),
        iterations,
        evaluations: ev.evaluations,
        converged,
        message,
    })
}
