//! Helpers shared by the tests that run the `workloop` binary.
#![allow(dead_code)] // each test binary uses its own subset

pub mod herzog_leonard;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_workloop");

/// `--set` overrides of `examples/formulations/series_elastic.toml` whose plain cycles
/// contract slowly, by 0.897 per cycle (a fuzz case of 2026-12-21), at rtol = atol = 1e-8,
/// steady_tol 1e-6: steady at cycle 103.
pub const SLOW_SERIES_ELASTIC: [&str; 12] = [
    "model.series_elastic.k_t=119.593",
    "model.series_elastic.slack_ratio=1.3599",
    "model.series_elastic.damping=0.39038",
    "excitation.frequency=1.5465",
    "excitation.duty=0.7863",
    "excitation.u_max=0.5401",
    "muscle.tau_act=0.01178",
    "muscle.strain_rate_max=6.121",
    "solver.rtol=1e-8",
    "solver.atol=1e-8",
    "solver.steady_tol=1e-6",
    "solver.periodic=cycling",
];

/// A path inside the repository, e.g. `repo("examples/root.toml")`.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The shipped example config.
pub fn example() -> PathBuf {
    repo("examples/root.toml")
}

/// Runs the binary in `dir` with `args`.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run the workloop binary")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Bad input refused: exit 2, one line on stderr starting `workloop: ` and holding every
/// needle, no panic, nothing on stdout. Returns the line.
pub fn refused(o: &Output, needles: &[&str]) -> String {
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    assert!(
        e.starts_with("workloop: ") && !e.contains("panicked"),
        "{e}"
    );
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    e
}

/// The states `workloop compare --json` compared (its `name`s), in its order.
pub fn compared_states(json: &serde_json::Value) -> Vec<&str> {
    json.as_array()
        .expect("compare --json is an array")
        .iter()
        .map(|c| c["name"].as_str().expect("name"))
        .collect()
}

