//! What a simulation produces: per-cycle measurements, time series, solver statistics.

use crate::model::Quantity;
use crate::solver::SolverStats;

/// Direction of a turn (v_m = 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TurnKind {
    /// v_m crosses zero downwards: the muscle starts shortening.
    ShorteningStart,
    /// v_m crosses zero upwards: the muscle starts lengthening.
    LengtheningStart,
}

/// A turn between shortening and lengthening (v_m = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turn {
    /// Time of the turn (s), located by root finding.
    pub t: f64,
    /// Which way it turns.
    pub kind: TurnKind,
    /// The work loop's normalised length ([`crate::model::WorkLoopAxes::length`]) at the
    /// turn: an extremum of the length.
    pub length: f64,
}

/// Measurements of one excitation cycle [nT, (n+1)T).
#[derive(Clone, Debug, PartialEq)]
pub struct CycleRecord {
    /// n, counting from 0.
    pub index: u32,
    /// nT (s).
    pub t_start: f64,
    /// W, the work done by the muscle over the cycle (J).
    pub work: f64,
    /// P* = f W / m_m (W/kg).
    pub p_star: f64,
    /// max_i |y_i(end) - y_i(start)| / scale_i over the states that are not a prescribed
    /// drive's clock ([`crate::model::Model::clock_states`], exact at every cycle start).
    pub residual: f64,
    /// |P*_n - P*_{n-1}| / |P*_n| (NaN for the first cycle).
    pub p_star_change: f64,
    /// Shortening/lengthening turns inside the cycle.
    pub turns: Vec<Turn>,
    /// Curve breakpoints crossed (located by root finding).
    pub crossings: u32,
    /// The state y at nT, in the model's state units.
    pub state_start: Vec<f64>,
    /// The state y at (n+1)T.
    pub state_end: Vec<f64>,
    /// Operating range of the work loop's normalised length (exact at the turns) and of its
    /// normalised velocity (from the output samples): see [`crate::model::WorkLoopAxes`].
    pub length_range: (f64, f64),
    /// See `length_range`.
    pub velocity_range: (f64, f64),
}

/// Time series at uniform output times t = (n + j/N) T, from dense output.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    /// Names and units of `columns`, in order (the model's observables).
    pub quantities: Vec<Quantity>,
    /// Output times (s).
    pub t: Vec<f64>,
    /// Excitation u at each time.
    pub u: Vec<f64>,
    /// Cycle index n of each time.
    pub cycle: Vec<u32>,
    /// One column per quantity.
    pub columns: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// An empty series with one (empty) column per quantity.
    pub fn new(quantities: &[Quantity]) -> Self {
        TimeSeries {
            quantities: quantities.to_vec(),
            columns: vec![Vec::new(); quantities.len()],
            ..Default::default()
        }
    }

    /// Number of output times.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no output times.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Appends one sample: time t (s), excitation u, cycle index and one value per quantity.
    pub fn push(&mut self, t: f64, u: f64, cycle: u32, values: &[f64]) {
        self.t.push(t);
        self.u.push(u);
        self.cycle.push(cycle);
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
    }

    /// Appends every sample of `other` (same quantities).
    pub fn append(&mut self, other: &TimeSeries) {
        self.t.extend_from_slice(&other.t);
        self.u.extend_from_slice(&other.u);
        self.cycle.extend_from_slice(&other.cycle);
        for (c, o) in self.columns.iter_mut().zip(&other.columns) {
            c.extend_from_slice(o);
        }
    }

    /// Removes every sample, keeping the quantities.
    pub fn clear(&mut self) {
        self.t.clear();
        self.u.clear();
        self.cycle.clear();
        self.columns.iter_mut().for_each(Vec::clear);
    }

    /// The column of the named quantity.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.quantities
            .iter()
            .position(|q| q.name == name)
            .map(|i| self.columns[i].as_slice())
    }
}

