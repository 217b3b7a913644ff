//! The `workloop` command line: one module per subcommand.

mod curves;
mod fit;
mod simulate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "workloop",
    version,
    about = "Hill-type muscle work loops on SUNDIALS CVODES (Ross, Nigam & Wakeling 2018)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate until the cycle is steady; report P*, the work loop and solver statistics.
    Simulate(simulate::Args),
    /// Print the curves' control points as TOML and plot the curves (like the paper's Fig 2).
    Curves(curves::Args),
    /// Fit a curve's physiological parameters to (x, y) data by global optimisation.
    Fit(fit::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Curves(a) => curves::run(a),
        Command::Fit(a) => fit::run(a),
    };
    match outcome {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("workloop: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
