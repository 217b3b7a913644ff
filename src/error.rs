//! The project's errors, as data. Each variant says what failed and keeps its source; it
//! renders as one line ([`Error::render`] follows the source chain), and the process exit
//! status follows the variant, decided here in one place ([`Error::exit_code`]).

use crate::ffi::error::CvodeError;
use std::fmt;
use std::path::{Path, PathBuf};

/// A boxed source error (I/O, HDF5, parse), kept so the chain is not flattened to text.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Where a configuration value came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A file (or a name standing for one, such as "(defaults)").
    File(String),
    /// A `--set KEY=VALUE` override, as given.
    Set(String),
    /// A command-line flag, such as `--rtols`.
    Flag(String),
}

impl Origin {
    /// The key a `--set KEY=VALUE` override sets (None for other origins).
    pub fn set_key(&self) -> Option<&str> {
        match self {
            Origin::Set(o) => Some(override_key(o)),
            _ => None,
        }
    }
}

/// The key of a `KEY=VALUE` override (`--set`, a spec's or targets file's `set = [...]`),
/// trimmed: the text before the first `=`, or all of it without one.
pub fn override_key(spec: &str) -> &str {
    spec.split_once('=').map_or(spec, |(k, _)| k).trim()
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File(name) => f.write_str(name),
            Origin::Set(o) => write!(f, "--set {o}"),
            Origin::Flag(flag) => f.write_str(flag),
        }
    }
}

/// Whether an output failed before any work (the path cannot be claimed: bad input) or while
/// writing (the machine failed: disk full, HDF5 error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputStage {
    /// The path is refused or cannot be created (exists, is a directory, no such directory).
    Claim,
    /// Writing, flushing or renaming failed.
    Write,
}

/// What the state residual did over the last cycles of a run that was not steady: the
/// advice differs (more cycles, or tighter integration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ResidualTrend {
    /// It fell in every one of the last cycles, by `ratio` per cycle at the end: the cycles
    /// still converge, slowly.
    Falling {
        /// The last residual over the one before.
        ratio: f64,
    },
    /// It rose in every one of the last cycles, by `ratio` per cycle at the end: the state
    /// moves away (a near-neutral or unstable mode).
    Rising {
        /// The last residual over the one before.
        ratio: f64,
    },
    /// It rose in `rises` of the last `of` cycles: it has reached the integration's noise.
    Noisy {
        /// Cycles whose residual was above their predecessor's.
        rises: usize,
        /// Cycles looked at.
        of: usize,
    },
    /// Too few cycles to tell, or neither.
    Unclear,
}

impl ResidualTrend {
    /// Cycles looked at.
    const WINDOW: usize = 10;

    /// The trend of a run's residuals, one per cycle in order.
    pub fn of(residuals: &[f64]) -> Self {
        if residuals.len() < Self::WINDOW + 1 {
            return ResidualTrend::Unclear;
        }
        let last = &residuals[residuals.len() - Self::WINDOW - 1..];
        let rises = last.windows(2).filter(|w| w[1] > w[0]).count();
        match rises {
            0 => ResidualTrend::Falling {
                ratio: last[Self::WINDOW] / last[Self::WINDOW - 1],
            },
            r if r == Self::WINDOW => ResidualTrend::Rising {
                ratio: last[Self::WINDOW] / last[Self::WINDOW - 1],
            },
            // One rise in ten is a contraction's own wobble; three is noise.
            r if r >= 3 => ResidualTrend::Noisy {
                rises: r,
                of: Self::WINDOW,
            },
            _ => ResidualTrend::Unclear,
        }
    }
}

/// The strategy a not-steady run fell back to, and why, when its cycles are not the ones
/// asked for (the accelerated strategy's or Newton shooting's failure, then plain cycling
/// from rest): the error says so in its one line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FellBack(pub Option<String>);

impl fmt::Display for FellBack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Some(why) => write!(f, " of plain cycling, the fallback after {why}"),
            None => Ok(()),
        }
    }
}

/// Decimals enough to tell a ratio such as 0.999997 from 1 (3 to 9).
fn ratio_digits(ratio: f64) -> usize {
    let gap = (1.0 - ratio).abs();
    if gap > 0.0 && gap.is_finite() {
        ((-gap.log10()).ceil() as usize + 2).clamp(3, 9)
    } else {
        3
    }
}

