//! Batch sweeps: a spec varying config keys over a factorial grid ([`spec`]), run in parallel
//! with an append-only journal ([`run`], [`journal`]), written as one HDF5 table ([`crate::io::sweep_h5`]),
//! split into deterministic shards for job arrays and merged back ([`merge`]).

pub mod journal;
pub mod merge;
pub mod row;
pub mod run;
pub mod spec;

pub use row::{Row, Status};
pub use run::{run_sweep, Options, Progress, Summary};
pub use spec::Shard;
pub use spec::Sweep;
