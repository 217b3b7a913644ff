//! The three normalised muscle curves of the paper (Fig 2) as composite cubic Béziers.
//!
//! - force-velocity FV(vh): 7 points, concentric segment from (-1, 0) to the isometric joint
//!   (0, 1), eccentric segment to (1, F_max); FV = 0 below vh = -1, FV = F_max above vh = 1.
//! - active force-length FA(lh): 7 points, ascending and descending limbs joined at (1, 1);
//!   FA = 0 outside the end points (whose y must be 0).
//! - passive force-length FP(lh): 4 points from (l_start, 0); FP = 0 below, and a straight
//!   line with the slope of the last control-polygon leg above the last point.
//!
//! The structural points (the ends and joints fixed by the normalisation) are checked; the
//! other control points are free, subject to x(t) increasing on each segment.
//!
//! Quantities, all dimensionless: vh = v_m / (l0 eps0), the muscle velocity over the velocity
//! scale (shortening < 0, so vh = -1 is the maximum shortening velocity); lh = l_m / l0, the
//! muscle length over its optimal length; FV, FA and FP are forces over the isometric force F0.
//! The slopes returned by [`CompositeCurve::eval`] are dFV/dvh, dFA/dlh and dFP/dlh.

use super::bezier::{CompositeCurve, CurveError, Extension, Point};
use super::physio::{ActiveForceLengthParams, ForceVelocityParams, PassiveForceLengthParams};

/// Which of the three curves; names match the config sections `[curves.NAME]`.
///
/// ```
/// use workloop::model::curves::{build_curve, CurveKind};
///
/// let kind = CurveKind::ForceVelocity;
/// assert_eq!(kind.name(), "force_velocity");
/// let points = kind.default_points();
/// assert_eq!(points.len(), kind.n_points());
///
/// let fv = build_curve(kind, &points)?;
/// assert_eq!(fv.name(), "force_velocity");
/// // The default curve's isometric slope s and plateau F_max (DEFAULT_FORCE_VELOCITY).
/// let (s, f_max) = (4.960858012952982, 1.4482581449557488);
/// // FV = 0 at the maximum shortening velocity vh = -1, where the slope is 1/s (the
/// // reciprocal of the isometric one), and constant 0 below it ...
/// let (f, slope) = fv.eval(-1.0);
/// assert!(f == 0.0 && (slope - 1.0 / s).abs() < 1e-12);
/// assert_eq!(fv.eval(-2.0), (0.0, 0.0));
/// // ... F = F0 at the isometric point, where the slope is s (from both sides: the joint
/// // is C1) ...
/// let (f, slope) = fv.eval(0.0);
/// assert!((f - 1.0).abs() < 1e-15 && (slope - s).abs() < 1e-12);
/// assert!((fv.eval(1e-12).1 - s).abs() < 1e-9);
/// // ... and the eccentric plateau F_max from vh = 1 on.
/// assert_eq!(fv.eval(1.0).0, f_max);
/// assert_eq!(fv.eval(3.0), (f_max, 0.0));
///
/// // A structural point moved off its place is refused, naming curve and point.
/// let mut moved = points.clone();
/// moved[3] = [0.0, 0.9];
/// let e = build_curve(kind, &moved).unwrap_err();
/// assert_eq!(e.curve, "force_velocity");
/// assert!(e.message.contains("point 3"));
/// // So is the wrong number of control points.
/// assert!(build_curve(CurveKind::PassiveForceLength, &points).is_err());
/// # Ok::<(), workloop::model::bezier::CurveError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveKind {
    /// FV(vh), force-velocity: 7 control points, constant beyond both ends.
    ForceVelocity,
    /// FA(lh), active force-length: 7 control points, constant (0) beyond both ends.
    ActiveForceLength,
    /// FP(lh), passive force-length: 4 control points, 0 below, linear above.
    PassiveForceLength,
}