impl fmt::Display for ResidualTrend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResidualTrend::Falling { ratio } => {
                let digits = ratio_digits(*ratio);
                write!(
                    f,
                    "; the residual still falls, by a factor of {ratio:.digits$} per cycle: raise solver.max_cycles, or find the orbit by Newton (solver.periodic = \"shooting\")"
                )
            }
            ResidualTrend::Rising { ratio } => {
                let digits = ratio_digits(*ratio);
                write!(
                    f,
                    "; the residual grows, by a factor of {ratio:.digits$} per cycle (the state moves away along a near-neutral or unstable mode): find the orbit by Newton (solver.periodic = \"shooting\") and see its Floquet multipliers"
                )
            }
            ResidualTrend::Noisy { rises, of } => write!(
                f,
                "; the residual rose in {rises} of the last {of} cycles, the integration's noise: tighten solver.rtol and solver.atol, or raise solver.steady_tol"
            ),
            ResidualTrend::Unclear => Ok(()),
        }
    }
}

/// A numerical method that did not reach its goal (the inputs were valid).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NumericalError {
    /// The cycle did not become steady within `solver.max_cycles`.
    #[error(
        "not steady after {cycles} cycles{fell_back} (solver.max_cycles): the last cycle's state residual {residual:.2e} and P* change {p_star_change:.2e} (relative), against solver.steady_tol {steady_tol:.1e}{trend}; pass --allow-unsteady to accept"
    )]
    NotSteady {
        /// Cycles simulated.
        cycles: usize,
        /// The last cycle's scaled state residual.
        residual: f64,
        /// The last cycle's relative P* change.
        p_star_change: f64,
        /// The steady-state tolerance.
        steady_tol: f64,
        /// What the last cycles' residuals did, for the message's advice.
        trend: ResidualTrend,
        /// The fallback these cycles come from, if any.
        fell_back: FellBack,
    },
    /// Some runs of a batch did not become steady.
    #[error("{what}: {unsteady} of {total} runs did not become steady within solver.max_cycles")]
    RunsNotSteady {
        /// The batch (a command name).
        what: &'static str,
        /// Runs that were not steady.
        unsteady: usize,
        /// Runs in the batch.
        total: usize,
    },
    /// Newton shooting found no periodic orbit.
    #[error("no periodic orbit{context}: {reason}")]
    NoPeriodicOrbit {
        /// Where (for example " at theta = [...]"), or empty.
        context: String,
        /// Why Newton stopped (the outcome, rendered: this module imports no domain type).
        reason: String,
    },
    /// The integrator restarted at located roots more often within one smooth segment than
    /// it may take steps there: a watched function chatters at zero, and every restart
    /// would reset the step limit.
    #[error("{restarts} restarts at located roots within one smooth segment, the last at t = {t:e} s: more than solver.max_steps = {max_steps} (a root function chatters at zero)")]
    RootChatter {
        /// Restarts in the segment.
        restarts: u64,
        /// Time of the last one (s).
        t: f64,
        /// The bound (solver.max_steps, or CVODE's default 500 for 0).
        max_steps: i64,
    },
    /// The shortest contractile element's normalised length (the muscle's l/l0, a fibre's, a
    /// chain segment's: [`crate::model::Model::shortest_length`]) reached zero or below, or
    /// stopped being a number: the model has left its physical domain, and what it computes
    /// there (zero force, a P* of zero) is not an answer.
    #[error("the {what} reached {lh} at t = {t:e} s (cycle {cycle}): it must stay > 0; the load (oscillator c1, c2, c3, f_d) or the drive takes the muscle through zero length")]
    MuscleLengthNotPositive {
        /// Which length ([`crate::model::Model::shortest_length`]'s long name).
        what: &'static str,
        /// The normalised length reached, rendered.
        lh: String,
        /// When (s).
        t: f64,
        /// In which cycle (0 = the first).
        cycle: u32,
    },
    /// I - M is singular: a Floquet multiplier equals 1, so the orbit's derivatives do not
    /// exist.
    #[error("I - M is singular: the periodic orbit has a multiplier 1")]
    SingularMonodromy,
    /// The tolerance ladder did not converge: the values are not certified.
    #[error("the tolerance ladder did not converge: {detail}; the values are NOT CERTIFIED")]
    LadderNotConverged {
        /// What did not converge.
        detail: String,
    },
    /// The reference's explicit Runge-Kutta integrator failed.
    #[error("the explicit Runge-Kutta integrator failed at t = {t:e} s: {reason}")]
    ErkFailed {
        /// Where (s).
        t: f64,
        /// Why.
        reason: String,
    },
    /// An optimiser's result is not confirmed as a maximum.
    #[error("the optimum is not confirmed: {detail}")]
    OptimumNotConfirmed {
        /// Which check failed.
        detail: String,
    },
    /// A search found no usable point: every evaluation failed or was not steady.
    #[error("no evaluation of the {evaluations} gave a steady P*{}", first.as_ref().map_or_else(|| " (none failed: each was not steady within solver.max_cycles, or outside the bounds, where a search counts no P*)".to_string(), |f| format!("; the first failure was {f}")))]
    NoUsableEvaluation {
        /// Evaluations made.
        evaluations: usize,
        /// The first failure (where and why), if any evaluation failed rather than being
        /// unsteady.
        first: Option<String>,
    },
    /// The continuation of the steady cycle failed at a parameter value.
    #[error("continuation in {key} failed at {key} = {}: {reason}", crate::model::param::fmt_value(*value))]
    ContinuationFailed {
        /// The parameter's config key.
        key: String,
        /// Where (the last converged value, or the value tried).
        value: f64,
        /// Why.
        reason: String,
    },
    /// Runs of a sweep failed.
    #[error("{failed} of {total} runs failed (pass --allow-failures to accept)")]
    RunsFailed {
        /// Failed runs.
        failed: u64,
        /// Runs in the sweep (or shard).
        total: u64,
    },
}

