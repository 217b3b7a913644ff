//! The HDF5 file of a sweep (or of one shard of it), and reading it back for `merge` and
//! `missing`.
//!
//! Built with the helpers of [`crate::io::h5`] (dimension scales, CF `units`/`long_name`),
//! so xarray opens `/runs` with the dimension `run`. Layout:
//!
//! ```text
//! /             attributes: Conventions, title, software, sundials_version, model, history (str);
//!                 spec_hash (str)      identity of the sweep (spec + base config texts)
//!                 runs (i64)           runs in the whole sweep
//!                 shard_index, shard_count (i64)   0 and 1 for a whole sweep or a merge
//!                 run_start, run_stop (i64)        the block of runs this file holds
//!                 complete (u8)        1 when no run of the block is pending
//!                 ok, not_steady, failed, pending (i64)   counts of the rows' status
//!                 save_series (u8)
//! /spec         attributes (str): input (the spec's text), base (the base config's text)
//! /runs         one row per run of the block:
//!                 run(run)        i64  global run index (dimension scale)
//!                 <KEY>(run)      the value of each varied config key, named by the key
//!                                 (f64, i64, u8 for booleans, or str), e.g. excitation.u_max
//!                 status(run)     str  ok | not_steady | failed | pending
//!                 error(run)      str  why the run failed or is not steady ("" when ok)
//!                 steady(run)     u8   1 when status is ok
//!                 p_star, work, residual, p_star_change, lh_min, lh_max, vh_min, vh_max (f64;
//!                                 NaN when failed or pending, declared: _FillValue = NaN)
//!                 cycles, steady_cycle, steps, rhs_evals, rhs_evals_jac, jac_evals,
//!                 lin_setups, err_test_fails, nonlin_iters, nonlin_conv_fails, root_evals,
//!                 quad_rhs_evals, reinits, edge_restarts, root_restarts, lingering_roots,
//!                 start (i64; -1 when not available, declared: _FillValue = -1)
//! /grid         (with --grid, whole sweeps only) the same result variables reshaped to the
//!               grid: one dimension per axis, in the spec's order. A single-key axis is a
//!               dimension named like its key (or its `name`) whose values are the key's
//!               values; a zipped axis is a dimension named by its `name` (default axisN),
//!               index 0..n-1, with one coordinate variable per zipped key along it.
//!               With --save-series also the saved cycles as arrays along the grid's
//!               dimensions and phase(phase) = j/N: time, u, every observable, cycle (NaN,
//!               or -1 for cycle, where a run has none; declared as _FillValue), when every
//!               saved cycle has the same number of samples.
//! /series/run_<i>   (with --save-series) the steady (last) cycle of run i, laid out as
//!               /steady_cycle of `workloop simulate` but along the dimension
//!               phase(phase) = j/N (the phase within the cycle, t = (n + j/N) T), with
//!               t(phase) (s since the start of the run) an auxiliary coordinate; u,
//!               observables, cycle along phase; and scalar variables run (i64) and <KEY>
//!               (the run's value of each varied key, typed as in /runs), auxiliary
//!               coordinates of every variable, so the groups stack along `run`.
//! ```
//!
//! Nothing time-dependent is stored (no wall times) except the root `history` line (the time
//! and command line of the process that wrote the file), so the same rows give the same file
//! but for `history`: a resumed or merged sweep equals an uninterrupted one run for run.

use super::h5::{
    attach, cf_attrs, context, create_file, dimension, fill_value, group, mark_scale, num_attr,
    provenance_attrs, read_column, read_f64_column, scalar, scalar_dataset, str_attr, time_name,
    variable, H5Result, TIME,
};
use super::run_h5::{write_series_along, SeriesAxis};
use crate::error::Error;
use crate::model::{Param, Quantity};
use crate::sim::TimeSeries;
use crate::sweep::row::{float_column_names, float_columns, Row, Series, Status, INT_COLUMNS};
use crate::sweep::spec::{Sweep, ValueKind, MAX_RUNS};
use crate::sweep::Shard;
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, File, Group, H5Type};
use ndarray::{ArrayD, IxDyn};
use std::path::Path;

