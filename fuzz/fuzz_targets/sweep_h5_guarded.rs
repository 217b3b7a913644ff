//! Sweep and shard files read as the `workloop` binary reads them (`merge`, `missing`,
//! `sweep --resume`): through the guard, which first reads the file in a child process
//! (`workloop __probe-h5 sweep FILE`) and only reads it here when the child neither crashed
//! nor hung. Inputs as for `sweep_h5` (its corpus is the seed). Nothing may panic or abort
//! here, and no input may crash or hang this process: a libhdf5 crash or endless loop must
//! stay in the child, as an error.
//!
//! The child is a `workloop` binary: `$WORKLOOP_PROBE_EXE` if set, else
//! `target/release/workloop` of this repository (build it first with `cargo build --release`).
//! A probe still reading after 5 s counts as a hang (the binary allows 60 s).
//!
//!     cargo build --release
//!     mkdir -p fuzz/corpus/sweep_h5_guarded
//!     RUSTC_BOOTSTRAP=1 cargo fuzz run sweep_h5_guarded fuzz/corpus/sweep_h5_guarded \
//!         fuzz/corpus/sweep_h5 -- -max_total_time=600 -timeout=30

#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Duration;
use workloop::io::sweep_h5::read_sweep;

fn path() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let exe = std::env::var_os("WORKLOOP_PROBE_EXE")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/workloop")
            });
        assert!(exe.is_file(), "no workloop binary to probe with at {}", exe.display());
        workloop::io::guard::enable_with(exe, Duration::from_secs(5));
        std::env::temp_dir().join(format!(
            "workloop-fuzz-sweep_h5_guarded-{}.h5",
            std::process::id()
        ))
    })
}

fuzz_target!(|data: &[u8]| {
    let path = path();
    std::fs::write(path, data).expect("write the input to the temp file");
    let _ = read_sweep(path, true);
    let _ = std::fs::remove_file(path);
});
