//! The predictions of warm starts ([`crate::sim::warm`]) for a search that runs in
//! generations (CMA-ES in `optimize`; `calibrate`, measured with them, was not faster, see
//! the README):
//! each simulation of a generation starts from the cycle-start state predicted from the
//! steady cycles of the earlier generations. Those have all finished when a generation
//! starts, so the starts, and with them the search, do not depend on the order in which the
//! threads finish. The steady cycle is the answer, not the path: a warm run meets the same
//! steady test as a run from rest, and one that fails or is slow is repeated from rest.

use std::sync::RwLock;

/// The steady cycles of a search's finished generations: for each simulated point (in
/// box-scaled coordinates), its steady cycle-start state.
#[derive(Debug, Default)]
pub struct Archive {
    done: RwLock<Archived>,
}

/// (point, steady cycle-start state) and, in the same order, the points' P* (W/kg).
type Archived = (Vec<(Vec<f64>, Vec<f64>)>, Vec<f64>);

impl Archive {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a finished generation's points, steady states and P*, for the generations after
    /// it. The caller gives them in an order of its own (the points', say), not the threads'.
    pub fn add_generation(&self, points: impl IntoIterator<Item = (Vec<f64>, Vec<f64>, f64)>) {
        let mut done = self.done.write().unwrap();
        for (u, y, p) in points {
            done.0.push((u, y));
            done.1.push(p);
        }
    }

    /// The cycle-start state and P* predicted at `at` (box-scaled coordinates) from the
    /// finished generations: the intercepts of least-squares fits, linear in the
    /// coordinates, to the 2 (d + 1) nearest points (d coordinates); the nearest one's while
    /// there are fewer. None while the archive is empty.
    pub fn predict(&self, at: &[f64]) -> Option<(Vec<f64>, f64)> {
        let done = self.done.read().unwrap();
        // Given the archived P*, the private predict always returns one.
        predict(&done.0, Some(&done.1), at).and_then(|(y, p)| p.map(|p| (y, p)))
    }
}

/// The cycle-start state predicted at `at` from the archived points: the
/// intercept of a least-squares fit, linear in the coordinates, to the `2 (d + 1)` nearest (d
/// coordinates), which is exact to first order; the nearest one's state while there are
/// fewer, or where the fit gives a number that is not finite. With `p_star` (one per
/// archived point) the same fit predicts P*, solved apart so that the state is the same with
/// it or without.
fn predict(
    archive: &[(Vec<f64>, Vec<f64>)],
    p_star: Option<&[f64]>,
    at: &[f64],
) -> Option<(Vec<f64>, Option<f64>)> {
    let d2 = |u: &[f64]| -> f64 { u.iter().zip(at).map(|(a, b)| (a - b) * (a - b)).sum() };
    // (distance, index): a total order, so the neighbours chosen are the same every time.
    let mut order: Vec<(f64, usize)> = archive
        .iter()
        .enumerate()
        .map(|(i, (u, _))| (d2(u), i))
        .collect();
    let by = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
    let d = at.len();
    let m = 2 * (d + 1);
    if order.len() < m {
        return order
            .iter()
            .min_by(|a, b| by(a, b))
            .map(|&(_, i)| (archive[i].1.clone(), p_star.map(|p| p[i])));
    }
    // The m nearest, nearest first (the rows' order moves the fit by rounding).
    order.select_nth_unstable_by(m - 1, by);
    let near = &mut order[..m];
    near.sort_by(by);
    let nearest = &archive[near[0].1].1;
    let n = nearest.len();
    let a = nalgebra::DMatrix::from_fn(m, d + 1, |r, c| {
        let u = &archive[near[r].1].0;
        if c == 0 {
            1.0
        } else {
            u[c - 1] - at[c - 1]
        }
    });
    let b = nalgebra::DMatrix::from_fn(m, n, |r, c| archive[near[r].1].1[c]);
    let svd = crate::linalg::svd(a, true, true);
    let fit: Option<Vec<f64>> = svd.as_ref().and_then(|svd| {
        svd.solve(&b, 1e-10 * svd.singular_values.max())
            .ok()
            .map(|x| (0..n).map(|c| x[(0, c)]).collect())
    });
    let p_fit = p_star.map(|p| {
        let b = nalgebra::DVector::from_fn(m, |r, _| p[near[r].1]);
        svd.as_ref()
            .and_then(|svd| svd.solve(&b, 1e-10 * svd.singular_values.max()).ok())
            .map(|x| x[0])
            .filter(|v| v.is_finite())
            .unwrap_or(p[near[0].1])
    });
    // A fit that did not give numbers is no prediction: the nearest state is.
    match fit {
        Some(y) if y.iter().all(|v| v.is_finite()) => Some((y, p_fit)),
        _ => Some((nearest.clone(), p_fit)),
    }
}

#[cfg(test)]
mod tests {
    use super::predict;

    /// States linear in the coordinates are predicted exactly (to rounding) from scattered
    /// neighbours, also where the query is outside their hull and one coordinate is the same
    /// for all of them (c3 on its bound: a rank-deficient fit); with fewer than 2 (d + 1)
    /// neighbours the nearest one's state is taken.
    #[test]
    fn predict_is_exact_for_states_linear_in_the_parameters() {
        let state = |u: &[f64]| vec![0.3 + u[0] - 2.0 * u[1], 1e-3 * (u[3] + u[4]) - 0.5 * u[0]];
        let mut archive = Vec::new();
        let mut x = 0.37f64;
        for _ in 0..40 {
            let u: Vec<f64> = (0..5)
                .map(|i| {
                    x = (x * 997.0 + 0.123).fract();
                    if i == 2 {
                        0.0
                    } else {
                        0.4 + 0.1 * x
                    }
                })
                .collect();
            let s = state(&u);
            archive.push((u, s));
        }
        for at in [[0.45, 0.45, 0.0, 0.45, 0.45], [0.6, 0.3, 0.0, 0.52, 0.41]] {
            let p = predict(&archive, None, &at).unwrap().0;
            for (a, b) in p.iter().zip(state(&at)) {
                assert!((a - b).abs() <= 1e-12, "{p:?}");
            }
        }
        let few = &archive[..5];
        let at = [0.5; 5];
        let d2 = |u: &[f64]| {
            u.iter()
                .zip(&at)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        };
        let nearest = few
            .iter()
            .min_by(|a, b| d2(&a.0).total_cmp(&d2(&b.0)))
            .unwrap();
        assert_eq!(predict(few, None, &at), Some((nearest.1.clone(), None)));
        assert_eq!(predict(&[], None, &at), None);
    }
}
