//! Muscle geometry and the Hill-type force (paper Eqs 5-7, 10-12).

use super::activation::Activation;
use super::curves::MuscleCurves;
use super::param::{Domain, Param};

/// l0: optimal length of the root model (m); the scaled muscle's is lambda l0.
pub const L0: Param = Param {
    name: "l0_root",
    symbol: "l0",
    key: "muscle.l0",
    units: "m",
    long_name: "optimal muscle length l0 of the root model (lambda = 1)",
    domain: Domain::Positive,
};
/// sigma0: maximum isometric stress (Pa).
pub const SIGMA0: Param = Param {
    name: "sigma0",
    symbol: "sigma0",
    key: "muscle.sigma0",
    units: "Pa",
    long_name: "maximum isometric stress sigma0",
    domain: Domain::Positive,
};
/// rho: muscle density (kg m-3).
pub const RHO: Param = Param {
    name: "rho",
    symbol: "rho",
    key: "muscle.rho",
    units: "kg m-3",
    long_name: "muscle density rho",
    domain: Domain::Positive,
};
/// R = l0 / diameter (dimensionless).
pub const ASPECT_RATIO: Param = Param {
    name: "aspect_ratio",
    symbol: "R",
    key: "muscle.aspect_ratio",
    units: "1",
    long_name: "muscle aspect ratio R = l0 / diameter",
    domain: Domain::Positive,
};
/// eps0: maximum unloaded shortening strain rate (s-1).
pub const STRAIN_RATE_MAX: Param = Param {
    name: "strain_rate_max",
    symbol: "eps0",
    key: "muscle.strain_rate_max",
    units: "s-1",
    long_name: "maximum shortening strain rate eps0",
    domain: Domain::Positive,
};
/// tau_act: activation time constant (s).
pub const TAU_ACT: Param = Param {
    name: "tau_act",
    symbol: "tau_act",
    key: "muscle.tau_act",
    units: "s",
    long_name: "activation time constant tau_act",
    domain: Domain::Positive,
};
/// beta: tau_act over the deactivation time constant (dimensionless, in (0, 1]).
pub const BETA: Param = Param {
    name: "beta",
    symbol: "beta",
    key: "muscle.beta",
    units: "1",
    long_name: "ratio of the activation to the deactivation time constant",
    domain: Domain::UnitLeftOpen,
};
/// lambda: geometric scale factor (Table 2; dimensionless).
pub const LAMBDA: Param = Param {
    name: "lambda",
    symbol: "lambda",
    key: "scaling.lambda",
    units: "1",
    long_name: "geometric scale factor lambda",
    domain: Domain::Positive,
};

/// The muscle's parameters (Table 1) and the scale (Table 2), in config order.
pub const MUSCLE_PARAMS: [Param; 8] = [
    L0,
    SIGMA0,
    RHO,
    ASPECT_RATIO,
    STRAIN_RATE_MAX,
    TAU_ACT,
    BETA,
    LAMBDA,
];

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
    /// The root-model properties and the scale lambda.
    pub params: MuscleParams,
    /// The geometry at the scaled size, derived from `params`.
    pub geometry: MuscleGeometry,
    /// Activation dynamics (tau_act, beta).
    pub activation: Activation,
    /// The force-velocity, active and passive force-length curves.
    pub curves: MuscleCurves,
}

/// Muscle force and its parts at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceParts {
    /// Normalised length lh = l_m / l0 (dimensionless).
    pub lh: f64,
    /// Normalised velocity vh = v_m / (l0 eps0) (dimensionless, shortening < 0).
    pub vh: f64,
    /// Active force-length factor FA(lh) (dimensionless).
    pub fa: f64,
    /// dFA/dlh.
    pub dfa: f64,
    /// Force-velocity factor FV(vh) (dimensionless).
    pub fv: f64,
    /// dFV/dvh.
    pub dfv: f64,
    /// Passive force-length factor FP(lh) (dimensionless).
    pub fp: f64,
    /// dFP/dlh.
    pub dfp: f64,
    /// F_m = F0 (a FA FV + FP) (N).
    pub force: f64,
}

impl Muscle {
    /// The muscle with its geometry computed from `params` (at the scale `params.lambda`).
    pub fn new(params: MuscleParams, activation: Activation, curves: MuscleCurves) -> Self {
        Muscle {
            geometry: params.geometry(),
            params,
            activation,
            curves,
        }
    }

    /// Its three curves as outputs describe them (name, what x and y are).
    pub fn curve_infos(&self) -> Vec<super::CurveInfo<'_>> {
        use super::curves::CurveKind;
        CurveKind::ALL
            .into_iter()
            .map(|kind| {
                let (x_long_name, y_long_name) = match kind {
                    CurveKind::ForceVelocity => {
                        ("normalised muscle velocity vh", "force-velocity factor FV")
                    }
                    CurveKind::ActiveForceLength => (
                        "normalised muscle length lh",
                        "active force-length factor FA",
                    ),
                    CurveKind::PassiveForceLength => (
                        "normalised muscle length lh",
                        "passive force-length factor FP",
                    ),
                };
                super::CurveInfo {
                    name: kind.name(),
                    x_long_name,
                    y_long_name,
                    curve: self.curves.get(kind),
                }
            })
            .collect()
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
