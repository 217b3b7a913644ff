//! The extension point, proved by a formulation that exists only in this file: a linear
//! oscillator driven by the square wave (two states, a known periodic solution). It is
//! registered at run time and then runs through the command line in this process
//! (`simulate -o`, `simulate --gradient`, shooting, `reference -o`, a two-point `sweep`), and
//! through the library's shooting and gradient, with no line of the crate changed for it.
//! Every number is checked against the closed form (matrix exponentials of the linear
//! system, independent of CVODE).
//!
//! The model: x'' = (F u(t) - k x - b x') / m with k = m w^2, b = 2 zeta m w, w = 2 pi f_n;
//! the driver's power F u x' is the integrand of the work.

use nalgebra::{DMatrixViewMut, Matrix2, Vector2};
use serde::Deserialize;
use std::path::Path;
use std::process::ExitCode;
use workloop::config::formulation::{register, Formulation, TableError};
use workloop::config::LoadedConfig;
use workloop::model::{Domain, Model, Param, Quantity, RootSpec, StateVar, WorkLoopAxes};
use workloop::sim::gradient::gradient;
use workloop::sim::shooting::{shoot, ShootingOptions};

// ---------------------------------------------------------------------------------------------
// The formulation: its parameters, its config table, its model.

const NAME: &str = "driven_oscillator";

const MASS: Param = Param {
    name: "mass",
    symbol: "m",
    key: "model.driven_oscillator.mass",
    units: "kg",
    long_name: "oscillating mass m",
    domain: Domain::Positive,
};
const F_N: Param = Param {
    name: "f_n",
    symbol: "f_n",
    key: "model.driven_oscillator.f_n",
    units: "Hz",
    long_name: "natural frequency f_n",
    domain: Domain::Positive,
};
const ZETA: Param = Param {
    name: "zeta",
    symbol: "zeta",
    key: "model.driven_oscillator.zeta",
    units: "1",
    long_name: "damping ratio zeta",
    domain: Domain::Positive,
};
const FORCE: Param = Param {
    name: "force",
    symbol: "F",
    key: "model.driven_oscillator.force",
    units: "N",
    long_name: "driving force F at u = 1",
    domain: Domain::Positive,
};
const PARAMS: [Param; 4] = [MASS, F_N, ZETA, FORCE];

/// `[model.driven_oscillator]`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct Table {
    mass: f64,
    f_n: f64,
    zeta: f64,
    force: f64,
}

impl Default for Table {
    fn default() -> Self {
        Table {
            mass: 0.01,
            f_n: 1.5,
            zeta: 0.3,
            force: 0.2,
        }
    }
}

impl Table {
    fn values(&self) -> [f64; 4] {
        [self.mass, self.f_n, self.zeta, self.force]
    }
}

const OBSERVABLES: [Quantity; 4] = [
    Quantity {
        name: "xn",
        units: "1",
        long_name: "displacement over the static deflection F/k",
    },
    Quantity {
        name: "vn",
        units: "1",
        long_name: "velocity over w F/k",
    },
    Quantity {
        name: "fn",
        units: "1",
        long_name: "driving force over F",
    },
    Quantity {
        name: "power",
        units: "W",
        long_name: "power of the driving force",
    },
];

struct DrivenOscillator {
    t: Table,
    w: f64,
    /// Static deflection F/k (m).
    xs: f64,
    states: [StateVar; 2],
    roots: Vec<RootSpec>,
}

impl DrivenOscillator {
    fn new(t: Table) -> Self {
        let w = 2.0 * std::f64::consts::PI * t.f_n;
        let xs = t.force / (t.mass * w * w);
        DrivenOscillator {
            t,
            w,
            xs,
            states: [
                StateVar {
                    quantity: Quantity {
                        name: "x",
                        units: "m",
                        long_name: "displacement",
                    },
                    scale: xs,
                },
                StateVar {
                    quantity: Quantity {
                        name: "v",
                        units: "m s-1",
                        long_name: "velocity",
                    },
                    scale: xs * w,
                },
            ],
            roots: vec![RootSpec {
                name: "v = 0 (turn)".into(),
                turn: true,
            }],
        }
    }
}

