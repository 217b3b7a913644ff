//! The paper's Table 3 with the shipped defaults: its pattern, its lambda-invariance, and the
//! `table3` command's outputs.

use workloop::config::LoadedConfig;
use workloop::paper::{self, Row};
use workloop::sim::RunResult;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The run of `rows` at (f, eps0, u_max, lambda).
fn find(rows: &[Row], f: f64, eps0: f64, u: f64, lambda: f64) -> &RunResult {
    &rows
        .iter()
        .find(|r| {
            r.frequency == f && r.strain_rate_max == eps0 && r.u_max == u && r.lambda == lambda
        })
        .unwrap_or_else(|| panic!("no row f {f} eps0 {eps0} u_max {u} lambda {lambda}"))
        .result
}

/// The paper's 8 (f, eps0, u_max) rows, in its order.
fn grid() -> impl Iterator<Item = (f64, f64, f64, f64)> {
    paper::PAPER.iter().copied()
}

/// The four (f, eps0) of the table.
const F_EPS0: [(f64, f64); 4] = [(0.5, 5.0), (1.0, 5.0), (1.0, 10.0), (2.0, 10.0)];

/// The README's table: P* to 4 decimals at lambda = 1 (and 10), and the relative
/// deviation from the paper rounded to a whole per cent, as the README states it.
fn check_column(rows: &[Row], printed: [&str; 8]) {
    for ((f, eps0, u, _), want) in grid().zip(printed) {
        for lambda in [1.0, 10.0] {
            let p = find(rows, f, eps0, u, lambda).p_star();
            assert_eq!(
                format!("{p:.4}"),
                want,
                "f {f} eps0 {eps0} u_max {u} lambda {lambda}: P* {p}"
            );
        }
    }
}

/// The paper's qualitative pattern, which the README says holds with both oscillators.
fn check_pattern(rows: &[Row]) {
    let p = |f, eps0, u| find(rows, f, eps0, u, 1.0).p_star();
    // Fast beats slow at 1 Hz, at both excitations.
    assert!(p(1.0, 10.0, 1.0) > p(1.0, 5.0, 1.0));
    assert!(p(1.0, 10.0, 0.1) > p(1.0, 5.0, 0.1));
    // 1 Hz beats 0.5 Hz for the slow muscle and 2 Hz for the fast one at u_max = 1.
    assert!(p(1.0, 5.0, 1.0) > p(0.5, 5.0, 1.0));
    assert!(p(1.0, 10.0, 1.0) > p(2.0, 10.0, 1.0));
}

/// min and max over the four (f, eps0) of P*(u_max = 1) / P*(u_max = 0.1) at lambda = 1.
fn u_max_ratios(rows: &[Row]) -> (f64, f64) {
    let r: Vec<f64> = F_EPS0
        .iter()
        .map(|&(f, e)| find(rows, f, e, 1.0, 1.0).p_star() / find(rows, f, e, 0.1, 1.0).p_star())
        .collect();
    eprintln!("u_max 1 / 0.1: {r:?}");
    (
        r.iter().copied().fold(f64::INFINITY, f64::min),
        r.iter().copied().fold(0.0, f64::max),
    )
}

/// Relative deviations P* / P*_paper - 1 at lambda = 1, in the paper's order.
fn deviations(rows: &[Row]) -> Vec<f64> {
    grid()
        .map(|(f, e, u, paper)| find(rows, f, e, u, 1.0).p_star() / paper - 1.0)
        .collect()
}

