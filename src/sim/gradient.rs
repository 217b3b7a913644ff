//! The gradient of P* at a periodic orbit, from the one-period map's sensitivities.

use super::period_map::{period_map, ParamSens, GRADIENT_PARAMS};
use super::settings::Settings;
use crate::error::Error;
use crate::model::Model;
use nalgebra::DMatrix;

/// dP*/dtheta at a periodic orbit y* for [`GRADIENT_PARAMS`]:
/// dy*/dtheta = (I - M)^-1 dy(T)/dtheta, dW/dtheta = dW/dy0 dy*/dtheta + dW/dtheta|_y0,
/// P* = f W / m_m (so d/df gets W / m_m more).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Gradient {
    pub names: Vec<&'static str>,
    pub d_p_star: Vec<f64>,
    /// P* at y* (from the same period).
    pub p_star: f64,
}

pub fn gradient<M: Model + ?Sized>(
    model: &M,
    settings: &Settings,
    y_star: &[f64],
    params: ParamSens,
) -> Result<Gradient, Error> {
    let n = model.states().len();
    let pm = period_map(model, settings, y_star, Some(params))?;
    let a = DMatrix::identity(n, n) - &pm.dy_dy0;
    let lu = a.lu();
    let dys = lu.solve(&pm.dy_dtheta).ok_or_else(|| Error::Config {
        file: "(gradient)".into(),
        message: "I - M is singular: the periodic orbit has a multiplier 1".into(),
    })?;
    let f = settings.wave.frequency;
    let mass = model.muscle_mass();
    let dw = dys.transpose() * &pm.dw_dy0 + &pm.dw_dtheta;
    let mut d: Vec<f64> = dw.iter().map(|v| f * v / mass).collect();
    d[6] += pm.work / mass;
    Ok(Gradient {
        names: GRADIENT_PARAMS.to_vec(),
        d_p_star: d,
        p_star: f * pm.work / mass,
    })
}
