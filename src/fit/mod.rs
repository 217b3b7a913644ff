//! Fitting and optimisation: the curves' physiological parameters fitted to data, the
//! oscillator optimised for P*, typed parameters calibrated to target P* values, and the
//! bounded global optimiser they use, with the warm starts of its searches.

pub mod calibrate;
pub mod curve_fit;
pub mod optimizer;
pub mod oscillator;
pub mod warm;