/// Everything one run produces.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Every cycle simulated, in order.
    pub cycles: Vec<CycleRecord>,
    /// Whether the steady-state criterion was met within the cycle limit.
    pub steady: bool,
    /// The first cycle that met it.
    pub steady_cycle: Option<u32>,
    /// The last cycle's samples (the steady cycle when `steady`).
    pub steady_series: TimeSeries,
    /// The whole run from rest, cycle by cycle, when asked for.
    pub whole_run: Option<TimeSeries>,
    /// The integrator's counters over the cycles recorded (not the shooting's periods).
    pub stats: SolverStats,
    /// Restarts of the integrator at excitation edges.
    pub edge_restarts: u64,
    /// Restarts of the integrator at located roots (curve breakpoints and turns).
    pub root_restarts: u64,
    /// Root functions set aside within a segment for lingering at zero (a fibre velocity
    /// held at the force-velocity joint, say): their later crossings in that segment were
    /// stepped through under error control, not restarted at. Counted once per segment each.
    pub lingering_roots: u64,
    /// The state the run started from ([`crate::model::Model::initial_state`], or the
    /// shooting's fixed point).
    pub initial_state: Vec<f64>,
    /// What the initial state is, in words.
    pub initial_state_description: String,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// With `solver.periodic = "shooting"`: the Newton shooting (when it did not converge,
    /// the run fell back to plain cycling from the initial state).
    pub shooting: Option<super::shooting::ShootingResult>,
    /// The model's work-loop observables (indices into the series' quantities).
    pub axes: crate::model::WorkLoopAxes,
    /// With `solver.periodic = "accelerated"`: how the steady cycle was reached.
    pub acceleration: Option<Acceleration>,
}

/// How an accelerated run (`solver.periodic = "accelerated"`) reached its steady cycle.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Acceleration {
    /// The loose tolerance of the first phase (rtol; atol scaled by the same factor), or
    /// None when the requested tolerance is already that loose (no first phase).
    pub loose_rtol: Option<f64>,
    /// Cycles of the loose phase.
    pub loose_cycles: u32,
    /// Whether the loose phase became steady (at 100 loose_rtol); if not, the tight phase
    /// started from where it stopped.
    pub loose_steady: bool,
    /// The loose phase's integrator counters.
    pub loose_stats: crate::solver::SolverStats,
    /// Cycles of the tight phase (the ones recorded in `cycles`).
    pub tight_cycles: u32,
    /// Times the accelerator dropped its history because a residual grew.
    pub anderson_restarts: u32,
    /// Why the run fell back to plain cycling from the initial state, if it did (the
    /// records are then plain cycling's).
    pub fallback: Option<String>,
}

impl RunResult {
    /// The last cycle simulated (the steady one when `steady`).
    pub fn last(&self) -> &CycleRecord {
        self.cycles.last().expect("a run has at least one cycle")
    }

    /// P* of the last cycle (W/kg).
    pub fn p_star(&self) -> f64 {
        self.last().p_star
    }

    /// W of the last cycle (J).
    pub fn work(&self) -> f64 {
        self.last().work
    }

    /// Why this run's cycles are plain cycling from rest when another strategy was asked
    /// for (Newton shooting failed, or the accelerated cycles did), or None.
    pub fn fallback(&self) -> Option<String> {
        if let Some(sh) = self.shooting.as_ref().filter(|sh| !sh.converged()) {
            return Some(format!("Newton shooting failed ({})", sh.outcome));
        }
        self.acceleration.as_ref().and_then(|a| a.fallback.clone())
    }

    /// How the plain cycling of a fallback ([`RunResult::fallback`]) ended, for the summary
    /// line that names the fallback.
    pub fn fallback_ending(&self) -> &'static str {
        if self.steady {
            "the cycle was found by plain cycling"
        } else {
            "plain cycling from rest was not steady either"
        }
    }

    /// The error for this run when it is not steady under `steady_tol`: its last cycle's
    /// residual and P* change, what its residuals did, and the fallback they come from.
    pub fn not_steady(&self, steady_tol: f64) -> crate::error::NumericalError {
        let residuals: Vec<f64> = self.cycles.iter().map(|c| c.residual).collect();
        crate::error::NumericalError::NotSteady {
            cycles: self.cycles.len(),
            residual: self.last().residual,
            p_star_change: self.last().p_star_change,
            steady_tol,
            trend: crate::error::ResidualTrend::of(&residuals),
            fell_back: crate::error::FellBack(self.fallback()),
        }
    }
}