impl CurveKind {
    /// The three curves, in the order of the config and the outputs.
    pub const ALL: [CurveKind; 3] = [
        CurveKind::ForceVelocity,
        CurveKind::ActiveForceLength,
        CurveKind::PassiveForceLength,
    ];

    /// The curve's name: its config section `[curves.NAME]`, and the name of the built curve.
    pub fn name(self) -> &'static str {
        match self {
            CurveKind::ForceVelocity => "force_velocity",
            CurveKind::ActiveForceLength => "active_force_length",
            CurveKind::PassiveForceLength => "passive_force_length",
        }
    }

    /// How many control points the curve takes (3 per segment, plus 1).
    pub fn n_points(self) -> usize {
        match self {
            CurveKind::PassiveForceLength => 4,
            _ => 7,
        }
    }

    /// Default control points (see README, "Curves"). Force-length: the fits of the shipped
    /// data ([`DEFAULT_ACTIVE_FORCE_LENGTH`], [`DEFAULT_PASSIVE_FORCE_LENGTH`]). Force-velocity:
    /// the fit of points on published relations ([`DEFAULT_FORCE_VELOCITY`]; no data with a
    /// usable licence was found).
    pub fn default_points(self) -> Vec<Point> {
        match self {
            CurveKind::ForceVelocity => DEFAULT_FORCE_VELOCITY
                .control_points()
                .expect("the default force-velocity parameters are valid"),
            CurveKind::ActiveForceLength => DEFAULT_ACTIVE_FORCE_LENGTH
                .control_points()
                .expect("the default active force-length parameters are valid"),
            CurveKind::PassiveForceLength => DEFAULT_PASSIVE_FORCE_LENGTH
                .control_points()
                .expect("the default passive force-length parameters are valid"),
        }
    }
}

/// The default force-velocity curve: `workloop fit --curve force-velocity
/// data/force_velocity_hill_katz_relation.csv` (seed 1), r^2 = 0.999993 on 61 points of
/// Hill's (1938) hyperbola with a/F0 = 0.25 (shortening) and an eccentric hyperbola to the
/// plateau 1.5 F0 (Katz 1939) joined C1 (lengthening): relations, not data
/// (`scripts/fv-relation`). tests/fv_relation.rs re-runs the fit. A physiological parameter
/// not given in a config (`--set curves.force_velocity.f_max=1.6` alone) takes its value from
/// here.
pub const DEFAULT_FORCE_VELOCITY: ForceVelocityParams = ForceVelocityParams {
    slope_isometric: 4.960858012952982,
    curvature: 0.7664197135454698,
    f_max: 1.4482581449557488,
    eccentric_shape: [0.628961325763915, 0.0880889808785782],
};

/// The default active force-length curve: `workloop fit --curve active-force-length
/// data/active_force_length_tomalka_2017.csv` (seed 1), r^2 = 0.9829 on 24 points (rat EDL
/// skinned fibres, Tomalka et al. 2017, Fig 2). tests/curve_fit.rs re-runs the fit.
pub const DEFAULT_ACTIVE_FORCE_LENGTH: ActiveForceLengthParams = ActiveForceLengthParams {
    l_min: 0.504777196771825,
    l_max: 1.7453419013187206,
    ascending_shape: [0.01, 0.6053493706164623],
    descending_shape: [0.17307837004898152, 0.3691426376258179],
};

/// The default passive force-length curve: `workloop fit --curve passive-force-length
/// data/passive_force_length_stephenson_williams_1982.csv` (seed 1), r^2 = 0.9784 on 27
/// points (rat skinned fibres, Stephenson & Williams 1982, Fig 7).
pub const DEFAULT_PASSIVE_FORCE_LENGTH: PassiveForceLengthParams = PassiveForceLengthParams {
    l_start: 1.1513189867203388,
    l_end: 1.5593666371260386,
    f_end: 0.3703741300463278,
    stiffness: 1.84401856627767,
    shape: [0.6916307239401748, 0.01],
};

/// The default curve's parameters.
impl Default for ForceVelocityParams {
    fn default() -> Self {
        DEFAULT_FORCE_VELOCITY
    }
}