#[test]
fn table3_has_the_papers_pattern_and_the_readmes_values() {
    let rows = paper::run(&LoadedConfig::defaults(), false).unwrap();
    assert_eq!(rows.len(), 16);
    assert!(rows.iter().all(|r| r.result.steady));
    check_column(
        &rows,
        [
            "0.0651", "25.3462", "0.1325", "31.4334", "0.1820", "63.0527", "0.4028", "49.4680",
        ],
    );
    check_pattern(&rows);
    let p = |f, eps0, u| find(&rows, f, eps0, u, 1.0).p_star();
    // "u_max = 1 gives far more than u_max = 0.1: 123x to 390x here" (measured 122.8 to
    // 389.6; the README rounds them).
    let (lo, hi) = u_max_ratios(&rows);
    assert_eq!((lo.round(), hi.round()), (123.0, 390.0), "{lo} {hi}");
    // "at u_max = 1 our P* is 23% to 91% above the paper's; at u_max = 0.1 it is 3 to 19
    // times below it" (measured 23.0% to 91.4%, 2.8 to 18.8 times).
    let dev = deviations(&rows);
    let strong: Vec<f64> = dev.iter().skip(1).step_by(2).copied().collect();
    let weak: Vec<f64> = dev.iter().step_by(2).map(|d| 1.0 / (1.0 + d)).collect();
    eprintln!("u_max = 1: {strong:?} above the paper; u_max = 0.1: {weak:?} times below");
    let pct =
        |v: &[f64], f: fn(f64, f64) -> f64, init| (v.iter().copied().fold(init, f) * 100.0).round();
    assert_eq!(pct(&strong, f64::min, f64::INFINITY), 23.0);
    assert_eq!(pct(&strong, f64::max, 0.0), 91.0);
    assert_eq!(
        weak.iter().copied().fold(f64::INFINITY, f64::min).round(),
        3.0
    );
    assert_eq!(weak.iter().copied().fold(0.0, f64::max).round(), 19.0);
    // "at u_max = 0.1 the fast muscle does better at 2 Hz than at 1 Hz (the paper: the opposite)".
    assert!(p(2.0, 10.0, 0.1) > p(1.0, 10.0, 0.1));
    let paper = |f, eps0, u| {
        paper::PAPER
            .iter()
            .find(|r| (r.0, r.1, r.2) == (f, eps0, u))
            .unwrap()
            .3
    };
    assert!(paper(2.0, 10.0, 0.1) < paper(1.0, 10.0, 0.1));
    // "17x to 23x in the paper" (16.5 to 22.7).
    let ratios: Vec<f64> = F_EPS0
        .iter()
        .map(|&(f, e)| paper(f, e, 1.0) / paper(f, e, 0.1))
        .collect();
    let (plo, phi) = (
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max),
    );
    assert_eq!((plo.round(), phi.round()), (17.0, 23.0), "{ratios:?}");
    // Operating lengths: at u_max = 0.1 only the end of the descending limb, lh 1.43 to 1.47,
    // where FA is 0.25 to 0.30 and the active force a FA FV at most 0.047 F0, on a passive
    // force of 0.15 to 0.19 F0; at u_max = 1 down into the ascending limb, to lh 0.64 to 0.87.
    let (mut weak_lo, mut weak_hi, mut strong_lo) = (f64::INFINITY, 0.0_f64, vec![]);
    let (mut fa, mut fp) = ((f64::INFINITY, 0.0_f64), (f64::INFINITY, 0.0_f64));
    let mut active_max = 0.0_f64;
    for &(f, e) in &F_EPS0 {
        let w = find(&rows, f, e, 0.1, 1.0);
        let (lo, hi) = w.last().length_range;
        weak_lo = weak_lo.min(lo);
        weak_hi = weak_hi.max(hi);
        let active = w
            .steady_series
            .column("F_norm")
            .unwrap()
            .iter()
            .zip(w.steady_series.column("FP").unwrap())
            .map(|(f, p)| f - p);
        active_max = active.fold(active_max, f64::max);
        for (range, name) in [(&mut fa, "FA"), (&mut fp, "FP")] {
            for &v in w.steady_series.column(name).unwrap() {
                *range = (range.0.min(v), range.1.max(v));
            }
        }
        let (lo, hi) = find(&rows, f, e, 1.0, 1.0).last().length_range;
        assert!(lo < 1.0 && lo + hi < w.last().length_range.0 + w.last().length_range.1);
        strong_lo.push(lo);
    }
    eprintln!(
        "u_max = 0.1: lh {weak_lo} to {weak_hi}, FA {fa:?}, FP {fp:?}, active force at most {active_max}; u_max = 1: lh down to {strong_lo:?}"
    );
    let r2 = |x: f64| (x * 100.0).round() / 100.0;
    assert_eq!((r2(weak_lo), r2(weak_hi)), (1.43, 1.47));
    let (slo, shi) = (
        strong_lo.iter().copied().fold(f64::INFINITY, f64::min),
        strong_lo.iter().copied().fold(0.0, f64::max),
    );
    assert_eq!((r2(slo), r2(shi)), (0.64, 0.87));
    assert_eq!((r2(fa.0), r2(fa.1)), (0.25, 0.3), "FA {fa:?}");
    assert_eq!((r2(fp.0), r2(fp.1)), (0.15, 0.19), "FP {fp:?}");
    assert_eq!((active_max * 1000.0).round(), 47.0, "{active_max}");
}

