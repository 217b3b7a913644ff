//! Anderson acceleration of the cycle map y0 -> y(T) (Walker & Ni 2011, "Anderson acceleration
//! for fixed-point iterations", SIAM J. Numer. Anal. 49(4), type II with the least-squares
//! form): the state at cycle start is small, so the last few cycles' residuals give a secant
//! model of the map that plain cycling ignores.
//!
//! Each cycle maps x_k to g_k = P(x_k), residual f_k = g_k - x_k (both scaled by the states'
//! natural scales). With the differences of the last `m` pairs as the columns of dF and dG,
//! gamma = argmin |f_k - dF gamma| and x_{k+1} = g_k - dG gamma; with no history it is
//! plain cycling, x_{k+1} = g_k. Safeguards: the history is dropped, and the step is plain
//! cycling, when a residual grows (the secant model misled the iterate) and while the
//! residual is above one natural scale (the transient from rest, where the map is far from
//! linear). Clock states (a prescribed drive's phase) are held at their exact values.

use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;

/// A pair enters the history only when both its residuals (scaled 2-norm) are below this:
/// a state change of a whole natural scale per cycle is far from the linear regime a secant
/// model describes (the transient from rest).
const LINEAR_REGIME: f64 = 1.0;

/// The accelerator's state between cycles.
#[derive(Clone, Debug)]
pub struct Anderson {
    /// Pairs kept (the least-squares problem has at most this many columns).
    memory: usize,
    scales: Vec<f64>,
    /// State components not accelerated: held at their values in `anchor`.
    held: Vec<usize>,
    /// The exact values of the held components at every cycle start.
    anchor: Vec<f64>,
    /// The last (g, f), scaled.
    last: Option<(DVector<f64>, DVector<f64>)>,
    df: VecDeque<DVector<f64>>,
    dg: VecDeque<DVector<f64>>,
    /// Steps where the history was dropped because the residual grew.
    restarts: u32,
}

impl Anderson {
    /// An accelerator for states of the given natural scales, keeping `memory` pairs, with
    /// the components `held` set to their values in `anchor` at every cycle start (the clock
    /// of a prescribed drive: exactly periodic, a neutral direction no residual sees, so a
    /// value carried from a loose cycle would keep its phase error for good).
    pub fn new(scales: &[f64], memory: usize, held: &[usize], anchor: &[f64]) -> Self {
        Anderson {
            memory,
            scales: scales.to_vec(),
            held: held.to_vec(),
            anchor: anchor.to_vec(),
            last: None,
            df: VecDeque::new(),
            dg: VecDeque::new(),
            restarts: 0,
        }
    }

    /// Times the history was dropped because a residual grew.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// The next cycle's start from this cycle's start `x` and end `g` = P(x).
    pub fn next(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let gs = DVector::from_iterator(g.len(), g.iter().zip(&self.scales).map(|(v, s)| v / s));
        let xs = DVector::from_iterator(x.len(), x.iter().zip(&self.scales).map(|(v, s)| v / s));
        let mut fs = &gs - &xs;
        for &i in &self.held {
            fs[i] = 0.0;
        }
        if let Some((g_prev, f_prev)) = self.last.take() {
            if fs.norm() > f_prev.norm() {
                self.df.clear();
                self.dg.clear();
                self.restarts += 1;
            } else if f_prev.norm() > LINEAR_REGIME {
                // Still in the transient from rest: a secant through it would extrapolate a
                // nonlinear stretch. Plain cycling there.
                self.df.clear();
                self.dg.clear();
            } else {
                self.df.push_back(&fs - &f_prev);
                self.dg.push_back(&gs - &g_prev);
                if self.df.len() > self.memory {
                    self.df.pop_front();
                    self.dg.pop_front();
                }
            }
        }
        self.last = Some((gs.clone(), fs.clone()));
        let mut next = gs.clone();
        if !self.df.is_empty() {
            let cols = self.df.len();
            let df = DMatrix::from_columns(&self.df.iter().cloned().collect::<Vec<_>>());
            let dg = DMatrix::from_columns(&self.dg.iter().cloned().collect::<Vec<_>>());
            // Least squares through the SVD, with the directions the history does not
            // resolve (relative singular value below 1e-10) left out.
            // No decomposition (a non-finite difference): plain cycling's step.
            let svd = crate::linalg::svd(df, true, true);
            let solved = svd.and_then(|svd| {
                let cut = 1e-10 * svd.singular_values.max();
                svd.solve(&fs, cut).ok()
            });
            if let Some(gamma) = solved {
                debug_assert_eq!(gamma.len(), cols);
                let candidate = &gs - dg * gamma;
                if candidate.iter().all(|v| v.is_finite()) {
                    next = candidate;
                }
            }
        }
        let mut next: Vec<f64> = next.iter().zip(&self.scales).map(|(v, s)| v * s).collect();
        for &i in &self.held {
            next[i] = self.anchor[i];
        }
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a linear contraction x -> A x + b with |eig| up to 0.95, plain iteration needs
    /// hundreds of steps to 1e-12; Anderson with full memory is GMRES-like and needs about
    /// n + 2.
    #[test]
    fn linear_map_converges_in_about_n_steps() {
        let a = DMatrix::from_row_slice(3, 3, &[0.95, 0.1, 0.0, 0.0, -0.5, 0.2, 0.0, 0.0, 0.3]);
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let fixed = (DMatrix::identity(3, 3) - &a).lu().solve(&b).unwrap();
        let map = |x: &[f64]| {
            (&a * DVector::from_column_slice(x) + &b)
                .as_slice()
                .to_vec()
        };
        let mut acc = Anderson::new(&[1.0, 2.0, 0.5], 3, &[], &[]);
        // Started inside the linear regime (residual below one scale).
        let mut x: Vec<f64> = fixed.iter().map(|v| v + 0.1).collect();
        let mut steps = 0;
        while (DVector::from_column_slice(&x) - &fixed).amax() > 1e-12 {
            let g = map(&x);
            x = acc.next(&x, &g);
            steps += 1;
            assert!(steps < 10, "Anderson took more than 10 steps: x = {x:?}");
        }
        // Plain iteration on the same map: 0.95^k < 1e-12 needs k > 500.
        let mut y: Vec<f64> = fixed.iter().map(|v| v + 0.1).collect();
        let mut plain = 0;
        while (DVector::from_column_slice(&y) - &fixed).amax() > 1e-12 {
            y = map(&y);
            plain += 1;
        }
        assert!(plain > 400, "plain iteration took {plain}");
    }

    /// Held components are set to their anchor, whatever the cycle ended at.
    #[test]
    fn held_components_are_anchored() {
        let mut acc = Anderson::new(&[1.0, 1.0], 2, &[1], &[0.0, 0.25]);
        let x1 = acc.next(&[0.0, 0.25], &[1.0, 0.25 + 1e-7]);
        let x2 = acc.next(&x1, &[1.5, 0.25 - 1e-7]);
        assert_eq!(x1[1], 0.25);
        assert_eq!(x2[1], 0.25);
    }
}
