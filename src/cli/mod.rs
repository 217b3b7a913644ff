//! The `workloop` command line: one module per subcommand. It lives in the library so that
//! it can be run in-process ([`run`]), for example by a test that registers a formulation of
//! its own ([`crate::config::formulation::register`]).

/// `println!` for the commands' output: a closed stdout (`workloop ... | head`) drops the
/// rest of the output instead of panicking, and the command goes on (its files are still
/// written); another write failure is reported on stderr, once.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::out(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` with the behaviour of [`outln!`].
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::out(format_args!($($t)*))
    };
}

mod analyze;
mod calibrate;
mod compare;
mod continuation;
mod curves;
mod extras;
mod fit;
mod merge;
mod missing;
mod optimize;
mod reference;
mod simulate;
mod sweep;
mod table3;

/// `workloop fit`'s reader of its data file (x, y pairs), as the command calls it (the fuzz
/// target `fit_data` feeds it arbitrary files).
pub use fit::read_csv as read_fit_data;

use clap::{FromArgMatches, Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "workloop",
    version,
    about = "Hill-type muscle work loops on SUNDIALS CVODES (Ross, Nigam & Wakeling 2018)",
    after_help = extras::EXIT_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate until the cycle is steady; report P*, the work loop and solver statistics.
    Simulate(simulate::Args),
    /// Solve on ladders of tolerances with two integrators: P*, work and the run at given times, with certified errors.
    Reference(reference::Args),
    /// Compare another integrator's output (CSV or HDF5) with a reference file, per state.
    Compare(compare::Args),
    /// Measured work loops (CSV or DMC .ddf): cycles, work, net power, strain, peak force.
    Analyze(analyze::Args),
    /// Run a sweep spec (a grid of configs) in parallel into one HDF5 table; resumable, shardable.
    Sweep(sweep::Args),
    /// Merge the shard files of a sweep (every run exactly once) into one HDF5 file.
    Merge(merge::Args),
    /// Print the shard indices of a sweep with no finished file, as `sbatch --array=` takes them.
    Missing(missing::Args),
    /// Print the curves' control points as TOML and plot the curves (like the paper's Fig 2).
    Curves(curves::Args),
    /// Fit a curve's physiological parameters to (x, y) data by global optimisation.
    Fit(fit::Args),
    /// Optimise the oscillator (c1, c2, c3, f_d) and the duty cycle for the largest P*.
    Optimize(optimize::Args),
    /// Fit typed parameters to target P* (and work) values at listed conditions; identifiability.
    Calibrate(calibrate::Args),
    /// The paper's Table 3 (16 runs) beside the paper's values, one HDF5 file, Figs 3 and 4.
    Table3(table3::Args),
    /// Follow the steady cycle as one parameter moves (pseudo-arclength continuation): folds, extrema, bifurcations.
    Continue(continuation::Args),
    /// Print the effective configuration (every default filled in, overrides applied) as TOML.
    Config(extras::ConfigArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(extras::CompletionsArgs),
    /// Print the man page (roff), or write every page into a directory.
    Man(extras::ManArgs),
}

/// The command line, with the version line that names the C libraries.
fn command() -> clap::Command {
    extras::with_version(extras::base_command())
}

/// A usage error as one line: clap's message (up to its usage block) without its "error: "
/// prefix and tips, its lines joined.
fn usage_line(e: &clap::Error) -> String {
    if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        return "no command given (see `workloop --help`)".into();
    }
    let text = e.to_string();
    let message: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect();
    let joined = message.join(" ");
    let joined = joined.strip_prefix("error: ").unwrap_or(&joined);
    format!("{joined} (see `workloop --help`)")
}

/// The configuration of a single run (`simulate`, `reference`, `continue`), with a warning
/// line for each value it gives that the formulation does not use
/// ([`crate::config::LoadedConfig::unused`]).
pub(crate) fn load_single_run(
    config: &std::path::Path,
    set: &[String],
) -> Result<crate::config::LoadedConfig, crate::Error> {
    let loaded = crate::config::LoadedConfig::from_file(config, set)?;
    for w in loaded.unused() {
        errln!("workloop: warning: {w}");
    }
    Ok(loaded)
}

/// Writes to stdout for [`outln!`] and [`out!`].
pub(crate) fn out(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    use std::sync::atomic::{AtomicBool, Ordering};
    static FAILED: AtomicBool = AtomicBool::new(false);
    if FAILED.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = std::io::stdout().lock().write_fmt(args) {
        FAILED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            errln!("workloop: standard output: {e}; the rest of the output is dropped");
        }
    }
}

