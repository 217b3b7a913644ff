//! Composite cubic Bézier curves y(x) in the plane, evaluated by inverting x(t).
//!
//! Each segment has four control points; consecutive segments share their joint point. A
//! curve is a function y(x) only if x(t) is strictly increasing on every segment, which
//! [`CompositeCurve::new`] checks; evaluation then solves the cubic x(t) = x for the unique
//! t in [0, 1] by safeguarded Newton iteration (bracket always kept, so it cannot diverge),
//! started from an interpolant of t(x) between precomputed exact knots.
//!
//! Units: x and y are in the units of the control points (for the muscle curves, normalised
//! length or velocity and force over F0, see [`super::curves`]); dy/dx is y per unit of x.
//!
//! A curve owns its control points and the caches derived from them (polynomial coefficients,
//! inversion knots, end values and slopes) privately, so they always agree: the only way to get
//! a [`CompositeCurve`] is [`CompositeCurve::new`], which validates the points.

use std::fmt;

/// A point of the control polygon, `[x, y]`.
pub type Point = [f64; 2];

/// One cubic segment of a [`CompositeCurve`], stored as polynomial coefficients in t for fast
/// evaluation. Only a curve makes segments (after checking that x(t) strictly increases), so
/// its coefficients and inversion knots always match its control points.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSegment {
    // Control points P0..P3.
    points: [Point; 4],
    // x(t) = ((ax t + bx) t + cx) t + dx, likewise y.
    ax: f64,
    bx: f64,
    cx: f64,
    ay: f64,
    by: f64,
    cy: f64,
    knots: Knots,
}

/// How a curve continues beyond its first or last control point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Extension {
    /// Constant at the end point's y.
    Constant,
    /// Straight line with the slope of the adjacent control-polygon leg (C1 with the curve).
    Linear,
}

/// Why a set of control points does not make a curve y(x).
#[derive(Clone, Debug, PartialEq)]
pub struct CurveError {
    /// Name of the curve, as given to [`CompositeCurve::new`] (or the [`CurveKind`] name).
    ///
    /// [`CurveKind`]: super::curves::CurveKind
    pub curve: String,
    /// What is wrong, naming the offending points.
    pub message: String,
}

impl fmt::Display for CurveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "curve {}: {}", self.curve, self.message)
    }
}

impl std::error::Error for CurveError {}

fn fmt_point(p: &Point) -> String {
    format!("({}, {})", p[0], p[1])
}

impl CubicSegment {
    /// Control points P0..P3 (P0 and P3 on the curve, P1 and P2 setting its end tangents).
    #[inline]
    pub fn points(&self) -> &[Point; 4] {
        &self.points
    }

    fn new(p: [Point; 4]) -> Self {
        let coeffs = |i: usize| {
            let (p0, p1, p2, p3) = (p[0][i], p[1][i], p[2][i], p[3][i]);
            let c = 3.0 * (p1 - p0);
            let b = 3.0 * (p2 - 2.0 * p1 + p0);
            let a = p3 - p0 - c - b;
            (a, b, c)
        };
        let (ax, bx, cx) = coeffs(0);
        let (ay, by, cy) = coeffs(1);
        CubicSegment {
            points: p,
            ax,
            bx,
            cx,
            ay,
            by,
            cy,
            knots: Knots::EMPTY,
        }
    }

    #[inline]
    fn x(&self, t: f64) -> f64 {
        ((self.ax * t + self.bx) * t + self.cx) * t + self.points[0][0]
    }
    #[inline]
    fn dx(&self, t: f64) -> f64 {
        (3.0 * self.ax * t + 2.0 * self.bx) * t + self.cx
    }
    #[inline]
    fn y(&self, t: f64) -> f64 {
        ((self.ay * t + self.by) * t + self.cy) * t + self.points[0][1]
    }
    #[inline]
    fn dy(&self, t: f64) -> f64 {
        (3.0 * self.ay * t + 2.0 * self.by) * t + self.cy
    }

