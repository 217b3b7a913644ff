//! Herzog & Leonard (2002, J Exp Biol 205:1275, Figs 6 and 7A, cat soleus): the digitised
//! force and length traces (`data/force_enhancement_herzog_leonard_2002.csv`, M. Millard, MIT)
//! and a model's prediction of them with its history state integrated along the ideal ramps,
//! shared by the formulations with a history state (`history`, `active_titin`).

use workloop::model::Model;

/// The digitised traces: time, then (F, L) for trials 43, 44, 45, 47, 49, 50.
pub fn herzog_leonard() -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(super::repo(
        "data/force_enhancement_herzog_leonard_2002.csv",
    ))
    .unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

pub fn mean_over(rows: &[Vec<f64>], col: usize, t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= t0 && r[0] <= t1)
        .map(|r| r[col])
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

pub struct Experiment {
    pub rows: Vec<Vec<f64>>,
    pub f0: f64,
    /// Optimal fibre length in mm of length change (lh = 1 + L / l_fibre).
    pub l_fibre: f64,
    /// Passive force (N) on a grid of lengths 0, 0.5, ... 9.5 mm.
    pub passive: Vec<f64>,
}

impl Experiment {
    pub fn new(model: &dyn Model) -> Self {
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

    pub fn passive_at(&self, l: f64) -> f64 {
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
    /// measured length first passes start + 0.5 mm; the model's one history state (index 3,
    /// if it has one), `init(lh)` at the start length lh, is integrated along it by RK4 (step
    /// 1 ms, the ramp's corners on step boundaries) with the model's rhs.
    pub fn trial(
        &self,
        model: &dyn Model,
        f: usize,
        l: usize,
        init: &dyn Fn(f64) -> f64,
    ) -> (Vec<f64>, Vec<f64>) {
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
        let mut e = init(1.0 + l_start / self.l_fibre);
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

/// The coefficient of determination of predictions `p` of measurements `m`.
pub fn r_squared(m: &[f64], p: &[f64]) -> f64 {
    let mean = m.iter().sum::<f64>() / m.len() as f64;
    let ss_tot: f64 = m.iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = m.iter().zip(p).map(|(a, b)| (a - b).powi(2)).sum();
    1.0 - ss_res / ss_tot
}

/// r^2 of `model`'s prediction (a = 1 throughout) of the isometric trial at 9 mm and the
/// three stretch trials to 9 mm pooled, and of each stretch trial (3, 6 and 9 mm); `init` as
/// for [`Experiment::trial`].
pub fn fit_quality(model: &dyn Model, init: &dyn Fn(f64) -> f64) -> (f64, [f64; 3]) {
    let ex = Experiment::new(model);
    let (mut all_m, mut all_p) = (Vec::new(), Vec::new());
    let mut each = [0.0; 3];
    for (i, (f, l)) in [(3, 4), (5, 6), (7, 8), (11, 12)].into_iter().enumerate() {
        let (m, p) = ex.trial(model, f, l, init);
        if i > 0 {
            each[i - 1] = r_squared(&m, &p);
        }
        all_m.extend(m);
        all_p.extend(p);
    }
    (r_squared(&all_m, &all_p), each)
}
