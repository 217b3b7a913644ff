//! How to simulate: the excitation, the solver, the steady-state test and strategy, the
//! outputs.

use super::excitation::SquareWave;
use crate::solver::SolverOptions;

/// How to simulate: the excitation and everything about the solver and the outputs.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The excitation u(t).
    pub wave: SquareWave,
    /// Integrator options (method, tolerances, limits).
    pub solver: SolverOptions,
    /// Steady-state tolerance (scaled state change and relative P* change per cycle).
    pub steady_tol: f64,
    /// Cycles simulated at most.
    pub max_cycles: u32,
    /// Cycles simulated at least, steady or not (the first steady cycle is still reported).
    pub min_cycles: u32,
    /// Uniform output times per cycle, N in t = (n + j/N) T.
    pub samples_per_cycle: u32,
    /// Also keep the time series of the whole run, not only of the last cycle.
    pub whole_run: bool,
    /// Locate the curve breakpoints and restart there; false: step through them under
    /// error control (turns are located and restarted at either way).
    pub kink_restart: bool,
    /// Restart at located turns; false: a turn is located and reported, and the step
    /// sequence goes on (a kink, when located, is always restarted at).
    pub turn_restart: bool,
    /// How the steady cycle is found.
    pub periodic: Periodic,
}

/// How the steady cycle is found (`solver.periodic`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Periodic {
    /// Cycle after cycle from the initial state until the steady-state criterion holds.
    #[default]
    Cycling,
    /// Cycling with Anderson acceleration of the state at cycle start, first at a loose
    /// tolerance until steady there, then at the requested one; plain cycling from the
    /// initial state (announced) when it fails.
    Accelerated,
    /// Newton shooting on the one-period map (monodromy matrix from forward sensitivities),
    /// then two cycles from the fixed point for the records; plain cycling when Newton fails.
    Shooting,
}

impl Settings {
    /// The model's root functions the integrator watches (indices into `model.roots()`):
    /// the turns always (they are reported, and vh = 0 is the FV joint), a root where the
    /// right-hand side jumps always, the curve breakpoints only with `kink_restart` (else the
    /// integrator steps through them).
    pub fn watched_roots<M: crate::model::Model + ?Sized>(&self, model: &M) -> Vec<usize> {
        (0..model.roots().len())
            .filter(|&i| {
                self.kink_restart || model.roots()[i].turn || model.jump_roots().contains(&i)
            })
            .collect()
    }

    /// Whether a located root is restarted at: `found` holds CVODE's root directions per
    /// watched function (`watched`, indices into `model.roots()`). A located kink always is,
    /// and so is a root where the right-hand side jumps ([`crate::model::Model::jump_roots`]:
    /// a sawtooth drive's corners, which are its turns); any other turn only with
    /// `turn_restart`.
    pub fn restarts_at<M: crate::model::Model + ?Sized>(
        &self,
        model: &M,
        watched: &[usize],
        found: &[i32],
    ) -> bool {
        found.iter().zip(watched).any(|(&dir, &i)| {
            dir != 0
                && (self.turn_restart || !model.roots()[i].turn || model.jump_roots().contains(&i))
        })
    }
}
