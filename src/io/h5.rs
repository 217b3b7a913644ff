//! Low-level HDF5 helpers every writer uses: files created reproducibly, groups, CF
//! attributes, 1-D datasets, dimensions and variables (netCDF-4 compatible), and the one
//! place where an HDF5 failure becomes an [`Error`] naming the file. No domain module is
//! imported here.

use std::path::Path;

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, File, Group, H5Type, Location};

use crate::error::Error;
use crate::ffi::h5ds;

/// The result of an HDF5 call inside a writer.
pub type H5Result<T> = hdf5::Result<T>;

/// The paper the model comes from, as stored in the root attribute `model`.
pub const MODEL_REFERENCE: &str = "Ross, Nigam & Wakeling 2018, PLoS Comput Biol 14(4): e1006123";

/// The name of every time coordinate and variable (elapsed time in s, the paper's t). Not
/// `time`: CF checkers take a dimension named `time` for a calendar axis, which needs units
/// `s since <epoch>`, and an invented epoch would make xarray decode elapsed seconds as dates.
pub const TIME: &str = "t";

/// The names a time column may have in a file workloop reads: [`TIME`], and `time`, which
/// earlier workloop files and many other tools use.
pub const TIME_NAMES: [&str; 2] = [TIME, "time"];

/// The name of group `g`'s time column, the first of [`TIME_NAMES`] it holds.
pub fn time_name(g: &Group) -> Option<&'static str> {
    TIME_NAMES.into_iter().find(|n| g.link_exists(n))
}

/// The HDF5 library's version, "major.minor.release": the one compiled in (HDF5 is linked
/// statically, so it is the version that runs). Read from the build, not from the library,
/// because asking the library (`H5get_libversion`) initialises it, and `--version` and
/// every command that writes no file would pay for that at start-up.
pub fn library_version() -> String {
    let v = hdf5_sys::HDF5_VERSION;
    format!("{}.{}.{}", v.major, v.minor, v.micro)
}

/// The most values one 1-D column read from a file may hold (checked against its declared
/// size before anything is allocated): 1e8 f64, 800 MB.
pub const MAX_COLUMN: usize = 100_000_000;

/// Reads dataset `ds` as a 1-D column of `T`, after checking what the file declares: one
/// dimension, at most [`MAX_COLUMN`] values (exactly `len` when given), elements of `T`'s size.
/// A file that declares more is refused before anything is allocated.
pub fn read_column<T: H5Type>(ds: &Dataset, len: Option<usize>) -> H5Result<Vec<T>> {
    let shape = ds.shape();
    let n = match shape.as_slice() {
        [n] => *n,
        _ => {
            return Err(hdf5::Error::from(format!(
                "{} has shape {shape:?}; a 1-D column was expected",
                ds.name()
            )))
        }
    };
    if n > MAX_COLUMN || len.is_some_and(|l| l != n) {
        return Err(hdf5::Error::from(format!(
            "{} declares {n} values; {}",
            ds.name(),
            match len {
                Some(l) => format!("{l} were expected"),
                None => format!("at most {MAX_COLUMN} are read"),
            }
        )));
    }
    // The element size the file declares, before HDF5 converts (and allocates for) it: a
    // damaged type can declare gigabytes per element.
    let want = T::type_descriptor();
    let size = ds.dtype()?.size();
    if size != want.size() {
        use hdf5::types::TypeDescriptor as D;
        let kind = match want {
            D::Float(_) => "floats",
            D::Integer(_) | D::Unsigned(_) => "integers",
            D::VarLenUnicode | D::VarLenAscii => "string references",
            _ => "elements",
        };
        return Err(hdf5::Error::from(format!(
            "{} has {size}-byte elements; {}-byte {kind} were expected",
            ds.name(),
            want.size()
        )));
    }
    ds.read_raw()
}

/// [`read_column`] of f64.
pub fn read_f64_column(ds: &Dataset, len: Option<usize>) -> H5Result<Vec<f64>> {
    read_column(ds, len)
}

/// "HDF5" or "HDF5: what".
fn label(what: &str) -> String {
    if what.is_empty() {
        "HDF5".into()
    } else {
        format!("HDF5: {what}")
    }
}

/// An HDF5 failure while `what` (may be empty) for the output `path`, as an [`Error`]: with
/// [`read_error`], the one place where an HDF5 failure becomes this crate's error.
#[cold]
pub fn write_error(path: &Path, what: &str, e: hdf5::Error) -> Error {
    Error::output_write(path, label(what), e.to_string())
}

