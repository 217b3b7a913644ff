//! Reference solutions: accuracy certified by a ladder of tolerances ([`ladder`]), with
//! output at the user's times, the comparison of another integrator's output against it
//! ([`compare`]), and the gradient polish of an optimum ([`polish`]). The periodic orbit,
//! its Floquet multipliers and the gradient of P* are the simulation's
//! ([`crate::sim::shooting`], [`crate::sim::gradient`]).

pub mod compare;
pub mod dop853;
pub mod erk;
pub mod ladder;
pub mod polish;
pub mod times;
