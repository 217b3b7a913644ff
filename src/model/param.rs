//! Scalar parameters as data: each formulation (and the excitation) declares its parameters
//! once, with the config key, unit, meaning and allowed values, and config validation,
//! `--set`, the optimisers, the gradient, sweeps and the HDF5 writer all read that one
//! declaration.

/// The values a parameter may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// In (0, 1).
    UnitOpen,
    /// In [0, 1].
    UnitClosed,
    /// In (0, 1].
    UnitLeftOpen,
    /// An integer from 1 to the bound (a count: `model.muscle_mass.segments`).
    Count(u32),
}

impl Domain {
    /// Whether `v` is allowed.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
                Domain::UnitOpen => v > 0.0 && v < 1.0,
                Domain::UnitClosed => (0.0..=1.0).contains(&v),
                Domain::UnitLeftOpen => v > 0.0 && v <= 1.0,
                Domain::Count(max) => v.fract() == 0.0 && v >= 1.0 && v <= f64::from(max),
            }
    }

    /// Whether the values form a continuum, which a continuation, a calibration's search and
    /// a derivative can move through (a count cannot).
    pub fn is_continuous(self) -> bool {
        !matches!(self, Domain::Count(_))
    }

    /// What is allowed, as the end of an error message ("must be ...").
    pub fn describe(self) -> String {
        match self {
            Domain::Positive => "must be a finite number > 0".into(),
            Domain::NonNegative => "must be a finite number >= 0".into(),
            Domain::UnitOpen => "must be in (0, 1)".into(),
            Domain::UnitClosed => "must be in [0, 1]".into(),
            Domain::UnitLeftOpen => "must be in (0, 1]".into(),
            Domain::Count(max) => format!("must be an integer from 1 to {max}"),
        }
    }
}

/// A value as messages write it: plain for ordinary magnitudes, in exponent form below 1e-3
/// and from 1e6 (so 1e308 is not 309 digits).
///
/// ```
/// use workloop::model::param::fmt_value;
/// assert_eq!(fmt_value(0.25), "0.25");
/// assert_eq!(fmt_value(1e308), "1e308");
/// ```
pub fn fmt_value(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A float as [`fmt_value`] writes it, still reading as a float: `8.0`, not `8` (TOML
/// would read `8` as an integer, and a message quoting a refused float would misquote it).
///
/// ```
/// use workloop::model::param::fmt_float;
/// assert_eq!(fmt_float(8.0), "8.0");
/// assert_eq!(fmt_float(1e300), "1e300");
/// assert_eq!(fmt_float(0.25), "0.25");
/// ```
pub fn fmt_float(v: f64) -> String {
    let mut s = fmt_value(v);
    if !s.contains(['.', 'e', 'i', 'N']) {
        s.push_str(".0");
    }
    s
}

/// One scalar parameter.
///
/// ```
/// use workloop::model::oscillator::C1;
/// assert_eq!(C1.key, "oscillator.c1");
/// assert!(C1.domain.contains(0.9) && !C1.domain.contains(0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Param {
    /// Short name, unique across the declarations: JSON field names (and the attribute
    /// `short_name` of the HDF5 dataset, which is named by the key).
    pub name: &'static str,
    /// The paper's symbol, for text ("D", "f", "eps0").
    pub symbol: &'static str,
    /// The config key, `SECTION.KEY`.
    pub key: &'static str,
    /// Units, as CF/UDUNITS text ("1" for dimensionless).
    pub units: &'static str,
    /// What it is, once.
    pub long_name: &'static str,
    /// The values it may take.
    pub domain: Domain,
}

/// A parameter serialises as its name.
impl serde::Serialize for Param {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}
