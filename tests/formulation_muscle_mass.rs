//! The muscle with mass (formulation "muscle_mass") against what it must reduce to and what
//! its scaling must keep: the root model in its limits, the one dimensionless group its mass
//! adds, its Jacobian (dense and banded) against central differences, its gradient against
//! differences of P*, and its config errors.

mod common;

use workloop::config::LoadedConfig;
use workloop::model::{Model, Param, Quantity, RootSpec, StateVar, WorkLoopAxes};
use workloop::sim::{simulate, RunResult};
use workloop::solver::BandMut;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=muscle_mass".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

fn run_model(model: &dyn Model, lc: &LoadedConfig) -> RunResult {
    let r = simulate(model, &lc.settings(model)).unwrap();
    assert!(r.steady, "not steady");
    r
}

fn p_star(sets: &[&str]) -> (f64, RunResult, LoadedConfig) {
    let lc = load(sets);
    let model = lc.build_model().unwrap();
    let r = run_model(&*model, &lc);
    (r.p_star(), r, lc)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const TIGHT: [&str; 4] = [
    "solver.rtol=1e-10",
    "solver.atol=1e-10",
    "solver.steady_tol=1e-8",
    "solver.max_cycles=400",
];

/// N = 1 with no inertia is the root model: the same state and the same formulas. The right-
/// hand side, the root functions and the power are the root model's to the bit; the
/// Jacobian's acceleration row is not (it adds each force derivative divided by the mass, where
/// the root model divides the row's sum once), and the Jacobian only steers Newton's corrector,
/// so the runs take the same steps and agree to rounding: measured 2.0e-14 relative in P* with
/// the default curves of 2026-12-20 (bit for bit with the hand-made force-velocity curve before
/// them, by the chance of Newton's last corrections). Summing the row first makes them agree
/// to the bit by construction, but changes the chain's runs at N > 1 by rounding, and its
/// slowly converging example from 33 to 194 cycles: left for when the muscle_mass figures are
/// next measured. Both by plain cycling: the accelerated default's iterates depend on the
/// state vector's layout (its Anderson step is a least-squares solve), which is not the model.
#[test]
fn one_massless_segment_is_the_root_model_exactly() {
    let (p, r, _) = p_star(&[
        "model.muscle_mass.segments=1",
        "model.muscle_mass.inertial_fraction=0",
        "solver.periodic=cycling",
    ]);
    let root = LoadedConfig::defaults();
    let rm = root.build_root().unwrap();
    let mut rs = root.settings(&rm);
    rs.periodic = workloop::sim::Periodic::Cycling;
    let rr = simulate(&rm, &rs).unwrap();
    assert!(rel(p, rr.p_star()) <= 1e-13, "{p} vs {}", rr.p_star());
    for (a, b) in r.last().state_start.iter().zip(&rr.last().state_start) {
        assert!((a - b).abs() <= 1e-13 * b.abs().max(1e-3), "{a} vs {b}");
    }
    assert_eq!(r.stats, rr.stats);
}

/// N = 1 with the whole muscle mass on the moving node is the root model with the
/// oscillator's mass m replaced by m + m_m (its k and b unchanged).
#[test]
fn one_segment_with_its_mass_at_the_end_is_the_root_model_with_m_plus_m_m() {
    for lambda in ["1", "50"] {
        let lam = format!("scaling.lambda={lambda}");
        let mut sets = vec![
            "model.muscle_mass.segments=1",
            "model.muscle_mass.distribution=\"moving_end\"",
            &lam,
        ];
        sets.extend(TIGHT);
        let (p, _, _) = p_star(&sets);
        let mut root_sets: Vec<String> = TIGHT.iter().map(|s| s.to_string()).collect();
        root_sets.push(lam.clone());
        let root = LoadedConfig::from_text("", "test", &root_sets).unwrap();
        let mut rm = root.build_root().unwrap();
        rm.oscillator.m += rm.muscle.geometry.mass;
        let rr = simulate(&rm, &root.settings(&rm)).unwrap();
        assert!(
            rel(p, rr.p_star()) < 1e-9,
            "lambda {lambda}: {p} vs {}",
            rr.p_star()
        );
        // The mass matters at lambda = 50 (a 1 m muscle): the check is not vacuous there.
        if lambda == "50" {
            let plain = simulate(&root.build_root().unwrap(), &root.settings(&rm)).unwrap();
            assert!(rel(p, plain.p_star()) > 1e-2, "{p} vs {}", plain.p_star());
        }
    }
}

/// m_m -> 0 with N > 1 approaches the root model (massless interior nodes are not a state:
/// the limit is singular). Measured at lambda = 100, N = 4: the relative P* change falls
/// with order 1.6 over two decades of f_in (3.1e-2, 6.9e-4, 1.9e-5 at f_in = 0.1, 0.01,
/// 0.001), and locally with order 1.5 to 1.8 between f_in = 0.2 and 5e-5 (steps of 2 to
/// 2.5; below, the change nears the tolerances). With the hand-made force-velocity curve
/// and its oscillator, the defaults until 2026-12-20, the order was 2.1 over the same two
/// decades.
#[test]
fn the_massless_limit_is_approached_at_order_1_6() {
    let mut root_sets: Vec<String> = TIGHT.iter().map(|s| s.to_string()).collect();
    root_sets.push("scaling.lambda=100".into());
    let root = LoadedConfig::from_text("", "test", &root_sets).unwrap();
    let rm = root.build_root().unwrap();
    let p_root = simulate(&rm, &root.settings(&rm)).unwrap().p_star();
    let mut errors = Vec::new();
    for f_in in ["0.1", "0.01", "0.001"] {
        let fi = format!("model.muscle_mass.inertial_fraction={f_in}");
        let mut sets = vec!["model.muscle_mass.segments=4", "scaling.lambda=100", &fi];
        sets.extend(TIGHT);
        let (p, _, _) = p_star(&sets);
        errors.push(rel(p, p_root));
    }
    eprintln!("relative P* change at f_in = 0.1, 0.01, 0.001: {errors:?}");
    let order = (errors[0] / errors[2]).log10() / 2.0;
    assert!((order - 1.6).abs() < 0.25, "order {order} ({errors:?})");
    assert!(errors[2] < 3e-5, "{errors:?}");
}

/// The chain is a lumped-mass discretisation of a rod, so where the rod's stress has
/// stiffness everywhere over the cycle P* must converge in N at second order. The shipped
/// example with a passive curve that is never slack (`examples/muscle-mass-taut.toml`,
/// lambda = 30) shows it: P* at N = 16, 32 and 64 changes by -7.0e-4 and then -1.5e-4 W/kg,
/// observed order 2.22 (from N = 8, 16, 32: -3.8e-3 and -7.0e-4, order 2.43, the next
/// term still showing). (With the default curve, slack below lh = 1.151, the same ladder
/// changes by +0.080 and +0.060 W/kg: README, "Convergence in N".) These loose tolerances
/// move P* by at most 2.0e-7 (relative) from the default ones' (N = 8 to 64), below the
/// changes measured (2.6e-6 relative and more); at the default ones the order is 2.11.
#[test]
fn a_chain_whose_passive_curve_is_never_slack_converges_in_n_at_second_order() {
    // P* falls towards its limit as N grows (measured: both changes negative).
    falls_at_second_order("examples/muscle-mass-taut.toml", [16, 32, 64], 0.4);
}

/// P* of the shipped chain `file` at the three N (rtol 1e-8, steady_tol 1e-6) falls with N,
/// and the observed order of its changes is within `tol` of 2.
fn falls_at_second_order(file: &str, segments: [usize; 3], tol: f64) {
    let p: Vec<f64> = segments
        .iter()
        .map(|n| {
            let sets = [
                format!("model.muscle_mass.segments={n}"),
                "solver.rtol=1e-8".into(),
                "solver.steady_tol=1e-6".into(),
            ];
            let lc = LoadedConfig::from_file(&common::repo(file), &sets).unwrap();
            let model = lc.build_model().unwrap();
            run_model(&*model, &lc).p_star()
        })
        .collect();
    let (d1, d2) = (p[1] - p[0], p[2] - p[1]);
    let order = (d1 / d2).log2();
    eprintln!("{file}: P* at N = {segments:?}: {p:?}; changes {d1:e}, {d2:e}; order {order}");
    assert!(d1 < 0.0 && d2 < 0.0, "{p:?}");
    assert!((order - 2.0).abs() < tol, "order {order} ({p:?})");
}

/// A fibre damper in each segment (beta_f = 0.01, `examples/muscle-mass-damped.toml`, the
/// default curves, lambda = 30) gives the rod's stress a viscous part everywhere over the
/// cycle, also where the passive curve is slack and the activation low, and P* converges in N
/// at second order: P* at N = 8, 16 and 32 changes by -9.8e-3 and then -2.6e-3 W/kg, observed
/// order 1.90, and 1.99 from N = 16, 32, 64 (measured 2026-12-21). The undamped chain's same
/// ladder from N = 8 changes by +0.202 and +0.080 W/kg (order 1.33: README, "Convergence in
/// N").
#[test]
fn a_chain_with_fibre_damping_converges_in_n_at_second_order() {
    falls_at_second_order("examples/muscle-mass-damped.toml", [8, 16, 32], 0.3);
}

/// Three segments with beta_f = 0.05 at lambda = 30, run from rest by plain cycling at the
/// tight tolerances (a trajectory a peer can follow cycle for cycle: accelerated cycles jump).
fn three_damped_segments() -> (LoadedConfig, Box<dyn Model>, RunResult) {
    let mut sets = vec![
        "model.muscle_mass.segments=3",
        "model.muscle_mass.fibre_damping=0.05",
        "scaling.lambda=30",
        "solver.periodic=cycling",
    ];
    sets.extend(&TIGHT[..3]);
    let lc = load(&sets);
    let model = lc.build_model().unwrap();
    let r = run_model(&*model, &lc);
    (lc, model, r)
}

/// The chain's equations integrated by scipy (tests/peers/muscle_mass.py: written from the
/// README's equations, its own Bézier evaluation and node masses, Radau at rtol 1e-11, the
/// work as a state), three segments with fibre damping at lambda = 30, from the same initial
/// state for as many cycles as the Rust run took by plain cycling (6): the last cycle's work
/// agrees to 1e-7 relative (measured 2.9e-9; P* 59.064823282 against 59.064823452 W/kg,
/// where beta_f = 0.05 moves it by 4 %) and the end state to 1e-6 of each scale. The peer
/// takes about 26 s. Fails (does not skip) without /usr/bin/python3 and scipy.
#[test]
fn scipy_peer_agrees() {
    let (lc, model, r) = three_damped_segments();
    let settings = lc.settings(&*model);
    let p = |n: &str| common::formulation::parameter(&*model, n);
    let extra = serde_json::json!({
        "l_tot": common::formulation::derived(&*model, "l_tot"), "segments": p("segments"),
        "inertial_fraction": p("inertial_fraction"), "fibre_damping": p("fibre_damping"),
    });
    common::peer::check_run("muscle_mass.py", &*model, &settings, &r, extra, 1e-7);
}

/// Energy over a steady cycle: the elastic elements and the nodes' kinetic energy return to
/// their values, so the work delivered to the oscillator, W = integral of F_N zdot_N, is the
/// contractile elements' work plus the dampers' (negative) work, each summed over the
/// segments from the `power_*` observables. Three segments with beta_f = 0.05 at lambda = 30,
/// one cycle from the steady start of plain cycling at rtol 1e-10 (residual below 1e-8).
/// Measured: W_pe/W 9.3e-10, (W_ce + W_pe + W_damper - W)/W -1.4e-9, the dampers taking 6.2 %
/// of W.
#[test]
fn work_is_the_contractile_work_less_what_the_dampers_dissipate() {
    use workloop::model::muscle_mass::{POWER_CE, POWER_DAMPER, POWER_PE};
    let (lc, model, r) = three_damped_segments();
    let settings = lc.settings(&*model);
    let y0 = &r.last().state_end;
    let work_of = |index| common::formulation::cycle_work_of(&*model, &settings, y0, index);
    let power = model
        .observables()
        .iter()
        .position(|q| q.name == "power")
        .unwrap();
    let w = work_of(power);
    let (ce, pe, damper) = (work_of(POWER_CE), work_of(POWER_PE), work_of(POWER_DAMPER));
    eprintln!(
        "W = {w:e} J; W_ce = {ce:e}, W_pe = {pe:e}, W_damper = {damper:e}; W_pe/W = {:e}, \
         W_damper/W = {:e}, (sum - W)/W = {:e}",
        pe / w,
        damper / w,
        (ce + pe + damper - w) / w
    );
    assert!((pe / w).abs() < 1e-7, "pe {pe} of {w}");
    assert!(damper < 0.0 && -damper / w > 1e-2, "damper {damper} of {w}");
    assert!(((ce + pe + damper) - w).abs() / w < 1e-7);
}

/// With mass, P* is no longer lambda-invariant, but only through G = rho l0^2 f^2 / sigma0:
/// two sizes with the same G (rho changed to compensate) do the same dimensionless work
/// W/(F0 l0), and P* = f (sigma0/rho) W/(F0 l0) follows sigma0/rho. A size with another G
/// does not (the control).
#[test]
fn mass_breaks_lambda_invariance_only_through_one_group() {
    let dimensionless = |sets: &[&str]| {
        let mut all = vec!["model.muscle_mass.segments=4"];
        all.extend(sets);
        all.extend(TIGHT);
        let lc = load(&all);
        let model = lc.build_model().unwrap();
        let r = run_model(&*model, &lc);
        let get = |n: &str| common::formulation::derived(&*model, n);
        (r.last().work / (get("f0") * get("l0")), r.p_star())
    };
    let (w10, p10) = dimensionless(&["scaling.lambda=10"]);
    let (w20, p20) = dimensionless(&["scaling.lambda=20", "muscle.rho=265"]);
    let (w20_other, _) = dimensionless(&["scaling.lambda=20"]);
    eprintln!("W/(F0 l0): {w10} (lambda 10), {w20} (lambda 20, rho/4), {w20_other} (lambda 20)");
    assert!(rel(w20, w10) < 1e-8, "{w20} vs {w10}");
    assert!(rel(p20 / p10, 4.0) < 1e-8, "{p20} / {p10}");
    assert!(rel(w20_other, w10) > 1e-4, "control: {w20_other} vs {w10}");
}

/// The Jacobian against central differences of the right-hand side, at a state away from
/// rest and from the curves' breakpoints, dense and banded, and nothing outside the band.
#[test]
fn jacobian_matches_central_differences_dense_and_banded() {
    for damping in ["0", "0.1"] {
        jacobian_check(damping);
    }
}

fn jacobian_check(damping: &str) {
    let lc = load(&[
        "model.muscle_mass.segments=3",
        "scaling.lambda=10",
        &format!("model.muscle_mass.fibre_damping={damping}"),
    ]);
    let model = lc.build_model().unwrap();
    let n = model.states().len();
    let mut y = model.initial_state();
    let l0 = 0.2;
    for i in 0..3 {
        y[3 * i] = 0.3 + 0.1 * i as f64;
        y[3 * i + 1] += [0.011, -0.004, 0.023][i] * l0;
        y[3 * i + 2] = [0.7, -0.3, 0.45][i] * l0;
    }
    let u = 0.8;
    let dense = common::formulation::check_jacobian(&*model, &y, u, 1e-6);
    let (mu, ml) = model.bandwidths().unwrap();
    let ldim = mu + ml + 1 + ml;
    let mut data = vec![0.0; n * ldim];
    let mut band = BandMut::new(&mut data, n, ldim, mu + ml, (mu, ml)).unwrap();
    model.jacobian_band(&y, u, &mut band);
    for j in 0..n {
        for i in 0..n {
            if band.contains(i, j) {
                assert_eq!(band[(i, j)], dense[(i, j)], "({i}, {j})");
            } else {
                assert_eq!(dense[(i, j)], 0.0, "({i}, {j}) outside the band");
            }
        }
    }
}

/// The same chain solved with the dense linear solver (a wrapper that hides the band) and
/// with the band solver gives the same P*.
#[test]
fn band_and_dense_solvers_agree() {
    struct Dense<'a>(&'a dyn Model);
    impl Model for Dense<'_> {
        fn states(&self) -> &[StateVar] {
            self.0.states()
        }
        fn initial_state(&self) -> Vec<f64> {
            self.0.initial_state()
        }
        fn initial_state_description(&self) -> String {
            self.0.initial_state_description()
        }
        fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
            self.0.rhs(y, u, ydot)
        }
        fn jacobian(&self, y: &[f64], u: f64, jac: &mut nalgebra::DMatrixViewMut<'_, f64>) {
            self.0.jacobian(y, u, jac)
        }
        fn power(&self, y: &[f64], u: f64) -> f64 {
            self.0.power(y, u)
        }
        fn work_scale(&self) -> f64 {
            self.0.work_scale()
        }
        fn muscle_mass(&self) -> f64 {
            self.0.muscle_mass()
        }
        fn roots(&self) -> &[RootSpec] {
            self.0.roots()
        }
        fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
            self.0.eval_roots(y, g)
        }
        fn observables(&self) -> &[Quantity] {
            self.0.observables()
        }
        fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
            self.0.observe(y, u, out)
        }
        fn work_loop(&self) -> WorkLoopAxes {
            self.0.work_loop()
        }
        fn name(&self) -> &'static str {
            self.0.name()
        }
        fn parameters(&self) -> Vec<(Param, f64)> {
            self.0.parameters()
        }
        fn derived(&self) -> Vec<(Quantity, f64)> {
            self.0.derived()
        }
    }
    let mut sets = vec!["model.muscle_mass.segments=8", "scaling.lambda=30"];
    sets.extend(TIGHT);
    let lc = load(&sets);
    let model = lc.build_model().unwrap();
    let banded = run_model(&*model, &lc);
    let dense = run_model(&Dense(&*model), &lc);
    assert!(
        rel(banded.p_star(), dense.p_star()) < 1e-8,
        "{} vs {}",
        banded.p_star(),
        dense.p_star()
    );
}

