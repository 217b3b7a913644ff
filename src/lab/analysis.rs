//! Cycles of a measured work loop and what each one did.
//!
//! # Sign convention
//!
//! Work is done by the muscle: `W = -∮ F dl` over the cycle. Drawn with force on the y axis
//! against length on the x axis, a counter-clockwise loop has `∮ F dl = -area`, so its work
//! is `+area`: the muscle shortens (dl < 0) under more force than it is stretched under. For
//! `l = L + X sin(ωt)` and `F = F̄ + A sin(ωt + φ)` one cycle gives `W = -π A X sin φ`
//! (positive when the force lags the length, φ < 0, most at φ = -π/2).
//!
//! # Integration and its accuracy
//!
//! The work is the trapezoid rule in length on the samples, as workloopR's
//! `trapezoidal_integration` computes it: `W = -Σ (F_k + F_{k+1})/2 · (l_{k+1} - l_k)` over
//! the cycle's samples, the cycle's last sample being the next cycle's first (the loop is
//! closed). This is the area of the sampled polygon, which is second-order accurate, not
//! spectrally: for the sinusoid above sampled N times per cycle, it gives exactly
//! `-π A X sin φ · sin(θ)/θ` with `θ = 2π/N`, a relative error `1 - sin θ/θ ≈ θ²/6`
//! (1.6e-4 at 200 samples per cycle, 6.6e-6 at 1000). When the period is not a whole
//! number of samples, the cycle's ends (on samples) miss the true extremes by less than a
//! sample, which adds an error of the same order.
//!
//! # Cycle selection
//!
//! - [`CycleBy::Length`] (the default): a cycle starts at each maximum of length and ends at
//!   the next (workloopR's peak-to-peak, `p2p`). A maximum is the largest sample of a
//!   stretch above `mid + h` that ends with a fall below `mid - h`, where `mid` is
//!   halfway between the recording's least and greatest length and `h` a quarter of the
//!   half-range (hysteresis, so noise near `mid` makes no extra cycles). A stretch cut by
//!   the start of the recording (its first sample above `mid + h`) gives no maximum; the
//!   last stretch counts if the recording ends below `mid`.
//! - [`CycleBy::Stim`]: a cycle starts at each stimulus onset and ends at the next. A sample
//!   is "on" when the stimulus is above 0.5; an onset is a rising edge (off to on) that
//!   follows the previous rising edge by more than half the largest gap between rising
//!   edges, so the pulses of one train make one onset.
//!
//! Either way, n starts give n - 1 complete cycles; fewer than one is an input error. A
//! cycle by length starts and ends at a maximum, so its loop is closed to within a sample
//! near the extreme (where dl/dt = 0). A cycle by stimulus starts where the length is
//! moving: it is closed only if it lasts a whole number of length periods on the samples;
//! otherwise the open end adds about `mean force × (l_end - l_start)` to the work.

use super::read::Recording;
use crate::error::Error;

/// How cycles are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CycleBy {
    /// From one length maximum to the next.
    Length,
    /// From one stimulus onset to the next.
    Stim,
}

impl CycleBy {
    /// The name the command line takes.
    pub fn name(self) -> &'static str {
        match self {
            CycleBy::Length => "length",
            CycleBy::Stim => "stim",
        }
    }
}

/// How to analyse.
#[derive(Clone, Copy, Debug)]
pub struct AnalysisOptions {
    /// How cycles are found.
    pub cycles_by: CycleBy,
    /// The reference length for the strain (m); None: each cycle's mean length.
    pub l0: Option<f64>,
}

/// One cycle's numbers (SI units).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CycleStats {
    /// Cycle index, from 0.
    pub index: usize,
    /// Time of the cycle's first sample (s).
    pub start: f64,
    /// Time of its last sample, the next cycle's first (s).
    pub end: f64,
    /// end - start (s).
    pub duration: f64,
    /// Work done by the muscle, `-∮ F dl` (J).
    pub work: f64,
    /// work / duration (W).
    pub net_power: f64,
    /// Strain amplitude: half the length range over the reference length (L0 when given,
    /// else the cycle's mean length); None for a DDF position without L0.
    pub strain: Option<f64>,
    /// Half the length range (max - min)/2 (m).
    pub length_amplitude: f64,
    /// The time-averaged length over the cycle (m).
    pub mean_length: f64,
    /// The largest force (N).
    pub peak_force: f64,
    /// The first stimulus onset (rising edge) in the cycle (s), if there is a stimulus
    /// column and one.
    pub stim_onset: Option<f64>,
    /// Index of the cycle's first sample in the recording.
    pub first_sample: usize,
    /// Index of its last sample (the next cycle's first).
    pub last_sample: usize,
}

/// The analysis of a recording.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// How the cycles were found.
    pub cycles_by: CycleBy,
    /// The reference length for the strain, if given (m).
    pub l0: Option<f64>,
    /// The cycles, in time order.
    pub cycles: Vec<CycleStats>,
}

