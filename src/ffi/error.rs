//! Typed errors for the SUNDIALS layer, and the one place where return codes become errors.

use std::ffi::{c_char, c_int, c_long, c_void, CStr};

use super::sys;

/// Everything that can go wrong in [`super::cvode::Cvode`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CvodeError {
    /// A SUNDIALS function returned a negative flag.
    #[error("{function} failed with {flag_name} ({flag}) at t = {t:.6e}: {message}")]
    Flag {
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return code.
        flag: i32,
        /// The return code's name (e.g. "CV_TOO_MUCH_WORK").
        flag_name: String,
        /// The integrator's time when it failed.
        t: f64,
        /// The message SUNDIALS passed to the error handler for this failure.
        message: String,
    },
    /// A SUNDIALS function failed after the right-hand side returned a value that is not a
    /// number or infinite: the integrator tried a state outside the model's domain (a
    /// length at zero, say), where no step size helps.
    #[error("{function} failed with {flag_name} ({flag}) at t = {t:.6e}: the right-hand side was not finite ({component} rate = {value}) at a state tried at t = {at:.6e}, outside the model's domain")]
    NonFiniteRhs {
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return code.
        flag: i32,
        /// The return code's name.
        flag_name: String,
        /// The integrator's time when it failed.
        t: f64,
        /// The state component whose rate was not finite (its name).
        component: String,
        /// That rate.
        value: f64,
        /// The time of the evaluation.
        at: f64,
    },
    /// A user callback (rhs, jacobian, quadrature rhs, roots) panicked; the panic was caught.
    #[error("the {callback} callback panicked at t = {t:.6e}: {message}")]
    CallbackPanic {
        /// Which callback.
        callback: &'static str,
        /// The time it was called at.
        t: f64,
        /// The panic's message.
        message: String,
    },
    /// A SUNDIALS constructor returned NULL.
    #[error("{what} returned NULL (out of memory or invalid arguments)")]
    Alloc {
        /// The constructor.
        what: &'static str,
    },
    /// A slice had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which slice (or dimension).
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// Dense output requested outside the last internal step.
    #[error("{what} at t = {t:.6e} is outside the last step [{lo:.6e}, {hi:.6e}]")]
    OutOfRange {
        /// Which output (e.g. "dense_y").
        what: &'static str,
        /// The time requested.
        t: f64,
        /// Start of the last step.
        lo: f64,
        /// End of the last step.
        hi: f64,
    },
}

/// Which family of return codes a function uses: the names overlap numerically
/// (CV_TOO_MUCH_WORK and CVLS_MEM_NULL are both -1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FlagKind {
    /// CV_* codes (cvodes.h).
    Cvode,
    /// CVLS_* codes (cvodes_ls.h).
    Ls,
    /// Generic SUNDIALS codes (SUNContext, N_Vector, SUNMatrix...): no name table.
    Generic,
}

/// A panic caught in a trampoline, waiting to be reported by the next return-code check.
#[derive(Debug, Clone)]
pub(crate) struct PanicRecord {
    pub callback: &'static str,
    pub t: f64,
    pub message: String,
}

/// A right-hand side evaluation that returned a value that is not finite, kept until the
/// next successful step: the cause, should the step fail.
#[derive(Debug, Clone)]
pub(crate) struct NonFiniteRecord {
    /// The state component's name ([`super::cvode::OdeSystem::state_name`]).
    pub component: String,
    pub value: f64,
    pub t: f64,
}

/// Written by the trampolines and the SUNDIALS error handler, read by [`check`].
#[derive(Debug, Default)]
pub(crate) struct ErrorState {
    pub panic: Option<PanicRecord>,
    /// The first non-finite right-hand side since the last successful step.
    pub nonfinite: Option<NonFiniteRecord>,
    /// Last error message from the error handler (not yet attached to an error).
    pub message: Option<String>,
    /// CV_WARNING messages (e.g. "t + h = t"), capped at [`MAX_WARNINGS`].
    pub warnings: Vec<String>,
}

pub(crate) const MAX_WARNINGS: usize = 100;

extern "C" {
    // CVodeGetReturnFlagName/CVodeGetLinReturnFlagName return malloc'd strings (6.4 docs):
    // they must go back to the C allocator.
    fn free(ptr: *mut c_void);
}

/// Name of a flag, e.g. "CV_TOO_MUCH_WORK".
fn flag_name(kind: FlagKind, flag: c_int) -> String {
    let raw: *mut c_char = match kind {
        // SAFETY: plain lookups; they allocate and return a NUL-terminated string (or NULL).
        FlagKind::Cvode => unsafe { sys::CVodeGetReturnFlagName(flag as c_long) },
        FlagKind::Ls => unsafe { sys::CVodeGetLinReturnFlagName(flag as c_long) },
        FlagKind::Generic => return format!("SUNDIALS_ERROR_{}", flag.unsigned_abs()),
    };
    if raw.is_null() {
        return "UNKNOWN".to_string();
    }
    // SAFETY: `raw` is a valid C string owned by us; copied before it is freed, freed once.
    unsafe {
        let name = CStr::from_ptr(raw).to_string_lossy().into_owned();
        free(raw.cast());
        name
    }
}

/// The one helper that turns a SUNDIALS return code into a result.
///
/// A panic caught in a callback wins over the flag it caused (CV_RHSFUNC_FAIL and friends say
/// less than the panic message). Negative flags are errors, carrying the message the error
/// handler stored; non-negative flags (CV_SUCCESS, CV_TSTOP_RETURN, CV_ROOT_RETURN) are returned.
#[inline]
pub(crate) fn check(
    kind: FlagKind,
    function: &'static str,
    flag: c_int,
    t: f64,
    state: &mut ErrorState,
) -> Result<c_int, CvodeError> {
    // The common case, inlined at every call: success and nothing stored by a callback.
    if flag >= 0 && state.panic.is_none() && state.message.is_none() {
        return Ok(flag);
    }
    check_stored(kind, function, flag, t, state)
}

#[cold]
fn check_stored(
    kind: FlagKind,
    function: &'static str,
    flag: c_int,
    t: f64,
    state: &mut ErrorState,
) -> Result<c_int, CvodeError> {
    let message = state.message.take();
    if let Some(p) = state.panic.take() {
        return Err(CvodeError::CallbackPanic {
            callback: p.callback,
            t: p.t,
            message: p.message,
        });
    }
    if flag >= 0 {
        return Ok(flag);
    }
    if let Some(r) = state.nonfinite.take() {
        return Err(CvodeError::NonFiniteRhs {
            function,
            flag,
            flag_name: flag_name(kind, flag),
            t,
            component: r.component,
            value: r.value,
            at: r.t,
        });
    }
    Err(CvodeError::Flag {
        function,
        flag,
        flag_name: flag_name(kind, flag),
        t,
        message: message.unwrap_or_else(|| "(no message from SUNDIALS)".to_string()),
    })
}
