//! Output files that appear whole or not at all.
//!
//! [`AtomicOutput::prepare`] claims an output path before any work is done: it refuses an
//! existing file (unless forced) and creates the temporary file `.<name>.tmp-<pid>` in the
//! same directory, which proves the directory exists and is writable. The writer fills the
//! temporary file, and [`AtomicOutput::commit`] renames it onto the path (atomic on POSIX
//! within one file system). Dropping an uncommitted `AtomicOutput` (an error, a panic) removes
//! the temporary file, so a failed run leaves nothing behind.

use crate::error::Error;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files of this process's uncommitted outputs: removed on every exit path
/// (commit renames, drop removes, [`remove_pending`] on a signal).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// The directories this process created for outputs that are not yet written, deepest
/// last: removed (when empty) with the temporaries.
static PENDING_DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending_dirs() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING_DIRS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file of this process's uncommitted outputs, and then the output
/// directories it created for them (for a signal handler, before the process exits).
/// Returns how many files were removed.
pub fn remove_pending() -> usize {
    let mut p = pending();
    let n = p.iter().filter(|t| fs::remove_file(t).is_ok()).count();
    p.clear();
    let mut d = pending_dirs();
    for dir in d.iter().rev() {
        let _ = fs::remove_dir(dir);
    }
    d.clear();
    n
}

/// An output directory (`optimize -o DIR`, `table3 -o DIR`, ...), created with its missing
/// parents when it does not exist. If the command fails (or is interrupted) before
/// [`OutputDir::keep`], what it created is removed again, where it is still empty: a failed
/// run leaves no empty directory behind.
#[derive(Debug)]
pub struct OutputDir {
    created: Vec<PathBuf>,
}

impl OutputDir {
    /// `path` as a directory, created (with its missing parents) if need be.
    pub fn create(path: &Path) -> Result<OutputDir, Error> {
        let mut missing = Vec::new();
        let mut p = Some(path);
        while let Some(d) = p.filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
            missing.push(d.to_path_buf());
            p = d.parent();
        }
        missing.reverse();
        // Dropped on an error below: what this call made is removed again.
        let mut made = OutputDir { created: vec![] };
        for d in missing {
            match fs::create_dir(&d) {
                Ok(()) => {
                    pending_dirs().push(d.clone());
                    made.created.push(d);
                }
                // Made by someone else meanwhile: theirs, not ours to remove.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => return Err(Error::output_write(path, "cannot create directory", e)),
            }
        }
        if !path.is_dir() {
            return Err(output_error(path, "is not a directory"));
        }
        Ok(made)
    }

    /// The command's outputs are written: the directory stays.
    pub fn keep(mut self) {
        let mut d = pending_dirs();
        d.retain(|p| !self.created.contains(p));
        self.created.clear();
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        let mut d = pending_dirs();
        for dir in self.created.iter().rev() {
            let _ = fs::remove_dir(dir);
            d.retain(|p| p != dir);
        }
    }
}

/// The longest file name most file systems take (bytes).
const NAME_MAX: usize = 255;

/// The temporary name for output `name` of process `pid`: `.NAME.tmp-PID`, or, when that
/// would be longer than a file name may be, `.PREFIX~HASH.tmp-PID` (HASH of the whole name).
fn tmp_name(name: &str, pid: u32) -> String {
    let plain = format!(".{name}.tmp-{pid}");
    if plain.len() <= NAME_MAX {
        return plain;
    }
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let mut prefix: String = String::new();
    for c in name.chars() {
        if prefix.len() + c.len_utf8() > 200 {
            break;
        }
        prefix.push(c);
    }
    format!(".{prefix}~{hash:016x}.tmp-{pid}")
}