/// The work done by the muscle along the sampled path (J for m and N): the trapezoid rule
/// `-Σ (F_k + F_{k+1})/2 · (l_{k+1} - l_k)`. For a closed loop, positive when it runs
/// counter-clockwise in (length, force).
pub fn loop_work(length: &[f64], force: &[f64]) -> f64 {
    let n = length.len().min(force.len());
    -(1..n)
        .map(|k| 0.5 * (force[k] + force[k - 1]) * (length[k] - length[k - 1]))
        .sum::<f64>()
}

/// The indices of the length maxima (see the module documentation).
pub fn length_maxima(length: &[f64]) -> Vec<usize> {
    let (lo, hi) = length
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(hi > lo) {
        return Vec::new();
    }
    let mid = 0.5 * (lo + hi);
    let h = 0.25 * 0.5 * (hi - lo);
    #[derive(PartialEq)]
    enum Zone {
        Start,
        Low,
        High,
    }
    let mut zone = Zone::Start;
    let mut maxima = Vec::new();
    // The running maximum of the current hump (entered from below).
    let mut best: Option<usize> = None;
    for (k, &x) in length.iter().enumerate() {
        if x > mid + h {
            // A hump the recording does not begin inside.
            if zone != Zone::High && k > 0 {
                best = Some(k);
            }
            zone = Zone::High;
        } else if x < mid - h {
            if zone == Zone::High {
                if let Some(b) = best.take() {
                    maxima.push(b);
                }
            }
            zone = Zone::Low;
            best = None;
        }
        if let Some(b) = best {
            if x > length[b] {
                best = Some(k);
            }
        }
    }
    // The last hump, if the recording ends after it has fallen below the mid-range.
    if let (Some(b), Some(&last)) = (best, length.last()) {
        if zone == Zone::High && last < mid {
            maxima.push(b);
        }
    }
    maxima
}

/// The stimulus onsets (see the module documentation).
pub fn stim_onsets(stim: &[f64]) -> Vec<usize> {
    let edges: Vec<usize> = (1..stim.len())
        .filter(|&k| stim[k] > 0.5 && !(stim[k - 1] > 0.5))
        .collect();
    let largest = edges.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    let mut onsets = Vec::new();
    for (i, &e) in edges.iter().enumerate() {
        if i == 0 || 2 * (e - edges[i - 1]) > largest {
            onsets.push(e);
        }
    }
    onsets
}

/// Cuts `rec` into cycles and computes each one's numbers.
pub fn analyze(rec: &Recording, opts: &AnalysisOptions) -> Result<Analysis, Error> {
    let starts = match opts.cycles_by {
        CycleBy::Length => length_maxima(&rec.length),
        CycleBy::Stim => {
            let Some(stim) = rec.stim.as_ref() else {
                return Err(Error::input(
                    &rec.path,
                    "--cycles-by stim needs a stimulus column: none is named `stim` or `stimulus`; choose one with --stim NAME or INDEX",
                ));
            };
            stim_onsets(stim)
        }
    };
    if starts.len() < 2 {
        let what = match opts.cycles_by {
            CycleBy::Length => "length maxima (a rise above the mid-range, then a fall below it)",
            CycleBy::Stim => "stimulus onsets (rising edges above 0.5)",
        };
        return Err(Error::input(
            &rec.path,
            format!(
                "no complete cycle found by {}: {} {what}, and a cycle runs from one to the next (need at least 2){}",
                opts.cycles_by.name(),
                starts.len(),
                match opts.cycles_by {
                    CycleBy::Length if rec.stim.is_some() => "; try --cycles-by stim",
                    _ => "",
                }
            ),
        ));
    }
    let onsets = rec.stim.as_deref().map(|s| {
        (1..s.len())
            .filter(|&k| s[k] > 0.5 && !(s[k - 1] > 0.5))
            .collect::<Vec<usize>>()
    });
    let cycles = starts
        .windows(2)
        .enumerate()
        .map(|(index, w)| {
            let (i, j) = (w[0], w[1]);
            let t = &rec.t[i..=j];
            let l = &rec.length[i..=j];
            let f = &rec.force[i..=j];
            let duration = t[t.len() - 1] - t[0];
            let work = loop_work(l, f);
            let (lmin, lmax) = l
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let mean_length = (1..t.len())
                .map(|k| 0.5 * (l[k] + l[k - 1]) * (t[k] - t[k - 1]))
                .sum::<f64>()
                / duration;
            let amplitude = 0.5 * (lmax - lmin);
            let reference = match opts.l0 {
                Some(l0) => Some(l0),
                None if rec.absolute_length && mean_length > 0.0 => Some(mean_length),
                None => None,
            };
            CycleStats {
                index,
                start: t[0],
                end: t[t.len() - 1],
                duration,
                work,
                net_power: work / duration,
                strain: reference.map(|r| amplitude / r),
                length_amplitude: amplitude,
                mean_length,
                peak_force: f.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                stim_onset: onsets
                    .as_ref()
                    .and_then(|o| o.iter().find(|&&k| k >= i && k < j))
                    .map(|&k| rec.t[k]),
                first_sample: i,
                last_sample: j,
            }
        })
        .collect();
    Ok(Analysis {
        cycles_by: opts.cycles_by,
        l0: opts.l0,
        cycles,
    })
}
