//! `analyze`'s recordings (and calibrate's `trace = "FILE"`), read as the CLI reads them:
//! `lab::read::read_recording` on a file. The first input byte chooses the file's extension
//! (bit 0: `.ddf` for the DMC data file format, else `.csv`) and options as the flags give
//! them (bit 1: `--time-units s --length-units mm --force-units mN`; bit 2: `--stim stim`;
//! bit 3: `--length 2 --force 3`); the rest is the file. Nothing may panic; a recording that
//! reads has at least 3 samples, every column (and the line numbers) as long as the times,
//! times finite and strictly increasing, and every length, force and stimulus value finite.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run lab_read fuzz/corpus/lab_read -- \
//!         -max_total_time=600 -timeout=30 -max_len=8192

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::lab::read::{read_recording, ColumnSpec, Format, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let Some((&choice, file)) = data.split_first() else {
        return;
    };
    let ddf = choice & 1 == 1;
    let mut opts = ReadOptions::default();
    if choice & 2 != 0 {
        opts.time_units = Some("s".into());
        opts.length_units = Some("mm".into());
        opts.force_units = Some("mN".into());
    }
    if choice & 4 != 0 {
        opts.stim = Some(ColumnSpec::parse("stim"));
    }
    if choice & 8 != 0 {
        opts.length = Some(ColumnSpec::parse("2"));
        opts.force = Some(ColumnSpec::parse("3"));
    }
    let suffix = if ddf { ".ddf" } else { ".csv" };
    common::with_named_input_file("lab_read", suffix, file, |path| {
        let Ok(rec) = read_recording(path, &opts) else {
            return;
        };
        let n = rec.t.len();
        assert!(n >= 3, "{n} samples");
        assert_eq!(rec.format, if ddf { Format::Ddf } else { Format::Csv });
        assert_eq!(rec.length.len(), n, "length against the times");
        assert_eq!(rec.force.len(), n, "force against the times");
        assert_eq!(rec.lines.len(), n, "line numbers against the times");
        assert!(
            rec.t.iter().all(|t| t.is_finite()),
            "times finite: {:?}",
            rec.t
        );
        assert!(
            rec.t.windows(2).all(|w| w[1] > w[0]),
            "times increase: {:?}",
            rec.t
        );
        assert!(
            rec.length.iter().all(|v| v.is_finite()),
            "length finite: {:?}",
            rec.length
        );
        assert!(
            rec.force.iter().all(|v| v.is_finite()),
            "force finite: {:?}",
            rec.force
        );
        if let Some(stim) = &rec.stim {
            assert_eq!(stim.len(), n, "stimulus against the times");
            assert!(
                stim.iter().all(|v| v.is_finite()),
                "stimulus finite: {stim:?}"
            );
        }
    });
});
