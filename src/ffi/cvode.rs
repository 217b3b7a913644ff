//! Safe owner of one CVODES integrator (SUNDIALS 6.4.1, serial N_Vector, dense Newton or
//! fixed-point), driven one internal step at a time.

use std::cell::Cell;
use std::ffi::{c_char, c_int, c_long, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::{self, NonNull};

use super::error::{
    check, CvodeError, ErrorState, FlagKind, NonFiniteRecord, PanicRecord, MAX_WARNINGS,
};
use super::sys;
use crate::solver::{Method, Nonlinear, SensOptions, SolverOptions, SolverStats};

type Result<T> = std::result::Result<T, CvodeError>;

/// The ODE system y' = f(t, y), with optional quadratures q' = fQ(t, y) and root functions g(t, y).
pub trait OdeSystem {
    /// Length n of y.
    fn n_states(&self) -> usize;
    /// Number of quadratures (0: none).
    fn n_quadratures(&self) -> usize;
    /// Number of root functions (0: no root finding).
    fn n_roots(&self) -> usize;
    /// ydot = f(t, y).
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]);
    /// Dense Jacobian d(rhs)/dy, column-major, written into `jac` (n x n; pre-zeroed by the caller).
    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut nalgebra::DMatrixViewMut<'_, f64>);
    /// The Jacobian's bandwidths (upper, lower) when it is banded: CVODE then uses the band
    /// matrix and linear solver and [`OdeSystem::jacobian_band`]. None (dense) by default.
    fn bandwidths(&self) -> Option<(usize, usize)> {
        None
    }
    /// The banded Jacobian (pre-zeroed by the caller). The default copies the band of the
    /// dense [`OdeSystem::jacobian`].
    fn jacobian_band(&mut self, t: f64, y: &[f64], jac: &mut crate::solver::BandMut<'_>) {
        let n = y.len();
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        self.jacobian(t, y, &mut dense.as_view_mut());
        for j in 0..n {
            for i in 0..n {
                if jac.contains(i, j) {
                    jac[(i, j)] = dense[(i, j)];
                }
            }
        }
    }
    /// qdot = fQ(t, y).
    fn quadrature_rhs(&mut self, t: f64, y: &[f64], qdot: &mut [f64]);
    /// The root functions g(t, y).
    fn roots(&mut self, t: f64, y: &[f64], g: &mut [f64]);
    /// The name of state component `i`, for messages (e.g. `lh`); `y[i]` by default.
    fn state_name(&self, i: usize) -> String {
        format!("y[{i}]")
    }
    /// Right-hand side of forward sensitivity `is`: sdot = J(t, y) s + df/dp_is (see
    /// [`Cvode::sens_init`]). The default is J s from [`OdeSystem::jacobian`], right for
    /// sensitivities with respect to the initial state (no parameter term); systems with
    /// parameters override it (analytic, never difference quotients).
    fn sens_rhs(&mut self, t: f64, y: &[f64], _is: usize, s: &[f64], sdot: &mut [f64]) {
        let n = y.len();
        let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
        self.jacobian(t, y, &mut jac.as_view_mut());
        let js = &jac * nalgebra::DVector::from_column_slice(s);
        sdot.copy_from_slice(js.as_slice());
    }
}

/// How a call to [`Cvode::step`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// An ordinary internal step.
    Step,
    /// The stop time was reached (CV_TSTOP_RETURN); `t` equals it exactly.
    StopTime,
    /// A root was located (CV_ROOT_RETURN); see [`Cvode::roots_found`].
    Root,
}

/// What [`Cvode::step`] reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The time reached.
    pub t: f64,
    /// How the step returned.
    pub kind: StepKind,
}

// ---------------------------------------------------------------------------------------------
// Owners of SUNDIALS handles. Each frees exactly its handle; the order between them is fixed by
// the field order of `Cvode` (Rust drops fields in declaration order).

struct Context(sys::SUNContext);

impl Context {
    fn new() -> Result<Self> {
        let mut ctx: sys::SUNContext = ptr::null_mut();
        // SAFETY: no MPI communicator (SUNDIALS 6 takes a void*, NULL is allowed).
        let flag = unsafe { sys::SUNContext_Create(ptr::null_mut(), &mut ctx) };
        check(
            FlagKind::Generic,
            "SUNContext_Create",
            flag,
            f64::NAN,
            &mut ErrorState::default(),
        )?;
        if ctx.is_null() {
            return Err(CvodeError::Alloc {
                what: "SUNContext_Create",
            });
        }
        Ok(Context(ctx))
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: created by SUNContext_Create; every object using it is freed before (field order).
        unsafe { sys::SUNContext_Free(&mut self.0) };
    }
}

struct NVector {
    v: sys::N_Vector,
    len: usize,
}

impl NVector {
    fn from_slice(data: &[f64], ctx: &Context, what: &'static str) -> Result<Self> {
        // SAFETY: plain constructor; NULL checked below.
        let v = unsafe { sys::N_VNew_Serial(data.len() as sys::sunindextype, ctx.0) };
        if v.is_null() {
            return Err(CvodeError::Alloc { what });
        }
        let mut nv = NVector { v, len: data.len() };
        nv.as_mut_slice().copy_from_slice(data);
        Ok(nv)
    }

    fn as_slice(&self) -> &[f64] {
        // SAFETY: a serial vector of `len` doubles owned by self.
        unsafe { nv_slice(self.v, self.len) }
    }

    fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as above, and &mut self makes the access exclusive.
        unsafe { nv_slice_mut(self.v, self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: created by N_VNew_Serial, destroyed once.
        unsafe { sys::N_VDestroy(self.v) };
    }
}

struct Matrix(sys::SUNMatrix);

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: created by SUNDenseMatrix or SUNBandMatrix; CVODE does not free user matrices.
        unsafe { sys::SUNMatDestroy(self.0) };
    }
}

struct LinearSolver(sys::SUNLinearSolver);

impl Drop for LinearSolver {
    fn drop(&mut self) {
        // SAFETY: created by SUNLinSol_Dense or SUNLinSol_Band; CVODE does not free user linear
        // solvers.
        unsafe { sys::SUNLinSolFree(self.0) };
    }
}