/// `workloop sweep` of `base` over one axis, `key` taking `values` (TOML array items, e.g.
/// `0.5, 1.0` or `"root", "fibre_types"`): each run's P* from the file's `runs/p_star`, in
/// run order. The sweep must succeed.
pub fn sweep_p_star(base: &Path, key: &str, values: &str) -> Vec<f64> {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(
        &spec,
        format!(
            "base = {:?}\n[[axis]]\nkey = {key:?}\nvalues = [{values}]\n",
            base.to_str().unwrap()
        ),
    )
    .unwrap();
    let out = dir.path().join("s.h5");
    let o = run(
        dir.path(),
        &["sweep", spec.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let f = hdf5::File::open(&out).unwrap();
    f.dataset("runs/p_star").unwrap().read_raw().unwrap()
}

/// Random valid physiological curve parameters, over the ranges the constraint and
/// inversion tests sweep.
pub mod random_params {
    use rand::Rng;
    use workloop::model::physio::{
        ActiveForceLengthParams, ForceVelocityParams, PassiveForceLengthParams,
    };

    pub fn force_velocity(rng: &mut impl Rng) -> ForceVelocityParams {
        ForceVelocityParams {
            slope_isometric: rng.random_range(0.2..20.0),
            curvature: rng.random_range(0.01..0.99),
            f_max: rng.random_range(1.01..2.5),
            eccentric_shape: [rng.random_range(0.01..0.99), rng.random_range(0.01..0.99)],
        }
    }

    pub fn active_force_length(rng: &mut impl Rng) -> ActiveForceLengthParams {
        let a1: f64 = rng.random_range(0.01..0.98);
        let d1: f64 = rng.random_range(0.01..0.98);
        ActiveForceLengthParams {
            l_min: rng.random_range(0.05..0.95),
            l_max: rng.random_range(1.05..3.0),
            ascending_shape: [a1, rng.random_range(0.01..(1.0 - a1))],
            descending_shape: [d1, rng.random_range(0.01..(1.0 - d1))],
        }
    }

    pub fn passive_force_length(rng: &mut impl Rng) -> PassiveForceLengthParams {
        let l_start = rng.random_range(0.3..1.2);
        PassiveForceLengthParams {
            l_start,
            l_end: l_start + rng.random_range(0.1..1.5),
            f_end: rng.random_range(0.1..3.0),
            stiffness: rng.random_range(0.1..20.0),
            shape: [rng.random_range(0.01..1.0), rng.random_range(0.01..0.99)],
        }
    }
}

/// Checks for any formulation: its Jacobian and its gradient against central differences.
pub mod formulation {
    use nalgebra::DMatrix;
    use workloop::config::LoadedConfig;
    use workloop::model::{Model, Param, Quantity, RootSpec, StateVar, WorkLoopAxes};
    use workloop::sim::gradient::gradient;
    use workloop::sim::shooting::{shoot, ShootingOptions};
    use workloop::sim::simulate;

    /// The dense Jacobian at (y, u) against central differences of the right-hand side (step
    /// 1e-6 of each state's scale), row by row (the rows have different units): each row's
    /// largest difference must be below `tol` times that row's largest entry. Returns the
    /// dense Jacobian.
    pub fn check_jacobian(model: &dyn Model, y: &[f64], u: f64, tol: f64) -> DMatrix<f64> {
        let n = model.states().len();
        let mut dense = DMatrix::<f64>::zeros(n, n);
        model.jacobian(y, u, &mut dense.as_view_mut());
        let mut fd = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            let h = 1e-6 * model.states()[j].scale;
            let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
            yp[j] += h;
            ym[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            model.rhs(&yp, u, &mut fp);
            model.rhs(&ym, u, &mut fm);
            for i in 0..n {
                fd[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        for i in 0..n {
            let scale = fd.row(i).amax().max(1e-30);
            let worst = (dense.row(i) - fd.row(i)).amax();
            assert!(
                worst < tol * scale,
                "{y:?} row {i}: |J - FD| = {worst:e} of {scale:e}"
            );
        }
        // d(power)/dy too: the gradient's work term.
        let mut dp = vec![0.0; n];
        model.d_power_dy(y, u, &mut dp);
        for j in 0..n {
            let h = 1e-6 * model.states()[j].scale;
            let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
            yp[j] += h;
            ym[j] -= h;
            let fd = (model.power(&yp, u) - model.power(&ym, u)) / (2.0 * h);
            let scale = model.power(y, u).abs().max(fd.abs()) / model.states()[j].scale;
            assert!(
                (dp[j] - fd).abs() <= tol * scale.max(1e-300) + 1e-12 * fd.abs(),
                "d power / d y[{j}]: {} vs {fd}",
                dp[j]
            );
        }
        dense
    }

    /// dP*/d(c1, c2, c3, f_d) from the sensitivities against central differences of P* at
    /// Newton-converged orbits, for the config `base` (overrides): each within `tol` of
    /// P*/value. Shooting to 1e-9, differences at a step of 1e-4 of each value.
    pub fn check_gradient(base: &[&str], tol: f64) {
        check_gradient_with(base, 1e-9, 1e-4, tol)
    }

    /// [`check_gradient`] with the shooting tolerance and the relative step given: where the
    /// period map is smooth only to about the integration tolerance (kinks stepped through),
    /// Newton stalls near 1e-8 and the step must be larger.
    pub fn check_gradient_with(base: &[&str], shoot_tol: f64, step: f64, tol: f64) {
        let converged = |extra: Option<String>| {
            let mut sets: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            sets.extend(extra);
            let lc = LoadedConfig::from_text("", "test", &sets).unwrap();
            let model = lc.build_model().unwrap();
            let settings = lc.settings(&*model);
            let r = simulate(&*model, &settings).unwrap();
            let sh = shoot(
                &*model,
                &settings,
                &r.last().state_start,
                &ShootingOptions::new(shoot_tol),
            );
            assert!(sh.converged(), "{:?}", sh.outcome);
            (lc, model, settings, sh.state)
        };
        let (lc, model, settings, y_star) = converged(None);
        let g = gradient(&*model, &settings, &y_star, &lc.param_sens(&*model)).unwrap();
        // Every parameter the model differentiates by (the oscillator's c1, c2, c3, f_d and
        // the formulation's own, if any); the excitation's are the root model's tests'.
        let own: Vec<&str> = model.sensitivity_params().iter().map(|p| p.name).collect();
        let mut checked = 0;
        for (k, p) in g.params.iter().enumerate() {
            if !own.contains(&p.name) {
                continue;
            }
            let v = lc.get(p).unwrap();
            let h = step * v.abs().max(0.1);
            let at = |x: f64| {
                let (_, model, settings, y) = converged(Some(format!("{}={x:e}", p.key)));
                gradient(&*model, &settings, &y, &Default::default())
                    .unwrap()
                    .p_star
            };
            let fd = (at(v + h) - at(v - h)) / (2.0 * h);
            let scale = g.p_star / v.abs().max(0.1);
            assert!(
                (g.d_p_star[k] - fd).abs() < tol * scale,
                "{}: {} vs {fd}",
                p.name,
                g.d_p_star[k]
            );
            checked += 1;
        }
        assert!(checked >= 4 && checked == own.len(), "{checked} of {own:?}");
    }

    /// The formulation configured by `sets` against the root model, at the defaults and at
    /// eps0 = 5, u_max = 0.1: the same states, P*, steady cycle start and step count, to the
    /// bit (a formulation whose extra effect is switched off must do the root model's
    /// operations).
    pub fn check_is_root_exactly(sets: &[&str]) {
        for extra in [
            &[][..],
            &["muscle.strain_rate_max=5", "excitation.u_max=0.1"][..],
        ] {
            let with = |s: &[&str]| {
                let all: Vec<String> = s.iter().chain(extra).map(|v| v.to_string()).collect();
                LoadedConfig::from_text("", "test", &all).unwrap()
            };
            let lc = with(sets);
            let model = lc.build_model().unwrap();
            let r = simulate(&*model, &lc.settings(&*model)).unwrap();
            let root = with(&[]);
            let rm = root.build_root().unwrap();
            let rr = simulate(&rm, &root.settings(&rm)).unwrap();
            assert_eq!(model.states().len(), rm.states().len(), "{sets:?}");
            assert_eq!(r.p_star(), rr.p_star(), "{sets:?} {extra:?}");
            assert_eq!(r.last().state_start, rr.last().state_start);
            assert_eq!(r.stats.steps, rr.stats.steps);
        }
    }

    /// A derived quantity of the model by name.
    pub fn derived(model: &dyn Model, name: &str) -> f64 {
        model
            .derived()
            .iter()
            .find(|(q, _)| q.name == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| panic!("derived {name}"))
    }

    /// A parameter of the model by name.
    pub fn parameter(model: &dyn Model, name: &str) -> f64 {
        model
            .parameters()
            .iter()
            .find(|(p, _)| p.name == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| panic!("parameter {name}"))
    }

    /// The work of observable `index` (a power, W) over one cycle from `y0`: [`PowerOf`]
    /// through the same simulation, its quadrature at the settings' tolerances.
    pub fn cycle_work_of(
        model: &dyn Model,
        settings: &workloop::sim::Settings,
        y0: &[f64],
        index: usize,
    ) -> f64 {
        let mut one = settings.clone();
        one.max_cycles = 1;
        one.min_cycles = 0;
        let m = PowerOf {
            model,
            index,
            y0: y0.to_vec(),
        };
        simulate(&m, &one).unwrap().last().work
    }

    /// The model with its power replaced by one observable: the work quadrature then integrates
    /// that element's power under error control.
    pub struct PowerOf<'a> {
        /// The model.
        pub model: &'a dyn Model,
        /// The observable integrated as the work.
        pub index: usize,
        /// The initial state.
        pub y0: Vec<f64>,
    }

    impl workloop::model::Model for PowerOf<'_> {
        fn states(&self) -> &[StateVar] {
            self.model.states()
        }
        fn initial_state(&self) -> Vec<f64> {
            self.y0.clone()
        }
        fn initial_state_description(&self) -> String {
            "the steady cycle's start".into()
        }
        fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
            self.model.rhs(y, u, ydot)
        }
        fn jacobian(&self, y: &[f64], u: f64, jac: &mut nalgebra::DMatrixViewMut<'_, f64>) {
            self.model.jacobian(y, u, jac)
        }
        fn power(&self, y: &[f64], u: f64) -> f64 {
            let mut out = vec![0.0; self.model.observables().len()];
            self.model.observe(y, u, &mut out);
            out[self.index]
        }
        fn work_scale(&self) -> f64 {
            self.model.work_scale()
        }
        fn muscle_mass(&self) -> f64 {
            self.model.muscle_mass()
        }
        fn roots(&self) -> &[RootSpec] {
            self.model.roots()
        }
        fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
            self.model.eval_roots(y, g)
        }
        fn observables(&self) -> &[Quantity] {
            self.model.observables()
        }
        fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
            self.model.observe(y, u, out)
        }
        fn work_loop(&self) -> WorkLoopAxes {
            self.model.work_loop()
        }
        fn name(&self) -> &'static str {
            self.model.name()
        }
        fn parameters(&self) -> Vec<(Param, f64)> {
            self.model.parameters()
        }
        fn derived(&self) -> Vec<(Quantity, f64)> {
            self.model.derived()
        }
    }

    /// Writes `[model] formulation = NAME` with `table` as `[model.NAME]` and runs
    /// `simulate`: exit 2 and one line on stderr that contains `expect`. Returns that line.
    pub fn check_table_error(name: &str, table: &str, expect: &str) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(
            &path,
            format!("[model]\nformulation = \"{name}\"\n[model.{name}]\n{table}\n"),
        )
        .unwrap();
        let out = super::run(dir.path(), &["simulate", path.to_str().unwrap()]);
        let err = super::text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{table}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{table}: {err}");
        assert!(err.contains(expect), "{table}: {err}");
        assert!(out.stdout.is_empty(), "{table}: output on stdout");
        err
    }
}

