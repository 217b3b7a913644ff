//! A sweep's journal (`OUT.h5.journal`), read as `sweep --resume` reads it: `Journal::open`
//! on a file, which drops a torn last line (a crash mid-write) and cuts the file after the
//! last complete line. Nothing may panic. A journal that opens has a header; every row has
//! the sizes the sweep writer indexes (`N_FLOATS` floats, one int per `INT_COLUMNS`), a
//! series only when the header says the sweep saves them, and each series' times, excitation,
//! cycle indices and columns equally long; the file left behind is the input up to its last
//! complete line, and opening it again reads the same header and rows. Read once more with
//! the sweep's number of series columns given (as `--resume` does), only rows of that count
//! are returned, a prefix of the others.
//!
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run journal fuzz/corpus/journal -- -max_total_time=600 \
//!         -timeout=30 -max_len=8192

#![no_main]

#[path = "common/mod.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use workloop::batch::journal::Journal;
use workloop::sweep::row::{INT_COLUMNS, N_FLOATS};

fuzz_target!(|data: &[u8]| {
    common::with_named_input_file("journal", ".h5.journal", data, |path| {
        let Ok((journal, header, rows)) = Journal::open(path, None) else {
            return;
        };
        drop(journal);
        for r in &rows {
            assert_eq!(r.floats.len(), N_FLOATS, "run {} floats", r.run);
            assert_eq!(r.ints.len(), INT_COLUMNS.len(), "run {} ints", r.run);
            if let Some(s) = &r.series {
                assert!(
                    header.save_series,
                    "run {}: a series in a sweep without them",
                    r.run
                );
                let n = s.t.len();
                assert_eq!(s.u.len(), n, "run {} series u", r.run);
                assert_eq!(s.cycle.len(), n, "run {} series cycle", r.run);
                assert!(
                    s.columns.iter().all(|c| c.len() == n),
                    "run {} series columns",
                    r.run
                );
            }
        }
        let kept = std::fs::read(path).expect("the journal is still there");
        assert!(
            data.starts_with(&kept),
            "the kept journal is a prefix of the input"
        );
        assert!(
            kept.ends_with(b"\n"),
            "the kept journal ends at a line's end"
        );
        let (_, header2, rows2) = Journal::open(path, None).expect("the kept journal opens again");
        assert_eq!(header2, header);
        // Debug text: NaN values compare equal there.
        assert_eq!(
            format!("{rows2:?}"),
            format!("{rows:?}"),
            "the same rows again"
        );
        // As `sweep --resume` reads it, with the sweep's number of series columns: the
        // first series' count, or one more (chosen by the input's length). What opens has
        // only rows of that count, and they are a prefix of the rows read without it.
        let Some(first) = rows.iter().find_map(|r| r.series.as_ref()) else {
            return;
        };
        let expected = first.columns.len() + data.len() % 2;
        std::fs::write(path, &kept).expect("restore the kept journal");
        if let Ok((_, _, rows3)) = Journal::open(path, Some(expected)) {
            for r in &rows3 {
                if let Some(s) = &r.series {
                    assert_eq!(s.columns.len(), expected, "run {} series columns", r.run);
                }
            }
            assert!(rows3.len() <= rows.len());
            assert_eq!(
                format!("{rows3:?}"),
                format!("{:?}", &rows[..rows3.len()]),
                "a prefix of the rows"
            );
        }
    });
});
