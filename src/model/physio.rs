//! The curves from physiological parameters: control points computed so that the paper's
//! constraints hold by construction.
//!
//! - Force-velocity: the concentric segment runs from (-1, 0) to (0, 1) and is symmetric about
//!   the line F = -v. The eccentric segment leaves (0, 1) with the same slope (a C1 join) and
//!   ends at (1, F_max) with zero slope.
//! - Active force-length: two limbs with zero slope at both ends and at the optimum (1, 1).
//! - Passive force-length: zero slope at its start (l_start, 0). It ends at (l_end, f_end)
//!   with slope `stiffness`, which the linear continuation beyond l_end keeps.
//!
//! Every shape parameter is a fraction in (0, 1] of the room its control point has. A
//! fraction outside that range is rejected, so the control points' x always increase along
//! each segment.
//!
//! Units as in [`super::curves`]: vh = v_m / (l0 eps0) and lh = l_m / l0 are dimensionless,
//! forces are over F0, and slopes are force over F0 per unit of vh or lh.

use super::bezier::Point;
use serde::{Deserialize, Serialize};

/// Force-velocity parameters.
///
/// ```
/// use workloop::model::curves::{build_curve, CurveKind};
/// use workloop::model::physio::ForceVelocityParams;
///
/// let p = ForceVelocityParams {
///     slope_isometric: 4.0,
///     curvature: 0.6,
///     f_max: 1.5,
///     eccentric_shape: [0.5, 0.4],
/// };
/// let points = p.control_points().unwrap();
/// assert_eq!((points[0], points[3], points[6]), ([-1.0, 0.0], [0.0, 1.0], [1.0, 1.5]));
/// let fv = build_curve(CurveKind::ForceVelocity, &points).unwrap();
/// // The slopes at the isometric point and at vh = -1 are s and 1/s.
/// assert!((fv.eval(0.0).1 - 4.0).abs() < 1e-12);
/// assert!((fv.eval(-1.0 + 1e-12).1 - 0.25).abs() < 1e-9);
/// // Out-of-range parameters are refused before any curve is made.
/// let bad = ForceVelocityParams { f_max: 0.9, ..p };
/// assert!(bad.control_points().unwrap_err().contains("f_max"));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceVelocityParams {
    /// dFV/dvh at the isometric point vh = 0 (> 0; Hill-like curves have > 1). The slope at
    /// vh = -1 is its reciprocal, by the symmetry.
    pub slope_isometric: f64,
    /// Concentric curvature in (0, 1): 0 is the straight chord, 1 pulls both inner control
    /// points to the corner (-1/(1+s), 1/(1+s)).
    pub curvature: f64,
    /// F_max, the eccentric plateau (> 1).
    pub f_max: f64,
    /// Eccentric shape [e1, e2] in (0, 1): e1 places the first inner control point on the
    /// isometric tangent, as a fraction of the way up to the plateau (or to vh = 1); e2 places
    /// the second on the plateau, as a fraction of the way from there to vh = 1.
    pub eccentric_shape: [f64; 2],
}

/// Active force-length parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveForceLengthParams {
    /// lh where the ascending limb starts (FA = 0 below), in (0, 1).
    pub l_min: f64,
    /// lh where the descending limb ends (FA = 0 above), > 1.
    pub l_max: f64,
    /// Ascending shape [a1, a2]: the inner control points sit at fractions a1 from l_min and
    /// a2 from the optimum of the limb's width; a1 + a2 <= 1.
    pub ascending_shape: [f64; 2],
    /// Descending shape [d1, d2], likewise from the optimum and from l_max; d1 + d2 <= 1.
    pub descending_shape: [f64; 2],
}

/// Passive force-length parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassiveForceLengthParams {
    /// lh where the passive force starts (FP = 0 below), > 0.
    pub l_start: f64,
    /// lh of the last control point, > l_start.
    pub l_end: f64,
    /// FP at l_end (> 0).
    pub f_end: f64,
    /// dFP/dlh at l_end and beyond (> 0).
    pub stiffness: f64,
    /// Shape [p1, p2] in (0, 1]: p2 is the length of the last leg as a fraction of the most
    /// it can have, and p1 places the second control point between l_start and the third.
    pub shape: [f64; 2],
}

fn fraction(name: &str, v: f64, closed_at_one: bool) -> Result<(), String> {
    let ok = v.is_finite() && v > 0.0 && if closed_at_one { v <= 1.0 } else { v < 1.0 };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{name} = {}: must be in (0, {}",
            super::param::fmt_value(v),
            if closed_at_one { "1]" } else { "1)" }
        ))
    }
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "{name} = {}: must be a finite number > 0",
            super::param::fmt_value(v)
        ))
    }
}