/// The independent peers of `tests/peers/` (Python with scipy, run by Debian's
/// /usr/bin/python3): one JSON object in on stdin, one out on stdout.
pub mod peer {
    use super::formulation::{derived, parameter};
    use std::io::Write;
    use std::process::{Command, Stdio};
    use workloop::model::Model;

    /// The model's curves as the peers read them: `fv`, `fa`, `fp`, each with its control
    /// points and end rules.
    pub fn curves(model: &dyn Model) -> serde_json::Value {
        let mut out = serde_json::json!({});
        for c in model.curves() {
            let key = match c.name {
                "force_velocity" => "fv",
                "active_force_length" => "fa",
                "passive_force_length" => "fp",
                other => panic!("curve {other}"),
            };
            out[key] = serde_json::json!({
                "points": c.curve.points(),
                "left": format!("{:?}", c.curve.left_extension()),
                "right": format!("{:?}", c.curve.right_extension()),
            });
        }
        out
    }

    /// The peer `tests/peers/SCRIPT` integrates the run `r` again (plain cycling from the
    /// model's initial state, as many cycles, at rtol 1e-11): the root model's quantities,
    /// the curves, the square wave and `extra` (the formulation's own) go in, and the last
    /// cycle's work must agree to `work_tol` (relative) and the end state to 1e-6 of each
    /// state's scale. Prints both works, both P* and the peer's time.
    pub fn check_run(
        script: &str,
        model: &dyn Model,
        settings: &workloop::sim::Settings,
        r: &workloop::sim::RunResult,
        extra: serde_json::Value,
        work_tol: f64,
    ) {
        let d = |n: &str| derived(model, n);
        let mut spec = serde_json::json!({
            "f0": d("f0"), "l0": d("l0"), "v_scale": d("v_scale"), "m": d("m"), "k": d("k"),
            "b": d("b"), "x0": d("x0"), "muscle_mass": d("muscle_mass"),
            "tau_act": parameter(model, "tau_act"), "beta": parameter(model, "beta"),
            "frequency": settings.wave.frequency, "duty": settings.wave.duty,
            "u_max": settings.wave.u_max,
            "y0": model.initial_state(), "cycles": r.cycles.len(), "rtol": 1e-11,
        });
        for (k, v) in curves(model)
            .as_object()
            .unwrap()
            .iter()
            .chain(extra.as_object().unwrap())
        {
            spec[k] = v.clone();
        }
        let (peer, seconds) = run(script, &spec);
        let w_peer = peer["work"].as_f64().unwrap();
        let w = r.last().work;
        let rel = (w - w_peer).abs() / w_peer.abs();
        eprintln!(
            "work of cycle {}: Rust {w:e}, {script} {w_peer:e}, relative difference {rel:e}; \
             P* {} vs {}; the peer took {seconds:.1} s",
            r.cycles.len() - 1,
            r.p_star(),
            peer["p_star"],
        );
        assert!(rel < work_tol, "{w} vs {w_peer}");
        check_end_state(model, r, &peer, model.states().len());
    }