struct NonlinearSolver(sys::SUNNonlinearSolver);

impl Drop for NonlinearSolver {
    fn drop(&mut self) {
        // SAFETY: created by SUNNonlinSol_FixedPoint; CVODE only frees the NLS it created itself.
        unsafe { sys::SUNNonlinSolFree(self.0) };
    }
}

struct CvodeMem(*mut c_void);

impl Drop for CvodeMem {
    fn drop(&mut self) {
        // SAFETY: created by CVodeCreate; freed first, while everything it points to is alive.
        unsafe { sys::CVodeFree(&mut self.0) };
    }
}

/// What the callbacks see through `user_data` (and the error handler through `eh_data`).
struct UserData<S> {
    system: S,
    n: usize,
    nq: usize,
    nr: usize,
    errors: ErrorState,
}

/// Owns the boxed [`UserData`] as a raw pointer: SUNDIALS holds the same pointer, so a `Box`
/// (which asserts uniqueness) would be the wrong type while CVODE can call back into it.
struct UserDataBox<S>(NonNull<UserData<S>>);

impl<S> UserDataBox<S> {
    fn new(data: UserData<S>) -> Self {
        UserDataBox(NonNull::from(Box::leak(Box::new(data))))
    }

    fn as_ptr(&self) -> *mut UserData<S> {
        self.0.as_ptr()
    }

    /// The error state, through a pointer to that field only (never overlaps `system`).
    #[allow(clippy::mut_from_ref)]
    fn errors(&self) -> &mut ErrorState {
        // SAFETY: `errors` is private to this module and no reference to it outlives a call;
        // `Cvode` is !Sync, so no other thread can be inside SUNDIALS at the same time.
        unsafe { &mut *ptr::addr_of_mut!((*self.as_ptr()).errors) }
    }
}

impl<S> Drop for UserDataBox<S> {
    fn drop(&mut self) {
        // SAFETY: from Box::leak in `new`; CVODE memory (the other holder) is already freed.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

// ---------------------------------------------------------------------------------------------
// Trampolines. A panic must not unwind into C (it aborts): catch it, record it, return -1
// (unrecoverable), and let `check` turn it into CvodeError::CallbackPanic.

unsafe fn nv_slice<'a>(v: sys::N_Vector, len: usize) -> &'a [f64] {
    if len == 0 {
        return &[];
    }
    std::slice::from_raw_parts(sys::N_VGetArrayPointer(v), len)
}

unsafe fn nv_slice_mut<'a>(v: sys::N_Vector, len: usize) -> &'a mut [f64] {
    if len == 0 {
        return &mut [];
    }
    std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(v), len)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

/// Runs `f` on the user data, catching panics. After a panic, further callbacks are refused
/// until the panic has been reported, so a broken system is not called again.
unsafe fn guarded<S: OdeSystem>(
    ud: *mut c_void,
    callback: &'static str,
    t: f64,
    f: impl FnOnce(&mut S, usize, usize, usize),
) -> c_int {
    let data = &mut *(ud as *mut UserData<S>);
    if data.errors.panic.is_some() {
        return -1;
    }
    let (n, nq, nr) = (data.n, data.nq, data.nr);
    let system = &mut data.system;
    match catch_unwind(AssertUnwindSafe(|| f(system, n, nq, nr))) {
        Ok(()) => 0,
        Err(payload) => {
            let message = panic_message(&*payload);
            data.errors.panic = Some(PanicRecord {
                callback,
                t,
                message,
            });
            -1
        }
    }
}

/// Keeps the first right-hand side since the last successful step that is not finite, as
/// the cause should the step fail: CVODE's flag alone (a corrector that does not converge at
/// h = 1e-77) does not say that the model was left.
///
/// # Safety
/// `ud` is our user data and `ydot` a serial vector of length n; no borrow of either is live.
unsafe fn note_nonfinite<S: OdeSystem>(ud: *mut c_void, t: f64, ydot: sys::N_Vector) {
    let data = &mut *(ud as *mut UserData<S>);
    let out = nv_slice(ydot, data.n);
    let Some(k) = out.iter().position(|v| !v.is_finite()) else {
        return;
    };
    if data.errors.nonfinite.is_none() {
        let system = &data.system;
        let component = catch_unwind(AssertUnwindSafe(|| system.state_name(k)))
            .unwrap_or_else(|_| format!("y[{k}]"));
        data.errors.nonfinite = Some(NonFiniteRecord {
            component,
            value: out[k],
            t,
        });
    }
}

extern "C" fn rhs_trampoline<S: OdeSystem>(
    t: sys::realtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    ud: *mut c_void,
) -> c_int {
    // SAFETY: CVODE passes our user data and two distinct serial vectors of length n.
    unsafe {
        let flag = guarded::<S>(ud, "rhs", t, |s, n, _, _| {
            s.rhs(t, nv_slice(y, n), nv_slice_mut(ydot, n))
        });
        if flag == 0 {
            note_nonfinite::<S>(ud, t, ydot);
        }
        flag
    }
}

extern "C" fn quad_trampoline<S: OdeSystem>(
    t: sys::realtype,
    y: sys::N_Vector,
    qdot: sys::N_Vector,
    ud: *mut c_void,
) -> c_int {
    // SAFETY: y has length n, qdot length nq (the template given to CVodeQuadInit).
    unsafe {
        guarded::<S>(ud, "quadrature_rhs", t, |s, n, nq, _| {
            s.quadrature_rhs(t, nv_slice(y, n), nv_slice_mut(qdot, nq))
        })
    }
}

extern "C" fn root_trampoline<S: OdeSystem>(
    t: sys::realtype,
    y: sys::N_Vector,
    gout: *mut sys::realtype,
    ud: *mut c_void,
) -> c_int {
    // SAFETY: gout holds nr doubles (CVodeRootInit(nr)).
    unsafe {
        guarded::<S>(ud, "roots", t, |s, n, _, nr| {
            let g: &mut [f64] = if nr == 0 {
                &mut []
            } else {
                std::slice::from_raw_parts_mut(gout, nr)
            };
            s.roots(t, nv_slice(y, n), g)
        })
    }
}

extern "C" fn jac_trampoline<S: OdeSystem>(
    t: sys::realtype,
    y: sys::N_Vector,
    _fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    ud: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: jac is our n x n dense matrix, column-major with leading dimension n.
    unsafe {
        guarded::<S>(ud, "jacobian", t, |s, n, _, _| {
            let data = std::slice::from_raw_parts_mut(sys::SUNDenseMatrix_Data(jac), n * n);
            // cvLsSetup zeroes A before calling us; do it again so the contract never depends on it.
            data.fill(0.0);
            let mut view = nalgebra::DMatrixViewMut::from_slice(data, n, n);
            s.jacobian(t, nv_slice(y, n), &mut view)
        })
    }
}

extern "C" fn jac_band_trampoline<S: OdeSystem>(
    t: sys::realtype,
    y: sys::N_Vector,
    _fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    ud: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: jac is our band matrix (SUNBandMatrix(n, mu, ml)): n columns of ldim entries.
    unsafe {
        guarded::<S>(ud, "jacobian", t, |s, n, _, _| {
            let ldim = sys::SUNBandMatrix_LDim(jac) as usize;
            let smu = sys::SUNBandMatrix_StoredUpperBandwidth(jac) as usize;
            let data = std::slice::from_raw_parts_mut(sys::SUNBandMatrix_Data(jac), n * ldim);
            data.fill(0.0);
            let widths = s
                .bandwidths()
                .expect("a band matrix only for banded systems");
            let mut view = crate::solver::BandMut::new(data, n, ldim, smu, widths)
                .expect("SUNBandMatrix storage fits its bandwidths");
            s.jacobian_band(t, nv_slice(y, n), &mut view)
        })
    }
}

extern "C" fn sens_trampoline<S: OdeSystem>(
    _ns: c_int,
    t: sys::realtype,
    y: sys::N_Vector,
    _ydot: sys::N_Vector,
    is: c_int,
    ys: sys::N_Vector,
    ysdot: sys::N_Vector,
    ud: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
) -> c_int {
    // SAFETY: y, yS and ySdot are serial vectors of length n (clones of our y template).
    unsafe {
        guarded::<S>(ud, "sens_rhs", t, |s, n, _, _| {
            s.sens_rhs(
                t,
                nv_slice(y, n),
                is as usize,
                nv_slice(ys, n),
                nv_slice_mut(ysdot, n),
            )
        })
    }
}

/// Stores SUNDIALS' messages instead of printing them to stderr.
extern "C" fn err_handler<S: OdeSystem>(
    error_code: c_int,
    _module: *const c_char,
    _function: *const c_char,
    msg: *mut c_char,
    eh_data: *mut c_void,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let text = if msg.is_null() {
            String::new()
        } else {
            // SAFETY: SUNDIALS passes a NUL-terminated message.
            unsafe { CStr::from_ptr(msg) }
                .to_string_lossy()
                .into_owned()
        };
        // SAFETY: eh_data is our UserData; only its `errors` field is touched, so a live
        // reference to the system (held by a caller of `Cvode::system`) is not aliased.
        let errors = unsafe { &mut *ptr::addr_of_mut!((*(eh_data as *mut UserData<S>)).errors) };
        if error_code == sys::CV_WARNING {
            if errors.warnings.len() < MAX_WARNINGS {
                errors.warnings.push(text);
            }
        } else {
            errors.message = Some(text);
        }
    }));
}

