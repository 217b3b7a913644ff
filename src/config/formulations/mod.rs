//! The config tables of the built-in formulations beyond the root model: one file each, which
//! reads `[model.NAME]`, checks it, and builds the model from its file in `crate::model`.

pub mod activation_shift;
pub mod active_titin;
pub mod fibre_types;
pub mod history;
pub mod muscle_mass;
pub mod prescribed_length;
pub mod prescribed_mtu;
pub mod series_elastic;
