//! A configuration with one parameter varied through the typed setter
//! ([`LoadedConfig::with_values`]: no text parsed): the family that
//! [`crate::sim::continuation`] follows.

use super::LoadedConfig;
use crate::error::Error;
use crate::model::Param;
use crate::sim::continuation::{Family, Member};

/// `config` with `param` varied.
pub struct ConfigFamily<'a> {
    /// The base configuration.
    pub config: &'a LoadedConfig,
    /// The parameter.
    pub param: Param,
}

impl ConfigFamily<'_> {
    /// The configuration at p, validated as a whole.
    pub fn config_at(&self, p: f64) -> Result<LoadedConfig, Error> {
        self.config.with_values(&[(self.param, p)])
    }
}

impl Family for ConfigFamily<'_> {
    fn param(&self) -> Param {
        self.param
    }
    fn at(&self, p: f64) -> Result<Member, Error> {
        let c = self.config_at(p)?;
        let model = c.build_model()?;
        let settings = c.settings(&*model);
        let sens = c.param_sens(&*model);
        Ok(Member {
            model,
            settings,
            sens,
        })
    }
}
