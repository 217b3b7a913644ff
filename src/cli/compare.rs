//! `workloop compare REFERENCE.h5 OTHER`: max and RMS errors per state of another integrator's
//! output against a reference (formats: `crate::reference::compare`).

use crate::io::series_in::compare_files;
use crate::Error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A reference file written by `workloop reference`.
    reference: PathBuf,
    /// The other integrator's output at the reference's times: CSV (header t,a,x,xdot) or
    /// HDF5 (.h5/.hdf5/.nc: datasets t or time and the states, at the root or in /series;
    /// another reference file; a simulate file with output.whole_run = true).
    other: PathBuf,
    /// Compare these states only (comma-separated, e.g. `a,x`); by default every state of
    /// the reference, each of which OTHER must hold.
    #[arg(long, value_delimiter = ',')]
    states: Option<Vec<String>>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<(), Error> {
    let cols = compare_files(&a.reference, &a.other, a.states.as_deref())?;
    if a.json {
        outln!("{}", serde_json::to_string(&cols).expect("serialises"));
    } else {
        outln!(
            "state   max abs error  at t (s)       RMS error      max rel error  reference error  digits agree"
        );
        for c in &cols {
            let digits = if c.digits_at_reference_limit {
                format!(">= {} (the reference's own)", c.digits)
            } else {
                c.digits.to_string()
            };
            outln!(
                "{:<7} {:<14.6e} {:<14.6} {:<14.6e} {:<14.6e} {:<16} {digits}",
                c.name,
                c.max_abs,
                c.t_max,
                c.rms,
                c.max_rel,
                c.reference_error
                    .map_or("-".to_string(), |e| format!("{e:.1e}")),
            );
        }
    }
    Ok(())
}
