//! `workloop simulate`.

use std::path::PathBuf;
use workloop::config::LoadedConfig;
use workloop::io::atomic::AtomicOutput;
use workloop::io::{hdf5, report};
use workloop::Error;

/// Exit status when the run did not become steady (and --allow-unsteady was not given).
pub const EXIT_NOT_STEADY: u8 = 3;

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
}

pub fn run(a: Args) -> Result<u8, Error> {
    let loaded = LoadedConfig::from_file(&a.config, &a.set)?;
    let model = loaded.build_model()?;
    let settings = loaded.settings(&model);
    // Claim the output first: a path that cannot be written fails before any work is done.
    let out = a
        .output
        .as_deref()
        .map(|p| AtomicOutput::prepare(p, a.force))
        .transpose()?;
    let result = workloop::sim::simulate(&model, &settings)?;
    if let Some(out) = out {
        hdf5::write_run(out.tmp_path(), &loaded, &model, &settings, &result)?;
        let path = out.path().to_path_buf();
        out.commit()?;
        if !a.json {
            eprintln!("wrote {}", path.display());
        }
    }
    if a.json {
        println!("{}", report::json_summary(&model, &result));
    } else {
        print!("{}", report::human_summary(&result));
    }
    if !result.steady {
        eprintln!(
            "workloop: not steady after {} cycles (solver.max_cycles); pass --allow-unsteady to accept",
            result.cycles.len()
        );
        if !a.allow_unsteady {
            return Ok(EXIT_NOT_STEADY);
        }
    }
    Ok(0)
}