/// Removes temporaries of `name` left in `dir` by processes that no longer run (killed with
/// SIGKILL, or a crash): `.NAME.tmp-PID` whose PID is not alive.
fn remove_stale(dir: &Path, name: &str) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let stem = tmp_name(name, 0);
    let stem = stem.strip_suffix('0').unwrap_or(&stem);
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(stem))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        let alive = Path::new("/proc").join(pid.to_string()).exists();
        if !alive && pid != std::process::id() {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// An output path claimed for writing through a temporary file next to it.
#[derive(Debug)]
pub struct AtomicOutput {
    path: PathBuf,
    tmp: PathBuf,
    force: bool,
    committed: bool,
}

fn output_error(path: &Path, message: impl Into<String>) -> Error {
    Error::output_claim(path, message)
}

impl AtomicOutput {
    /// Claims `path`: fails if it exists and `force` is false, or if its directory does not
    /// exist or is not writable (found by creating the temporary file there).
    pub fn prepare(path: &Path, force: bool) -> Result<Self, Error> {
        if path.as_os_str() == "-" {
            return Err(output_error(
                path,
                "standard output cannot take this file (it is written whole, then renamed); give a file name",
            ));
        }
        let name = match path.file_name() {
            Some(n) if !path.as_os_str().to_string_lossy().ends_with('/') => n,
            _ => return Err(output_error(path, "is not a file name")),
        };
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        match fs::metadata(path) {
            Ok(m) if m.is_dir() => return Err(output_error(path, "is a directory")),
            Ok(m) if !m.is_file() => {
                return Err(output_error(
                    path,
                    "is not a regular file (a device, pipe or socket): only regular files are replaced, even with --force",
                ))
            }
            Ok(_) if !force => return Err(output_error(path, "exists; pass --force to overwrite")),
            _ => {}
        }
        if !force && fs::symlink_metadata(path).is_ok() {
            // A dangling symbolic link: renaming onto it would replace it.
            return Err(output_error(path, "exists; pass --force to overwrite"));
        }
        match fs::metadata(dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(output_error(
                    path,
                    format!("{} is not a directory", dir.display()),
                ))
            }
            Err(e) => {
                return Err(output_error(
                    path,
                    format!(
                        "directory {} does not exist or cannot be accessed: {e}",
                        dir.display()
                    ),
                ))
            }
        }
        let name = name.to_string_lossy();
        remove_stale(dir, &name);
        let tmp = dir.join(tmp_name(&name, std::process::id()));
        fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)
            .map_err(|e| {
                output_error(
                    path,
                    format!(
                        "cannot create the temporary file {} (is the directory writable?): {e}",
                        tmp.display()
                    ),
                )
            })?;
        pending().push(tmp.clone());
        Ok(AtomicOutput {
            path: path.to_path_buf(),
            tmp,
            force,
            committed: false,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Runs `write` on the temporary file; an output error about the temporary file is
    /// reported against the final path (the one the user named).
    pub fn fill(&self, write: impl FnOnce(&Path) -> Result<(), Error>) -> Result<(), Error> {
        write(&self.tmp).map_err(|e| match e {
            Error::Output {
                path,
                stage,
                message,
                source,
            } if path == self.tmp => Error::Output {
                path: self.path.clone(),
                stage,
                message: format!("{message} (writing {})", self.tmp.display()),
                source,
            },
            other => other,
        })
    }

    /// The temporary file to write into (it exists, empty, after [`prepare`](Self::prepare)).
    pub fn tmp_path(&self) -> &Path {
        &self.tmp
    }

    /// Flushes the temporary file to disk and renames it onto the final path.
    pub fn commit(mut self) -> Result<(), Error> {
        if !self.force && fs::symlink_metadata(&self.path).is_ok() {
            return Err(output_error(
                &self.path,
                "appeared while the run was going; pass --force to overwrite",
            ));
        }
        fs::File::open(&self.tmp)
            .and_then(|f| f.sync_all())
            .map_err(|e| {
                Error::output_write(
                    &self.path,
                    format!("cannot flush the temporary file {}", self.tmp.display()),
                    e,
                )
            })?;
        fs::rename(&self.tmp, &self.path).map_err(|e| {
            Error::output_write(
                &self.path,
                format!("cannot rename {} to it", self.tmp.display()),
                e,
            )
        })?;
        self.committed = true;
        pending().retain(|t| t != &self.tmp);
        // Make the rename itself durable; a failure here cannot undo the rename, so it is not
        // an error of the run.
        if let Some(dir) = self.tmp.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(d) = fs::File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    }
}

impl Drop for AtomicOutput {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
            pending().retain(|t| t != &self.tmp);
        }
    }
}

/// Why [`open_regular`] did not open a file.
#[derive(Debug)]
pub enum OpenRegular {
    /// The path is (or links to) a directory, device, pipe or socket.
    NotRegular,
    /// The open itself failed.
    Io(std::io::Error),
}

impl OpenRegular {
    /// The error as the end of a line about `what` at `path` ("its journal", "the shard
    /// directory's lock file").
    pub fn message(&self, what: &str, path: &Path) -> String {
        match self {
            OpenRegular::NotRegular => format!(
                "{what} {} is not a regular file (a directory, device, pipe or socket, or a link to one): only a regular file is used; remove it",
                path.display()
            ),
            OpenRegular::Io(e) => format!("cannot open {what} {}: {e}", path.display()),
        }
    }
}

/// Opens `path` with `options` only if it is a regular file (or does not exist and is
/// created): checked before the open, so a device is never opened (opening some has effects),
/// and on the open file, so a swap in between is caught. For the files written in place
/// (a sweep's journal, a shard directory's lock file), held to the outputs' rule that only a
/// regular file is ever written.
pub fn open_regular(path: &Path, options: &fs::OpenOptions) -> Result<fs::File, OpenRegular> {
    if fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(OpenRegular::NotRegular);
    }
    let file = options.open(path).map_err(OpenRegular::Io)?;
    if file.metadata().is_ok_and(|m| !m.is_file()) {
        return Err(OpenRegular::NotRegular);
    }
    Ok(file)
}
