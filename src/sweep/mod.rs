//! Sweeps as data: a spec varying config keys over a factorial grid ([`spec`]), split into
//! deterministic shards for job arrays, and the row each run gives ([`row`]). They are run
//! by [`crate::batch`] and written by [`crate::io::sweep_h5`].

pub mod row;
pub mod spec;

pub use row::{Row, Status};
pub use spec::Shard;
pub use spec::Sweep;