/// dP*/d(c1, c2, c3, f_d) from the sensitivities against central differences of P* from
/// Newton-converged orbits. With N > 1 the segments' kinks are stepped through, the period
/// map is smooth only to about the tolerance and Newton stalls near 1e-8: shooting to 1e-7,
/// steps of 1e-3 (difference error about 1e-4 of scale).
#[test]
fn gradient_matches_central_differences() {
    common::formulation::check_gradient_with(
        &[
            "model.formulation=muscle_mass",
            "model.muscle_mass.segments=2",
            "model.muscle_mass.fibre_damping=0.05",
            "scaling.lambda=50",
            "oscillator.c3=0.2",
            "solver.rtol=1e-10",
            "solver.atol=1e-10",
        ],
        1e-7,
        1e-3,
        1e-3,
    );
}

/// Each bad value of the table: exit 2, one line naming the key and what is allowed.
#[test]
fn bad_tables_are_one_line_errors() {
    let cases: [(&str, &str); 12] = [
        ("segments = 2.5", "model.muscle_mass.segments"),
        ("segments = 0", "model.muscle_mass.segments"),
        ("segments = 1001", "model.muscle_mass.segments"),
        (
            "inertial_fraction = -1",
            "model.muscle_mass.inertial_fraction",
        ),
        // A share of the muscle's mass: 100 (more mass than the muscle has) was accepted.
        (
            "inertial_fraction = 1.5",
            "model.muscle_mass.inertial_fraction: 1.5: must be in [0, 1]",
        ),
        (
            "inertial_fraction = 100",
            "model.muscle_mass.inertial_fraction",
        ),
        (
            "segments = 3\ninertial_fraction = 0",
            "model.muscle_mass.inertial_fraction",
        ),
        (
            "distribution = \"uniform\"",
            "model.muscle_mass.distribution",
        ),
        (
            "segments = 2\ndistribution = \"moving_end\"",
            "model.muscle_mass.distribution",
        ),
        ("segment = 4", "did you mean `segments`"),
        ("fibre_damping = -0.1", "model.muscle_mass.fibre_damping"),
        ("fibre_damping = nan", "model.muscle_mass.fibre_damping"),
    ];
    for (table, expect) in cases {
        common::formulation::check_table_error("muscle_mass", table, expect);
    }
}

