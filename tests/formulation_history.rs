//! Force enhancement and depression (formulation "history"): zero coefficients are the root
//! model to the bit, the Jacobian and gradient hold, config errors are one line, and the
//! enhancement reproduces Herzog & Leonard 2002 (cat soleus, active stretch).

mod common;

use workloop::config::LoadedConfig;
use workloop::model::history::DEFAULT_K_FE;
use workloop::model::Model;
use workloop::sim::simulate;

fn load(sets: &[&str]) -> LoadedConfig {
    let mut all = vec!["model.formulation=history".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    LoadedConfig::from_text("", "test", &all).unwrap()
}

#[test]
fn zero_coefficients_are_the_root_model_exactly() {
    for extra in [
        &[][..],
        &["muscle.strain_rate_max=5", "excitation.u_max=0.1"][..],
    ] {
        let mut sets = vec!["model.history.k_fe=0", "model.history.k_fd=0"];
        sets.extend(extra);
        let lc = load(&sets);
        let model = lc.build_model().unwrap();
        assert_eq!(model.states().len(), 3);
        let r = simulate(&*model, &lc.settings(&*model)).unwrap();
        let root = LoadedConfig::from_text(
            "",
            "test",
            &extra.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        )
        .unwrap();
        let rm = root.build_root().unwrap();
        let rr = simulate(&rm, &root.settings(&rm)).unwrap();
        assert_eq!(r.p_star(), rr.p_star(), "{extra:?}");
        assert_eq!(r.last().state_start, rr.last().state_start);
    }
    // Continuity: tiny coefficients (the extra states integrated) give nearly the root's P*,
    // and the defaults change it (a control for the exact reduction).
    let root = LoadedConfig::defaults().build_root().unwrap();
    let rr = simulate(&root, &LoadedConfig::defaults().settings(&root)).unwrap();
    let lc = load(&["model.history.k_fe=1e-9", "model.history.k_fd=1e-9"]);
    let m = lc.build_model().unwrap();
    assert_eq!(m.states().len(), 5);
    let r = simulate(&*m, &lc.settings(&*m)).unwrap();
    assert!(
        (r.p_star() / rr.p_star() - 1.0).abs() < 1e-6,
        "{}",
        r.p_star()
    );
    let lc = load(&[]);
    let m = lc.build_model().unwrap();
    let r = simulate(&*m, &lc.settings(&*m)).unwrap();
    eprintln!("P* defaults {} root {}", r.p_star(), rr.p_star());
    assert!((r.p_star() / rr.p_star() - 1.0).abs() > 1e-3);
}

#[test]
fn jacobian_and_gradient_match_differences() {
    let lc = load(&["model.history.k_fe=0.8", "model.history.k_fd=0.6"]);
    let model = lc.build_model().unwrap();
    let l0 = 0.02;
    for (a, lh, v, e, d) in [(0.4, 0.83, 0.3, 0.05, 0.02), (0.9, 1.17, -0.6, 0.1, 0.2)] {
        let y = [a, 2.0 * l0 - lh * l0, v * l0, e, d];
        common::formulation::check_jacobian(&*model, &y, 0.7, 1e-6);
    }
    common::formulation::check_gradient(
        &[
            "model.formulation=history",
            "oscillator.c3=0.2",
            "solver.rtol=1e-10",
            "solver.atol=1e-10",
        ],
        1e-4,
    );
}

#[test]
fn bad_tables_are_one_line_errors() {
    for (table, expect) in [
        ("k_fe = -0.1", "model.history.k_fe"),
        ("k_fe = 1000", "model.history.k_fe"),
        ("k_fd = \"big\"", "model.history.k_fd"),
        ("tau_h = 0", "model.history.tau_h"),
        ("tau_h = 1e9", "model.history.tau_h"),
        ("k_f = 0.1", "did you mean"),
    ] {
        common::formulation::check_table_error("history", table, expect);
    }
}

/// The digitised traces: time, then (F, L) for trials 43, 44, 45, 47, 49, 50.
fn herzog_leonard() -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(common::repo(
        "data/force_enhancement_herzog_leonard_2002.csv",
    ))
    .unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

fn mean_over(rows: &[Vec<f64>], col: usize, t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= t0 && r[0] <= t1)
        .map(|r| r[col])
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

struct Experiment {
    rows: Vec<Vec<f64>>,
    f0: f64,
    /// Optimal fibre length in mm of length change (lh = 1 + L / l_fibre).
    l_fibre: f64,
    /// Passive force (N) on a grid of lengths 0, 0.5, ... 9.5 mm.
    passive: Vec<f64>,
}

impl Experiment {
    fn new(model: &dyn Model) -> Self {
        let rows = herzog_leonard();
        // Columns: 1 F43, 2 L43, 3 F44, 4 L44, 5 F45, 6 L45, 7 F47, 8 L47, 9 F49, 10 L49.
        let passive_0 = mean_over(&rows, 9, 1.5, 2.5);
        let f0 = mean_over(&rows, 1, 5.0, 10.0) - passive_0;
        let active_9 = mean_over(&rows, 3, 5.0, 10.0) - mean_over(&rows, 9, 6.0, 10.0);
        let target = active_9 / f0;
        let fa = |lh: f64| {
            let mut out = vec![0.0; model.observables().len()];
            let x = 0.04 - lh * 0.02;
            let mut y = vec![1.0, x, 0.0];
            y.resize(model.states().len(), 0.0);
            model.observe(&y, 1.0, &mut out);
            out[4]
        };
        // lh(0 mm) = 1 (isometric force at 0 mm taken as F0); lh(9 mm) on the descending
        // limb where FA equals the measured active force at 9 mm over F0.
        let (mut lo, mut hi) = (1.0, 2.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if fa(mid) > target {
                lo = mid
            } else {
                hi = mid
            }
        }
        let l_fibre = 9.0 / (lo - 1.0);
        // Passive force against length from the passive stretch (trial 49) and its hold.
        let passive = (0..20)
            .map(|k| {
                let l = 0.5 * k as f64;
                let v: Vec<f64> = rows
                    .iter()
                    .filter(|r| r[0] > 1.0 && (r[10] - l).abs() < 0.25)
                    .map(|r| r[9])
                    .collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            })
            .collect();
        Experiment {
            rows,
            f0,
            l_fibre,
            passive,
        }
    }

    fn passive_at(&self, l: f64) -> f64 {
        let s = (l / 0.5).clamp(0.0, 18.999);
        let k = s.floor() as usize;
        let w = s - k as f64;
        let (a, b) = (self.passive[k], self.passive[k + 1]);
        if b.is_nan() {
            a
        } else {
            a + w * (b - a)
        }
    }

    /// Measured and predicted force (N) of the trial in columns (f, l) from 0.5 s after the
    /// end of the ramp to 10.5 s (stimulation steady, a = 1). The length is the ideal ramp at
    /// 3 mm/s from the measured start to the measured end, its start placed where the
    /// measured length first passes start + 0.5 mm; the history state e is integrated along
    /// it by RK4 (step 1 ms, the ramp's corners on step boundaries) with the model's rhs.
    fn trial(&self, model: &dyn Model, f: usize, l: usize) -> (Vec<f64>, Vec<f64>) {
        let rows = &self.rows;
        let l_start = mean_over(rows, l, 1.5, 2.5);
        let l_end = mean_over(rows, l, 7.0, 10.0);
        // An isometric trial (no ramp): start and end at 2 s.
        let t_pass = rows
            .iter()
            .find(|r| r[0] > 2.0 && r[l] > l_start + 0.5)
            .map_or(2.0 + 0.5 / 3.0, |r| r[0]);
        let speed = 3.0; // mm/s
        let t0 = ((t_pass - 0.5 / speed) * 1000.0).round() / 1000.0;
        let t1 = t0 + (l_end - l_start).max(0.0) / speed;
        // Compared from 0.5 s after the ramp's end: the residual (steady) enhancement.
        let compare_from = t1 + 0.5;
        let length = |t: f64| {
            if t <= t0 {
                l_start
            } else if t >= t1 {
                l_end
            } else {
                l_start + speed * (t - t0)
            }
        };
        let velocity = |t: f64| if t > t0 && t < t1 { speed } else { 0.0 };
        let l0 = 0.02;
        let n = model.states().len();
        let state = |t: f64, e: f64| {
            let lh = 1.0 + length(t) / self.l_fibre;
            let mut y = vec![1.0, 0.04 - lh * l0, -velocity(t) / self.l_fibre * l0];
            y.resize(n, e);
            y
        };
        let de = |t: f64, e: f64| {
            if n < 4 {
                return 0.0;
            }
            let mut yd = vec![0.0; n];
            model.rhs(&state(t, e), 1.0, &mut yd);
            yd[3]
        };
        let mut out = vec![0.0; model.observables().len()];
        let mut predict = |t: f64, e: f64| {
            model.observe(&state(t, e), 1.0, &mut out);
            self.f0 * (out[10] - out[6]) + self.passive_at(length(t))
        };
        let (mut measured, mut predicted) = (Vec::new(), Vec::new());
        let dt = 1e-3;
        let mut e = 0.0;
        let mut t = t0;
        let mut next = rows.iter().position(|r| r[0] >= t0).unwrap();
        let ramp_end_step = ((t1 - t0) / dt).round() as usize;
        let mut step = 0usize;
        while t <= 10.5 {
            while next < rows.len() && rows[next][0] <= t + 0.5 * dt {
                if (rows[next][0] - t).abs() <= 0.5 * dt && t >= compare_from {
                    measured.push(rows[next][f]);
                    predicted.push(predict(t, e));
                }
                next += 1;
            }
            // RK4 with the velocity of the step's interval (the ramp's end inside one step
            // of 1 ms at most: that step uses the ramp's velocity for its fraction).
            let h = dt;
            let tm = t + 0.5 * h;
            let frac = if step == ramp_end_step {
                ((t1 - t) / h).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let k1 = de(tm.min(t1 - 1e-12), e);
            let k2 = de(tm.min(t1 - 1e-12), e + 0.5 * h * k1);
            let k3 = de(tm.min(t1 - 1e-12), e + 0.5 * h * k2);
            let k4 = de(tm.min(t1 - 1e-12), e + h * k3);
            let inc = h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
            e += if tm < t1 { inc } else { frac * inc };
            step += 1;
            t = t0 + step as f64 * dt;
        }
        (measured, predicted)
    }
}

fn r_squared(m: &[f64], p: &[f64]) -> f64 {
    let mean = m.iter().sum::<f64>() / m.len() as f64;
    let ss_tot: f64 = m.iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = m.iter().zip(p).map(|(a, b)| (a - b).powi(2)).sum();
    1.0 - ss_res / ss_tot
}

/// r^2 of the isometric trial at 9 mm and the three stretch trials to 9 mm pooled, and of
/// each stretch trial, for k_fe (k_fd = 0: no shortening).
fn fit_quality(k_fe: f64) -> (f64, [f64; 3]) {
    let lc = load(&[
        &format!("model.history.k_fe={k_fe:e}"),
        "model.history.k_fd=0",
    ]);
    let model = lc.build_model().unwrap();
    let ex = Experiment::new(&*model);
    let (mut all_m, mut all_p) = (Vec::new(), Vec::new());
    let mut each = [0.0; 3];
    for (i, (f, l)) in [(3, 4), (5, 6), (7, 8), (11, 12)].into_iter().enumerate() {
        let (m, p) = ex.trial(&*model, f, l);
        if i > 0 {
            each[i - 1] = r_squared(&m, &p);
        }
        all_m.extend(m);
        all_p.extend(p);
    }
    (r_squared(&all_m, &all_p), each)
}

/// Herzog & Leonard 2002, Fig 7A: stretches of 3, 6 and 9 mm to the same final length at
/// 3 mm/s; the force after the stretch stays above the isometric force at that length, the
/// more the longer the stretch. The root model (k_fe = 0) predicts the isometric force.
#[test]
fn enhancement_reproduces_herzog_and_leonard_2002() {
    let lc = load(&[]);
    let model = lc.build_model().unwrap();
    let ex = Experiment::new(&*model);
    eprintln!("F0 = {:.3} N, l_fibre = {:.2} mm", ex.f0, ex.l_fibre);
    let (root, root_each) = fit_quality(0.0);
    // Best k_fe on a grid of 0.01.
    let (mut best_k, mut best) = (0.0, f64::NEG_INFINITY);
    for i in 1..=150 {
        let k = 0.01 * i as f64;
        let (r2, _) = fit_quality(k);
        if r2 > best {
            best = r2;
            best_k = k;
        }
    }
    let (at_default, each) = fit_quality(DEFAULT_K_FE);
    eprintln!(
        "r2 root {root:.4} {root_each:?}; best k_fe {best_k:.2} r2 {best:.4}; default k_fe \
         {DEFAULT_K_FE} r2 {at_default:.4} {each:?}"
    );
    assert!((best_k - DEFAULT_K_FE).abs() <= 0.015, "refit: {best_k}");
    assert!(at_default > root + 0.1, "{at_default} vs root {root}");
    assert!(at_default > MEASURED_R2 - 0.01, "{at_default}");
}

/// The pooled r^2 measured at the default k_fe (see the README).
const MEASURED_R2: f64 = 0.0849;
