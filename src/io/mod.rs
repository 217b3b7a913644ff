//! Input/output at the edge: HDF5 files and human/JSON reports.

pub mod atomic;
pub mod hdf5;
pub mod report;
pub mod plot;
