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

use super::bezier::{CompositeCurve, CurveError, Extension, Point};
use super::physio::{ActiveForceLengthParams, PassiveForceLengthParams};

/// Which of the three curves; names match the config sections `[curves.NAME]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveKind {
    ForceVelocity,
    ActiveForceLength,
    PassiveForceLength,
}

impl CurveKind {
    pub const ALL: [CurveKind; 3] = [
        CurveKind::ForceVelocity,
        CurveKind::ActiveForceLength,
        CurveKind::PassiveForceLength,
    ];

    pub fn name(self) -> &'static str {
        match self {
            CurveKind::ForceVelocity => "force_velocity",
            CurveKind::ActiveForceLength => "active_force_length",
            CurveKind::PassiveForceLength => "passive_force_length",
        }
    }

    pub fn n_points(self) -> usize {
        match self {
            CurveKind::PassiveForceLength => 4,
            _ => 7,
        }
    }

    /// Default control points (see README, "Curves"). Force-length: the fits of the shipped
    /// data ([`DEFAULT_ACTIVE_FORCE_LENGTH`], [`DEFAULT_PASSIVE_FORCE_LENGTH`]). Force-velocity:
    /// provisional, made by hand (no data with a usable licence was found), shaped like the
    /// paper's Fig 2 and satisfying its constraints (concentric part symmetric about F = -v,
    /// C1 join, zero slope at the eccentric end).
    pub fn default_points(self) -> Vec<Point> {
        match self {
            // Concentric: P1 = (-0.4, 0.15), P2 = its mirror image (-0.15, 0.4) about F = -v;
            // isometric slope (1 - 0.4)/0.15 = 4 on both sides of the joint.
            CurveKind::ForceVelocity => vec![
                [-1.0, 0.0],
                [-0.4, 0.15],
                [-0.15, 0.4],
                [0.0, 1.0],
                [0.075, 1.3],
                [0.3, 1.5],
                [1.0, 1.5],
            ],
            CurveKind::ActiveForceLength => DEFAULT_ACTIVE_FORCE_LENGTH
                .control_points()
                .expect("the default active force-length parameters are valid"),
            CurveKind::PassiveForceLength => DEFAULT_PASSIVE_FORCE_LENGTH
                .control_points()
                .expect("the default passive force-length parameters are valid"),
        }
    }
}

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

/// Builds and validates one of the three curves from its control points.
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

/// The three curves of one muscle.
#[derive(Clone, Debug)]
pub struct MuscleCurves {
    force_velocity: CompositeCurve,
    active_force_length: CompositeCurve,
    passive_force_length: CompositeCurve,
}

impl MuscleCurves {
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