    /// Point [x(t), y(t)] and parametric derivative [dx/dt, dy/dt] at parameter t in [0, 1]
    /// (for plotting and tests; [`CompositeCurve::eval`] is the way to evaluate y(x)).
    pub fn at(&self, t: f64) -> (Point, Point) {
        ([self.x(t), self.y(t)], [self.dx(t), self.dy(t)])
    }

    /// Smallest and largest value of dx/dt on [0, 1]: the segment is invertible iff the
    /// smallest is > 0.
    fn dx_range(&self) -> (f64, f64) {
        // dx/dt is a quadratic: its extremes on [0, 1] are at the ends or at its vertex.
        let (a, b) = (self.dx(0.0), self.dx(1.0));
        let (mut lo, mut hi) = (a.min(b), a.max(b));
        if self.ax != 0.0 {
            let tv = -self.bx / (3.0 * self.ax);
            if tv > 0.0 && tv < 1.0 {
                let v = self.dx(tv);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }

    fn min_dx(&self) -> f64 {
        self.dx_range().0
    }

    /// Safeguarded Newton for x(t) = x from `t` inside the bracket [lo, hi] that holds the
    /// root: bisection whenever a step leaves the bracket, so it cannot diverge. With `k` the
    /// segment's Newton constant (|error after a step| <= k step^2), it stops as soon as that
    /// bound is below 2^-56, i.e. a fraction of an ulp of t in [0.25, 1]; with `k` infinite
    /// it iterates until the step or the bracket vanishes.
    #[inline]
    fn newton(&self, x: f64, mut t: f64, mut lo: f64, mut hi: f64, k: f64) -> f64 {
        for _ in 0..100 {
            let f = self.x(t) - x;
            if f == 0.0 {
                return t;
            }
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let step = f / self.dx(t);
            let mut tn = t - step;
            // Non-short-circuit `&`: one branch; a NaN step counts as outside and bisects.
            if !((tn > lo) & (tn < hi)) {
                tn = 0.5 * (lo + hi);
            } else if k * step * step <= NEWTON_DONE {
                return tn;
            }
            if (tn - t).abs() <= 1e-16 || hi - lo <= f64::EPSILON * 0.5 {
                return tn;
            }
            t = tn;
        }
        t
    }

    /// The parameter t in [0, 1] with x(t) = x, solved to the last bit from the chord (used
    /// once per knot when the segment is built).
    fn invert_exact(&self, x: f64) -> f64 {
        let (x0, x3) = (self.points[0][0], self.points[3][0]);
        let chord = ((x - x0) / (x3 - x0)).clamp(0.0, 1.0);
        self.newton(x, chord, 0.0, 1.0, f64::INFINITY)
    }

    /// The parameter t in [0, 1] with x(t) = x, for x inside [x(0), x(1)]: Newton from the
    /// cubic Hermite interpolant of t(x) between the two knots around x, whose exact t values
    /// bracket the root; one or two steps reach the stopping bound.
    #[inline]
    fn invert(&self, x: f64) -> f64 {
        let u = (x - self.points[0][0]) * self.knots.inv_h;
        // `as usize` saturates (NaN and negatives to 0); the comparisons then make the knot
        // interval [X_j, X_j+1] hold x exactly, whatever the rounding of u.
        let mut j = (u as usize).min(KNOTS - 1);
        let kn = &self.knots;
        if j > 0 && x < kn.x[j] {
            j -= 1;
        } else if j + 1 < KNOTS && x > kn.x[j + 1] {
            j += 1;
        }
        let (lo, hi) = (kn.t[j], kn.t[j + 1]);
        // At a knot, its exact t (at the left knot s = 0 below gives that too; at the right
        // one s may round to just below 1).
        if x == kn.x[j + 1] {
            return hi;
        }
        let s = (x - kn.x[j]) * kn.inv_w[j];
        // Hermite basis on s in [0, 1] with the end slopes dt/ds.
        let s2 = s * s;
        let s3 = s2 * s;
        let guess = (2.0 * s3 - 3.0 * s2 + 1.0) * lo
            + (s3 - 2.0 * s2 + s) * kn.m0[j]
            + (3.0 * s2 - 2.0 * s3) * hi
            + (s3 - s2) * kn.m1[j];
        // Closed bracket: at a knot the guess is its exact t (and Newton returns it at once).
        let t = if guess >= lo && guess <= hi {
            guess
        } else {
            0.5 * (lo + hi)
        };
        self.newton(x, t, lo, hi, kn.k)
    }
}

/// Knots per segment, uniform in x, for the start of the inversion.
const KNOTS: usize = 16;

/// Newton stops once its error bound k step^2 is below this (2^-56, a quarter ulp at t = 1).
const NEWTON_DONE: f64 = 1.0 / 72_057_594_037_927_936.0;

/// Exact t(x) at knots uniform in x; per knot interval j of width w_j, 1/w_j and the
/// Hermite end slopes dt/ds = w_j / x'(t) (s the position in the interval, 0 to 1); and the
/// Newton constant k = max|x''| / (2 min x') (max x' / min x')^2 of the segment, which bounds
/// the error after a Newton step by k step^2.
#[derive(Clone, Debug, PartialEq)]
struct Knots {
    x: [f64; KNOTS + 1],
    t: [f64; KNOTS + 1],
    inv_w: [f64; KNOTS],
    m0: [f64; KNOTS],
    m1: [f64; KNOTS],
    inv_h: f64,
    k: f64,
}

impl Knots {
    /// Placeholder until the segment is known to be invertible.
    const EMPTY: Knots = Knots {
        x: [0.0; KNOTS + 1],
        t: [0.0; KNOTS + 1],
        inv_w: [0.0; KNOTS],
        m0: [0.0; KNOTS],
        m1: [0.0; KNOTS],
        inv_h: 0.0,
        k: f64::INFINITY,
    };

    /// Needs the segment's x(t) strictly increasing (checked by the caller first).
    // The knot index j is a number here (the knot's position), not only an index.
    #[allow(clippy::needless_range_loop)]
    fn new(seg: &CubicSegment) -> Knots {
        let (x0, x3) = (seg.points[0][0], seg.points[3][0]);
        let h = (x3 - x0) / KNOTS as f64;
        let mut k = Knots {
            inv_h: 1.0 / h,
            ..Knots::EMPTY
        };
        let mut dtdx = [0.0; KNOTS + 1];
        for j in 0..=KNOTS {
            let (x, t) = match j {
                0 => (x0, 0.0),
                KNOTS => (x3, 1.0),
                _ => {
                    let x = x0 + j as f64 * h;
                    (x, seg.invert_exact(x))
                }
            };
            k.x[j] = x;
            k.t[j] = t;
            dtdx[j] = 1.0 / seg.dx(t);
        }
        for j in 0..KNOTS {
            let w = k.x[j + 1] - k.x[j];
            k.inv_w[j] = 1.0 / w;
            k.m0[j] = w * dtdx[j];
            k.m1[j] = w * dtdx[j + 1];
        }
        // Taylor: the error after a step is x''/(2 x') times the error before it, and that
        // error is at most (max x' / min x') times the step. x'' is linear in t: its largest
        // magnitude is at an end.
        let ddx_max = (2.0 * seg.bx)
            .abs()
            .max((6.0 * seg.ax + 2.0 * seg.bx).abs());
        let (dx_min, dx_max) = seg.dx_range();
        let r = dx_max / dx_min;
        k.k = ddx_max / (2.0 * dx_min) * (r * r);
        k
    }
}

/// A composite cubic Bézier curve y(x) with rules for continuing it beyond its ends.
///
/// Built only by [`CompositeCurve::new`], which refuses control points that do not make a
/// function y(x); the curve then keeps its points and everything derived from them private.
///
/// ```
/// use workloop::model::bezier::{CompositeCurve, Extension};
///
/// // One segment from (0, 0) to (3, 1), flat at both ends: a smooth step.
/// let c = CompositeCurve::new(
///     "step",
///     &[[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, 1.0]],
///     Extension::Constant,
///     Extension::Linear,
/// )?;
/// assert_eq!(c.name(), "step");
/// assert_eq!(c.domain(), (0.0, 3.0));
///
/// // y and dy/dx come back together, from one inversion of x(t). At the end points: the
/// // points' y, and the slope of the control polygon's end legs (here 0).
/// assert_eq!(c.eval(0.0), (0.0, 0.0));
/// assert_eq!(c.eval(3.0).0, 1.0);
/// // Here x(t) = 3t and y(t) = 3t^2 - 2t^3: at x = 1.5, y = 1/2 and dy/dx = (3/2) / 3.
/// let (y, dydx) = c.eval(1.5);
/// assert!((y - 0.5).abs() < 1e-15 && (dydx - 0.5).abs() < 1e-15);
/// // The slope agrees with a central difference of y.
/// let (x, h) = (0.7, 1e-6);
/// let fd = (c.value(x + h) - c.value(x - h)) / (2.0 * h);
/// assert!((c.eval(x).1 - fd).abs() < 1e-8);
/// // Beyond the ends: constant on the left, linear (slope of the last leg, 0) on the right.
/// assert_eq!(c.eval(-1.0), (0.0, 0.0));
/// assert_eq!(c.eval(5.0), (1.0, 0.0));
///
/// // A segment whose x(t) turns back at its end is not a function y(x): refused, naming the
/// // curve and the segment.
/// let e = CompositeCurve::new(
///     "bad",
///     &[[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [1.5, 1.0]],
///     Extension::Constant,
///     Extension::Constant,
/// )
/// .unwrap_err();
/// assert_eq!(e.curve, "bad");
/// assert!(e.message.contains("not strictly increasing on segment 0"));
/// // So is a point count other than 3n + 1.
/// let e = CompositeCurve::new(
///     "short",
///     &[[0.0, 0.0], [1.0, 1.0]],
///     Extension::Constant,
///     Extension::Constant,
/// )
/// .unwrap_err();
/// assert!(e.message.contains("3n+1"));
/// # Ok::<(), workloop::model::bezier::CurveError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CompositeCurve {
    name: String,
    segments: Vec<CubicSegment>,
    left: Extension,
    right: Extension,
    left_slope: f64,
    right_slope: f64,
    // Cached for `eval`: the domain, the end values, and each segment's end x.
    x_lo: f64,
    x_hi: f64,
    y_lo: f64,
    y_hi: f64,
    ends: Vec<f64>,
}

impl CompositeCurve {
    /// Builds the curve from 3n+1 control points (n segments sharing joints). Fails, naming
    /// the curve and the offending points, unless every segment's x(t) strictly increases.
    pub fn new(
        name: &str,
        points: &[Point],
        left: Extension,
        right: Extension,
    ) -> Result<Self, CurveError> {
        let err = |message: String| CurveError {
            curve: name.to_string(),
            message,
        };
        if points.len() < 4 || !(points.len() - 1).is_multiple_of(3) {
            return Err(err(format!(
                "needs 3n+1 control points (4, 7, 10, ...), got {}",
                points.len()
            )));
        }
        for (i, p) in points.iter().enumerate() {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(err(format!("point {} {} is not finite", i, fmt_point(p))));
            }
        }
        let mut segments = Vec::new();
        for (k, w) in points.windows(4).step_by(3).enumerate() {
            let mut seg = CubicSegment::new([w[0], w[1], w[2], w[3]]);
            // A tiny relative margin: dx/dt must be clearly positive, or the slope dy/dx
            // (and so the Jacobian) blows up at the point where it vanishes.
            let span = w[3][0] - w[0][0];
            if !(span > 0.0) || !(seg.min_dx() > 1e-9 * span) {
                return Err(err(format!(
                    "x(t) is not strictly increasing on segment {} (points {}..{}: {}, {}, {}, {}); \
                     the control points' x must make each segment a function of x, e.g. x0 < x1 <= x2 < x3",
                    k,
                    3 * k,
                    3 * k + 3,
                    fmt_point(&w[0]),
                    fmt_point(&w[1]),
                    fmt_point(&w[2]),
                    fmt_point(&w[3])
                )));
            }
            seg.knots = Knots::new(&seg);
            segments.push(seg);
        }
        let n = points.len();
        let ends = segments.iter().map(|s| s.points[3][0]).collect();
        let leg_slope = |a: &Point, b: &Point| (b[1] - a[1]) / (b[0] - a[0]);
        Ok(CompositeCurve {
            name: name.to_string(),
            segments,
            left,
            right,
            left_slope: leg_slope(&points[0], &points[1]),
            right_slope: leg_slope(&points[n - 2], &points[n - 1]),
            x_lo: points[0][0],
            x_hi: points[n - 1][0],
            y_lo: points[0][1],
            y_hi: points[n - 1][1],
            ends,
        })
    }