/// Everything that can go wrong, by kind.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value that is not allowed, in a config, a spec or on the command line.
    #[error("{origin}: {message}")]
    Config {
        /// Where the value came from.
        origin: Origin,
        /// The key, when the message is about one (`SECTION.KEY`).
        key: Option<String>,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An input file that cannot be read, or whose content is not what it must be.
    #[error("{}: {message}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What was being done, or what is wrong.
        message: String,
        /// The underlying failure.
        #[source]
        source: Option<BoxError>,
    },
    /// The integrator failed: the CVODE flag and the time, or a callback's panic.
    #[error("solver: {0}")]
    Solver(CvodeError),
    /// The integrator failed in a simulation (not by a panic): the failure, and the model's
    /// work-loop observables at the last state reached, which say whether it was left.
    #[error("solver: {}; the last state reached: {state}", .failure.to_string().trim_end_matches('.'))]
    SolverAt {
        /// The failure.
        failure: CvodeError,
        /// The normalised length, velocity and force there, e.g. "lh = 1.15, vh = 1.8e27,
        /// F_norm = 4.6e26".
        state: String,
    },
    /// A numerical method did not reach its goal.
    #[error(transparent)]
    Numerical(#[from] NumericalError),
    /// An output that cannot be claimed or written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The output the user named (not a temporary file).
        path: PathBuf,
        /// Before any work, or while writing.
        stage: OutputStage,
        /// What failed.
        message: String,
        /// The underlying failure.
        #[source]
        source: Option<BoxError>,
    },
    /// A file or directory another workloop process is using: it holds the lock (a sweep's
    /// journal, a shard directory). Nothing was done.
    #[error("{}: {message}", path.display())]
    Busy {
        /// The output or shard directory.
        path: PathBuf,
        /// Who holds it and what to do.
        message: String,
    },
    /// Stopped by a signal (SIGINT, SIGTERM) before the work was done.
    #[error("interrupted: {what}")]
    Interrupted {
        /// What was left, and how to finish it.
        what: String,
    },
}

impl From<CvodeError> for Error {
    fn from(e: CvodeError) -> Self {
        Error::Solver(e)
    }
}

impl Error {
    /// A bad value: where it came from, the key (if any), what is wrong and what is allowed.
    pub fn config(origin: Origin, key: Option<&str>, message: impl Into<String>) -> Self {
        Error::Config {
            origin,
            key: key.map(str::to_string),
            message: message.into(),
        }
    }

    /// A bad command-line flag value.
    pub fn flag(flag: &str, message: impl Into<String>) -> Self {
        Error::config(Origin::Flag(flag.to_string()), None, message)
    }

    /// This error with a value a flag gave (`continue --to`, which the config receives as
    /// an assignment) named by that flag instead of as a `--set` the user never wrote.
    pub fn given_by_flag(self, flag: &str) -> Self {
        match self {
            Error::Config {
                origin: Origin::Set(_),
                key,
                message,
            } => Error::Config {
                origin: Origin::Flag(flag.to_string()),
                key,
                message,
            },
            other => other,
        }
    }

