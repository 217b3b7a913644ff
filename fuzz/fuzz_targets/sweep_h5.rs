//! Sweep and shard files read back from arbitrary bytes (real files written by `workloop
//! sweep`, with and without `--save-series`, sharded, mutated): the input is written to a file
//! in the temp directory (one name per process, removed after each input) and read with its
//! rows by `read_sweep(path, true)`, which returns the file or an error, never a panic. A
//! crash or hang inside libhdf5 (a segfault, one of its own assertions, an endless loop) is a
//! finding too.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run sweep_h5 fuzz/corpus/sweep_h5 -- -max_total_time=600
//!
//! Debian's libhdf5 1.10.8 (linked before HDF5 2.2.0) crashed and hung on some mutated files
//! (inputs kept in fuzz/artifacts/sweep_h5/, described in fuzz/artifacts/README.md; HDF5
//! 2.2.0 refuses all of them with an error), which stopped a plain run within a minute. To fuzz on past them (each new crash, hang or leak is still written to
//! fuzz/artifacts/sweep_h5/):
//!
//!     ASAN_OPTIONS=allocator_may_return_null=1 RUSTC_BOOTSTRAP=1 cargo fuzz run sweep_h5 \
//!         fuzz/corpus/sweep_h5 -- -max_total_time=600 -timeout=10 -detect_leaks=0 \
//!         -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::io::sweep_h5::read_sweep;

fuzz_target!(|data: &[u8]| {
    common::with_input_file("sweep_h5", data, |path| {
        let _ = read_sweep(path, true);
    });
});
