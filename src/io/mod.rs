//! Input/output at the edge: HDF5 files and human/JSON reports.

pub mod atomic;
pub mod hdf5;
pub mod optimize_h5;
pub mod plot;
pub mod report;
pub mod table3_h5;