    /// An input file whose content is wrong.
    pub fn input(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Input {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
            source: None,
        }
    }

    /// An input file that failed to be read (or parsed) with `source`.
    pub fn input_from(
        path: impl AsRef<Path>,
        message: impl Into<String>,
        source: impl Into<BoxError>,
    ) -> Self {
        Error::Input {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
            source: Some(source.into()),
        }
    }

    /// An output path refused before any work.
    pub fn output_claim(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Output {
            path: path.as_ref().to_path_buf(),
            stage: OutputStage::Claim,
            message: message.into(),
            source: None,
        }
    }

    /// An output that failed while being written, with `source`.
    pub fn output_write(
        path: impl AsRef<Path>,
        message: impl Into<String>,
        source: impl Into<BoxError>,
    ) -> Self {
        Error::Output {
            path: path.as_ref().to_path_buf(),
            stage: OutputStage::Write,
            message: message.into(),
            source: Some(source.into()),
        }
    }

    /// A panic in a callback is a bug, not a numerical failure: nothing is retried after one.
    pub fn is_panic(&self) -> bool {
        matches!(self, Error::Solver(CvodeError::CallbackPanic { .. }))
    }

    /// Process exit status. The README's exit-status table is this function:
    /// - 1: the computation or the writing failed (solver, numerical method, output);
    /// - 2: bad input (config, command line, input file, an output path refused up front), or
    ///   a file or directory another workloop process holds (busy);
    /// - 3: not steady within `solver.max_cycles`, or runs of a batch failed;
    /// - 4: the tolerance ladder did not converge (values not certified);
    /// - 5: an optimum was not confirmed;
    /// - 130: interrupted.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Config { .. } | Error::Input { .. } | Error::Busy { .. } => 2,
            Error::Output { stage, .. } => match stage {
                OutputStage::Claim => 2,
                OutputStage::Write => 1,
            },
            Error::Solver(_) | Error::SolverAt { .. } => 1,
            Error::Numerical(n) => match n {
                NumericalError::NotSteady { .. }
                | NumericalError::RunsNotSteady { .. }
                | NumericalError::RunsFailed { .. } => 3,
                NumericalError::LadderNotConverged { .. } => 4,
                NumericalError::OptimumNotConfirmed { .. } => 5,
                NumericalError::NoPeriodicOrbit { .. }
                | NumericalError::MuscleLengthNotPositive { .. }
                | NumericalError::SingularMonodromy
                | NumericalError::ErkFailed { .. }
                | NumericalError::RootChatter { .. }
                | NumericalError::ContinuationFailed { .. }
                | NumericalError::NoUsableEvaluation { .. } => 1,
            },
            Error::Interrupted { .. } => 130,
        }
    }

    /// One line: the error and each of its sources, joined by ": ".
    pub fn render(&self) -> String {
        let mut line = self.to_string();
        let mut source = std::error::Error::source(self);
        while let Some(s) = source {
            line.push_str(": ");
            line.push_str(&s.to_string());
            source = s.source();
        }
        // One line, whatever a source's text holds.
        line.replace('\n', " ")
    }
}

#[cfg(test)]
mod trend_tests {
    use super::ResidualTrend;

    /// The trend of the last 10 cycles' residuals: every one falling, every one rising,
    /// three or more rises (noise), or neither; fewer than 11 cycles tell nothing.
    #[test]
    fn residual_trends_are_told_apart() {
        let falling: Vec<f64> = (0..20).map(|k| 0.9f64.powi(k)).collect();
        assert!(
            matches!(ResidualTrend::of(&falling), ResidualTrend::Falling { ratio } if (ratio - 0.9).abs() < 1e-12)
        );
        let rising: Vec<f64> = (0..20).map(|k| 1.01f64.powi(k)).collect();
        assert!(
            matches!(ResidualTrend::of(&rising), ResidualTrend::Rising { ratio } if (ratio - 1.01).abs() < 1e-12)
        );
        let noisy: Vec<f64> = (0..20)
            .map(|k| if k % 2 == 0 { 1.0 } else { 2.0 })
            .collect();
        assert_eq!(
            ResidualTrend::of(&noisy),
            ResidualTrend::Noisy { rises: 5, of: 10 }
        );
        let mut one_rise = falling.clone();
        one_rise[15] = 1.0;
        assert_eq!(ResidualTrend::of(&one_rise), ResidualTrend::Unclear);
        assert_eq!(ResidualTrend::of(&falling[..10]), ResidualTrend::Unclear);
    }
}
