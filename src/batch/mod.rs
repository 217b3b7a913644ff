//! Batch runs of a sweep: the parallel runner with its append-only journal and checkpoints
//! ([`run`], [`journal`]), the merge of shard files ([`merge`]) and the lock of a shard
//! directory ([`dirlock`]). It sits above the
//! writers (it checkpoints through [`crate::io::sweep_h5`]); the sweep's own data, the spec,
//! its shards and its rows, are in [`crate::sweep`].

pub mod dirlock;
pub mod journal;
pub mod merge;
pub mod run;

pub use run::{run_sweep, Options, Progress, Summary};
