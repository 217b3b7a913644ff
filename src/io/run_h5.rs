//! The HDF5 output of one run: self-describing, netCDF-4 compatible, reproducible bit for bit.
//!
//! Every table is stored as one 1-D dataset per column, labelled by an HDF5 dimension scale
//! (so xarray, h5netcdf and netCDF-C read named dimensions, never `phony_dim_N`), and every
//! variable has CF `units` and `long_name` attributes. String attributes are variable-length
//! UTF-8 (h5py reads them as `str`). Nothing time-dependent is stored but the root `history`
//! line (the time and command line of the writing process, the time fixed by
//! `SOURCE_DATE_EPOCH` when set): no wall time, object modification times switched off, so
//! the same run with the same command line and `SOURCE_DATE_EPOCH` gives the same bytes.
//!
//! Layout (`(n)` is a dimension of length n; `i64`, `i8`, `u8` are integer types, all other
//! numbers are `f64`):
//!
//! ```text
//! /                         attributes:
//!                             Conventions       str   "CF-1.11"
//!                             title             str
//!                             software          str   "workloop <version>"
//!                             history           str   "<UTC time> workloop <version>: <command line>"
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
//!                             the derived quantities by their names: l0 (m), l_tot (m),
//!                             area (m2), f0 (N), muscle_mass (kg), v_scale (m s-1), m (kg),
//!                             k (N m-1), b (N s m-1), x0 (m) (muscle quantities at the scaled
//!                             size lambda; m, k, b, x0 of the oscillator);
//!                             the declared parameters by their config keys (as a sweep names
//!                             them), with attributes short_name (the JSON name) and symbol:
//!                             muscle.l0 (m), muscle.sigma0 (Pa), muscle.rho (kg m-3),
//!                             muscle.aspect_ratio, muscle.strain_rate_max (s-1),
//!                             muscle.tau_act (s), muscle.beta, scaling.lambda, oscillator.c1,
//!                             oscillator.c2 (kg N-1), oscillator.c3, oscillator.f_d (Hz),
//!                             excitation.frequency (Hz), excitation.duty, excitation.u_max,
//!                             with a pulse train excitation.pulse_frequency (Hz) and
//!                             excitation.pulse_width (s)
//! /curves/<name>            for name in force_velocity, active_force_length, passive_force_length:
//!                             point(n)   i64   control point index 0..n-1 (dimension scale)
//!                             x(point)   f64   control point x (vh or lh), units "1"
//!                             y(point)   f64   control point y (FV, FA or FP), units "1"
//! /solver                   attributes: method (str), nonlinear (str), rtol (f64),
//!                             atol (f64, the scalar config value, in units of each state's scale),
//!                             steady_tol (f64), max_cycles (i64), max_steps (i64),
//!                             quad_err_con (u8), kink_restart (u8), turn_restart (u8)
//!                           scalar i64 datasets, units "1": steps, rhs_evals, rhs_evals_jac,
//!                             jac_evals, lin_setups, err_test_fails, nonlin_iters,
//!                             nonlin_conv_fails, root_evals, quad_rhs_evals, reinits,
//!                             edge_restarts, root_restarts, lingering_roots
//! /steady_cycle             the last cycle's samples (the steady cycle when steady):
//!                             t(t)        f64   s (dimension scale)
//!                             u(t)        f64   excitation, 1
//!                             <q>(t)      f64   every model observable q, with its units and
//!                                               long_name (a, l_m, v_m, F_m, FA, FV, FP, power,
//!                                               lh, vh, F_norm for the paper's model)
//!                             cycle(t)    i64   cycle index n of each sample
//! /whole_run                the whole run from rest, as /steady_cycle (only with output.whole_run)
//! /cycles                   one entry per simulated cycle:
//!                             cycle(cycle)          i64  cycle index n (dimension scale)
//!                             t_start(cycle)        f64  s
//!                             work(cycle)           f64  J
//!                             p_star(cycle)         f64  W kg-1
//!                             residual(cycle)       f64  1
//!                             p_star_change(cycle)  f64  1 (NaN for the first cycle; _FillValue NaN)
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

use hdf5::Group;

