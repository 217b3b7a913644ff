//! The project's error type. Every variant renders as one line naming what was wrong.

use crate::ffi::error::CvodeError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad configuration: `file` is the file (or "--set"), `message` names key and value.
    #[error("{file}: {message}")]
    Config { file: String, message: String },
    /// An input file that cannot be read.
    #[error("{path}: {message}")]
    Input { path: String, message: String },
    /// An output path that cannot be written.
    #[error("{path}: {message}")]
    Output { path: String, message: String },
    /// The integrator failed.
    #[error("solver: {0}")]
    Solver(#[from] CvodeError),
    /// HDF5 writing failed.
    #[error("{path}: HDF5: {message}")]
    Hdf5 { path: String, message: String },
}

impl Error {
    /// Process exit status: 2 for bad input (config, input and output paths), 1 for failures
    /// of the computation or of writing.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config { .. } | Error::Input { .. } | Error::Output { .. } => 2,
            Error::Solver(_) | Error::Hdf5 { .. } => 1,
        }
    }
}
