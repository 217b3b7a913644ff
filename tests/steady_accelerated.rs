//! The default steady-state strategy, Anderson-accelerated cycling with a loose first phase
//! (`solver.periodic = "accelerated"`), against plain cycling and the certified P* of the
//! reference ladders (two Runge-Kutta methods and CVODES, independent of either strategy).

mod common;

use common::{example, run, text};
use workloop::config::LoadedConfig;
use workloop::reference::ladder::{reference, DEFAULT_RTOLS};
use workloop::sim::{simulate, Periodic};

const STIFF: [&str; 2] = ["muscle.strain_rate_max=0.05", "muscle.tau_act=0.025"];

fn load(sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_file(&example(), &sets).unwrap()
}

/// At the default tolerances the accelerated P* is as close to the certified value as plain
/// cycling's (both are rtol-limited: 1.3e-8 on the example), within steady_tol of it, its
/// steady cycle is periodic to steady_tol, and it costs fewer steps in all (loose phase
/// included).
#[test]
fn accelerated_matches_cycling_and_the_certificate_in_fewer_steps() {
    for sets in [&[][..], &STIFF[..]] {
        let lc = load(sets);
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        assert_eq!(settings.periodic, Periodic::Accelerated, "the default");
        let acc = simulate(&*model, &settings).unwrap();
        let mut plain = settings.clone();
        plain.periodic = Periodic::Cycling;
        let cyc = simulate(&*model, &plain).unwrap();
        let certified = reference(&*model, &settings, &DEFAULT_RTOLS, &[]).unwrap();
        assert!(certified.p_star.converged);
        let p_ref = certified.p_star.value;

        let a = acc
            .acceleration
            .as_ref()
            .expect("an accelerated run reports it");
        assert!(a.fallback.is_none(), "{sets:?}: {:?}", a.fallback);
        assert!(acc.steady && acc.last().residual < settings.steady_tol);
        let err_acc = (acc.p_star() / p_ref - 1.0).abs();
        let err_cyc = (cyc.p_star() / p_ref - 1.0).abs();
        assert!(
            err_acc <= err_cyc + settings.steady_tol,
            "{sets:?}: accelerated error {err_acc:.2e}, cycling {err_cyc:.2e}"
        );
        assert!(
            (acc.p_star() / cyc.p_star() - 1.0).abs() < settings.steady_tol,
            "{sets:?}: {} vs {}",
            acc.p_star(),
            cyc.p_star()
        );
        let total = acc.stats.steps + a.loose_stats.steps;
        assert!(
            total < cyc.stats.steps,
            "{sets:?}: {total} steps accelerated (loose {}), {} cycling",
            a.loose_stats.steps,
            cyc.stats.steps
        );
        assert_eq!(acc.cycles.len() as u32, a.tight_cycles);
    }
}

/// At tight tolerances (rtol 1e-12, steady_tol 1e-10) the accelerated P* agrees with the
/// certified one to the steady tolerance: the acceleration and its steady test (with
/// Aitken's error estimate) do not stop early.
#[test]
fn accelerated_is_as_tight_as_asked() {
    for sets in [&[][..], &STIFF[..]] {
        let mut s: Vec<&str> = sets.to_vec();
        s.extend([
            "solver.rtol=1e-12",
            "solver.atol=1e-12",
            "solver.steady_tol=1e-10",
        ]);
        let lc = load(&s);
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let acc = simulate(&*model, &settings).unwrap();
        let certified = reference(&*model, &settings, &DEFAULT_RTOLS, &[]).unwrap();
        let rel = (acc.p_star() / certified.p_star.value - 1.0).abs();
        assert!(rel < 1e-9, "{sets:?}: P* off the certificate by {rel:.2e}");
    }
}

/// u_max = 0: P* is 0 and the state at rest; steady at once (the residual is 0, which the
/// Aitken estimate must not turn into 0/0).
#[test]
fn zero_excitation_is_steady() {
    let lc = load(&["excitation.u_max=0"]);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.steady, "{} cycles", r.cycles.len());
    assert!(r.p_star().abs() < 1e-9);
}

/// The whole run is the physical transient from rest: `output.whole_run` runs plain cycling
/// (no acceleration record), and its series is continuous at every cycle start.
#[test]
fn whole_run_is_plain_cycling() {
    let lc = load(&["output.whole_run=true"]);
    let model = lc.build_model().unwrap();
    let r = simulate(&*model, &lc.settings(&*model)).unwrap();
    assert!(r.acceleration.is_none());
    for w in r.cycles.windows(2) {
        assert_eq!(w[0].state_end, w[1].state_start);
    }
}

