//! The solver vocabulary: what an integrator is asked to do (method, nonlinear solver,
//! tolerances, limits) and what it reports (counters). Plain data, no `unsafe`: config, the
//! simulation and the writers speak it, and the CVODE layer ([`crate::ffi::cvode`]) consumes
//! it.

/// Linear multistep method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Backward differentiation formulas (stiff; CV_BDF).
    Bdf,
    /// Adams-Moulton (non-stiff; CV_ADAMS).
    Adams,
}

/// Nonlinear solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nonlinear {
    /// SUNDIALS' default Newton + dense linear solver + the analytic Jacobian (CVodeSetJacFn).
    Newton,
    /// SUNNonlinSol_FixedPoint (no matrix, no Jacobian).
    FixedPoint,
}

/// What the integrator is asked to do. `None` leaves SUNDIALS' default.
#[derive(Clone, Debug)]
pub struct SolverOptions {
    /// Linear multistep method.
    pub method: Method,
    /// Nonlinear solver.
    pub nonlinear: Nonlinear,
    /// Relative tolerance (of states).
    pub rtol: f64,
    /// Absolute tolerance per state component (CVodeSVtolerances).
    pub atol: Vec<f64>,
    /// Relative tolerance of the quadratures; used when `quad_err_con`.
    pub quad_rtol: f64,
    /// Per quadrature component; used when `quad_err_con`.
    pub quad_atol: Vec<f64>,
    /// Put the quadratures under error control (CVodeQuadSVtolerances + CVodeSetQuadErrCon).
    pub quad_err_con: bool,
    /// Steps allowed per restart segment (CVodeReInit resets the count); 0: CVODE's default 500,
    /// < 0: no limit. Enforced by [`crate::ffi::cvode::Cvode::step`], since CVODE's own mxstep
    /// test counts steps per CVode call, which in CV_ONE_STEP mode is one (still passed to
    /// CVodeSetMaxNumSteps).
    pub max_steps: i64,
    /// Largest method order (CVodeSetMaxOrd).
    pub max_order: Option<i32>,
    /// First step size, in the units of t (CVodeSetInitStep).
    pub init_step: Option<f64>,
    /// Largest step size, in the units of t (CVodeSetMaxStep).
    pub max_step: Option<f64>,
    /// Smallest step size, in the units of t (CVodeSetMinStep).
    pub min_step: Option<f64>,
    /// Error test failures allowed in one step (CVodeSetMaxErrTestFails).
    pub max_err_test_fails: Option<i32>,
    /// Nonlinear convergence failures allowed in one step (CVodeSetMaxConvFails).
    pub max_conv_fails: Option<i32>,
}

impl SolverOptions {
    /// The most restarts at located roots one smooth segment may take: the step limit
    /// (`max_steps`; CVODE's default 500 for 0; none below 0), since every restart resets
    /// the step count.
    pub fn max_root_restarts(&self) -> Option<u64> {
        match self.max_steps {
            0 => Some(500),
            n if n > 0 => Some(n as u64),
            _ => None,
        }
    }

    /// BDF + Newton, scalar `atol` for every state (and quadrature, error control off),
    /// `max_steps` 100 000, everything else SUNDIALS' default.
    pub fn new(n_states: usize, n_quadratures: usize, rtol: f64, atol: f64) -> Self {
        SolverOptions {
            method: Method::Bdf,
            nonlinear: Nonlinear::Newton,
            rtol,
            atol: vec![atol; n_states],
            quad_rtol: rtol,
            quad_atol: vec![atol; n_quadratures],
            quad_err_con: false,
            max_steps: 100_000,
            max_order: None,
            init_step: None,
            max_step: None,
            min_step: None,
            max_err_test_fails: None,
            max_conv_fails: None,
        }
    }
}