fn vlen(s: &str) -> H5Result<VarLenUnicode> {
    context(s.parse::<VarLenUnicode>(), || format!("string {s:?}"))
}

fn vlens(v: &[&str]) -> H5Result<Vec<VarLenUnicode>> {
    v.iter().map(|s| vlen(s)).collect()
}

/// Writes the rows of `shard` (`rows[i]` is run `start + i`; `None` is pending) to `path`.
pub fn write_sweep(
    path: &Path,
    sweep: &Sweep,
    shard: Shard,
    rows: &[Option<Row>],
    save_series: bool,
    grid: bool,
) -> Result<(), Error> {
    let (start, stop) = shard.range(sweep.runs);
    assert_eq!(rows.len() as u64, stop - start, "rows of the whole block");
    let quantities = if save_series {
        sweep.observables()?
    } else {
        vec![]
    };
    let work_loop = sweep.work_loop()?;
    let params = sweep.config(0)?.params();
    create_file(path, |file| {
        write_all(
            file,
            sweep,
            shard,
            rows,
            (save_series, grid),
            (&quantities, &params),
            &work_loop,
        )
    })
}

fn write_all(
    file: &File,
    sweep: &Sweep,
    shard: Shard,
    rows: &[Option<Row>],
    (save_series, grid): (bool, bool),
    (quantities, params): (&[Quantity], &[Param]),
    work_loop: &(Quantity, Quantity),
) -> H5Result<()> {
    let (start, stop) = shard.range(sweep.runs);
    let count = |s: Status| -> i64 {
        rows.iter()
            .filter(|r| r.as_ref().map_or(Status::Pending, |r| r.status) == s)
            .count() as i64
    };
    provenance_attrs(
        file,
        "Sweep of work loops of a Hill-type muscle in series with a critically damped oscillator",
    )?;
    str_attr(file, "spec_hash", &sweep.hash)?;
    num_attr(file, "runs", sweep.runs as i64)?;
    num_attr(file, "shard_index", shard.index as i64)?;
    num_attr(file, "shard_count", shard.count as i64)?;
    num_attr(file, "run_start", start as i64)?;
    num_attr(file, "run_stop", stop as i64)?;
    let pending = count(Status::Pending);
    num_attr(file, "complete", u8::from(pending == 0))?;
    num_attr(file, "ok", count(Status::Ok))?;
    num_attr(file, "not_steady", count(Status::NotSteady))?;
    num_attr(file, "failed", count(Status::Failed))?;
    num_attr(file, "pending", pending)?;
    num_attr(file, "save_series", u8::from(save_series))?;
    let spec = group(file, "spec")?;
    str_attr(&spec, "input", &sweep.spec_text)?;
    str_attr(&spec, "base", &sweep.base_text)?;

    let g = group(file, "runs")?;
    let runs: Vec<i64> = (start as i64..stop as i64).collect();
    let run = dimension(&g, "run", &runs, "1", "run index in the sweep (from 0)")?;
    // The varied keys.
    for (k, a) in sweep.axes.iter().enumerate() {
        for d in &a.dims {
            let idx: Vec<usize> = (start..stop).map(|i| sweep.indices(i)[k]).collect();
            let long = format!("config key {} (varied)", d.key);
            key_variable(&g, &run, &d.key, d, &idx, (&long, params))?;
        }
    }
    str_attr(
        &g,
        "work_loop",
        &format!("{} {}", work_loop.0.name, work_loop.1.name),
    )?;
    columns(&g, &[&run], rows, work_loop)?;

    if grid {
        if shard.count != 1 {
            return Err(hdf5::Error::from(
                "--grid needs the whole sweep (merge the shards with --grid)",
            ));
        }
        let gg = group(file, "grid")?;
        let mut scales = Vec::new();
        for a in &sweep.axes {
            let all: Vec<usize> = (0..a.len()).collect();
            if a.zipped {
                let idx: Vec<i64> = (0..a.len() as i64).collect();
                let dim = dimension(
                    &gg,
                    &a.name,
                    &idx,
                    "1",
                    &format!("index along the zipped axis {}", a.name),
                )?;
                for d in &a.dims {
                    key_variable(
                        &gg,
                        &dim,
                        &d.key,
                        d,
                        &all,
                        (
                            &format!("config key {} (zipped along {})", d.key, a.name),
                            params,
                        ),
                    )?;
                }
                scales.push(dim);
            } else {
                let d = &a.dims[0];
                let ds = key_variable_raw(&gg, &a.name, d, &all)?;
                key_attrs(
                    &ds,
                    &d.key,
                    &format!("config key {} (varied)", d.key),
                    params,
                )?;
                mark_scale(&ds, &a.name)?;
                scales.push(ds);
            }
        }
        let refs: Vec<&Dataset> = scales.iter().collect();
        columns(&gg, &refs, rows, work_loop)?;
        if save_series {
            grid_series(&gg, &refs, rows, quantities, work_loop)?;
        }
        // The zipped keys are CF auxiliary coordinates of every variable on the grid.
        let zipped: Vec<&str> = sweep
            .axes
            .iter()
            .filter(|a| a.zipped)
            .flat_map(|a| a.dims.iter().map(|d| d.key.as_str()))
            .collect();
        if !zipped.is_empty() {
            add_coordinates(&gg, &zipped)?;
        }
    }

    if save_series {
        let sg = group(file, "series")?;
        let width = (sweep.runs.max(1) - 1).to_string().len();
        // Each run's group carries its run index and varied keys as scalar coordinates, so
        // that the groups stack along `run` (xr.concat(..., dim="run")).
        let mut coords = vec![work_loop.0.name, work_loop.1.name, "run"];
        for a in &sweep.axes {
            coords.extend(a.dims.iter().map(|d| d.key.as_str()));
        }
        for r in rows.iter().flatten() {
            if let Some(s) = &r.series {
                let ts = TimeSeries {
                    quantities: quantities.to_vec(),
                    t: s.t.clone(),
                    u: s.u.clone(),
                    cycle: s.cycle.clone(),
                    columns: s.columns.clone(),
                };
                let g = write_series_along(
                    &sg,
                    &format!("run_{:0width$}", r.run),
                    &ts,
                    &coords,
                    SeriesAxis::Phase,
                )?;
                scalar(
                    &g,
                    "run",
                    r.run as i64,
                    "1",
                    "run index in the sweep (from 0)",
                )?;
                let idx = sweep.indices(r.run);
                for (k, a) in sweep.axes.iter().enumerate() {
                    for d in &a.dims {
                        let ds = key_scalar(&g, d, idx[k])?;
                        key_attrs(
                            &ds,
                            &d.key,
                            &format!("config key {} (varied)", d.key),
                            params,
                        )?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// The saved cycles on the grid: every observable, u, time and cycle as an array along the
/// grid's dimensions and `phase` (j/N), NaN (-1 for cycle) where a run has no saved cycle,
/// declared as `_FillValue`. Written when every saved cycle has the same N samples (the
/// same `output.samples_per_cycle`); an observable whose name is taken by a result column
/// is left out (it is still in `/series/run_<i>`).
fn grid_series(
    g: &Group,
    dims: &[&Dataset],
    rows: &[Option<Row>],
    quantities: &[Quantity],
    work_loop: &(Quantity, Quantity),
) -> H5Result<()> {
    let series: Vec<Option<&Series>> = rows
        .iter()
        .map(|r| r.as_ref().and_then(|r| r.series.as_ref()))
        .collect();
    let lens: std::collections::BTreeSet<usize> =
        series.iter().flatten().map(|s| s.t.len()).collect();
    let n = match lens.iter().collect::<Vec<_>>()[..] {
        [&n] if n > 0 => n,
        _ => return Ok(()),
    };
    let phase: Vec<f64> = (0..n).map(|j| j as f64 / n as f64).collect();
    let p = dimension(
        g,
        "phase",
        &phase,
        "1",
        "phase within the cycle, (t - n T)/T",
    )?;
    let mut all: Vec<&Dataset> = dims.to_vec();
    all.push(&p);
    let taken = g.member_names()?;
    let floats = |get: &dyn Fn(&Series) -> &[f64]| -> Vec<f64> {
        series
            .iter()
            .flat_map(|s| match s {
                Some(s) => get(s).to_vec(),
                None => vec![f64::NAN; n],
            })
            .collect()
    };
    let coords = format!("{} {} {TIME}", work_loop.0.name, work_loop.1.name);
    let with = |ds: Dataset, coordinates: bool| -> H5Result<()> {
        fill_value(&ds, f64::NAN)?;
        if coordinates {
            str_attr(&ds, "coordinates", &coords)?;
        }
        Ok(())
    };
    with(
        nd_variable(
            g,
            &all,
            TIME,
            floats(&|s| &s.t),
            "s",
            "time since the start of the run",
        )?,
        false,
    )?;
    with(
        nd_variable(g, &all, "u", floats(&|s| &s.u), "1", "excitation u")?,
        true,
    )?;
    for (k, q) in quantities.iter().enumerate() {
        if taken.iter().any(|t| t == q.name) {
            continue;
        }
        let is_coord = q.name == work_loop.0.name || q.name == work_loop.1.name;
        let v = floats(&|s| &s.columns[k]);
        with(
            nd_variable(g, &all, q.name, v, q.units, q.long_name)?,
            !is_coord,
        )?;
    }
    let cycle: Vec<i64> = series
        .iter()
        .flat_map(|s| match s {
            Some(s) => s.cycle.iter().map(|&c| i64::from(c)).collect(),
            None => vec![INT_FILL; n],
        })
        .collect();
    let ds = nd_variable(g, &all, "cycle", cycle, "1", "cycle index n of the sample")?;
    fill_value(&ds, INT_FILL)?;
    str_attr(&ds, "coordinates", &coords)
}

/// Appends `names` to the `coordinates` attribute of every variable of `g` but the
/// dimensions (dimension scales) and the variables `names` themselves.
fn add_coordinates(g: &Group, names: &[&str]) -> H5Result<()> {
    for member in g.member_names()? {
        if names.contains(&member.as_str()) {
            continue;
        }
        let ds = match g.dataset(&member) {
            Ok(ds) => ds,
            Err(_) => continue,
        };
        let attrs = ds.attr_names()?;
        // A dimension scale (HDF5 marks it with the attribute CLASS).
        if attrs.iter().any(|a| a == "CLASS") {
            continue;
        }
        let mut list: Vec<String> = Vec::new();
        if attrs.iter().any(|a| a == "coordinates") {
            let old: VarLenUnicode = ds.attr("coordinates")?.read_scalar()?;
            list.extend(old.as_str().split_whitespace().map(str::to_string));
            ds.delete_attr("coordinates")?;
        }
        list.extend(names.iter().map(|n| n.to_string()));
        str_attr(&ds, "coordinates", &list.join(" "))?;
    }
    Ok(())
}

/// The value `j` of a varied key as a scalar dataset named by the key.
fn key_scalar(g: &Group, d: &crate::sweep::spec::Dim, j: usize) -> H5Result<Dataset> {
    let name = d.key.as_str();
    match d.kind {
        ValueKind::Float => scalar_dataset(g, name, d.floats()[j]),
        ValueKind::Integer => scalar_dataset(g, name, d.values[j].as_integer().unwrap_or(0)),
        ValueKind::Bool => {
            scalar_dataset(g, name, u8::from(d.values[j].as_bool().unwrap_or(false)))
        }
        ValueKind::Str => scalar_dataset(g, name, vlen(d.values[j].as_str().unwrap_or(""))?),
    }
}

/// An N-D dataset (contiguous) with its scales attached on each axis.
fn nd_variable<T: H5Type>(
    g: &Group,
    dims: &[&Dataset],
    name: &str,
    data: Vec<T>,
    units: &str,
    long_name: &str,
) -> H5Result<Dataset> {
    if dims.len() == 1 {
        return variable(g, dims[0], name, &data, units, long_name);
    }
    let shape: Vec<usize> = dims.iter().map(|d| d.size()).collect();
    let arr = context(ArrayD::from_shape_vec(IxDyn(&shape), data), || {
        format!("shaping {name} to the grid")
    })?;
    let ds = context(
        g.new_dataset_builder()
            .no_chunk()
            .with_data(&arr)
            .create(name),
        || format!("creating dataset {name}"),
    )?;
    cf_attrs(&ds, units, long_name)?;
    for (k, d) in dims.iter().enumerate() {
        attach(&ds, d, k as u32)?;
    }
    Ok(ds)
}

/// The placeholder of an integer column where the value is not available (pending, failed),
/// declared as its `_FillValue`.
const INT_FILL: i64 = -1;

/// The result columns along `dims` (rows in run order).
fn columns(
    g: &Group,
    dims: &[&Dataset],
    rows: &[Option<Row>],
    work_loop: &(Quantity, Quantity),
) -> H5Result<()> {
    let status: Vec<&str> = rows
        .iter()
        .map(|r| r.as_ref().map_or(Status::Pending, |r| r.status).name())
        .collect();
    let error: Vec<&str> = rows
        .iter()
        .map(|r| r.as_ref().map_or("", |r| r.error.as_str()))
        .collect();
    nd_variable(
        g,
        dims,
        "status",
        vlens(&status)?,
        "1",
        "how the run ended: ok, not_steady, failed or pending",
    )?;
    nd_variable(
        g,
        dims,
        "error",
        vlens(&error)?,
        "1",
        "why the run failed or is not steady (empty when ok)",
    )?;
    let steady: Vec<u8> = status.iter().map(|s| u8::from(*s == "ok")).collect();
    nd_variable(
        g,
        dims,
        "steady",
        steady,
        "1",
        "1 when the steady-state criterion was met",
    )?;
    for (c, (name, units, long)) in float_columns(&work_loop.0, &work_loop.1).iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r.as_ref().map_or(f64::NAN, |r| r.floats[c]))
            .collect();
        fill_value(&nd_variable(g, dims, name, v, units, long)?, f64::NAN)?;
    }
    for (c, (name, long)) in INT_COLUMNS.iter().enumerate() {
        let v: Vec<i64> = rows
            .iter()
            .map(|r| r.as_ref().map_or(INT_FILL, |r| r.ints[c]))
            .collect();
        fill_value(&nd_variable(g, dims, name, v, "1", long)?, INT_FILL)?;
    }
    Ok(())
}

fn key_variable_raw(
    g: &Group,
    name: &str,
    d: &crate::sweep::spec::Dim,
    idx: &[usize],
) -> H5Result<Dataset> {
    let builder = || g.new_dataset_builder().no_chunk();
    let what = || format!("creating dataset {name}");
    Ok(match d.kind {
        ValueKind::Float => {
            let v: Vec<f64> = idx.iter().map(|&j| d.floats()[j]).collect();
            context(builder().with_data(&v).create(name), what)?
        }
        ValueKind::Integer => {
            let v: Vec<i64> = idx
                .iter()
                .map(|&j| d.values[j].as_integer().unwrap_or(0))
                .collect();
            context(builder().with_data(&v).create(name), what)?
        }
        ValueKind::Bool => {
            let v: Vec<u8> = idx
                .iter()
                .map(|&j| u8::from(d.values[j].as_bool().unwrap_or(false)))
                .collect();
            context(builder().with_data(&v).create(name), what)?
        }
        ValueKind::Str => {
            let v: Vec<VarLenUnicode> = idx
                .iter()
                .map(|&j| vlen(d.values[j].as_str().unwrap_or("")))
                .collect::<H5Result<_>>()?;
            context(builder().with_data(&v).create(name), what)?
        }
    })
}

/// The CF attributes of a varied key's variable: a declared parameter's units and meaning,
/// else "1" and `long_name`.
fn key_attrs(ds: &Dataset, key: &str, long_name: &str, params: &[Param]) -> H5Result<()> {
    match params.iter().find(|p| p.key == key) {
        Some(p) => cf_attrs(ds, p.units, &format!("{} ({long_name})", p.long_name)),
        None => cf_attrs(ds, "1", long_name),
    }
}

fn key_variable(
    g: &Group,
    dim: &Dataset,
    name: &str,
    d: &crate::sweep::spec::Dim,
    idx: &[usize],
    (long_name, params): (&str, &[Param]),
) -> H5Result<()> {
    let ds = key_variable_raw(g, name, d, idx)?;
    key_attrs(&ds, name, long_name, params)?;
    attach(&ds, dim, 0)
}

/// A sweep file read back.
#[derive(Debug)]
pub struct SweepFile {
    /// Identity of the sweep (hash of the spec and base config texts).
    pub spec_hash: String,
    /// Runs in the whole sweep.
    pub runs: u64,
    /// Which shard the file holds (index 0 of 1 for a whole sweep or a merge).
    pub shard: Shard,
    /// First run of the block the file holds.
    pub run_start: u64,
    /// One past the last run of the block.
    pub run_stop: u64,
    /// No run of the block is pending.
    pub complete: bool,
    /// The steady cycle of each run is stored (`--save-series`).
    pub save_series: bool,
    /// The sweep spec's text.
    pub spec_text: String,
    /// The base config's text.
    pub base_text: String,
    /// The rows that are not pending, in run order (only when asked for).
    pub rows: Vec<Row>,
}

fn read_attr_str(loc: &hdf5::Location, name: &str) -> H5Result<String> {
    let v: VarLenUnicode = loc.attr(name)?.read_scalar()?;
    Ok(v.as_str().to_string())
}

fn read_attr_i64(loc: &hdf5::Location, name: &str) -> H5Result<i64> {
    loc.attr(name)?.read_scalar::<i64>()
}

/// Reads a sweep file's identity (and its rows when `rows`); an error says the file is not
/// a workloop sweep file.
pub fn read_sweep(path: &Path, rows: bool) -> Result<SweepFile, Error> {
    let kind = if rows {
        super::guard::Kind::Sweep
    } else {
        super::guard::Kind::SweepHead
    };
    super::guard::check(path, kind, &[])?;
    let bad = |m: String| Error::input(path, m);
    let file = File::open(path).map_err(|e| bad(format!("cannot open as HDF5: {e}")))?;
    let head = (|| -> H5Result<SweepFile> {
        let spec = file.group("spec")?;
        // Every count is checked against what a sweep can be before it sizes anything.
        let count = |name: &str, lo: i64, hi: i64| -> H5Result<u64> {
            let v = read_attr_i64(&file, name)?;
            if (lo..=hi).contains(&v) {
                Ok(v as u64)
            } else {
                Err(hdf5::Error::from(format!(
                    "attribute {name} = {v}: must be in [{lo}, {hi}]"
                )))
            }
        };
        let max = MAX_RUNS as i64;
        let runs = count("runs", 1, max)?;
        let shard = Shard {
            count: count("shard_count", 1, max)?,
            index: count("shard_index", 0, max - 1)?,
        };
        let (run_start, run_stop) = (count("run_start", 0, max)?, count("run_stop", 0, max)?);
        if shard.index >= shard.count || (run_start, run_stop) != shard.range(runs) {
            return Err(hdf5::Error::from(format!(
                "attributes run_start, run_stop = [{run_start}, {run_stop}): shard {} of {} of {runs} runs is the block [{}, {})",
                shard.index,
                shard.count,
                shard.range(runs).0,
                shard.range(runs).1
            )));
        }
        Ok(SweepFile {
            spec_hash: read_attr_str(&file, "spec_hash")?,
            runs,
            shard,
            run_start,
            run_stop,
            complete: file.attr("complete")?.read_scalar::<u8>()? == 1,
            save_series: file.attr("save_series")?.read_scalar::<u8>()? == 1,
            spec_text: read_attr_str(&spec, "input")?,
            base_text: read_attr_str(&spec, "base")?,
            rows: vec![],
        })
    })()
    .map_err(|e| bad(format!("is not a workloop sweep file: {e}")))?;
    let mut out = head;
    if rows {
        out.rows = read_rows(&file, out.save_series, (out.run_start, out.run_stop))
            .map_err(|e| bad(format!("cannot read its rows: {e}")))?;
    }
    Ok(out)
}

fn read_rows(file: &File, save_series: bool, (start, stop): (u64, u64)) -> H5Result<Vec<Row>> {
    let g = file.group("runs")?;
    // Each column's declared size, checked before it is read: one row per run of the block.
    let n = (stop - start) as usize;
    let column = |name: &str| -> H5Result<Dataset> {
        let ds = g.dataset(name)?;
        if ds.shape() != [n] {
            return Err(hdf5::Error::from(format!(
                "runs/{name} has shape {:?}; the block [{start}, {stop}) has {n} runs",
                ds.shape()
            )));
        }
        Ok(ds)
    };
    let run: Vec<i64> = read_column(&column("run")?, Some(n))?;
    if run
        .iter()
        .enumerate()
        .any(|(i, &r)| r != start as i64 + i as i64)
    {
        return Err(hdf5::Error::from(format!(
            "runs/run is not the block [{start}, {stop}) in order"
        )));
    }
    let status: Vec<VarLenUnicode> = read_column(&column("status")?, Some(n))?;
    let error: Vec<VarLenUnicode> = read_column(&column("error")?, Some(n))?;
    // The names of the work loop's observables, as the writer stored them.
    let axes = read_attr_str(&g, "work_loop")?;
    let (length, velocity) = axes.split_once(' ').ok_or_else(|| {
        hdf5::Error::from(format!("runs: work_loop = {axes:?}: expected two names"))
    })?;
    let floats: Vec<Vec<f64>> = float_column_names(length, velocity)
        .iter()
        .map(|name| read_f64_column(&column(name)?, Some(n)))
        .collect::<H5Result<_>>()?;
    let ints: Vec<Vec<i64>> = INT_COLUMNS
        .iter()
        .map(|(name, _)| read_column::<i64>(&column(name)?, Some(n)))
        .collect::<H5Result<_>>()?;
    let series_group = if save_series {
        Some(file.group("series")?)
    } else {
        None
    };
    let names = series_group
        .as_ref()
        .map(|s| s.member_names())
        .transpose()?
        .unwrap_or_default();
    let mut rows = Vec::new();
    for (i, &r) in run.iter().enumerate() {
        let st = Status::from_name(status[i].as_str()).ok_or_else(|| {
            hdf5::Error::from(format!("run {r}: unknown status {}", status[i].as_str()))
        })?;
        if st == Status::Pending {
            continue;
        }
        let series = match &series_group {
            Some(sg) => {
                let name = names.iter().find(|n| {
                    n.strip_prefix("run_")
                        .and_then(|x| x.parse::<u64>().ok())
                        .is_some_and(|x| x == r as u64)
                });
                match name {
                    Some(n) => Some(read_series(&sg.group(n)?)?),
                    None => None,
                }
            }
            None => None,
        };
        rows.push(Row {
            run: r as u64,
            status: st,
            error: error[i].as_str().to_string(),
            floats: floats.iter().map(|c| c[i]).collect(),
            ints: ints.iter().map(|c| c[i]).collect(),
            series,
        });
    }
    Ok(rows)
}

fn read_series(g: &Group) -> H5Result<Series> {
    let t: Vec<f64> = read_column(&g.dataset(time_name(g).unwrap_or(TIME))?, None)?;
    let same = |name: &str| -> H5Result<Dataset> {
        let ds = g.dataset(name)?;
        if ds.shape() != [t.len()] {
            return Err(hdf5::Error::from(format!(
                "{}/{name} has shape {:?}, time has {}",
                g.name(),
                ds.shape(),
                t.len()
            )));
        }
        Ok(ds)
    };
    let n = Some(t.len());
    let u: Vec<f64> = read_column(&same("u")?, n)?;
    let cycle: Vec<i64> = read_column(&same("cycle")?, n)?;
    // The observables, in the model's order as the writer recorded it (a group's member
    // order is alphabetical).
    let names = read_attr_str(g, "observables")?;
    let columns = names
        .split_whitespace()
        .map(|q| read_column::<f64>(&same(q)?, n))
        .collect::<H5Result<_>>()?;
    Ok(Series {
        t,
        u,
        cycle: cycle.into_iter().map(|c| c as u32).collect(),
        columns,
    })
}