impl ForceVelocityParams {
    /// The 7 control points of FV(vh) [vh, FV], or why a parameter is out of range.
    pub fn control_points(&self) -> Result<Vec<Point>, String> {
        positive("slope_isometric", self.slope_isometric)?;
        fraction("curvature", self.curvature, false)?;
        if !(self.f_max.is_finite() && self.f_max > 1.0) {
            return Err(format!(
                "f_max = {}: must be a finite number > 1",
                self.f_max
            ));
        }
        fraction("eccentric_shape[0]", self.eccentric_shape[0], false)?;
        fraction("eccentric_shape[1]", self.eccentric_shape[1], false)?;
        let s = self.slope_isometric;
        // P2 = (0, 1) - d (1, s) and its mirror image P1 = (-(1 - s d), d) about F = -v; x
        // increases along the segment for 0 < d (1 + s) <= 1.
        let d = self.curvature / (1.0 + s);
        let p2 = [-d, 1.0 - s * d];
        let p1 = [-p2[1], -p2[0]];
        // Eccentric: P4 on the isometric tangent, below the plateau; P5 on the plateau.
        let x4 = self.eccentric_shape[0] * ((self.f_max - 1.0) / s).min(1.0);
        let p4 = [x4, 1.0 + s * x4];
        let p5 = [x4 + self.eccentric_shape[1] * (1.0 - x4), self.f_max];
        Ok(vec![
            [-1.0, 0.0],
            p1,
            p2,
            [0.0, 1.0],
            p4,
            p5,
            [1.0, self.f_max],
        ])
    }
}

impl ActiveForceLengthParams {
    /// The 7 control points of FA(lh) [lh, FA], or why a parameter is out of range.
    pub fn control_points(&self) -> Result<Vec<Point>, String> {
        if !(self.l_min.is_finite() && self.l_min > 0.0 && self.l_min < 1.0) {
            return Err(format!("l_min = {}: must be in (0, 1)", self.l_min));
        }
        if !(self.l_max.is_finite() && self.l_max > 1.0) {
            return Err(format!(
                "l_max = {}: must be a finite number > 1",
                self.l_max
            ));
        }
        for (name, sh) in [
            ("ascending_shape", self.ascending_shape),
            ("descending_shape", self.descending_shape),
        ] {
            fraction(&format!("{name}[0]"), sh[0], true)?;
            fraction(&format!("{name}[1]"), sh[1], true)?;
            if sh[0] + sh[1] > 1.0 {
                return Err(format!(
                    "{name} = [{}, {}]: the fractions must add up to at most 1",
                    sh[0], sh[1]
                ));
            }
        }
        let (wa, wd) = (1.0 - self.l_min, self.l_max - 1.0);
        let [a1, a2] = self.ascending_shape;
        let [d1, d2] = self.descending_shape;
        Ok(vec![
            [self.l_min, 0.0],
            [self.l_min + a1 * wa, 0.0],
            [1.0 - a2 * wa, 1.0],
            [1.0, 1.0],
            [1.0 + d1 * wd, 1.0],
            [self.l_max - d2 * wd, 0.0],
            [self.l_max, 0.0],
        ])
    }
}

impl PassiveForceLengthParams {
    /// The 4 control points of FP(lh) [lh, FP], or why a parameter is out of range.
    pub fn control_points(&self) -> Result<Vec<Point>, String> {
        positive("l_start", self.l_start)?;
        if !(self.l_end.is_finite() && self.l_end > self.l_start) {
            return Err(format!(
                "l_end = {}: must be > l_start = {}",
                self.l_end, self.l_start
            ));
        }
        positive("f_end", self.f_end)?;
        positive("stiffness", self.stiffness)?;
        fraction("shape[0]", self.shape[0], true)?;
        fraction("shape[1]", self.shape[1], false)?;
        // The last leg has slope `stiffness` and stays above FP = 0 and right of l_start.
        let room = (self.f_end / self.stiffness).min(self.l_end - self.l_start);
        let h = self.shape[1] * room;
        let p2 = [self.l_end - h, self.f_end - self.stiffness * h];
        let p1 = [self.l_start + self.shape[0] * (p2[0] - self.l_start), 0.0];
        Ok(vec![[self.l_start, 0.0], p1, p2, [self.l_end, self.f_end]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::curves::{build_curve, CurveKind};

    #[test]
    fn examples_build_valid_curves() {
        let fv = ForceVelocityParams {
            slope_isometric: 4.0,
            curvature: 0.6,
            f_max: 1.5,
            eccentric_shape: [0.5, 0.4],
        };
        build_curve(CurveKind::ForceVelocity, &fv.control_points().unwrap()).unwrap();
        let fa = ActiveForceLengthParams {
            l_min: 0.44,
            l_max: 1.8,
            ascending_shape: [0.4, 0.4],
            descending_shape: [0.4, 0.4],
        };
        build_curve(CurveKind::ActiveForceLength, &fa.control_points().unwrap()).unwrap();
        let fp = PassiveForceLengthParams {
            l_start: 0.7,
            l_end: 1.65,
            f_end: 1.0,
            stiffness: 3.0,
            shape: [0.5, 0.5],
        };
        build_curve(CurveKind::PassiveForceLength, &fp.control_points().unwrap()).unwrap();
    }
}