/// The README's last column, `workloop table3 --set oscillator.c3=0.5`, and what it says of it.
#[test]
fn table3_with_c3_one_half_comes_close_to_the_paper() {
    let base = LoadedConfig::from_text("", "defaults", &["oscillator.c3=0.5".into()]).unwrap();
    let rows = paper::run(&base, false).unwrap();
    assert!(rows.iter().all(|r| r.result.steady));
    check_column(
        &rows,
        [
            "1.0486", "18.9813", "1.4442", "22.9673", "2.2491", "42.8587", "1.8216", "28.3463",
        ],
    );
    check_pattern(&rows);
    // "including 1 Hz over 2 Hz for the fast muscle at u_max = 0.1".
    let p = |f, eps0, u| find(&rows, f, eps0, u, 1.0).p_star();
    assert!(p(1.0, 10.0, 0.1) > p(2.0, 10.0, 0.1));
    // "seven of the eight values within 15% (three within 6%), and 2 Hz, u_max = 0.1 60% above
    // it".
    let dev = deviations(&rows);
    eprintln!("c3 = 0.5: deviations from the paper {dev:?}");
    assert_eq!(dev.iter().filter(|d| d.abs() <= 0.15).count(), 7, "{dev:?}");
    assert_eq!(dev.iter().filter(|d| d.abs() <= 0.06).count(), 3, "{dev:?}");
    assert_eq!((dev[6] * 100.0).round(), 60.0, "{dev:?}");
    // "the u_max ratio becomes 16x to 19x" (measured 15.6 to 19.1).
    let (lo, hi) = u_max_ratios(&rows);
    assert_eq!((lo.round(), hi.round()), (16.0, 19.0), "{lo} {hi}");
}