impl Model for DrivenOscillator {
    fn states(&self) -> &[StateVar] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn initial_state_description(&self) -> String {
        "x = 0, v = 0 at t = 0".into()
    }
    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let (m, w, z) = (self.t.mass, self.w, self.t.zeta);
        ydot[0] = y[1];
        ydot[1] = self.t.force * u / m - w * w * y[0] - 2.0 * z * w * y[1];
    }
    fn jacobian(&self, _y: &[f64], _u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -self.w * self.w;
        jac[(1, 1)] = -2.0 * self.t.zeta * self.w;
    }
    fn power(&self, y: &[f64], u: f64) -> f64 {
        self.t.force * u * y[1]
    }
    fn work_scale(&self) -> f64 {
        self.t.force * self.xs
    }
    fn muscle_mass(&self) -> f64 {
        self.t.mass
    }
    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }
    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        g[0] = y[1] / (self.xs * self.w);
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        out[0] = y[0] / self.xs;
        out[1] = y[1] / (self.xs * self.w);
        out[2] = u;
        out[3] = self.power(y, u);
    }
    // The length axis is a displacement about zero, not a muscle's l/l0.
    fn shortest_length(&self) -> Option<usize> {
        None
    }
    fn work_loop(&self) -> WorkLoopAxes {
        WorkLoopAxes {
            length: 0,
            velocity: 1,
            force: 2,
        }
    }
    fn name(&self) -> &'static str {
        NAME
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        PARAMS.into_iter().zip(self.t.values()).collect()
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        vec![(
            Quantity {
                name: "static_deflection",
                units: "m",
                long_name: "static deflection F/k",
            },
            self.xs,
        )]
    }
    fn sensitivity_params(&self) -> &[Param] {
        &PARAMS
    }
    fn d_rhs_d_param(&self, k: usize, y: &[f64], u: f64, out: &mut [f64]) {
        let (m, w, z, f) = (self.t.mass, self.w, self.t.zeta, self.t.force);
        let two_pi = 2.0 * std::f64::consts::PI;
        out[0] = 0.0;
        out[1] = match k {
            0 => -f * u / (m * m),
            1 => (-2.0 * w * y[0] - 2.0 * z * y[1]) * two_pi,
            2 => -2.0 * w * y[1],
            3 => u / m,
            _ => 0.0,
        };
    }
    fn d_power_d_param(&self, k: usize, y: &[f64], u: f64) -> f64 {
        // power = F u v.
        if k == 3 {
            u * y[1]
        } else {
            0.0
        }
    }
    fn d_power_d_u(&self, y: &[f64], _u: f64) -> f64 {
        self.t.force * y[1]
    }
    fn d_muscle_mass_d_param(&self, k: usize) -> f64 {
        // m_m = mass: P* = f W / m depends on it directly.
        if k == 0 {
            1.0
        } else {
            0.0
        }
    }
    fn d_rhs_d_u(&self, _y: &[f64], _u: f64, out: &mut [f64]) {
        out[0] = 0.0;
        out[1] = self.t.force / self.t.mass;
    }
    fn d_power_dy(&self, _y: &[f64], u: f64, out: &mut [f64]) {
        out[0] = 0.0;
        out[1] = self.t.force * u;
    }
}

struct Driven;

fn parse(table: &toml::Table) -> Result<Table, TableError> {
    let t: Table = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| TableError::whole(e.message()))?;
    for (p, v) in PARAMS.iter().zip(t.values()) {
        if !p.domain.contains(v) {
            return Err(TableError::at(
                p.name,
                format!("{v}: {}", p.domain.describe()),
            ));
        }
    }
    Ok(t)
}

impl Formulation for Driven {
    fn name(&self) -> &'static str {
        NAME
    }
    fn summary(&self) -> &'static str {
        "a linear oscillator driven by the square wave (test only)"
    }
    fn params(&self) -> &'static [Param] {
        &PARAMS
    }
    fn build(
        &self,
        table: &toml::Table,
        _config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        Ok(Box::new(DrivenOscillator::new(parse(table)?)))
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let t = parse(table).ok()?;
        PARAMS.iter().position(|q| q == p).map(|i| t.values()[i])
    }
}

static DRIVEN: Driven = Driven;

// ---------------------------------------------------------------------------------------------
// The closed form.

