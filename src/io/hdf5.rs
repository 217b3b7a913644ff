//! The HDF5 output of one run: self-describing, netCDF-4 compatible, reproducible bit for bit.
//!
//! Every table is stored as one 1-D dataset per column, labelled by an HDF5 dimension scale
//! (so xarray, h5netcdf and netCDF-C read named dimensions, never `phony_dim_N`), and every
//! variable has CF `units` and `long_name` attributes. String attributes are variable-length
//! UTF-8 (h5py reads them as `str`). Nothing time-dependent is stored: no timestamps, no
//! wall time, object modification times switched off, so the same run gives the same bytes.
//!
//! Layout (`(n)` is a dimension of length n; `i64`, `i8`, `u8` are integer types, all other
//! numbers are `f64`):
//!
//! ```text
//! /                         attributes:
//!                             title             str
//!                             software          str   "workloop <version>"
//!                             sundials_version  str   SUNDIALS the solver was built against
//!                             model             str   "Ross, Nigam & Wakeling 2018, PLoS Comput Biol 14(4): e1006123"
//!                             steady            u8    1 if the steady-state criterion was met, else 0
//!                             steady_cycle      i64   first cycle that met it, -1 when not steady
//!                             p_star            f64   P* of the last cycle (W kg-1)
//!                             work              f64   work of the last cycle (J)
//!                             cycles            i64   number of cycles simulated
//!                             initial_state     str   what the initial state is
//! /config                   attributes (str):
//!                             input             the configuration file's text, verbatim
//!                             effective         the effective configuration (defaults filled in, overrides applied), TOML
//!                             overrides         the --set overrides as given, one per line
//! /parameters               scalar f64 datasets, each with units and long_name:
//!                             l0 (m), l_tot (m), area (m2), f0 (N), muscle_mass (kg),
//!                             v_scale (m s-1), strain_rate_max (s-1), tau_act (s), beta (1),
//!                             sigma0 (Pa), rho (kg m-3), aspect_ratio (1), lambda (1),
//!                             m (kg), k (N m-1), b (N s m-1), x0 (m), c1 (1), c2 (kg N-1), c3 (1),
//!                             f_d (Hz), frequency (Hz), duty (1), u_max (1)
//!                           (muscle quantities at the scaled size lambda; m, k, b, x0 of the oscillator)
//! /curves/<name>            for name in force_velocity, active_force_length, passive_force_length:
//!                             point(n)   i64   control point index 0..n-1 (dimension scale)
//!                             x(point)   f64   control point x (vh or lh), units "1"
//!                             y(point)   f64   control point y (FV, FA or FP), units "1"
//! /solver                   attributes: method (str), nonlinear (str), rtol (f64),
//!                             atol (f64, the scalar config value, in units of each state's scale),
//!                             steady_tol (f64), max_cycles (i64), max_steps (i64),
//!                             quad_err_con (u8), kink_restart (u8)
//!                           scalar i64 datasets, units "1": steps, rhs_evals, rhs_evals_jac,
//!                             jac_evals, lin_setups, err_test_fails, nonlin_iters,
//!                             nonlin_conv_fails, root_evals, quad_rhs_evals, reinits,
//!                             edge_restarts, root_restarts
//! /steady_cycle             the last cycle's samples (the steady cycle when steady):
//!                             time(time)  f64   s (dimension scale)
//!                             u(time)     f64   excitation, 1
//!                             <q>(time)   f64   every model observable q, with its units and
//!                                               long_name (a, l_m, v_m, F_m, FA, FV, FP, power,
//!                                               lh, vh, F_norm for the paper's model)
//!                             cycle(time) i64   cycle index n of each sample
//! /whole_run                the whole run from rest, as /steady_cycle (only with output.whole_run)
//! /cycles                   one entry per simulated cycle:
//!                             cycle(cycle)          i64  cycle index n (dimension scale)
//!                             t_start(cycle)        f64  s
//!                             work(cycle)           f64  J
//!                             p_star(cycle)         f64  W kg-1
//!                             residual(cycle)       f64  1
//!                             p_star_change(cycle)  f64  1 (NaN for the first cycle)
//!                             crossings(cycle)      i64  1
//!                             n_turns(cycle)        i64  1
//!                             lh_min, lh_max(cycle) f64  1
//!                             vh_min, vh_max(cycle) f64  1
//!                             <s>_start, <s>_end(cycle)  f64  state s at the cycle's start and
//!                                                        end, with its units (a, x, xdot)
//! /turns                    every turn (v_m = 0) of the run, in time order:
//!                             turn(turn)   i64  turn index 0..n-1 (dimension scale)
//!                             t(turn)      f64  s
//!                             cycle(turn)  i64  cycle the turn is in
//!                             kind(turn)   i8   -1 shortening starts, +1 lengthening starts
//!                                               (CF flag_values [-1, 1],
//!                                               flag_meanings "shortening_start lengthening_start")
//!                             lh(turn)     f64  1, normalised length at the turn
//! ```
//!
//! Every 1-D variable has its group's dimension scale attached on axis 0. A dimension may be
//! empty (a run without turns): its datasets then have length 0 and are still labelled.

