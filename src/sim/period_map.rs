//! The one-period map with forward sensitivities (what Newton shooting and the gradient of
//! P* are built on), and the run at given times ([`trajectory`]).
//!
//! The integrated state is the model's state plus the work W (as a state, so that it and its
//! sensitivities are under error control): z = [y, W], z' = [f(y, u), power(y)].
//!
//! Sensitivities (CVODES forward, staggered, analytic right-hand side s' = J s + df/dtheta):
//! the first n are with respect to the initial state y0 (s(0) = e_j), then, when asked, one per
//! parameter of [`gradient_params`] (s(0) = 0).
//!
//! Restarts, and what happens to the sensitivities there:
//! - at a located root t* (curve breakpoint or turn) the right-hand side is continuous (only
//!   its derivative jumps), so state and sensitivities are continuous: CVodeReInit +
//!   CVodeSensReInit with the values at t*;
//! - at every edge of u inside the cycle ([`super::excitation::SquareWave::pieces`]: the
//!   falling edge t_off = D T of the square wave; each pulse's start k/f_p and end k/f_p + w,
//!   or D T for a pulse the window cuts) the right-hand side jumps; the state is continuous,
//!   and so are the sensitivities with respect to y0 and to parameters that do not move the
//!   edge; for a parameter that moves it (D, f, f_p, w), s+ = s- + (f- - f+) dt_edge/dtheta,
//!   with the schedule's rates (dt_off/dD = T, dt_off/df = -D/f^2, d(k/f_p)/df_p = -k/f_p^2,
//!   d(k/f_p + w)/dw = 1);
//! - at the end of the cycle T = 1/f, for f: dz(T)/df = s(T) + z'(T) dT/df, dT/df = -1/f^2.
//!
//! A model whose right-hand side depends on f itself (a prescribed drive's clock runs at
//! w = 2 pi f, its velocity is f dl/dq; [`Model::depends_on_frequency`]) adds its d(rhs)/df
//! and d(power)/df to the f sensitivity's right-hand side. Its clock starts at a value that
//! does not depend on f, s_f(0) = 0 as for every parameter; its phase sensitivity grows as
//! 2 pi t, which the end-of-cycle term -z'(T)/f^2 cancels (the clock is back at its start
//! at T whatever f).

use super::excitation::{EdgeRates, SquareWave, DUTY, FREQUENCY, PULSE_PARAMS, U_MAX};
use super::roots::{integrate_segment, RootCounts, SegmentHooks, Watch, Watched};
use super::settings::Settings;
use crate::error::Error;
use crate::ffi::cvode::{Cvode, OdeSystem};
use crate::model::{Model, Param};
use crate::solver::SensOptions;
use nalgebra::{DMatrix, DMatrixViewMut, DVector};

/// The excitation's parameters of the P* gradient, after the model's own
/// ([`Model::sensitivity_params`]): they move the edges, which the period map accounts for.
/// With a pulse train, f_p and w follow ([`PULSE_PARAMS`]).
pub const EXCITATION_GRADIENT: [Param; 3] = [DUTY, U_MAX, FREQUENCY];

/// The parameters of the P* gradient of `model` under `wave`, in order: the model's
/// sensitivity parameters, then duty D, u_max and the frequency f, then with a pulse train
/// the pulse frequency f_p and width w.
pub fn gradient_params<M: Model + ?Sized>(model: &M, wave: &SquareWave) -> Vec<Param> {
    let mut v = model.sensitivity_params().to_vec();
    v.extend(EXCITATION_GRADIENT);
    if wave.pulses.is_some() {
        v.extend(PULSE_PARAMS);
    }
    v
}

/// The edge rates in the order of the excitation's gradient parameters after u_max (which
/// moves no edge): D at offset 0, f at 2, f_p at 3, w at 4 from the first excitation index.
fn edge_terms(r: &EdgeRates, pulses: bool) -> Vec<(usize, f64)> {
    let mut v = vec![(0, r.duty), (2, r.frequency)];
    if pulses {
        v.push((3, r.pulse_frequency));
        v.push((4, r.pulse_width));
    }
    v
}

