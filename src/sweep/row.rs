//! One row of a sweep's results table: what a run produced, or why it failed.

use crate::model::Quantity;
use crate::sim::warm::Start;
use crate::sim::RunResult;
use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Steady within the cycle limit.
    Ok,
    /// The cycle limit was reached before the cycle was steady (values are the last cycle's).
    NotSteady,
    /// The run failed (solver error, panic): no values.
    Failed,
    /// Not run yet (only in a partial file).
    Pending,
}

impl Status {
    /// The name written to files: ok, not_steady, failed or pending.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NotSteady => "not_steady",
            Status::Failed => "failed",
            Status::Pending => "pending",
        }
    }
    /// The status of a [`Status::name`] (None for any other string).
    pub fn from_name(s: &str) -> Option<Status> {
        [
            Status::Ok,
            Status::NotSteady,
            Status::Failed,
            Status::Pending,
        ]
        .into_iter()
        .find(|x| x.name() == s)
    }
}

/// The f64 columns (name, units, long_name) for a model whose work loop is measured on
/// the normalised `length` and `velocity` observables (the root model's lh and vh): P*, the
/// work, the steady-state measures and the operating ranges.
pub fn float_columns(length: &Quantity, velocity: &Quantity) -> [(String, String, String); 8] {
    let c = |n: &str, u: &str, l: &str| (n.to_string(), u.to_string(), l.to_string());
    let range = |q: &Quantity, end: &str, what: &str, how: &str| {
        (
            format!("{}_{end}", q.name),
            q.units.to_string(),
            format!("{what} {} of the last cycle{how}", q.long_name),
        )
    };
    [
        c("p_star", "W kg-1", "P* = f W / m_m of the last cycle"),
        c("work", "J", "work done by the muscle over the last cycle"),
        c(
            "residual",
            "1",
            "max scaled state change over the last cycle",
        ),
        c(
            "p_star_change",
            "1",
            "relative change of P* from the cycle before the last (from the predicted P* when a warm run is steady at its first cycle)",
        ),
        range(length, "min", "smallest", ""),
        range(length, "max", "largest", ""),
        range(velocity, "min", "smallest", " (samples)"),
        range(velocity, "max", "largest", " (samples)"),
    ]
}

/// The names of [`float_columns`], from the observables' names alone (as a file stores them).
pub fn float_column_names(length: &str, velocity: &str) -> [String; 8] {
    [
        "p_star".into(),
        "work".into(),
        "residual".into(),
        "p_star_change".into(),
        format!("{length}_min"),
        format!("{length}_max"),
        format!("{velocity}_min"),
        format!("{velocity}_max"),
    ]
}

/// Number of f64 columns.
pub const N_FLOATS: usize = 8;

/// The i64 columns: name, long_name (units "1"). -1 where a value is not available.
pub const INT_COLUMNS: [(&str, &str); 17] = [
    ("cycles", "number of cycles simulated"),
    (
        "steady_cycle",
        "first cycle that met the steady-state criterion (-1: none)",
    ),
    ("steps", "internal steps taken"),
    ("rhs_evals", "right-hand side evaluations"),
    (
        "rhs_evals_jac",
        "right-hand side evaluations for difference-quotient Jacobians",
    ),
    ("jac_evals", "Jacobian evaluations"),
    ("lin_setups", "linear solver setups"),
    ("err_test_fails", "local error test failures"),
    ("nonlin_iters", "nonlinear solver iterations"),
    ("nonlin_conv_fails", "nonlinear solver convergence failures"),
    ("root_evals", "root function evaluations"),
    ("quad_rhs_evals", "quadrature right-hand side evaluations"),
    ("reinits", "integrator reinitialisations (CVodeReInit)"),
    ("edge_restarts", "integrator restarts at excitation edges"),
    (
        "root_restarts",
        "integrator restarts at located roots (curve breakpoints and turns)",
    ),
    (
        "lingering_roots",
        "root functions set aside for the rest of a segment, lingering at zero",
    ),
    (
        "start",
        "where the cycles started: 0 rest, 1 warm (predicted from the earlier runs of its chain), 2 warm but repeated from rest",
    ),
];

