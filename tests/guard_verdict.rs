//! The guard's verdict on a file its probe child's reader refused: the reading process
//! returns the child's own error and never opens the file. The probe here is the real
//! binary (`workloop __probe-h5`) wrapped in a script that deletes the file once the child
//! has refused it: a parent that still opened the file afterwards would fail differently (no
//! such file), so equality with the in-process reader's error, computed before the guard
//! was on, shows that the error came from the child. And the child reads as the parent's
//! reader would: a sweep file whose rows are damaged still reads without its rows. Its own process (one test file per
//! process): the guard is process-wide.

mod common;

use common::BIN;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::time::Duration;
use workloop::io::guard::enable_with;
use workloop::io::reference_h5::read_reference;
use workloop::io::sweep_h5::read_sweep;

/// A probe executable in `dir`: runs the binary's probe with the same arguments, then, when
/// the probe failed, removes the file it probed (`__probe-h5 KIND FILE`: the third
/// argument), and exits as the probe did.
fn deleting_probe(dir: &Path) -> std::path::PathBuf {
    let script = dir.join("probe-then-delete.sh");
    std::fs::write(
        &script,
        format!("#!/bin/sh\n'{BIN}' \"$@\"\ns=$?\n[ $s -eq 0 ] || rm -f \"$3\"\nexit $s\n"),
    )
    .unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    script
}

#[test]
fn a_file_the_child_refuses_is_the_childs_error_and_is_never_opened_here() {
    let dir = tempfile::tempdir().unwrap();
    let copy = |from: &str, to: &str| {
        let path = dir.path().join(to);
        std::fs::copy(common::repo("tests/data").join(from), &path).unwrap();
        path
    };
    let reference = copy("damaged_reference.h5", "reference.h5");
    let rows = copy("damaged_sweep.h5", "rows.h5");
    let head = copy("damaged_sweep.h5", "head.h5");
    let cli = copy("damaged_reference.h5", "cli.h5");
    // The in-process readers' errors, before the guard is on.
    let in_reference = read_reference(&reference).unwrap_err();
    let in_rows = read_sweep(&rows, true).unwrap_err();
    // The damage is in the rows (a global-heap string of `runs/status`): the identity reads.
    let in_head = read_sweep(&head, false).unwrap();
    assert!(in_head.rows.is_empty() && in_head.complete);
    let in_cli = read_reference(&cli).unwrap_err();

    enable_with(deleting_probe(dir.path()), Duration::from_secs(30));
    let guarded = [
        (
            read_reference(&reference).map(drop),
            &reference,
            in_reference,
        ),
        (read_sweep(&rows, true).map(drop), &rows, in_rows),
    ];
    for (read, path, in_process) in guarded {
        let e = read.unwrap_err();
        assert!(
            !path.exists(),
            "the probe ran and removed {}",
            path.display()
        );
        assert_eq!(e.render(), in_process.render());
        assert_eq!(e.to_string(), in_process.to_string());
        assert_eq!(e.exit_code(), 2);
        assert!(matches!(&e, workloop::Error::Input { path: p, .. } if p == path));
    }

    // The probe read the identity as the reader here does (not the rows), so it did not
    // fail, and the file was read here.
    let read = read_sweep(&head, false).unwrap();
    assert!(head.exists());
    assert_eq!(
        (read.spec_hash, read.runs, read.base_text),
        (in_head.spec_hash, in_head.runs, in_head.base_text)
    );

    // The binary (its own probe, the file left in place) prints the in-process reader's line.
    let c = cli.to_str().unwrap();
    let o = common::run(dir.path(), &["compare", c, c]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        common::text(&o.stderr),
        format!("workloop: {}\n", in_cli.render())
    );
}
