//! Measured work loops: a recording of length and force read from a lab file (CSV, or the
//! Aurora Scientific DMC `.ddf` text format), cut into cycles, and each cycle's work, net
//! power, strain amplitude, peak force and timing (`workloop analyze`).
//!
//! Everything is converted to SI on reading (s, m, N), so work is in J and power in W.
//! Work is done *by the muscle*, `W = -∮ F dl`: positive when the loop, drawn with force
//! against length, runs counter-clockwise (the muscle shortens under a larger force than it
//! is stretched under). [`analysis`] states the integration rule and its accuracy.
//!
//! - [`read`]: the readers, with their formats and every malformed input as one
//!   [`crate::Error::Input`] naming the file, the line, column or key, and what is allowed;
//! - [`analysis`]: cycle selection and the per-cycle quantities;
//! - [`output`]: the HDF5 file and the loop figure.

pub mod analysis;
pub mod output;
pub mod read;

pub use analysis::{analyze, Analysis, AnalysisOptions, CycleBy, CycleStats};
pub use read::{read_recording, ColumnSpec, Format, ReadOptions, Recording};
