//! Muscle geometry and the Hill-type force (paper Eqs 5-7, 10-12).

use super::activation::Activation;
use super::curves::MuscleCurves;

/// Root-model muscle properties (Table 1) and the length scale lambda (Table 2).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MuscleParams {
    /// Optimal length l0 of the root model (m).
    pub l0: f64,
    /// Maximum isometric stress sigma0 (Pa).
    pub sigma0: f64,
    /// Density rho (kg/m^3).
    pub rho: f64,
    /// Aspect ratio R = l0 / diameter (dimensionless).
    pub aspect_ratio: f64,
    /// eps0: maximum unloaded shortening strain rate (1/s).
    pub strain_rate_max: f64,
    /// Geometric scale factor lambda (dimensionless).
    pub lambda: f64,
}

/// Quantities derived from [`MuscleParams`] at the scaled size.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MuscleGeometry {
    /// Optimal length l0 = lambda l0_root (m).
    pub l0: f64,
    /// Total length of the system l_tot = 2 l0 (m).
    pub l_tot: f64,
    /// Cross-sectional area A = pi/4 (l0/R)^2 (m^2).
    pub area: f64,
    /// Isometric force F0 = sigma0 A (N).
    pub f0: f64,
    /// Muscle mass m_m = rho l0 A (kg).
    pub mass: f64,
    /// Velocity scale l0 eps0 (m/s).
    pub v_scale: f64,
}

impl MuscleParams {
    fn geometry_at(&self, lambda: f64) -> MuscleGeometry {
        let l0 = lambda * self.l0;
        let area = std::f64::consts::FRAC_PI_4 * (l0 / self.aspect_ratio).powi(2);
        MuscleGeometry {
            l0,
            l_tot: 2.0 * l0,
            area,
            f0: self.sigma0 * area,
            mass: self.rho * l0 * area,
            v_scale: l0 * self.strain_rate_max,
        }
    }

    /// Geometry of the scaled muscle.
    pub fn geometry(&self) -> MuscleGeometry {
        self.geometry_at(self.lambda)
    }

    /// Geometry of the root model (lambda = 1), which the oscillator's mass refers to.
    pub fn root_geometry(&self) -> MuscleGeometry {
        self.geometry_at(1.0)
    }
}

/// The Hill-type muscle: curves, activation and geometry.
#[derive(Clone, Debug)]
pub struct Muscle {
    pub params: MuscleParams,
    pub geometry: MuscleGeometry,
    pub activation: Activation,
    pub curves: MuscleCurves,
}

/// Muscle force and its parts at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceParts {
    pub lh: f64,
    pub vh: f64,
    pub fa: f64,
    pub dfa: f64,
    pub fv: f64,
    pub dfv: f64,
    pub fp: f64,
    pub dfp: f64,
    /// F_m = F0 (a FA FV + FP) (N).
    pub force: f64,
}

impl Muscle {
    pub fn new(params: MuscleParams, activation: Activation, curves: MuscleCurves) -> Self {
        Muscle {
            geometry: params.geometry(),
            params,
            activation,
            curves,
        }
    }

    /// Force at activation a, length l_m (m) and velocity v_m (m/s, shortening < 0).
    #[inline]
    pub fn force(&self, a: f64, l_m: f64, v_m: f64) -> ForceParts {
        let g = &self.geometry;
        let lh = l_m / g.l0;
        let vh = v_m / g.v_scale;
        let (fa, dfa) = self.curves.active_force_length().eval(lh);
        let (fv, dfv) = self.curves.force_velocity().eval(vh);
        let (fp, dfp) = self.curves.passive_force_length().eval(lh);
        ForceParts {
            lh,
            vh,
            fa,
            dfa,
            fv,
            dfv,
            fp,
            dfp,
            force: g.f0 * (a * fa * fv + fp),
        }
    }
}
