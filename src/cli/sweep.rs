//! `workloop sweep`.

use crate::batch::{run_sweep, Options, Progress};
use crate::error::NumericalError;
use crate::sweep::{Shard, Sweep};
use crate::Error;
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    /// The sweep spec (TOML): a base config and the axes to vary (`warm = true`: the last
    /// axis as chains of warm starts; README "Sweeps").
    spec: PathBuf,
    /// The HDF5 file to write (a journal OUT.h5.journal lives next to it while running).
    #[arg(short = 'o', long = "output", value_name = "FILE.h5")]
    output: PathBuf,
    /// Worker threads (default: all cores; at most 1024).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only block I of the runs (default: $SLURM_ARRAY_TASK_ID); needs --shard-count.
    #[arg(long, value_name = "I")]
    shard_index: Option<u64>,
    /// Number of shards the runs are split into (always explicit).
    #[arg(long, value_name = "K")]
    shard_count: Option<u64>,
    /// Finish an interrupted sweep from its journal (starts afresh when there is none).
    #[arg(long)]
    resume: bool,
    /// Overwrite an existing output (and discard a journal).
    #[arg(long)]
    force: bool,
    /// Also store each run's steady cycle under /series/run_<i>.
    #[arg(long)]
    save_series: bool,
    /// Also store the results reshaped along the grid axes under /grid (whole sweeps only).
    #[arg(long)]
    grid: bool,
    /// No progress display and no summary line.
    #[arg(long, short = 'q')]
    quiet: bool,
    /// Exit 0 even if some runs failed or were not steady (they are recorded in the file).
    #[arg(long)]
    allow_failures: bool,
    /// Print the summary as one JSON object on stdout (runs, done, ran, ok, not_steady,
    /// failed, warm, warm_fell_back, interrupted, output, seconds; warm and
    /// warm_fell_back are null for a sweep from rest).
    #[arg(long)]
    json: bool,
    /// Seconds between progress lines when stderr is not a terminal.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    progress_interval: f64,
    /// Least seconds between partial output files while running.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    checkpoint_interval: f64,
}

fn bad(flag: &str, message: String) -> Error {
    Error::flag(flag, message)
}

/// The longest interval a flag takes (s): a day.
const MAX_INTERVAL: f64 = 86_400.0;

fn seconds(flag: &str, v: f64) -> Result<Duration, Error> {
    if (0.0..=MAX_INTERVAL).contains(&v) {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(bad(
            flag,
            format!(
                "{}: must be a number of seconds in [0, {MAX_INTERVAL}]",
                crate::model::param::fmt_value(v)
            ),
        ))
    }
}

pub fn run(a: Args) -> Result<(), Error> {
    let shard = match (a.shard_index, a.shard_count) {
        (None, None) => Shard::WHOLE,
        (Some(_), None) => {
            return Err(bad(
                "--shard-index",
                "needs --shard-count K (the shard count is always explicit)".into(),
            ))
        }
        (index, Some(count)) => {
            let index =
                match index {
                    Some(i) => i,
                    None => match std::env::var("SLURM_ARRAY_TASK_ID") {
                        Ok(v) => v.trim().parse().map_err(|_| {
                            bad(
                                "SLURM_ARRAY_TASK_ID",
                                format!("{v:?}: expected a shard index 0..{count}"),
                            )
                        })?,
                        Err(_) => return Err(bad(
                            "--shard-count",
                            "needs --shard-index I (or SLURM_ARRAY_TASK_ID in a Slurm array job)"
                                .into(),
                        )),
                    },
                };
            let max = crate::sweep::spec::MAX_RUNS;
            if count == 0 || count > max {
                return Err(bad(
                    "--shard-count",
                    format!("{count}: must be in 1..={max} (a sweep has at most that many runs)"),
                ));
            }
            if index >= count {
                return Err(bad(
                    "--shard-index",
                    format!("{index} of --shard-count {count}: must be in 0..{count} (and the count >= 1)"),
                ));
            }
            Shard { index, count }
        }
    };
    if a.threads == Some(0) {
        return Err(bad(
            "--threads",
            format!("0: must be in 1..={}", crate::batch::run::MAX_THREADS),
        ));
    }
    // Checked with or without the progress it paces, like every flag.
    let interval = seconds("--progress-interval", a.progress_interval)?;
    let sweep = Sweep::from_file(&a.spec)?;
    // The first Ctrl-C (or SIGTERM, as Slurm sends at a time limit or scancel) stops starting
    // runs: the journal and a partial file are written; a second one exits at once, leaving
    // no temporary file (the journal holds every finished run anyway).
    let stop = super::signals::graceful();
    let opts = Options {
        threads: a.threads.unwrap_or(0),
        shard,
        save_series: a.save_series,
        grid: a.grid,
        resume: a.resume,
        force: a.force,
        progress: if a.quiet {
            Progress::Quiet
        } else {
            Progress::Auto { interval }
        },
        checkpoint: seconds("--checkpoint-interval", a.checkpoint_interval)?,
        stop,
        lock_dir: a.shard_count.is_some(),
    };
    let summary = run_sweep(&sweep, &a.output, &opts)?;
    if a.json {
        outln!(
            "{}",
            serde_json::json!({
                "runs": summary.runs,
                "done": summary.done,
                "ran": summary.ran,
                "ok": summary.ok,
                "not_steady": summary.not_steady,
                "failed": summary.failed,
                "warm": summary.warm.map(|w| w.0),
                "warm_fell_back": summary.warm.map(|w| w.1),
                "interrupted": summary.interrupted,
                "output": summary.output,
                "seconds": summary.seconds,
            })
        );
    } else if !a.quiet || summary.interrupted {
        errln!("{}", summary.line());
    }
    if summary.interrupted {
        return Err(Error::Interrupted {
            what: format!(
                "{} of {} runs done; finish with --resume",
                summary.done, summary.runs
            ),
        });
    }
    if summary.failures() > 0 && !a.allow_failures {
        return Err(NumericalError::RunsFailed {
            failed: summary.failures(),
            total: summary.runs,
        }
        .into());
    }
    Ok(())
}
