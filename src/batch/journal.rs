//! The append-only journal of finished runs, `OUT.h5.journal` next to the output.
//!
//! Line 1 is a JSON header naming the sweep (spec hash, run count, shard, series flag); every
//! further line is one finished [`Row`] as JSON, floats as their IEEE bits (exact). Each row is
//! written with one `write` call as soon as it is known (so it survives `kill -9` of the
//! process: it is in the kernel), and the file is fsynced at least once a second and at the
//! end (so it survives a crash of the machine up to the last second). A torn last line (a
//! crash in the middle of a write) is dropped on reading and cut off before appending.

use crate::error::Error;
use crate::sweep::row::{Row, INT_COLUMNS, N_FLOATS};
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The journal's first line: which sweep (and shard) its rows belong to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Version of the journal format.
    pub workloop_sweep_journal: u32,
    /// Identity of the sweep (hash of the spec and base config texts).
    pub spec_hash: String,
    /// Runs in the whole sweep.
    pub runs: u64,
    /// This shard, from 0.
    pub shard_index: u64,
    /// The number of shards.
    pub shard_count: u64,
    /// Rows carry the steady cycle's time series.
    pub save_series: bool,
}

/// An open journal, appended to row by row.
pub struct Journal {
    file: File,
    path: PathBuf,
    last_sync: Instant,
}

/// The journal path of an output file: `OUT.h5` -> `OUT.h5.journal`.
pub fn journal_path(output: &Path) -> PathBuf {
    let mut p = output.as_os_str().to_owned();
    p.push(".journal");
    PathBuf::from(p)
}

/// The output a journal belongs to (`OUT.h5.journal` -> `OUT.h5`): a failure to create or
/// write the journal is reported against the output the user named, like every output error.
fn output_of(journal: &Path) -> PathBuf {
    use std::os::unix::ffi::OsStrExt;
    match journal.as_os_str().as_bytes().strip_suffix(b".journal") {
        Some(stem) if !stem.is_empty() => PathBuf::from(std::ffi::OsStr::from_bytes(stem)),
        _ => journal.to_path_buf(),
    }
}

/// Creating or opening the journal failed (before any work: not the machine's fault).
fn err(path: &Path, what: &str, e: std::io::Error) -> Error {
    Error::Output {
        path: output_of(path),
        stage: crate::error::OutputStage::Claim,
        message: format!("{what} {}", path.display()),
        source: Some(Box::new(e)),
    }
}

/// Writing the journal failed (disk full, file-size limit: the machine's, not bad input).
fn write_err(path: &Path, what: &str, e: std::io::Error) -> Error {
    Error::output_write(output_of(path), format!("{what} {}", path.display()), e)
}

/// Whether `row` has the sizes every row of the sweep `header` has: [`N_FLOATS`] floats, one
/// int per [`INT_COLUMNS`], a series only when the sweep saves them, and then its times,
/// excitation, cycle indices and every column equally long, with `columns` columns (the
/// rows before it) when given. The text says what is wrong.
fn row_sizes(row: &Row, header: &Header, columns: Option<usize>) -> Result<(), String> {
    if row.floats.len() != N_FLOATS || row.ints.len() != INT_COLUMNS.len() {
        return Err(format!(
            "run {}: {} floats and {} ints; a row has {N_FLOATS} and {}",
            row.run,
            row.floats.len(),
            row.ints.len(),
            INT_COLUMNS.len()
        ));
    }
    let Some(s) = &row.series else { return Ok(()) };
    if !header.save_series {
        return Err(format!(
            "run {}: a series in a journal of a sweep without them (save_series false)",
            row.run
        ));
    }
    let n = s.t.len();
    if s.u.len() != n || s.cycle.len() != n || s.columns.iter().any(|c| c.len() != n) {
        return Err(format!(
            "run {}: series of unequal lengths ({n} times, {} excitation values, {} cycle indices, columns of {:?})",
            row.run,
            s.u.len(),
            s.cycle.len(),
            s.columns.iter().map(Vec::len).collect::<Vec<_>>()
        ));
    }
    match columns {
        Some(c) if c != s.columns.len() => Err(format!(
            "run {}: {} series columns; the sweep's rows have {c}",
            row.run,
            s.columns.len()
        )),
        _ => Ok(()),
    }
}

fn read_err(path: &Path, message: String) -> Error {
    Error::input(path, message)
}

fn read_io_err(path: &Path, what: &str, e: std::io::Error) -> Error {
    Error::input_from(path, what, e)
}

