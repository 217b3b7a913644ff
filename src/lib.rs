//! workloop: the muscle-oscillator framework of Ross, Nigam & Wakeling (2018, PLoS Comput Biol
//! 14(4): e1006123) on SUNDIALS CVODES.
//!
//! Layers, data flowing one way: [`config`] -> [`model`] (pure Rust) -> [`sim`] (driver over
//! [`ffi`], the only unsafe code) -> results -> [`io`] writers; the CLI sits at the edge.

#![deny(unsafe_code)]
#![deny(missing_docs)]
// `!(a <= b)` is how this crate makes a NaN fail a check: a check written `a > b` would let
// NaN through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// `eprintln!` that never panics. With standard error closed (a pipe whose reader has gone)
/// `eprintln!` panics: in the signal handler's thread that ended the handler and left the
/// process running, deaf to later signals. The line is lost instead.
macro_rules! errln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

pub mod batch;
pub mod cli;
pub mod config;
pub mod error;
#[allow(unsafe_code)]
pub mod ffi;
pub mod fit;
pub mod io;
pub mod lab;
pub mod linalg;
pub mod model;
pub mod paper;
pub mod reference;
pub mod sim;
pub mod solver;
pub mod sweep;

pub use error::Error;

/// The SUNDIALS version the crate was built against.
pub const SUNDIALS_VERSION: &str = env!("WORKLOOP_SUNDIALS_VERSION");