/// An HDF5 failure while `what` (may be empty) for the input `path`, as an [`Error`].
#[cold]
pub fn read_error(path: &Path, what: &str, e: hdf5::Error) -> Error {
    Error::input_from(path, label(what), e.to_string())
}

/// Creates (or truncates) the HDF5 file at `path` with object times switched off (so that
/// the same contents give the same bytes), lets `write` fill it, and closes it. Every
/// failure becomes an output error naming the path.
pub(crate) fn create_file(
    path: &Path,
    write: impl FnOnce(&File) -> H5Result<()>,
) -> Result<(), Error> {
    let file = File::with_options()
        .with_fcpl(|p| p.obj_track_times(false))
        .create(path)
        .map_err(|e| write_error(path, "cannot create the file", e))?;
    write(&file).map_err(|e| write_error(path, "", e))?;
    file.close()
        .map_err(|e| write_error(path, "cannot close the file", e))
}

/// The attributes every workloop file starts with: what it is and what made it.
pub(crate) fn provenance_attrs(file: &Group, title: &str) -> H5Result<()> {
    // CF conventions for the readers that check them (netCDF tools, xarray, CF checkers).
    str_attr(file, "Conventions", "CF-1.11")?;
    str_attr(file, "title", title)?;
    str_attr(
        file,
        "software",
        &format!("workloop {}", env!("CARGO_PKG_VERSION")),
    )?;
    str_attr(file, "sundials_version", crate::SUNDIALS_VERSION)?;
    str_attr(file, "model", MODEL_REFERENCE)?;
    str_attr(file, "history", history())
}

/// The CF `history` line of this process: `<ISO-8601 UTC time> workloop <version>: <command
/// line>`. The time is the first call's (one line per program run, so every file one process
/// writes carries the same line), or `SOURCE_DATE_EPOCH` (seconds since 1970) when that is
/// set, for reproducible files.
pub fn history() -> &'static str {
    static LINE: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    LINE.get_or_init(|| {
        let when = std::env::var("SOURCE_DATE_EPOCH")
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
            .map(|secs| std::time::UNIX_EPOCH + std::time::Duration::from_secs(secs))
            .unwrap_or_else(std::time::SystemTime::now);
        let args: Vec<String> = std::env::args_os()
            .map(|a| shell_word(&a.to_string_lossy()))
            .collect();
        format!(
            "{} workloop {}: {}",
            humantime::format_rfc3339_seconds(when),
            env!("CARGO_PKG_VERSION"),
            args.join(" ")
        )
    })
}

/// `s` as one shell word: as is when it is plain, else single-quoted.
fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// Declares `value` as the CF `_FillValue` of `ds` (the placeholder of a missing value), as
/// an attribute of the dataset's own type `T` (CF requires it; xarray masks it to NaN).
pub(crate) fn fill_value<T: H5Type>(ds: &Dataset, value: T) -> H5Result<()> {
    num_attr(ds, "_FillValue", value)
}

/// `what` failed: prefixes the error with the object it was about.
pub(crate) fn context<T, E: std::fmt::Display>(
    r: Result<T, E>,
    what: impl FnOnce() -> String,
) -> H5Result<T> {
    r.map_err(|e| hdf5::Error::from(format!("{}: {e}", what())))
}

pub(crate) fn child_path(loc: &Location, name: &str) -> String {
    let parent = loc.name();
    if parent.ends_with('/') {
        format!("{parent}{name}")
    } else {
        format!("{parent}/{name}")
    }
}

pub(crate) fn group(parent: &Group, name: &str) -> H5Result<Group> {
    context(
        parent
            .create_group_builder()
            .obj_track_times(false)
            .create(name),
        || format!("creating group {}", child_path(parent, name)),
    )
}

pub(crate) fn str_attr(loc: &Location, name: &str, value: &str) -> H5Result<()> {
    let what = || format!("attribute {name} of {}", loc.name());
    let v: VarLenUnicode = context(value.parse::<VarLenUnicode>(), what)?;
    let attr = context(loc.new_attr::<VarLenUnicode>().shape(()).create(name), what)?;
    context(attr.write_scalar(&v), what)
}

pub(crate) fn num_attr<T: H5Type>(loc: &Location, name: &str, value: T) -> H5Result<()> {
    let what = || format!("attribute {name} of {}", loc.name());
    let attr = context(loc.new_attr::<T>().shape(()).create(name), what)?;
    context(attr.write_scalar(&value), what)
}

/// The CF flag attributes of a `start` variable ([`crate::sim::warm::Start`] as i8).
pub(crate) fn start_flags(ds: &Location) -> H5Result<()> {
    use crate::sim::warm::Start;
    array_attr(
        ds,
        "flag_values",
        &[
            Start::Rest as i8,
            Start::Warm as i8,
            Start::WarmFellBack as i8,
        ],
    )?;
    str_attr(ds, "flag_meanings", &Start::NAMES.join(" "))
}

