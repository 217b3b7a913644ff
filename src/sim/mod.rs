//! The simulation: excitation schedule, events and restarts, steady-state cycling, and the
//! measurements of each cycle. It drives any [`crate::model::Model`] through the CVODE layer.

pub mod driver;
pub mod excitation;
pub mod results;
pub mod shooting;

pub use driver::{simulate, simulate_from, Periodic, Settings};
pub use results::{CycleRecord, RunResult, TimeSeries, Turn, TurnKind};
