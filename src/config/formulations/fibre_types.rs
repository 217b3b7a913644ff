//! `[model.fibre_types]`: slow and fast fibre populations ([`crate::model::fibre_types`]), on
//! the root model's sections (the slow fibres are `[muscle]`'s).
//!
//! ```toml
//! [model]
//! formulation = "fibre_types"
//! [model.fibre_types]
//! fast_fraction = 0.5           # phi: the fast fibres' share of F0, in [0, 1]
//! fast_strain_rate_max = 10.0   # eps0_f (s-1)
//! fast_tau_act = 0.025          # tau_act_f (s)
//! recruitment = "simultaneous"  # or "orderly" (slow fibres first)
//! ```

use crate::config::formulation::{read_choice, read_params, root_of, Formulation, TableError};
use crate::config::{LoadedConfig, LIMITS};
use crate::model::fibre_types::{FibreTypes, Recruitment, DEFAULTS, NAME, PARAMS};
use crate::model::{Model, Param};

/// The formulation.
pub struct FibreTypesFormulation;

const RECRUITMENT: &str = "recruitment";
/// The table's named key and its default.
const CHOICES: [(&str, &str); 1] = [(RECRUITMENT, "simultaneous")];

fn values(table: &toml::Table) -> Result<([f64; 3], Recruitment), TableError> {
    let v = read_params(table, &PARAMS, &DEFAULTS, &[RECRUITMENT])?;
    let (lo, hi) = LIMITS.tau_act;
    if !(lo..=hi).contains(&v[2]) {
        return Err(TableError::at(
            "fast_tau_act",
            format!(
                "{}: must be in [{lo:e}, {hi:e}] s, as muscle.tau_act",
                crate::config::num(v[2])
            ),
        ));
    }
    let r = read_choice(table, RECRUITMENT, &Recruitment::NAMES, CHOICES[0].1)?;
    Ok((
        [v[0], v[1], v[2]],
        Recruitment::from_name(r).expect("one of NAMES"),
    ))
}

impl Formulation for FibreTypesFormulation {
    fn choices(&self) -> &'static [(&'static str, &'static str)] {
        &CHOICES
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "slow and fast fibre populations with their own eps0 and tau_act (Wakeling et al. 2012)"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let (v, r) = values(table)?;
        let root = root_of(config)?;
        Ok(Box::new(FibreTypes::new(root, v, r)))
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let (v, _) = values(table).ok()?;
        PARAMS.iter().position(|q| q == p).map(|i| v[i])
    }
    fn on_root(&self) -> bool {
        true
    }
}