/// The steady (last) cycle's time series of a run, values only (the quantities are the
/// model's observables, the same for every run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Output times (s).
    #[serde(with = "bits_vec")]
    pub t: Vec<f64>,
    /// Excitation u at each time.
    #[serde(with = "bits_vec")]
    pub u: Vec<f64>,
    /// Cycle index of each time.
    pub cycle: Vec<u32>,
    /// One column per observable.
    #[serde(with = "bits_vecs")]
    pub columns: Vec<Vec<f64>>,
}

/// One run's results. Floats are kept bit for bit (the journal stores their bits).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Global run index.
    pub run: u64,
    /// How the run ended.
    pub status: Status,
    /// Why the run failed or is not steady ("" when ok).
    pub error: String,
    /// The values of [`float_columns`], in order (NaN when not available).
    #[serde(with = "bits_vec")]
    pub floats: Vec<f64>,
    /// The values of [`INT_COLUMNS`], in order (-1 when not available).
    pub ints: Vec<i64>,
    /// The steady cycle's series, when the sweep saves them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<Series>,
}

impl Row {
    /// A row without values.
    pub fn empty(run: u64, status: Status, error: String) -> Row {
        Row {
            run,
            status,
            error,
            floats: vec![f64::NAN; N_FLOATS],
            ints: vec![-1; INT_COLUMNS.len()],
            series: None,
        }
    }

    /// The row of a finished run: ok when steady, else not steady with the last cycle's
    /// residual and P* change as the reason; the series only with `save_series`; `start`
    /// where its cycles started.
    pub fn from_result(run: u64, r: &RunResult, start: Start, save_series: bool) -> Row {
        let last = r.last();
        let s = &r.stats;
        let i = |v: u64| i64::try_from(v).unwrap_or(i64::MAX);
        let (status, error) = if r.steady {
            (Status::Ok, String::new())
        } else {
            (
                Status::NotSteady,
                format!(
                    "not steady within {} cycles (residual {:.3e}, P* change {:.3e})",
                    r.cycles.len(),
                    last.residual,
                    last.p_star_change
                ),
            )
        };
        Row {
            run,
            status,
            error,
            floats: vec![
                last.p_star,
                last.work,
                last.residual,
                last.p_star_change,
                last.length_range.0,
                last.length_range.1,
                last.velocity_range.0,
                last.velocity_range.1,
            ],
            ints: vec![
                r.cycles.len() as i64,
                r.steady_cycle.map_or(-1, i64::from),
                s.steps,
                s.rhs_evals,
                s.rhs_evals_jac,
                s.jac_evals,
                s.lin_setups,
                s.err_test_fails,
                s.nonlin_iters,
                s.nonlin_conv_fails,
                s.root_evals,
                s.quad_rhs_evals,
                s.reinits,
                i(r.edge_restarts),
                i(r.root_restarts),
                i(r.lingering_roots),
                start as i64,
            ],
            series: save_series.then(|| Series {
                t: r.steady_series.t.clone(),
                u: r.steady_series.u.clone(),
                cycle: r.steady_series.cycle.clone(),
                columns: r.steady_series.columns.clone(),
            }),
        }
    }

    /// Where the run's cycles started (None for a row without values).
    pub fn start(&self) -> Option<Start> {
        // `start` is the last of INT_COLUMNS.
        match self.ints.get(INT_COLUMNS.len() - 1) {
            Some(0) => Some(Start::Rest),
            Some(1) => Some(Start::Warm),
            Some(2) => Some(Start::WarmFellBack),
            _ => None,
        }
    }

    /// Whether the run counts as a failure: failed or not steady.
    pub fn failed(&self) -> bool {
        matches!(self.status, Status::Failed | Status::NotSteady)
    }
}

mod bits_vec {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|x| x.to_bits())
            .collect::<Vec<u64>>()
            .serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<u64>::deserialize(d)?
            .into_iter()
            .map(f64::from_bits)
            .collect())
    }
}

mod bits_vecs {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    pub fn serialize<S: Serializer>(v: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<u64>>())
            .collect::<Vec<_>>()
            .serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        Ok(Vec::<Vec<u64>>::deserialize(d)?
            .into_iter()
            .map(|c| c.into_iter().map(f64::from_bits).collect())
            .collect())
    }
}
