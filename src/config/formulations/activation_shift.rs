//! `[model.activation_shift]`: the root model with an activation-dependent optimal length
//! ([`crate::model::activation_shift`]), on the root model's sections.
//!
//! ```toml
//! [model]
//! formulation = "activation_shift"
//! [model.activation_shift]
//! gamma = 0.15    # l_opt = l0 (1 + gamma (1 - a)); 0 to 1 (default 0.15, Lloyd & Besier 2003)
//! ```

use crate::config::formulation::{read_params, root_of, Formulation, TableError};
use crate::config::LoadedConfig;
use crate::model::activation_shift::{ActivationShift, DEFAULT_GAMMA, MAX_GAMMA, NAME, PARAMS};
use crate::model::{Model, Param};

/// The formulation.
pub struct ActivationShiftFormulation;

fn values(table: &toml::Table) -> Result<Vec<f64>, TableError> {
    read_params(table, &PARAMS, &[DEFAULT_GAMMA], &[])
}

impl Formulation for ActivationShiftFormulation {
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "the root model with an activation-dependent optimal length (Lloyd & Besier 2003)"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let v = values(table)?;
        let root = root_of(config)?;
        ActivationShift::new(root, v[0])
            .map(|m| Box::new(m) as Box<dyn Model>)
            .ok_or_else(|| {
                TableError::at(
                    "gamma",
                    format!(
                        "{}: must be in [0, {MAX_GAMMA}] (l_opt at a = 0 at most twice l0)",
                        crate::config::num(v[0])
                    ),
                )
            })
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let v = values(table).ok()?;
        PARAMS.iter().position(|q| q == p).map(|i| v[i])
    }
    fn on_root(&self) -> bool {
        true
    }
}
