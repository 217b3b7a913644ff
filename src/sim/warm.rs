//! Warm starts: a run whose cycles start from a steady cycle predicted from nearby finished
//! runs instead of from rest. The steady cycle is the answer, not the path: a warm run meets
//! the same steady test as a run from rest (with the prediction standing in for the cycle
//! before its first), and one that fails or is slow is repeated from rest.
//!
//! Two callers predict: `optimize` from the earlier generations of its search
//! ([`crate::fit::warm::Archive`]), a warm sweep from the earlier runs of a chain along its
//! last axis ([`Chain`]).

use super::cycling::{simulate_from, simulate_predicted, Prediction};
use super::steady::simulate_accelerated_from;
use super::{simulate, Periodic, RunResult, Settings};
use crate::error::Error;
use crate::model::Model;

/// The most cycles a warm-started run takes before it is repeated from rest (most take 1 to
/// 4; one that takes many more has started near another orbit, or on a slow one).
pub const WARM_MAX_CYCLES: u32 = 20;

/// Where a simulation's cycles started (`/evaluations/start` in optimize.h5 and `start` in a
/// sweep's `/runs`, by the values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// From the model's initial state (rest), as `simulate` does.
    Rest = 0,
    /// From a state predicted from earlier simulations' steady cycles.
    Warm = 1,
    /// Warm, but that run failed or was not steady, so it was repeated from rest (whose
    /// verdict and results count).
    WarmFellBack = 2,
}

impl Start {
    /// The names, by value: the CF `flag_meanings` of a `start` variable and the JSON's.
    pub const NAMES: [&'static str; 3] = ["rest", "warm", "warm_repeated_from_rest"];

    /// Its name in [`Start::NAMES`].
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// A predicted steady cycle to start from: its start state (of the same model) and, when
/// the predictor gives one, its P* (then the steady test can pass at the first cycle).
#[derive(Clone, Copy, Debug)]
pub struct WarmStart<'a> {
    /// The predicted cycle-start state.
    pub state: &'a [f64],
    /// The predicted P*, which the first cycle is compared with (None: the state only).
    pub prediction: Option<Prediction>,
}

/// Simulates `model` under `settings` with its cycles started from `warm` (a prescribed
/// drive's clock is reset to its exact start) when given, else from rest. A warm run with a
/// predicted P* under the accelerated default is that strategy's tight phase, its first
/// cycle compared with the prediction (plain cycling with `whole_run`, as from rest);
/// otherwise it is plain cycling. One that fails or is
/// not steady within [`WARM_MAX_CYCLES`] is repeated from rest, whose verdict counts: a warm start never turns a failure from rest into a
/// value, except where the muscle's length from rest goes through zero during the transient
/// only, which the warm run skips. A state of another length than the model's is no start.
pub fn simulate_warm(
    model: &dyn Model,
    settings: &Settings,
    warm: Option<WarmStart<'_>>,
) -> Result<(RunResult, Start), Error> {
    if let Some(w) = warm.filter(|w| w.state.len() == model.states().len()) {
        let mut y0 = w.state.to_vec();
        let rest = model.initial_state();
        for &i in model.clock_states() {
            y0[i] = rest[i];
        }
        let desc =
            "a warm start: a cycle-start state predicted from nearby steady cycles".to_string();
        let mut warm_settings = settings.clone();
        warm_settings.max_cycles = warm_settings.max_cycles.min(WARM_MAX_CYCLES);
        // Plain cycling without a predicted P*: optimize's warm runs, whose archive predicts
        // states only.
        let run = match (w.prediction, settings.periodic) {
            (Some(p), Periodic::Accelerated) => {
                simulate_accelerated_from(model, &warm_settings, &y0, Some(p), desc)
            }
            (Some(p), _) => {
                warm_settings.periodic = Periodic::Cycling;
                simulate_predicted(model, &warm_settings, &y0, p, desc)
            }
            (None, _) => {
                warm_settings.periodic = Periodic::Cycling;
                simulate_from(model, &warm_settings, &y0, desc)
            }
        };
        match run {
            Ok(r) if r.steady => return Ok((r, Start::Warm)),
            Err(e) if e.is_panic() => return Err(e),
            _ => return Ok((simulate(model, settings)?, Start::WarmFellBack)),
        }
    }
    Ok((simulate(model, settings)?, Start::Rest))
}

/// The most earlier runs a [`Chain`] extrapolates from (a cubic). Measured on the shipped
/// 200-point frequency sweep (`examples/sweeps/frequency-warm.toml`): 340 cycles in all
/// with 4 (74 runs steady at their first cycle), 329 with 5 (85), 365 with 6 (49), against
/// 666 from rest; 4 is the lower order of the two best, less sensitive to a kink in the
/// orbit's dependence on the parameter.
pub const CHAIN_ORDER: usize = 4;

/// The steady cycles of a chain of runs, equally spaced in the chain's parameter (a sweep's
/// last axis, by index), for predicting the next one's.
#[derive(Debug, Default)]
pub struct Chain {
    /// (end state of the steady cycle, P*) of the runs so far, oldest first; at most
    /// [`CHAIN_ORDER`].
    done: Vec<(Vec<f64>, f64)>,
}

impl Chain {
    /// An empty chain (the next run starts from rest).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the next run's result: a steady run's end state (the start of the cycle after
    /// the steady one, one cycle closer to the orbit than its start) and P*. A run that is
    /// not steady breaks the chain: the next run starts from rest.
    pub fn push(&mut self, run: &RunResult) {
        if !run.steady {
            self.done.clear();
            return;
        }
        let last = run.last();
        // A state of another size (an axis that changes the model's states) starts afresh.
        if self
            .done
            .first()
            .is_some_and(|(y, _)| y.len() != last.state_end.len())
        {
            self.done.clear();
        }
        if self.done.len() == CHAIN_ORDER {
            self.done.remove(0);
        }
        self.done.push((last.state_end.clone(), last.p_star));
    }

