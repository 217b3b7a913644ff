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
        let tmp = dir.join(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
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
        }
    }
}
