//! The guard against a real endless loop inside HDF5 2.2.0: `tests/data/hanging_reference.h5`
//! (the kept fuzz input `fuzz/artifacts/reference_h5/timeout-h5hg-deserialize-free-space-size-0.h5`)
//! makes `H5HG__cache_heap_deserialize` loop forever on a global-heap free-space object of size
//! 0. The binary gives its probe child 60 s; a library user names its own limit
//! (`io::guard::enable_with`), so this test needs 2 s, not 60. Its own process (one test file
//! per process): the guard is process-wide.

mod common;

use common::BIN;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use workloop::io::guard::{check, enable_with, Kind};

#[test]
fn a_file_that_makes_hdf5_loop_is_an_error_after_the_limit() {
    // The in-process reader's error on a damaged file the library refuses, before the guard
    // is on.
    let damaged = common::repo("tests/data/damaged_reference.h5");
    let in_process = workloop::io::reference_h5::read_reference(&damaged).unwrap_err();
    enable_with(PathBuf::from(BIN), Duration::from_secs(2));
    let hanging = common::repo("tests/data/hanging_reference.h5");
    let started = Instant::now();
    let e = check(&hanging, Kind::Reference, &[])
        .unwrap_err()
        .to_string();
    let took = started.elapsed();
    assert!(
        e.contains("did not finish in 2 s") && e.contains("hanging_reference.h5"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    // The limit, not the loop, ended it (the child is killed at about 2 s).
    assert!(
        took >= Duration::from_secs(2) && took < Duration::from_secs(20),
        "{took:?}"
    );
    // A damaged file the library refuses with an error of its own: the child's reader failed
    // with an input error, and the guard returns that error (the same line as the reader
    // here), so this process never opens the file (tests/guard_verdict.rs).
    let e = check(&damaged, Kind::Reference, &[]).unwrap_err();
    assert_eq!(e.render(), in_process.render());
}
