//! The 16 runs of `workloop table3` in one HDF5 file:
//!
//! ```text
//! /                  attributes: Conventions, title, software, sundials_version, model, history
//! /table3            run(run) i64 scale; excitation.frequency (Hz),
//!                      muscle.strain_rate_max (s-1), excitation.u_max, scaling.lambda (named
//!                      by their config keys, as in a sweep),
//!                      p_star (W kg-1), paper_p_star (W kg-1), steady (u8), cycles (i64),
//!                      start (i8, flag_values 0 1 2: rest, warm, warm_repeated_from_rest)
//! /runs/run_NN       run NN (0..15, in the order of /table3) with the whole layout of a
//!                      `workloop simulate` file (attributes, config, parameters, curves,
//!                      solver, steady_cycle, whole_run, cycles, turns)
//! ```

use super::h5::{create_file, dimension, flag, group, provenance_attrs, variable};
use super::run_h5::write_all;
use crate::error::Error;
use crate::model::muscle::{LAMBDA, STRAIN_RATE_MAX};
use crate::paper::Row;
use crate::sim::excitation::{FREQUENCY, U_MAX};
use std::path::Path;

/// One column of /table3: name, units, long_name and how to read it from a row.
type Column = (&'static str, &'static str, &'static str, fn(&Row) -> f64);

/// Writes the Table 3 runs `rows` to the HDF5 file `path`, laid out as above.
pub fn write_table3(
    path: &Path,
    rows: &[Row],
    certified: Option<&[crate::reference::ladder::Estimate]>,
) -> Result<(), Error> {
    create_file(path, |file| {
        provenance_attrs(file, "The paper's Table 3: 16 runs of workloop")?;
        let t = group(file, "table3")?;
        let idx: Vec<i64> = (0..rows.len() as i64).collect();
        let dim = dimension(&t, "run", &idx, "1", "run index (group /runs/run_NN)")?;
        // The varied parameters named by their config keys, as a sweep names them.
        let (f, eps0, u_max, lambda) = (&FREQUENCY, &STRAIN_RATE_MAX, &U_MAX, &LAMBDA);
        let cols: [Column; 6] = [
            (f.key, f.units, f.long_name, |r| r.frequency),
            (eps0.key, eps0.units, eps0.long_name, |r| r.strain_rate_max),
            (u_max.key, u_max.units, u_max.long_name, |r| r.u_max),
            (lambda.key, lambda.units, lambda.long_name, |r| r.lambda),
            (
                "p_star",
                "W kg-1",
                "mass-specific power P* of the steady cycle",
                |r| r.result.p_star(),
            ),
            ("paper_p_star", "W kg-1", "P* in the paper's Table 3", |r| {
                r.paper_p_star
            }),
        ];
        for (name, units, long_name, get) in cols {
            let v: Vec<f64> = rows.iter().map(get).collect();
            variable(&t, &dim, name, &v, units, long_name)?;
        }
        if let Some(c) = certified {
            let v: Vec<f64> = c.iter().map(|e| e.value).collect();
            let ds = variable(
                &t,
                &dim,
                "p_star_certified",
                &v,
                "W kg-1",
                "P* certified by the reference ladders (workloop reference)",
            )?;
            let e: Vec<f64> = c
                .iter()
                .map(|e| if e.converged { e.error } else { f64::INFINITY })
                .collect();
            variable(
                &t,
                &dim,
                "p_star_certified_error",
                &e,
                "W kg-1",
                "error bound of p_star_certified (inf: not certified)",
            )?;
            super::h5::str_attr(&ds, "ancillary_variables", "p_star_certified_error")?;
        }
        let steady: Vec<u8> = rows.iter().map(|r| flag(r.result.steady)).collect();
        variable(
            &t,
            &dim,
            "steady",
            &steady,
            "1",
            "1 if the run became steady",
        )?;
        let cycles: Vec<i64> = rows.iter().map(|r| r.result.cycles.len() as i64).collect();
        variable(&t, &dim, "cycles", &cycles, "1", "cycles simulated")?;
        let start: Vec<i8> = rows.iter().map(|r| r.start as i8).collect();
        let ds = variable(
            &t,
            &dim,
            "start",
            &start,
            "1",
            "where the cycles started: from rest, warm (from the lambda = 1 run's steady cycle, table3 --warm), or warm and repeated from rest",
        )?;
        super::h5::start_flags(&ds)?;
        let runs = group(file, "runs")?;
        for (i, r) in rows.iter().enumerate() {
            let g = group(&runs, &format!("run_{i:02}"))?;
            write_all(&g, &r.config, &*r.model, &r.settings, &r.result)?;
        }
        Ok(())
    })
}
