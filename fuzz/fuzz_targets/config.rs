//! Config parsing, curve validation and curve evaluation on arbitrary input: whatever the
//! bytes, parsing returns a value or an error, and a curve that validates evaluates to finite
//! values with finite slopes everywhere on and around its domain. Never a panic.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run config fuzz/corpus/config -- -max_total_time=600

#![no_main]

use libfuzzer_sys::fuzz_target;
use workloop::config::LoadedConfig;
use workloop::model::curves::CurveKind;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(loaded) = LoadedConfig::from_text(text, "fuzz", &[]) else { return };
    let model = loaded.build_root().expect("a config that validates builds its model");
    for kind in CurveKind::ALL {
        let c = model.muscle.curves.get(kind);
        let (lo, hi) = c.domain();
        let span = hi - lo;
        for i in 0..=64 {
            let x = lo - 0.25 * span + 1.5 * span * i as f64 / 64.0;
            let (y, s) = c.eval(x);
            assert!(y.is_finite() && s.is_finite(), "{} at {x}: ({y}, {s})", c.name());
        }
    }
});