use std::path::Path;

use ::hdf5::types::VarLenUnicode;
use ::hdf5::{Dataset, File, Group, H5Type, Location};

use crate::config::LoadedConfig;
use crate::error::Error;
use crate::ffi::h5ds;
use crate::model::curves::CurveKind;
use crate::model::system::MuscleOscillator;
use crate::model::Model;
use crate::sim::{RunResult, Settings, TimeSeries, TurnKind};
use crate::solver::SolverStats;

pub(crate) type H5Result<T> = ::hdf5::Result<T>;

/// The paper the model comes from, as stored in the root attribute `model`.
pub const MODEL_REFERENCE: &str = "Ross, Nigam & Wakeling 2018, PLoS Comput Biol 14(4): e1006123";

/// Writes the run into `path`, creating or truncating it. The file is reproducible: the same
/// inputs give the same bytes.
pub fn write_run(
    path: &Path,
    config: &LoadedConfig,
    model: &MuscleOscillator,
    settings: &Settings,
    result: &RunResult,
) -> Result<(), Error> {
    let fail = |message: String| Error::Hdf5 {
        path: path.display().to_string(),
        message,
    };
    if result.cycles.is_empty() {
        return Err(fail("the run has no cycles to write".into()));
    }
    create_file(path, |file| {
        write_all(file, config, model, settings, result)
    })
}

/// Creates (or truncates) the HDF5 file at `path` with object times switched off (so that
/// the same contents give the same bytes), lets `write` fill it, and closes it. Every
/// failure becomes [`Error::Hdf5`] naming the path.
pub(crate) fn create_file(
    path: &Path,
    write: impl FnOnce(&File) -> H5Result<()>,
) -> Result<(), Error> {
    let fail = |message: String| Error::Hdf5 {
        path: path.display().to_string(),
        message,
    };
    let file = File::with_options()
        .with_fcpl(|p| p.obj_track_times(false))
        .create(path)
        .map_err(|e| fail(format!("cannot create the file: {e}")))?;
    write(&file).map_err(|e| fail(e.to_string()))?;
    file.close()
        .map_err(|e| fail(format!("cannot close the file: {e}")))
}

/// The attributes every workloop file starts with: what it is and what made it.
pub(crate) fn provenance_attrs(file: &Group, title: &str) -> H5Result<()> {
    str_attr(file, "title", title)?;
    str_attr(
        file,
        "software",
        &format!("workloop {}", env!("CARGO_PKG_VERSION")),
    )?;
    str_attr(file, "sundials_version", crate::ffi::SUNDIALS_VERSION)?;
    str_attr(file, "model", MODEL_REFERENCE)
}