/// A direct term of a parameter sensitivity's right-hand side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Direct {
    /// d(rhs)/d(theta_k), k into [`Model::sensitivity_params`].
    Param(usize),
    /// d(rhs)/du, where u = u_max only (d/du_max).
    OnPhaseU,
    /// d(rhs)/df, the model's explicit dependence on the excitation frequency
    /// ([`Model::depends_on_frequency`]).
    Frequency,
}

/// The model plus the work as a state, as CVODES sees it during shooting.
struct Augmented<'a, M: Model + ?Sized> {
    model: &'a M,
    u: f64,
    /// Inside a piece with u = u_max, for d/du_max.
    on: bool,
    n: usize,
    watch: Watch,
    /// Per parameter sensitivity: the direct rhs derivatives that enter.
    direct: Vec<Vec<Direct>>,
    jac: DMatrix<f64>,
    jac_key: Option<(f64, Vec<f64>)>,
    tmp: Vec<f64>,
}

impl<M: Model + ?Sized> Augmented<'_, M> {
    fn full_jacobian(&mut self, y: &[f64]) {
        if let Some((u, key)) = &self.jac_key {
            if *u == self.u && key.as_slice() == y {
                return;
            }
        }
        let n = self.n;
        self.jac.fill(0.0);
        {
            let mut top = self.jac.view_mut((0, 0), (n, n));
            self.model.jacobian(&y[..n], self.u, &mut top);
        }
        self.model.d_power_dy(&y[..n], self.u, &mut self.tmp[..n]);
        for j in 0..n {
            self.jac[(n, j)] = self.tmp[j];
        }
        self.jac_key = Some((self.u, y.to_vec()));
    }

    fn eval(&self, y: &[f64], u: f64, out: &mut [f64]) {
        let n = self.n;
        self.model.rhs(&y[..n], u, &mut out[..n]);
        out[n] = self.model.power(&y[..n], u);
    }
}

impl<M: Model + ?Sized> Watched for Augmented<'_, M> {
    fn watch(&self) -> &Watch {
        &self.watch
    }
    fn watch_mut(&mut self) -> &mut Watch {
        &mut self.watch
    }
}

impl<M: Model + ?Sized> OdeSystem for Augmented<'_, M> {
    fn n_states(&self) -> usize {
        self.n + 1
    }
    fn n_quadratures(&self) -> usize {
        0
    }
    fn n_roots(&self) -> usize {
        self.watch.len()
    }
    fn state_name(&self, i: usize) -> String {
        match self.model.states().get(i) {
            Some(v) => v.quantity.name.to_string(),
            None => "work".to_string(),
        }
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        self.eval(y, self.u, ydot)
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut DMatrixViewMut<'_, f64>) {
        self.full_jacobian(y);
        jac.copy_from(&self.jac);
    }
    fn quadrature_rhs(&mut self, _t: f64, _y: &[f64], _qdot: &mut [f64]) {}
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        self.watch.eval(self.model, &y[..self.n], g)
    }
    fn sens_rhs(&mut self, _t: f64, y: &[f64], is: usize, s: &[f64], sdot: &mut [f64]) {
        self.full_jacobian(y);
        let m = self.n + 1;
        for (i, sd) in sdot[..m].iter_mut().enumerate() {
            *sd = (0..m).map(|j| self.jac[(i, j)] * s[j]).sum();
        }
        if is >= self.n {
            let n = self.n;
            for k in 0..self.direct[is - n].len() {
                let term = self.direct[is - n][k];
                if term == Direct::OnPhaseU && !self.on {
                    continue;
                }
                let mut d = std::mem::take(&mut self.tmp);
                // The direct terms of the states' and of the work's (power's) right-hand side.
                d[n] = match term {
                    Direct::Param(p) => {
                        self.model.d_rhs_d_param(p, &y[..n], self.u, &mut d[..n]);
                        self.model.d_power_d_param(p, &y[..n], self.u)
                    }
                    Direct::OnPhaseU => {
                        self.model.d_rhs_d_u(&y[..n], self.u, &mut d[..n]);
                        self.model.d_power_d_u(&y[..n], self.u)
                    }
                    Direct::Frequency => {
                        self.model.d_rhs_d_frequency(&y[..n], self.u, &mut d[..n]);
                        self.model.d_power_d_frequency(&y[..n], self.u)
                    }
                };
                for i in 0..=n {
                    sdot[i] += d[i];
                }
                self.tmp = d;
            }
        }
    }
}

