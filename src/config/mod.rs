//! The TOML configuration: parsing (with `--set` overrides), defaults, validation, and the
//! construction of the model and solver settings from it.
//!
//! Every key has a default where one makes sense; unknown keys are errors naming the key;
//! every value is checked against what is physically allowed, and nothing is clamped.

use crate::error::{Error, Origin};
use crate::model::activation::Activation;
use crate::model::bezier::Point;
use crate::model::curves::{build_curve, CurveKind, MuscleCurves};
use crate::model::muscle::{Muscle, MuscleParams, MUSCLE_PARAMS, TAU_ACT};
use crate::model::oscillator::{Oscillator, F_D, OSCILLATOR_PARAMS};
use crate::model::param::Param;
use crate::model::physio::{
    ActiveForceLengthParams, ForceVelocityParams, PassiveForceLengthParams,
};
use crate::model::system::MuscleOscillator;
use crate::model::Model;
use crate::sim::excitation::{PulseTrain, SquareWave, EXCITATION_PARAMS, PULSE_PARAMS};
use crate::sim::Settings;
use crate::solver::SolverOptions;
use crate::solver::{Method, Nonlinear};
use serde::{Deserialize, Serialize};

pub mod family;
pub mod formulation;
pub mod formulations;

/// A configuration file, section by section (every key has a default).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[model]`: which formulation, and its own table.
    pub model: ModelSection,
    /// `[muscle]`: the root model's muscle.
    pub muscle: MuscleSection,
    /// `[oscillator]`: the oscillator's coefficients.
    pub oscillator: OscillatorSection,
    /// `[excitation]`: the square wave, and the pulse train inside its on-window.
    pub excitation: ExcitationSection,
    /// `[scaling]`: the geometric scale.
    pub scaling: ScalingSection,
    /// `[curves.NAME]`: the three muscle curves.
    pub curves: CurvesSection,
    /// `[solver]`: integrator and steady-state settings.
    pub solver: SolverSection,
    /// `[output]`: what the time series hold.
    pub output: OutputSection,
}

/// `[model]`: the formulation (`formulation = "root"` by default, the paper's model) and
/// its own table `[model.NAME]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ModelSection {
    /// The formulation's name ([`formulation::names`]).
    pub formulation: String,
    /// `[model.NAME]` tables, checked against the formulation in [`LoadedConfig`]'s
    /// validation (only the selected formulation's may be given).
    #[serde(flatten)]
    pub tables: toml::Table,
}

impl Default for ModelSection {
    fn default() -> Self {
        ModelSection {
            formulation: formulation::ROOT.into(),
            tables: toml::Table::new(),
        }
    }
}

/// `[muscle]`: root-model muscle (Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MuscleSection {
    /// Optimal length l0 of the root model (m).
    pub l0: f64,
    /// Maximum isometric stress sigma0 (Pa).
    pub sigma0: f64,
    /// Density rho (kg/m^3).
    pub rho: f64,
    /// Aspect ratio R = l0 / diameter.
    pub aspect_ratio: f64,
    /// eps0, maximum shortening strain rate (1/s).
    pub strain_rate_max: f64,
    /// Activation time constant (s). Default: 0.045 for eps0 = 5, 0.025 for eps0 = 10
    /// (Table 1); required for any other eps0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_act: Option<f64>,
    /// Ratio of tau_act to the deactivation time constant, in (0, 1].
    pub beta: f64,
}

impl Default for MuscleSection {
    fn default() -> Self {
        MuscleSection {
            l0: 0.02,
            sigma0: 225_000.0,
            rho: 1060.0,
            aspect_ratio: 100.0,
            strain_rate_max: 10.0,
            tau_act: None,
            beta: 0.6,
        }
    }
}

/// `[oscillator]`: Eqs 17-23.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OscillatorSection {
    /// c1: natural over driving angular frequency, omega_n = 2 pi c1 f_d (dimensionless).
    pub c1: f64,
    /// c2: oscillator mass per unit root-model isometric force, m = c2 F0 (kg/N).
    pub c2: f64,
    /// c3: resting length as a fraction of l_tot - l0, x0 = c3 (l_tot - l0) (dimensionless).
    pub c3: f64,
    /// Tuning frequency f_d (Hz); ignored (and must not be given) when `retune = true`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f_d: Option<f64>,
    /// Tune the oscillator to the excitation frequency (f_d = f).
    pub retune: bool,
}

/// Control points as a TOML array, `[[x, y], ...]`, each number in shortest round-trip form
/// (so that pasting it into a config gives back the same curve).
pub fn points_toml(points: &[Point]) -> String {
    let list: Vec<String> = points
        .iter()
        .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
        .collect();
    format!("[{}]", list.join(", "))
}

/// The default oscillator and duty cycle are the output of `workloop optimize
/// examples/optimize-start.toml --seed 1 --max-evals 3000 --no-predict-p-star` with the
/// default curves (README,
/// "The default oscillator, and how to reproduce it"): P* = 63.05267523 W/kg.
pub const DEFAULT_F_D: f64 = 1.059297317856954;

impl Default for OscillatorSection {
    fn default() -> Self {
        OscillatorSection {
            c1: 1.237482432147517,
            c2: 0.2578146038250979,
            c3: 0.0,
            f_d: None,
            retune: false,
        }
    }
}

/// `[excitation]`: the square wave u(t), optionally a pulse train inside its on-window
/// ([`crate::sim::excitation`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExcitationSection {
    /// f (Hz).
    pub frequency: f64,
    /// D, the on-fraction of each cycle, in (0, 1).
    pub duty: f64,
    /// Excitation amplitude, in [0, 1].
    pub u_max: f64,
    /// Pulse frequency f_p (Hz) of a pulse train in the on-window; with `pulse_width`, or
    /// neither (the square wave).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pulse_frequency: Option<f64>,
    /// Pulse width w (s), in (0, 1/f_p]; with `pulse_frequency`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pulse_width: Option<f64>,
}

impl Default for ExcitationSection {
    fn default() -> Self {
        ExcitationSection {
            frequency: 1.0,
            duty: 0.6686561136616741,
            u_max: 1.0,
            pulse_frequency: None,
            pulse_width: None,
        }
    }
}

/// `[scaling]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScalingSection {
    /// Geometric scale lambda (Table 2).
    pub lambda: f64,
}

impl Default for ScalingSection {
    fn default() -> Self {
        ScalingSection { lambda: 1.0 }
    }
}

/// `[curves.NAME]`: either the control points (`points = [[x, y], ...]`, the exchange
/// format) or the physiological parameters of [`crate::model::physio`] from which they are
/// computed.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CurveSpec<P> {
    /// The curve's control points.
    Points {
        /// 3n+1 control points [x, y] of n cubic segments.
        points: Vec<Point>,
    },
    /// The physiological parameters the control points are computed from.
    Params(P),
}