    /// Breaks the chain: the next run starts from rest.
    pub fn clear(&mut self) {
        self.done.clear();
    }

    /// The next run's predicted cycle-start state and P*: the polynomial through the last
    /// k <= [`CHAIN_ORDER`] runs, one step on (weights (-1)^(k-1-j) C(k, j)). None while
    /// the chain is empty.
    pub fn predict(&self) -> Option<(Vec<f64>, Prediction)> {
        let k = self.done.len();
        let first = self.done.first()?;
        let mut state = vec![0.0; first.0.len()];
        let mut p_star = 0.0;
        let mut binom = 1.0; // C(k, j), j from 0
        for (j, (y, p)) in self.done.iter().enumerate() {
            let w = if (k - 1 - j).is_multiple_of(2) {
                binom
            } else {
                -binom
            };
            for (s, v) in state.iter_mut().zip(y) {
                *s += w * v;
            }
            p_star += w * p;
            binom = binom * (k - j) as f64 / (j + 1) as f64;
        }
        Some((state, Prediction { p_star }))
    }
}

#[cfg(test)]
mod tests {
    use super::{Chain, CHAIN_ORDER};

    /// A cubic in the run index is extrapolated exactly (to rounding) from the last four;
    /// fewer points give the polynomial through them (a constant from one, a line from two).
    #[test]
    fn predict_extrapolates_the_polynomial_through_the_last_runs() {
        let cubic = |i: f64| 0.5 - 0.25 * i + 0.125 * i * i - 0.01 * i * i * i;
        let mut chain = Chain::new();
        assert!(chain.predict().is_none());
        for i in 0..7 {
            chain
                .done
                .push((vec![cubic(i as f64), 2.0], 10.0 + i as f64));
            if chain.done.len() > CHAIN_ORDER {
                chain.done.remove(0);
            }
            let (y, p) = chain.predict().unwrap();
            let k = chain.done.len();
            let next = (i + 1) as f64;
            match k {
                1 => assert_eq!(y[0], cubic(i as f64)),
                2 => {
                    assert!((y[0] - (2.0 * cubic(i as f64) - cubic(i as f64 - 1.0))).abs() < 1e-15)
                }
                _ if k == CHAIN_ORDER => assert!((y[0] - cubic(next)).abs() < 1e-12, "{y:?}"),
                _ => {}
            }
            assert!((y[1] - 2.0).abs() < 1e-14);
            if k >= 2 {
                assert!((p.p_star - (10.0 + next)).abs() < 1e-12);
            }
        }
    }
}