    /// Name of the curve (used in error messages and outputs).
    #[inline]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The segments, in order of increasing x.
    #[inline]
    pub fn segments(&self) -> &[CubicSegment] {
        &self.segments
    }

    /// How the curve continues left of its first control point.
    #[inline]
    pub fn left_extension(&self) -> Extension {
        self.left
    }

    /// How the curve continues right of its last control point.
    #[inline]
    pub fn right_extension(&self) -> Extension {
        self.right
    }

    /// Control points as given (shared joints once).
    pub fn points(&self) -> Vec<Point> {
        let mut v = vec![self.segments[0].points[0]];
        for s in &self.segments {
            v.extend_from_slice(&s.points[1..]);
        }
        v
    }

    /// x of the first and last control point.
    pub fn domain(&self) -> (f64, f64) {
        (
            self.segments[0].points[0][0],
            self.segments.last().unwrap().points[3][0],
        )
    }

    /// x of every segment end (including the outer ends): where derivatives may jump.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut v = vec![self.segments[0].points[0][0]];
        v.extend(self.segments.iter().map(|s| s.points[3][0]));
        v
    }

    /// y(x) and dy/dx at x, both from the one parameter t that solves x(t) = x (beyond the
    /// ends, from the [`Extension`]s). Inside a segment dy/dx = y'(t) / x'(t); at a joint,
    /// the segment on the left is used.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        if x < self.x_lo {
            return match self.left {
                Extension::Constant => (self.y_lo, 0.0),
                Extension::Linear => (
                    self.y_lo + self.left_slope * (x - self.x_lo),
                    self.left_slope,
                ),
            };
        }
        if x > self.x_hi {
            return match self.right {
                Extension::Constant => (self.y_hi, 0.0),
                Extension::Linear => (
                    self.y_hi + self.right_slope * (x - self.x_hi),
                    self.right_slope,
                ),
            };
        }
        // The first segment ending at or beyond x (the last one for x = x_hi).
        let mut k = 0;
        while k + 1 < self.ends.len() && x > self.ends[k] {
            k += 1;
        }
        let seg = &self.segments[k];
        let t = seg.invert(x);
        (seg.y(t), seg.dy(t) / seg.dx(t))
    }

    /// y(x) only (the first half of [`CompositeCurve::eval`]).
    #[inline]
    pub fn value(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// Points [x, y] along the curve for plotting: `per_segment` + 1 samples uniform in t on
    /// each segment (joints once), from the first control point to the last.
    pub fn trace(&self, per_segment: usize) -> Vec<Point> {
        let mut v = Vec::new();
        for (k, s) in self.segments.iter().enumerate() {
            let start = if k == 0 { 0 } else { 1 };
            for i in start..=per_segment {
                v.push(s.at(i as f64 / per_segment as f64).0);
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_is_exact() {
        let c = CompositeCurve::new(
            "line",
            &[[0.0, 0.0], [1.0, 2.0], [2.0, 4.0], [3.0, 6.0]],
            Extension::Constant,
            Extension::Linear,
        )
        .unwrap();
        for &x in &[0.0, 0.3, 1.7, 3.0] {
            let (y, s) = c.eval(x);
            assert!((y - 2.0 * x).abs() < 1e-14, "{x}: {y}");
            assert!((s - 2.0).abs() < 1e-12);
        }
        assert_eq!(c.eval(4.0), (8.0, 2.0));
        assert_eq!(c.eval(-1.0), (0.0, 0.0));
    }
}
