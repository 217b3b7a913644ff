//! Sweep spec parsing on arbitrary input. The input is split at its first NUL byte: the bytes
//! before it are the spec text, the bytes after it the base config text (no NUL: the whole
//! input is the spec and the base text is empty); both must be UTF-8. Whatever the bytes,
//! `Sweep::from_texts` returns a sweep or an error, never a panic; a sweep has at least one
//! and at most `MAX_RUNS` runs, and building its first run's config returns Ok or Err.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run spec fuzz/corpus/spec -- -max_total_time=600

#![no_main]

use libfuzzer_sys::fuzz_target;
use workloop::sweep::spec::MAX_RUNS;
use workloop::sweep::Sweep;

fuzz_target!(|data: &[u8]| {
    let (spec, base) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let (Ok(spec), Ok(base)) = (std::str::from_utf8(spec), std::str::from_utf8(base)) else {
        return;
    };
    let Ok(sweep) = Sweep::from_texts(spec, "fuzz", base, "base") else { return };
    assert!(
        (1..=MAX_RUNS).contains(&sweep.runs),
        "a sweep of {} runs (at most {MAX_RUNS})",
        sweep.runs
    );
    let _ = sweep.config(0);
});