// ---------------------------------------------------------------------------------------------

/// The vectors of the forward sensitivities: CVODES copies what it is given at init, so
/// these are our own buffers (initial values, tolerances, and the targets of CVodeGetSens).
struct Sensitivities {
    ns: usize,
    s: Vec<NVector>,
    /// Kept alive for CVodeSensSVtolerances (CVODES clones them, but owning them is harmless).
    _atol: Vec<NVector>,
}

impl Sensitivities {
    fn ptrs(&self) -> Vec<sys::N_Vector> {
        self.s.iter().map(|v| v.v).collect()
    }
}

/// One CVODES integrator owning its system.
pub struct Cvode<S: OdeSystem> {
    // Declaration order is drop order: CVODE memory first (it points at everything below),
    // then solvers and vectors, the user data, and the context last.
    mem: CvodeMem,
    /// Forward sensitivities (CVodeSensInit1), when enabled.
    sens: Option<Sensitivities>,
    nls: Option<NonlinearSolver>,
    ls: Option<LinearSolver>,
    mat: Option<Matrix>,
    /// `mat` is a band matrix (the system declared its bandwidths).
    banded: bool,
    y: NVector,
    q: Option<NVector>,
    atol: NVector,
    quad_atol: Option<NVector>,
    /// Targets of CVodeGetDky/CVodeGetQuadDky (y must keep holding y(t)).
    scratch_y: NVector,
    scratch_q: Option<NVector>,
    data: UserDataBox<S>,
    _ctx: Context,
    n: usize,
    nq: usize,
    nr: usize,
    newton: bool,
    /// Time of the last return (or of the last (re)initialisation).
    t: f64,
    /// State and quadrature of the last (re)initialisation, served while no step was taken.
    t_init: f64,
    y_init: Vec<f64>,
    q_init: Vec<f64>,
    /// Counters of the segments before the last reinit.
    base: SolverStats,
    /// Step limit per segment (see `step`), None: unlimited.
    max_steps: Option<i64>,
    /// The last return was CV_ROOT_RETURN: CVodeGetRootInfo is meaningful only then (before
    /// the first root its array is uninitialised memory).
    at_root: bool,
    /// CVode calls since the last (re)init: each takes at most one step (CV_ONE_STEP), so
    /// while this is below `max_steps` the step count is too, without asking CVODE. While it
    /// is 0 the linear solver counters still hold the previous segment's values
    /// (cvLsInitialize zeroes them only on the first CVode call).
    calls: i64,
    /// (steps since (re)init, tcur, hlast), fetched once after each CVode call when first
    /// needed: dense output asks for every sample.
    last_step: Cell<Option<StepInfo>>,
}