use super::h5::{
    array_attr, create_file, dimension, fill_value, flag, group, index_vec, num_attr,
    provenance_attrs, scalar, str_attr, variable, H5Result, TIME,
};
use crate::config::LoadedConfig;
use crate::error::Error;
use crate::model::Model;
use crate::sim::{RunResult, Settings, TimeSeries, TurnKind};
use crate::solver::SolverStats;

/// Writes the run into `path`, creating or truncating it. The file is reproducible: the same
/// inputs give the same bytes.
pub fn write_run(
    path: &Path,
    config: &LoadedConfig,
    model: &dyn Model,
    settings: &Settings,
    result: &RunResult,
) -> Result<(), Error> {
    if result.cycles.is_empty() {
        return Err(Error::output_write(
            path,
            "HDF5",
            "the run has no cycles to write",
        ));
    }
    create_file(path, |file| {
        write_all(file, config, model, settings, result)
    })
}

/// Everything of one run into `file` (the file's root, or a group of a larger file).
pub(crate) fn write_all(
    file: &Group,
    config: &LoadedConfig,
    model: &dyn Model,
    settings: &Settings,
    result: &RunResult,
) -> H5Result<()> {
    write_root_attrs(file, result)?;
    write_config(file, config)?;
    write_parameters(file, model, settings)?;
    write_curves(file, model)?;
    write_solver(file, config, settings, result)?;
    let q = model.observables();
    let coords = [q[result.axes.length].name, q[result.axes.velocity].name];
    write_series(file, "steady_cycle", &result.steady_series, &coords)?;
    if let Some(whole) = &result.whole_run {
        write_series(file, "whole_run", whole, &coords)?;
    }
    write_cycles(file, model, result)?;
    write_turns(file, model, result)?;
    if let Some(sh) = &result.shooting {
        write_shooting(file, sh)?;
    }
    Ok(())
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

fn write_parameters(file: &Group, model: &dyn Model, settings: &Settings) -> H5Result<()> {
    let g = group(file, "parameters")?;
    str_attr(&g, "formulation", model.name())?;
    for (q, v) in model.derived() {
        scalar(&g, q.name, v, q.units, q.long_name)?;
    }
    for (p, v) in model.parameters() {
        param_scalar(&g, &p, v)?;
    }
    for p in settings.wave.params() {
        let v = settings.wave.param(&p).expect("an excitation parameter");
        param_scalar(&g, &p, v)?;
    }
    Ok(())
}

/// A declared parameter's value as a scalar dataset named by its config key (as a sweep
/// names it and `--set` takes it), with its short name (the JSON and gradient name) and the
/// paper's symbol as attributes `short_name` and `symbol`.
fn param_scalar(g: &Group, p: &crate::model::Param, v: f64) -> H5Result<()> {
    scalar(g, p.key, v, p.units, p.long_name)?;
    let ds = g.dataset(p.key)?;
    str_attr(&ds, "short_name", p.name)?;
    str_attr(&ds, "symbol", p.symbol)
}

fn write_curves(file: &Group, model: &dyn Model) -> H5Result<()> {
    let curves = group(file, "curves")?;
    for info in model.curves() {
        let points = info.curve.points();
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let g = group(&curves, info.name)?;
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
            &format!("control point x ({})", info.x_long_name),
        )?;
        variable(
            &g,
            &point,
            "y",
            &ys,
            "1",
            &format!("control point y ({})", info.y_long_name),
        )?;
    }
    Ok(())
}