/// The default curve's parameters.
impl Default for ActiveForceLengthParams {
    fn default() -> Self {
        DEFAULT_ACTIVE_FORCE_LENGTH
    }
}

/// The default curve's parameters.
impl Default for PassiveForceLengthParams {
    fn default() -> Self {
        DEFAULT_PASSIVE_FORCE_LENGTH
    }
}

fn check_point(
    kind: CurveKind,
    points: &[Point],
    index: usize,
    want_x: Option<f64>,
    want_y: Option<f64>,
    why: &str,
) -> Result<(), CurveError> {
    let p = points[index];
    let bad_x = want_x.is_some_and(|x| p[0] != x);
    let bad_y = want_y.is_some_and(|y| p[1] != y);
    if bad_x || bad_y {
        let want = match (want_x, want_y) {
            (Some(x), Some(y)) => format!("({x}, {y})"),
            (Some(x), None) => format!("x = {x}"),
            (None, Some(y)) => format!("y = {y}"),
            (None, None) => unreachable!(),
        };
        return Err(CurveError {
            curve: kind.name().to_string(),
            message: format!(
                "point {index} is ({}, {}) but must be {want} ({why})",
                p[0], p[1]
            ),
        });
    }
    Ok(())
}

/// Builds and validates one of the three curves from its control points: the point count of
/// [`CurveKind::n_points`], x(t) increasing on every segment ([`CompositeCurve::new`]), and
/// the structural points in place. The ends continue as described at [`CurveKind`]. See the
/// example there.
pub fn build_curve(kind: CurveKind, points: &[Point]) -> Result<CompositeCurve, CurveError> {
    if points.len() != kind.n_points() {
        return Err(CurveError {
            curve: kind.name().to_string(),
            message: format!(
                "needs {} control points, got {}",
                kind.n_points(),
                points.len()
            ),
        });
    }
    let (left, right) = match kind {
        CurveKind::ForceVelocity => (Extension::Constant, Extension::Constant),
        CurveKind::ActiveForceLength => (Extension::Constant, Extension::Constant),
        CurveKind::PassiveForceLength => (Extension::Constant, Extension::Linear),
    };
    // Structural checks come after the monotonicity test so that a NaN is reported as such.
    let curve = CompositeCurve::new(kind.name(), points, left, right)?;
    match kind {
        CurveKind::ForceVelocity => {
            check_point(
                kind,
                points,
                0,
                Some(-1.0),
                Some(0.0),
                "zero force at vh = -1",
            )?;
            check_point(
                kind,
                points,
                3,
                Some(0.0),
                Some(1.0),
                "isometric: F = F0 at vh = 0",
            )?;
            check_point(kind, points, 6, Some(1.0), None, "eccentric end at vh = 1")?;
        }
        CurveKind::ActiveForceLength => {
            check_point(kind, points, 0, None, Some(0.0), "FA = 0 outside the curve")?;
            check_point(
                kind,
                points,
                3,
                Some(1.0),
                Some(1.0),
                "optimum: F = F0 at l = l0",
            )?;
            check_point(kind, points, 6, None, Some(0.0), "FA = 0 outside the curve")?;
        }
        CurveKind::PassiveForceLength => {
            check_point(kind, points, 0, None, Some(0.0), "FP = 0 below its start")?;
        }
    }
    Ok(curve)
}