impl Journal {
    /// Creates (truncates) the journal with its header, durably.
    pub fn create(path: &Path, header: &Header) -> Result<Journal, Error> {
        let mut file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)
            .map_err(|e| err(path, "cannot create its journal", e))?;
        let mut line = serde_json::to_string(header).expect("header serialises");
        line.push('\n');
        file.write_all(line.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|e| write_err(path, "cannot write its journal", e))?;
        if let Some(dir) = path.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(Journal {
            file,
            path: path.to_path_buf(),
            last_sync: Instant::now(),
        })
    }

    /// Reads a journal: its header and rows (a torn last line dropped), and opens it for
    /// appending after the last complete line. A row is damaged, like a line that is not a
    /// row, when its sizes are not the ones the sweep writer indexes (floats, ints and
    /// series, with `series_columns` columns when given: the sweep's observables, so that a
    /// journal whose every row has the wrong count is refused here, as input, not when the
    /// file is written): dropped as the last line, an error with anything after it.
    pub fn open(
        path: &Path,
        series_columns: Option<usize>,
    ) -> Result<(Journal, Header, Vec<Row>), Error> {
        let f = File::open(path).map_err(|e| read_io_err(path, "cannot read the journal", e))?;
        let mut reader = BufReader::new(f);
        let mut good_len: u64 = 0;
        let mut header: Option<Header> = None;
        let mut rows = Vec::new();
        let mut line = String::new();
        let mut lineno = 0;
        let mut damaged: Option<Error> = None;
        // The number of series columns: the sweep's, or else the rows' read so far (every
        // row has the same).
        let mut series_columns = series_columns;
        loop {
            // Each line at most the data bound (io::read): a journal that is a link to a
            // device or an endless stream is one line, exit 2, not a line that never ends.
            let n = crate::io::read::read_line_limited(
                &mut reader,
                &mut line,
                crate::io::read::DATA_LIMIT,
            )
            .map_err(|e| {
                read_io_err(path, &format!("cannot read journal line {}", lineno + 1), e)
            })?;
            if n == 0 {
                break;
            }
            lineno += 1;
            if !line.ends_with('\n') {
                break; // torn by a crash: dropped
            }
            if let Some(e) = damaged.take() {
                // A damaged line with more after it is not a crash's torn end.
                return Err(e);
            }
            if header.is_none() {
                header = Some(serde_json::from_str(&line).map_err(|e| {
                    read_err(
                        path,
                        format!("is not a workloop sweep journal (line 1: {e})"),
                    )
                })?);
            } else {
                let checked = serde_json::from_str::<Row>(&line)
                    .map_err(|e| e.to_string())
                    .and_then(|row| {
                        let h = header.as_ref().expect("the header is read first");
                        row_sizes(&row, h, series_columns)?;
                        Ok(row)
                    });
                match checked {
                    Ok(row) => {
                        if let Some(s) = &row.series {
                            series_columns = Some(s.columns.len());
                        }
                        rows.push(row)
                    }
                    Err(e) => {
                        // Dropped if it is the last line (a crash mid-write), an error if
                        // anything follows it.
                        damaged = Some(read_err(
                            path,
                            format!("journal line {lineno} is damaged: {e}"),
                        ));
                        continue;
                    }
                }
            }
            good_len += n as u64;
        }
        let header =
            header.ok_or_else(|| read_err(path, "the journal is empty (no header line)".into()))?;
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| err(path, "cannot open for appending its journal", e))?;
        file.set_len(good_len)
            .map_err(|e| write_err(path, "cannot truncate its journal", e))?;
        let mut j = Journal {
            file,
            path: path.to_path_buf(),
            last_sync: Instant::now(),
        };
        use std::io::Seek;
        j.file
            .seek(std::io::SeekFrom::End(0))
            .map_err(|e| write_err(path, "cannot seek in its journal", e))?;
        Ok((j, header, rows))
    }

    /// Appends one row (one write call); fsyncs if the last fsync is over a second old.
    pub fn append(&mut self, row: &Row) -> Result<(), Error> {
        let mut line = serde_json::to_string(row).expect("row serialises");
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .map_err(|e| write_err(&self.path, "cannot append to its journal", e))?;
        if self.last_sync.elapsed() >= Duration::from_secs(1) {
            self.sync()?;
        }
        Ok(())
    }

    /// Flushes the journal to disk (fsync).
    pub fn sync(&mut self) -> Result<(), Error> {
        self.file
            .sync_data()
            .map_err(|e| write_err(&self.path, "cannot flush its journal", e))?;
        self.last_sync = Instant::now();
        Ok(())
    }

    /// The journal's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
