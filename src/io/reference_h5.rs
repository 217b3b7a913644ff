//! The reference file (HDF5, netCDF-4 compatible like the run output), and other
//! integrators' HDF5 output read for comparison.
//!
//! ```text
//! /                 attributes:
//!                     Conventions, title, software, sundials_version, model, history   str
//!                     format         str   "workloop-reference 1"
//!                     initial_state  str   the initial state of the run at the output times
//!                     converged      u8    1 if every ladder converged, else 0 (then see warnings)
//!                     warnings       str   one line per quantity whose ladder did not converge
//!                     p_star, p_star_error (W kg-1) f64, p_star_digits i64
//!                     work, work_error (J) f64, work_digits i64
//! /config           attributes (str): input, effective, overrides
//!                     methods        str   the method the values are from, and the checks
//!                     certificate    str   per quantity and method: the difference from the
//!                                          order-8 value, relative, allowed, agrees or not
//! /ladder           the CVODES ladder (attribute method, e.g. "cvodes bdf"):
//!                   rung(rung) i64 (dimension scale); rtol(rung), p_star(rung) W kg-1,
//!                   work(rung) J, periods(rung) i64 (periods simulated to find the cycle),
//!                   shooting(rung) u8 (1: Newton shooting, 0: fell back to cycling)
//! /ladder_rk8, /ladder_rk6   the Runge-Kutta ladders, the same layout (shooting = 0: their
//!                   orbit is by Newton on their own period map, see reference::erk)
//! /cycle_start      state(state) i64 (dimension scale), state_name(state) str (the names,
//!                   a CF auxiliary coordinate of the others), value(state), error(state),
//!                   digits(state) i64; attribute names (str, space separated, e.g. "a x xdot")
//! /series           the run from the initial state at the user's times, from dense output:
//!                   t(t) s (dimension scale); <s>(t) for every state s (a, x, xdot)
//!                   with units, long_name, and attributes error (f64, the bound over all
//!                   times), digits (i64, relative to the largest |value|), converged (u8);
//!                   attribute names (str) on the group: the state names in order
//! ```

use super::h5::{
    array_attr, create_file, dimension, flag, group, num_attr, provenance_attrs, read_error,
    read_f64_column, str_attr, str_variable, time_name, variable, TIME,
};
use crate::config::LoadedConfig;
use crate::error::Error;
use crate::model::Model;
use crate::reference::compare::StateSeries;
use crate::reference::ladder::{Reference, RK6, RK8};
use hdf5::File;
use std::path::Path;

/// The `format` attribute of a reference file.
pub const FORMAT: &str = "workloop-reference 1";

/// Writes the reference into `path` (created or truncated).
pub fn write_reference(
    path: &Path,
    config: &LoadedConfig,
    model: &dyn Model,
    r: &Reference,
) -> Result<(), Error> {
    create_file(path, |file| write_all(file, config, model, r))
}