/// Newton shooting can converge to a fixed point of the chain's equations where a segment
/// has gone through zero length (here l_i/(l0/N) = -4.06 at the cycle start: a passive,
/// damped chain pushed by x0 = 1.5 (l_tot - l0)). That is no muscle's orbit: the run falls
/// back to plain cycling from rest, says why, and gives cycling's P* to the bit. It used to
/// end with exit 1, blaming the load for a length the iterate, not the load, produced.
#[test]
fn shooting_to_an_orbit_outside_the_domain_falls_back_to_cycling() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::repo("examples/formulations/muscle_mass.toml");
    let sim = |periodic: &str| {
        let set = format!("solver.periodic=\"{periodic}\"");
        let out = common::run(
            dir.path(),
            &[
                "simulate",
                cfg.to_str().unwrap(),
                "--json",
                "--set",
                "oscillator.c3=1.5",
                "--set",
                "excitation.u_max=0",
                "--set",
                "model.muscle_mass.fibre_damping=0.7",
                "--set",
                &set,
            ],
        );
        let err = common::text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{periodic}: {err}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (v, err)
    };
    let (shot, err) = sim("shooting");
    assert_eq!(shot["shooting"]["outcome"]["kind"], "outside_domain");
    assert!(
        err.contains("Newton converged to an orbit outside the model's domain")
            && err.contains("the cycle was found by plain cycling"),
        "{err}"
    );
    let (cycled, _) = sim("cycling");
    assert_eq!(shot["steady"], true);
    assert_eq!(
        shot["p_star"].as_f64().unwrap().to_bits(),
        cycled["p_star"].as_f64().unwrap().to_bits()
    );
}

