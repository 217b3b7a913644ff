//! Dense decompositions that end. nalgebra's `complex_eigenvalues()` and `svd()` iterate
//! without a limit: its Schur iteration looped forever (8 minutes before it was stopped) on
//! the monodromy matrix of the shipped `muscle_mass` example, whose eight activation
//! multipliers are all about 1e-15 (nalgebra issues #611, #764 and #1528 report the same), and
//! its SVD panics on a NaN ("Singular value was NaN"). Here each decomposition has an
//! iteration limit and is refused non-finite input; `None` means "not computed", for the
//! caller to say so.

use nalgebra::linalg::{Schur, SVD};
use nalgebra::{Complex, DMatrix, Dyn};

/// Iterations allowed per row of the matrix: the double-shift QR and the bidiagonal SVD
/// take two to three per eigen- or singular value when they converge.
const ITERATIONS_PER_ROW: usize = 100;

/// The deflation thresholds tried in turn, relative to the neighbouring diagonal entries of
/// the matrix scaled to a largest entry of 1: at machine epsilon the Schur iteration can
/// cycle on a cluster of tiny eigenvalues; at 1e-14 each eigenvalue is still good to about
/// 1e-14 of the largest entry.
const DEFLATION: [f64; 4] = [f64::EPSILON, 1e-14, 1e-12, 1e-10];

/// The eigenvalues of the square matrix `m` (in no particular order), or None when `m` has
/// a non-finite entry or the Schur iteration does not converge within its iteration limit
/// at any deflation threshold from machine epsilon to 1e-10.
///
/// ```
/// use nalgebra::DMatrix;
/// // A rotation by 90 degrees: eigenvalues +-i.
/// let m = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
/// let mut ev = workloop::linalg::eigenvalues(&m).unwrap();
/// ev.sort_by(|a, b| a.im.total_cmp(&b.im));
/// assert!((ev[0].im + 1.0).abs() < 1e-15 && (ev[1].im - 1.0).abs() < 1e-15);
/// assert!(workloop::linalg::eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
/// ```
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !m.is_square() || !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let limit = ITERATIONS_PER_ROW * m.nrows().max(1);
    DEFLATION.iter().find_map(|&eps| {
        Schur::try_new(m.clone(), eps, limit)
            .map(|s| s.complex_eigenvalues().iter().copied().collect())
    })
}

/// The singular value decomposition of `m` (with U and V^T as asked), or None when `m` has
/// a non-finite entry or the iteration does not converge within its limit.
pub fn svd(m: DMatrix<f64>, u: bool, v_t: bool) -> Option<SVD<f64, Dyn, Dyn>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let limit = ITERATIONS_PER_ROW * m.nrows().max(m.ncols()).max(1);
    SVD::try_new(m, u, v_t, f64::EPSILON, limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_input_is_not_decomposed() {
        let mut m = DMatrix::from_fn(3, 2, |i, j| (i + 2 * j) as f64 + 0.5);
        assert!(svd(m.clone(), true, true).is_some());
        m[(1, 1)] = f64::NAN;
        assert!(svd(m.clone(), true, true).is_none());
        m[(1, 1)] = f64::INFINITY;
        assert!(svd(m, false, true).is_none());
    }
}
