//! `[model.series_elastic]`: the root muscle in series with a tendon
//! ([`crate::model::series_elastic`]), on the root model's `[muscle]`, `[oscillator]`,
//! `[curves]` and `[scaling]`.
//!
//! ```toml
//! [model]
//! formulation = "series_elastic"
//! [model.series_elastic]
//! slack_ratio = 1.0   # l_s / l0, > 0 (default 1)
//! k_t = 35.0          # kT of fT = 0.2 exp(kT (lt - 1)) - 0.2, > 0 (default 35)
//! damping = 0.1       # beta_T, the tendon damper in F0 per l0 eps0, > 0 (default 0.1)
//! ```

use crate::config::formulation::{read_params, root_of, Formulation, TableError};
use crate::config::LoadedConfig;
use crate::model::series_elastic::{SeriesElastic, TendonError, DEFAULTS, NAME, PARAMS};
use crate::model::{Model, Param};

/// The formulation.
pub struct SeriesElasticFormulation;

/// The allowed ranges of slack_ratio, k_t and damping, in the order of PARAMS.
const BOUNDS: [(f64, f64); 3] = [(1e-3, 1e3), (1e-1, 1e6), (1e-6, 1e3)];

fn values(table: &toml::Table) -> Result<Vec<f64>, TableError> {
    read_tendon(table, &PARAMS, &[])
}

/// Reads and checks the tendon's [slack_ratio, k_t, damping] of a table whose tendon
/// parameters are `params` (`series_elastic`'s, or another formulation's with the same
/// names) and whose other keys, read elsewhere, are `other_keys`.
pub fn read_tendon(
    table: &toml::Table,
    params: &[Param; 3],
    other_keys: &[&str],
) -> Result<Vec<f64>, TableError> {
    let v = read_params(table, params, &DEFAULTS, other_keys)?;
    // The domains say > 0; these bounds keep the tendon's exponential and the fibre
    // velocity's bracket finite (kT (lt - 1) < 709 over any reachable stretch; the stiff
    // limit is measured to kT = 1e5) and the slack length comparable with l0.
    for ((p, x), (lo, hi)) in params.iter().zip(&v).zip(BOUNDS) {
        if !(lo..=hi).contains(x) {
            return Err(TableError::at(
                p.name,
                format!(
                    "{}: must be in [{}, {}] ({})",
                    crate::config::num(*x),
                    crate::config::num(lo),
                    crate::config::num(hi),
                    p.long_name
                ),
            ));
        }
    }
    Ok(v)
}

impl Formulation for SeriesElasticFormulation {
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "the root muscle in series with a tendon (De Groote et al. 2016 curve, damped equilibrium)"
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
        SeriesElastic::new(root, v[0], v[1], v[2])
            .map(|m| Box::new(m) as Box<dyn Model>)
            .map_err(|e| match e {
                TendonError::NotPositive(key, _) => TableError::at(key, e.to_string()),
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
