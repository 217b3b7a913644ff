//! What the fuzz targets share: each input as a file (the readers read files, as the CLI
//! calls them), and, for the guarded HDF5 targets, the guard set up as the `workloop` binary
//! has it.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

/// Writes `data` to this process's input file for `target` (one name per process, in the
/// temp directory), calls `read` on it, then removes it.
#[allow(dead_code)] // not every target shares this
pub fn with_input_file(target: &str, data: &[u8], read: impl FnOnce(&Path)) {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    let path = PATH.get_or_init(|| {
        std::env::temp_dir().join(format!("workloop-fuzz-{target}-{}.h5", std::process::id()))
    });
    std::fs::write(path, data).expect("write the input to the temp file");
    read(path);
    let _ = std::fs::remove_file(path);
}

/// Writes `data` to this process's input file for `target` whose name ends in `suffix`
/// (`.csv`, `.ddf`: some readers choose the format by extension; in the temp directory),
/// calls `read` on it, then removes it.
#[allow(dead_code)] // not every target shares this
pub fn with_named_input_file(target: &str, suffix: &str, data: &[u8], read: impl FnOnce(&Path)) {
    let path = std::env::temp_dir().join(format!(
        "workloop-fuzz-{target}-{}{suffix}",
        std::process::id()
    ));
    std::fs::write(&path, data).expect("write the input to the temp file");
    read(&path);
    let _ = std::fs::remove_file(&path);
}

/// Turns the guard on (once) as the binary has it, probing with a `workloop` binary:
/// `$WORKLOOP_PROBE_EXE` if set, else `target/release/workloop` of this repository. A probe
/// still reading after 5 s counts as a hang (the binary allows 60 s).
#[allow(dead_code)] // the unguarded targets share this module but not the guard
pub fn guard_as_the_binary() {
    static ON: OnceLock<()> = OnceLock::new();
    ON.get_or_init(|| {
        let exe = std::env::var_os("WORKLOOP_PROBE_EXE")
            .map(PathBuf::from)
            .unwrap_or_else(|| {
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/workloop")
            });
        assert!(
            exe.is_file(),
            "no workloop binary to probe with at {}",
            exe.display()
        );
        workloop::io::guard::enable_with(exe, Duration::from_secs(5));
    });
}