/// Everything of one run into `file` (the file's root, or a group of a larger file).
pub(crate) fn write_all(
    file: &Group,
    config: &LoadedConfig,
    model: &MuscleOscillator,
    settings: &Settings,
    result: &RunResult,
) -> H5Result<()> {
    write_root_attrs(file, result)?;
    write_config(file, config)?;
    write_parameters(file, config, model, settings)?;
    write_curves(file, model)?;
    write_solver(file, config, settings, result)?;
    write_series(file, "steady_cycle", &result.steady_series)?;
    if let Some(whole) = &result.whole_run {
        write_series(file, "whole_run", whole)?;
    }
    write_cycles(file, model, result)?;
    write_turns(file, result)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Building blocks.

/// `what` failed: prefixes the error with the object it was about.
pub(crate) fn context<T, E: std::fmt::Display>(
    r: Result<T, E>,
    what: impl FnOnce() -> String,
) -> H5Result<T> {
    r.map_err(|e| ::hdf5::Error::from(format!("{}: {e}", what())))
}

fn child_path(loc: &Location, name: &str) -> String {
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

/// A scalar dataset with CF attributes.
fn scalar<T: H5Type>(
    g: &Group,
    name: &str,
    value: T,
    units: &str,
    long_name: &str,
) -> H5Result<()> {
    let what = || format!("creating dataset {}", child_path(g, name));
    let ds = context(g.new_dataset::<T>().shape(()).create(name), what)?;
    context(ds.write_scalar(&value), what)?;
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

/// A dimension: a 1-D dataset named like the dimension and marked as its scale.
pub(crate) fn dimension<T: H5Type>(
    g: &Group,
    name: &str,
    data: &[T],
    units: &str,
    long_name: &str,
) -> H5Result<Dataset> {
    let ds = dataset(g, name, data, units, long_name)?;
    context(h5ds::set_scale(&ds, name), || {
        format!("marking {} as a dimension scale", ds.name())
    })?;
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
    context(h5ds::attach_scale(&ds, dim, 0), || {
        format!("attaching dimension {} to {}", dim.name(), ds.name())
    })?;
    Ok(ds)
}

fn index_vec(n: usize) -> Vec<i64> {
    (0..n as i64).collect()
}

pub(crate) fn flag(b: bool) -> u8 {
    u8::from(b)
}

// ---------------------------------------------------------------------------------------------
// The groups.

fn write_root_attrs(file: &Group, result: &RunResult) -> H5Result<()> {
    let last = result.last();
    provenance_attrs(
        file,
        "Work loop of a Hill-type muscle in series with a critically damped oscillator",
    )?;
    num_attr(file, "steady", flag(result.steady))?;
    num_attr(
        file,
        "steady_cycle",
        result.steady_cycle.map_or(-1, i64::from),
    )?;
    num_attr(file, "p_star", last.p_star)?;
    num_attr(file, "work", last.work)?;
    num_attr(file, "cycles", result.cycles.len() as i64)?;
    str_attr(file, "initial_state", &result.initial_state_description)
}

fn write_config(file: &Group, config: &LoadedConfig) -> H5Result<()> {
    let g = group(file, "config")?;
    str_attr(&g, "input", &config.source_text)?;
    str_attr(&g, "effective", &config.effective_toml())?;
    str_attr(&g, "overrides", &config.overrides.join("\n"))
}

fn write_parameters(
    file: &Group,
    config: &LoadedConfig,
    model: &MuscleOscillator,
    settings: &Settings,
) -> H5Result<()> {
    let g = group(file, "parameters")?;
    let p = &model.muscle.params;
    let geo = &model.muscle.geometry;
    let act = &model.muscle.activation;
    let osc = &model.oscillator;
    let o = &config.config.oscillator;
    let w = &settings.wave;
    let rows: [(&str, f64, &str, &str); 24] = [
        (
            "l0",
            geo.l0,
            "m",
            "optimal muscle length l0 (at scale lambda)",
        ),
        (
            "l_tot",
            geo.l_tot,
            "m",
            "total length of muscle and oscillator, l_tot = 2 l0",
        ),
        (
            "area",
            geo.area,
            "m2",
            "muscle cross-sectional area A = pi/4 (l0/R)^2",
        ),
        ("f0", geo.f0, "N", "maximum isometric force F0 = sigma0 A"),
        ("muscle_mass", geo.mass, "kg", "muscle mass m_m = rho l0 A"),
        ("v_scale", geo.v_scale, "m s-1", "velocity scale l0 eps0"),
        (
            "strain_rate_max",
            p.strain_rate_max,
            "s-1",
            "maximum shortening strain rate eps0",
        ),
        (
            "tau_act",
            act.tau_act,
            "s",
            "activation time constant tau_act",
        ),
        (
            "beta",
            act.beta,
            "1",
            "ratio of the activation to the deactivation time constant",
        ),
        ("sigma0", p.sigma0, "Pa", "maximum isometric stress sigma0"),
        ("rho", p.rho, "kg m-3", "muscle density rho"),
        (
            "aspect_ratio",
            p.aspect_ratio,
            "1",
            "muscle aspect ratio R = l0 / diameter",
        ),
        ("lambda", p.lambda, "1", "geometric scale factor lambda"),
        ("m", osc.m, "kg", "oscillator mass m"),
        ("k", osc.k, "N m-1", "oscillator stiffness k"),
        ("b", osc.b, "N s m-1", "oscillator damping b (critical)"),
        ("x0", osc.x0, "m", "oscillator resting length x0"),
        (
            "c1",
            o.c1,
            "1",
            "ratio of the oscillator's natural frequency to f_d",
        ),
        (
            "c2",
            o.c2,
            "kg N-1",
            "oscillator mass per unit root-model isometric force",
        ),
        (
            "c3",
            o.c3,
            "1",
            "oscillator resting length as a fraction of l_tot - l0",
        ),
        (
            "f_d",
            config.f_d(),
            "Hz",
            "frequency the oscillator is tuned to, f_d",
        ),
        ("frequency", w.frequency, "Hz", "excitation frequency f"),
        (
            "duty",
            w.duty,
            "1",
            "duty cycle D: on-fraction of each excitation cycle",
        ),
        ("u_max", w.u_max, "1", "excitation amplitude u_max"),
    ];
    for (name, value, units, long_name) in rows {
        scalar(&g, name, value, units, long_name)?;
    }
    Ok(())
}

fn write_curves(file: &Group, model: &MuscleOscillator) -> H5Result<()> {
    let curves = group(file, "curves")?;
    for kind in CurveKind::ALL {
        let (x_name, y_name) = match kind {
            CurveKind::ForceVelocity => {
                ("normalised muscle velocity vh", "force-velocity factor FV")
            }
            CurveKind::ActiveForceLength => (
                "normalised muscle length lh",
                "active force-length factor FA",
            ),
            CurveKind::PassiveForceLength => (
                "normalised muscle length lh",
                "passive force-length factor FP",
            ),
        };
        let points = model.muscle.curves.get(kind).points();
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let g = group(&curves, kind.name())?;
        let point = dimension(
            &g,
            "point",
            &index_vec(points.len()),
            "1",
            "control point index",
        )?;
        variable(
            &g,
            &point,
            "x",
            &xs,
            "1",
            &format!("control point x ({x_name})"),
        )?;
        variable(
            &g,
            &point,
            "y",
            &ys,
            "1",
            &format!("control point y ({y_name})"),
        )?;
    }
    Ok(())
}

/// The serde name of a config enum (`bdf`, `fixed_point`, ...), as written in the TOML.
fn serde_name<T: serde::Serialize>(value: &T) -> H5Result<String> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => Ok(s),
        Ok(other) => Ok(other.to_string()),
        Err(e) => Err(::hdf5::Error::from(format!(
            "cannot name a solver option: {e}"
        ))),
    }
}

fn write_solver(
    file: &Group,
    config: &LoadedConfig,
    settings: &Settings,
    result: &RunResult,
) -> H5Result<()> {
    let g = group(file, "solver")?;
    let s = &settings.solver;
    str_attr(&g, "method", &serde_name(&s.method)?)?;
    str_attr(&g, "nonlinear", &serde_name(&s.nonlinear)?)?;
    num_attr(&g, "rtol", s.rtol)?;
    num_attr(&g, "atol", config.config.solver.atol)?;
    num_attr(&g, "steady_tol", settings.steady_tol)?;
    num_attr(&g, "max_cycles", i64::from(settings.max_cycles))?;
    num_attr(&g, "max_steps", s.max_steps)?;
    num_attr(&g, "quad_err_con", flag(s.quad_err_con))?;
    num_attr(&g, "kink_restart", flag(settings.kink_restart))?;

    // Destructured so that a new counter cannot be forgotten here.
    let SolverStats {
        steps,
        rhs_evals,
        rhs_evals_jac,
        jac_evals,
        lin_setups,
        err_test_fails,
        nonlin_iters,
        nonlin_conv_fails,
        root_evals,
        quad_rhs_evals,
        reinits,
    } = result.stats;
    let to_i64 = |v: u64| i64::try_from(v).unwrap_or(i64::MAX);
    let rows: [(&str, i64, &str); 13] = [
        ("steps", steps, "internal steps taken"),
        ("rhs_evals", rhs_evals, "right-hand side evaluations"),
        (
            "rhs_evals_jac",
            rhs_evals_jac,
            "right-hand side evaluations for difference-quotient Jacobians",
        ),
        ("jac_evals", jac_evals, "Jacobian evaluations"),
        ("lin_setups", lin_setups, "linear solver setups"),
        (
            "err_test_fails",
            err_test_fails,
            "local error test failures",
        ),
        ("nonlin_iters", nonlin_iters, "nonlinear solver iterations"),
        (
            "nonlin_conv_fails",
            nonlin_conv_fails,
            "nonlinear solver convergence failures",
        ),
        ("root_evals", root_evals, "root function evaluations"),
        (
            "quad_rhs_evals",
            quad_rhs_evals,
            "quadrature right-hand side evaluations",
        ),
        (
            "reinits",
            reinits,
            "integrator reinitialisations (CVodeReInit)",
        ),
        (
            "edge_restarts",
            to_i64(result.edge_restarts),
            "integrator restarts at excitation edges",
        ),
        (
            "root_restarts",
            to_i64(result.root_restarts),
            "integrator restarts at located roots (curve breakpoints and turns)",
        ),
    ];
    for (name, value, long_name) in rows {
        scalar(&g, name, value, "1", long_name)?;
    }
    Ok(())
}

pub(crate) fn write_series(file: &Group, name: &str, series: &TimeSeries) -> H5Result<()> {
    let g = group(file, name)?;
    let n = series.t.len();
    let same_length = series.u.len() == n
        && series.cycle.len() == n
        && series.columns.len() == series.quantities.len()
        && series.columns.iter().all(|c| c.len() == n);
    if !same_length {
        return Err(::hdf5::Error::from(format!(
            "{}: time series columns of unequal length",
            g.name()
        )));
    }
    let time = dimension(&g, "time", &series.t, "s", "time")?;
    variable(&g, &time, "u", &series.u, "1", "excitation u")?;
    for (q, column) in series.quantities.iter().zip(&series.columns) {
        variable(&g, &time, q.name, column, q.units, q.long_name)?;
    }
    let cycle: Vec<i64> = series.cycle.iter().map(|&c| i64::from(c)).collect();
    variable(
        &g,
        &time,
        "cycle",
        &cycle,
        "1",
        "cycle index n of the sample",
    )?;
    Ok(())
}

fn write_cycles(file: &Group, model: &MuscleOscillator, result: &RunResult) -> H5Result<()> {
    let g = group(file, "cycles")?;
    let cs = &result.cycles;
    let col = |f: &dyn Fn(&crate::sim::CycleRecord) -> f64| cs.iter().map(f).collect::<Vec<f64>>();
    let icol = |f: &dyn Fn(&crate::sim::CycleRecord) -> i64| cs.iter().map(f).collect::<Vec<i64>>();
    let cycle = dimension(
        &g,
        "cycle",
        &icol(&|c| i64::from(c.index)),
        "1",
        "cycle index n (from 0)",
    )?;
    let v = |name: &str, data: &[f64], units: &str, long_name: &str| {
        variable(&g, &cycle, name, data, units, long_name).map(drop)
    };
    v(
        "t_start",
        &col(&|c| c.t_start),
        "s",
        "start time of the cycle, n T",
    )?;
    v(
        "work",
        &col(&|c| c.work),
        "J",
        "work done by the muscle over the cycle",
    )?;
    v(
        "p_star",
        &col(&|c| c.p_star),
        "W kg-1",
        "mass-specific power P* = f W / m_m",
    )?;
    v(
        "residual",
        &col(&|c| c.residual),
        "1",
        "largest scaled state change over the cycle",
    )?;
    v(
        "p_star_change",
        &col(&|c| c.p_star_change),
        "1",
        "relative change of P* from the previous cycle (NaN for the first)",
    )?;
    variable(
        &g,
        &cycle,
        "crossings",
        &icol(&|c| i64::from(c.crossings)),
        "1",
        "curve breakpoints crossed",
    )?;
    variable(
        &g,
        &cycle,
        "n_turns",
        &icol(&|c| c.turns.len() as i64),
        "1",
        "turns (v_m = 0) in the cycle",
    )?;
    v(
        "lh_min",
        &col(&|c| c.lh_range.0),
        "1",
        "smallest normalised muscle length l_m/l0 in the cycle",
    )?;
    v(
        "lh_max",
        &col(&|c| c.lh_range.1),
        "1",
        "largest normalised muscle length l_m/l0 in the cycle",
    )?;
    v(
        "vh_min",
        &col(&|c| c.vh_range.0),
        "1",
        "smallest normalised muscle velocity in the cycle",
    )?;
    v(
        "vh_max",
        &col(&|c| c.vh_range.1),
        "1",
        "largest normalised muscle velocity in the cycle",
    )?;
    for (i, s) in model.states().iter().enumerate() {
        let q = &s.quantity;
        let pick = |state: &dyn Fn(&crate::sim::CycleRecord) -> &Vec<f64>| -> H5Result<Vec<f64>> {
            cs.iter()
                .map(|c| {
                    state(c).get(i).copied().ok_or_else(|| {
                        ::hdf5::Error::from(format!(
                            "cycle {}: state has no component {i} ({})",
                            c.index, q.name
                        ))
                    })
                })
                .collect()
        };
        let start = pick(&|c| &c.state_start)?;
        let end = pick(&|c| &c.state_end)?;
        v(
            &format!("{}_start", q.name),
            &start,
            q.units,
            &format!("{} at the start of the cycle", q.long_name),
        )?;
        v(
            &format!("{}_end", q.name),
            &end,
            q.units,
            &format!("{} at the end of the cycle", q.long_name),
        )?;
    }
    Ok(())
}

fn write_turns(file: &Group, result: &RunResult) -> H5Result<()> {
    let g = group(file, "turns")?;
    let (mut t, mut cycle, mut kind, mut lh) = (vec![], vec![], vec![], vec![]);
    for c in &result.cycles {
        for turn in &c.turns {
            t.push(turn.t);
            cycle.push(i64::from(c.index));
            kind.push(match turn.kind {
                TurnKind::ShorteningStart => -1i8,
                TurnKind::LengtheningStart => 1i8,
            });
            lh.push(turn.lh);
        }
    }
    let turn = dimension(
        &g,
        "turn",
        &index_vec(t.len()),
        "1",
        "turn index (from 0, in time order)",
    )?;
    variable(&g, &turn, "t", &t, "s", "time of the turn (v_m = 0)")?;
    variable(&g, &turn, "cycle", &cycle, "1", "cycle index n of the turn")?;
    let k = variable(&g, &turn, "kind", &kind, "1", "direction of the turn")?;
    array_attr(&k, "flag_values", &[-1i8, 1i8])?;
    str_attr(&k, "flag_meanings", "shortening_start lengthening_start")?;
    variable(
        &g,
        &turn,
        "lh",
        &lh,
        "1",
        "normalised muscle length l_m/l0 at the turn",
    )?;
    Ok(())
}
