//! Formulations: the models a config can select, `[model] formulation = "NAME"`, each with
//! its own table `[model.NAME]` and its declared parameters (keys `model.NAME.KEY`).
//!
//! The root model of the paper is built in (`"root"`; its table is the `[muscle]`,
//! `[oscillator]`, `[curves]` and `[scaling]` sections, for compatibility). Another
//! formulation is a type implementing [`Formulation`], in its own file, listed in
//! [`BUILT_IN`] or added at run time with [`register`] (a test's own model, for example).
//! The simulation, the reference ladder, shooting, gradients, sweeps and the writers need
//! nothing else: they see a [`Model`].

use super::LoadedConfig;
use crate::model::{Model, Param};
use std::sync::RwLock;

/// A problem with a formulation's table: the key (under `model.NAME.`) and what is wrong
/// and what is allowed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableError {
    /// The key inside the table, when the problem is about one.
    pub key: Option<String>,
    /// What is wrong, and what is allowed.
    pub message: String,
    /// Other keys of the table the rule involves (`amplitude < mean_length`): a `--set` of
    /// any of them is named as the value's origin when `key` was not set.
    pub others: Vec<String>,
}

impl TableError {
    /// A problem with `key`.
    pub fn at(key: &str, message: impl Into<String>) -> Self {
        TableError {
            key: Some(key.to_string()),
            message: message.into(),
            others: Vec::new(),
        }
    }

    /// A problem with the table as a whole (no one key).
    pub fn whole(message: impl Into<String>) -> Self {
        TableError {
            key: None,
            message: message.into(),
            others: Vec::new(),
        }
    }

    /// The same problem, from a rule between its key and `others`.
    pub fn between(mut self, others: &[&str]) -> Self {
        self.others = others.iter().map(|k| k.to_string()).collect();
        self
    }
}

/// A model the config can select.
pub trait Formulation: Send + Sync + 'static {
    /// Its name, as given in `[model] formulation = "..."`.
    fn name(&self) -> &'static str;
    /// One line: what it is.
    fn summary(&self) -> &'static str;
    /// The parameters of its table, with keys `model.NAME.KEY`.
    fn params(&self) -> &'static [Param];
    /// Checks its table (unknown keys are errors; values against their domains; nothing is
    /// clamped) and builds the model. `table` is `[model.NAME]` (empty when absent);
    /// `config` is the whole configuration, for formulations built on the root muscle.
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError>;
    /// The value of one of its [`Formulation::params`] in `table`: given, or its default.
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64>;
    /// Whether it is built on the root model's muscle and oscillator: then the `[muscle]`,
    /// `[oscillator]`, `[curves]` and `[scaling]` sections keep their meaning and their
    /// parameters are its parameters too (before those of its own table). False by default.
    fn on_root(&self) -> bool {
        false
    }
    /// Whether its model has the root model's oscillator as the load: then the
    /// `[oscillator]` parameters are among its parameters. A formulation that prescribes the
    /// length itself (on the root muscle, without the load) says false: `continue`,
    /// `calibrate` and `optimize` then refuse the oscillator's keys, which would change
    /// nothing. By default, whether it is built on the root model (the root model itself:
    /// true).
    fn uses_oscillator(&self) -> bool {
        self.on_root()
    }
    /// Its table's keys that take a name, each with its default (`waveform`, `"sine"`), for
    /// the effective configuration. None by default.
    fn choices(&self) -> &'static [(&'static str, &'static str)] {
        &[]
    }
}

/// The root model's muscle and oscillator from `config`'s sections, for a formulation built
/// on them ([`LoadedConfig::root_parts`]), its error as a table error.
pub fn root_of(
    config: &LoadedConfig,
) -> Result<crate::model::system::MuscleOscillator, TableError> {
    config
        .root_parts()
        .map_err(|e| TableError::whole(e.render()))
}

