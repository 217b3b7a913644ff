//! Input/output at the edge: every HDF5 reader and writer, plots, atomic outputs, and the
//! human/JSON reports. The domain modules produce plain data; this module writes it.
//!
//! - [`h5`]: the low-level HDF5 helpers (no domain module imported);
//! - [`run_h5`]: one run (`simulate -o`); [`reference_h5`]: reference files, and reading
//!   other integrators' HDF5 output; [`series_in`]: time series read for `compare`;
//!   [`sweep_h5`]: sweep tables and shards;
//!   [`optimize_h5`], [`calibrate_h5`], [`table3_h5`], [`continuation_h5`]: the optimiser's, the calibration's, the branch's
//!   and Table 3's files;
//! - [`csv_in`]: every CSV file read, on the `csv` crate (delimiter detection, columns by
//!   name or index);
//! - [`guard`]: untrusted HDF5 files read in a child process first;
//! - [`atomic`]: outputs that appear whole or not at all; [`read`]: every input file read
//!   whole, bounded in size;
//! - [`plot`]: figures; [`report`]: summaries for a terminal or as JSON.

pub mod atomic;
pub mod calibrate_h5;
pub mod continuation_h5;
pub mod csv_in;
pub mod guard;
pub mod h5;
pub mod optimize_h5;
pub mod plot;
pub mod read;
pub mod reference_h5;
pub mod report;
pub mod run_h5;
pub mod series_in;
pub mod sweep_h5;
pub mod table3_h5;
