//! The gradient of P* at a periodic orbit, from the one-period map's sensitivities.

use super::excitation::{FREQUENCY, PULSE_PARAMS};
use super::period_map::{gradient_params, period_map, ParamSens};
use super::settings::Settings;
use crate::error::{Error, NumericalError};
use crate::model::{Model, Param};
use nalgebra::DMatrix;

/// dP*/dtheta at a periodic orbit y* for [`gradient_params`]:
/// dy*/dtheta = (I - M)^-1 dy(T)/dtheta, dW/dtheta = dW/dy0 dy*/dtheta + dW/dtheta|_y0,
/// P* = f W / m_m (so d/df gets W / m_m more, and a parameter that moves the muscle mass
/// gets -P* (dm_m/dtheta) / m_m more).
#[derive(Clone, Debug)]
pub struct Gradient {
    /// The parameters, in the order of `d_p_star`.
    pub params: Vec<Param>,
    /// dP*/dtheta_k (W kg-1 per unit of each parameter).
    pub d_p_star: Vec<f64>,
    /// P* at y* (from the same period).
    pub p_star: f64,
}

/// The gradient of P* at the periodic orbit starting at `y_star`.
pub fn gradient<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y_star: &[f64],
    params: &ParamSens,
) -> Result<Gradient, Error> {
    let n = model.states().len();
    let pm = period_map(model, settings, y_star, Some(params))?;
    // A drive's clock (Model::clock_states) starts at its exact values whatever the
    // parameters: dy*/dtheta is solved for on the other components and is 0 on the clock.
    let clock = model.clock_states();
    let free = model.solved_states();
    let nf = free.len();
    let np = pm.dy_dtheta.ncols();
    let a = DMatrix::from_fn(nf, nf, |i, j| {
        (if i == j { 1.0 } else { 0.0 }) - pm.dy_dy0[(free[i], free[j])]
    });
    let b = DMatrix::from_fn(nf, np, |i, k| pm.dy_dtheta[(free[i], k)]);
    let dys_free = a
        .lu()
        .solve(&b)
        .ok_or(Error::Numerical(NumericalError::SingularMonodromy))?;
    let mut dys = DMatrix::<f64>::zeros(n, np);
    for (k, &i) in free.iter().enumerate() {
        dys.set_row(i, &dys_free.row(k));
    }
    let f = settings.wave.frequency;
    let mass = model.muscle_mass();
    let dw = dys.transpose() * &pm.dw_dy0 + &pm.dw_dtheta;
    let mut d: Vec<f64> = dw.iter().map(|v| f * v / mass).collect();
    let names = gradient_params(model, &settings.wave);
    let i_f = names
        .iter()
        .position(|p| *p == FREQUENCY)
        .expect("the gradient includes f");
    d[i_f] += pm.work / mass;
    if !clock.is_empty() && !model.depends_on_frequency() {
        // The clock runs at the excitation's frequency, a dependence the model does not
        // give (Model::depends_on_frequency): dP*/df is not available for it.
        d[i_f] = f64::NAN;
    }
    if settings.wave.pulses.is_some_and(|p| p.fused()) {
        // w = 1/f_p: the pulses touch and no edge moves with f_p or w, but P* is not
        // differentiable there (w cannot grow; shrinking it opens gaps): not available.
        for (k, p) in names.iter().enumerate() {
            if PULSE_PARAMS.contains(p) {
                d[k] = f64::NAN;
            }
        }
    }
    let p_star = f * pm.work / mass;
    for (k, dk) in d
        .iter_mut()
        .enumerate()
        .take(model.sensitivity_params().len())
    {
        let dm = model.d_muscle_mass_d_param(k);
        if dm != 0.0 {
            *dk -= p_star * dm / mass;
        }
    }
    Ok(Gradient {
        params: names,
        d_p_star: d,
        p_star,
    })
}
