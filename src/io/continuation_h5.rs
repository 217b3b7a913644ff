//! A branch of steady cycles (`workloop continue -o`) as HDF5:
//!
//! ```text
//! /                  attributes: Conventions, title, software, sundials_version, model,
//!                      history; parameter (its config key), p_from, p_to, reached (u8),
//!                      stop_reason, start, derivative (how dG/dp was computed),
//!                      steady_tol, refine_tol, period_maps (i64)
//! /config            attributes: input, effective, overrides (as a run's)
//! /branch            point(point) i64 scale; <key> (the parameter, its units), p_star
//!                      (W kg-1), work (J), <state>_start (each state at cycle start, its
//!                      units), floquet_re_<k>, floquet_im_<k> (k = 1.., largest modulus
//!                      first), stable (u8, flag_values 0 1), dp_star_dp (W kg-1 per unit of
//!                      p; +-inf at a fold), dp_ds, crossings (i64), residual,
//!                      newton_iterations (i64), kind (i8, CF flag_values/flag_meanings)
//! /special_points    special(special) i64 scale; kind (i8 flags), point (i64, into
//!                      /branch), <key>, p_uncertainty, refined (u8), p_star (W kg-1), test
//! ```

use super::h5::{
    array_attr, create_file, dimension, flag, group, index_vec, num_attr, provenance_attrs,
    str_attr, variable,
};
use crate::config::LoadedConfig;
use crate::error::Error;
use crate::model::Model;
use crate::sim::continuation::{Branch, POINT_KINDS};
use hdf5::{Dataset, Result as H5Result};
use std::path::Path;

fn kind_flags(ds: &Dataset) -> H5Result<()> {
    let values: Vec<i8> = (0..POINT_KINDS.len() as i8).collect();
    array_attr(ds, "flag_values", &values)?;
    str_attr(ds, "flag_meanings", &POINT_KINDS.join(" "))
}

fn bool_flags(ds: &Dataset, meanings: &str) -> H5Result<()> {
    array_attr(ds, "flag_values", &[0u8, 1u8])?;
    str_attr(ds, "flag_meanings", meanings)
}