fn write_all(
    file: &File,
    config: &LoadedConfig,
    model: &dyn Model,
    r: &Reference,
) -> hdf5::Result<()> {
    provenance_attrs(
        file,
        "Reference solution of the muscle-oscillator work loop, with certified error estimates",
    )?;
    str_attr(file, "format", FORMAT)?;
    str_attr(file, "initial_state", &model.initial_state_description())?;
    num_attr(file, "converged", flag(r.converged))?;
    str_attr(file, "warnings", &r.warnings.join("\n"))?;
    num_attr(file, "p_star", r.p_star.value)?;
    num_attr(file, "p_star_error", r.p_star.error)?;
    num_attr(file, "p_star_digits", r.p_star.digits as i64)?;
    num_attr(file, "work", r.work.value)?;
    num_attr(file, "work_error", r.work.error)?;
    num_attr(file, "work_digits", r.work.digits as i64)?;

    let g = group(file, "config")?;
    str_attr(&g, "input", &config.source_text)?;
    str_attr(&g, "effective", &config.effective_toml())?;
    str_attr(&g, "overrides", &config.overrides.join("\n"))?;

    str_attr(
        file,
        "methods",
        &format!(
            "values from {RK8}; checked against {RK6} and {}",
            r.cvode_method
        ),
    )?;
    let certificate: Vec<String> = r
        .agreement
        .iter()
        .map(|a| {
            format!(
                "{} against {}: differs by {:.1e} ({:.1e} relative), allowed {:.1e}: {}",
                a.quantity,
                a.other,
                a.difference,
                a.relative,
                a.allowed,
                if a.agrees { "agrees" } else { "DISAGREES" }
            )
        })
        .collect();
    str_attr(file, "certificate", &certificate.join("\n"))?;
    write_ladder(file, "ladder", &r.rungs, &r.cvode_method)?;
    write_ladder(file, "ladder_rk8", &r.rk8_rungs, RK8)?;
    write_ladder(file, "ladder_rk6", &r.rk6_rungs, RK6)?;

    let states = model.states();
    let names: Vec<&str> = states.iter().map(|s| s.quantity.name).collect();
    let g = group(file, "cycle_start")?;
    str_attr(&g, "names", &names.join(" "))?;
    let idx: Vec<i64> = (0..states.len() as i64).collect();
    let dim = dimension(&g, "state", &idx, "1", "state component index")?;
    // The names as a string variable along `state` (a CF auxiliary coordinate of the values:
    // `swap_dims(state="state_name").sel(state_name="x")` in xarray).
    str_variable(
        &g,
        &dim,
        "state_name",
        &names,
        "name of the state component",
    )?;
    let v_value = variable(
        &g,
        &dim,
        "value",
        &r.cycle_start.iter().map(|e| e.value).collect::<Vec<_>>(),
        "",
        "state at the start of the steady cycle (units of each state)",
    )?;
    let v_error = variable(
        &g,
        &dim,
        "error",
        &r.cycle_start.iter().map(|e| e.error).collect::<Vec<_>>(),
        "",
        "estimated error",
    )?;
    let v_digits = variable(
        &g,
        &dim,
        "digits",
        &r.cycle_start
            .iter()
            .map(|e| e.digits as i64)
            .collect::<Vec<_>>(),
        "1",
        "correct digits relative to max(|value|, scale)",
    )?;
    for ds in [&v_value, &v_error, &v_digits] {
        str_attr(ds, "coordinates", "state_name")?;
    }

    let g = group(file, "series")?;
    str_attr(&g, "names", &names.join(" "))?;
    let dim = dimension(&g, TIME, &r.times, "s", "time from the initial state")?;
    let tight = r
        .rk8_rungs
        .last()
        .map(|x| x.series.clone())
        .unwrap_or_default();
    for (i, sv) in states.iter().enumerate() {
        let data: Vec<f64> = tight.iter().map(|y| y[i]).collect();
        let ds = variable(
            &g,
            &dim,
            sv.quantity.name,
            &data,
            sv.quantity.units,
            sv.quantity.long_name,
        )?;
        let e = &r.series_summary[i];
        num_attr(&ds, "error", e.error)?;
        num_attr(&ds, "digits", e.digits as i64)?;
        num_attr(&ds, "converged", flag(e.converged))?;
    }
    let rtols: Vec<f64> = r.rungs.iter().map(|x| x.rtol).collect();
    array_attr(file, "rtols", &rtols)?;
    Ok(())
}

fn h5err(path: &Path) -> impl Fn(hdf5::Error) -> Error + '_ {
    move |e| read_error(path, "", e)
}

/// Reads the /series of a reference file.
pub fn read_reference(path: &Path) -> Result<StateSeries, Error> {
    super::guard::check(path, super::guard::Kind::Reference, &[])?;
    let e = h5err(path);
    let file = File::open(path).map_err(&e)?;
    let format: String = file
        .attr("format")
        .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>())
        .map(|s| s.as_str().to_string())
        .unwrap_or_default();
    if format != FORMAT {
        return Err(Error::input(
            path,
            format!(
                "not a workloop reference file (format attribute `{format}`, expected `{FORMAT}`)"
            ),
        ));
    }
    let g = file.group("series").map_err(&e)?;
    let names: String = g
        .attr("names")
        .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>())
        .map(|s| s.as_str().to_string())
        .map_err(&e)?;
    let t: Vec<f64> = g
        .dataset(time_name(&g).unwrap_or(TIME))
        .and_then(|d| read_f64_column(&d, None))
        .map_err(&e)?;
    let n = t.len();
    let mut out = StateSeries {
        t,
        ..Default::default()
    };
    for name in names.split_whitespace() {
        let ds = g.dataset(name).map_err(&e)?;
        out.columns.push(read_f64_column(&ds, Some(n)).map_err(&e)?);
        out.error
            .push(ds.attr("error").and_then(|a| a.read_scalar::<f64>()).ok());
        out.names.push(name.to_string());
    }
    Ok(out)
}

