//! `calibrate`'s TARGETS.toml on arbitrary input (it must be UTF-8), read as the CLI reads
//! it: `Targets::from_text`, with `base = ...` and `trace = ...` relative to `examples/lab/`
//! (so `base = "../formulations/prescribed_length.toml"` and `trace = "model-loop.csv"`
//! resolve). Nothing may panic. Targets that read have at least one fitted parameter, each
//! with finite bounds lo < hi and a start value inside them, at least one condition, every
//! weight finite and > 0, every target value finite and > 0 (the fit is on logarithms), and
//! every trace with as many forces as times, all finite, times increasing, and a positive
//! finite force scale.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run calibrate_targets fuzz/corpus/calibrate_targets -- \
//!         -max_total_time=600 -timeout=30 -max_len=4096

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use workloop::fit::calibrate::Targets;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/lab");
    let Ok(t) = Targets::from_text(text, "targets.toml", &dir) else {
        return;
    };
    assert!(!t.params.is_empty(), "no fitted parameter");
    for p in &t.params {
        assert!(
            p.lo.is_finite() && p.hi.is_finite() && p.lo < p.hi,
            "bounds {p:?}"
        );
    }
    let start = t.start();
    assert_eq!(start.len(), t.params.len());
    for (v, p) in start.iter().zip(&t.params) {
        assert!(*v >= p.lo && *v <= p.hi, "start {v} outside {p:?}");
    }
    assert!(!t.conditions.is_empty(), "no condition");
    assert!(
        t.weights().iter().all(|w| w.is_finite() && *w > 0.0),
        "{:?}",
        t.weights()
    );
    assert!(
        t.target_values().iter().all(|v| v.is_finite() && *v > 0.0),
        "{:?}",
        t.target_values()
    );
    for c in &t.conditions {
        assert!(
            c.weight.is_finite() && c.weight > 0.0,
            "weight {}",
            c.weight
        );
        if let Some(tr) = &c.trace {
            assert_eq!(tr.t.len(), tr.force.len(), "trace {}", tr.file);
            assert!(
                tr.t.iter().chain(&tr.force).all(|v| v.is_finite()),
                "trace {}",
                tr.file
            );
            assert!(
                tr.t.windows(2).all(|w| w[1] > w[0]),
                "trace {} times",
                tr.file
            );
            assert!(
                tr.scale.is_finite() && tr.scale > 0.0,
                "trace {} scale",
                tr.file
            );
        }
    }
});
