//! Fitting and optimisation: the curves' physiological parameters fitted to data, and a
//! bounded global optimiser shared with the oscillator optimisation.

pub mod curve_fit;
pub mod optimizer;
