//! The C baseline's plumbing, shared by `benches/c_baseline.rs` and `tests/c_baseline.rs`:
//! compiling `benches/c/workloop_baseline.c` and giving it every number the Rust model and
//! settings are built from.

use std::path::{Path, PathBuf};
use std::process::Command;
use workloop::config::LoadedConfig;
use workloop::model::curves::CurveKind;

/// Compiles the C baseline into `dir` with `$CC` (default `cc`), `-std=c99 -O2`. A missing
/// compiler panics with one line naming the Debian packages (scripts/install-deps installs
/// them); a failed compile shows the compiler's output.
pub fn compile(manifest: &Path, dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).expect("create the C baseline's directory");
    let exe = dir.join("workloop_baseline");
    let src = manifest.join("benches/c/workloop_baseline.c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-o"])
        .arg(&exe)
        .arg(&src)
        .args([
            "-lsundials_cvodes",
            "-lsundials_nvecserial",
            "-lsundials_sunmatrixdense",
            "-lsundials_sunlinsoldense",
            "-lm",
        ])
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run the C compiler `{cc}` ({e}): install the Debian packages gcc and libc6-dev (scripts/install-deps does)"
            )
        });
    assert!(
        out.status.success(),
        "compiling {} with `{cc}` failed:\n{}",
        src.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// The C program's arguments for `lc`: every number the Rust model and settings are built
/// from, in shortest round-trip form so that both sides parse the same doubles, and `reps`
/// timed repetitions (0: one run, no timing).
pub fn c_args(lc: &LoadedConfig, reps: usize) -> Vec<String> {
    let model = lc.build_root().expect("the root model");
    let s = lc.settings(&model);
    let c = &lc.config;
    let pts = |k: CurveKind| {
        c.curves
            .points(k)
            .expect("points")
            .iter()
            .flat_map(|p| [format!("{:e}", p[0]), format!("{:e}", p[1])])
            .collect::<Vec<_>>()
            .join(",")
    };
    let (m, o, v) = (&c.muscle, &c.oscillator, &c.solver);
    assert!(
        s.kink_restart && v.quad_err_con && v.max_order.is_none() && v.max_step.is_none(),
        "the C baseline implements the default solver options only"
    );
    assert!(
        v.periodic == workloop::sim::Periodic::Cycling,
        "the C baseline is plain cycling from rest: pass solver.periodic = \"cycling\""
    );
    [
        ("l0", m.l0),
        ("sigma0", m.sigma0),
        ("rho", m.rho),
        ("aspect_ratio", m.aspect_ratio),
        ("strain_rate_max", m.strain_rate_max),
        ("tau_act", lc.tau_act().expect("tau_act")),
        ("beta", m.beta),
        ("lambda", c.scaling.lambda),
        ("c1", o.c1),
        ("c2", o.c2),
        ("c3", o.c3),
        ("f_d", lc.f_d()),
        ("frequency", s.wave.frequency),
        ("duty", s.wave.duty),
        ("u_max", s.wave.u_max),
        ("rtol", v.rtol),
        ("atol", v.atol),
        ("steady_tol", s.steady_tol),
    ]
    .iter()
    .map(|(k, x)| format!("{k}={x:e}"))
    .chain([
        format!("fv={}", pts(CurveKind::ForceVelocity)),
        format!("fa={}", pts(CurveKind::ActiveForceLength)),
        format!("fp={}", pts(CurveKind::PassiveForceLength)),
        format!("max_cycles={}", s.max_cycles),
        format!("min_cycles={}", s.min_cycles),
        format!("max_steps={}", s.solver.max_steps),
        format!("samples={}", s.samples_per_cycle),
        format!("reps={reps}"),
    ])
    .collect()
}

/// The counters both sides print, by the C program's names, from a Rust run.
pub fn counters(r: &workloop::sim::RunResult) -> [(&'static str, i64); 14] {
    let s = &r.stats;
    [
        ("cycles", r.cycles.len() as i64),
        ("steady_cycle", r.steady_cycle.map_or(-1, |n| n as i64)),
        ("steps", s.steps),
        ("rhs_evals", s.rhs_evals),
        ("jac_evals", s.jac_evals),
        ("lin_setups", s.lin_setups),
        ("err_test_fails", s.err_test_fails),
        ("nonlin_iters", s.nonlin_iters),
        ("nonlin_conv_fails", s.nonlin_conv_fails),
        ("root_evals", s.root_evals),
        ("quad_rhs_evals", s.quad_rhs_evals),
        ("reinits", s.reinits),
        ("edge_restarts", r.edge_restarts as i64),
        ("root_restarts", r.root_restarts as i64),
    ]
}
