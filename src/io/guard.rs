//! Reading untrusted HDF5 files in a child process first. HDF5 is not robust against a file
//! whose structure is damaged: fuzzing found segmentation faults and endless loops inside
//! Debian's libhdf5 1.10.8 (the global heap, object headers), and an endless loop in the
//! global heap of the HDF5 2.2.0 linked now, which no check in this process can catch. So before a file is read here, the `workloop` binary reads it once in a child
//! process (`workloop __probe-h5 KIND FILE`); a child killed by a signal, or still reading
//! after [`PROBE_SECONDS`], makes the file an input error (one line, exit 2) and this
//! process never touches it. A child that fails normally leaves the error to the reader
//! here, which fails the same way.
//!
//! Only the binary's own process probes (see [`enable`]): a library user reading files
//! in-process (the tests calling [`crate::cli::run`]) reads directly. A library user that
//! wants the binary's protection (the fuzz targets `sweep_h5_guarded` and
//! `reference_h5_guarded`) names a `workloop` binary to probe with, [`enable_with`]; the
//! binary itself always probes with its own executable (nothing in its environment changes
//! that).

use crate::error::Error;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// How long a child may read one file (s): a damaged file can make libhdf5 loop forever.
pub const PROBE_SECONDS: u64 = 60;

static ENABLED: AtomicBool = AtomicBool::new(false);

/// The probe executable and time limit given by [`enable_with`] (else this process's own
/// executable and [`PROBE_SECONDS`]).
static PROBE: OnceLock<(PathBuf, Duration)> = OnceLock::new();

/// Turns probing on for this process (the `workloop` binary does, at start).
pub fn enable() {
    ENABLED.store(true, Ordering::SeqCst);
}

/// Turns probing on for a process that is not the `workloop` binary: `exe` is the binary to
/// probe with (`exe __probe-h5 KIND FILE`), and a probe still reading after `limit` is a hang.
/// The first call decides; later calls only turn probing on.
pub fn enable_with(exe: PathBuf, limit: Duration) {
    let _ = PROBE.set((exe, limit));
    enable();
}

/// Turns probing off (inside the probing child itself).
pub fn disable() {
    ENABLED.store(false, Ordering::SeqCst);
}

/// What kind of file a probe reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A reference file ([`super::reference_h5::read_reference`]).
    Reference,
    /// A sweep or shard file, with its rows ([`super::sweep_h5::read_sweep`]).
    Sweep,
    /// Another integrator's HDF5 output ([`super::reference_h5::read_other_h5`]).
    Other,
}

impl Kind {
    /// The name on the probe's command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Reference => "reference",
            Kind::Sweep => "sweep",
            Kind::Other => "other",
        }
    }

    /// The kind named `name`.
    pub fn from_name(name: &str) -> Option<Kind> {
        [Kind::Reference, Kind::Sweep, Kind::Other]
            .into_iter()
            .find(|k| k.name() == name)
    }
}

/// Reads `path` as `kind` in a child process first (when enabled); an error when the child
/// crashed or hung. `extra` are the reader's further arguments (the states wanted).
pub fn check(path: &Path, kind: Kind, extra: &[String]) -> Result<(), Error> {
    if !ENABLED.load(Ordering::SeqCst) {
        return Ok(());
    }
    let (exe, limit) = match PROBE.get() {
        Some((exe, limit)) => (exe.clone(), *limit),
        None => match std::env::current_exe() {
            Ok(exe) => (exe, Duration::from_secs(PROBE_SECONDS)),
            Err(_) => return Ok(()), // nothing to probe with: read directly
        },
    };
    let mut child = match Command::new(exe)
        .arg("__probe-h5")
        .arg(kind.name())
        .arg(path)
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(_) => return Ok(()),
    };
    let started = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                use std::os::unix::process::ExitStatusExt;
                if let Some(sig) = status.signal() {
                    return Err(Error::input(
                        path,
                        format!(
                            "HDF5: the file is damaged: reading it crashed the reader (signal {sig}, inside the HDF5 library or an allocation the file asks for); nothing was read"
                        ),
                    ));
                }
                return Ok(());
            }
            Ok(None) if started.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Error::input(
                    path,
                    format!(
                        "HDF5: the file is damaged: reading it did not finish in {} s (the HDF5 library loops on it); nothing was read",
                        limit.as_secs_f64()
                    ),
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(_) => return Ok(()),
        }
    }
}
