//! The muscle-tendon unit under a prescribed length (formulation "prescribed_mtu"): the
//! lab's work loop of `prescribed_length` applied to the unit of `series_elastic`, the root
//! model's fibre in series with a tendon. The drive (waveform, clock, turns) is
//! [`Drive`]; the tendon and the fibre's damped equilibrium with it are
//! [`Tendon`]. Nothing of either is repeated here: this file composes them.
//!
//! # Geometry
//!
//! The drive prescribes l(t) = l0 lh(q) as in `prescribed_length` (sine, sawtooth, table;
//! q = f t + phi), and the MTU spans the tendon's slack length more:
//!
//! ```text
//! l_mtu = l_s + l0 lh(q),   v_mtu = l0 f dlh/dq
//! ```
//!
//! so that with a rigid tendon the fibre length is l0 lh(q), `prescribed_length`'s, for
//! every slack ratio (as `series_elastic` moves the wall out by l_s so that its stiff limit
//! is the root model).
//!
//! # Equations
//!
//! State y = [a, l_m, c, s] (activation, fibre length, the drive's clock):
//!
//! ```text
//! da/dt   = (u - a (beta + u (1 - beta))) / tau_act
//! dl_m/dt = v_m = l0 eps0 vh, vh the root of
//!           a FA FV(vh) + FP + beta_T vh = fT(lt) + beta_T v_mtu/(l0 eps0),  lt = (l_mtu - l_m)/l_s
//! dc/dt, ds/dt: the drive's clock at w = 2 pi f
//! F = F0 (fT(lt) + beta_T (v_mtu - v_m)/(l0 eps0))         (the one force in series)
//! dW/dt = -F v_mtu                                           (power delivered by the unit)
//! ```
//!
//! The turns are the MTU's (the drive's: vh_mtu = 0, or the sawtooth's corners, where v_mtu
//! and with it the fibre velocity jump: [`Model::jump_roots`]). The Jacobian and the
//! derivatives by L, X and f are the tendon's implicit-function derivatives chained through
//! the drive's kinematics.

use super::param::Param;
use super::prescribed_length::{self as pl, muscle_parameters, Drive, Kin, Waveform};
use super::series_elastic::{self as se, fibre_roots, Equilibrium, Tendon, TendonError};
use super::system::MuscleOscillator;
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use crate::model::muscle::Muscle;
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "prescribed_mtu";

const fn keyed(p: Param, key: &'static str) -> Param {
    Param { key, ..p }
}

/// L: the mean of l(t) = l_mtu - l_s over l0.
pub const MEAN_LENGTH: Param = Param {
    long_name: "mean prescribed length L over l0 (of the MTU less the tendon slack length)",
    ..keyed(pl::MEAN_LENGTH, "model.prescribed_mtu.mean_length")
};
/// X: the amplitude over l0.
pub const AMPLITUDE: Param = keyed(pl::AMPLITUDE, "model.prescribed_mtu.amplitude");
/// phi: the length cycle's phase at the on-edge, in cycles.
pub const PHASE: Param = keyed(pl::PHASE, "model.prescribed_mtu.phase");
/// sigma: the sawtooth's shortening fraction.
pub const SHORTENING_FRACTION: Param = keyed(
    pl::SHORTENING_FRACTION,
    "model.prescribed_mtu.shortening_fraction",
);
/// l_s / l0.
pub const SLACK_RATIO: Param = keyed(se::SLACK_RATIO, "model.prescribed_mtu.slack_ratio");
/// kT.
pub const K_T: Param = keyed(se::K_T, "model.prescribed_mtu.k_t");
/// beta_T.
pub const DAMPING: Param = keyed(se::DAMPING, "model.prescribed_mtu.damping");

/// The drive's parameters, in `prescribed_length`'s order.
pub const DRIVE_PARAMS: [Param; 4] = [MEAN_LENGTH, AMPLITUDE, PHASE, SHORTENING_FRACTION];
/// The tendon's parameters, in `series_elastic`'s order.
pub const TENDON_PARAMS: [Param; 3] = [SLACK_RATIO, K_T, DAMPING];
/// The parameters of `[model.prescribed_mtu]`.
pub const PARAMS: [Param; 7] = [
    MEAN_LENGTH,
    AMPLITUDE,
    PHASE,
    SHORTENING_FRACTION,
    SLACK_RATIO,
    K_T,
    DAMPING,
];
/// The parameters of the P* gradient (sine and sawtooth), besides the excitation's.
pub const SENSITIVITY_PARAMS: [Param; 2] = [MEAN_LENGTH, AMPLITUDE];

