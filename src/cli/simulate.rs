//! `workloop simulate`.

use crate::io::atomic::AtomicOutput;
use crate::io::{report, run_h5};
use crate::Error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The TOML configuration.
    config: PathBuf,
    /// Override a config key: SECTION.KEY=VALUE (VALUE is TOML; a bare word is a string).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Write the results to this HDF5 file.
    #[arg(short = 'o', long = "output", value_name = "FILE.h5")]
    output: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    force: bool,
    /// Print one JSON object instead of the human summary.
    #[arg(long)]
    json: bool,
    /// Exit 0 even if the cycle limit is reached before the cycle is steady.
    #[arg(long)]
    allow_unsteady: bool,
    /// Also compute dP*/dtheta for the model's parameters (c1, c2, c3, f_d) and the
    /// excitation's (duty, u_max, frequency) at the steady cycle (forward sensitivities);
    /// shown in the summary and as a "gradient" object in --json.
    #[arg(long)]
    gradient: bool,
}

pub fn run(a: Args) -> Result<(), Error> {
    let loaded = super::load_single_run(&a.config, &a.set)?;
    let model = loaded.build_model()?;
    let settings = loaded.settings(&*model);
    // Claim the output first: a path that cannot be written fails before any work is done.
    let out = a
        .output
        .as_deref()
        .map(|p| AtomicOutput::prepare(p, a.force))
        .transpose()?;
    let result = crate::sim::simulate(&*model, &settings)?;
    if let Some(out) = out {
        out.fill(|tmp| run_h5::write_run(tmp, &loaded, &*model, &settings, &result))?;
        let path = out.path().to_path_buf();
        out.commit()?;
        if !a.json {
            errln!("wrote {}", path.display());
        }
    }
    let gradient = if a.gradient && result.steady {
        let y_star = result.last().state_start.clone();
        let params = loaded.param_sens(&*model);
        Some(crate::sim::gradient::gradient(
            &*model, &settings, &y_star, &params,
        )?)
    } else {
        if a.gradient {
            errln!("workloop: no gradient: the run is not steady");
        }
        None
    };
    // A run that ends in the not-steady error says which fallback in that one line.
    let fails = !result.steady && !a.allow_unsteady;
    if let Some(why) = result.fallback().filter(|_| !fails) {
        errln!("workloop: {why}; the cycle was found by plain cycling");
    }
    if a.json {
        let mut v = report::json_summary(&*model, &result);
        if let Some(sh) = &result.shooting {
            // Its Serialize puts an unconverged iterate under `last_iterate`, unjudged.
            v["shooting"] = serde_json::to_value(sh).expect("serialises");
        }
        if let Some(g) = &gradient {
            let mut o = serde_json::Map::new();
            for (p, d) in g.params.iter().zip(&g.d_p_star) {
                o.insert(format!("d_p_star_d_{}", p.name), serde_json::json!(d));
            }
            let units: Vec<String> = g
                .params
                .iter()
                .map(|p| format!("{} {}", p.name, p.units))
                .collect();
            o.insert(
                "units".into(),
                serde_json::json!(format!(
                    "W kg-1 per unit of each parameter ({})",
                    units.join(", ")
                )),
            );
            o.insert("method".into(), serde_json::json!("CVODES forward sensitivities at the steady cycle, dy*/dtheta = (I - M)^-1 dy(T)/dtheta"));
            v["gradient"] = serde_json::Value::Object(o);
        }
        outln!("{v}");
    } else {
        out!("{}", report::human_summary(&*model, &result));
        if let Some(sh) = &result.shooting {
            if sh.converged() {
                let mult: Vec<String> = sh
                    .floquet
                    .iter()
                    .map(|(re, im)| {
                        if *im == 0.0 {
                            format!("{re:.3e}")
                        } else {
                            format!("{re:.3e}{im:+.3e}i")
                        }
                    })
                    .collect();
                outln!(
                    "shooting  Newton converged in {} periods (residuals {}); Floquet multipliers [{}]: {}",
                    sh.periods,
                    sh.residuals.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>().join(", "),
                    mult.join(", "),
                    if sh.stable { "stable" } else { "UNSTABLE" }
                );
            } else {
                outln!(
                    "shooting  FAILED ({}); {}",
                    sh.outcome,
                    result.fallback_ending()
                );
            }
        }
        if let Some(g) = &gradient {
            for (p, d) in g.params.iter().zip(&g.d_p_star) {
                outln!("dP*/d{:<6} {d:.10e}", p.symbol);
            }
        }
    }
    if !result.steady {
        let e = result.not_steady(settings.steady_tol);
        if !a.allow_unsteady {
            return Err(e.into());
        }
        // Accepted: the warning says so, not how to accept it.
        errln!(
            "workloop: warning: not steady after {} cycles (solver.max_cycles); accepted (--allow-unsteady): the results are the last cycle's",
            result.cycles.len()
        );
    }
    Ok(())
}