/// What to differentiate by, besides the initial state: the parameters of
/// [`gradient_params`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ParamSens {
    /// Model parameters (indices into [`Model::sensitivity_params`]) that move with the
    /// frequency f, so that d/df includes their derivative (the oscillator retuned to the
    /// excitation, f_d = f).
    pub follow_frequency: Vec<usize>,
}

/// The one-period map z(0) = [y0, 0] -> z(T) and its derivatives.
#[derive(Clone, Debug)]
pub struct PeriodMap {
    /// y(T).
    pub y_end: Vec<f64>,
    /// W over the period (J).
    pub work: f64,
    /// The monodromy matrix dy(T)/dy0 (n x n).
    pub dy_dy0: DMatrix<f64>,
    /// dW/dy0 (n).
    pub dw_dy0: DVector<f64>,
    /// dy(T)/dtheta (n x p) for [`gradient_params`]; empty without parameter sensitivities.
    pub dy_dtheta: DMatrix<f64>,
    /// dW/dtheta (p); empty without parameter sensitivities.
    pub dw_dtheta: DVector<f64>,
    /// Internal steps taken.
    pub steps: i64,
    /// Restarts at located roots.
    pub root_restarts: u64,
    /// Root functions set aside for lingering at zero (once per segment each).
    pub lingering_roots: u64,
    /// The first place along the period where the shortest contractile element's length
    /// ([`Model::shortest_length`]) was not positive (the length check's message), checked
    /// at the start, at every step's end and at every located root; None inside the domain.
    /// A Newton iterate may leave the domain on its way; a fixed point that does is no
    /// muscle's orbit.
    pub outside_domain: Option<String>,
}

/// The shortest element's length along a period map, checked as cycling checks it
/// ([`super::cycling::positive_length`]): the first violation is kept, rendered.
struct DomainCheck {
    k: Option<usize>,
    obs: Vec<f64>,
    first: Option<String>,
}

impl DomainCheck {
    fn new<M: Model + ?Sized>(model: &M) -> Self {
        DomainCheck {
            k: model.shortest_length(),
            obs: vec![0.0; model.observables().len()],
            first: None,
        }
    }

    /// Checks the integrator's current state (cycle 0: the period map's one period).
    fn of<M: Model + ?Sized>(&mut self, cv: &Cvode<Augmented<'_, M>>) {
        let Some(k) = self.k.filter(|_| self.first.is_none()) else {
            return;
        };
        let sys = cv.system();
        sys.model.observe(&cv.y()[..sys.n], sys.u, &mut self.obs);
        if let Err(e) = super::cycling::positive_length(sys.model, k, &self.obs, cv.t(), 0) {
            self.first = Some(e.render());
        }
    }
}

/// Integrates one smooth segment to `t_end` (a stop time), restarting at every located root
/// with the state (and sensitivities) there, and recording dense output at `times` (sorted,
/// inside the segment, `t < t_end`) into `out`; with `domain`, checking the lengths.
fn segment<M: Model + ?Sized>(
    cv: &mut Cvode<Augmented<'_, M>>,
    t_end: f64,
    settings: &Settings,
    times: &[f64],
    out: &mut Vec<Vec<f64>>,
    counts: &mut RootCounts,
    domain: Option<&mut DomainCheck>,
) -> Result<(), Error> {
    let model = cv.system().model;
    let mut hooks = MapHooks {
        times,
        next: 0,
        out,
        buf: vec![0.0; cv.n_states()],
        domain,
        period: settings.wave.period(),
    };
    integrate_segment(cv, model, settings, t_end, &mut hooks, counts)
}

/// The period map's part of a segment's integration: dense output at its times, the
/// length check, and restarts of the sensitivities with their jumps at jump roots.
struct MapHooks<'h> {
    times: &'h [f64],
    next: usize,
    out: &'h mut Vec<Vec<f64>>,
    buf: Vec<f64>,
    domain: Option<&'h mut DomainCheck>,
    period: f64,
}