/// Signals (SIGINT, SIGTERM, SIGHUP): one handler for every command. It removes the
/// temporary files of uncommitted outputs and exits with the interrupted status, so that a
/// signal leaves no partial output. A command that can stop gracefully (a sweep writes its
/// journal and a partial file) asks for [`signals::graceful`]: the first signal then only
/// sets its stop flag, and a second one exits as above.
pub(crate) mod signals {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, OnceLock};

    static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    static GRACEFUL: AtomicBool = AtomicBool::new(false);

    fn stop() -> Arc<AtomicBool> {
        STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
            .clone()
    }

    /// Installs the handler (once per process; later calls do nothing).
    pub fn install() {
        let _ = ctrlc::set_handler(|| {
            if GRACEFUL.load(Ordering::SeqCst) && !stop().swap(true, Ordering::SeqCst) {
                return;
            }
            let removed = crate::io::atomic::remove_pending();
            let e = crate::Error::Interrupted {
                what: format!("by a signal; {removed} unfinished output(s) removed"),
            };
            errln!("workloop: {}", e.render());
            std::process::exit(i32::from(e.exit_code()));
        });
    }

    /// Blocks SIGXFSZ in this thread and every thread it starts later (call it first, before
    /// any thread exists). Its default action kills the process when a write would pass the
    /// file-size limit (`ulimit -f`), leaving the temporary files behind; blocked, the write
    /// fails with EFBIG instead and the output's error goes the normal way (one line naming
    /// the output, exit 1, temporaries removed). Child processes start with the default
    /// mask again (`std::process::Command` resets it).
    pub fn block_file_size_signal() {
        use nix::sys::signal::{pthread_sigmask, SigSet, SigmaskHow, Signal};
        let mut set = SigSet::empty();
        set.add(Signal::SIGXFSZ);
        let _ = pthread_sigmask(SigmaskHow::SIG_BLOCK, Some(&set), None);
    }

    /// The stop flag of a command that stops gracefully on the first signal.
    pub fn graceful() -> Arc<AtomicBool> {
        GRACEFUL.store(true, Ordering::SeqCst);
        stop()
    }
}

/// The command line of this process (`std::env::args_os`). As the binary's own process, it
/// reads untrusted HDF5 files in a child first ([`crate::io::guard`]).
pub fn main() -> ExitCode {
    signals::block_file_size_signal();
    let args: Vec<OsString> = std::env::args_os().collect();
    if args.get(1).is_some_and(|a| a == "__probe-h5") {
        return probe(&args[2..]);
    }
    crate::io::guard::enable();
    run(args)
}

/// The child of [`crate::io::guard::check`]: reads the file as its kind, exactly as the
/// parent's reader would, and reports how that went ([`crate::io::guard::probe_report`]):
/// exit 0 when it reads; 2 with the error's message and source chain on standard output
/// when the reader refuses the file with an input error (the parent returns that error and
/// never opens the file); 3 for any other error (the parent reads the file itself). A crash
/// or a hang is the parent's to report.
fn probe(args: &[OsString]) -> ExitCode {
    use crate::io::guard::{probe_report, Kind, PROBE_USAGE};
    use std::io::Write;
    crate::io::guard::disable();
    let (Some(kind), Some(path)) = (
        args.first()
            .and_then(|k| k.to_str())
            .and_then(Kind::from_name),
        args.get(1),
    ) else {
        return ExitCode::from(PROBE_USAGE);
    };
    let path = std::path::Path::new(path);
    let wanted: Vec<String> = args[2..]
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let read = match kind {
        Kind::Reference => crate::io::reference_h5::read_reference(path).map(drop),
        Kind::Sweep => crate::io::sweep_h5::read_sweep(path, true).map(drop),
        Kind::SweepHead => crate::io::sweep_h5::read_sweep(path, false).map(drop),
        Kind::Other => crate::io::reference_h5::read_other_h5(path, &wanted).map(drop),
    };
    let (code, report) = probe_report(path, read);
    let mut out = std::io::stdout().lock();
    if out
        .write_all(report.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        // The parent cannot learn the message: let it read the file itself.
        return ExitCode::from(crate::io::guard::PROBE_OTHER_ERROR);
    }
    ExitCode::from(code)
}

/// Runs the command line `args` (the first is the program name) in this process: prints
/// what the command prints, and returns its exit status (decided by
/// [`crate::Error::exit_code`]; clap's own for usage errors and `--help`).
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let parsed = command()
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                // What was asked for: help and version on stdout, status 0.
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    ExitCode::SUCCESS
                }
                _ => {
                    errln!("workloop: {}", usage_line(&e));
                    ExitCode::from(2)
                }
            };
        }
    };
    signals::install();
    let outcome = match cli.command {
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Missing(a) => missing::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Reference(a) => reference::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Curves(a) => curves::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Optimize(a) => optimize::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Table3(a) => table3::run(a),
        Command::Continue(a) => continuation::run(a),
        Command::Config(a) => extras::config(a),
        Command::Completions(a) => extras::completions(a),
        Command::Man(a) => extras::man(a),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            errln!("workloop: {}", e.render());
            ExitCode::from(e.exit_code())
        }
    }
}