impl<'de, P: serde::de::DeserializeOwned + Serialize + Default> Deserialize<'de> for CurveSpec<P> {
    // By hand, so that errors name the key (an untagged enum would only say "no variant").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let table = toml::Table::deserialize(d)?;
        fn inner<T: serde::de::DeserializeOwned>(v: toml::Value) -> Result<T, String> {
            serde_path_to_error::deserialize(v).map_err(|e| {
                let path = e.path().to_string();
                let msg = serde_message(e.into_inner().message());
                if path == "." {
                    msg
                } else {
                    format!("{path}: {msg}")
                }
            })
        }
        if let Some(points) = table.get("points") {
            if let Some(k) = table.keys().find(|k| *k != "points") {
                return Err(D::Error::custom(format!(
                    "`{k}`: give either `points` or the physiological parameters, not both"
                )));
            }
            let points = inner(points.clone()).map_err(|m| {
                D::Error::custom(if m.starts_with('[') {
                    format!("points{m}")
                } else {
                    format!("points: {m}")
                })
            })?;
            return Ok(CurveSpec::Points { points });
        }
        // A parameter not given is the default curve's: one can be changed alone.
        let mut full = toml::Table::try_from(P::default()).map_err(D::Error::custom)?;
        full.extend(table);
        Ok(CurveSpec::Params(
            inner(toml::Value::Table(full)).map_err(D::Error::custom)?,
        ))
    }
}

impl<P> CurveSpec<P> {
    /// The control points, given or computed.
    pub fn points(
        &self,
        compute: impl Fn(&P) -> Result<Vec<Point>, String>,
    ) -> Result<Vec<Point>, String> {
        match self {
            CurveSpec::Points { points } => Ok(points.clone()),
            CurveSpec::Params(p) => compute(p),
        }
    }
}

/// `[curves]`: the muscle's three curves (default: the shipped control points).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurvesSection {
    /// `[curves.force_velocity]`: FV(vh).
    pub force_velocity: CurveSpec<ForceVelocityParams>,
    /// `[curves.active_force_length]`: FA(lh).
    pub active_force_length: CurveSpec<ActiveForceLengthParams>,
    /// `[curves.passive_force_length]`: FP(lh).
    pub passive_force_length: CurveSpec<PassiveForceLengthParams>,
}

impl Default for CurvesSection {
    fn default() -> Self {
        CurvesSection {
            force_velocity: CurveSpec::Points {
                points: CurveKind::ForceVelocity.default_points(),
            },
            active_force_length: CurveSpec::Points {
                points: CurveKind::ActiveForceLength.default_points(),
            },
            passive_force_length: CurveSpec::Points {
                points: CurveKind::PassiveForceLength.default_points(),
            },
        }
    }
}

impl CurvesSection {
    /// The control points of a curve: given, or computed from its parameters. Errors name the
    /// parameter and what it may be.
    pub fn points(&self, kind: CurveKind) -> Result<Vec<Point>, String> {
        match kind {
            CurveKind::ForceVelocity => self
                .force_velocity
                .points(ForceVelocityParams::control_points),
            CurveKind::ActiveForceLength => self
                .active_force_length
                .points(ActiveForceLengthParams::control_points),
            CurveKind::PassiveForceLength => self
                .passive_force_length
                .points(PassiveForceLengthParams::control_points),
        }
    }

    /// Whether a curve is given by its parameters (else by its points).
    pub fn is_parametric(&self, kind: CurveKind) -> bool {
        match kind {
            CurveKind::ForceVelocity => matches!(self.force_velocity, CurveSpec::Params(_)),
            CurveKind::ActiveForceLength => {
                matches!(self.active_force_length, CurveSpec::Params(_))
            }
            CurveKind::PassiveForceLength => {
                matches!(self.passive_force_length, CurveSpec::Params(_))
            }
        }
    }
}

/// `[solver]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSection {
    /// "bdf" or "adams".
    pub method: Method,
    /// Newton (dense, analytic Jacobian) or fixed-point iteration.
    pub nonlinear: Nonlinear,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance in units of each quantity's natural scale (1 for a, l0 for x,
    /// l0 eps0 for xdot, F0 l0 for the work).
    pub atol: f64,
    /// Steady-state tolerance (see README); at least 100 rtol.
    pub steady_tol: f64,
    /// Cycles simulated at most.
    pub max_cycles: u32,
    /// Simulate at least this many cycles, steady or not.
    pub min_cycles: u32,
    /// Step limit between two restarts.
    pub max_steps: i64,
    /// Put the work quadrature under error control.
    pub quad_err_con: bool,
    /// Locate every curve breakpoint by root finding and restart the integrator there; with
    /// false the integrator steps through them under error control. Turns (v_m = 0) are
    /// located and restarted at either way (see `turn_restart`).
    pub kink_restart: bool,
    /// Restart the integrator at every located turn (v_m = 0, where the force-velocity
    /// curve's two branches join at vh = 0); with false a turn is still located and reported,
    /// and the integrator goes on with its step history.
    pub turn_restart: bool,
    /// How the steady cycle is found: "cycling" (cycle after cycle from rest) or "shooting"
    /// (Newton on the one-period map with the monodromy matrix from forward sensitivities;
    /// falls back to cycling, saying so, when Newton fails).
    pub periodic: crate::sim::Periodic,
    /// Largest method order (default: CVODE's, 5 for BDF, 12 for Adams).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_order: Option<i32>,
    /// Largest step, in units of the cycle period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            method: Method::Bdf,
            nonlinear: Nonlinear::Newton,
            rtol: 1e-10,
            atol: 1e-10,
            steady_tol: 1e-8,
            max_cycles: 500,
            min_cycles: 0,
            max_steps: 100_000,
            quad_err_con: true,
            kink_restart: true,
            turn_restart: true,
            periodic: crate::sim::Periodic::Accelerated,
            max_order: None,
            max_step: None,
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSection {
    /// Uniform output times per cycle, t = (n + j/N) T for j = 0..N-1.
    pub samples_per_cycle: u32,
    /// Also keep the time series of the whole run from rest, cycle by cycle.
    pub whole_run: bool,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            samples_per_cycle: 200,
            whole_run: false,
        }
    }
}

/// The bounds on accepted values that keep a run's time and memory sane (README,
/// "Configuration").
pub struct Limits {
    /// Largest `solver.max_cycles`.
    pub max_cycles: u32,
    /// Largest `solver.max_steps` (steps between two restarts).
    pub max_steps: i64,
    /// Largest `output.samples_per_cycle`.
    pub samples_per_cycle: u32,
    /// Most samples a run may store (samples per cycle, times the cycles with
    /// `output.whole_run`).
    pub samples: u64,
    /// The range of `muscle.tau_act` (s).
    pub tau_act: (f64, f64),
    /// Most pulses per on-window of a pulse train.
    pub pulses_per_cycle: u64,
    /// Largest |coordinate| of a curve's control point (normalised quantities).
    pub curve_coordinate: f64,
}

/// The bounds in force.
pub const LIMITS: Limits = Limits {
    max_cycles: 100_000,
    max_steps: 100_000_000,
    samples_per_cycle: 1_000_000,
    samples: 10_000_000,
    tau_act: (1e-6, 1e6),
    pulses_per_cycle: 10_000,
    curve_coordinate: 1e3,
};