/// Writes `branch` (of `config`, with the model at its start `model`) into `path`.
pub fn write_branch(
    path: &Path,
    config: &LoadedConfig,
    model: &dyn Model,
    branch: &Branch,
    to: f64,
    refine_tol: f64,
    steady_tol: f64,
) -> Result<(), Error> {
    create_file(path, |file| {
        provenance_attrs(
            file,
            "Steady cycles of a Hill-type muscle work loop continued in one parameter",
        )?;
        let key = branch.param.key;
        str_attr(file, "parameter", key)?;
        num_attr(file, "p_from", branch.points[0].p)?;
        num_attr(file, "p_to", to)?;
        num_attr(file, "reached", flag(branch.reached))?;
        str_attr(file, "stop_reason", &branch.stop_reason)?;
        str_attr(file, "start", &branch.start)?;
        str_attr(file, "derivative", &branch.derivative.describe())?;
        num_attr(file, "steady_tol", steady_tol)?;
        num_attr(file, "refine_tol", refine_tol)?;
        num_attr(file, "period_maps", branch.period_maps as i64)?;
        let c = group(file, "config")?;
        str_attr(&c, "input", &config.source_text)?;
        str_attr(&c, "effective", &config.effective_toml())?;
        str_attr(&c, "overrides", &config.overrides.join("\n"))?;

        let pts = &branch.points;
        let g = group(file, "branch")?;
        let dim = dimension(
            &g,
            "point",
            &index_vec(pts.len()),
            "1",
            "branch point index",
        )?;
        let col = |f: &dyn Fn(&crate::sim::continuation::BranchPoint) -> f64| -> Vec<f64> {
            pts.iter().map(f).collect()
        };
        let p = &branch.param;
        variable(&g, &dim, key, &col(&|q| q.p), p.units, p.long_name)?;
        variable(
            &g,
            &dim,
            "p_star",
            &col(&|q| q.p_star),
            "W kg-1",
            "mass-specific power P* of the steady cycle",
        )?;
        variable(&g, &dim, "work", &col(&|q| q.work), "J", "work W per cycle")?;
        for (i, s) in model.states().iter().enumerate() {
            let q = s.quantity;
            variable(
                &g,
                &dim,
                &format!("{}_start", q.name),
                &col(&|b| b.state[i]),
                q.units,
                &format!("{} at cycle start (the periodic orbit)", q.long_name),
            )?;
        }
        let nm = pts.iter().map(|q| q.multipliers.len()).max().unwrap_or(0);
        for k in 0..nm {
            let re = col(&|q| q.multipliers.get(k).map_or(f64::NAN, |m| m.0));
            let im = col(&|q| q.multipliers.get(k).map_or(f64::NAN, |m| m.1));
            let name = format!("Floquet multiplier {} (largest modulus first)", k + 1);
            variable(
                &g,
                &dim,
                &format!("floquet_re_{}", k + 1),
                &re,
                "1",
                &format!("real part of {name}"),
            )?;
            variable(
                &g,
                &dim,
                &format!("floquet_im_{}", k + 1),
                &im,
                "1",
                &format!("imaginary part of {name}"),
            )?;
        }
        let stable: Vec<u8> = pts.iter().map(|q| flag(q.stable)).collect();
        let ds = variable(
            &g,
            &dim,
            "stable",
            &stable,
            "1",
            "every Floquet multiplier inside the unit circle",
        )?;
        bool_flags(&ds, "unstable stable")?;
        variable(
            &g,
            &dim,
            "dp_star_dp",
            &col(&|q| q.dp_star_dp),
            &if p.units == "1" {
                "W kg-1".to_string()
            } else {
                format!("W kg-1/({})", p.units)
            },
            "dP*/dp along the branch (total derivative)",
        )?;
        variable(
            &g,
            &dim,
            "dp_ds",
            &col(&|q| q.dp_ds),
            p.units,
            "dp/ds, the tangent's parameter component (s: scaled arclength)",
        )?;
        let cross: Vec<i64> = pts.iter().map(|q| q.crossings as i64).collect();
        variable(
            &g,
            &dim,
            "crossings",
            &cross,
            "1",
            "located root crossings (curve breakpoints, turns) per period",
        )?;
        variable(
            &g,
            &dim,
            "residual",
            &col(&|q| q.residual),
            "1",
            "scaled residual max |P(y0) - y0| / scale",
        )?;
        let its: Vec<i64> = pts.iter().map(|q| i64::from(q.newton_iterations)).collect();
        variable(
            &g,
            &dim,
            "newton_iterations",
            &its,
            "1",
            "Newton iterations of the corrector",
        )?;
        let kinds: Vec<i8> = pts.iter().map(|q| q.kind as i8).collect();
        let ds = variable(&g, &dim, "kind", &kinds, "1", "kind of point")?;
        kind_flags(&ds)?;

        let sp = &branch.special;
        let s = group(file, "special_points")?;
        let dim = dimension(
            &s,
            "special",
            &index_vec(sp.len()),
            "1",
            "special point index",
        )?;
        let kinds: Vec<i8> = sp.iter().map(|q| q.kind as i8).collect();
        let ds = variable(&s, &dim, "kind", &kinds, "1", "kind of special point")?;
        kind_flags(&ds)?;
        let idx: Vec<i64> = sp.iter().map(|q| q.point as i64).collect();
        variable(&s, &dim, "point", &idx, "1", "its index in /branch")?;
        let v: Vec<f64> = sp.iter().map(|q| q.p).collect();
        variable(&s, &dim, key, &v, p.units, p.long_name)?;
        let v: Vec<f64> = sp.iter().map(|q| q.p_uncertainty).collect();
        variable(
            &s,
            &dim,
            "p_uncertainty",
            &v,
            p.units,
            "span in p of the refinement's last bracket",
        )?;
        let v: Vec<u8> = sp.iter().map(|q| flag(q.refined)).collect();
        let ds = variable(&s, &dim, "refined", &v, "1", "refined to refine_tol")?;
        bool_flags(&ds, "not_refined refined")?;
        let v: Vec<f64> = sp.iter().map(|q| q.p_star).collect();
        variable(&s, &dim, "p_star", &v, "W kg-1", "P* there")?;
        let v: Vec<f64> = sp.iter().map(|q| q.test).collect();
        variable(&s, &dim, "test", &v, "1", "the test function's value there")?;
        Ok(())
    })
}
