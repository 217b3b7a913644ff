//! Reference files read back from arbitrary bytes (real files written by `workloop reference`,
//! mutated): the input is written to a file in the temp directory (one name per process,
//! removed after each input), read by `read_reference` and, when that succeeds, checked by
//! `StateSeries::check`: each returns Ok or an error, never a panic. A crash or hang inside
//! libhdf5 (a segfault, one of its own assertions, an endless loop) is a finding too.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run reference_h5 fuzz/corpus/reference_h5 -- -max_total_time=600
//!
//! Debian's libhdf5 1.10.8 (linked before HDF5 2.2.0) crashed and hung on some mutated files,
//! and a huge declared dataset size made the read abort on allocation; HDF5 2.2.0 still loops
//! forever on one of them, and under ASan a huge size read from the file aborts in malloc
//! where glibc would return NULL (inputs kept in fuzz/artifacts/reference_h5/, described in
//! fuzz/artifacts/README.md); that stops a plain run early. To fuzz on past them (each new crash, hang or leak is still written to
//! fuzz/artifacts/reference_h5/):
//!
//!     ASAN_OPTIONS=allocator_may_return_null=1 RUSTC_BOOTSTRAP=1 cargo fuzz run reference_h5 \
//!         fuzz/corpus/reference_h5 -- -max_total_time=600 -timeout=10 -detect_leaks=0 \
//!         -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::io::reference_h5::read_reference;

fuzz_target!(|data: &[u8]| {
    common::with_input_file("reference_h5", data, |path| {
        if let Ok(series) = read_reference(path) {
            let _ = series.check(path);
        }
    });
});