pub(crate) fn array_attr<T: H5Type>(loc: &Location, name: &str, values: &[T]) -> H5Result<()> {
    context(
        loc.new_attr_builder().with_data(values).create(name),
        || format!("attribute {name} of {}", loc.name()),
    )
    .map(drop)
}

pub(crate) fn cf_attrs(ds: &Dataset, units: &str, long_name: &str) -> H5Result<()> {
    str_attr(ds, "units", units)?;
    str_attr(ds, "long_name", long_name)
}

/// A scalar dataset holding `value`, without attributes.
pub(crate) fn scalar_dataset<T: H5Type>(g: &Group, name: &str, value: T) -> H5Result<Dataset> {
    let what = || format!("creating dataset {}", child_path(g, name));
    let ds = context(g.new_dataset::<T>().shape(()).create(name), what)?;
    context(ds.write_scalar(&value), what)?;
    Ok(ds)
}

/// A scalar dataset with CF attributes.
pub(crate) fn scalar<T: H5Type>(
    g: &Group,
    name: &str,
    value: T,
    units: &str,
    long_name: &str,
) -> H5Result<()> {
    let ds = scalar_dataset(g, name, value)?;
    cf_attrs(&ds, units, long_name)
}

/// A 1-D contiguous dataset with CF attributes (contiguous also when empty: no chunk index).
pub(crate) fn dataset<T: H5Type>(
    g: &Group,
    name: &str,
    data: &[T],
    units: &str,
    long_name: &str,
) -> H5Result<Dataset> {
    let ds = context(
        g.new_dataset_builder()
            .no_chunk()
            .with_data(data)
            .create(name),
        || {
            format!(
                "creating dataset {} ({} values)",
                child_path(g, name),
                data.len()
            )
        },
    )?;
    cf_attrs(&ds, units, long_name)?;
    Ok(ds)
}

/// Marks `ds` as the dimension scale named `name`.
pub(crate) fn mark_scale(ds: &Dataset, name: &str) -> H5Result<()> {
    context(h5ds::set_scale(ds, name), || {
        format!("marking {} as a dimension scale", ds.name())
    })
}

/// Attaches the dimension scale `dim` to axis `axis` of `var`.
pub(crate) fn attach(var: &Dataset, dim: &Dataset, axis: u32) -> H5Result<()> {
    context(h5ds::attach_scale(var, dim, axis), || {
        format!("attaching dimension {} to {}", dim.name(), var.name())
    })
}

/// A dimension: a 1-D dataset named like the dimension and marked as its scale.
pub(crate) fn dimension<T: H5Type>(
    g: &Group,
    name: &str,
    data: &[T],
    units: &str,
    long_name: &str,
) -> H5Result<Dataset> {
    let ds = dataset(g, name, data, units, long_name)?;
    mark_scale(&ds, name)?;
    Ok(ds)
}

/// A variable along dimension `dim` (its scale attached on axis 0).
pub(crate) fn variable<T: H5Type>(
    g: &Group,
    dim: &Dataset,
    name: &str,
    data: &[T],
    units: &str,
    long_name: &str,
) -> H5Result<Dataset> {
    let ds = dataset(g, name, data, units, long_name)?;
    attach(&ds, dim, 0)?;
    Ok(ds)
}

/// A string variable along dimension `dim` (a CF auxiliary coordinate: names, labels).
pub(crate) fn str_variable(
    g: &Group,
    dim: &Dataset,
    name: &str,
    values: &[&str],
    long_name: &str,
) -> H5Result<Dataset> {
    let what = || format!("creating dataset {}", child_path(g, name));
    let labels: Vec<VarLenUnicode> = values
        .iter()
        .map(|v| context(v.parse::<VarLenUnicode>(), what))
        .collect::<H5Result<_>>()?;
    let ds = context(
        g.new_dataset_builder()
            .no_chunk()
            .with_data(&labels)
            .create(name),
        what,
    )?;
    str_attr(&ds, "long_name", long_name)?;
    attach(&ds, dim, 0)?;
    Ok(ds)
}

pub(crate) fn index_vec(n: usize) -> Vec<i64> {
    (0..n as i64).collect()
}

pub(crate) fn flag(b: bool) -> u8 {
    u8::from(b)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_version_compiled_in_is_the_version_that_runs() {
        let (major, minor, release) = hdf5::library_version();
        assert_eq!(
            super::library_version(),
            format!("{major}.{minor}.{release}")
        );
    }
}