/// The periodic orbit's start and P* of the linear system under the square wave:
/// y(DT) = e^{A DT} y0 + A^-1 (e^{A DT} - I) B u_max, y(T) = e^{A (1-D) T} y(DT) = y0, and
/// W = F u_max (x(DT) - x(0)).
fn exact(t: &Table, f: f64, duty: f64, u_max: f64) -> (Vector2<f64>, f64, [f64; 2]) {
    let w = 2.0 * std::f64::consts::PI * t.f_n;
    let a = Matrix2::new(0.0, 1.0, -w * w, -2.0 * t.zeta * w);
    let b = Vector2::new(0.0, t.force / t.mass);
    let period = 1.0 / f;
    let e_on = (a * (duty * period)).exp();
    let e_off = (a * ((1.0 - duty) * period)).exp();
    let forced = a.try_inverse().unwrap() * (e_on - Matrix2::identity()) * b * u_max;
    // y0 = e_off (e_on y0 + forced)  =>  (I - e_off e_on) y0 = e_off forced.
    let y0 = (Matrix2::identity() - e_off * e_on).try_inverse().unwrap() * (e_off * forced);
    let y_mid = e_on * y0 + forced;
    let work = t.force * u_max * (y_mid[0] - y0[0]);
    // Floquet multipliers: e^{lambda T} for the eigenvalues lambda = -zeta w +- i w_d of A
    // (underdamped: a complex pair of modulus e^{-zeta w T}).
    let modulus = (-t.zeta * w * period).exp();
    (y0, f * work / t.mass, [modulus, modulus])
}

// ---------------------------------------------------------------------------------------------
// The runs.

const CONFIG: &str = r#"
[model]
formulation = "driven_oscillator"

[model.driven_oscillator]
mass = 0.01
f_n = 1.5
zeta = 0.3
force = 0.2

[excitation]
frequency = 1.0
duty = 0.4
u_max = 1.0
"#;