impl<'a, M: Model + ?Sized> SegmentHooks<Augmented<'a, M>> for MapHooks<'_> {
    fn until(
        &mut self,
        cv: &mut Cvode<Augmented<'a, M>>,
        t: f64,
        dense: bool,
    ) -> Result<(), Error> {
        while self.next < self.times.len() && self.times[self.next] <= t {
            if dense {
                cv.dense_y(self.times[self.next], &mut self.buf)?;
                self.out.push(self.buf.clone());
            } else {
                self.out.push(cv.y().to_vec());
            }
            self.next += 1;
        }
        Ok(())
    }

    fn visit(&mut self, cv: &Cvode<Augmented<'a, M>>) {
        if let Some(d) = self.domain.as_deref_mut() {
            d.of(cv);
        }
    }

    fn restart(
        &mut self,
        cv: &mut Cvode<Augmented<'a, M>>,
        found: &[i32],
        t_root: f64,
    ) -> Result<(), Error> {
        let y = cv.y().to_vec();
        if cv.n_sens() > 0 {
            let mut s = cv.sens()?;
            jump_at_root(cv, &y, found, &mut s, self.period)?;
            cv.reinit_sens(t_root, &y, &[], &s)?;
        } else {
            cv.reinit(t_root, &y, &[])?;
        }
        Ok(())
    }

    fn failed(&self, cv: &Cvode<Augmented<'a, M>>, e: Error) -> Error {
        let sys = cv.system();
        super::cycling::failed_at(sys.model, &cv.y()[..sys.n], sys.u, e)
    }
}

/// At a located root that is one of [`Model::jump_roots`] (the right-hand side or the power
/// jumps there): s+ = s- + (z'- - z'+) dt*/dtheta for every sensitivity, dt*/dtheta =
/// -(dg/dz s)/(dg/dz z'). The two sides z'- and z'+ are the right-hand side a little before
/// and after the root along the flow (1e-10 of the period: far beyond CVODE's root
/// location, ~100 eps t, so each is on its side; near enough that the smooth part moves by
/// about 1e-10 relative); the directional derivatives of g are central differences (exact
/// for a root function linear in the state, as a sawtooth corner's is).
fn jump_at_root<M: Model + ?Sized>(
    cv: &Cvode<Augmented<'_, M>>,
    z: &[f64],
    found: &[i32],
    s: &mut [Vec<f64>],
    period: f64,
) -> Result<(), Error> {
    if cv.system().model.jump_roots().is_empty() {
        return Ok(());
    }
    let sys = cv.system();
    let (model, n, u) = (sys.model, sys.n, sys.u);
    let scales: Vec<f64> = model.states().iter().map(|v| v.scale).collect();
    let mut g = vec![0.0; model.roots().len()];
    // d g_i / d z along v, by a central difference of step 1e-6 of the states' scales.
    let mut along = |i: usize, v: &[f64]| {
        let size = (0..n).map(|j| v[j].abs() / scales[j]).fold(0.0, f64::max);
        if size == 0.0 {
            return 0.0;
        }
        let h = 1e-6 / size;
        let at = |sign: f64, g: &mut Vec<f64>| {
            let y: Vec<f64> = (0..n).map(|j| z[j] + sign * h * v[j]).collect();
            model.eval_roots(&y, g);
            g[i]
        };
        (at(1.0, &mut g) - at(-1.0, &mut g)) / (2.0 * h)
    };
    let mut zdot = vec![0.0; n + 1];
    sys.eval(z, u, &mut zdot);
    let delta = 1e-10 * period;
    let side = |sign: f64| {
        let y: Vec<f64> = (0..=n).map(|j| z[j] + sign * delta * zdot[j]).collect();
        let mut out = vec![0.0; n + 1];
        sys.eval(&y, u, &mut out);
        out
    };
    let (before, after) = (side(-1.0), side(1.0));
    for (k, &flag) in found.iter().enumerate() {
        let i = sys.watch.watched[k];
        if flag == 0 || !model.jump_roots().contains(&i) {
            continue;
        }
        let rate = along(i, &zdot);
        if rate == 0.0 {
            continue;
        }
        for sk in s.iter_mut() {
            let dt = -along(i, sk) / rate;
            if dt != 0.0 {
                for j in 0..=n {
                    sk[j] += (before[j] - after[j]) * dt;
                }
            }
        }
    }
    Ok(())
}

