//! Fitting and optimisation: the curves' physiological parameters fitted to data, the
//! oscillator optimised for P*, and the bounded global optimiser both use.

pub mod curve_fit;
pub mod optimizer;
pub mod oscillator;
