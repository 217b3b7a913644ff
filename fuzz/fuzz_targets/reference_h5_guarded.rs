//! Reference files read as the `workloop` binary reads them (`compare`): through the guard,
//! which first reads the file in a child process (`workloop __probe-h5 reference FILE`) and
//! only reads it here (`read_reference`, then `StateSeries::check`) when the child neither
//! crashed nor hung. Inputs as for `reference_h5` (its corpus is the seed). Nothing may panic
//! or abort here, and no input may crash or hang this process: a libhdf5 crash or endless
//! loop must stay in the child, as an error.
//!
//! The child is a `workloop` binary: `$WORKLOOP_PROBE_EXE` if set, else
//! `target/release/workloop` of this repository (build it first with `cargo build --release`).
//! A probe still reading after 5 s counts as a hang (the binary allows 60 s).
//!
//!     cargo build --release
//!     mkdir -p fuzz/corpus/reference_h5_guarded
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run reference_h5_guarded fuzz/corpus/reference_h5_guarded \
//!         fuzz/corpus/reference_h5 -- -max_total_time=600 -timeout=30

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::io::reference_h5::read_reference;

fuzz_target!(|data: &[u8]| {
    common::guard_as_the_binary();
    common::with_input_file("reference_h5_guarded", data, |path| {
        if let Ok(series) = read_reference(path) {
            let _ = series.check(path);
        }
    });
});
