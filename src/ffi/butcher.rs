//! ARKODE's built-in explicit Runge-Kutta Butcher tables (SUNDIALS 6.4.1), copied into plain
//! Rust data. The reference's independent integrator ([`crate::reference::erk`]) steps with
//! them in Rust: only the published coefficients come from the library, so that none of
//! CVODES' stepping, error control, root finding or interpolation is shared with it.

use super::sys;

/// An explicit Butcher table with an embedded method.
#[derive(Clone, Debug, PartialEq)]
pub struct ButcherTable {
    /// The table's name in ARKODE.
    pub name: &'static str,
    /// Order of the method (the solution advanced).
    pub q: u32,
    /// Order of the embedded method (the error estimate).
    pub p: u32,
    /// Stage coefficients `a[i][j]`, j < i (strictly lower triangular).
    pub a: Vec<Vec<f64>>,
    /// Nodes `c[i]`.
    pub c: Vec<f64>,
    /// Weights of the method.
    pub b: Vec<f64>,
    /// Weights of the embedded method.
    pub d: Vec<f64>,
    /// How the step's error is estimated from the stages.
    pub estimator: Estimator,
}

/// A step's error estimate.
#[derive(Clone, Debug, PartialEq)]
pub enum Estimator {
    /// The difference of the method and its embedding, h sum (b_i - d_i) k_i.
    Embedded,
    /// Hairer's DOP853 estimate from an order-5 and an order-3 embedding. With
    /// err5 = h sum e5_i k_i and err3 = h sum e3_i k_i, each scaled by the weights,
    /// |err5|^2 / sqrt(|err5|^2 + 0.01 |err3|^2) (Hairer, Norsett and Wanner, Solving
    /// ODEs I, 2nd ed., II.10): an order-7 estimate. e5 is stored as published (not as a
    /// difference of rounded weights); e3 as Hairer's code forms it, b - bhh.
    Dop853 {
        /// b minus the order-5 weights.
        e5: Vec<f64>,
        /// b minus the order-3 weights.
        e3: Vec<f64>,
    },
}

/// The explicit tables the reference uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErkTable {
    /// Fehlberg's 13-stage order-8 method with its order-7 embedding.
    Fehlberg78,
    /// Verner's 8-stage order-6 method with its order-5 embedding.
    Verner65,
}

/// Owns one table returned by ARKodeButcherTable_LoadERK.
struct Table(sys::ARKodeButcherTable);

impl Drop for Table {
    fn drop(&mut self) {
        // SAFETY: returned (non-null) by ARKodeButcherTable_LoadERK, a fresh allocation owned
        // here; freed once.
        unsafe { sys::ARKodeButcherTable_Free(self.0) };
    }
}

/// Loads `table` from ARKODE. None if the library does not return it (it always should:
/// both tables are in every SUNDIALS since 2.7).
pub fn load(table: ErkTable) -> Option<ButcherTable> {
    let (id, name) = match table {
        ErkTable::Fehlberg78 => (
            sys::ARKODE_ERKTableID_ARKODE_FEHLBERG_13_7_8,
            "ARKODE_FEHLBERG_13_7_8",
        ),
        ErkTable::Verner65 => (
            sys::ARKODE_ERKTableID_ARKODE_VERNER_8_5_6,
            "ARKODE_VERNER_8_5_6",
        ),
    };
    // SAFETY: a valid table id; the result is checked for null and owned by `Table`.
    let raw = unsafe { sys::ARKodeButcherTable_LoadERK(id) };
    if raw.is_null() {
        return None;
    }
    let owner = Table(raw);
    // SAFETY: a table from LoadERK: `stages` rows of `stages` entries in A, and c, b, d of
    // `stages` entries each (d non-null for the embedded tables asked for, checked).
    unsafe {
        let t = &*owner.0;
        let s = usize::try_from(t.stages).ok()?;
        if t.A.is_null() || t.c.is_null() || t.b.is_null() || t.d.is_null() || s == 0 {
            return None;
        }
        let row = |i: usize| std::slice::from_raw_parts(*t.A.add(i), s);
        Some(ButcherTable {
            name,
            q: u32::try_from(t.q).ok()?,
            p: u32::try_from(t.p).ok()?,
            a: (0..s).map(|i| row(i)[..i].to_vec()).collect(),
            c: std::slice::from_raw_parts(t.c, s).to_vec(),
            b: std::slice::from_raw_parts(t.b, s).to_vec(),
            d: std::slice::from_raw_parts(t.d, s).to_vec(),
            estimator: Estimator::Embedded,
        })
    }
}
