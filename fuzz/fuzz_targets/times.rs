//! `reference --times FILE`: the file read as the CLI reads it (`parse_times` on the name of
//! an existing file). Nothing may panic. Times that read are at least one, each finite and
//! >= 0, sorted.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run times fuzz/corpus/times -- -max_total_time=600 \
//!         -timeout=30 -max_len=4096

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::reference::times::parse_times;

fuzz_target!(|data: &[u8]| {
    common::with_named_input_file("times", ".txt", data, |path| {
        let arg = path.to_str().expect("the temp path is UTF-8");
        let Ok(times) = parse_times(arg) else { return };
        assert!(!times.is_empty());
        assert!(
            times.iter().all(|t| t.is_finite() && *t >= 0.0),
            "{times:?}"
        );
        assert!(times.windows(2).all(|w| w[1] >= w[0]), "sorted: {times:?}");
    });
});
