//! `[model.active_titin]`: the root model with the VEXAT model's active titin element
//! ([`crate::model::active_titin`]), on the root model's sections.
//!
//! ```toml
//! [model]
//! formulation = "active_titin"
//! [model.active_titin]
//! titin_fraction = 0.44      # phi: titin's share of the passive force, in [0, 1] (0: none)
//! proximal_fraction = 0.6194 # q: the proximal segment's share of titin, in [0.001, 0.999]
//! beta_active = 77.7         # beta_A: the bond's damping at full activation (F0 s/l0), >= 0
//! beta_passive = 0.1         # beta_P: passive damping at the binding point (F0 s/l0), [1e-4, 1e6]
//! bond_activation = 0.05     # A0: the activation at which the bond saturates, > 0
//! ```

use crate::config::formulation::{read_params, root_of, Formulation, TableError};
use crate::config::LoadedConfig;
use crate::model::active_titin::{
    ActiveTitin, Titin, DEFAULT_BETA_ACTIVE, DEFAULT_BETA_PASSIVE, DEFAULT_BOND_ACTIVATION,
    DEFAULT_PROXIMAL_FRACTION, DEFAULT_TITIN_FRACTION, NAME, PARAMS,
};
use crate::model::{Model, Param};

/// The formulation.
pub struct ActiveTitinFormulation;

/// The largest beta_A and beta_P accepted (F0 s/l0; the defaults are 77.7 and 0.1).
pub const MAX_DAMPING: f64 = 1e6;
/// The smallest beta_P accepted (F0 s/l0): below it the free titin relaxes so fast that
/// the integrator fails near the ends of q's range (measured: 1e-5 fails at q = 0.999 with a
/// free bond, 1e-4 holds at q = 0.001 and 0.999, lambda = 1 and 100).
pub const MIN_BETA_PASSIVE: f64 = 1e-4;
/// The range of A0 accepted.
pub const BOND_ACTIVATION_RANGE: (f64, f64) = (1e-3, 1.0);
/// The range of q accepted: nearer 0 or 1 one segment's rate 2 (f2 - f1) / (q c) or its
/// share of the strain is so lopsided that the integrator fails (measured: q = 1e-8 and
/// 1 - 1e-9 fail, 1e-3 and 0.999 are within 2e-5 and 0.8 % of 1e-6 and 0.99999).
pub const PROXIMAL_FRACTION_RANGE: (f64, f64) = (1e-3, 0.999);

fn values(table: &toml::Table) -> Result<Titin, TableError> {
    let v = read_params(
        table,
        &PARAMS,
        &[
            DEFAULT_TITIN_FRACTION,
            DEFAULT_PROXIMAL_FRACTION,
            DEFAULT_BETA_ACTIVE,
            DEFAULT_BETA_PASSIVE,
            DEFAULT_BOND_ACTIVATION,
        ],
        &[],
    )?;
    for (i, key) in [(2, "beta_active"), (3, "beta_passive")] {
        if v[i] > MAX_DAMPING {
            return Err(TableError::at(
                key,
                format!(
                    "{}: must be at most {MAX_DAMPING:e} F0 s/l0",
                    crate::config::num(v[i])
                ),
            ));
        }
    }
    if v[3] < MIN_BETA_PASSIVE {
        return Err(TableError::at(
            "beta_passive",
            format!(
                "{}: must be in [{MIN_BETA_PASSIVE:e}, {MAX_DAMPING:e}] F0 s/l0",
                crate::config::num(v[3])
            ),
        ));
    }
    let (lo, hi) = PROXIMAL_FRACTION_RANGE;
    if !(lo..=hi).contains(&v[1]) {
        return Err(TableError::at(
            "proximal_fraction",
            format!("{}: must be in [{lo}, {hi}]", crate::config::num(v[1])),
        ));
    }
    let (lo, hi) = BOND_ACTIVATION_RANGE;
    if !(lo..=hi).contains(&v[4]) {
        return Err(TableError::at(
            "bond_activation",
            format!("{}: must be in [{lo:e}, {hi}]", crate::config::num(v[4])),
        ));
    }
    Ok(Titin {
        titin_fraction: v[0],
        proximal_fraction: v[1],
        beta_active: v[2],
        beta_passive: v[3],
        bond_activation: v[4],
    })
}

impl Formulation for ActiveTitinFormulation {
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "the root model with an active titin element (VEXAT's titin-actin bond): force enhancement after active stretch"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let t = values(table)?;
        let root = root_of(config)?;
        ActiveTitin::new(root, t)
            .map(|m| Box::new(m) as Box<dyn Model>)
            .ok_or_else(|| TableError::at("titin_fraction", "the coefficients must be finite"))
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let v = values(table).ok()?.values();
        PARAMS.iter().position(|q| q == p).map(|i| v[i])
    }
    fn on_root(&self) -> bool {
        true
    }
}
