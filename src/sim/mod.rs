//! The simulation: excitation schedule, events and restarts, the steady cycle (by cycling or
//! by shooting), and the measurements of each cycle. It drives any [`crate::model::Model`]
//! through the CVODE layer.
//!
//! - [`settings`]: what to simulate and how (the excitation, solver, steady-state strategy);
//! - [`steady`]: the entry point [`simulate`], which picks the strategy;
//! - [`anderson`]: Anderson acceleration of the cycle map (the default strategy's);
//! - [`cycling`]: cycle after cycle until the steady-state test holds;
//! - [`period_map`]: one period with forward sensitivities, and the run at given times;
//! - [`shooting`]: Newton on the period map, Floquet multipliers;
//! - [`gradient`]: dP*/dtheta at the periodic orbit;
//! - [`continuation`]: the steady cycle followed in one parameter, with its special points;
//! - [`warm`]: runs started from a predicted steady cycle, and the chains that predict it;
//! - `roots`: the watched root functions, and the restarts at located roots;
//! - [`results`]: what a run produces.

pub mod anderson;
pub mod continuation;
pub mod cycling;
pub mod excitation;
pub mod gradient;
pub mod period_map;
pub mod results;
pub(crate) mod roots;
pub mod settings;
pub mod shooting;
pub mod steady;
pub mod warm;

pub use cycling::{simulate_from, simulate_predicted, Prediction};
pub use results::{Acceleration, CycleRecord, RunResult, TimeSeries, Turn, TurnKind};
pub use settings::{Periodic, Settings};
pub use steady::{simulate, simulate_accelerated, simulate_accelerated_from, AccelOptions};