/// The serde name of a config enum (`bdf`, `fixed_point`, ...), as written in the TOML.
fn serde_name<T: serde::Serialize>(value: &T) -> H5Result<String> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => Ok(s),
        Ok(other) => Ok(other.to_string()),
        Err(e) => Err(hdf5::Error::from(format!(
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
    num_attr(&g, "turn_restart", flag(settings.turn_restart))?;
    str_attr(&g, "periodic", &serde_name(&settings.periodic)?)?;
    if let Some(a) = &result.acceleration {
        // The loose phase of an accelerated run: its counters are not in the table below
        // (that one counts the recorded cycles).
        num_attr(&g, "loose_rtol", a.loose_rtol.unwrap_or(f64::NAN))?;
        num_attr(&g, "loose_cycles", i64::from(a.loose_cycles))?;
        num_attr(&g, "loose_steady", flag(a.loose_steady))?;
        num_attr(&g, "loose_steps", a.loose_stats.steps)?;
        num_attr(&g, "tight_cycles", i64::from(a.tight_cycles))?;
        num_attr(&g, "anderson_restarts", i64::from(a.anderson_restarts))?;
        str_attr(&g, "fallback", a.fallback.as_deref().unwrap_or(""))?;
    }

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
    let rows: [(&str, i64, &str); 14] = [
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
        (
            "lingering_roots",
            to_i64(result.lingering_roots),
            "root functions set aside for the rest of a segment, lingering at zero",
        ),
    ];
    for (name, value, long_name) in rows {
        scalar(&g, name, value, "1", long_name)?;
    }
    Ok(())
}

/// The time series `series` as group `name`, on a `t` dimension. The observables named in
/// `coordinates` (the work loop's length and velocity) are CF auxiliary coordinates of every
/// other variable (attribute `coordinates`), so that xarray and netCDF tools index and plot
/// by them (`cyc.F_norm.plot(x="lh")`).
pub(crate) fn write_series(
    file: &Group,
    name: &str,
    series: &TimeSeries,
    coordinates: &[&str],
) -> H5Result<Group> {
    write_series_along(file, name, series, coordinates, SeriesAxis::Time)
}

/// The dimension a time series is stored along.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum SeriesAxis {
    /// `t(t)` in s is the dimension (a run's `/steady_cycle`, `/whole_run`).
    Time,
    /// One cycle of N samples along `phase(phase)` = j/N (the phase within the cycle, the
    /// same for every run with the same `output.samples_per_cycle`), with `t(phase)` an
    /// auxiliary coordinate: runs of a sweep stack along `phase`.
    Phase,
}

/// [`write_series`] along the dimension `axis`; the group is returned for more variables.
pub(crate) fn write_series_along(
    file: &Group,
    name: &str,
    series: &TimeSeries,
    coordinates: &[&str],
    axis: SeriesAxis,
) -> H5Result<Group> {
    let g = group(file, name)?;
    let n = series.t.len();
    let same_length = series.u.len() == n
        && series.cycle.len() == n
        && series.columns.len() == series.quantities.len()
        && series.columns.iter().all(|c| c.len() == n);
    if !same_length {
        return Err(hdf5::Error::from(format!(
            "{}: time series columns of unequal length",
            g.name()
        )));
    }
    let names: Vec<&str> = series.quantities.iter().map(|q| q.name).collect();
    // The observables' order (the member order of a group is alphabetical), for readers.
    str_attr(&g, "observables", &names.join(" "))?;
    let mut coordinates = coordinates.to_vec();
    let dim = match axis {
        SeriesAxis::Time => dimension(&g, TIME, &series.t, "s", "time")?,
        SeriesAxis::Phase => {
            // The samples of one cycle are at t = (n + j/N) T, j = 0..N-1.
            let phase: Vec<f64> = (0..n).map(|j| j as f64 / n as f64).collect();
            let p = dimension(
                &g,
                "phase",
                &phase,
                "1",
                "phase within the cycle, (t - n T)/T",
            )?;
            variable(
                &g,
                &p,
                TIME,
                &series.t,
                "s",
                "time since the start of the run",
            )?;
            coordinates.insert(0, TIME);
            p
        }
    };
    let coords = coordinates.join(" ");
    let with_coords = |ds: hdf5::Dataset| -> H5Result<()> {
        if !coords.is_empty() {
            str_attr(&ds, "coordinates", &coords)?;
        }
        Ok(())
    };
    with_coords(variable(&g, &dim, "u", &series.u, "1", "excitation u")?)?;
    for (q, column) in series.quantities.iter().zip(&series.columns) {
        let ds = variable(&g, &dim, q.name, column, q.units, q.long_name)?;
        if !coordinates.contains(&q.name) {
            with_coords(ds)?;
        }
    }
    let cycle: Vec<i64> = series.cycle.iter().map(|&c| i64::from(c)).collect();
    with_coords(variable(
        &g,
        &dim,
        "cycle",
        &cycle,
        "1",
        "cycle index n of the sample",
    )?)?;
    Ok(g)
}

fn write_cycles(file: &Group, model: &dyn Model, result: &RunResult) -> H5Result<()> {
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
        "largest scaled state change over the cycle (a prescribed drive's clock excluded)",
    )?;
    // NaN for the first cycle (no previous one): declared as the missing value.
    let ds = variable(
        &g,
        &cycle,
        "p_star_change",
        &col(&|c| c.p_star_change),
        "1",
        "relative change of P* from the previous cycle (NaN for the first)",
    )?;
    fill_value(&ds, f64::NAN)?;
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
    let q = model.observables();
    let (length, velocity) = (&q[result.axes.length], &q[result.axes.velocity]);
    for (quantity, range, source) in [
        (
            length,
            &|c: &crate::sim::CycleRecord| c.length_range,
            "exact at the turns",
        ),
        (
            velocity,
            &|c: &crate::sim::CycleRecord| c.velocity_range,
            "from the output samples",
        ),
    ]
        as [(_, &dyn Fn(&crate::sim::CycleRecord) -> (f64, f64), _); 2]
    {
        v(
            &format!("{}_min", quantity.name),
            &col(&|c| range(c).0),
            quantity.units,
            &format!("smallest {} in the cycle ({source})", quantity.long_name),
        )?;
        v(
            &format!("{}_max", quantity.name),
            &col(&|c| range(c).1),
            quantity.units,
            &format!("largest {} in the cycle ({source})", quantity.long_name),
        )?;
    }
    for (i, s) in model.states().iter().enumerate() {
        let q = &s.quantity;
        let pick = |state: &dyn Fn(&crate::sim::CycleRecord) -> &Vec<f64>| -> H5Result<Vec<f64>> {
            cs.iter()
                .map(|c| {
                    state(c).get(i).copied().ok_or_else(|| {
                        hdf5::Error::from(format!(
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

fn write_turns(file: &Group, model: &dyn Model, result: &RunResult) -> H5Result<()> {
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
            lh.push(turn.length);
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
    let length = &model.observables()[result.axes.length];
    variable(
        &g,
        &turn,
        length.name,
        &lh,
        length.units,
        &format!("{} at the turn", length.long_name),
    )?;
    Ok(())
}

/// The Newton shooting of `solver.periodic = "shooting"`: how it ended, its residuals and the
/// Floquet multipliers of the last iterate; `stable` only when that iterate is the orbit
/// (converged), and the multipliers' long names say when it is not.
fn write_shooting(file: &Group, sh: &crate::sim::shooting::ShootingResult) -> H5Result<()> {
    let g = group(file, "shooting")?;
    str_attr(&g, "outcome", &sh.outcome.to_string())?;
    num_attr(&g, "converged", flag(sh.converged()))?;
    num_attr(&g, "periods", i64::from(sh.periods))?;
    if sh.converged() {
        num_attr(&g, "stable", flag(sh.stable))?;
    }
    let of = if sh.converged() {
        ""
    } else {
        " of the last Newton iterate (not converged: no orbit)"
    };
    let it = dimension(
        &g,
        "iterate",
        &index_vec(sh.residuals.len()),
        "1",
        "Newton iterate (from 0)",
    )?;
    variable(
        &g,
        &it,
        "residual",
        &sh.residuals,
        "1",
        "largest scaled |y(T) - y(0)| of the iterate",
    )?;
    let mu = dimension(
        &g,
        "multiplier",
        &index_vec(sh.floquet.len()),
        "1",
        "Floquet multiplier index, largest modulus first",
    )?;
    let re: Vec<f64> = sh.floquet.iter().map(|m| m.0).collect();
    let im: Vec<f64> = sh.floquet.iter().map(|m| m.1).collect();
    variable(
        &g,
        &mu,
        "floquet_re",
        &re,
        "1",
        &format!("Floquet multiplier, real part{of}"),
    )?;
    variable(
        &g,
        &mu,
        "floquet_im",
        &im,
        "1",
        &format!("Floquet multiplier, imaginary part{of}"),
    )?;
    Ok(())
}
