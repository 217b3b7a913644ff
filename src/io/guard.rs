//! Reading untrusted HDF5 files in a child process first. HDF5 is not robust against a file
//! whose structure is damaged: fuzzing found segmentation faults and endless loops inside
//! Debian's libhdf5 1.10.8 (the global heap, object headers), an endless loop in the global
//! heap of the HDF5 2.2.0 linked now, and a leak in HDF5 2.2.0 when opening a file with a
//! damaged object header fails (`H5O__add_cont_msg`), none of which a check in this process
//! can catch. So before a file is read here, the `workloop` binary reads it once in a child
//! process (`workloop __probe-h5 KIND FILE`), exactly as the reader here would, and the
//! child's verdict decides:
//! - the child read the file (exit [`PROBE_READ`]): the reader here reads it;
//! - the child was killed by a signal, or is still reading after [`PROBE_SECONDS`]: the file
//!   is an input error (one line, exit 2), and this process never opens it;
//! - the child's reader refused the file with an input error (exit [`PROBE_INPUT_ERROR`],
//!   the error's message and its source chain on the child's standard output, one line
//!   each): this process returns that same error ([`Error::Input`] for the same path, the
//!   same text, so the same exit status 2) and never opens the file. So HDF5's error paths
//!   on a damaged file (where the 2.2.0 leak is) run only in the child;
//! - anything else (the child's reader failed with another kind of error, exit
//!   [`PROBE_OTHER_ERROR`]; the child panicked, could not start, or sent no message): the
//!   reader here reads the file itself, as without the guard, and fails or succeeds in its
//!   own way (a defect of this crate shows up here as it would unguarded).
//!
//! Only the binary's own process probes (see [`enable`]): a library user reading files
//! in-process (the tests calling [`crate::cli::run`]) reads directly. A library user that
//! wants the binary's protection (the fuzz targets `sweep_h5_guarded` and
//! `reference_h5_guarded`) names a `workloop` binary to probe with, [`enable_with`]; the
//! binary itself always probes with its own executable (nothing in its environment changes
//! that).

use crate::error::Error;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// How long a child may read one file (s): a damaged file can make libhdf5 loop forever.
pub const PROBE_SECONDS: u64 = 60;

/// The probe's exit status when its reader read the file.
pub const PROBE_READ: u8 = 0;

/// The probe's exit status when its reader refused the file with an input error
/// ([`Error::Input`] for the probed path); its standard output then holds the error's
/// message and, when it has one, its rendered source chain, one line each ([`probe_report`]).
pub const PROBE_INPUT_ERROR: u8 = 2;

/// The probe's exit status when its reader failed with another kind of error: the reader in
/// the parent reads the file itself.
pub const PROBE_OTHER_ERROR: u8 = 3;

/// The probe's exit status for a command line it does not understand.
pub const PROBE_USAGE: u8 = 64;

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
    /// A sweep or shard file, with its rows ([`super::sweep_h5::read_sweep`] with `rows`).
    Sweep,
    /// A sweep or shard file, its identity only ([`super::sweep_h5::read_sweep`] without
    /// `rows`).
    SweepHead,
    /// Another integrator's HDF5 output ([`super::reference_h5::read_other_h5`]).
    Other,
}

impl Kind {
    /// The name on the probe's command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Reference => "reference",
            Kind::Sweep => "sweep",
            Kind::SweepHead => "sweep-head",
            Kind::Other => "other",
        }
    }

    /// The kind named `name`.
    pub fn from_name(name: &str) -> Option<Kind> {
        [Kind::Reference, Kind::Sweep, Kind::SweepHead, Kind::Other]
            .into_iter()
            .find(|k| k.name() == name)
    }
}

/// The probe child's report of its reader's result on `path`: its exit status, and what it
/// prints on its standard output. An [`Error::Input`] for `path` itself becomes
/// [`PROBE_INPUT_ERROR`] and its message and source chain (each on one line, as
/// [`Error::render`] joins them); any other error is [`PROBE_OTHER_ERROR`], with nothing to
/// print.
pub fn probe_report(path: &Path, read: Result<(), Error>) -> (u8, String) {
    match read {
        Ok(()) => (PROBE_READ, String::new()),
        Err(Error::Input {
            path: p,
            message,
            source,
        }) if p == path => {
            let mut out = message.replace('\n', " ");
            out.push('\n');
            if let Some(source) = source {
                let mut chain = source.to_string();
                let mut next = source.source();
                while let Some(s) = next {
                    chain.push_str(": ");
                    chain.push_str(&s.to_string());
                    next = s.source();
                }
                out.push_str(&chain.replace('\n', " "));
                out.push('\n');
            }
            (PROBE_INPUT_ERROR, out)
        }
        Err(_) => (PROBE_OTHER_ERROR, String::new()),
    }
}

/// The input error a probe child reported on its standard output ([`probe_report`]): its
/// message and, if given, its source chain; None when the output is not such a report.
fn reported_error(path: &Path, stdout: &[u8]) -> Option<Error> {
    let text = std::str::from_utf8(stdout).ok()?.strip_suffix('\n')?;
    let mut lines = text.split('\n');
    let message = lines.next()?.to_string();
    let source = lines.next().map(str::to_string);
    if lines.next().is_some() {
        return None;
    }
    Some(match source {
        Some(source) => Error::input_from(path, message, source),
        None => Error::input(path, message),
    })
}

/// Reads `path` as `kind` in a child process first (when enabled). An error when the child
/// crashed or hung, and the child's own error when its reader refused the file with an
/// input error (the file is then never opened here); Ok when the child read it, or failed
/// in another way (the reader here then reads the file itself). `extra` are the reader's
/// further arguments (the states wanted).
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
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(_) => return Ok(()),
    };
    // Read the child's report while it runs (a full pipe must not stop it); it ends when
    // the child exits or is killed.
    let reader = child.stdout.take().map(|mut out| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = out.read_to_end(&mut buf);
            buf
        })
    });
    let report = |reader: Option<std::thread::JoinHandle<Vec<u8>>>| {
        reader.and_then(|r| r.join().ok()).unwrap_or_default()
    };
    let started = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                use std::os::unix::process::ExitStatusExt;
                let stdout = report(reader);
                if let Some(sig) = status.signal() {
                    return Err(Error::input(
                        path,
                        format!(
                            "HDF5: the file is damaged: reading it crashed the reader (signal {sig}, inside the HDF5 library or an allocation the file asks for); nothing was read"
                        ),
                    ));
                }
                if status.code() == Some(i32::from(PROBE_INPUT_ERROR)) {
                    if let Some(e) = reported_error(path, &stdout) {
                        return Err(e);
                    }
                }
                return Ok(());
            }
            Ok(None) if started.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                drop(report(reader));
                return Err(Error::input(
                    path,
                    format!(
                        "HDF5: the file is damaged: reading it did not finish in {} s (the HDF5 library loops on it); nothing was read",
                        limit.as_secs_f64()
                    ),
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                drop(report(reader));
                return Ok(());
            }
        }
    }
}