/// The three curves of one muscle, each validated by [`build_curve`].
///
/// ```
/// use workloop::model::curves::{CurveKind, MuscleCurves};
///
/// let curves = MuscleCurves::default();
/// assert_eq!(curves.get(CurveKind::ActiveForceLength), curves.active_force_length());
///
/// // Active force-length: F = F0 at the optimal length, where it is flat ...
/// let (fa, dfa) = curves.active_force_length().eval(1.0);
/// assert!((fa - 1.0).abs() < 1e-15 && dfa.abs() < 1e-12);
/// // ... and no active force outside the curve.
/// let (lo, hi) = curves.active_force_length().domain();
/// assert_eq!(curves.active_force_length().eval(lo - 0.1), (0.0, 0.0));
/// assert_eq!(curves.active_force_length().eval(hi + 0.1), (0.0, 0.0));
///
/// // Passive force-length: 0 below its start, then the slope of its last leg for ever.
/// let fp = curves.passive_force_length();
/// let (l_start, l_end) = fp.domain();
/// assert_eq!(fp.eval(l_start - 0.1), (0.0, 0.0));
/// let (f_end, stiffness) = fp.eval(l_end);
/// let (f, s) = fp.eval(l_end + 0.5);
/// assert!((f - (f_end + 0.5 * stiffness)).abs() < 1e-12 && (s - stiffness).abs() < 1e-9);
///
/// // Points that fail validation: no curves, and the error names the bad curve.
/// let mut fa_points = CurveKind::ActiveForceLength.default_points();
/// fa_points[6][1] = 0.1;
/// let e = MuscleCurves::new(
///     &CurveKind::ForceVelocity.default_points(),
///     &fa_points,
///     &CurveKind::PassiveForceLength.default_points(),
/// )
/// .unwrap_err();
/// assert_eq!(e.curve, "active_force_length");
/// ```
///
/// The fields are private, so a curve cannot be swapped for an unchecked one:
///
/// ```compile_fail
/// # use workloop::model::curves::MuscleCurves;
/// let mut curves = MuscleCurves::default();
/// curves.force_velocity = curves.passive_force_length().clone();
/// ```
#[derive(Clone, Debug)]
pub struct MuscleCurves {
    force_velocity: CompositeCurve,
    active_force_length: CompositeCurve,
    passive_force_length: CompositeCurve,
}

impl MuscleCurves {
    /// Builds the three curves from their control points (force-velocity, active and passive
    /// force-length), failing on the first that [`build_curve`] refuses.
    pub fn new(fv: &[Point], fa: &[Point], fp: &[Point]) -> Result<Self, CurveError> {
        Ok(MuscleCurves {
            force_velocity: build_curve(CurveKind::ForceVelocity, fv)?,
            active_force_length: build_curve(CurveKind::ActiveForceLength, fa)?,
            passive_force_length: build_curve(CurveKind::PassiveForceLength, fp)?,
        })
    }

    /// FV(vh), the force-velocity curve.
    #[inline]
    pub fn force_velocity(&self) -> &CompositeCurve {
        &self.force_velocity
    }

    /// FA(lh), the active force-length curve.
    #[inline]
    pub fn active_force_length(&self) -> &CompositeCurve {
        &self.active_force_length
    }

    /// FP(lh), the passive force-length curve.
    #[inline]
    pub fn passive_force_length(&self) -> &CompositeCurve {
        &self.passive_force_length
    }

    /// The distinct lengths lh where the active or the passive curve breaks (the active
    /// curve's first), each with the name of the first curve that breaks there: one root
    /// function per length, however many curves break at it.
    pub fn length_breakpoints(&self) -> Vec<(f64, &str)> {
        let mut out: Vec<(f64, &str)> = Vec::new();
        for curve in [&self.active_force_length, &self.passive_force_length] {
            for b in curve.breakpoints() {
                if !out.iter().any(|(c, _)| *c == b) {
                    out.push((b, curve.name()));
                }
            }
        }
        out
    }

    /// The curve of the given kind.
    pub fn get(&self, kind: CurveKind) -> &CompositeCurve {
        match kind {
            CurveKind::ForceVelocity => &self.force_velocity,
            CurveKind::ActiveForceLength => &self.active_force_length,
            CurveKind::PassiveForceLength => &self.passive_force_length,
        }
    }
}

impl Default for MuscleCurves {
    fn default() -> Self {
        MuscleCurves::new(
            &CurveKind::ForceVelocity.default_points(),
            &CurveKind::ActiveForceLength.default_points(),
            &CurveKind::PassiveForceLength.default_points(),
        )
        .expect("default curves are valid")
    }
}