#[derive(Clone, Copy)]
struct StepInfo {
    steps: i64,
    tcur: f64,
    hlast: f64,
}

// SAFETY: the SUNDIALS handles are owned exclusively by this value (nothing else holds them),
// and serial SUNDIALS objects have no thread affinity (no thread-local state), so moving the
// whole solver to another thread is sound when the system itself may move. Not Sync: the raw
// pointers keep `&Cvode` from being shared, which `UserDataBox::errors` relies on.
unsafe impl<S: OdeSystem + Send> Send for Cvode<S> {}

fn expect_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(CvodeError::Dimension {
            what,
            expected,
            got,
        })
    }
}

impl<S: OdeSystem> Cvode<S> {
    /// A solver for `system` from (t0, y0) with quadratures from q0 (lengths checked against
    /// the system), set up as `opts` says: method, Newton with the dense linear solver and
    /// the system's Jacobian or fixed point, tolerances, limits, root functions.
    pub fn new(system: S, t0: f64, y0: &[f64], q0: &[f64], opts: &SolverOptions) -> Result<Self> {
        let (n, nq, nr) = (system.n_states(), system.n_quadratures(), system.n_roots());
        // A band as wide as the matrix is dense: use the dense solver then.
        let band = system.bandwidths().filter(|&(mu, ml)| mu.max(ml) + 1 < n);
        if n == 0 {
            return Err(CvodeError::Dimension {
                what: "n_states (at least 1)",
                expected: 1,
                got: 0,
            });
        }
        expect_len("y0", n, y0.len())?;
        expect_len("q0", nq, q0.len())?;
        expect_len("atol", n, opts.atol.len())?;
        if opts.quad_err_con && nq > 0 {
            expect_len("quad_atol", nq, opts.quad_atol.len())?;
        }

        // Created in the reverse of the struct's drop order, so an early return frees
        // them correctly too.
        let ctx = Context::new()?;
        let data = UserDataBox::new(UserData {
            system,
            n,
            nq,
            nr,
            errors: ErrorState::default(),
        });
        let y = NVector::from_slice(y0, &ctx, "N_VNew_Serial (y)")?;
        let atol = NVector::from_slice(&opts.atol, &ctx, "N_VNew_Serial (atol)")?;
        let q = if nq > 0 {
            Some(NVector::from_slice(q0, &ctx, "N_VNew_Serial (q)")?)
        } else {
            None
        };
        let quad_atol = if nq > 0 && opts.quad_err_con {
            Some(NVector::from_slice(
                &opts.quad_atol,
                &ctx,
                "N_VNew_Serial (quad_atol)",
            )?)
        } else {
            None
        };
        let scratch_y = NVector::from_slice(y0, &ctx, "N_VNew_Serial (dense y)")?;
        let scratch_q = if nq > 0 {
            Some(NVector::from_slice(q0, &ctx, "N_VNew_Serial (dense q)")?)
        } else {
            None
        };
        let newton = opts.nonlinear == Nonlinear::Newton;
        let (mat, ls, nls) = if let (true, Some((mu, ml))) = (newton, band) {
            // SAFETY: constructors; NULL checked.
            let m = unsafe {
                sys::SUNBandMatrix(
                    n as sys::sunindextype,
                    mu as sys::sunindextype,
                    ml as sys::sunindextype,
                    ctx.0,
                )
            };
            if m.is_null() {
                return Err(CvodeError::Alloc {
                    what: "SUNBandMatrix",
                });
            }
            let mat = Matrix(m);
            // SAFETY: y and mat are valid and compatible (n, n x n band).
            let l = unsafe { sys::SUNLinSol_Band(y.v, mat.0, ctx.0) };
            if l.is_null() {
                return Err(CvodeError::Alloc {
                    what: "SUNLinSol_Band",
                });
            }
            (Some(mat), Some(LinearSolver(l)), None)
        } else if newton {
            // SAFETY: constructors; NULL checked.
            let m = unsafe {
                sys::SUNDenseMatrix(n as sys::sunindextype, n as sys::sunindextype, ctx.0)
            };
            if m.is_null() {
                return Err(CvodeError::Alloc {
                    what: "SUNDenseMatrix",
                });
            }
            let mat = Matrix(m);
            // SAFETY: y and mat are valid and compatible (n, n x n).
            let l = unsafe { sys::SUNLinSol_Dense(y.v, mat.0, ctx.0) };
            if l.is_null() {
                return Err(CvodeError::Alloc {
                    what: "SUNLinSol_Dense",
                });
            }
            (Some(mat), Some(LinearSolver(l)), None)
        } else {
            // SAFETY: y is a valid template; m = 0: no Anderson acceleration.
            let s = unsafe { sys::SUNNonlinSol_FixedPoint(y.v, 0, ctx.0) };
            if s.is_null() {
                return Err(CvodeError::Alloc {
                    what: "SUNNonlinSol_FixedPoint",
                });
            }
            (None, None, Some(NonlinearSolver(s)))
        };
        let lmm = match opts.method {
            Method::Bdf => sys::CV_BDF,
            Method::Adams => sys::CV_ADAMS,
        };
        // SAFETY: constructor; NULL checked.
        let m = unsafe { sys::CVodeCreate(lmm, ctx.0) };
        if m.is_null() {
            return Err(CvodeError::Alloc {
                what: "CVodeCreate",
            });
        }
        let mem = CvodeMem(m);

        let mut cv = Cvode {
            mem,
            sens: None,
            nls,
            ls,
            mat,
            banded: band.is_some() && newton,
            y,
            q,
            atol,
            quad_atol,
            scratch_y,
            scratch_q,
            data,
            _ctx: ctx,
            n,
            nq,
            nr,
            newton,
            t: t0,
            t_init: t0,
            y_init: y0.to_vec(),
            q_init: q0.to_vec(),
            base: SolverStats::default(),
            // Same convention as CVodeSetMaxNumSteps: 0 means CVODE's default 500, < 0 no limit.
            max_steps: match opts.max_steps {
                0 => Some(500),
                m if m < 0 => None,
                m => Some(m),
            },
            at_root: false,
            calls: 0,
            last_step: Cell::new(None),
        };
        cv.configure(t0, opts)?;
        Ok(cv)
    }

