//! The lab's work loop (formulation "prescribed_length"): the root model's muscle with its
//! length prescribed instead of set by an oscillator (Josephson 1985; Askew & Marsh 1997),
//! stimulated by the same excitation (the square wave or a pulse train in its on-window).
//!
//! The model gets the excitation u but not the time, so the drive's clock is part of the
//! state: a phase pair (c, s) that is exactly (cos 2 pi q, sin 2 pi q), q = f t + phi the
//! length cycle's phase in cycles, f the excitation frequency and phi the `phase`
//! parameter (the length's phase at the stimulation on-edge t = 0). State y = [a, c, s]:
//!
//! ```text
//! da/dt = (u - a (beta + u (1 - beta))) / tau_act                   (the root model's Eq 9)
//! dc/dt = -w s + w (1 - c^2 - s^2) c,   w = 2 pi f
//! ds/dt =  w c + w (1 - c^2 - s^2) s,   (c, s)(0) = (cos 2 pi phi, sin 2 pi phi)
//! ```
//!
//! The radial term vanishes on the unit circle, so the exact solution is
//! (cos 2 pi (f t + phi), sin 2 pi (f t + phi)); it makes the circle attracting (a radial
//! error decays by exp(-4 pi) per cycle), so integration errors do not accumulate in the
//! amplitude. The phase itself is neutral: its error grows only by the solver's per-step
//! error, and the period map has a Floquet multiplier 1 along it, so Newton shooting and
//! the gradient hold (c, s) at their exact start values ([`Model::clock_states`]) and solve
//! for a only.
//!
//! The muscle length l_m = l0 lh(q) and velocity v_m = l0 f dlh/dq:
//!
//! - `sine`: lh = L + X sin 2 pi q = L + X s, v_m = l0 X w c (Josephson's sinusoid);
//! - `sawtooth`: lengthening at constant speed during the fraction 1 - sigma of the cycle,
//!   shortening during sigma (Askew & Marsh's shortening fraction): with h = (1 - sigma)/2
//!   and q taken in [-h, 1 - h), lh = L + X q / h for q < h, L + X (1 - 2 (q - h) / sigma)
//!   after (q = 0 is mid-lengthening at L, as for the sine: sigma = 1/2 is the triangle wave
//!   in phase with the sine);
//! - `table`: a periodic cubic spline (C2) through samples (t, lh) over one period, read
//!   from a CSV file ([`PeriodicSpline`]).
//!
//! The force is the root muscle's, F_m = F0 (a FA(lh) FV(vh) + FP(lh)), vh = v_m/(l0 eps0),
//! and the power delivered by the muscle is -F_m v_m (positive when shortening under force,
//! as the root model's F_m xdot). The force does not feed back on the state, so the
//! right-hand side is the activation and the clock only; P* = f W / m_m as ever.
//!
//! Root functions: lh = c at the active and passive curves' breakpoints, vh = c at the
//! force-velocity curve's (sine and table), and the turns: g = vh (sine and table), or, for
//! the sawtooth, whose velocity jumps at its corners, g = cos 2 pi q - cos 2 pi h, positive
//! while lengthening and zero exactly at the two corners (linear in (c, s)).

use super::muscle::{Muscle, MUSCLE_PARAMS};
use super::param::{Domain, Param};
use super::system::{MuscleOscillator, DERIVED as ROOT_DERIVED, OBSERVABLES as ROOT_OBSERVABLES};
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;
use std::f64::consts::PI;

/// The formulation's name.
pub const NAME: &str = "prescribed_length";

/// L: mean muscle length over l0.
pub const MEAN_LENGTH: Param = Param {
    name: "mean_length",
    symbol: "L",
    key: "model.prescribed_length.mean_length",
    units: "1",
    long_name: "mean prescribed muscle length L over l0",
    domain: Domain::Positive,
};
/// X: amplitude of the length over l0 (half the peak-to-peak excursion).
pub const AMPLITUDE: Param = Param {
    name: "amplitude",
    symbol: "X",
    key: "model.prescribed_length.amplitude",
    units: "1",
    long_name: "amplitude X of the prescribed length over l0 (half the excursion), X < L",
    domain: Domain::Positive,
};
/// phi: phase of the length cycle at the stimulation on-edge, in cycles.
pub const PHASE: Param = Param {
    name: "phase",
    symbol: "phi",
    key: "model.prescribed_length.phase",
    units: "1",
    long_name: "phase phi of the length cycle at the stimulation on-edge, in cycles (0: mid-lengthening at L)",
    domain: Domain::UnitClosed,
};
/// sigma: shortening fraction of the sawtooth.
pub const SHORTENING_FRACTION: Param = Param {
    name: "shortening_fraction",
    symbol: "sigma",
    key: "model.prescribed_length.shortening_fraction",
    units: "1",
    long_name: "fraction sigma of the cycle spent shortening (sawtooth only)",
    domain: Domain::UnitOpen,
};