/// Reads a formulation's table of scalar parameters: every key must be one of `params` (or
/// of `other_keys`, which the formulation reads itself), each value a number (integer or
/// float) in its parameter's domain. Returns the values in the order of `params`, the
/// default where a key is absent. Nothing is clamped.
pub fn read_params(
    table: &toml::Table,
    params: &[Param],
    defaults: &[f64],
    other_keys: &[&str],
) -> Result<Vec<f64>, TableError> {
    let short = |p: &Param| p.key.rsplit('.').next().unwrap_or(p.key);
    for key in table.keys() {
        if !params.iter().any(|p| short(p) == key) && !other_keys.contains(&key.as_str()) {
            let expected: Vec<String> = params
                .iter()
                .map(|p| format!("`{}`", short(p)))
                .chain(other_keys.iter().map(|k| format!("`{k}`")))
                .collect();
            return Err(TableError::at(
                key,
                super::with_suggestion(&format!(
                    "unknown field `{key}`, expected one of {}",
                    expected.join(", ")
                )),
            ));
        }
    }
    params
        .iter()
        .zip(defaults)
        .map(|(p, d)| {
            let v = match table.get(short(p)) {
                None => *d,
                Some(toml::Value::Float(v)) => *v,
                Some(toml::Value::Integer(i)) => *i as f64,
                Some(other) => {
                    return Err(TableError::at(
                        short(p),
                        format!(
                            "{other}: must be a number ({}, {})",
                            p.long_name,
                            p.domain.describe()
                        ),
                    ))
                }
            };
            if !p.domain.contains(v) {
                return Err(TableError::at(
                    short(p),
                    format!(
                        "{}: {} ({})",
                        super::num(v),
                        p.domain.describe(),
                        p.long_name
                    ),
                ));
            }
            Ok(v)
        })
        .collect()
}

/// A string option of a formulation's table: absent gives `default`; otherwise one of
/// `allowed`.
pub fn read_choice(
    table: &toml::Table,
    key: &str,
    allowed: &[&'static str],
    default: &'static str,
) -> Result<&'static str, TableError> {
    match table.get(key) {
        None => Ok(default),
        Some(toml::Value::String(s)) => allowed
            .iter()
            .find(|a| **a == s.as_str())
            .copied()
            .ok_or_else(|| {
                TableError::at(
                    key,
                    super::with_suggestion(&format!(
                        "unknown variant `{s}`, expected one of {}",
                        allowed
                            .iter()
                            .map(|a| format!("`{a}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                )
            }),
        Some(other) => Err(TableError::at(
            key,
            format!("{other}: must be a string, one of {allowed:?}"),
        )),
    }
}

/// The paper's model: a Hill-type muscle in series with a critically damped oscillator.
pub struct Root;

/// The root formulation's name.
pub const ROOT: &str = "root";

impl Formulation for Root {
    fn name(&self) -> &'static str {
        ROOT
    }
    fn summary(&self) -> &'static str {
        "Hill-type muscle in series with a critically damped oscillator (Ross, Nigam & Wakeling 2018)"
    }
    fn params(&self) -> &'static [Param] {
        // Its parameters live in the [muscle] and [oscillator] sections: see
        // LoadedConfig::declared_params.
        &[]
    }
    fn build(
        &self,
        _table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        config
            .root_parts()
            .map(|m| Box::new(m) as Box<dyn Model>)
            .map_err(|e| TableError::whole(e.render()))
    }
    fn get(&self, _table: &toml::Table, _p: &Param) -> Option<f64> {
        None
    }
    fn uses_oscillator(&self) -> bool {
        true
    }
}

/// The formulations every build has.
pub const BUILT_IN: &[&dyn Formulation] = &[
    &Root,
    &super::formulations::muscle_mass::MuscleMassFormulation,
    &super::formulations::series_elastic::SeriesElasticFormulation,
    &super::formulations::activation_shift::ActivationShiftFormulation,
    &super::formulations::fibre_types::FibreTypesFormulation,
    &super::formulations::history::HistoryFormulation,
    &super::formulations::active_titin::ActiveTitinFormulation,
    &super::formulations::prescribed_length::PrescribedLengthFormulation,
    &super::formulations::prescribed_mtu::PrescribedMtuFormulation,
];

static REGISTERED: RwLock<Vec<&'static dyn Formulation>> = RwLock::new(Vec::new());

/// Adds a formulation for this process. Refused (returns false) when the name is taken.
pub fn register(f: &'static dyn Formulation) -> bool {
    let mut r = REGISTERED.write().unwrap_or_else(|e| e.into_inner());
    if find_in(&r, f.name()).is_some() {
        return false;
    }
    r.push(f);
    true
}

fn find_in(
    registered: &[&'static dyn Formulation],
    name: &str,
) -> Option<&'static dyn Formulation> {
    BUILT_IN
        .iter()
        .chain(registered.iter())
        .find(|f| f.name() == name)
        .copied()
}

/// The formulation named `name`, built in or registered.
pub fn find(name: &str) -> Option<&'static dyn Formulation> {
    let r = REGISTERED.read().unwrap_or_else(|e| e.into_inner());
    find_in(&r, name)
}

/// The names of every formulation, built in first.
pub fn names() -> Vec<&'static str> {
    let r = REGISTERED.read().unwrap_or_else(|e| e.into_inner());
    BUILT_IN.iter().chain(r.iter()).map(|f| f.name()).collect()
}