/// Reads another integrator's HDF5 output for the `wanted` states (those present): 1-D f64
/// datasets `t` or `time` and one per state, in `/series` if it has a time (a reference
/// file, or another tool's), else in a `workloop simulate` file's `/whole_run` (with
/// `output.whole_run = true`, the run from t = 0) or `/steady_cycle`, else at the root.
///
/// A simulate file's series hold the model's observables, not its state: of the root
/// formulation's states (a, x, xdot) only `a` is an observable, so x and xdot are recovered
/// from the muscle's length and velocity, x = l_tot - l_m and xdot = -v_m (l_tot from
/// `/parameters`), as the model defines l_m and v_m.
pub fn read_other_h5(path: &Path, wanted: &[String]) -> Result<StateSeries, Error> {
    super::guard::check(path, super::guard::Kind::Other, wanted)?;
    let e = |err: hdf5::Error| read_error(path, "", err);
    let file = hdf5::File::open(path).map_err(e)?;
    let mut chosen = None;
    for name in ["series", "whole_run", "steady_cycle"] {
        if file.link_exists(name) {
            if let Ok(g) = file.group(name) {
                if time_name(&g).is_some() {
                    chosen = Some((g, name));
                    break;
                }
            }
        }
    }
    let (root, group_name) = match chosen {
        Some(c) => c,
        None => (file.group("/").map_err(e)?, "/"),
    };
    let tname = time_name(&root).ok_or_else(|| {
        Error::input(
            path,
            "no time series to compare: no dataset `t` or `time` at the root or in /series \
             (a reference file), /whole_run or /steady_cycle (a simulate file)",
        )
    })?;
    let t: Vec<f64> = root
        .dataset(tname)
        .and_then(|d| read_f64_column(&d, None))
        .map_err(e)?;
    let mut out = StateSeries {
        t,
        ..Default::default()
    };
    let simulate = group_name == "whole_run" || group_name == "steady_cycle";
    for n in wanted {
        let column = if root.link_exists(n) {
            // Any length: a mismatch with the times is reported by the series' check.
            Some(
                root.dataset(n)
                    .and_then(|d| read_f64_column(&d, None))
                    .map_err(e)?,
            )
        } else if simulate {
            root_state_from_observables(&file, &root, n).map_err(e)?
        } else {
            None
        };
        if let Some(c) = column {
            out.columns.push(c);
            out.names.push(n.clone());
            out.error.push(None);
        }
    }
    Ok(out)
}

/// The root formulation's state `x` or `xdot` from a simulate file's series group `g`
/// (x = l_tot - l_m, xdot = -v_m); None for another formulation or state.
fn root_state_from_observables(
    file: &File,
    g: &hdf5::Group,
    name: &str,
) -> hdf5::Result<Option<Vec<f64>>> {
    let formulation = file
        .group("parameters")
        .and_then(|p| p.attr("formulation"))
        .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>())
        .map(|s| s.as_str().to_string())
        .unwrap_or_default();
    if formulation != crate::model::system::NAME {
        return Ok(None);
    }
    let source = match name {
        "x" => "l_m",
        "xdot" => "v_m",
        _ => return Ok(None),
    };
    if !g.link_exists(source) {
        return Ok(None);
    }
    let column = read_f64_column(&g.dataset(source)?, None)?;
    Ok(Some(if name == "x" {
        let l_tot: f64 = file.dataset("parameters/l_tot")?.read_scalar()?;
        column.iter().map(|l| l_tot - l).collect()
    } else {
        column.iter().map(|v| -v).collect()
    }))
}

/// One ladder's rungs as a group `name` of `file`.
fn write_ladder(
    file: &File,
    name: &str,
    rungs: &[crate::reference::ladder::Rung],
    method: &str,
) -> hdf5::Result<()> {
    let g = group(file, name)?;
    str_attr(&g, "method", method)?;
    let idx: Vec<i64> = (0..rungs.len() as i64).collect();
    let dim = dimension(
        &g,
        "rung",
        &idx,
        "1",
        "rung of the tolerance ladder, loosest first",
    )?;
    let col = |f: &dyn Fn(&crate::reference::ladder::Rung) -> f64| {
        rungs.iter().map(f).collect::<Vec<f64>>()
    };
    variable(
        &g,
        &dim,
        "rtol",
        &col(&|x| x.rtol),
        "1",
        "relative tolerance (= absolute, in units of each quantity's scale)",
    )?;
    variable(
        &g,
        &dim,
        "p_star",
        &col(&|x| x.p_star),
        "W kg-1",
        "P* at this rung",
    )?;
    variable(
        &g,
        &dim,
        "work",
        &col(&|x| x.work),
        "J",
        "work per cycle at this rung",
    )?;
    let periods: Vec<i64> = rungs.iter().map(|x| x.periods as i64).collect();
    variable(
        &g,
        &dim,
        "periods",
        &periods,
        "1",
        "periods simulated to find the steady cycle",
    )?;
    let shooting: Vec<u8> = rungs.iter().map(|x| flag(x.method == "shooting")).collect();
    variable(
        &g,
        &dim,
        "shooting",
        &shooting,
        "1",
        "1: Newton shooting, 0: plain cycling",
    )?;

    Ok(())
}