const fn q(name: &'static str, units: &'static str, long_name: &'static str) -> Quantity {
    Quantity {
        name,
        units,
        long_name,
    }
}

/// The observables: `series_elastic`'s (power the MTU's, -F_m v_mtu), then the phase.
pub const OBSERVABLES: [Quantity; 22] = {
    let r = se::OBSERVABLES;
    [
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        q("power", "W", "power delivered by the MTU, -F_m v_mtu"),
        r[8],
        r[9],
        r[10],
        q("l_mtu", "m", "MTU length l_s + l0 lh(q)"),
        q(
            "v_mtu",
            "m s-1",
            "MTU velocity l0 f dlh/dq (shortening < 0)",
        ),
        r[13],
        r[14],
        r[15],
        r[16],
        r[17],
        r[18],
        r[19],
        r[20],
        pl::OBSERVABLES[11],
    ]
};

/// Index of `lh`, the fibre's normalised length, in [`OBSERVABLES`].
pub const LH: usize = se::LH;
/// Index of `power_ce` in [`OBSERVABLES`] (then `power_pe`, `power_tendon`, `power_damper`).
pub const POWER_CE: usize = se::POWER_CE;
/// Index of `power_tendon` in [`OBSERVABLES`].
pub const POWER_TENDON: usize = se::POWER_TENDON;

/// The MTU at one state: the drive's kinematics and the fibre's equilibrium.
struct At {
    kin: Kin,
    v_mtu: f64,
    eq: Equilibrium,
}

/// The root model's fibre and a tendon, the unit's length prescribed.
pub struct PrescribedMtu {
    muscle: Muscle,
    drive: Drive,
    tendon: Tendon,
    states: [StateVar; 4],
    roots: Vec<RootSpec>,
    lh_breaks: Vec<f64>,
    vh_breaks: Vec<f64>,
    jumps: Vec<usize>,
}

impl PrescribedMtu {
    /// The muscle of `root` (its oscillator is not used) in series with the tendon of slack
    /// length `slack_ratio` l0, stiffness `k_t` and damping `damping`, under `drive`.
    pub fn new(
        root: MuscleOscillator,
        drive: Drive,
        slack_ratio: f64,
        k_t: f64,
        damping: f64,
    ) -> Result<Self, TendonError> {
        let muscle = root.muscle;
        let tendon = Tendon::new(&muscle, slack_ratio, k_t, damping)?;
        let g = muscle.geometry;
        let sv = |quantity: Quantity, scale| StateVar { quantity, scale };
        let states = [
            sv(q("a", "1", "muscle activation"), 1.0),
            sv(q("l_m", "m", "fibre length"), g.l0),
            sv(q("c", "1", "drive clock cos 2 pi q, q = f t + phi"), 1.0),
            sv(q("s", "1", "drive clock sin 2 pi q, q = f t + phi"), 1.0),
        ];
        let (roots, lh_breaks, vh_breaks) = fibre_roots(
            &muscle,
            &format!("{} of the MTU", drive.turn_name("vh_mtu")),
        );
        let jumps = if drive.smooth_velocity() {
            vec![]
        } else {
            vec![roots.len() - 1]
        };
        Ok(PrescribedMtu {
            muscle,
            drive,
            tendon,
            states,
            roots,
            lh_breaks,
            vh_breaks,
            jumps,
        })
    }

    /// The drive.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// The tendon.
    pub fn tendon(&self) -> &Tendon {
        &self.tendon
    }

    /// The MTU's length (m) and velocity (m/s) at clock (c, s).
    pub fn mtu_length_velocity(&self, c: f64, s: f64) -> (f64, f64) {
        let k = self.drive.kin(c, s);
        let l0 = self.muscle.geometry.l0;
        (self.tendon.l_s + l0 * k.lh, l0 * k.lh_dot)
    }

    fn at(&self, y: &[f64]) -> At {
        let g = &self.muscle.geometry;
        let kin = self.drive.kin(y[2], y[3]);
        let l_mtu = self.tendon.l_s + g.l0 * kin.lh;
        let v_mtu = g.l0 * kin.lh_dot;
        let eq = self
            .tendon
            .solve(&self.muscle, y[0], y[1], l_mtu, v_mtu / g.v_scale);
        At { kin, v_mtu, eq }
    }