fn setup() -> (tempfile::TempDir, std::path::PathBuf) {
    let _ = register(&DRIVEN);
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("driven.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    (dir, cfg)
}

fn cli(args: &[&str]) -> ExitCode {
    let mut v = vec!["workloop"];
    v.extend_from_slice(args);
    workloop::cli::run(v)
}

fn table() -> Table {
    Table::default()
}

fn attr_f64(file: &hdf5::File, name: &str) -> f64 {
    file.attr(name).unwrap().read_scalar::<f64>().unwrap()
}

fn str_attr(ds: &hdf5::Dataset, name: &str) -> String {
    ds.attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .as_str()
        .to_string()
}

fn load(path: &Path, sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_file(path, &sets).unwrap()
}

#[test]
fn simulate_writes_its_own_observables_parameters_and_the_exact_p_star() {
    let (dir, cfg) = setup();
    let out = dir.path().join("run.h5");
    let code = cli(&[
        "simulate",
        cfg.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let (y0, p_exact, _) = exact(&table(), 1.0, 0.4, 1.0);
    let f = hdf5::File::open(&out).unwrap();
    let p = attr_f64(&f, "p_star");
    let rel = (p - p_exact).abs() / p_exact.abs();
    eprintln!("P* {p:.12} exact {p_exact:.12} rel {rel:.1e}");
    assert!(rel <= 9e-9, "P* {p} vs exact {p_exact} ({rel:e})"); // measured 2.9e-9
                                                                 // Its own observables, with units and long names, on the time dimension.
    let g = f.group("steady_cycle").unwrap();
    for q in OBSERVABLES {
        let ds = g.dataset(q.name).unwrap();
        assert_eq!(str_attr(&ds, "units"), q.units);
        assert_eq!(str_attr(&ds, "long_name"), q.long_name);
    }
    // Its own parameters, by name and unit, and its derived quantity.
    let params = f.group("parameters").unwrap();
    for (p, v) in PARAMS.iter().zip(table().values()) {
        let ds = params.dataset(p.key).unwrap();
        assert_eq!(ds.read_scalar::<f64>().unwrap(), v);
        assert_eq!(str_attr(&ds, "units"), p.units);
    }
    assert!(params.link_exists("static_deflection"));
    assert!(
        !params.link_exists("muscle.sigma0"),
        "no root-model parameter"
    );
    assert_eq!(
        params
            .attr("formulation")
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .as_str(),
        NAME
    );
    // Its work-loop ranges per cycle, named after its observables; its states at cycle start.
    let cycles = f.group("cycles").unwrap();
    for n in ["xn_min", "xn_max", "vn_min", "vn_max"] {
        assert!(cycles.link_exists(n), "{n}");
    }
    let x_start: Vec<f64> = cycles.dataset("x_start").unwrap().read_raw().unwrap();
    let v_start: Vec<f64> = cycles.dataset("v_start").unwrap().read_raw().unwrap();
    let (xs, vs) = (
        table().force / (table().mass * (2.0 * std::f64::consts::PI * 1.5_f64).powi(2)),
        table().force / (table().mass * 2.0 * std::f64::consts::PI * 1.5),
    );
    let ex = (x_start.last().unwrap() - y0[0]).abs() / xs;
    let ev = (v_start.last().unwrap() - y0[1]).abs() / vs;
    assert!(ex < 1e-7 && ev < 1e-7, "cycle start {ex:e} {ev:e}");
    // The turns: the length at each turn is the work loop's, named xn.
    assert!(f.group("turns").unwrap().link_exists("xn"));
}

#[test]
fn shooting_finds_the_exact_orbit_and_floquet_multipliers() {
    let (dir, cfg) = setup();
    let out = dir.path().join("shoot.h5");
    let code = cli(&[
        "simulate",
        cfg.to_str().unwrap(),
        "--set",
        "solver.periodic=shooting",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let lc = load(&cfg, &[]);
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let sh = shoot(
        &*model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(1e-10),
    );
    assert!(sh.converged(), "{}", sh.outcome);
    let (y0, p_exact, moduli) = exact(&table(), 1.0, 0.4, 1.0);
    let scale = [model.states()[0].scale, model.states()[1].scale];
    for i in 0..2 {
        assert!((sh.state[i] - y0[i]).abs() / scale[i] < 1e-7, "state {i}");
    }
    assert!((sh.p_star - p_exact).abs() / p_exact < 1e-7);
    // e^{lambda T}: a complex pair of modulus e^{-zeta w T}.
    assert_eq!(sh.floquet.len(), 2);
    for (k, (re, im)) in sh.floquet.iter().enumerate() {
        let m = re.hypot(*im);
        eprintln!(
            "|mu_{k}| {m:e}, e^(-zeta w T) {:e}, relative difference {:e}",
            moduli[k],
            (m - moduli[k]).abs() / moduli[k]
        );
        assert!(
            (m - moduli[k]).abs() <= 1.2e-8 * moduli[k], // measured 3.8e-9
            "|mu| {m} vs {}",
            moduli[k]
        );
        assert!(im.abs() > 0.0, "underdamped: complex multipliers");
    }
    assert!(sh.stable);
    let f = hdf5::File::open(&out).unwrap();
    let p = attr_f64(&f, "p_star");
    assert!((p - p_exact).abs() / p_exact < 1e-7);
    let g = f.group("shooting").unwrap();
    let re: Vec<f64> = g.dataset("floquet_re").unwrap().read_raw().unwrap();
    assert_eq!(re.len(), 2);
}

#[test]
fn gradient_of_the_formulation_parameters_matches_the_closed_form() {
    let (_dir, cfg) = setup();
    assert_eq!(
        cli(&["simulate", cfg.to_str().unwrap(), "--gradient", "--json"]),
        ExitCode::SUCCESS
    );
    let lc = load(
        &cfg,
        &[
            "solver.rtol=1e-12",
            "solver.atol=1e-12",
            "solver.steady_tol=1e-10",
        ],
    );
    let model = lc.build_model().unwrap();
    let settings = lc.settings(&*model);
    let sh = shoot(
        &*model,
        &settings,
        &model.initial_state(),
        &ShootingOptions::new(1e-11),
    );
    assert!(sh.converged());
    let g = gradient(&*model, &settings, &sh.state, &lc.param_sens(&*model)).unwrap();
    let names: Vec<&str> = g.params.iter().map(|p| p.name).collect();
    assert_eq!(
        names,
        ["mass", "f_n", "zeta", "force", "duty", "u_max", "frequency"]
    );
    // Central differences of the closed form (smooth in every parameter).
    let base = table();
    let (f0, d0, u0) = (1.0, 0.4, 1.0);
    let p_at = |k: usize, h: f64| {
        let mut t = base;
        let (mut f, mut d, mut u) = (f0, d0, u0);
        match k {
            0 => t.mass += h,
            1 => t.f_n += h,
            2 => t.zeta += h,
            3 => t.force += h,
            4 => d += h,
            5 => u += h,
            _ => f += h,
        }
        exact(&t, f, d, u).1
    };
    let values = [base.mass, base.f_n, base.zeta, base.force, d0, u0, f0];
    for k in 0..7 {
        let h = 1e-5 * values[k];
        let fd = (p_at(k, h) - p_at(k, -h)) / (2.0 * h);
        let rel = (g.d_p_star[k] - fd).abs() / fd.abs();
        eprintln!(
            "dP*/d{}: {:.10e} closed form {fd:.10e} ({rel:.1e})",
            names[k], g.d_p_star[k]
        );
        // Measured 5.1e-11 to 7.7e-9 (D, the worst).
        assert!(
            rel <= 2.3e-8,
            "dP*/d{}: {} vs {fd}",
            names[k],
            g.d_p_star[k]
        );
    }
    // The typed setter sets a formulation parameter (no text), and get reads it back.
    let moved = lc.with_values(&[(FORCE, 0.3)]).unwrap();
    assert_eq!(moved.get(&FORCE), Some(0.3));
    assert_eq!(lc.get(&FORCE), Some(0.2));
}

#[test]
fn reference_certifies_the_exact_p_star() {
    let (dir, cfg) = setup();
    let out = dir.path().join("ref.h5");
    let code = cli(&[
        "reference",
        cfg.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let f = hdf5::File::open(&out).unwrap();
    let (p, err) = (attr_f64(&f, "p_star"), attr_f64(&f, "p_star_error"));
    let (_, p_exact, _) = exact(&table(), 1.0, 0.4, 1.0);
    eprintln!(
        "reference P* {p:.16} +- {err:.1e}, exact {p_exact:.16}, true error {:.1e}",
        (p - p_exact).abs()
    );
    assert!((p - p_exact).abs() <= err, "the bound must hold");
    // Measured: true error 8.9e-16 (1.7e-16 relative), bound 5.8e-14, the rounding floor
    // 1e-14 |P*| and the order-6 difference (the README's figures; with Fehlberg's 7(8) as
    // rk8, 3.6e-15 and 6.3e-14; the CVODES-only reference had 5.1e-10 and 4.4e-9).
    assert!(
        (p - p_exact).abs() <= 1.5e-14,
        "true error {:e}",
        (p - p_exact).abs()
    );
    assert_eq!(format!("{err:.1e}"), "5.8e-14");
    let series = f.group("series").unwrap();
    assert!(series.link_exists("x") && series.link_exists("v"));
}

#[test]
fn a_two_point_sweep_of_a_formulation_parameter() {
    let (dir, cfg) = setup();
    let spec = dir.path().join("spec.toml");
    std::fs::write(
        &spec,
        "base = \"driven.toml\"\n[[axis]]\nkey = \"model.driven_oscillator.force\"\nvalues = [0.1, 0.2]\n",
    )
    .unwrap();
    let _ = cfg;
    let out = dir.path().join("sweep.h5");
    let code = cli(&[
        "sweep",
        spec.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let f = hdf5::File::open(&out).unwrap();
    let runs = f.group("runs").unwrap();
    let p: Vec<f64> = runs.dataset("p_star").unwrap().read_raw().unwrap();
    for (i, force) in [0.1, 0.2].into_iter().enumerate() {
        let t = Table { force, ..table() };
        let (_, p_exact, _) = exact(&t, 1.0, 0.4, 1.0);
        assert!((p[i] - p_exact).abs() / p_exact < 1e-7, "run {i}");
    }
    // P* grows with F^2 (linear system).
    assert!((p[1] / p[0] - 4.0).abs() < 1e-6);
    assert!(runs.link_exists("xn_min") && runs.link_exists("vn_max"));
    // The varied key is labelled with its declaration's units.
    let key = runs.dataset("model.driven_oscillator.force").unwrap();
    assert_eq!(str_attr(&key, "units"), "N");
}

#[test]
fn its_table_is_validated_like_every_other_key() {
    let (dir, cfg) = setup();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[model]\nformulation = \"driven_oscillator\"\n[model.driven_oscillator]\nzeta = -1\n",
    )
    .unwrap();
    let err = LoadedConfig::from_file(&bad, &[]).unwrap_err();
    assert_eq!(err.exit_code(), 2);
    let line = err.render();
    assert!(
        line.contains("model.driven_oscillator.zeta") && line.contains("> 0"),
        "{line}"
    );
    std::fs::write(
        &bad,
        "[model]\nformulation = \"driven_oscillator\"\n[model.driven_oscillator]\nstiffness = 1\n",
    )
    .unwrap();
    let line = LoadedConfig::from_file(&bad, &[]).unwrap_err().render();
    assert!(line.contains("stiffness"), "{line}");
    std::fs::write(&bad, "[model]\nformulation = \"nonesuch\"\n").unwrap();
    let line = LoadedConfig::from_file(&bad, &[]).unwrap_err().render();
    assert!(
        line.contains("nonesuch") && line.contains("driven_oscillator"),
        "{line}"
    );
    // A command for the root model only refuses it (one line, exit 2).
    assert_eq!(cli(&["curves", cfg.to_str().unwrap()]), ExitCode::from(2));
}