/// A deserializer's message for the user: on one line, the Rust type names it expects in
/// words (serde says "expected u32", "expected f64"), and the closest expected name
/// suggested after an unknown one ([`with_suggestion`]).
pub fn serde_message(message: &str) -> String {
    const TYPES: [(&str, &str); 12] = [
        ("u8", "an integer from 0 to 255"),
        ("u16", "an integer from 0 to 65535"),
        ("u32", "an integer from 0 to 4294967295"),
        ("u64", "an integer from 0 to 18446744073709551615"),
        ("usize", "an integer from 0 to 18446744073709551615"),
        ("i8", "an integer from -128 to 127"),
        ("i16", "an integer from -32768 to 32767"),
        ("i32", "an integer from -2147483648 to 2147483647"),
        ("i64", "an integer"),
        ("f32", "a number"),
        ("f64", "a number"),
        ("a boolean", "true or false"),
    ];
    let mut text = message.trim().replace('\n', " ");
    // serde writes a float it refuses with every digit ("floating point `1000...0.0`").
    const FLOAT: &str = "floating point `";
    if let Some(at) = text.find(FLOAT) {
        let start = at + FLOAT.len();
        if let Some(len) = text[start..].find('`') {
            if let Ok(v) = text[start..start + len].parse::<f64>() {
                text.replace_range(start..start + len, &crate::model::param::fmt_float(v));
            }
        }
    }
    if let Some(at) = text.rfind(", expected ") {
        let tail = &text[at + ", expected ".len()..];
        if let Some((_, plain)) = TYPES.iter().find(|(t, _)| *t == tail) {
            text = format!("{}, expected {plain}", &text[..at]);
        }
    }
    with_suggestion(&text)
}

/// serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant ...") with the
/// closest expected name appended as a suggestion, when one is close.
pub fn with_suggestion(message: &str) -> String {
    let Some(rest) = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))
    else {
        return message.to_string();
    };
    let Some((given, expected)) = rest.split_once('`') else {
        return message.to_string();
    };
    let best = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|c| (strsim::damerau_levenshtein(given, c), c))
        .min();
    match best {
        // Close: at most a third of the name's letters wrong (one in a short name).
        Some((d, c)) if d > 0 && d <= given.chars().count().div_ceil(3).max(1) => {
            format!("{message} (did you mean `{c}`?)")
        }
        _ => message.to_string(),
    }
}

/// A spec file (sweep spec, targets file) parsed into `T`: one line naming the file and the
/// entry at fault (`axis 2.linspace.num`: tables counted from 1, as other messages do).
pub fn parse_spec_file<T: serde::de::DeserializeOwned>(text: &str, name: &str) -> Result<T, Error> {
    // Parsed to a table first, then typed from it: the document deserializer took only the
    // first two numbers of `bounds = [0, 1, 1.5]` for a `[f64; 2]` and dropped the rest,
    // where the table's deserializer refuses the length (as the config's own path does).
    let table: toml::Table = toml::from_str(text).map_err(|e: toml::de::Error| {
        Error::config(
            Origin::File(name.into()),
            None,
            e.message().trim().replace('\n', " "),
        )
    })?;
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let inner = serde_message(e.into_inner().message());
        // Paths read like axis[2].linspace.num; count from 1 as in other messages.
        let path = renumber(&path);
        let key = (path != ".").then_some(path.as_str());
        Error::config(
            Origin::File(name.into()),
            key,
            if path == "." {
                inner
            } else {
                format!("{path}: {inner}")
            },
        )
    })
}

/// `axis[0].zip[1]` -> `axis 1.zip 2`: serde_path_to_error's 0-based indices become 1-based.
fn renumber(path: &str) -> String {
    let mut out = String::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '[' {
            let mut num = String::new();
            while let Some(&d) = chars.peek() {
                chars.next();
                if d == ']' {
                    break;
                }
                num.push(d);
            }
            match num.parse::<usize>() {
                Ok(n) => out += &format!(" {}", n + 1),
                Err(_) => out += &format!("[{num}]"),
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// The text of an input file, and its name for messages: `-` is standard input, named
/// "(stdin)". `what` names the kind of file in an error.
pub fn read_input(path: &std::path::Path, what: &str) -> Result<(String, String), Error> {
    if path.as_os_str() == "-" {
        let text = crate::io::read::read_stdin_string(crate::io::read::TEXT_LIMIT)
            .map_err(|e| Error::input_from("(stdin)", format!("cannot read the {what}"), e))?;
        return Ok((text, "(stdin)".into()));
    }
    let text = crate::io::read::read_limited_string(path, crate::io::read::TEXT_LIMIT)
        .map_err(|e| Error::input_from(path, format!("cannot read {what}"), e))?;
    Ok((text, path.display().to_string()))
}

/// A parsed configuration with where it came from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    /// The configuration: the file with the `--set` overrides and the assigned values applied.
    pub config: Config,
    /// The file's text, verbatim.
    pub source_text: String,
    /// The file name, for messages.
    pub source_name: String,
    /// The `--set` overrides applied, as given.
    pub overrides: Vec<String>,
    /// Parameters set since through [`LoadedConfig::with_values`] (by an optimiser), in order.
    pub assigned: Vec<(Param, f64)>,
    /// Whether the file itself has an `[oscillator]` table (for [`LoadedConfig::unused`]).
    oscillator_in_file: bool,
}

/// The config field of a declared parameter.
enum Slot<'a> {
    Plain(&'a mut f64),
    /// An optional key (None: its default applies).
    Optional(&'a mut Option<f64>),
}

impl Slot<'_> {
    fn set(self, value: f64) {
        match self {
            Slot::Plain(v) => *v = value,
            Slot::Optional(v) => *v = Some(value),
        }
    }
}

/// The field of each declared parameter: the one place that ties a declaration
/// ([`LoadedConfig::declared_params`]) to the [`Config`] struct (a test checks that each key
/// agrees with what `--set KEY=VALUE` sets). `$plain` and `$optional` wrap a plain and an
/// optional field.
macro_rules! param_field {
    ($c:expr, $p:expr, $plain:ident, $optional:ident) => {{
        use crate::model::muscle as m;
        use crate::model::oscillator as o;
        use crate::sim::excitation as e;
        match *$p {
            m::L0 => $plain!($c.muscle.l0),
            m::SIGMA0 => $plain!($c.muscle.sigma0),
            m::RHO => $plain!($c.muscle.rho),
            m::ASPECT_RATIO => $plain!($c.muscle.aspect_ratio),
            m::STRAIN_RATE_MAX => $plain!($c.muscle.strain_rate_max),
            m::TAU_ACT => $optional!($c.muscle.tau_act),
            m::BETA => $plain!($c.muscle.beta),
            m::LAMBDA => $plain!($c.scaling.lambda),
            o::C1 => $plain!($c.oscillator.c1),
            o::C2 => $plain!($c.oscillator.c2),
            o::C3 => $plain!($c.oscillator.c3),
            o::F_D => $optional!($c.oscillator.f_d),
            e::FREQUENCY => $plain!($c.excitation.frequency),
            e::DUTY => $plain!($c.excitation.duty),
            e::U_MAX => $plain!($c.excitation.u_max),
            e::PULSE_FREQUENCY => $optional!($c.excitation.pulse_frequency),
            e::PULSE_WIDTH => $optional!($c.excitation.pulse_width),
            _ => None,
        }
    }};
}

impl Config {
    /// The value given for a declared parameter (None for an optional key left to its
    /// default, or an undeclared parameter).
    fn value(&self, p: &Param) -> Option<f64> {
        macro_rules! plain {
            ($f:expr) => {
                Some($f)
            };
        }
        macro_rules! optional {
            ($f:expr) => {
                $f
            };
        }
        param_field!(self, p, plain, optional)
    }

    fn slot(&mut self, p: &Param) -> Option<Slot<'_>> {
        macro_rules! plain {
            ($f:expr) => {
                Some(Slot::Plain(&mut $f))
            };
        }
        macro_rules! optional {
            ($f:expr) => {
                Some(Slot::Optional(&mut $f))
            };
        }
        param_field!(self, p, plain, optional)
    }
}

/// Parses `SECTION.KEY=VALUE`; VALUE is TOML, and a bare word is taken as a string.
fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), Error> {
    let err = |m: String| Error::config(Origin::Set(spec.to_string()), None, m);
    let (path, value) = spec
        .split_once('=')
        .ok_or_else(|| err("expected SECTION.KEY=VALUE".into()))?;
    let path = path.trim();
    let value_text = value.trim();
    let parts: Vec<&str> = path.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(err("expected SECTION.KEY=VALUE".into()));
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value_text}")) {
        Ok(mut t) if t.len() == 1 => t.remove("v").expect("parsed key"),
        // `0.02\nsigma0 = -1` parses as two keys: the text after the first value would be
        // dropped without a word.
        Ok(_) => {
            return Err(err(format!(
                "value `{}` is more than one TOML value: give one value per --set",
                value_text.escape_debug()
            )))
        }
        Err(_)
            if !value_text.is_empty()
                && value_text
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') =>
        {
            toml::Value::String(value_text.to_string())
        }
        Err(_) => return Err(err(format!("value `{value_text}` is not a TOML value"))),
    };
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| err(format!("`{p}` is not a section")))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// A number as a user would write it: 1e-9 rather than 0.000000001.
fn num(v: f64) -> String {
    crate::model::param::fmt_value(v)
}

