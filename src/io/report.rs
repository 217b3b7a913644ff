//! Human-readable and JSON summaries of a run.

use crate::model::Model;
use crate::sim::RunResult;
use serde_json::json;

/// The run summary as one JSON object.
pub fn json_summary(model: &dyn Model, result: &RunResult) -> serde_json::Value {
    let last = result.last();
    json!({
        "p_star": last.p_star,
        "p_star_units": "W kg-1",
        "work": last.work,
        "work_units": "J",
        "steady": result.steady,
        "cycles": result.cycles.len(),
        "steady_cycle": result.steady_cycle,
        "residual": last.residual,
        "p_star_change": if last.p_star_change.is_finite() { json!(last.p_star_change) } else { json!(null) },
        "lh_range": [last.lh_range.0, last.lh_range.1],
        "vh_range": [last.vh_range.0, last.vh_range.1],
        "turns": last.turns,
        "muscle_mass": model.muscle_mass(),
        "initial_state": result.initial_state_description,
        "solver": {
            "stats": result.stats,
            "edge_restarts": result.edge_restarts,
            "root_restarts": result.root_restarts,
            "wall_time_s": result.wall_time_s,
        },
    })
}

/// The run summary for a terminal.
pub fn human_summary(result: &RunResult) -> String {
    let last = result.last();
    let s = &result.stats;
    let mut out = String::new();
    let status = match result.steady_cycle {
        Some(n) => format!(
            "steady at cycle {n} ({} cycles simulated)",
            result.cycles.len()
        ),
        None => format!(
            "NOT steady within {} cycles (residual {:.2e})",
            result.cycles.len(),
            last.residual
        ),
    };
    out += &format!("P*        {:.10} W/kg\n", last.p_star);
    out += &format!("status    {status}\n");
    out += &format!("work      {:.10e} J per cycle\n", last.work);
    out += &format!(
        "lh range  [{:.6}, {:.6}]\n",
        last.lh_range.0, last.lh_range.1
    );
    out += &format!(
        "vh range  [{:.6}, {:.6}] (from output samples)\n",
        last.vh_range.0, last.vh_range.1
    );
    for t in &last.turns {
        out += &format!(
            "turn      t = {:.9} s, {:?}, lh = {:.6}\n",
            t.t, t.kind, t.lh
        );
    }
    out += &format!(
        "solver    {} steps, {} rhs evals (+{} for Jacobians), {} Jacobians, {} linear setups, {} error-test fails, {} nonlinear fails\n",
        s.steps, s.rhs_evals, s.rhs_evals_jac, s.jac_evals, s.lin_setups, s.err_test_fails, s.nonlin_conv_fails
    );
    out += &format!(
        "restarts  {} at excitation edges, {} at located roots; {:.3} s wall time\n",
        result.edge_restarts, result.root_restarts, result.wall_time_s
    );
    out
}