/// When the accelerated cycles are not steady, the run is plain cycling from rest and says
/// so: on stderr, in the summary and in the HDF5 file.
#[test]
fn fallback_is_announced() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        dir.path(),
        &[
            "simulate",
            example().to_str().unwrap(),
            "--set",
            "solver.max_cycles=2",
            "--allow-unsteady",
            "-o",
            "run.h5",
        ],
    );
    let err = text(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("the accelerated cycles were not steady in 2 cycles; the cycle was found by plain cycling"),
        "{err}"
    );
    assert!(text(&out.stdout).contains("plain cycling"));
    // The run was accepted: the warning says so, not how to accept it.
    assert!(
        err.contains(
            "warning: not steady after 2 cycles (solver.max_cycles); accepted (--allow-unsteady)"
        ) && !err.contains("pass --allow-unsteady"),
        "{err}"
    );
    let py = std::process::Command::new("/usr/bin/python3")
        .arg("-c")
        .arg("import h5py,sys; s=h5py.File(sys.argv[1])['solver'].attrs; print(s['periodic'], '|', s['fallback'])")
        .arg(dir.path().join("run.h5"))
        .output()
        .unwrap();
    let s = text(&py.stdout);
    assert!(
        s.starts_with("accelerated | the accelerated cycles were not steady"),
        "{s} {}",
        text(&py.stderr)
    );
}

/// Every shipped formulation: the accelerated and the plain-cycling steady cycles agree in P*
/// to the steady tolerance (a neutral direction such as a prescribed drive's clock, which no
/// residual sees, must not carry a loose phase's error into the answer).
#[test]
fn every_formulation_agrees_with_plain_cycling() {
    let dir = common::repo("examples/formulations");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    for f in files {
        let lc = LoadedConfig::from_file(&f, &[]).unwrap();
        let model = lc.build_model().unwrap();
        let settings = lc.settings(&*model);
        let acc = simulate(&*model, &settings).unwrap();
        let mut plain = settings.clone();
        plain.periodic = Periodic::Cycling;
        let cyc = simulate(&*model, &plain).unwrap();
        assert!(acc.steady && cyc.steady, "{}", f.display());
        let rel = (acc.p_star() / cyc.p_star() - 1.0).abs();
        assert!(
            rel < 2.0 * settings.steady_tol,
            "{}: accelerated {} against cycling {} ({rel:.1e})",
            f.display(),
            acc.p_star(),
            cyc.p_star()
        );
    }
}

/// A root function that chatters at zero (a fast-fibre eps0 of 1e-308) restarts the
/// integrator at every located root, and each restart reset the step limit: the run spent
/// minutes in one segment. Now the restarts of a segment are bounded by solver.max_steps,
/// and a function that lingers at zero is set aside (the next test), so the steps the
/// segment then takes are bounded by CVODE's step limit: one line naming the bound, exit 1.
#[test]
fn chattering_roots_are_bounded_by_max_steps() {
    let dir = tempfile::tempdir().unwrap();
    for periodic in ["cycling", "accelerated"] {
        let set = format!("solver.periodic=\"{periodic}\"");
        let out = run(
            dir.path(),
            &[
                "simulate",
                "/dev/null",
                "--set",
                "model.formulation=\"fibre_types\"",
                "--set",
                "model.fibre_types.fast_strain_rate_max=1e-308",
                "--set",
                "solver.max_cycles=3",
                "--set",
                "solver.max_steps=20000",
                "--set",
                &set,
            ],
        );
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{periodic}: {err}");
        assert_eq!(err.lines().count(), 1, "{periodic}: {err}");
        assert!(
            (err.contains("20001 restarts at located roots within one smooth segment")
                && err.contains("more than solver.max_steps = 20000"))
                || err.contains("CV_TOO_MUCH_WORK") && err.contains("max_steps = 20000"),
            "{periodic}: {err}"
        );
    }
}