/// A branch of periodic orbits that runs out of the model's domain: continued in c3 from
/// 1.45 (u_max = 0.01, a damped chain of 8), the first segment's length at cycle start,
/// l_1 = l_tot - z_1 (README), falls to zero near c3 = 1.5583, and the equations' orbits
/// go on beyond it with l_1 < 0. The continuation used to follow them to --to 1.6 (exit 0,
/// 51 points, 9 of them with a segment of negative length); every converged point's period
/// is now checked as Newton shooting's fixed point is, and the branch stops there (exit 1,
/// one line, the points so far on stdout). Each reported point is checked here from its
/// state by the README's formula, not by the solver's check.
#[test]
fn a_branch_stops_where_its_orbits_leave_the_domain() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::repo("examples/formulations/muscle_mass.toml");
    let sets = [
        "oscillator.c3=1.45",
        "excitation.u_max=0.01",
        "model.muscle_mass.fibre_damping=0.7",
        "solver.rtol=1e-6",
        "solver.atol=1e-6",
        "solver.steady_tol=1e-4",
    ];
    let mut args = vec!["continue", cfg.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--param", "oscillator.c3", "--to", "1.6", "--json"]);
    let out = common::run(dir.path(), &args);
    let err = common::text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("the branch's orbits leave the model's domain beyond oscillator.c3 = 1.558")
            && err.contains("the shortest segment's normalised length"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reached"], false);
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = LoadedConfig::from_file(&cfg, &owned).unwrap();
    let model = lc.build_model().unwrap();
    let l_tot = common::formulation::derived(&*model, "l_tot");
    let l0 = common::formulation::derived(&*model, "l0");
    let points = v["points"].as_array().unwrap();
    let mut last = (0.0, 0.0);
    for p in points {
        let y: Vec<f64> = p["state"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        // z_i is every third state from index 1; z_0 = l_tot.
        let mut z_prev = l_tot;
        let mut shortest = f64::INFINITY;
        for z in y.iter().skip(1).step_by(3) {
            shortest = shortest.min((z_prev - z) / (l0 / 8.0));
            z_prev = *z;
        }
        let c3 = p["p"].as_f64().unwrap();
        assert!(shortest > 0.0, "c3 = {c3}: l_i/(l0/N) = {shortest}");
        last = (c3, shortest);
    }
    eprintln!(
        "{} points, the last at c3 = {}, its shortest l_i/(l0/N) = {:e}",
        points.len(),
        last.0,
        last.1
    );
    assert!((1.5582..1.5584).contains(&last.0), "{last:?}");
    assert!(last.1 < 1e-4, "{last:?}");
}
