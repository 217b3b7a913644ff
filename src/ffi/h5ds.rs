//! HDF5 dimension scales (the high-level `H5DS` API of `libhdf5_hl`, built with HDF5 itself).
//!
//! `hdf5-metno` has no binding for them, but its sys crate builds and links `libhdf5_hl` when
//! its `hl` feature is on, so two `extern "C"` declarations are all that is needed. Dimension
//! scales are what netCDF-4 readers (netCDF-C, h5netcdf, xarray) take as named dimensions: a
//! dataset marked as a scale is a dimension (and its coordinate variable), and a variable with
//! a scale attached on each axis is labelled by those dimensions instead of `phony_dim_N`.
//!
//! Every call runs under `hdf5-metno`'s process-wide lock, like the crate's own calls.

use std::ffi::{c_char, c_uint, CString};

use hdf5_sys::h5::herr_t;
use hdf5_sys::h5i::hid_t;

extern "C" {
    /// Marks dataset `dsid` as a dimension scale named `dimname` (sets `CLASS` and `NAME`).
    fn H5DSset_scale(dsid: hid_t, dimname: *const c_char) -> herr_t;
    /// Attaches dimension scale `dsid` to axis `idx` of dataset `did` (writes `DIMENSION_LIST`
    /// on `did` and `REFERENCE_LIST` on `dsid`).
    fn H5DSattach_scale(did: hid_t, dsid: hid_t, idx: c_uint) -> herr_t;
}

/// The message of the HDF5 error stack left by a failed call, if any.
fn hdf5_message() -> String {
    match hdf5::Error::query() {
        Ok(e) | Err(e) => e.to_string(),
    }
}

/// Marks `ds` as a dimension scale named `name`.
pub fn set_scale(ds: &hdf5::Dataset, name: &str) -> Result<(), String> {
    let cname = CString::new(name)
        .map_err(|_| format!("dimension name {name:?} contains a NUL character"))?;
    hdf5::sync::sync(|| {
        // SAFETY: `ds.id()` is a valid dataset identifier for as long as `ds` lives (it is
        // borrowed for the whole call), `cname` is a NUL-terminated string that outlives the
        // call, and the library lock is held.
        let status = unsafe { H5DSset_scale(ds.id(), cname.as_ptr()) };
        if status < 0 {
            Err(format!(
                "H5DSset_scale({}, {name:?}) failed: {}",
                ds.name(),
                hdf5_message()
            ))
        } else {
            Ok(())
        }
    })
}

/// Attaches the dimension scale `scale` to axis `dim` of `var`.
pub fn attach_scale(var: &hdf5::Dataset, scale: &hdf5::Dataset, dim: u32) -> Result<(), String> {
    hdf5::sync::sync(|| {
        // SAFETY: both identifiers are valid datasets for as long as the borrows live, and the
        // library lock is held.
        let status = unsafe { H5DSattach_scale(var.id(), scale.id(), dim as c_uint) };
        if status < 0 {
            Err(format!(
                "H5DSattach_scale({}, {}, {dim}) failed: {}",
                var.name(),
                scale.name(),
                hdf5_message()
            ))
        } else {
            Ok(())
        }
    })
}