/// Lambda-invariance. The Table 2 laws make the scaled system a change of units, and the
/// tolerances are scaled with it, so in exact arithmetic every row is the same at every
/// lambda. At lambda = 8, a power of two, every scaled quantity is an exact binary multiple
/// of the root model's: CVODE makes the same decisions and every row is the same bit for bit.
/// At lambda = 10 the scaled numbers round differently; CVODE's step sizes come from local
/// error estimates (a difference of predictor and corrector far below the state) in which that
/// rounding is relatively large, so the two runs step on different grids and sample the
/// rtol 1e-10 truncation error differently. Measured: seven rows agree to 6.8e-13, the
/// 0.5 Hz, eps0 = 5, u_max = 0.1 row to 3.8e-12, 0.2% of its own error at rtol 1e-10
/// (1.6e-9 against rtol 1e-12; both runs take 2771 steps, with the same count of every solver
/// event except root-function evaluations, 3031 and 3043), and at rtol 1e-12 they agree to
/// 9.3e-13.
/// (With the hand-made force-velocity curve, the default until 2026-12-20, the largest was
/// the 2 Hz, eps0 = 10, u_max = 0.1 row, 5.9e-11.)
#[test]
fn table3_is_lambda_invariant() {
    let rows = paper::run(&LoadedConfig::defaults(), false).unwrap();
    let base = LoadedConfig::defaults();
    let widest = (0.5, 5.0, 0.1);
    for (f, eps0, u, _) in grid() {
        let one = find(&rows, f, eps0, u, 1.0);
        let ten = find(&rows, f, eps0, u, 10.0);
        let lc = LoadedConfig::from_text(
            &base.source_text,
            &base.source_name,
            &paper::overrides(f, eps0, u, 8.0),
        )
        .unwrap();
        let model = lc.build_root().unwrap();
        let eight = workloop::sim::simulate(&model, &lc.settings(&model)).unwrap();
        let d10 = rel(ten.p_star(), one.p_star());
        eprintln!(
            "f {f} eps0 {eps0} u_max {u}: lambda 10 differs by {d10:.1e} ({} and {} steps), lambda 8 by {:.1e}",
            one.stats.steps,
            ten.stats.steps,
            rel(eight.p_star(), one.p_star())
        );
        assert_eq!(
            eight.p_star().to_bits(),
            one.p_star().to_bits(),
            "f {f} eps0 {eps0} u_max {u}: lambda 8"
        );
        assert_eq!(eight.stats, one.stats);
        assert_eq!(eight.cycles.len(), one.cycles.len());
        // Both lambdas stop at the same cycle: the steady-state test is not the cause.
        assert_eq!(ten.cycles.len(), one.cycles.len());
        let bound = if (f, eps0, u) == widest {
            1.2e-11 // measured 3.8e-12
        } else {
            1.5e-12 // measured 5.8e-14 to 6.8e-13
        };
        assert!(
            d10 <= bound,
            "f {f} eps0 {eps0} u_max {u}: lambda 1 vs 10 differ by {d10:e}"
        );
    }
    // The widest row in detail: a difference that is a small part of the row's own
    // integration error, and that shrinks with it at rtol 1e-12.
    let (f, eps0, u) = widest;
    let (one, ten) = (find(&rows, f, eps0, u, 1.0), find(&rows, f, eps0, u, 10.0));
    assert_eq!((one.stats.steps, one.cycles.len()), (2771, 4));
    assert_eq!((one.stats.root_evals, ten.stats.root_evals), (3031, 3043));
    let mut ten_stats = ten.stats;
    ten_stats.root_evals = one.stats.root_evals;
    assert_eq!(ten_stats, one.stats);
    let tight = |lambda: f64| {
        let mut sets = paper::overrides(f, eps0, u, lambda);
        sets.extend(["solver.rtol=1e-12", "solver.atol=1e-12"].map(String::from));
        let lc = LoadedConfig::from_text("", "defaults", &sets).unwrap();
        let model = lc.build_root().unwrap();
        workloop::sim::simulate(&model, &lc.settings(&model))
            .unwrap()
            .p_star()
    };
    let (t1, t10) = (tight(1.0), tight(10.0));
    let error = rel(one.p_star(), t1);
    let d_tight = rel(t10, t1);
    eprintln!(
        "{widest:?}: error at rtol 1e-10 {error:e}; lambda 1 vs 10 at rtol 1e-12 {d_tight:e}"
    );
    assert!((5e-10..=5e-9).contains(&error), "{error:e}"); // measured 1.55e-9
    assert!(rel(ten.p_star(), one.p_star()) <= 0.01 * error); // measured 0.24%
    assert!(d_tight <= 3e-12, "{d_tight:e}"); // measured 9.3e-13
}