    /// d(vh)/dy and d(F/F0)/dy: the tendon's derivatives by (a, l_m, l_mtu, v_mtu), the
    /// clock's through l_mtu = l_s + l0 lh and v_mtu = l0 lh_dot.
    fn derivatives(&self, y: &[f64], at: &At) -> ([f64; 4], [f64; 4]) {
        let l0 = self.muscle.geometry.l0;
        let d = self.tendon.derivatives(&self.muscle, y[0], &at.eq);
        let chain = |v: [f64; 4]| {
            let by_clock = |j: usize| v[2] * l0 * at.kin.dlh[j] + v[3] * l0 * at.kin.dlh_dot[j];
            [v[0], v[1], by_clock(0), by_clock(1)]
        };
        (chain(d.dvh), chain(d.df))
    }

    /// d(l_mtu)/dtheta and d(v_mtu)/dtheta at a state, theta = L (k = 0) or X (k = 1):
    /// lh = L + X w(q), so dlh/dL = 1, dlh/dX = (lh - L)/X, d(lh_dot)/dX = lh_dot/X.
    fn d_mtu_d_param(&self, k: usize, at: &At) -> (f64, f64) {
        let l0 = self.muscle.geometry.l0;
        let d = &self.drive;
        match k {
            0 => (l0, 0.0),
            1 => (
                l0 * (at.kin.lh - d.mean_length) / d.amplitude,
                at.v_mtu / d.amplitude,
            ),
            _ => (0.0, 0.0),
        }
    }

    /// d(rhs)/dtheta and d(power)/dtheta for a parameter that moves the MTU's length and
    /// velocity by (dl, dv) at a fixed state (and moves nothing else).
    fn through_mtu(&self, y: &[f64], at: &At, dl: f64, dv: f64, out: &mut [f64]) -> f64 {
        let g = &self.muscle.geometry;
        let d = self.tendon.derivatives(&self.muscle, y[0], &at.eq);
        out[1] = g.v_scale * (d.dvh[2] * dl + d.dvh[3] * dv);
        let df = g.f0 * (d.df[2] * dl + d.df[3] * dv);
        -(df * at.v_mtu + g.f0 * at.eq.f_norm * dv)
    }
}

