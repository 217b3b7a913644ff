//! `workloop reference`: the steady cycle and the run at the user's times on three ladders of
//! tolerances (two Runge-Kutta methods and CVODES), each number with its certified bound and
//! correct digits, and how far the methods agree.

use crate::error::NumericalError;
use crate::io::atomic::AtomicOutput;
use crate::io::reference_h5::write_reference;
use crate::reference::ladder::{check_ladder, reference, DEFAULT_RTOLS, RK6, RK8};
use crate::reference::times::parse_times;
use crate::Error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The TOML configuration.
    config: PathBuf,
    /// Override a config key: SECTION.KEY=VALUE (VALUE is TOML; a bare word is a string).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Write the reference to this HDF5 file.
    #[arg(short = 'o', long = "output", value_name = "FILE.h5")]
    output: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    force: bool,
    /// Output times (s, from the initial state at t = 0): a comma-separated list or a file of
    /// numbers. Default: output.samples_per_cycle uniform times per cycle over 3 cycles.
    #[arg(long, value_name = "LIST|FILE")]
    times: Option<String>,
    /// CVODES' tolerance ladder, loosest first (default 1e-6,1e-7,...,1e-12); the
    /// Runge-Kutta ladders that give the certified values are always 1e-10,...,1e-15.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    rtols: Vec<f64>,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
}

fn line(name: &str, units: &str, e: &crate::reference::ladder::Estimate) -> String {
    if e.converged {
        format!(
            "{name:<14} {:.15e} {units} +- {:.1e}  ({} correct digits)\n",
            e.value, e.error, e.digits
        )
    } else {
        format!(
            "{name:<14} {:.15e} {units}  NOT CERTIFIED (see the warnings)\n",
            e.value
        )
    }
}

pub fn run(a: Args) -> Result<(), Error> {
    let loaded = super::load_single_run(&a.config, &a.set)?;
    let model = loaded.build_model()?;
    let settings = loaded.settings(&*model);
    let times = match &a.times {
        Some(t) => parse_times(t)?,
        None => {
            let n = loaded.config.output.samples_per_cycle;
            (0..3 * n)
                .map(|k| settings.wave.time(k / n, (k % n) as f64 / n as f64))
                .collect()
        }
    };
    // The run from rest to the last time is bounded as every simulation is: by
    // solver.max_cycles periods (else --times 1e15 integrates for days).
    let horizon = f64::from(loaded.config.solver.max_cycles) * settings.wave.period();
    if let Some(&last) = times.last().filter(|&&t| t > horizon) {
        return Err(Error::flag(
            "--times",
            format!(
                "the last time, {} s, is past solver.max_cycles = {} cycles ({} s from rest): raise solver.max_cycles to reach it",
                crate::model::param::fmt_value(last),
                loaded.config.solver.max_cycles,
                crate::model::param::fmt_value(horizon)
            ),
        ));
    }
    let rtols: Vec<f64> = if a.rtols.is_empty() {
        DEFAULT_RTOLS.to_vec()
    } else {
        a.rtols.clone()
    };
    // Before any work: a ladder that cannot measure an error is bad input.
    check_ladder(&rtols)?;
    let out = a
        .output
        .as_deref()
        .map(|p| AtomicOutput::prepare(p, a.force))
        .transpose()?;
    let r = reference(&*model, &settings, &rtols, &times)?;
    for w in &r.warnings {
        errln!("workloop: warning: {w}");
    }
    if let Some(out) = out {
        out.fill(|tmp| write_reference(tmp, &loaded, &*model, &r))?;
        let path = out.path().to_path_buf();
        out.commit()?;
        if !a.json {
            errln!("wrote {}", path.display());
        }
    }
    if a.json {
        outln!("{}", serde_json::to_string(&r).expect("serialises"));
    } else {
        let mut s = String::new();
        s += &line("P*", "W/kg", &r.p_star);
        s += &line("work", "J", &r.work);
        for (i, sv) in model.states().iter().enumerate() {
            s += &line(
                &format!("start {}", sv.quantity.name),
                sv.quantity.units,
                &r.cycle_start[i],
            );
        }
        for (i, sv) in model.states().iter().enumerate() {
            let e = &r.series_summary[i];
            if e.converged {
                s += &format!(
                    "series {:<7} max error {:.1e} {} over {} times ({} correct digits of max |{}| = {:.3e})\n",
                    sv.quantity.name, e.error, sv.quantity.units, r.times.len(), e.digits, sv.quantity.name, e.magnitude
                );
            } else {
                s += &format!(
                    "series {:<7} NOT CERTIFIED (see the warnings)\n",
                    sv.quantity.name
                );
            }
        }
        s += &format!(
            "methods        values from {RK8}; checked against {RK6} and {}\n",
            r.cvode_method
        );
        s += &format!(
            "agreement      relative difference from {RK8} (allowed: the sum of the two estimates)\n               {:<22} {:<22} {}\n",
            "quantity", "rk6", r.cvode_method
        );
        for pair in r.agreement.chunks(2) {
            let cell = |a: &crate::reference::ladder::Agreement| {
                format!(
                    "{:.1e}{}",
                    a.relative,
                    if a.agrees { "" } else { " DISAGREE" }
                )
            };
            s += &format!(
                "               {:<22} {:<22} {}\n",
                pair[0].quantity,
                cell(&pair[0]),
                pair.get(1).map(cell).unwrap_or_default()
            );
        }
        s += "ladder         rtol      P* (W/kg)              method    periods  time (s)\n";
        for g in r.rungs.iter().chain(&r.rk8_rungs).chain(&r.rk6_rungs) {
            s += &format!(
                "               {:<9.0e} {:<22} {:<9} {:<8} {:.3}\n",
                g.rtol,
                crate::io::report::p_star_text(g.p_star, 15),
                g.method,
                g.periods,
                g.wall_time_s
            );
        }
        out!("{s}");
    }
    if !r.converged {
        return Err(NumericalError::LadderNotConverged {
            detail: format!(
                "{} of its numbers (a ladder that does not converge, or methods that disagree: see the warnings above)",
                r.warnings.len()
            ),
        }
        .into());
    }
    Ok(())
}
