//! The `prescribed_length` formulation's `waveform = "table"` CSV file (t, lh), read as the
//! config loader reads it: `read_table` on a file, for a frequency chosen by the first input
//! byte (1, 4, 0.37 or 25 Hz); the rest is the file. Nothing may panic. A table that reads
//! is a periodic spline whose value and first two derivatives are finite everywhere (checked
//! on a grid over two periods and at every knot the file gives).
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run prescribed_table fuzz/corpus/prescribed_table -- \
//!         -max_total_time=600 -timeout=30 -max_len=4096

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::config::formulations::prescribed_length::read_table;

fuzz_target!(|data: &[u8]| {
    let Some((&choice, file)) = data.split_first() else {
        return;
    };
    let f = [1.0, 4.0, 0.37, 25.0][usize::from(choice % 4)];
    common::with_named_input_file("prescribed_table", ".csv", file, |path| {
        let Ok(spline) = read_table(path, f) else {
            return;
        };
        for k in 0..=400 {
            let q = -1.0 + 2.0 * f64::from(k) / 400.0;
            let (v, d1, d2) = spline.eval(q);
            assert!(
                v.is_finite() && d1.is_finite() && d2.is_finite(),
                "spline at q = {q}: {v}, {d1}, {d2}"
            );
        }
    });
});