/// Where the value of `key` came from: the last `--set` that gave it (or a part of it, or a
/// section containing it), else the file.
fn origin(source_name: &str, overrides: &[String], key: &str) -> Origin {
    overrides
        .iter()
        .rev()
        .find(|o| {
            let k = crate::error::override_key(o);
            key == k || key.starts_with(&format!("{k}.")) || k.starts_with(&format!("{key}."))
        })
        .map_or_else(
            || Origin::File(source_name.to_string()),
            |o| Origin::Set(o.clone()),
        )
}

/// Line and column (1-based) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl LoadedConfig {
    /// Parses TOML text (named `source_name` in messages) with `--set` overrides, then validates.
    pub fn from_text(text: &str, source_name: &str, overrides: &[String]) -> Result<Self, Error> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let (l, c) = line_col(text, s.start);
                    format!("line {l}, column {c}: ")
                })
                .unwrap_or_default();
            Error::config(
                Origin::File(source_name.into()),
                None,
                format!("{at}{}", e.message().trim().replace('\n', " ")),
            )
        })?;
        let oscillator_in_file = table.contains_key("oscillator");
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let config: Config =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let path = e.path().to_string();
                let inner = serde_message(e.into_inner().message());
                let key = (path != ".").then_some(path.as_str());
                Error::config(
                    origin(source_name, overrides, &path),
                    key,
                    if path == "." {
                        inner
                    } else {
                        format!("{path}: {inner}")
                    },
                )
            })?;
        let loaded = LoadedConfig {
            config,
            source_text: text.to_string(),
            source_name: source_name.to_string(),
            overrides: overrides.to_vec(),
            assigned: vec![],
            oscillator_in_file,
        };
        loaded.validate()?;
        Ok(loaded)
    }

    /// Reads and parses a config file.
    pub fn from_file(path: &std::path::Path, overrides: &[String]) -> Result<Self, Error> {
        let (text, name) = read_input(path, "config")?;
        Self::from_text(&text, &name, overrides)
    }

    /// A config file, or the defaults when there is none (for the commands whose CONFIG is
    /// optional).
    pub fn from_optional_file(
        path: Option<&std::path::Path>,
        overrides: &[String],
    ) -> Result<Self, Error> {
        match path {
            Some(p) => Self::from_file(p, overrides),
            None => Self::from_text("", "(defaults)", overrides),
        }
    }

    /// The defaults alone (no file).
    pub fn defaults() -> Self {
        LoadedConfig {
            config: Config::default(),
            source_text: String::new(),
            source_name: "(defaults)".into(),
            overrides: vec![],
            assigned: vec![],
            oscillator_in_file: false,
        }
    }

    fn origin(&self, key: &str) -> Origin {
        if let Some((_, v)) = self.assigned.iter().rev().find(|(p, _)| p.key == key) {
            return Origin::Set(format!("{key}={v:e}"));
        }
        origin(&self.source_name, &self.overrides, key)
    }

    /// Where a value that follows from `keys` came from: the `--set` of one of them (the last
    /// in `keys` given by one), else the file (whose values alone were then at fault).
    fn origin_of_any<'k>(&self, keys: impl IntoIterator<Item = &'k str>) -> Origin {
        keys.into_iter()
            .map(|k| self.origin(k))
            .filter(|o| matches!(o, Origin::Set(_)))
            .last()
            .unwrap_or_else(|| Origin::File(self.source_name.clone()))
    }

    /// [`Self::bad`] for a rule between `key` and `others`: the origin is a `--set` of any of
    /// them (of `key` first), so that the key the user changed is the one named as the
    /// cause's source, whichever side of the rule its value is on.
    fn bad_between(
        &self,
        key: &str,
        others: &[&str],
        value: impl std::fmt::Display,
        allowed: &str,
    ) -> Error {
        Error::config(
            self.origin_of_any(others.iter().copied().chain([key])),
            Some(key),
            format!("{key} = {value}: {allowed}"),
        )
    }

    fn bad(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> Error {
        Error::config(
            self.origin(key),
            Some(key),
            format!("{key} = {value}: {allowed}"),
        )
    }

    /// The table `[model.NAME]` of formulation `name` (empty when absent).
    fn table_of(&self, name: &str) -> toml::Table {
        match self.config.model.tables.get(name) {
            Some(toml::Value::Table(t)) => t.clone(),
            _ => toml::Table::new(),
        }
    }

    /// The selected formulation and its table, when `p` is one of its parameters.
    fn formulation_table(
        &self,
        p: &Param,
    ) -> Option<(&'static dyn formulation::Formulation, toml::Table)> {
        let f = formulation::find(&self.config.model.formulation)?;
        if !f.params().contains(p) {
            return None;
        }
        Some((f, self.table_of(f.name())))
    }

    /// The selected formulation (known after validation).
    pub fn formulation(&self) -> &'static dyn formulation::Formulation {
        formulation::find(&self.config.model.formulation).expect("validated formulation")
    }

    /// What this configuration gives that the selected formulation does not use, each as a
    /// sentence: the `[oscillator]` section and `--set oscillator...` where the formulation
    /// prescribes the length and so has no oscillator. A single run warns of them (they are
    /// valid: a sweep whose axis is the formulation sets them for the runs that use them).
    pub fn unused(&self) -> Vec<String> {
        let f = self.formulation();
        if f.uses_oscillator() {
            return vec![];
        }
        let why = format!(
            "formulation {} has no oscillator (its length is prescribed); not used",
            f.name()
        );
        let file = self
            .oscillator_in_file
            .then(|| format!("{}: [oscillator]: {why}", self.source_name));
        let sets = self.overrides.iter().filter_map(|o| {
            let k = crate::error::override_key(o);
            (k == "oscillator" || k.starts_with("oscillator.")).then(|| format!("--set {o}: {why}"))
        });
        file.into_iter().chain(sets).collect()
    }

    /// Every scalar parameter this configuration has: the selected formulation's (the root
    /// muscle's and, where its model has one, the oscillator's first), then the excitation's
    /// (the pulse train's when it has one).
    pub fn params(&self) -> Vec<Param> {
        let f = self.formulation();
        let own: Vec<Param> = if f.name() == formulation::ROOT || f.on_root() {
            MUSCLE_PARAMS
                .into_iter()
                .chain(
                    OSCILLATOR_PARAMS
                        .into_iter()
                        .filter(|_| f.uses_oscillator()),
                )
                .chain(f.params().iter().copied())
                .collect()
        } else {
            f.params().to_vec()
        };
        let pulses = self.config.excitation.pulse_frequency.is_some()
            || self.config.excitation.pulse_width.is_some();
        own.into_iter()
            .chain(EXCITATION_PARAMS)
            .chain(PULSE_PARAMS.into_iter().filter(|_| pulses))
            .collect()
    }

    /// Every parameter of the root model's sections and the excitation (the pulse train's
    /// included), in config order.
    pub fn declared_params() -> impl Iterator<Item = Param> {
        MUSCLE_PARAMS
            .into_iter()
            .chain(OSCILLATOR_PARAMS)
            .chain(EXCITATION_PARAMS)
            .chain(PULSE_PARAMS)
    }

    /// The value of a declared parameter as used: given, or its default (tau_act from
    /// Table 1, f_d retuned to f or the shipped optimum). None for an undeclared one.
    pub fn get(&self, p: &Param) -> Option<f64> {
        if let Some((f, table)) = self.formulation_table(p) {
            return f.get(&table, p);
        }
        if *p == TAU_ACT {
            return self.tau_act().ok();
        }
        if *p == F_D {
            return Some(self.f_d());
        }
        self.config.value(p)
    }

    /// A copy with declared parameters set to `values` (typed: no text is parsed), then
    /// validated as a whole. Recorded for provenance (see [`LoadedConfig::assigned`]).
    pub fn with_values(&self, values: &[(Param, f64)]) -> Result<LoadedConfig, Error> {
        let mut c = self.clone();
        for (p, v) in values {
            if let Some((f, _)) = c.formulation_table(p) {
                let key = p.key.rsplit('.').next().unwrap_or(p.key);
                let table = c
                    .config
                    .model
                    .tables
                    .entry(f.name())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let Some(t) = table.as_table_mut() {
                    t.insert(key.to_string(), toml::Value::Float(*v));
                }
            } else {
                let slot = c.config.slot(p).ok_or_else(|| {
                    Error::config(
                        Origin::Set(format!("{}={v:e}", p.key)),
                        Some(p.key),
                        format!("{} is not a parameter of this model", p.key),
                    )
                })?;
                slot.set(*v);
            }
            c.assigned.push((*p, *v));
        }
        c.validate()?;
        Ok(c)
    }

    fn validate(&self) -> Result<(), Error> {
        let c = &self.config;
        let m_tau = c.muscle.tau_act;
        let name = &c.model.formulation;
        let Some(f) = formulation::find(name) else {
            return Err(self.bad(
                "model.formulation",
                format!("{name:?}"),
                &format!("must be one of {:?}", formulation::names()),
            ));
        };
        for (k, v) in &c.model.tables {
            if k != f.name() || !v.is_table() {
                let key = format!("model.{k}");
                return Err(Error::config(
                    self.origin(&key),
                    Some(&key),
                    format!(
                        "{key}: not allowed here: [model] takes `formulation` and the table of the selected formulation, [model.{}]",
                        f.name()
                    ),
                ));
            }
        }
        let positive = |key: &str, v: f64| -> Result<(), Error> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.bad(key, num(v), "must be a finite number > 0"))
            }
        };
        // Every declared parameter against its domain (optional keys only when given).
        for p in Self::declared_params() {
            if let Some(v) = c.value(&p) {
                if !p.domain.contains(v) {
                    return Err(self.bad(p.key, num(v), &p.domain.describe()));
                }
            }
            if p == TAU_ACT {
                self.tau_act()?;
            }
        }
        let o = &c.oscillator;
        if o.f_d.is_some() && o.retune {
            return Err(Error::config(
                self.origin("oscillator.f_d"),
                Some("oscillator.f_d"),
                "oscillator.f_d is given but oscillator.retune = true sets f_d = f; give one of them",
            ));
        }
        for kind in CurveKind::ALL {
            let key = if c.curves.is_parametric(kind) {
                format!("curves.{}", kind.name())
            } else {
                format!("curves.{}.points", kind.name())
            };
            let err = |message: String| {
                Error::config(self.origin(&key), Some(&key), format!("{key}: {message}"))
            };
            let points = c.curves.points(kind).map_err(err)?;
            // Normalised lengths, velocities and forces: far beyond this is a typo, and the
            // plots' axes would not be drawable.
            if let Some(p) = points.iter().find(|p| {
                p.iter()
                    .any(|v| v.is_finite() && v.abs() > LIMITS.curve_coordinate)
            }) {
                return Err(err(format!(
                    "control point ({}, {}): every coordinate must be within +-{} (normalised quantities)",
                    num(p[0]),
                    num(p[1]),
                    LIMITS.curve_coordinate
                )));
            }
            build_curve(kind, &points).map_err(|e| err(e.message))?;
        }
        let v = &c.solver;
        if !(v.rtol.is_finite() && v.rtol > 0.0 && v.rtol < 1.0) {
            return Err(self.bad("solver.rtol", num(v.rtol), "must be in (0, 1)"));
        }
        if v.rtol < 1e-14 {
            return Err(self.bad(
                "solver.rtol",
                num(v.rtol),
                "must be >= 1e-14 (below that, double precision cannot deliver it)",
            ));
        }
        positive("solver.atol", v.atol)?;
        positive("solver.steady_tol", v.steady_tol)?;
        // Both are fractions of a natural scale (atol: each state's; steady_tol: the state's
        // and P*'s): at 1 or more any answer passes.
        for (key, v) in [("solver.atol", v.atol), ("solver.steady_tol", v.steady_tol)] {
            if v >= 1.0 {
                return Err(self.bad(
                    key,
                    num(v),
                    "must be < 1: it is a fraction of each quantity's natural scale, and at 1 or more any answer passes",
                ));
            }
        }
        // 100 * rtol rounded (1e-11 from 1e-13 is 1.0000000000000001e-11): equality within
        // a few ulps is equality.
        if v.steady_tol < 100.0 * v.rtol * (1.0 - 4.0 * f64::EPSILON) {
            return Err(self.bad_between(
                "solver.steady_tol",
                &["solver.rtol"],
                num(v.steady_tol),
                &format!(
                    "must be >= 100 * solver.rtol = {}: below that the cycle-to-cycle change is integration noise and steadiness is met only by chance",
                    // Shown to 12 digits: 1e-11, not 1.0000000000000001e-11.
                    num(format!("{:.11e}", 100.0 * v.rtol)
                        .parse()
                        .unwrap_or(100.0 * v.rtol))
                ),
            ));
        }
        if v.max_cycles < 2 {
            return Err(self.bad(
                "solver.max_cycles",
                v.max_cycles,
                "must be >= 2 (steadiness compares two cycles)",
            ));
        }
        if v.min_cycles > v.max_cycles {
            return Err(self.bad_between(
                "solver.min_cycles",
                &["solver.max_cycles"],
                v.min_cycles,
                &format!("must be <= solver.max_cycles = {}", v.max_cycles),
            ));
        }
        if v.max_cycles > LIMITS.max_cycles {
            return Err(self.bad(
                "solver.max_cycles",
                v.max_cycles,
                &format!(
                    "must be <= {} (a bound that keeps a run's time sane)",
                    LIMITS.max_cycles
                ),
            ));
        }
        if !(1..=LIMITS.max_steps).contains(&v.max_steps) {
            return Err(self.bad(
                "solver.max_steps",
                v.max_steps,
                &format!(
                    "must be in 1..={} (a bound that keeps a run's time sane)",
                    LIMITS.max_steps
                ),
            ));
        }
        if let Some(q) = v.max_order {
            let hi = match v.method {
                Method::Bdf => 5,
                Method::Adams => 12,
            };
            if !(1..=hi).contains(&q) {
                return Err(self.bad(
                    "solver.max_order",
                    q,
                    &format!("must be in 1..={hi} for this method"),
                ));
            }
        }
        if let Some(h) = v.max_step {
            positive("solver.max_step", h)?;
        }
        if !(2..=LIMITS.samples_per_cycle).contains(&c.output.samples_per_cycle) {
            return Err(self.bad(
                "output.samples_per_cycle",
                c.output.samples_per_cycle,
                &format!("must be in 2..={}", LIMITS.samples_per_cycle),
            ));
        }
        let stored = u64::from(c.output.samples_per_cycle)
            * if c.output.whole_run {
                u64::from(v.max_cycles)
            } else {
                1
            };
        if stored > LIMITS.samples {
            return Err(self.bad_between(
                "output.whole_run",
                &["output.samples_per_cycle", "solver.max_cycles"],
                "true",
                &format!(
                    "with output.samples_per_cycle = {} and solver.max_cycles = {} it may store {stored} samples; at most {} (about 1 GB) are allowed",
                    c.output.samples_per_cycle, v.max_cycles, LIMITS.samples
                ),
            ));
        }
        if let Some(t) = m_tau {
            if !(LIMITS.tau_act.0..=LIMITS.tau_act.1).contains(&t) {
                return Err(self.bad(
                    "muscle.tau_act",
                    num(t),
                    &format!(
                        "must be in [{:e}, {:e}] s (a bound that keeps the activation's stiffness, and so a run's time, sane)",
                        LIMITS.tau_act.0, LIMITS.tau_act.1
                    ),
                ));
            }
        }
        if f.name() == formulation::ROOT || f.on_root() {
            self.validate_derived(f.uses_oscillator())?;
        }
        let model = if f.name() == formulation::ROOT {
            Box::new(self.build_root()?) as Box<dyn Model>
        } else {
            f.build(&self.table_of(f.name()), self).map_err(|e| {
                let key = match &e.key {
                    Some(k) => format!("model.{}.{k}", f.name()),
                    None => format!("model.{}", f.name()),
                };
                let others: Vec<String> = e
                    .others
                    .iter()
                    .map(|k| format!("model.{}.{k}", f.name()))
                    .collect();
                Error::config(
                    self.origin_of_any(others.iter().map(String::as_str).chain([key.as_str()])),
                    Some(&key),
                    format!("{key}: {}", e.message),
                )
            })?
        };
        self.validate_tolerances(&*model)?;
        self.validate_excitation()
    }

    /// The absolute tolerances are atol times the model's natural scales (its states' and the
    /// work's, as [`LoadedConfig::settings`] forms them): one that underflows is an error
    /// weight CVODE refuses (or, subnormal, a tolerance without digits).
    fn validate_tolerances(&self, model: &dyn Model) -> Result<(), Error> {
        let atol = self.config.solver.atol;
        let states = model.states().iter().map(|s| {
            (
                format!(
                    "natural scale of {} ({})",
                    s.quantity.name, s.quantity.units
                ),
                s.scale,
            )
        });
        let work = std::iter::once(("work scale F0 l0".to_string(), model.work_scale()));
        // The scales follow from the muscle's size and strength: a --set of one of those
        // (or of atol) is named, not the file's atol.
        let from = [
            "muscle.l0",
            "muscle.sigma0",
            "muscle.aspect_ratio",
            "muscle.strain_rate_max",
            "scaling.lambda",
        ];
        for (what, scale) in states.chain(work) {
            let tol = atol * scale;
            if !tol.is_normal() {
                return Err(self.bad_between(
                    "solver.atol",
                    &from,
                    num(atol),
                    &format!(
                        "times the {what} = {} is {}, not a normal double (>= 2.2e-308): raise solver.atol, or bring the muscle's size and strength (muscle.l0, muscle.sigma0, muscle.aspect_ratio, muscle.strain_rate_max, scaling.lambda) into a usable range",
                        num(scale),
                        num(tol)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Every value may be in range while what is computed from them is not (l0 = 1e308 gives
    /// an infinite area): the derived parameters must be finite, positive and normal. The
    /// oscillator's only `with_oscillator`: a formulation that prescribes the length has
    /// none, and its `[oscillator]` values, unused, are not refused for what they would give.
    fn validate_derived(&self, with_oscillator: bool) -> Result<(), Error> {
        let c = &self.config;
        let model = self.root_parts()?;
        let g = model.muscle.geometry;
        let o = model.oscillator;
        let from_muscle = "muscle.l0, muscle.sigma0, muscle.rho, muscle.aspect_ratio, muscle.strain_rate_max, scaling.lambda";
        let from_oscillator = "oscillator.c1, oscillator.c2, oscillator.c3, oscillator.f_d, muscle.l0, muscle.sigma0, muscle.rho, muscle.aspect_ratio, muscle.strain_rate_max, scaling.lambda";
        let muscle = [
            ("cross-sectional area A", g.area, from_muscle),
            ("isometric force F0", g.f0, from_muscle),
            ("muscle mass m_m", g.mass, from_muscle),
            ("velocity scale l0 eps0", g.v_scale, from_muscle),
        ];
        let oscillator = [
            ("oscillator mass m", o.m, from_oscillator),
            ("oscillator stiffness k", o.k, from_oscillator),
            ("oscillator damping b", o.b, from_oscillator),
        ];
        let oscillator = if with_oscillator {
            &oscillator[..]
        } else {
            &[]
        };
        // Normal, not only > 0: a subnormal F0 or m_m (sigma0 or rho = 1e-308) has lost its
        // digits, and P* = f W / m_m overflows.
        for &(what, v, from) in muscle.iter().chain(oscillator) {
            if !(v.is_normal() && v > 0.0) {
                return Err(Error::config(
                    self.origin_of_any(from.split(", ")),
                    None,
                    format!(
                        "the derived {what} = {}: must be finite, > 0 and a normal double (>= 2.2e-308) (it follows from {from}; one of them is out of a usable range)",
                        num(v)
                    ),
                ));
            }
        }
        if !with_oscillator {
            return Ok(());
        }
        if !o.x0.is_finite() {
            return Err(self.bad(
                "oscillator.c3",
                num(c.oscillator.c3),
                "gives a non-finite x0",
            ));
        }
        // The muscle only pulls, towards its own shortening, as the spring pulls towards x0:
        // with the rest position at or beyond l_tot the muscle would pass through zero length.
        if !(g.l_tot - o.x0 > 0.0) {
            return Err(self.bad(
                "oscillator.c3",
                num(c.oscillator.c3),
                "must be < 2: the oscillator rests at x0 = c3 (l_tot - l0) = c3 l0, where the muscle, l_tot - x0 = (2 - c3) l0 long, would have no length",
            ));
        }
        Ok(())
    }

    /// Each phase of the excitation must be long enough to tell its edges apart.
    fn validate_excitation(&self) -> Result<(), Error> {
        let c = &self.config;
        // The shorter phase, in seconds, against the resolution of the times of late cycles.
        let e = &c.excitation;
        let phase = e.duty.min(1.0 - e.duty) / e.frequency;
        let t_end = c.solver.max_cycles as f64 / e.frequency;
        if !(phase > 1e3 * f64::EPSILON * t_end.max(1.0)) || !(phase >= 1e-9) {
            // Any of the three keys may be the one a --set made wrong.
            return Err(self.bad_between(
                "excitation.frequency",
                &["solver.max_cycles", "excitation.duty"],
                num(e.frequency),
                &format!(
                    "with duty {} the shorter phase lasts {} s; it must be at least 1e-9 s and resolvable at t = {} s",
                    num(e.duty),
                    num(phase),
                    num(t_end)
                ),
            ));
        }
        self.validate_pulses(t_end)
    }

    /// The pulse train: both keys or neither, w <= 1/f_p, a bounded number of pulses, and
    /// every piece of the schedule long enough to tell its edges apart.
    fn validate_pulses(&self, t_end: f64) -> Result<(), Error> {
        let e = &self.config.excitation;
        let (fp, w) = match (e.pulse_frequency, e.pulse_width) {
            (None, None) => return Ok(()),
            (Some(fp), Some(w)) => (fp, w),
            (given, _) => {
                let (key, other) = if given.is_some() {
                    ("excitation.pulse_frequency", "excitation.pulse_width")
                } else {
                    ("excitation.pulse_width", "excitation.pulse_frequency")
                };
                return Err(Error::config(
                    self.origin(key),
                    Some(key),
                    format!(
                        "{key} is given without {other}: give both (a pulse train in the on-window) or neither (the square wave)"
                    ),
                ));
            }
        };
        if w > 1.0 / fp {
            return Err(self.bad_between(
                "excitation.pulse_width",
                &["excitation.pulse_frequency"],
                num(w),
                &format!(
                    "must be <= 1/excitation.pulse_frequency = {} s (w = 1/f_p: the pulses touch, the square wave)",
                    num(1.0 / fp)
                ),
            ));
        }
        let wave = self.wave();
        let k = wave.pulses_per_cycle();
        if k > LIMITS.pulses_per_cycle {
            return Err(self.bad_between(
                "excitation.pulse_frequency",
                &["excitation.frequency", "excitation.duty"],
                num(fp),
                &format!(
                    "gives {k} pulses per on-window (D f_p / f); at most {} are allowed (a bound that keeps a run's time sane)",
                    LIMITS.pulses_per_cycle
                ),
            ));
        }
        let mut t = 0.0;
        for piece in wave.pieces(0) {
            let len = piece.t_end - t;
            if !(len > 1e3 * f64::EPSILON * t_end.max(1.0)) || !(len >= 1e-9) {
                let what = if piece.on {
                    "a pulse"
                } else {
                    "a gap between pulses"
                };
                return Err(self.bad_between(
                    "excitation.pulse_width",
                    &[
                        "solver.max_cycles",
                        "excitation.frequency",
                        "excitation.duty",
                        "excitation.pulse_frequency",
                    ],
                    num(w),
                    &format!(
                        "with excitation.pulse_frequency = {} and the window D T = {} s, {what} ending at {} s lasts {} s; every pulse and gap must last at least 1e-9 s and be resolvable at t = {} s",
                        num(fp),
                        num(wave.duty * wave.period()),
                        num(piece.t_end),
                        num(len),
                        num(t_end)
                    ),
                ));
            }
            t = piece.t_end;
        }
        Ok(())
    }

    /// The excitation `[excitation]` describes (validated: both pulse keys or neither).
    pub fn wave(&self) -> SquareWave {
        let e = &self.config.excitation;
        SquareWave {
            frequency: e.frequency,
            duty: e.duty,
            u_max: e.u_max,
            pulses: match (e.pulse_frequency, e.pulse_width) {
                (Some(frequency), Some(width)) => Some(PulseTrain { frequency, width }),
                _ => None,
            },
        }
    }

    /// tau_act as given, or Table 1's value for eps0 = 5 or 10.
    pub fn tau_act(&self) -> Result<f64, Error> {
        let m = &self.config.muscle;
        match m.tau_act {
            Some(t) => Ok(t),
            None if m.strain_rate_max == 5.0 => Ok(0.045),
            None if m.strain_rate_max == 10.0 => Ok(0.025),
            None => Err(Error::config(
                self.origin("muscle.strain_rate_max"),
                Some("muscle.tau_act"),
                format!(
                    "muscle.tau_act is required for muscle.strain_rate_max = {} (Table 1 gives it only for 5 and 10 1/s)",
                    num(m.strain_rate_max)
                ),
            )),
        }
    }

    /// f_d as used: given, retuned to f, or the default.
    pub fn f_d(&self) -> f64 {
        let o = &self.config.oscillator;
        if o.retune {
            self.config.excitation.frequency
        } else {
            o.f_d.unwrap_or(DEFAULT_F_D)
        }
    }

    /// What the gradient of P* differentiates by for `model`: with `oscillator.retune`, f_d
    /// follows f.
    pub fn param_sens(&self, model: &dyn Model) -> crate::sim::period_map::ParamSens {
        let follow = if self.config.oscillator.retune {
            model
                .sensitivity_params()
                .iter()
                .position(|p| *p == F_D)
                .into_iter()
                .collect()
        } else {
            vec![]
        };
        crate::sim::period_map::ParamSens {
            follow_frequency: follow,
        }
    }

    /// The model this configuration describes: the selected formulation's.
    pub fn build_model(&self) -> Result<Box<dyn Model>, Error> {
        let f = self.formulation();
        if f.name() == formulation::ROOT {
            return Ok(Box::new(self.build_root()?));
        }
        f.build(&self.table_of(f.name()), self).map_err(|e| {
            Error::config(
                Origin::File(self.source_name.clone()),
                e.key.as_deref(),
                e.message,
            )
        })
    }

    /// The root model of the paper ([`formulation::Root`]), for what is specific to it (its
    /// curves, Table 3). An error when the config selects another formulation.
    pub fn build_root(&self) -> Result<MuscleOscillator, Error> {
        let c = &self.config;
        if c.model.formulation != formulation::ROOT {
            return Err(Error::config(
                self.origin("model.formulation"),
                Some("model.formulation"),
                format!(
                    "model.formulation = {:?}: this needs the root model (formulation = \"root\")",
                    c.model.formulation
                ),
            ));
        }
        self.root_parts()
    }

    /// The root model's muscle and oscillator as the `[muscle]`, `[oscillator]`, `[curves]`
    /// and `[scaling]` sections give them, whatever the formulation: what a formulation
    /// built on the root model ([`formulation::Formulation::on_root`]) starts from.
    pub fn root_parts(&self) -> Result<MuscleOscillator, Error> {
        let c = &self.config;
        let m = &c.muscle;
        let params = MuscleParams {
            l0: m.l0,
            sigma0: m.sigma0,
            rho: m.rho,
            aspect_ratio: m.aspect_ratio,
            strain_rate_max: m.strain_rate_max,
            lambda: c.scaling.lambda,
        };
        let pts = |k| {
            c.curves
                .points(k)
                .map_err(|m| Error::config(Origin::File(self.source_name.clone()), None, m))
        };
        let curves = MuscleCurves::new(
            &pts(CurveKind::ForceVelocity)?,
            &pts(CurveKind::ActiveForceLength)?,
            &pts(CurveKind::PassiveForceLength)?,
        )
        .map_err(|e| Error::config(Origin::File(self.source_name.clone()), None, e.to_string()))?;
        let activation = Activation {
            tau_act: self.tau_act()?,
            beta: m.beta,
        };
        let root = params.root_geometry();
        let o = &c.oscillator;
        let oscillator = Oscillator::from_coefficients(
            o.c1,
            o.c2,
            o.c3,
            self.f_d(),
            root.f0,
            root.l0,
            params.lambda,
        );
        Ok(
            MuscleOscillator::new(Muscle::new(params, activation, curves), oscillator)
                .with_coefficients(crate::model::system::OscillatorCoefficients {
                    c1: o.c1,
                    c2: o.c2,
                    c3: o.c3,
                    f_d: self.f_d(),
                }),
        )
    }

    /// Simulation settings for `model`: absolute tolerances are `solver.atol` times each
    /// state's natural scale, and the work's tolerance is `atol` times F0 l0.
    pub fn settings(&self, model: &dyn Model) -> Settings {
        let c = &self.config;
        let v = &c.solver;
        let wave = self.wave();
        Settings {
            wave,
            solver: SolverOptions {
                method: v.method,
                nonlinear: v.nonlinear,
                rtol: v.rtol,
                atol: model.states().iter().map(|s| v.atol * s.scale).collect(),
                quad_rtol: v.rtol,
                quad_atol: vec![v.atol * model.work_scale()],
                quad_err_con: v.quad_err_con,
                max_steps: v.max_steps,
                max_order: v.max_order,
                init_step: None,
                max_step: v.max_step.map(|h| h * wave.period()),
                min_step: None,
                max_err_test_fails: None,
                max_conv_fails: None,
            },
            steady_tol: v.steady_tol,
            max_cycles: v.max_cycles,
            min_cycles: v.min_cycles,
            samples_per_cycle: c.output.samples_per_cycle,
            whole_run: c.output.whole_run,
            kink_restart: v.kink_restart,
            turn_restart: v.turn_restart,
            periodic: v.periodic,
        }
    }

    /// The effective configuration (defaults filled in, overrides applied) as TOML: the
    /// selected formulation's named choices and numeric parameters too, in its
    /// `[model.NAME]` table.
    pub fn effective_toml(&self) -> String {
        let mut c = self.config.clone();
        c.muscle.tau_act = self.tau_act().ok();
        if !c.oscillator.retune {
            c.oscillator.f_d = Some(self.f_d());
        }
        let f = self.formulation();
        if !f.params().is_empty() || !f.choices().is_empty() {
            let given = self.table_of(f.name());
            let mut table = given.clone();
            for (key, default) in f.choices() {
                table
                    .entry(key.to_string())
                    .or_insert_with(|| toml::Value::String(default.to_string()));
            }
            for p in f.params() {
                let short = p.key.rsplit('.').next().unwrap_or(p.key);
                if table.contains_key(short) {
                    continue;
                }
                if let Some(v) = f.get(&given, p) {
                    // A whole number as an integer (a segment count reads back as one).
                    let value = if v.fract() == 0.0 && v.abs() < 9.0e15 {
                        toml::Value::Integer(v as i64)
                    } else {
                        toml::Value::Float(v)
                    };
                    table.insert(short.to_string(), value);
                    // A parameter that applies only in another mode (a sawtooth's shortening
                    // fraction under a sine) stays out: the table must build as given.
                    if f.build(&table, self).is_err() {
                        table.remove(short);
                    }
                }
            }
            c.model
                .tables
                .insert(f.name().to_string(), toml::Value::Table(table));
        }
        toml::to_string(&c).expect("config serialises")
    }

    /// The configuration as TOML for reuse as a base config (the optimiser's and the
    /// calibration's results): like [`LoadedConfig::effective_toml`], but a tau_act that
    /// follows eps0 (Table 1) is left to follow it, so that overriding
    /// `muscle.strain_rate_max` on the result (as `table3` does) moves tau_act as it would
    /// have on the original config.
    pub fn reusable_toml(&self) -> String {
        let mut c = self.config.clone();
        if !c.oscillator.retune {
            c.oscillator.f_d = Some(self.f_d());
        }
        let note = match (c.muscle.tau_act, self.tau_act()) {
            (None, Ok(t)) => format!(
                "# muscle.tau_act is not set: it follows muscle.strain_rate_max (Table 1), {} s here\n",
                crate::model::param::fmt_value(t)
            ),
            _ => String::new(),
        };
        note + &toml::to_string(&c).expect("config serialises")
    }
}