    fn configure(&mut self, t0: f64, opts: &SolverOptions) -> Result<()> {
        use FlagKind::{Cvode as C, Ls};
        let mem = self.mem.0;
        let ud = self.data.as_ptr() as *mut c_void;
        // SAFETY (all calls below): `mem` is a live CVODE memory block; every pointer handed to
        // it (vectors, solvers, user data) is owned by `self` and outlives it (drop order).
        // The handler goes first so that even CVodeInit's complaints are captured.
        let f = unsafe { sys::CVodeSetErrHandlerFn(mem, Some(err_handler::<S>), ud) };
        self.ck(C, "CVodeSetErrHandlerFn", f, t0)?;
        let f = unsafe { sys::CVodeInit(mem, Some(rhs_trampoline::<S>), t0, self.y.v) };
        self.ck(C, "CVodeInit", f, t0)?;
        let f = unsafe { sys::CVodeSetUserData(mem, ud) };
        self.ck(C, "CVodeSetUserData", f, t0)?;
        let f = unsafe { sys::CVodeSVtolerances(mem, opts.rtol, self.atol.v) };
        self.ck(C, "CVodeSVtolerances", f, t0)?;
        if self.newton {
            let (ls, mat) = (
                self.ls.as_ref().map(|l| l.0),
                self.mat.as_ref().map(|m| m.0),
            );
            let f = unsafe {
                sys::CVodeSetLinearSolver(
                    mem,
                    ls.unwrap_or(ptr::null_mut()),
                    mat.unwrap_or(ptr::null_mut()),
                )
            };
            self.ck(Ls, "CVodeSetLinearSolver", f, t0)?;
            let jac_fn = if self.banded {
                jac_band_trampoline::<S>
            } else {
                jac_trampoline::<S>
            };
            let f = unsafe { sys::CVodeSetJacFn(mem, Some(jac_fn)) };
            self.ck(Ls, "CVodeSetJacFn", f, t0)?;
        } else {
            let nls = self.nls.as_ref().map(|s| s.0).unwrap_or(ptr::null_mut());
            let f = unsafe { sys::CVodeSetNonlinearSolver(mem, nls) };
            self.ck(C, "CVodeSetNonlinearSolver", f, t0)?;
        }
        let f = unsafe { sys::CVodeSetMaxNumSteps(mem, opts.max_steps as c_long) };
        self.ck(C, "CVodeSetMaxNumSteps", f, t0)?;
        if let Some(q) = opts.max_order {
            let f = unsafe { sys::CVodeSetMaxOrd(mem, q) };
            self.ck(C, "CVodeSetMaxOrd", f, t0)?;
        }
        if let Some(h) = opts.init_step {
            let f = unsafe { sys::CVodeSetInitStep(mem, h) };
            self.ck(C, "CVodeSetInitStep", f, t0)?;
        }
        if let Some(h) = opts.max_step {
            let f = unsafe { sys::CVodeSetMaxStep(mem, h) };
            self.ck(C, "CVodeSetMaxStep", f, t0)?;
        }
        if let Some(h) = opts.min_step {
            let f = unsafe { sys::CVodeSetMinStep(mem, h) };
            self.ck(C, "CVodeSetMinStep", f, t0)?;
        }
        if let Some(k) = opts.max_err_test_fails {
            let f = unsafe { sys::CVodeSetMaxErrTestFails(mem, k) };
            self.ck(C, "CVodeSetMaxErrTestFails", f, t0)?;
        }
        if let Some(k) = opts.max_conv_fails {
            let f = unsafe { sys::CVodeSetMaxConvFails(mem, k) };
            self.ck(C, "CVodeSetMaxConvFails", f, t0)?;
        }
        if let Some(q) = &self.q {
            let f = unsafe { sys::CVodeQuadInit(mem, Some(quad_trampoline::<S>), q.v) };
            self.ck(C, "CVodeQuadInit", f, t0)?;
            if let Some(qa) = &self.quad_atol {
                let f = unsafe { sys::CVodeQuadSVtolerances(mem, opts.quad_rtol, qa.v) };
                self.ck(C, "CVodeQuadSVtolerances", f, t0)?;
                let f = unsafe { sys::CVodeSetQuadErrCon(mem, 1) };
                self.ck(C, "CVodeSetQuadErrCon", f, t0)?;
            }
        }
        if self.nr > 0 {
            let f =
                unsafe { sys::CVodeRootInit(mem, self.nr as c_int, Some(root_trampoline::<S>)) };
            self.ck(C, "CVodeRootInit", f, t0)?;
        }
        Ok(())
    }

    fn ck(&self, kind: FlagKind, function: &'static str, flag: c_int, t: f64) -> Result<c_int> {
        check(kind, function, flag, t, self.data.errors())
    }