/// Counters, cumulative over every restart of one [`crate::ffi::cvode::Cvode`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolverStats {
    /// Internal steps taken (CVodeGetNumSteps).
    pub steps: i64,
    /// Right-hand side evaluations (CVodeGetNumRhsEvals).
    pub rhs_evals: i64,
    /// Rhs evaluations spent on difference-quotient Jacobians (nfeLS; 0 with the analytic one).
    pub rhs_evals_jac: i64,
    /// Jacobian evaluations (CVodeGetNumJacEvals; 0 with fixed point).
    pub jac_evals: i64,
    /// Linear solver setups (CVodeGetNumLinSolvSetups).
    pub lin_setups: i64,
    /// Local error test failures (CVodeGetNumErrTestFails).
    pub err_test_fails: i64,
    /// Nonlinear solver iterations (CVodeGetNumNonlinSolvIters).
    pub nonlin_iters: i64,
    /// Nonlinear solver convergence failures (CVodeGetNumNonlinSolvConvFails).
    pub nonlin_conv_fails: i64,
    /// Root function evaluations (CVodeGetNumGEvals; 0 without roots).
    pub root_evals: i64,
    /// Quadrature right-hand side evaluations (CVodeGetQuadNumRhsEvals; 0 without quadratures).
    pub quad_rhs_evals: i64,
    /// Reinitialisations (restarts).
    pub reinits: i64,
}

impl std::ops::Add for SolverStats {
    type Output = SolverStats;
    fn add(self, o: SolverStats) -> SolverStats {
        SolverStats {
            steps: self.steps + o.steps,
            rhs_evals: self.rhs_evals + o.rhs_evals,
            rhs_evals_jac: self.rhs_evals_jac + o.rhs_evals_jac,
            jac_evals: self.jac_evals + o.jac_evals,
            lin_setups: self.lin_setups + o.lin_setups,
            err_test_fails: self.err_test_fails + o.err_test_fails,
            nonlin_iters: self.nonlin_iters + o.nonlin_iters,
            nonlin_conv_fails: self.nonlin_conv_fails + o.nonlin_conv_fails,
            root_evals: self.root_evals + o.root_evals,
            quad_rhs_evals: self.quad_rhs_evals + o.quad_rhs_evals,
            reinits: self.reinits + o.reinits,
        }
    }
}

/// Options of the forward sensitivities.
#[derive(Clone, Debug)]
pub struct SensOptions {
    /// Relative tolerance of the sensitivities.
    pub rtol: f64,
    /// Absolute tolerances, one vector (length n) per sensitivity.
    pub atol: Vec<Vec<f64>>,
    /// Include the sensitivities in the error test (CVodeSetSensErrCon).
    pub err_con: bool,
}

/// A banded Jacobian being filled: entry (i, j) of an n x n matrix with j - mu <= i <= j + ml,
/// in SUNDIALS' band storage (column j at `j * ldim`, its diagonal at offset `smu`). Indexing
/// outside the band panics (a model that declares too narrow a band is a bug, caught).
pub struct BandMut<'a> {
    data: &'a mut [f64],
    n: usize,
    ldim: usize,
    smu: usize,
    mu: usize,
    ml: usize,
}

impl<'a> BandMut<'a> {
    /// A view of `data` as band storage; None when the sizes do not fit together.
    pub fn new(
        data: &'a mut [f64],
        n: usize,
        ldim: usize,
        smu: usize,
        (mu, ml): (usize, usize),
    ) -> Option<Self> {
        (smu >= mu && ldim > smu + ml && data.len() >= n * ldim).then_some(BandMut {
            data,
            n,
            ldim,
            smu,
            mu,
            ml,
        })
    }

    /// The bandwidths (upper, lower).
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.mu, self.ml)
    }

    /// Whether (i, j) is inside the band.
    pub fn contains(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i + self.mu >= j && j + self.ml >= i
    }

    fn offset(&self, (i, j): (usize, usize)) -> usize {
        assert!(
            self.contains(i, j),
            "Jacobian entry ({i}, {j}) is outside the declared band (upper {}, lower {})",
            self.mu,
            self.ml
        );
        j * self.ldim + self.smu + i - j
    }
}

impl std::ops::Index<(usize, usize)> for BandMut<'_> {
    type Output = f64;
    fn index(&self, ij: (usize, usize)) -> &f64 {
        &self.data[self.offset(ij)]
    }
}

impl std::ops::IndexMut<(usize, usize)> for BandMut<'_> {
    fn index_mut(&mut self, ij: (usize, usize)) -> &mut f64 {
        let k = self.offset(ij);
        &mut self.data[k]
    }
}
