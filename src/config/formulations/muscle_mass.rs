//! `[model.muscle_mass]`: the muscle as a chain of segments with mass
//! ([`crate::model::muscle_mass`]), on the root model's `[muscle]`, `[oscillator]`,
//! `[curves]` and `[scaling]`.
//!
//! ```toml
//! [model]
//! formulation = "muscle_mass"
//! [model.muscle_mass]
//! segments = 8               # N, an integer from 1 to 1000 (default 1)
//! inertial_fraction = 1.0    # f_in: the share of m_m = rho l0 A on the nodes, in [0, 1]
//!                             # (default 1)
//! fibre_damping = 0.0        # beta_f: each segment's damper, F0 beta_f vh_i, >= 0 (default 0)
//! distribution = "lumped"    # or "moving_end" (N = 1 only)
//! ```

use crate::config::formulation::{read_choice, read_params, root_of, Formulation, TableError};
use crate::config::LoadedConfig;
use crate::model::muscle_mass::{ChainError, Distribution, MuscleMass, NAME, PARAMS};
use crate::model::{Model, Param};

/// The formulation.
pub struct MuscleMassFormulation;

const DEFAULTS: [f64; 3] = [1.0, 1.0, 0.0];
const DISTRIBUTION: &str = "distribution";
/// The table's named key and its default.
const CHOICES: [(&str, &str); 1] = [(DISTRIBUTION, "lumped")];

fn values(table: &toml::Table) -> Result<(Vec<f64>, Distribution), TableError> {
    let v = read_params(table, &PARAMS, &DEFAULTS, &[DISTRIBUTION])?;
    let d = read_choice(table, DISTRIBUTION, &Distribution::NAMES, CHOICES[0].1)?;
    Ok((v, Distribution::from_name(d).expect("one of NAMES")))
}

impl Formulation for MuscleMassFormulation {
    fn choices(&self) -> &'static [(&'static str, &'static str)] {
        &CHOICES
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "the root muscle as N segments in series with its mass on the nodes (Günther et al. 2012)"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let (v, d) = values(table)?;
        let root = root_of(config)?;
        MuscleMass::new(root, v[0], v[1], v[2], d)
            .map(|m| Box::new(m) as Box<dyn Model>)
            .map_err(|e| {
                let key = match e {
                    ChainError::Segments(_) => "segments",
                    ChainError::MasslessInterior => "inertial_fraction",
                    ChainError::MovingEndNeedsOneSegment => DISTRIBUTION,
                };
                TableError::at(key, e.to_string())
            })
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let (v, _) = values(table).ok()?;
        PARAMS.iter().position(|q| q == p).map(|i| v[i])
    }
    fn on_root(&self) -> bool {
        true
    }
}
