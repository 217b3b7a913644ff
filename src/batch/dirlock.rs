//! A lock per shard directory. Shard writers (`sweep --shard-count K`) hold a shared lock on
//! [`LOCK_NAME`] in their output's directory while they run, so several shards write into one
//! directory at once; whatever reads a whole shard directory to make a result (`merge`,
//! `missing`) takes the same lock exclusively and refuses, naming the directory, while a
//! writer holds it (and a writer refuses while a reader holds it). The lock is `flock(2)` on
//! an empty file: the kernel releases it when the process ends, however it ends, and the file
//! stays (removing it could race with a writer that has just opened it).
//!
//! A reader finds no lock file in a directory no shard writer has used; it then reads without
//! a lock (there is no writer to wait for), and creates nothing there.

use crate::error::Error;
use crate::io::atomic::{open_regular, OpenRegular};
use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

/// The lock file's name in a shard directory (hidden; not `*.h5`, so no shard glob sees it).
pub const LOCK_NAME: &str = ".workloop-shards.lock";

/// The lock file, as its errors name it.
const WHAT: &str = "the shard directory's lock file";

/// A held lock on a shard directory, released when dropped (or when the process ends).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// The directory an output is written in (`.` for a bare file name).
pub fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// For a shard writer of `out`: a shared lock on its directory's lock file (created if need
/// be). Refused (busy) while a `merge` or `missing` holds it exclusively.
pub fn lock_for_writing(out: &Path) -> Result<DirLock, Error> {
    let dir = dir_of(out);
    let lock = dir.join(LOCK_NAME);
    let file = open_regular(
        &lock,
        OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false),
    )
    .map_err(|e| Error::output_claim(out, e.message(WHAT, &lock)))?;
    match file.try_lock_shared() {
        Ok(()) => Ok(DirLock { _file: file }),
        Err(TryLockError::WouldBlock) => Err(Error::Busy {
            path: out.to_path_buf(),
            message: format!(
                "its shard directory {} is being read by a workloop merge or missing (it holds {}); run the shard when that is done",
                dir.display(),
                lock.display()
            ),
        }),
        Err(TryLockError::Error(e)) => Err(Error::output_claim(
            out,
            format!("cannot lock the shard directory's lock file {}: {e}", lock.display()),
        )),
    }
}

/// For a reader of the whole shard directory `dir`: an exclusive lock on its lock file, or
/// None when there is no lock file (no shard writer has used the directory). Refused (busy)
/// while a shard writer holds it.
pub fn lock_for_reading(dir: &Path) -> Result<Option<DirLock>, Error> {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let lock = dir.join(LOCK_NAME);
    let file = match open_regular(&lock, OpenOptions::new().read(true)) {
        Ok(f) => f,
        Err(OpenRegular::Io(e)) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::input(dir, e.message(WHAT, &lock))),
    };
    match file.try_lock() {
        Ok(()) => Ok(Some(DirLock { _file: file })),
        Err(TryLockError::WouldBlock) => Err(Error::Busy {
            path: dir.to_path_buf(),
            message: format!(
                "a workloop sweep is still writing shards in this directory (it holds {}); wait for the shards to finish",
                lock.display()
            ),
        }),
        Err(TryLockError::Error(e)) => Err(Error::input(
            dir,
            format!("cannot lock the shard directory's lock file {}: {e}", lock.display()),
        )),
    }
}

/// Exclusive locks on the directories of `files` (each directory once), for a reader of
/// shard files.
pub fn lock_dirs_for_reading(files: &[PathBuf]) -> Result<Vec<DirLock>, Error> {
    let mut dirs: Vec<PathBuf> = Vec::new();
    for f in files {
        let d = dir_of(f);
        let key = std::fs::canonicalize(&d).unwrap_or(d.clone());
        if !dirs
            .iter()
            .any(|x| std::fs::canonicalize(x).unwrap_or(x.clone()) == key)
        {
            dirs.push(d);
        }
    }
    let mut locks = Vec::new();
    for d in dirs {
        locks.extend(lock_for_reading(&d)?);
    }
    Ok(locks)
}
