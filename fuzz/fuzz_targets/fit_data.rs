//! `fit`'s data file (x, y pairs), read as the CLI reads it (`cli::read_fit_data`, the
//! function behind `workloop fit CURVE DATA`). The first input byte chooses the columns as
//! the flags give them (none; `--x 2 --y 1`; `--x x --y y`; `--x y --y x`); the rest is the
//! file. Nothing may panic. Every pair that reads is finite and within +-1e3.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run fit_data fuzz/corpus/fit_data -- -max_total_time=600 \
//!         -timeout=30 -max_len=8192

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::cli::read_fit_data;

fuzz_target!(|data: &[u8]| {
    let Some((&choice, file)) = data.split_first() else {
        return;
    };
    let (x, y) = [
        (None, None),
        (Some("2"), Some("1")),
        (Some("x"), Some("y")),
        (Some("y"), Some("x")),
    ][usize::from(choice % 4)];
    common::with_named_input_file("fit_data", ".csv", file, |path| {
        let Ok(points) = read_fit_data(path, x, y) else {
            return;
        };
        for p in &points {
            assert!(p.iter().all(|v| v.is_finite() && v.abs() <= 1e3), "{p:?}");
        }
    });
});
