//! Human-readable and JSON summaries of a run.

use crate::model::Model;
use crate::sim::RunResult;
use serde_json::json;

/// The names of the work loop's length and velocity observables ("lh", "vh").
fn axis_names<'a>(model: &'a dyn Model, result: &RunResult) -> (&'a str, &'a str) {
    let q = model.observables();
    (q[result.axes.length].name, q[result.axes.velocity].name)
}

/// The run summary as one JSON object.
pub fn json_summary(model: &dyn Model, result: &RunResult) -> serde_json::Value {
    let last = result.last();
    let (length, velocity) = axis_names(model, result);
    let turns: Vec<serde_json::Value> = last
        .turns
        .iter()
        .map(|t| {
            let mut o = serde_json::Map::new();
            o.insert("t".into(), json!(t.t));
            o.insert("kind".into(), json!(t.kind));
            o.insert(length.into(), json!(t.length));
            serde_json::Value::Object(o)
        })
        .collect();
    let mut v = json!({
        "p_star": last.p_star,
        "p_star_units": "W kg-1",
        "work": last.work,
        "work_units": "J",
        "steady": result.steady,
        "cycles": result.cycles.len(),
        "steady_cycle": result.steady_cycle,
        "residual": last.residual,
        "p_star_change": if last.p_star_change.is_finite() { json!(last.p_star_change) } else { json!(null) },
        "turns": turns,
        "formulation": model.name(),
        "muscle_mass": model.muscle_mass(),
        "initial_state": result.initial_state_description,
        "solver": {
            "stats": result.stats,
            "edge_restarts": result.edge_restarts,
            "root_restarts": result.root_restarts,
            "lingering_roots": result.lingering_roots,
            "wall_time_s": result.wall_time_s,
        },
    });
    v[format!("{length}_range")] = json!([last.length_range.0, last.length_range.1]);
    v[format!("{velocity}_range")] = json!([last.velocity_range.0, last.velocity_range.1]);
    if let Some(a) = &result.acceleration {
        v["acceleration"] = json!(a);
    }
    v
}

/// P* as the text outputs print it: `decimals` decimals for ordinary magnitudes, and in
/// exponent form with `decimals` decimals below 0.01 W/kg and from 1e6, where the plain form
/// would keep too few significant digits, or print hundreds.
pub fn p_star_text(p: f64, decimals: usize) -> String {
    if p != 0.0 && p.is_finite() && (p.abs() < 1e-2 || p.abs() >= 1e6) {
        format!("{p:.decimals$e}")
    } else {
        format!("{p:.decimals$}")
    }
}

/// The run summary for a terminal.
pub fn human_summary(model: &dyn Model, result: &RunResult) -> String {
    let last = result.last();
    let (length, velocity) = axis_names(model, result);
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
    out += &format!("P*        {} W/kg\n", p_star_text(last.p_star, 10));
    out += &format!("status    {status}\n");
    out += &format!("work      {:.10e} J per cycle\n", last.work);
    out += &format!(
        "{:<9} [{:.6}, {:.6}]\n",
        format!("{length} range"),
        last.length_range.0,
        last.length_range.1
    );
    out += &format!(
        "{:<9} [{:.6}, {:.6}] (from output samples)\n",
        format!("{velocity} range"),
        last.velocity_range.0,
        last.velocity_range.1
    );
    for t in &last.turns {
        out += &format!(
            "turn      t = {:.9} s, {:?}, {length} = {:.6}\n",
            t.t, t.kind, t.length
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
    if result.lingering_roots > 0 {
        out += &format!(
            "roots     {} set aside for the rest of a segment, lingering at zero (their later crossings there stepped through under error control)\n",
            result.lingering_roots
        );
    }
    if let Some(a) = &result.acceleration {
        match &a.fallback {
            Some(why) => out += &format!("steady    {why}; {}\n", result.fallback_ending()),
            None => {
                let loose = match a.loose_rtol {
                    Some(r) => format!(
                        "{} cycles at rtol {r:e} ({} steps, {}), then ",
                        a.loose_cycles,
                        a.loose_stats.steps,
                        if a.loose_steady {
                            "steady"
                        } else {
                            "not steady"
                        }
                    ),
                    None => String::new(),
                };
                out += &format!(
                    "steady    Anderson-accelerated cycling: {loose}{} cycles at the requested tolerances\n",
                    a.tight_cycles
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::p_star_text;

    #[test]
    fn p_star_keeps_its_digits_at_every_magnitude() {
        assert_eq!(p_star_text(68.28146680034, 10), "68.2814668003");
        assert_eq!(p_star_text(0.0, 10), "0.0000000000");
        // Ten decimals would leave two digits of 1.234e-9, or print 309 of 3.03e304.
        assert_eq!(p_star_text(1.23456789012e-9, 10), "1.2345678901e-9");
        assert_eq!(p_star_text(3.0347318577915e304, 10), "3.0347318578e304");
        assert_eq!(p_star_text(-0.005, 10), "-5.0000000000e-3");
        assert_eq!(p_star_text(0.0865597534649, 15), "0.086559753464900");
    }
}