impl Model for PrescribedMtu {
    fn states(&self) -> &[StateVar] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        let [c, s] = self.drive.initial_clock();
        let (l_mtu, _) = self.mtu_length_velocity(c, s);
        vec![
            0.0,
            self.tendon.static_fibre_length(&self.muscle, l_mtu),
            c,
            s,
        ]
    }
    fn initial_state_description(&self) -> String {
        "a = 0, the drive's clock at phase phi, and the fibre in static equilibrium with the tendon (FP = fT) at the MTU's length then, at t = 0, the start of an on-phase".into()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let at = self.at(y);
        ydot[0] = self.muscle.activation.rate(y[0], u);
        ydot[1] = self.muscle.geometry.v_scale * at.eq.vh;
        let [dc, ds] = self.drive.clock_rhs(y[2], y[3]);
        ydot[2] = dc;
        ydot[3] = ds;
    }
    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let at = self.at(y);
        let (dvh, _) = self.derivatives(y, &at);
        jac[(0, 0)] = self.muscle.activation.d_rate_da(u);
        for (j, d) in dvh.iter().enumerate() {
            jac[(1, j)] = self.muscle.geometry.v_scale * d;
        }
        let clock = self.drive.clock_jacobian(y[2], y[3]);
        for (r, row) in clock.iter().enumerate() {
            for (k, v) in row.iter().enumerate() {
                jac[(2 + r, 2 + k)] = *v;
            }
        }
    }
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        let at = self.at(y);
        -self.muscle.geometry.f0 * at.eq.f_norm * at.v_mtu
    }
    /// power = -F0 (F/F0) v_mtu, v_mtu depending on the clock only.
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let at = self.at(y);
        let (_, df) = self.derivatives(y, &at);
        let g = &self.muscle.geometry;
        for j in 0..4 {
            out[j] = -g.f0 * df[j] * at.v_mtu;
        }
        for j in 0..2 {
            out[2 + j] -= g.f0 * at.eq.f_norm * g.l0 * at.kin.dlh_dot[j];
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
    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        let at = self.at(y);
        let mut k = 0;
        for b in &self.lh_breaks {
            g[k] = at.eq.lh - b;
            k += 1;
        }
        for b in &self.vh_breaks {
            g[k] = at.eq.vh - b;
            k += 1;
        }
        g[k] = self.drive.turn_root(y[2], y[3], at.eq.vh_mtu);
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let at = self.at(y);
        let s = &at.eq;
        let g = &self.muscle.geometry;
        let f = g.f0 * s.f_norm;
        let v_m = g.v_scale * s.vh;
        let l_mtu = self.tendon.l_s + g.l0 * at.kin.lh;
        let [ce, pe, tendon, damper] =
            self.tendon
                .element_powers(&self.muscle, y[0], s, v_m, at.v_mtu);
        let vals = [
            y[0],
            y[1],
            v_m,
            f,
            s.fa,
            s.fv,
            s.fp,
            -f * at.v_mtu,
            s.lh,
            s.vh,
            s.f_norm,
            l_mtu,
            at.v_mtu,
            l_mtu / g.l0,
            s.vh_mtu,
            self.tendon.l_s * s.lt,
            s.lt - 1.0,
            ce,
            pe,
            tendon,
            damper,
            Drive::phase_at(y[2], y[3]),
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
    /// The fibre, not the MTU of the work loop (as for `series_elastic`).
    fn shortest_length(&self) -> Option<usize> {
        Some(LH)
    }

    fn work_loop(&self) -> WorkLoopAxes {
        const AXES: WorkLoopAxes = WorkLoopAxes {
            length: super::index_of(&OBSERVABLES, "lh_mtu"),
            velocity: super::index_of(&OBSERVABLES, "vh_mtu"),
            force: super::index_of(&OBSERVABLES, "F_norm"),
        };
        AXES
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut out = muscle_parameters(&self.muscle);
        out.extend(self.drive.parameters(&DRIVE_PARAMS));
        let t = &self.tendon;
        out.extend([
            (SLACK_RATIO, t.slack_ratio),
            (K_T, t.k_t),
            (DAMPING, t.damping),
        ]);
        out
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        let mut d = self.drive.derived(&self.muscle);
        let t = &self.tendon;
        d.extend([
            (
                q("l_s", "m", "tendon slack length l_s = slack_ratio l0"),
                t.l_s,
            ),
            (
                q(
                    "tendon_strain_at_f0",
                    "1",
                    "tendon strain at F = F0, ln((1 + c3)/c1)/kT",
                ),
                t.tendon_length_at(1.0) - 1.0,
            ),
            (
                q(
                    "tendon_stiffness_at_f0",
                    "N m-1",
                    "tendon stiffness dF/dl_T at F = F0, F0 kT (1 + c3)/l_s",
                ),
                self.muscle.geometry.f0 * t.k_t * (1.0 + se::TENDON_C3) / t.l_s,
            ),
        ]);
        d
    }
    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.muscle.curve_infos()
    }
    fn clock_states(&self) -> &[usize] {
        &[2, 3]
    }
    /// The sawtooth's corners: v_mtu, the fibre velocity and the power jump there.
    fn jump_roots(&self) -> &[usize] {
        &self.jumps
    }
    fn sensitivity_params(&self) -> &[Param] {
        match self.drive.waveform {
            Waveform::Table(_) => &[],
            _ => &SENSITIVITY_PARAMS,
        }
    }
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let at = self.at(y);
        let (dl, dv) = self.d_mtu_d_param(k, &at);
        self.through_mtu(y, &at, dl, dv, out);
    }
    fn d_power_d_param(&self, k: usize, y: &[f64], _u: f64) -> f64 {
        let at = self.at(y);
        let (dl, dv) = self.d_mtu_d_param(k, &at);
        let mut scratch = [0.0; 4];
        self.through_mtu(y, &at, dl, dv, &mut scratch)
    }
    fn d_rhs_d_u(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let act = &self.muscle.activation;
        out[0] = (1.0 - y[0] * (1.0 - act.beta)) / act.tau_act;
    }
    /// The clock runs at w = 2 pi f and v_mtu = l0 f dlh/dq (sine and sawtooth; see
    /// [`Drive::defined_in_phase`] for the table).
    fn depends_on_frequency(&self) -> bool {
        self.drive.defined_in_phase()
    }
    /// At a fixed state l_mtu does not depend on f and v_mtu is proportional to it.
    fn d_rhs_d_frequency(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let at = self.at(y);
        self.through_mtu(y, &at, 0.0, at.v_mtu / self.drive.frequency, out);
        let [dc, ds] = self.drive.d_clock_rhs_d_frequency(y[2], y[3]);
        out[2] = dc;
        out[3] = ds;
    }
    fn d_power_d_frequency(&self, y: &[f64], _u: f64) -> f64 {
        let at = self.at(y);
        let mut scratch = [0.0; 4];
        self.through_mtu(y, &at, 0.0, at.v_mtu / self.drive.frequency, &mut scratch)
    }
}