fn new_solver<'a, M: Model + ?Sized>(
    model: &'a M,
    settings: &Settings,
    z0: &[f64],
    params: Option<&ParamSens>,
    with_sens: bool,
    sens_err_con: bool,
) -> Result<Cvode<Augmented<'a, M>>, Error> {
    let n = model.states().len();
    let np = model.sensitivity_params().len();
    let mut direct: Vec<Vec<Direct>> = Vec::new();
    if let Some(ps) = params {
        direct.extend((0..np).map(|k| vec![Direct::Param(k)]));
        // D moves the falling edge only; u_max enters through u where u = u_max; f moves the
        // edges, and the model parameters that follow it, and the model's own dependence on
        // f (a drive's clock), enter directly; f_p and w move the pulse edges only.
        direct.push(vec![]);
        direct.push(vec![Direct::OnPhaseU]);
        let mut by_f: Vec<Direct> = ps
            .follow_frequency
            .iter()
            .map(|&k| Direct::Param(k))
            .collect();
        if model.depends_on_frequency() {
            by_f.push(Direct::Frequency);
        }
        direct.push(by_f);
        if settings.wave.pulses.is_some() {
            direct.push(vec![]);
            direct.push(vec![]);
        }
    }
    let direct_len = direct.len();
    let aug = Augmented {
        model,
        u: settings.wave.u_max,
        on: true,
        n,
        watch: Watch::new(model, settings.watched_roots(model)),
        direct,
        jac: DMatrix::zeros(n + 1, n + 1),
        jac_key: None,
        tmp: vec![0.0; n + 1],
    };
    let mut opts = settings.solver.clone();
    let w_atol = opts.quad_atol.first().copied().unwrap_or(opts.atol[0]);
    opts.atol.truncate(n);
    opts.atol.push(w_atol);
    let mut cv = Cvode::new(aug, 0.0, z0, &[], &opts)?;
    if with_sens {
        let scales: Vec<f64> = model.states().iter().map(|s| s.scale).collect();
        let mut s0 = Vec::new();
        let mut atol = Vec::new();
        for j in 0..n {
            let mut e = vec![0.0; n + 1];
            e[j] = 1.0;
            s0.push(e);
            atol.push(opts.atol.iter().map(|a| a / scales[j]).collect());
        }
        if params.is_some() {
            // Parameters are O(1) in their units (c1, c2 kg/N, c3, f_d Hz, D, u_max, f Hz, f_p
            // Hz; w s is smaller, but dz/dw is then as large as the others).
            for _ in 0..direct_len {
                s0.push(vec![0.0; n + 1]);
                atol.push(opts.atol.clone());
            }
        }
        cv.sens_init(
            &s0,
            &SensOptions {
                rtol: opts.rtol,
                atol,
                err_con: sens_err_con,
            },
        )?;
    }
    Ok(cv)
}

/// One period from y0 at t = 0 (the start of an on-phase), with the sensitivities with respect
/// to y0 and, if `params`, to [`gradient_params`], all under the error test.
pub fn period_map<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    params: Option<&ParamSens>,
) -> Result<PeriodMap, Error> {
    period_map_with(model, settings, y0, params, true)
}

