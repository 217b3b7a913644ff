//! The `workloop` command line.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use workloop::config::LoadedConfig;
use workloop::io::atomic::AtomicOutput;
use workloop::io::{hdf5, report};
use workloop::Error;

/// Exit status when the run did not become steady (and --allow-unsteady was not given).
const EXIT_NOT_STEADY: u8 = 3;

#[derive(Parser)]
#[command(name = "workloop", version, about = "Hill-type muscle work loops on SUNDIALS CVODES (Ross, Nigam & Wakeling 2018)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate until the cycle is steady; report P*, the work loop and solver statistics.
    Simulate {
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
    },
}

fn simulate(
    config: PathBuf,
    set: Vec<String>,
    output: Option<PathBuf>,
    force: bool,
    json: bool,
    allow_unsteady: bool,
) -> Result<u8, Error> {
    let loaded = LoadedConfig::from_file(&config, &set)?;
    let model = loaded.build_model()?;
    let settings = loaded.settings(&model);
    // Claim the output first: a path that cannot be written fails before any work is done.
    let out = output.as_deref().map(|p| AtomicOutput::prepare(p, force)).transpose()?;
    let result = workloop::sim::simulate(&model, &settings)?;
    if let (Some(out), Some(path)) = (out, output.as_deref()) {
        hdf5::write_run(out.tmp_path(), &loaded, &model, &settings, &result)?;
        out.commit()?;
        if !json {
            eprintln!("wrote {}", path.display());
        }
    }
    if json {
        println!("{}", report::json_summary(&model, &result));
    } else {
        print!("{}", report::human_summary(&result));
    }
    if !result.steady {
        eprintln!(
            "workloop: not steady after {} cycles (solver.max_cycles); pass --allow-unsteady to accept",
            result.cycles.len()
        );
        if !allow_unsteady {
            return Ok(EXIT_NOT_STEADY);
        }
    }
    Ok(0)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Simulate { config, set, output, force, json, allow_unsteady } => {
            simulate(config, set, output, force, json, allow_unsteady)
        }
    };
    match outcome {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("workloop: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
