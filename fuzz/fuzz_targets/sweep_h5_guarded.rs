//! Sweep and shard files read as the `workloop` binary reads them (`merge`, `missing`,
//! `sweep --resume`): through the guard, which first reads the file in a child process
//! (`workloop __probe-h5 sweep FILE`) and only reads it here when the child neither crashed
//! nor hung. Inputs as for `sweep_h5` (its corpus is the seed). Nothing may panic or abort
//! here, and no input may crash or hang this process: a libhdf5 crash or endless loop must
//! stay in the child, as an error.
//!
//! The child is a `workloop` binary: `$WORKLOOP_PROBE_EXE` if set, else
//! `target/release/workloop` of this repository (build it first with `cargo build --release`).
//! A probe still reading after 5 s counts as a hang (the binary allows 60 s).
//!
//!     cargo build --release
//!     mkdir -p fuzz/corpus/sweep_h5_guarded
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run sweep_h5_guarded fuzz/corpus/sweep_h5_guarded \
//!         fuzz/corpus/sweep_h5 -- -max_total_time=600 -timeout=30

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::io::sweep_h5::read_sweep;

fuzz_target!(|data: &[u8]| {
    common::guard_as_the_binary();
    common::with_input_file("sweep_h5_guarded", data, |path| {
        let _ = read_sweep(path, true);
    });
});