/// [`period_map`], with the sensitivities in the error test (`sens_err_con`) or not (about
/// half the cost; the state and work are as accurate, the sensitivities less so, which
/// slows Newton's convergence a little but does not move its fixed point).
pub fn period_map_with<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    params: Option<&ParamSens>,
    sens_err_con: bool,
) -> Result<PeriodMap, Error> {
    let n = model.states().len();
    let wave = settings.wave;
    let pulses = wave.pulses.is_some();
    let mut z0 = y0.to_vec();
    z0.push(0.0);
    let mut cv = new_solver(model, settings, &z0, params, true, sens_err_con)?;
    let mut counts = RootCounts::default();
    let mut none = Vec::new();
    let pieces = wave.pieces(0);
    let np = model.sensitivity_params().len();
    // The first excitation parameter's sensitivity (D), then u_max, f, f_p, w.
    let i_e = n + np;
    let mut domain = DomainCheck::new(model);
    for (i, piece) in pieces.iter().enumerate() {
        segment(
            &mut cv,
            piece.t_end,
            settings,
            &[],
            &mut none,
            &mut counts,
            Some(&mut domain),
        )?;
        let Some(next) = pieces.get(i + 1) else {
            break;
        };
        // An edge: u jumps to the next piece's.
        let z_mid = cv.y().to_vec();
        let mut s = cv.sens()?;
        if params.is_some() {
            let mut f_minus = vec![0.0; n + 1];
            let mut f_plus = vec![0.0; n + 1];
            cv.system().eval(&z_mid, piece.u, &mut f_minus);
            cv.system().eval(&z_mid, next.u, &mut f_plus);
            for (off, rate) in edge_terms(&piece.rates, pulses) {
                if rate == 0.0 {
                    continue;
                }
                for k in 0..=n {
                    s[i_e + off][k] += (f_minus[k] - f_plus[k]) * rate;
                }
            }
        }
        {
            let sys = cv.system_mut();
            sys.u = next.u;
            sys.on = next.on;
            sys.jac_key = None;
        }
        cv.reinit_sens(piece.t_end, &z_mid, &[], &s)?;
    }
    let z_end = cv.y().to_vec();
    let mut s = cv.sens()?;
    if params.is_some() {
        let last = pieces.last().expect("a cycle has pieces");
        let mut f_end = vec![0.0; n + 1];
        cv.system().eval(&z_end, last.u, &mut f_end);
        // dz(T)/dtheta = s(T) + z'(T) dT/dtheta (T moves with f only).
        for (off, rate) in edge_terms(&last.rates, pulses) {
            if rate == 0.0 {
                continue;
            }
            for k in 0..=n {
                s[i_e + off][k] += f_end[k] * rate;
            }
        }
    }
    let dy_dy0 = DMatrix::from_fn(n, n, |i, j| s[j][i]);
    let dw_dy0 = DVector::from_fn(n, |j, _| s[j][n]);
    let (dy_dtheta, dw_dtheta) = if params.is_some() {
        let p = gradient_params(model, &settings.wave).len();
        (
            DMatrix::from_fn(n, p, |i, k| s[n + k][i]),
            DVector::from_fn(p, |k, _| s[n + k][n]),
        )
    } else {
        (DMatrix::zeros(n, 0), DVector::zeros(0))
    };
    Ok(PeriodMap {
        y_end: z_end[..n].to_vec(),
        work: z_end[n],
        dy_dy0,
        dw_dy0,
        dy_dtheta,
        dw_dtheta,
        steps: cv.stats()?.steps,
        root_restarts: counts.restarts,
        lingering_roots: counts.lingering,
        outside_domain: domain.first,
    })
}

/// The state at the given absolute times of the run from `y0` at t = 0 (cycle after cycle,
/// restarting at every edge and located root), from dense output (CVodeGetDky). `times` must
/// be sorted, >= 0. Returns one state vector (model states only) per time.
pub fn trajectory<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y0: &[f64],
    times: &[f64],
) -> Result<Vec<Vec<f64>>, Error> {
    let n = model.states().len();
    let wave = settings.wave;
    let period = wave.period();
    let mut z0 = y0.to_vec();
    z0.push(0.0);
    let mut cv = new_solver(model, settings, &z0, None, false, false)?;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(times.len());
    let mut counts = RootCounts::default();
    let t_last = times.last().copied().unwrap_or(0.0);
    let mut c = 0u32;
    while out.len() < times.len() {
        let t_on = wave.time(c, 0.0);
        let mut t_start = t_on;
        for (i, piece) in wave.pieces(c).iter().enumerate() {
            if c > 0 || i > 0 {
                let z = cv.y().to_vec();
                let sys = cv.system_mut();
                sys.u = piece.u;
                sys.on = piece.on;
                sys.jac_key = None;
                cv.reinit(t_start, &z, &[])?;
            }
            let lo = times.partition_point(|&t| t < t_start);
            let hi = times.partition_point(|&t| t < piece.t_end);
            segment(
                &mut cv,
                piece.t_end,
                settings,
                &times[lo..hi],
                &mut out,
                &mut counts,
                None,
            )?;
            t_start = piece.t_end;
        }
        c += 1;
        if t_on > t_last + period {
            break;
        }
    }
    Ok(out
        .into_iter()
        .map(|mut z| {
            z.truncate(n);
            z
        })
        .collect())
}