/// A fibre velocity held at the force-velocity joint vh = 0 (`series_elastic` with a
/// muscle-tendon unit that does not move: l0 = 0.27465 m, u_max = 0.80039) crosses it by
/// rounding at every step. Every restart there was followed by another one a step later,
/// 100 001 of them within 0.1 ms of one segment, and the run ended with exit 1. Now the
/// function is set aside for the rest of its segment and counted; the run is steady, with
/// the P* of stepping through every breakpoint (`kink_restart = false`, which never
/// restarts at one), at the defaults and at loose tolerances, by cycling and accelerated.
#[test]
fn a_root_function_lingering_at_zero_is_set_aside() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::repo("examples/formulations/series_elastic.toml");
    let cfg = cfg.to_str().unwrap();
    let json = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            cfg,
            "--json",
            "--set",
            "muscle.l0=0.27465",
            "--set",
            "excitation.u_max=0.80039",
        ];
        for e in extra {
            args.extend_from_slice(&["--set", e]);
        }
        let out = run(dir.path(), &args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{extra:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&text(&out.stdout)).unwrap();
        assert_eq!(v["steady"], true, "{extra:?}");
        (
            v["p_star"].as_f64().unwrap(),
            v["solver"]["lingering_roots"].as_u64().unwrap(),
        )
    };
    // P*'s natural unit f sigma0 / rho (W/kg): this muscle does no work, its P* is zero to
    // the integration, a few 1e-12 of the unit here.
    let unit = 225000.0 / 1060.0;
    let quick = [
        "solver.rtol=1e-6",
        "solver.atol=1e-6",
        "solver.steady_tol=1e-4",
    ];
    for tol in [&[][..], &quick[..]] {
        // (The turn v_mtu = 0, watched either way, lingers too: the MTU does not move.)
        let (p_through, _) = json(&[tol, &["solver.kink_restart=false"]].concat());
        for periodic in [
            "solver.periodic=\"cycling\"",
            "solver.periodic=\"accelerated\"",
        ] {
            let (p, aside) = json(&[tol, &[periodic]].concat());
            assert!(aside > 0, "{tol:?} {periodic}: nothing set aside");
            let tol_w = if tol.is_empty() { 1e-10 } else { 1e-6 };
            assert!(
                (p - p_through).abs() <= tol_w * unit && p.abs() <= tol_w * unit,
                "{tol:?} {periodic}: P* {p:e} against {p_through:e} stepping through"
            );
        }
    }
}

/// A run that is not steady says, in its one line, its last residual and P* change against
/// steady_tol, and what the residuals did: still falling (more cycles would do), or rising and falling at the integration's noise (the
/// `muscle_mass` example, whose residual floor at its own tolerances is 1e-8 to 7e-8
/// against its steady_tol of 1e-8), with the advice each needs. Exit 3, nothing on stdout
/// but the summary.
#[test]
fn not_steady_says_why_and_what_to_change() {
    let dir = tempfile::tempdir().unwrap();
    let one_line = |config: &std::path::Path, sets: &[&str]| {
        let mut args = vec!["simulate", config.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let out = run(dir.path(), &args);
        assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
        let err = text(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        err
    };
    // A series_elastic case whose cycles contract by 0.897 (steady at cycle 103), stopped
    // at 40.
    let mut sets = common::SLOW_SERIES_ELASTIC.to_vec();
    sets.push("solver.max_cycles=40");
    let slow = one_line(
        &common::repo("examples/formulations/series_elastic.toml"),
        &sets,
    );
    assert!(
        slow.contains(
            "not steady after 40 cycles (solver.max_cycles): the last cycle's state residual"
        ) && slow.contains("against solver.steady_tol 1.0e-6")
            && slow.contains("the residual still falls, by a factor of 0.89")
            && slow.contains("raise solver.max_cycles")
            && slow.ends_with("pass --allow-unsteady to accept\n"),
        "{slow}"
    );
    let chain = one_line(
        &common::repo("examples/formulations/muscle_mass.toml"),
        &["solver.periodic=cycling", "solver.max_cycles=25"],
    );
    assert!(
        chain.contains("the integration's noise: tighten solver.rtol and solver.atol, or raise solver.steady_tol"),
        "{chain}"
    );
    // The default strategy's fallback, not steady either: the one line names it (no
    // separate note saying the cycle was found).
    let fell = one_line(&example(), &["solver.max_cycles=2"]);
    assert!(
        fell.starts_with("workloop: not steady after 2 cycles of plain cycling, the fallback after the accelerated cycles were not steady in 2 cycles (solver.max_cycles): "),
        "{fell}"
    );
}
