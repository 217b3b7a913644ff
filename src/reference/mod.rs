//! Reference solutions: the periodic orbit by Newton shooting (with the monodromy matrix from
//! CVODES forward sensitivities), Floquet multipliers, gradients of P*, and (in [`ladder`])
//! accuracy certified by a ladder of tolerances, with output at the user's times and the
//! comparison of another integrator's output against it ([`compare`]).

pub mod compare;
pub mod file;
pub mod ladder;
pub mod polish;
/// Newton shooting and gradients live with the simulation (they find its steady cycle);
/// re-exported here, where the reference tools use them.
pub use crate::sim::shooting;

pub use shooting::{
    floquet_multipliers, gradient, period_map, period_map_with, shoot, trajectory, Gradient,
    ParamSens, PeriodMap, ShootingOptions, ShootingResult, GRADIENT_PARAMS,
};
