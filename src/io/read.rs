//! Every input file read whole goes through here: one place that bounds how much is read, so
//! that a device or an endless stream named as an input (`/dev/zero`, a pipe that never
//! closes) is one line, exit 2, instead of a process that grows until the machine stops it.
//! The errors are `std::io::Error`s, so each reader keeps its own message ("cannot read ...").

use std::io::{BufRead, Read};
use std::path::Path;

/// The most read from a TOML file: a config, a sweep spec, calibration targets (64 MiB).
pub const TEXT_LIMIT: u64 = 64 << 20;
/// The most read from a data file: CSV and DDF recordings, output times, a drive's table,
/// curve data (1 GiB).
pub const DATA_LIMIT: u64 = 1 << 30;

/// The bytes of `path`, at most `limit` of them (more is an error of kind `FileTooLarge`).
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    read_all(file, limit)
}

/// The text of `path` (UTF-8), at most `limit` bytes.
pub fn read_limited_string(path: &Path, limit: u64) -> std::io::Result<String> {
    utf8(read_limited(path, limit)?)
}

/// Standard input as text (UTF-8), at most `limit` bytes.
pub fn read_stdin_string(limit: u64) -> std::io::Result<String> {
    utf8(read_all(std::io::stdin().lock(), limit)?)
}

/// One line of `reader` into `line` (cleared first), at most `limit` bytes: the bytes read
/// (0 at the end), or an error of kind `FileTooLarge` for a longer line (a file read line by
/// line, such as a sweep's journal, has the same bound as one read whole).
pub fn read_line_limited(
    reader: &mut impl BufRead,
    line: &mut String,
    limit: u64,
) -> std::io::Result<usize> {
    line.clear();
    let n = reader.take(limit + 1).read_line(line)?;
    if n as u64 > limit {
        return Err(too_large(limit));
    }
    Ok(n)
}

fn read_all(r: impl Read, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    r.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(limit));
    }
    Ok(bytes)
}

fn too_large(limit: u64) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::FileTooLarge,
        format!(
            "more than {limit} bytes, the most read from such a file (a device or an endless stream?)"
        ),
    )
}

fn utf8(bytes: Vec<u8>) -> std::io::Result<String> {
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}