#[test]
fn table3_command_writes_json_hdf5_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_workloop"))
        .args(["table3", "--json", "-o"])
        .arg(dir.path().join("t3"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 16);
    for r in rows {
        // The varied parameters by their config keys (as `--set`, /table3 and a sweep name
        // them), not the short names.
        let mut keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "cycles",
                "excitation.frequency",
                "excitation.u_max",
                "muscle.strain_rate_max",
                "p_star",
                "paper_p_star",
                "scaling.lambda",
                "start",
                "steady",
            ],
            "{r}"
        );
        assert_eq!(r["steady"], true);
        assert_eq!(r["start"], "rest");
    }
    // The grid, in the table's order (f, eps0, u_max), lambda fastest; the same values as
    // /table3 holds.
    let grid: Vec<[f64; 4]> = rows
        .iter()
        .map(|r| {
            [
                "excitation.frequency",
                "muscle.strain_rate_max",
                "excitation.u_max",
                "scaling.lambda",
            ]
            .map(|k| r[k].as_f64().unwrap())
        })
        .collect();
    assert_eq!(grid[0], [0.5, 5.0, 0.1, 1.0]);
    assert_eq!(grid[15], [2.0, 10.0, 1.0, 10.0]);
    let f = hdf5::File::open(dir.path().join("t3/table3.h5")).unwrap();
    let t = f.group("table3").unwrap();
    for (j, k) in [
        "excitation.frequency",
        "muscle.strain_rate_max",
        "excitation.u_max",
        "scaling.lambda",
    ]
    .iter()
    .enumerate()
    {
        let col: Vec<f64> = t.dataset(k).unwrap().read_raw().unwrap();
        let json: Vec<f64> = grid.iter().map(|g| g[j]).collect();
        assert_eq!(col, json, "{k}");
    }
    let p: Vec<f64> = t.dataset("p_star").unwrap().read_raw().unwrap();
    let json: Vec<f64> = rows.iter().map(|r| r["p_star"].as_f64().unwrap()).collect();
    // serde_json's parser may be 1 ulp off the printed shortest form.
    for (a, b) in p.iter().zip(&json) {
        assert!((a - b).abs() <= 4.0 * f64::EPSILON * a.abs(), "{a} {b}");
    }
    drop(t);
    drop(f);
    let mut files: Vec<String> = std::fs::read_dir(dir.path().join("t3"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "fig3.pdf",
            "fig3.png",
            "fig3.svg",
            "fig4.pdf",
            "fig4.png",
            "fig4.svg",
            "table3.h5"
        ]
    );
    // The PNGs are real PNGs of the expected size, the HDF5 file has the table and 16 runs.
    let png = std::fs::read(dir.path().join("t3/fig4.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let h5 = dir.path().join("t3/table3.h5");
    let check = std::process::Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(
            "import sys, h5py, xarray as xr\n\
             f = h5py.File(sys.argv[1], 'r')\n\
             assert len(f['runs']) == 16, list(f['runs'])\n\
             t = xr.open_dataset(sys.argv[1], engine='h5netcdf', group='table3')\n\
             assert dict(t.sizes) == {'run': 16}, t.sizes\n\
             assert t.p_star.attrs['units'] == 'W kg-1'\n\
             r = xr.open_dataset(sys.argv[1], engine='h5netcdf', group='runs/run_00/steady_cycle')\n\
             assert 'F_norm' in r and float(f['runs/run_00'].attrs['p_star']) == float(t.p_star[0])\n",
        )
        .arg(&h5)
        .output()
        .expect("python3 with h5py and xarray (apt-get install python3-h5py python3-xarray python3-h5netcdf)");
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
}

/// `table3 --certify`'s column: each row's P* certified by the reference ladders. The lambda
/// = 1 and 10 rows agree to 3e-13 relative in every row (measured 9.1e-14 at most; the
/// cycling column's 3.8e-12 is its rtol 1e-10 integration error on different step grids),
/// each pair within the sum of its bounds, and each cycling run's P* is within its own
/// steady-state and integration error of the certified value (measured 1.6e-7 at most).
#[test]
fn certified_rows_are_lambda_invariant_to_3e_13() {
    let rows = paper::run(&LoadedConfig::defaults(), false).unwrap();
    let cert = paper::certify(&rows).unwrap();
    let (mut worst, mut worst_cycling): (f64, f64) = (0.0, 0.0);
    for (i, r) in rows.iter().enumerate() {
        assert!(cert[i].converged, "row {i} not certified");
        assert!(
            cert[i].error <= 1e-12 * cert[i].value.abs(),
            "row {i}: {:?}",
            cert[i]
        );
        // Cycling stops at steady_tol 1e-8 on the relative change of P*, which at
        // u_max = 0.1 leaves the largest error.
        let near = rel(r.result.p_star(), cert[i].value);
        worst_cycling = worst_cycling.max(near);
        if r.lambda == 10.0 {
            let (a, b) = (&cert[i - 1], &cert[i]);
            assert_eq!(rows[i - 1].lambda, 1.0);
            let d = (a.value - b.value).abs();
            assert!(d <= a.error + b.error, "row {i}: {d:e}");
            worst = worst.max(d / a.value.abs());
        }
    }
    eprintln!(
        "certified lambda 1 vs 10: worst relative difference {worst:.1e}; cycling against certified: {worst_cycling:.1e}"
    );
    // Measured 9.1e-14 with DOP853 as the order-8 method; the issue asks for 1e-12.
    assert!(worst <= 3e-13, "{worst:e}");
    assert!(worst_cycling <= 3e-7, "{worst_cycling:e}"); // measured 1.6e-7
}

/// The README's Table 3 RMS log error of the shipped defaults against the paper (1.65; the
/// paper-domain and force-velocity comparisons start from it).
#[test]
fn the_shipped_defaults_table3_rms_log_error_is_the_readmes() {
    let rows = paper::run(&LoadedConfig::defaults(), false).unwrap();
    let one: Vec<&Row> = rows.iter().filter(|r| r.lambda == 1.0).collect();
    let s: f64 = one
        .iter()
        .map(|r| (r.result.p_star() / r.paper_p_star).ln().powi(2))
        .sum();
    assert_eq!(format!("{:.2}", (s / one.len() as f64).sqrt()), "1.65");
}

/// `table3 --warm`: each lambda = 10 run but Fig 3's starts from its lambda = 1 partner's
/// steady cycle scaled to lambda = 10, with the partner's P* as the prediction. At rtol 1e-13
/// and steady_tol 2e-11 every row agrees with the run from rest to 1e-9 relative in P*
/// (measured: 1.1e-10 at most, in the u_max = 0.1 rows), with 85 cycles against 116; the
/// pairs are fixed, so two warm runs are the same to the bit.
#[test]
fn warm_table3_agrees_with_runs_from_rest() {
    let base = LoadedConfig::from_text(
        "",
        "test",
        &[
            "solver.rtol=1e-13".to_string(),
            "solver.atol=1e-13".to_string(),
            "solver.steady_tol=2e-11".to_string(),
        ],
    )
    .unwrap();
    let cold = paper::run(&base, false).unwrap();
    let warm = paper::run(&base, true).unwrap();
    let cycles = |rows: &[Row]| rows.iter().map(|r| r.result.cycles.len()).sum::<usize>();
    eprintln!(
        "cycles: from rest {}, warm {}",
        cycles(&cold),
        cycles(&warm)
    );
    assert!(cycles(&warm) < cycles(&cold));
    use workloop::sim::warm::Start;
    for (c, w) in cold.iter().zip(&warm) {
        assert_eq!(c.start, Start::Rest);
        let fig3 = w.u_max == 1.0 && w.frequency == 1.0 && w.strain_rate_max == 5.0;
        let expect = if w.lambda == 10.0 && !fig3 {
            Start::Warm
        } else {
            Start::Rest
        };
        assert_eq!(
            w.start, expect,
            "f {} eps0 {} u_max {}",
            w.frequency, w.strain_rate_max, w.u_max
        );
        // table3 keeps every run's whole trajectory, so a warm run is plain cycling (no
        // accelerated jumps inside the stored whole run).
        if w.start == Start::Warm {
            assert!(w.result.acceleration.is_none());
            assert!(w.result.whole_run.is_some());
        }
        let r = rel(w.result.p_star(), c.result.p_star());
        assert!(
            r < 1e-9,
            "f {} eps0 {} u_max {} lambda {}: {r:e}",
            w.frequency,
            w.strain_rate_max,
            w.u_max,
            w.lambda
        );
    }
    let again = paper::run(&base, true).unwrap();
    for (a, b) in warm.iter().zip(&again) {
        assert_eq!(a.result.p_star().to_bits(), b.result.p_star().to_bits());
        assert_eq!(a.result.cycles.len(), b.result.cycles.len());
    }
}
