//! Decompositions that end (`workloop::linalg`): the monodromy matrix of the shipped
//! `muscle_mass` example at its first shooting iterate (24 x 24, `tests/data/
//! muscle_mass_monodromy.txt`, written by the shooting run), on which nalgebra's Schur
//! iteration at machine epsilon does not converge: unbounded, as `complex_eigenvalues()`
//! runs it, `simulate --set solver.periodic=shooting` on that example never ended.

use nalgebra::DMatrix;

fn monodromy() -> DMatrix<f64> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/muscle_mass_monodromy.txt"
    );
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    DMatrix::from_fn(rows.len(), rows.len(), |i, j| rows[i][j])
}

/// nalgebra's iteration at machine epsilon fails on it within 100 iterations per row (the
/// class of defect); `workloop::linalg::eigenvalues` returns its eigenvalues, whose six
/// largest moduli agree with LAPACK's (numpy.linalg.eigvals on the same file) to 1e-9.
#[test]
fn the_muscle_mass_monodromy_has_its_eigenvalues() {
    let m = monodromy();
    assert_eq!(m.nrows(), 24);
    assert!(nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 2400).is_none());
    let mut moduli: Vec<f64> = workloop::linalg::eigenvalues(&m)
        .expect("computed")
        .iter()
        .map(|c| c.norm())
        .collect();
    moduli.sort_by(|a, b| b.total_cmp(a));
    // numpy 1.24 (LAPACK dgeev), largest first.
    let lapack = [
        3.429373938324657e-4,
        4.428946428832615e-5,
        4.4109252903821157e-5,
        1.461858581365143e-6,
        4.3971817717289756e-7,
        4.3971817717289756e-7,
    ];
    for (k, (w, l)) in moduli.iter().zip(lapack).enumerate() {
        assert!((w - l).abs() <= 1e-9 * l, "{k}: {w:e} vs LAPACK {l:e}");
    }
    // And the multipliers as shooting reports them: every one finite.
    let f = workloop::sim::shooting::floquet_multipliers(&m);
    assert!(f.iter().all(|(re, im)| re.is_finite() && im.is_finite()));
}

/// A non-finite monodromy gives NaN multipliers (the cycle is then not called stable),
/// instead of a hang or a panic.
#[test]
fn a_non_finite_monodromy_gives_nan_multipliers() {
    let mut m = monodromy();
    m[(3, 4)] = f64::NAN;
    let f = workloop::sim::shooting::floquet_multipliers(&m);
    assert_eq!(f.len(), 24);
    assert!(f.iter().all(|(re, im)| re.is_nan() && im.is_nan()));
}