    /// The first `n` components of the run's last cycle end state agree with the peer's
    /// `state_end` to 1e-6 of each state's scale.
    pub fn check_end_state(
        model: &dyn Model,
        r: &workloop::sim::RunResult,
        peer: &serde_json::Value,
        n: usize,
    ) {
        let end = &r.last().state_end;
        for (i, sv) in model.states()[..n].iter().enumerate() {
            let v = peer["state_end"][i].as_f64().unwrap();
            assert!(
                (end[i] - v).abs() < 1e-6 * sv.scale,
                "{}: {} vs {v}",
                sv.quantity.name,
                end[i]
            );
        }
    }

    /// `tests/peers/SCRIPT` run on `spec`: its JSON answer, and the seconds it took. Fails
    /// (does not skip) without /usr/bin/python3 and scipy: scripts/install-deps installs
    /// python3-scipy.
    pub fn run(script: &str, spec: &serde_json::Value) -> (serde_json::Value, f64) {
        let path = super::repo(&format!("tests/peers/{script}"));
        let start = std::time::Instant::now();
        let mut child = Command::new("/usr/bin/python3")
            .arg(&path)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("/usr/bin/python3 (scripts/install-deps installs it with python3-scipy)");
        child
            .stdin
            .take()
            .unwrap()
            .write_all(spec.to_string().as_bytes())
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "the peer {script} failed ({}): {}",
            out.status,
            super::text(&out.stderr)
        );
        let answer = serde_json::from_slice(&out.stdout).unwrap();
        (answer, start.elapsed().as_secs_f64())
    }
}

/// Names of the entries of `dir`, hidden ones included, sorted.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A `simulate` of the example long enough to be interrupted (at least 400 cycles), writing
/// `run.h5` in `dir`, its standard error piped; returned once its output is claimed (its
/// temporary file exists).
pub fn spawn_long_simulate(dir: &Path) -> std::process::Child {
    let child = Command::new(BIN)
        .current_dir(dir)
        .args([
            "simulate",
            example().to_str().unwrap(),
            "--set",
            "solver.min_cycles=400",
            "-o",
            "run.h5",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !entries(dir).iter().any(|f| f.contains(".tmp-")) {
        assert!(
            t0.elapsed().as_secs() < 60,
            "the run never claimed its output"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child
}