/// The parameters of `[model.prescribed_length]`.
pub const PARAMS: [Param; 4] = [MEAN_LENGTH, AMPLITUDE, PHASE, SHORTENING_FRACTION];

/// The parameters the P* gradient differentiates by (sine and sawtooth): L and X, which
/// enter the power only (the state does not depend on them).
pub const SENSITIVITY_PARAMS: [Param; 2] = [MEAN_LENGTH, AMPLITUDE];

/// Defaults of [`PARAMS`], in order.
pub const DEFAULTS: [f64; 4] = [1.0, 0.1, 0.0, 0.5];

/// A periodic cubic spline of period 1 in q through (q_i, y_i), q_0 = 0 < q_1 < ... < 1: C2,
/// with the periodic end conditions (the second derivative continuous across q = 1 = 0).
/// Its error for a smooth trajectory is O(h^4) in the value and O(h^3) in the derivative.
#[derive(Clone, Debug)]
pub struct PeriodicSpline {
    q: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl PeriodicSpline {
    /// The spline through `q` (strictly increasing in [0, 1)) and `y`; None for fewer than
    /// 4 points, an unordered or out-of-range q, or non-finite values.
    pub fn new(q: Vec<f64>, y: Vec<f64>) -> Option<Self> {
        let n = q.len();
        if n < 4 || y.len() != n || q[0] < 0.0 || q[n - 1] >= 1.0 {
            return None;
        }
        if q.windows(2).any(|w| !(w[1] > w[0])) || y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let h = |i: usize| {
            if i + 1 < n {
                q[i + 1] - q[i]
            } else {
                q[0] + 1.0 - q[n - 1]
            }
        };
        // Cyclic tridiagonal system: h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1}
        // = 6 ((y_{i+1} - y_i)/h_i - (y_i - y_{i-1})/h_{i-1}), indices mod n; solved by
        // Sherman-Morrison around the Thomas algorithm.
        let (mut a, mut b, mut c, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let im = (i + n - 1) % n;
            let ip = (i + 1) % n;
            a[i] = h(im);
            b[i] = 2.0 * (h(im) + h(i));
            c[i] = h(i);
            r[i] = 6.0 * ((y[ip] - y[i]) / h(i) - (y[i] - y[im]) / h(im));
        }
        let alpha = c[n - 1]; // A[n-1][0]
        let beta = a[0]; // A[0][n-1]
        let gamma = -b[0];
        let mut bb = b.clone();
        bb[0] -= gamma;
        bb[n - 1] -= alpha * beta / gamma;
        let solve = |rhs: &[f64]| -> Vec<f64> {
            let mut cp = vec![0.0; n];
            let mut dp = vec![0.0; n];
            cp[0] = c[0] / bb[0];
            dp[0] = rhs[0] / bb[0];
            for i in 1..n {
                let den = bb[i] - a[i] * cp[i - 1];
                cp[i] = c[i] / den;
                dp[i] = (rhs[i] - a[i] * dp[i - 1]) / den;
            }
            let mut x = vec![0.0; n];
            x[n - 1] = dp[n - 1];
            for i in (0..n - 1).rev() {
                x[i] = dp[i] - cp[i] * x[i + 1];
            }
            x
        };
        let x = solve(&r);
        let mut uvec = vec![0.0; n];
        uvec[0] = gamma;
        uvec[n - 1] = alpha;
        let z = solve(&uvec);
        let fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
        let m: Vec<f64> = x.iter().zip(&z).map(|(x, z)| x - fact * z).collect();
        if m.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(PeriodicSpline { q, y, m })
    }

    /// (value, d/dq, d2/dq2) at q (any real: taken mod 1).
    pub fn eval(&self, q: f64) -> (f64, f64, f64) {
        let n = self.q.len();
        let q = q - q.floor();
        // The interval [q_i, q_{i+1}) holding q (the last one wraps to q_0 + 1).
        let i = match self.q.partition_point(|&k| k <= q) {
            0 => n - 1,
            p => p - 1,
        };
        let (x0, x1, ip) = if i + 1 < n {
            (self.q[i], self.q[i + 1], i + 1)
        } else {
            (self.q[i], self.q[0] + 1.0, 0)
        };
        // q below q_0 (> 0) belongs to the wrapping interval, one period on.
        let q = if q < x0 { q + 1.0 } else { q };
        let h = x1 - x0;
        let (a, b) = ((x1 - q) / h, (q - x0) / h);
        let (m0, m1, y0, y1) = (self.m[i], self.m[ip], self.y[i], self.y[ip]);
        let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d = (y1 - y0) / h + (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        (v, d, a * m0 + b * m1)
    }

    /// The smallest and largest sample.
    pub fn range(&self) -> (f64, f64) {
        self.y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }
}

/// The shape of the prescribed length.
#[derive(Clone, Debug)]
pub enum Waveform {
    /// lh = L + X sin 2 pi q.
    Sine,
    /// Piecewise linear, shortening during the fraction `sigma` of the cycle.
    Sawtooth {
        /// sigma in (0, 1).
        sigma: f64,
    },
    /// A periodic cubic spline of lh over q (L and X unused).
    Table(PeriodicSpline),
}

/// The drive: waveform, mean, amplitude, phase and frequency.
#[derive(Clone, Debug)]
pub struct Drive {
    /// The waveform.
    pub waveform: Waveform,
    /// L (over l0).
    pub mean_length: f64,
    /// X (over l0).
    pub amplitude: f64,
    /// phi, in cycles.
    pub phase: f64,
    /// f (Hz), the excitation's frequency.
    pub frequency: f64,
}

/// Kinematics at one state, with the derivatives by (c, s). At a fixed state lh does not
/// depend on f and lh_dot is proportional to it (dlh/dt = f dlh/dq).
#[derive(Clone, Copy, Debug)]
pub struct Kin {
    /// The normalised length lh.
    pub lh: f64,
    /// dlh/dt (1/s).
    pub lh_dot: f64,
    /// d(lh)/d(c, s).
    pub dlh: [f64; 2],
    /// d(lh_dot)/d(c, s) (1/s).
    pub dlh_dot: [f64; 2],
}

impl Drive {
    /// w = 2 pi f, the clock's angular frequency (rad/s).
    pub fn omega(&self) -> f64 {
        2.0 * PI * self.frequency
    }

    /// The clock's start (c, s) = (cos 2 pi phi, sin 2 pi phi): independent of f.
    pub fn initial_clock(&self) -> [f64; 2] {
        let p = 2.0 * PI * self.phase;
        [p.cos(), p.sin()]
    }

    /// The clock's right-hand side (dc/dt, ds/dt) at (c, s).
    pub fn clock_rhs(&self, c: f64, s: f64) -> [f64; 2] {
        let w = self.omega();
        let rad = w * (1.0 - c * c - s * s);
        [-w * s + rad * c, w * c + rad * s]
    }

    /// The clock's Jacobian d(dc/dt, ds/dt)/d(c, s), by rows.
    pub fn clock_jacobian(&self, c: f64, s: f64) -> [[f64; 2]; 2] {
        let w = self.omega();
        let rad = w * (1.0 - c * c - s * s);
        [
            [rad - 2.0 * w * c * c, -w - 2.0 * w * c * s],
            [w - 2.0 * w * c * s, rad - 2.0 * w * s * s],
        ]
    }

    /// d(dc/dt, ds/dt)/df at (c, s): the clock's right-hand side is w times a function of
    /// (c, s), so its derivative by f is that right-hand side over f.
    pub fn d_clock_rhs_d_frequency(&self, c: f64, s: f64) -> [f64; 2] {
        let r = 1.0 - c * c - s * s;
        [2.0 * PI * (-s + r * c), 2.0 * PI * (c + r * s)]
    }

    /// Whether the length cycle is defined in the phase q whatever f (sine, sawtooth), so
    /// that P* is a function of f with the rest fixed and dP*/df is the model's explicit
    /// dependence on f. A table is samples in seconds over one period of the configured f:
    /// at another f it is another trajectory (or no longer one period), so dP*/df is not
    /// defined by it (NaN).
    pub fn defined_in_phase(&self) -> bool {
        !matches!(self.waveform, Waveform::Table(_))
    }

    /// Whether the velocity is smooth between the turns (sine, table), so that the
    /// force-velocity curve's breakpoints are root functions; the sawtooth's is piecewise
    /// constant.
    pub fn smooth_velocity(&self) -> bool {
        !matches!(self.waveform, Waveform::Sawtooth { .. })
    }

    /// The turn's root function at clock (c, s) with normalised velocity `vh` of the driven
    /// length: vh itself (sine, table), or for the sawtooth, whose velocity jumps at its
    /// corners, c - r cos pi (1 - sigma) with r = |(c, s)|: positive while lengthening and
    /// zero exactly where [`Drive::kin`]'s phase atan2(s, c) is at a corner, on the unit
    /// circle or off it. (Until 2026-12-21 it was c - cos pi (1 - sigma), zero at the corner
    /// on the circle only: the clock's radius error, 1e-9 at rtol 1e-8, moved it up to 1e-9
    /// cycles from the velocity's jump, so a root the jump set off came first and its
    /// straddling step's work went unrefined, 1.7e-5 of P* in a fuzzed cycle.)
    pub fn turn_root(&self, c: f64, s: f64, vh: f64) -> f64 {
        match self.waveform {
            Waveform::Sawtooth { sigma } => c - c.hypot(s) * (PI * (1.0 - sigma)).cos(),
            _ => vh,
        }
    }

    /// What the turn's root function is, for the outputs.
    pub fn turn_name(&self, velocity: &str) -> String {
        match self.waveform {
            Waveform::Sawtooth { .. } => "sawtooth corner (turn)".into(),
            _ => format!("{velocity} = 0 (turn)"),
        }
    }

    /// The phase q in [0, 1) at clock (c, s).
    pub fn phase_at(c: f64, s: f64) -> f64 {
        let q = s.atan2(c) / (2.0 * PI);
        q - q.floor()
    }

    /// The normalised length lh and its rate (1/s) at phase state (c, s).
    pub fn kin(&self, c: f64, s: f64) -> Kin {
        let w = 2.0 * PI * self.frequency;
        let (l, x) = (self.mean_length, self.amplitude);
        match &self.waveform {
            Waveform::Sine => Kin {
                lh: l + x * s,
                lh_dot: x * w * c,
                dlh: [0.0, x],
                dlh_dot: [x * w, 0.0],
            },
            Waveform::Sawtooth { sigma } => {
                let h = 0.5 * (1.0 - sigma);
                let r2 = c * c + s * s;
                let dq = [-s / (2.0 * PI * r2), c / (2.0 * PI * r2)];
                let mut q = s.atan2(c) / (2.0 * PI);
                if q < -h {
                    q += 1.0;
                }
                let (lh, slope) = if q < h {
                    (l + x * q / h, x / h)
                } else {
                    (l + x * (1.0 - 2.0 * (q - h) / sigma), -2.0 * x / sigma)
                };
                Kin {
                    lh,
                    lh_dot: slope * self.frequency,
                    dlh: [slope * dq[0], slope * dq[1]],
                    dlh_dot: [0.0, 0.0],
                }
            }
            Waveform::Table(sp) => {
                let r2 = c * c + s * s;
                let dq = [-s / (2.0 * PI * r2), c / (2.0 * PI * r2)];
                let q = s.atan2(c) / (2.0 * PI);
                let (v, d, dd) = sp.eval(q);
                Kin {
                    lh: v,
                    lh_dot: d * self.frequency,
                    dlh: [d * dq[0], d * dq[1]],
                    dlh_dot: [dd * self.frequency * dq[0], dd * self.frequency * dq[1]],
                }
            }
        }
    }

    /// The drive's parameters with their values, as `params` = [L, X, phi, sigma] of a
    /// formulation's table: L and X for the sine and the sawtooth, sigma for the sawtooth,
    /// phi always.
    pub fn parameters(&self, params: &[Param; 4]) -> Vec<(Param, f64)> {
        let [l, x, phi, sigma] = *params;
        let mut out = Vec::new();
        match self.waveform {
            Waveform::Sine => out.extend([(l, self.mean_length), (x, self.amplitude)]),
            Waveform::Sawtooth { sigma: v } => {
                out.extend([(l, self.mean_length), (x, self.amplitude), (sigma, v)])
            }
            Waveform::Table(_) => {}
        }
        out.push((phi, self.phase));
        out
    }

    /// The root model's derived quantities of `muscle` (l0, l_tot, area, F0, mass,
    /// v_scale), then the drive's frequency and its length range.
    pub fn derived(&self, muscle: &Muscle) -> Vec<(Quantity, f64)> {
        let g = &muscle.geometry;
        let (lo, hi) = self.length_range();
        let mut out: Vec<(Quantity, f64)> = ROOT_DERIVED[..6]
            .iter()
            .copied()
            .zip([g.l0, g.l_tot, g.area, g.f0, g.mass, g.v_scale])
            .collect();
        out.extend([
            (
                Quantity {
                    name: "drive_frequency",
                    units: "Hz",
                    long_name: "frequency of the prescribed length, the excitation's f",
                },
                self.frequency,
            ),
            (
                Quantity {
                    name: "lh_min",
                    units: "1",
                    long_name: "smallest prescribed lh (table: of its samples)",
                },
                lo,
            ),
            (
                Quantity {
                    name: "lh_max",
                    units: "1",
                    long_name: "largest prescribed lh (table: of its samples)",
                },
                hi,
            ),
        ]);
        out
    }

    /// The smallest and largest lh over the cycle (for the table: of its samples).
    pub fn length_range(&self) -> (f64, f64) {
        match &self.waveform {
            Waveform::Table(sp) => sp.range(),
            _ => (
                self.mean_length - self.amplitude,
                self.mean_length + self.amplitude,
            ),
        }
    }
}

/// The muscle's parameters with their values ([`MUSCLE_PARAMS`]), for a formulation on the
/// root muscle without its oscillator.
pub fn muscle_parameters(muscle: &Muscle) -> Vec<(Param, f64)> {
    let p = &muscle.params;
    let act = &muscle.activation;
    let values = [
        p.l0,
        p.sigma0,
        p.rho,
        p.aspect_ratio,
        p.strain_rate_max,
        act.tau_act,
        act.beta,
        p.lambda,
    ];
    MUSCLE_PARAMS.into_iter().zip(values).collect()
}

/// The observables: the root model's, with the power as -F_m v_m, then the phase.
pub const OBSERVABLES: [Quantity; 12] = {
    let r = ROOT_OBSERVABLES;
    [
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        Quantity {
            name: "power",
            units: "W",
            long_name: "power delivered by the muscle, -F_m v_m",
        },
        r[8],
        r[9],
        r[10],
        Quantity {
            name: "phase_length",
            units: "1",
            long_name: "phase q of the prescribed length cycle, in cycles, in [0, 1)",
        },
    ]
};

const STATES: [StateVar; 3] = [
    StateVar {
        quantity: Quantity {
            name: "a",
            units: "1",
            long_name: "muscle activation",
        },
        scale: 1.0,
    },
    StateVar {
        quantity: Quantity {
            name: "c",
            units: "1",
            long_name: "drive clock cos 2 pi q, q = f t + phi",
        },
        scale: 1.0,
    },
    StateVar {
        quantity: Quantity {
            name: "s",
            units: "1",
            long_name: "drive clock sin 2 pi q, q = f t + phi",
        },
        scale: 1.0,
    },
];

/// The root muscle under a prescribed length.
pub struct PrescribedLength {
    muscle: Muscle,
    drive: Drive,
    roots: Vec<RootSpec>,
    lh_breaks: Vec<f64>,
    /// vh = c root functions (not for the sawtooth, whose velocity is piecewise constant).
    vh_breaks: Vec<f64>,
    /// The sawtooth's corner root, where the velocity and the power jump.
    jumps: Vec<usize>,
}

impl PrescribedLength {
    /// The muscle of `root` (its oscillator is not used) under `drive`.
    pub fn new(root: MuscleOscillator, drive: Drive) -> Self {
        let muscle = root.muscle;
        let lengths = muscle.curves.length_breakpoints();
        let lh_breaks: Vec<f64> = lengths.iter().map(|(c, _)| *c).collect();
        let mut roots: Vec<RootSpec> = lengths
            .iter()
            .map(|(c, curve)| RootSpec {
                name: format!("lh = {c} ({curve})"),
                turn: false,
            })
            .collect();
        let mut vh_breaks = Vec::new();
        if drive.smooth_velocity() {
            for c in muscle.curves.force_velocity().breakpoints() {
                if c != 0.0 {
                    vh_breaks.push(c);
                    roots.push(RootSpec {
                        name: format!("vh = {c} ({})", muscle.curves.force_velocity().name()),
                        turn: false,
                    });
                }
            }
        }
        roots.push(RootSpec {
            name: drive.turn_name("vh"),
            turn: true,
        });
        let jumps = if drive.smooth_velocity() {
            vec![]
        } else {
            vec![roots.len() - 1]
        };
        PrescribedLength {
            muscle,
            drive,
            roots,
            lh_breaks,
            vh_breaks,
            jumps,
        }
    }

    /// The drive.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// The muscle.
    pub fn muscle(&self) -> &Muscle {
        &self.muscle
    }

    /// The muscle length (m) and velocity (m/s) at phase state (c, s).
    pub fn length_velocity(&self, c: f64, s: f64) -> (f64, f64) {
        let k = self.drive.kin(c, s);
        let l0 = self.muscle.geometry.l0;
        (l0 * k.lh, l0 * k.lh_dot)
    }
}

impl Model for PrescribedLength {
    fn states(&self) -> &[StateVar] {
        &STATES
    }
    fn initial_state(&self) -> Vec<f64> {
        let [c, s] = self.drive.initial_clock();
        vec![0.0, c, s]
    }
    fn initial_state_description(&self) -> String {
        "a = 0 and the drive's clock at phase phi (c, s) = (cos 2 pi phi, sin 2 pi phi) at t = 0, the start of an on-phase".into()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        ydot[0] = self.muscle.activation.rate(y[0], u);
        let [dc, ds] = self.drive.clock_rhs(y[1], y[2]);
        ydot[1] = dc;
        ydot[2] = ds;
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        jac[(0, 0)] = self.muscle.activation.d_rate_da(u);
        let j = self.drive.clock_jacobian(y[1], y[2]);
        for (r, row) in j.iter().enumerate() {
            for (k, v) in row.iter().enumerate() {
                jac[(1 + r, 1 + k)] = *v;
            }
        }
    }
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        let (l_m, v_m) = self.length_velocity(y[1], y[2]);
        -self.muscle.force(y[0], l_m, v_m).force * v_m
    }
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let k = self.drive.kin(y[1], y[2]);
        let g = &self.muscle.geometry;
        let (l_m, v_m) = (g.l0 * k.lh, g.l0 * k.lh_dot);
        let f = self.muscle.force(y[0], l_m, v_m);
        let a = y[0];
        out[0] = -g.f0 * f.fa * f.fv * v_m;
        for j in 0..2 {
            // vh = l0 lh_dot / v_scale.
            let dvh = g.l0 * k.dlh_dot[j] / g.v_scale;
            let d_force = g.f0 * ((a * f.dfa * f.fv + f.dfp) * k.dlh[j] + a * f.fa * f.dfv * dvh);
            out[1 + j] = -(d_force * v_m + f.force * g.l0 * k.dlh_dot[j]);
        }
    }
    fn work_scale(&self) -> f64 {
        self.muscle.geometry.f0 * self.muscle.geometry.l0
    }
    fn muscle_mass(&self) -> f64 {
        self.muscle.geometry.mass
    }
    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }
    fn eval_roots(&self, y: &[f64], gout: &mut [f64]) {
        let k = self.drive.kin(y[1], y[2]);
        let g = &self.muscle.geometry;
        let vh = g.l0 * k.lh_dot / g.v_scale;
        let n = self.lh_breaks.len();
        for (i, c) in self.lh_breaks.iter().enumerate() {
            gout[i] = k.lh - c;
        }
        for (i, c) in self.vh_breaks.iter().enumerate() {
            gout[n + i] = vh - c;
        }
        let last = n + self.vh_breaks.len();
        gout[last] = self.drive.turn_root(y[1], y[2], vh);
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let (l_m, v_m) = self.length_velocity(y[1], y[2]);
        let f = self.muscle.force(y[0], l_m, v_m);
        let vals = [
            y[0],
            l_m,
            v_m,
            f.force,
            f.fa,
            f.fv,
            f.fp,
            -f.force * v_m,
            f.lh,
            f.vh,
            f.force / self.muscle.geometry.f0,
            Drive::phase_at(y[1], y[2]),
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
    fn work_loop(&self) -> WorkLoopAxes {
        const AXES: WorkLoopAxes = WorkLoopAxes {
            length: super::index_of(&OBSERVABLES, "lh"),
            velocity: super::index_of(&OBSERVABLES, "vh"),
            force: super::index_of(&OBSERVABLES, "F_norm"),
        };
        AXES
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut out = muscle_parameters(&self.muscle);
        out.extend(self.drive.parameters(&PARAMS));
        out
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        self.drive.derived(&self.muscle)
    }
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.muscle.curve_infos()
    }
    fn clock_states(&self) -> &[usize] {
        &[1, 2]
    }
    /// The sawtooth's corners: the power -F v_m jumps with the velocity.
    fn jump_roots(&self) -> &[usize] {
        &self.jumps
    }
    fn sensitivity_params(&self) -> &[Param] {
        match self.drive.waveform {
            Waveform::Table(_) => &[],
            _ => &SENSITIVITY_PARAMS,
        }
    }
    /// The right-hand side does not depend on L or X: the default zeros.
    fn d_rhs_d_param(&self, _k: usize, _y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// power = -F v_m with lh = L + X w(q), v_m = l0 X f w'(q): dlh/dL = 1; dlh/dX =
    /// (lh - L)/X, dv_m/dX = v_m/X, dvh/dX = vh/X.
    fn d_power_d_param(&self, k: usize, y: &[f64], _u: f64) -> f64 {
        let d = &self.drive;
        if matches!(d.waveform, Waveform::Table(_)) {
            return 0.0;
        }
        let (l_m, v_m) = self.length_velocity(y[1], y[2]);
        let f = self.muscle.force(y[0], l_m, v_m);
        let g = &self.muscle.geometry;
        let a = y[0];
        let d_len = g.f0 * (a * f.dfa * f.fv + f.dfp);
        match k {
            0 => -d_len * v_m,
            1 => {
                let x = d.amplitude;
                let dlh = (f.lh - d.mean_length) / x;
                let d_force = d_len * dlh + g.f0 * a * f.fa * f.dfv * f.vh / x;
                -(d_force * v_m + f.force * v_m / x)
            }
            _ => 0.0,
        }
    }
    fn d_rhs_d_u(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let act = &self.muscle.activation;
        out[0] = (1.0 - y[0] * (1.0 - act.beta)) / act.tau_act;
    }
    /// The clock runs at w = 2 pi f and v_m = l0 f dlh/dq (sine and sawtooth; see
    /// [`Drive::defined_in_phase`] for the table).
    fn depends_on_frequency(&self) -> bool {
        self.drive.defined_in_phase()
    }
    /// Only the clock's rows: the activation does not see f.
    fn d_rhs_d_frequency(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let [dc, ds] = self.drive.d_clock_rhs_d_frequency(y[1], y[2]);
        out[1] = dc;
        out[2] = ds;
    }
    /// power = -F v_m; at a fixed state lh is fixed and v_m, vh are proportional to f:
    /// d(power)/df = -(dF/dvh vh v_m + F v_m) / f.
    fn d_power_d_frequency(&self, y: &[f64], _u: f64) -> f64 {
        let (l_m, v_m) = self.length_velocity(y[1], y[2]);
        let f = self.muscle.force(y[0], l_m, v_m);
        let d_force = self.muscle.geometry.f0 * y[0] * f.fa * f.dfv * f.vh;
        -(d_force * v_m + f.force * v_m) / self.drive.frequency
    }
}