    /// Restart from (t0, y0, q0): CVodeReInit + CVodeQuadReInit. Resets the integrator history
    /// (used at every discontinuity). Statistics stay cumulative across restarts. A stop time
    /// that was not reached stays armed: set a new one after every reinit.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], q0: &[f64]) -> Result<()> {
        expect_len("y0", self.n, y0.len())?;
        expect_len("q0", self.nq, q0.len())?;
        // ReInit zeroes CVODE's counters: bank them, and keep the bank only if ReInit succeeds.
        let mut banked = self.stats()?;
        banked.reinits += 1;
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: live memory block, y owned by self (CVODE copies it).
        let f = unsafe { sys::CVodeReInit(self.mem.0, t0, self.y.v) };
        self.ck(FlagKind::Cvode, "CVodeReInit", f, t0)?;
        self.base = banked;
        self.at_root = false;
        self.calls = 0;
        self.last_step.set(None);
        self.t = t0;
        self.t_init = t0;
        self.y_init.copy_from_slice(y0);
        self.q_init.copy_from_slice(q0);
        if let Some(q) = &mut self.q {
            q.as_mut_slice().copy_from_slice(q0);
            // SAFETY: as above.
            let f = unsafe { sys::CVodeQuadReInit(self.mem.0, q.v) };
            self.ck(FlagKind::Cvode, "CVodeQuadReInit", f, t0)?;
        }
        Ok(())
    }

    /// Turns on forward sensitivities (CVodeSensInit1, staggered corrector) with the analytic
    /// sensitivity right-hand side [`OdeSystem::sens_rhs`] and initial values `s0` (one vector
    /// of length n per sensitivity). Call once, right after construction or a reinit.
    pub fn sens_init(&mut self, s0: &[Vec<f64>], opts: &SensOptions) -> Result<()> {
        use FlagKind::Cvode as C;
        let ns = s0.len();
        if ns == 0 {
            return Err(CvodeError::Dimension {
                what: "sensitivities (at least 1)",
                expected: 1,
                got: 0,
            });
        }
        expect_len("sensitivity atol", ns, opts.atol.len())?;
        let mut s = Vec::with_capacity(ns);
        let mut atol = Vec::with_capacity(ns);
        for (v, a) in s0.iter().zip(&opts.atol) {
            expect_len("s0", self.n, v.len())?;
            expect_len("sensitivity atol", self.n, a.len())?;
            s.push(NVector::from_slice(v, &self._ctx, "N_VNew_Serial (sens)")?);
            atol.push(NVector::from_slice(
                a,
                &self._ctx,
                "N_VNew_Serial (sens atol)",
            )?);
        }
        let sens = Sensitivities { ns, s, _atol: atol };
        let mut ps = sens.ptrs();
        let mut pa: Vec<sys::N_Vector> = sens._atol.iter().map(|v| v.v).collect();
        let (mem, t0) = (self.mem.0, self.t);
        // SAFETY: live memory block; ns serial vectors of length n, copied by CVODES.
        let f = unsafe {
            sys::CVodeSensInit1(
                mem,
                ns as c_int,
                sys::CV_STAGGERED,
                Some(sens_trampoline::<S>),
                ps.as_mut_ptr(),
            )
        };
        self.sens = Some(sens);
        self.ck(C, "CVodeSensInit1", f, t0)?;
        // SAFETY: as above.
        let f = unsafe { sys::CVodeSensSVtolerances(mem, opts.rtol, pa.as_mut_ptr()) };
        self.ck(C, "CVodeSensSVtolerances", f, t0)?;
        let f = unsafe { sys::CVodeSetSensErrCon(mem, opts.err_con as c_int) };
        self.ck(C, "CVodeSetSensErrCon", f, t0)?;
        Ok(())
    }

    /// Number of forward sensitivities (0 when not enabled).
    pub fn n_sens(&self) -> usize {
        self.sens.as_ref().map_or(0, |s| s.ns)
    }

    /// Restart with sensitivities: [`Cvode::reinit`] then CVodeSensReInit(s0).
    pub fn reinit_sens(&mut self, t0: f64, y0: &[f64], q0: &[f64], s0: &[Vec<f64>]) -> Result<()> {
        self.reinit(t0, y0, q0)?;
        let n = self.n;
        let Some(sens) = self.sens.as_mut() else {
            return Err(CvodeError::Dimension {
                what: "sensitivities (sens_init not called)",
                expected: s0.len(),
                got: 0,
            });
        };
        expect_len("s0", sens.ns, s0.len())?;
        for (v, src) in sens.s.iter_mut().zip(s0) {
            expect_len("s0", n, src.len())?;
            v.as_mut_slice().copy_from_slice(src);
        }
        let mut ps = sens.ptrs();
        // SAFETY: live memory block; our vectors, copied by CVODES.
        let f = unsafe { sys::CVodeSensReInit(self.mem.0, sys::CV_STAGGERED, ps.as_mut_ptr()) };
        self.ck(FlagKind::Cvode, "CVodeSensReInit", f, t0)?;
        Ok(())
    }

    /// Sensitivities at the last return time (CVodeGetSens), one vector per sensitivity.
    pub fn sens(&mut self) -> Result<Vec<Vec<f64>>> {
        let mut out = Vec::new();
        self.sens_into(&mut out)?;
        Ok(out)
    }

    /// [`Cvode::sens`] into `out`, reusing its vectors (a per-step caller allocates nothing).
    pub fn sens_into(&mut self, out: &mut Vec<Vec<f64>>) -> Result<()> {
        let Some(sens) = self.sens.as_ref() else {
            out.clear();
            return Ok(());
        };
        if self.steps_in_segment()? > 0 {
            let mut ps = sens.ptrs();
            let mut tret = 0.0;
            // SAFETY: live memory block; ns vectors of length n owned by self.
            let f = unsafe { sys::CVodeGetSens(self.mem.0, &mut tret, ps.as_mut_ptr()) };
            self.ck(FlagKind::Cvode, "CVodeGetSens", f, self.t)?;
        }
        let sens = self.sens.as_ref().expect("checked above");
        out.resize_with(sens.s.len(), Vec::new);
        for (o, v) in out.iter_mut().zip(&sens.s) {
            o.clear();
            o.extend_from_slice(v.as_slice());
        }
        Ok(())
    }

    /// Dense output of the sensitivities at t inside the last step (CVodeGetSensDky, k = 0).
    pub fn dense_sens(&mut self, t: f64) -> Result<Vec<Vec<f64>>> {
        if self.sens.is_none() {
            return Ok(vec![]);
        }
        if !self.dense_check("dense_sens", t)? {
            let sens = self.sens.as_ref().expect("checked above");
            return Ok(sens.s.iter().map(|v| v.as_slice().to_vec()).collect());
        }
        let sens = self.sens.as_ref().expect("checked above");
        let mut ps = sens.ptrs();
        // SAFETY: live memory block; ns vectors of length n owned by self.
        let f = unsafe { sys::CVodeGetSensDky(self.mem.0, t, 0, ps.as_mut_ptr()) };
        self.ck(FlagKind::Cvode, "CVodeGetSensDky", f, t)?;
        let sens = self.sens.as_ref().expect("checked above");
        Ok(sens.s.iter().map(|v| v.as_slice().to_vec()).collect())
    }

    /// Sets the stop time (CVodeSetStopTime): [`Cvode::step`] does not step past it.
    pub fn set_stop_time(&mut self, tstop: f64) -> Result<()> {
        // SAFETY: live memory block.
        let f = unsafe { sys::CVodeSetStopTime(self.mem.0, tstop) };
        self.ck(FlagKind::Cvode, "CVodeSetStopTime", f, self.t)
            .map(|_| ())
    }

    /// One internal step (CV_ONE_STEP) toward `tout` (give a tout beyond the stop time: 6.4.1
    /// stop-time bug; right after (re)init it must differ from t0, it sets the direction).
    /// Returns the time reached and whether it was an ordinary step, the stop time
    /// (CV_TSTOP_RETURN) or a root (CV_ROOT_RETURN).
    ///
    /// `max_steps` is enforced here: in CV_ONE_STEP mode CVODE's own mxstep test never fires
    /// (it counts steps within one CVode call, which is one). Past the limit this returns the
    /// same CV_TOO_MUCH_WORK error CVODE would, until the next reinit.
    pub fn step(&mut self, tout: f64) -> Result<StepOutcome> {
        if let Some(max) = self.max_steps {
            if self.calls >= max && self.steps_in_segment()? >= max {
                let t = self.t;
                self.data.errors().message = Some(format!(
                    "At t = {t:e}, mxstep steps taken before reaching tout (max_steps = {max} per restart segment)."
                ));
                self.ck(FlagKind::Cvode, "CVode", sys::CV_TOO_MUCH_WORK, t)?;
            }
        }
        self.at_root = false;
        let mut tret = self.t;
        // SAFETY: live memory block; y is ours, of length n. Callbacks run inside this call
        // and reach the user data through the pointer CVODE holds; no Rust borrow of it is live.
        let f = unsafe { sys::CVode(self.mem.0, tout, self.y.v, &mut tret, sys::CV_ONE_STEP) };
        self.calls += 1;
        self.last_step.set(None);
        // On failure CVODE still leaves (tn, y(tn)) in (tret, y): keep t() consistent with y().
        self.t = tret;
        let kind = match self.ck(FlagKind::Cvode, "CVode", f, tret)? {
            sys::CV_TSTOP_RETURN => StepKind::StopTime,
            sys::CV_ROOT_RETURN => StepKind::Root,
            _ => StepKind::Step,
        };
        self.at_root = kind == StepKind::Root;
        // A non-finite evaluation the step recovered from (a trial state, the step cut) is
        // no cause of anything later.
        let errors = self.data.errors();
        if errors.nonfinite.is_some() {
            errors.nonfinite = None;
        }
        Ok(StepOutcome { t: tret, kind })
    }

    /// Time of the last return.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// State at the last return.
    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// The system's number of states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// The system's number of quadratures.
    pub fn n_quadratures(&self) -> usize {
        self.nq
    }

    /// The system's number of root functions.
    pub fn n_roots(&self) -> usize {
        self.nr
    }

    /// Steps, tcur and hlast of the last CVode return (cached until the next call).
    fn step_info(&self) -> Result<StepInfo> {
        if let Some(info) = self.last_step.get() {
            return Ok(info);
        }
        let steps = self.get_long(FlagKind::Cvode, "CVodeGetNumSteps", sys::CVodeGetNumSteps)?;
        let (mut tcur, mut hlast) = (0.0, 0.0);
        // SAFETY: live memory block; plain getters.
        let f = unsafe { sys::CVodeGetCurrentTime(self.mem.0, &mut tcur) };
        self.ck(FlagKind::Cvode, "CVodeGetCurrentTime", f, self.t)?;
        let f = unsafe { sys::CVodeGetLastStep(self.mem.0, &mut hlast) };
        self.ck(FlagKind::Cvode, "CVodeGetLastStep", f, self.t)?;
        let info = StepInfo { steps, tcur, hlast };
        self.last_step.set(Some(info));
        Ok(info)
    }

    /// Number of internal steps since the last (re)init.
    pub fn steps_in_segment(&self) -> Result<i64> {
        Ok(self.step_info()?.steps)
    }

    /// CVodeGetQuad at the last return time.
    pub fn quadrature(&mut self) -> Result<&[f64]> {
        let Some(q) = &self.q else { return Ok(&[]) };
        if self.steps_in_segment()? == 0 {
            // Nothing integrated yet: CVODE's interpolant is not set up.
            let qv = q.v;
            let nq = self.nq;
            // SAFETY: q is ours, length nq; &mut self is held.
            unsafe { nv_slice_mut(qv, nq) }.copy_from_slice(&self.q_init);
        } else {
            let mut tret = 0.0;
            // SAFETY: live memory block, q ours of length nq.
            let f = unsafe { sys::CVodeGetQuad(self.mem.0, &mut tret, q.v) };
            self.ck(FlagKind::Cvode, "CVodeGetQuad", f, self.t)?;
        }
        Ok(self.q.as_ref().map(|q| q.as_slice()).unwrap_or(&[]))
    }

    /// (tcur, hlast): CVODE's internal time and last step size.
    fn tcur_hlast(&self) -> Result<(f64, f64)> {
        let info = self.step_info()?;
        Ok((info.tcur, info.hlast))
    }

    /// The last internal step as (tcur - hlast, tcur), ordered low to high.
    pub fn last_step_range(&self) -> Result<(f64, f64)> {
        let (tcur, hlast) = self.tcur_hlast()?;
        let a = tcur - hlast;
        Ok((a.min(tcur), a.max(tcur)))
    }

    /// Whether CVodeGetDky is needed (false: no step yet, answer with the initial values) and
    /// would accept t, with the same fuzz as cvodes.c (the stop time, which CVODE may approach
    /// from just below, counts as inside).
    fn dense_check(&self, what: &'static str, t: f64) -> Result<bool> {
        let StepInfo { steps, tcur, hlast } = self.step_info()?;
        if steps == 0 {
            if t == self.t_init {
                return Ok(false);
            }
            return Err(CvodeError::OutOfRange {
                what,
                t,
                lo: self.t_init,
                hi: self.t_init,
            });
        }
        let mut fuzz = 100.0 * f64::EPSILON * (tcur.abs() + hlast.abs());
        if hlast < 0.0 {
            fuzz = -fuzz;
        }
        let (tp, tn1) = (tcur - hlast - fuzz, tcur + fuzz);
        if !t.is_finite() || (t - tp) * (t - tn1) > 0.0 {
            let a = tcur - hlast;
            return Err(CvodeError::OutOfRange {
                what,
                t,
                lo: a.min(tcur),
                hi: a.max(tcur),
            });
        }
        Ok(true)
    }

    /// Dense output (k = 0) of the state at t inside the last step [tcur - hlast, tcur];
    /// OutOfRange otherwise. Before the first step of a segment only t = t0 is answered.
    pub fn dense_y(&mut self, t: f64, out: &mut [f64]) -> Result<()> {
        expect_len("dense_y output", self.n, out.len())?;
        if !self.dense_check("dense_y", t)? {
            out.copy_from_slice(&self.y_init);
            return Ok(());
        }
        // SAFETY: live memory block; the scratch vector has length n.
        let f = unsafe { sys::CVodeGetDky(self.mem.0, t, 0, self.scratch_y.v) };
        self.ck(FlagKind::Cvode, "CVodeGetDky", f, t)?;
        out.copy_from_slice(self.scratch_y.as_slice());
        Ok(())
    }

    /// Dense output (k = 0) of the quadratures at t inside the last step; OutOfRange otherwise.
    pub fn dense_q(&mut self, t: f64, out: &mut [f64]) -> Result<()> {
        expect_len("dense_q output", self.nq, out.len())?;
        if self.nq == 0 {
            return Ok(());
        }
        if !self.dense_check("dense_q", t)? {
            out.copy_from_slice(&self.q_init);
            return Ok(());
        }
        let Some(sq) = self.scratch_q.as_ref().map(|v| v.v) else {
            return Ok(());
        };
        // SAFETY: live memory block; the scratch vector has length nq.
        let f = unsafe { sys::CVodeGetQuadDky(self.mem.0, t, 0, sq) };
        self.ck(FlagKind::Cvode, "CVodeGetQuadDky", f, t)?;
        // SAFETY: our vector of length nq, not aliased.
        out.copy_from_slice(unsafe { nv_slice(sq, self.nq) });
        Ok(())
    }

    /// After a Root outcome: for each root function, 0 none, +1 rising, -1 falling (CVodeGetRootInfo).
    /// All zeros when the last return was not a root.
    pub fn roots_found(&mut self) -> Result<Vec<i32>> {
        let mut info = vec![0 as c_int; self.nr];
        if self.nr == 0 || !self.at_root {
            return Ok(info);
        }
        // SAFETY: live memory block; info holds nr ints.
        let f = unsafe { sys::CVodeGetRootInfo(self.mem.0, info.as_mut_ptr()) };
        self.ck(FlagKind::Cvode, "CVodeGetRootInfo", f, self.t)?;
        Ok(info)
    }

    fn get_long(
        &self,
        kind: FlagKind,
        function: &'static str,
        getter: unsafe extern "C" fn(*mut c_void, *mut c_long) -> c_int,
    ) -> Result<i64> {
        let mut v: c_long = 0;
        // SAFETY: live memory block; the getter writes one long.
        let f = unsafe { getter(self.mem.0, &mut v) };
        self.ck(kind, function, f, self.t)?;
        Ok(v as i64)
    }

    /// Counters of the current segment (since the last (re)init).
    fn segment_stats(&self) -> Result<SolverStats> {
        use FlagKind::{Cvode as C, Ls};
        let mut s = SolverStats {
            steps: self.get_long(C, "CVodeGetNumSteps", sys::CVodeGetNumSteps)?,
            rhs_evals: self.get_long(C, "CVodeGetNumRhsEvals", sys::CVodeGetNumRhsEvals)?,
            lin_setups: self.get_long(
                C,
                "CVodeGetNumLinSolvSetups",
                sys::CVodeGetNumLinSolvSetups,
            )?,
            err_test_fails: self.get_long(
                C,
                "CVodeGetNumErrTestFails",
                sys::CVodeGetNumErrTestFails,
            )?,
            nonlin_iters: self.get_long(
                C,
                "CVodeGetNumNonlinSolvIters",
                sys::CVodeGetNumNonlinSolvIters,
            )?,
            nonlin_conv_fails: self.get_long(
                C,
                "CVodeGetNumNonlinSolvConvFails",
                sys::CVodeGetNumNonlinSolvConvFails,
            )?,
            ..SolverStats::default()
        };
        if self.nr > 0 {
            s.root_evals = self.get_long(C, "CVodeGetNumGEvals", sys::CVodeGetNumGEvals)?;
        }
        if self.nq > 0 {
            s.quad_rhs_evals =
                self.get_long(C, "CVodeGetQuadNumRhsEvals", sys::CVodeGetQuadNumRhsEvals)?;
        }
        if self.newton && self.calls > 0 {
            s.jac_evals = self.get_long(Ls, "CVodeGetNumJacEvals", sys::CVodeGetNumJacEvals)?;
            s.rhs_evals_jac =
                self.get_long(Ls, "CVodeGetNumLinRhsEvals", sys::CVodeGetNumLinRhsEvals)?;
        }
        Ok(s)
    }

    /// Counters cumulative over all segments, `reinits` the number of reinit calls.
    pub fn stats(&self) -> Result<SolverStats> {
        Ok(self.base + self.segment_stats()?)
    }

    /// SUNDIALS warnings (CV_WARNING, e.g. "t + h = t") collected since the last call, at
    /// most 100; they are never printed.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.data.errors().warnings)
    }

    /// The system the solver owns.
    pub fn system(&self) -> &S {
        // SAFETY: the user data lives as long as self; callbacks (the only other users) run only
        // inside SUNDIALS calls made with &mut self, and the error handler touches `errors` only.
        unsafe { &*ptr::addr_of!((*self.data.as_ptr()).system) }
    }

    /// The system, mutably (e.g. to change the excitation between restarts).
    pub fn system_mut(&mut self) -> &mut S {
        // SAFETY: as above, and &mut self makes it exclusive.
        unsafe { &mut *ptr::addr_of_mut!((*self.data.as_ptr()).system) }
    }
}
