//! `workloop continue` and `sim::continuation`, against independent computations:
//! 1. every point of a short continuation in f on the shipped example against a cold
//!    `simulate` (cycling from rest) at that f;
//! 2. the extremum of P* in f against a golden-section search over cold simulates;
//!    a grazing in u_max against cold simulates' own root crossings; dP*/dp on the branch
//!    against central differences of cold simulates;
//! 3. the folds of a forced Duffing oscillator's periodic orbits (a formulation defined only
//!    in this file) against AUTO-07p's (`tests/peers/duffing_auto.*`; AUTO is required: the
//!    test fails without it), and likewise the folds and period doubling of a twin-well
//!    Duffing oscillator and the torus of a forced van der Pol oscillator;
//! 4. the command line: the HDF5 file and figure, and bad input.

mod common;

use nalgebra::DMatrixViewMut;
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;
use std::process::ExitCode;
use workloop::config::family::ConfigFamily;
use workloop::config::formulation::{register, Formulation, TableError};
use workloop::config::LoadedConfig;
use workloop::model::{Domain, Model, Param, Quantity, RootSpec, StateVar, WorkLoopAxes};
use workloop::sim::continuation::{continuation, Branch, ContinuationOptions, PointKind};
use workloop::sim::excitation::{FREQUENCY, U_MAX};

/// The shipped example at tight tolerances (steady_tol >= 100 rtol is required).
const TIGHT: [&str; 3] = [
    "solver.rtol=1e-12",
    "solver.atol=1e-12",
    "solver.steady_tol=1e-10",
];

fn tight_example() -> LoadedConfig {
    let sets: Vec<String> = TIGHT.iter().map(|s| s.to_string()).collect();
    LoadedConfig::from_file(&common::example(), &sets).unwrap()
}

/// P* of a cold simulate (cycling from rest, the default strategy) at f.
fn cold_p_star(lc: &LoadedConfig, f: f64) -> f64 {
    let c = lc.with_values(&[(FREQUENCY, f)]).unwrap();
    let model = c.build_model().unwrap();
    let run = workloop::sim::simulate(&*model, &c.settings(&*model)).unwrap();
    assert!(run.steady, "cold simulate at f = {f} not steady");
    run.p_star()
}

fn short_f_branch(lc: &LoadedConfig) -> Branch {
    let fam = ConfigFamily {
        config: lc,
        param: FREQUENCY,
    };
    let b = continuation(&fam, 1.0, &ContinuationOptions::new(1.1)).unwrap();
    assert!(b.reached, "{}", b.stop_reason);
    b
}

#[test]
fn branch_points_agree_with_cold_simulate() {
    let lc = tight_example();
    let t = std::time::Instant::now();
    let b = short_f_branch(&lc);
    let secs = t.elapsed().as_secs_f64();
    assert!(b.points.len() >= 6, "{} points", b.points.len());
    let mut worst = 0.0f64;
    for q in &b.points {
        let cold = cold_p_star(&lc, q.p);
        let rel = (q.p_star / cold - 1.0).abs();
        worst = worst.max(rel);
        assert!(
            rel < 1e-8,
            "f = {}: branch {} cold {cold} ({rel:e})",
            q.p,
            q.p_star
        );
        assert!(q.stable, "f = {}: {:?}", q.p, q.multipliers);
    }
    eprintln!(
        "{} points f in [1, 1.1] in {secs:.2} s: worst relative P* difference to cold simulate {worst:.2e}",
        b.points.len()
    );
}

/// Golden-section search for the maximum of `g` on [a, b], to a bracket of `tol`.
fn golden_max(g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> (f64, f64) {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut gc, mut gd) = (g(c), g(d));
    while b - a > tol {
        if gc > gd {
            b = d;
            d = c;
            gd = gc;
            c = b - r * (b - a);
            gc = g(c);
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + r * (b - a);
            gd = g(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, g(x))
}

#[test]
fn extremum_in_f_agrees_with_golden_section_over_cold_simulates() {
    let lc = tight_example();
    let b = short_f_branch(&lc);
    let ext: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == PointKind::Extremum)
        .collect();
    assert_eq!(ext.len(), 1, "{:?}", b.special);
    let e = ext[0];
    assert!(e.refined && e.p_uncertainty < 1e-8, "{e:?}");
    let pt = &b.points[e.point];
    assert_eq!(pt.kind, PointKind::Extremum);
    assert!(pt.dp_star_dp.abs() < 1e-6, "dP*/df = {}", pt.dp_star_dp);
    // `optimize` varies the oscillator and D, not f alone: a golden-section search over cold
    // simulates (cycling from rest) instead. P* is flat at the maximum (d2P*/df2 ~ -200 W/kg
    // per Hz^2) and known to ~1e-10 relative, so f* is resolved to about 1e-5 Hz.
    let (f_gs, p_gs) = golden_max(&|f| cold_p_star(&lc, f), 1.08, 1.11, 2e-6);
    let df = (e.p - f_gs).abs();
    let dp = (e.p_star / p_gs - 1.0).abs();
    eprintln!(
        "extremum: continuation f = {:.10} P* = {:.12}; golden section f = {f_gs:.10} P* = {p_gs:.12}; |df| = {df:.1e} Hz, P* relative {dp:.1e}",
        e.p, e.p_star
    );
    assert!(df < 3e-5, "f* {} vs {f_gs}", e.p);
    assert!(dp < 1e-9, "P* {} vs {p_gs}", e.p_star);
}

/// P* of a cold simulate (cycling from rest) with `param` at `v`.
fn cold_p_star_at(lc: &LoadedConfig, param: Param, v: f64) -> f64 {
    let c = lc.with_values(&[(param, v)]).unwrap();
    let model = c.build_model().unwrap();
    let run = workloop::sim::simulate(&*model, &c.settings(&*model)).unwrap();
    assert!(run.steady);
    run.p_star()
}

#[test]
fn dp_star_dp_on_the_branch_agrees_with_central_differences_of_cold_simulates() {
    // f through the period map's sensitivities, beta (no sensitivity) through central
    // differences of the period map: the branch's total dP*/dp at its start against a
    // central difference of cold simulates (step 1e-4 relative: truncation ~1e-8, P*'s
    // ~1e-10 relative noise gives ~1e-6 relative).
    let lc = tight_example();
    let beta = lc
        .params()
        .into_iter()
        .find(|p| p.key == "muscle.beta")
        .unwrap();
    for (param, from, to, sens) in [(FREQUENCY, 1.0, 1.01, true), (beta, 0.6, 0.61, false)] {
        let fam = ConfigFamily { config: &lc, param };
        let b = continuation(&fam, from, &ContinuationOptions::new(to)).unwrap();
        assert!(b.reached, "{}", b.stop_reason);
        assert_eq!(
            matches!(
                b.derivative,
                workloop::sim::continuation::Derivative::Sensitivity { .. }
            ),
            sens
        );
        let h = 1e-4 * from;
        let fd = (cold_p_star_at(&lc, param, from + h) - cold_p_star_at(&lc, param, from - h))
            / (2.0 * h);
        let d = b.points[0].dp_star_dp;
        let rel = (d / fd - 1.0).abs();
        eprintln!(
            "{}: dP*/dp on the branch {d:.10e}, central difference of cold simulates {fd:.10e} ({rel:.1e})",
            param.key
        );
        assert!(rel < 1e-5, "{}: {d} vs {fd}", param.key);
    }
}

/// The cycle's located crossings (curve breakpoints and turns) in the last cycle of a cold
/// simulate (cycling from rest: its own root finding), and the cycle's lh minimum.
fn cold_crossings(lc: &LoadedConfig, u: f64) -> (usize, f64) {
    let c = lc.with_values(&[(U_MAX, u)]).unwrap();
    let model = c.build_model().unwrap();
    let run = workloop::sim::simulate(&*model, &c.settings(&*model)).unwrap();
    assert!(run.steady);
    let last = run.last();
    (
        last.crossings as usize + last.turns.len(),
        last.length_range.0,
    )
}

#[test]
fn grazing_in_u_max_agrees_with_cold_simulates() {
    // As u_max falls the loop's shortest length lh_min rises through the active
    // force-length curve's joint at lh = 1: two breakpoint crossings per cycle disappear.
    let sets = vec!["excitation.u_max=0.53".to_string()];
    let lc = LoadedConfig::from_file(&common::example(), &sets).unwrap();
    let fam = ConfigFamily {
        config: &lc,
        param: U_MAX,
    };
    let b = continuation(&fam, 0.53, &ContinuationOptions::new(0.51)).unwrap();
    assert!(b.reached, "{}", b.stop_reason);
    let g: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == PointKind::Grazing)
        .collect();
    assert_eq!(g.len(), 1, "{:?}", b.special);
    let g = g[0];
    assert!(g.refined && g.p_uncertainty < 1e-8, "{g:?}");
    let d = 2.0 * g.p_uncertainty.max(1e-9);
    let (above, _) = cold_crossings(&lc, g.p + d);
    let (below, _) = cold_crossings(&lc, g.p - d);
    let (_, lh_min) = cold_crossings(&lc, g.p);
    eprintln!(
        "grazing at u_max = {:.12} (+- {:.1e}): cold simulates count {above} crossings at +{d:.1e}, {below} at -{d:.1e}; lh_min there {lh_min:.12}",
        g.p, g.p_uncertainty
    );
    assert_eq!((above, below), (6, 4));
    // lh_min moves by about 1.4 per unit of u_max here.
    assert!((lh_min - 1.0).abs() < 1e-7, "lh_min = {lh_min}");
}

// ---------------------------------------------------------------------------------------------
// The forced Duffing oscillator as a formulation of its own (registered at run time):
// x'' + delta x' + alpha x + beta x^3 = F cos(w t), w = 2 pi f (the excitation's frequency),
// the forcing's phase a clock (c, s) = (cos w t, sin w t) integrated with the state
// (Model::clock_states). Mass 1 kg, so P* = f W with W the forcing's work per cycle. A
// second formulation, `duffing_double_well`, is x'' + delta x' - alpha x + beta x^3 = F cos(w t)
// (the twin-well oscillator), started at the bottom of the well x = sqrt(alpha / beta); a
// third, `van_der_pol`, is x'' - mu (1 - x^2) x' + alpha x + beta x^3 = F cos(w t) with
// mu = its `delta`.

const fn param(name: &'static str, key: &'static str, long_name: &'static str) -> Param {
    Param {
        name,
        symbol: name,
        key,
        units: "1",
        long_name,
        domain: Domain::Positive,
    }
}

const PARAMS: [Param; 4] = [
    param("delta", "model.duffing.delta", "damping delta"),
    param("alpha", "model.duffing.alpha", "linear stiffness alpha"),
    param("beta", "model.duffing.beta", "cubic stiffness beta"),
    param("force", "model.duffing.force", "forcing amplitude F"),
];
const PARAMS_WELL: [Param; 4] = [
    param("delta", "model.duffing_double_well.delta", "damping delta"),
    param(
        "alpha",
        "model.duffing_double_well.alpha",
        "negative linear stiffness alpha",
    ),
    param(
        "beta",
        "model.duffing_double_well.beta",
        "cubic stiffness beta",
    ),
    param(
        "force",
        "model.duffing_double_well.force",
        "forcing amplitude F",
    ),
];

const PARAMS_VDP: [Param; 4] = [
    param(
        "delta",
        "model.van_der_pol.delta",
        "van der Pol parameter mu",
    ),
    param("alpha", "model.van_der_pol.alpha", "linear stiffness alpha"),
    Param {
        domain: Domain::NonNegative,
        ..param("beta", "model.van_der_pol.beta", "cubic stiffness beta")
    },
    param("force", "model.van_der_pol.force", "forcing amplitude F"),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Hardening,
    DoubleWell,
    VanDerPol,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct Table {
    delta: f64,
    alpha: f64,
    beta: f64,
    force: f64,
}

impl Default for Table {
    fn default() -> Self {
        Table {
            delta: 0.2,
            alpha: 1.0,
            beta: 1.0,
            force: 0.3,
        }
    }
}

impl Table {
    fn values(&self) -> [f64; 4] {
        [self.delta, self.alpha, self.beta, self.force]
    }
}

const fn q(name: &'static str, units: &'static str, long_name: &'static str) -> Quantity {
    Quantity {
        name,
        units,
        long_name,
    }
}

const OBSERVABLES: [Quantity; 4] = [
    q("xn", "1", "displacement x"),
    q("vn", "1", "velocity x'"),
    q("fn", "1", "forcing cos(w t)"),
    q("power", "W", "power of the forcing"),
];

struct Duffing {
    t: Table,
    form: &'static DuffingFormulation,
    /// The linear stiffness: alpha, or -alpha for the double well.
    k1: f64,
    /// v' = -damping (1 - kappa x^2) v - ...: (delta, 0), or (-mu, 1) for van der Pol.
    damping: f64,
    kappa: f64,
    w: f64,
    states: [StateVar; 4],
    roots: Vec<RootSpec>,
}

impl Duffing {
    fn new(t: Table, f: f64, form: &'static DuffingFormulation) -> Self {
        let sv = |name, long_name| StateVar {
            quantity: q(name, "1", long_name),
            scale: 1.0,
        };
        Duffing {
            t,
            form,
            k1: if form.kind == Kind::DoubleWell {
                -t.alpha
            } else {
                t.alpha
            },
            damping: if form.kind == Kind::VanDerPol {
                -t.delta
            } else {
                t.delta
            },
            kappa: if form.kind == Kind::VanDerPol {
                1.0
            } else {
                0.0
            },
            w: 2.0 * PI * f,
            states: [
                sv("x", "displacement"),
                sv("v", "velocity"),
                sv("c", "clock cos(w t)"),
                sv("s", "clock sin(w t)"),
            ],
            roots: vec![RootSpec {
                name: "v = 0 (turn)".into(),
                turn: true,
            }],
        }
    }
}

impl Model for Duffing {
    fn states(&self) -> &[StateVar] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        let x0 = if self.form.kind == Kind::DoubleWell {
            (self.t.alpha / self.t.beta).sqrt()
        } else {
            0.0
        };
        vec![x0, 0.0, 1.0, 0.0]
    }
    fn initial_state_description(&self) -> String {
        "x at rest (0, or the well's bottom), v = 0, clock (1, 0) at t = 0".into()
    }
    fn rhs(&self, y: &[f64], _u: f64, ydot: &mut [f64]) {
        let t = &self.t;
        ydot[0] = y[1];
        ydot[1] = -self.damping * (1.0 - self.kappa * y[0] * y[0]) * y[1]
            - self.k1 * y[0]
            - t.beta * y[0].powi(3)
            + t.force * y[2];
        ydot[2] = -self.w * y[3];
        ydot[3] = self.w * y[2];
    }
    fn jacobian(&self, y: &[f64], _u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        let t = &self.t;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] =
            2.0 * self.damping * self.kappa * y[0] * y[1] - self.k1 - 3.0 * t.beta * y[0] * y[0];
        jac[(1, 1)] = -self.damping * (1.0 - self.kappa * y[0] * y[0]);
        jac[(1, 2)] = t.force;
        jac[(2, 3)] = -self.w;
        jac[(3, 2)] = self.w;
    }
    fn power(&self, y: &[f64], _u: f64) -> f64 {
        self.t.force * y[2] * y[1]
    }
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        out[1] = self.t.force * y[2];
        out[2] = self.t.force * y[1];
    }
    fn work_scale(&self) -> f64 {
        self.t.force
    }
    fn muscle_mass(&self) -> f64 {
        1.0
    }
    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }
    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        g[0] = y[1];
    }
    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }
    fn observe(&self, y: &[f64], u: f64, out: &mut [f64]) {
        out[0] = y[0];
        out[1] = y[1];
        out[2] = y[2];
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
        self.form.name
    }
    fn parameters(&self) -> Vec<(Param, f64)> {
        self.form.params.into_iter().zip(self.t.values()).collect()
    }
    fn derived(&self) -> Vec<(Quantity, f64)> {
        vec![(q("omega", "rad s-1", "forcing angular frequency w"), self.w)]
    }
    fn clock_states(&self) -> &[usize] {
        &[2, 3]
    }
}

struct DuffingFormulation {
    name: &'static str,
    params: [Param; 4],
    kind: Kind,
}

fn parse(table: &toml::Table, params: &[Param; 4]) -> Result<Table, TableError> {
    let t: Table = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| TableError::whole(e.message()))?;
    for (p, v) in params.iter().zip(t.values()) {
        if !p.domain.contains(v) {
            return Err(TableError::at(
                p.name,
                format!("{v}: {}", p.domain.describe()),
            ));
        }
    }
    Ok(t)
}

impl Formulation for DuffingFormulation {
    fn name(&self) -> &'static str {
        self.name
    }
    fn summary(&self) -> &'static str {
        "the forced Duffing oscillator (test only)"
    }
    fn params(&self) -> &'static [Param] {
        match self.kind {
            Kind::Hardening => &PARAMS,
            Kind::DoubleWell => &PARAMS_WELL,
            Kind::VanDerPol => &PARAMS_VDP,
        }
    }
    fn build(
        &self,
        table: &toml::Table,
        config: &LoadedConfig,
    ) -> Result<Box<dyn Model>, TableError> {
        let f = config.get(&FREQUENCY).expect("the excitation's frequency");
        let form: &'static DuffingFormulation = match self.kind {
            Kind::Hardening => &DUFFING,
            Kind::DoubleWell => &DOUBLE_WELL,
            Kind::VanDerPol => &VAN_DER_POL,
        };
        Ok(Box::new(Duffing::new(parse(table, &self.params)?, f, form)))
    }
    fn get(&self, table: &toml::Table, p: &Param) -> Option<f64> {
        let t = parse(table, &self.params).ok()?;
        self.params
            .iter()
            .position(|q| q == p)
            .map(|i| t.values()[i])
    }
}

static DUFFING: DuffingFormulation = DuffingFormulation {
    name: "duffing",
    params: PARAMS,
    kind: Kind::Hardening,
};
static DOUBLE_WELL: DuffingFormulation = DuffingFormulation {
    name: "duffing_double_well",
    params: PARAMS_WELL,
    kind: Kind::DoubleWell,
};
static VAN_DER_POL: DuffingFormulation = DuffingFormulation {
    name: "van_der_pol",
    params: PARAMS_VDP,
    kind: Kind::VanDerPol,
};

const W_LO: f64 = 1.07;
const W_HI: f64 = 1.6;

/// A test oscillator's config at tight tolerances: formulation `name` with its `table`
/// (TOML lines, or empty for the defaults), driven at angular frequency `w` (rad/s).
fn oscillator_config(name: &str, table: &str, w: f64) -> LoadedConfig {
    let text = format!(
        "[model]\nformulation = \"{name}\"\n{table}[excitation]\nfrequency = {}\n[solver]\nrtol = 1e-12\natol = 1e-12\nsteady_tol = 1e-10\n",
        w / (2.0 * PI)
    );
    LoadedConfig::from_text(&text, &format!("{name}.toml"), &[]).unwrap()
}

fn duffing_config() -> LoadedConfig {
    let _ = register(&DUFFING);
    oscillator_config("duffing", "", W_LO)
}

/// The branch of `lc` in `param` from `from` to `to` (asserted reached), and its wall time (s).
fn reached_branch(lc: &LoadedConfig, param: Param, from: f64, to: f64) -> (Branch, f64) {
    let fam = ConfigFamily { config: lc, param };
    let t = std::time::Instant::now();
    let b = continuation(&fam, from, &ContinuationOptions::new(to)).unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(b.reached, "{}", b.stop_reason);
    (b, secs)
}

/// Runs `tests/peers/duffing_auto.py` with `args` on the equations with the given start
/// values (w, delta, alpha, beta, the rest position x0, kappa; AUTO's equation is
/// x'' + delta (1 - kappa x^2) x' + alpha x + beta x^3 = F cos(w t)): the special
/// points it prints, (kind, parameter value), in the order found.
fn run_auto(values: [f64; 6], args: &[String]) -> Vec<(String, f64)> {
    let dir = tempfile::tempdir().unwrap();
    let d = |v: f64| format!("{v:.17e}").replace('e', "D");
    let mut src = std::fs::read_to_string(common::repo("tests/peers/duffing_auto.f90")).unwrap();
    for (name, v) in ["W0", "DELTA", "ALPHA", "BETA", "X0", "KAPPA"]
        .iter()
        .zip(values)
    {
        src = src.replace(&format!("{name}\n"), &format!("{}\n", d(v)));
    }
    std::fs::write(dir.path().join("duffing.f90"), src).unwrap();
    let out = std::process::Command::new("/usr/bin/python3")
        .current_dir(dir.path())
        .arg(common::repo("tests/peers/duffing_auto.py"))
        .args(args)
        .output()
        .expect("run python3");
    let stdout = common::text(&out.stdout);
    assert!(
        out.status.success() && Path::new("/usr/lib/auto-07p/python/auto").is_dir(),
        "AUTO-07p did not run (scripts/install-deps installs the Debian package auto-07p): {}\n{stdout}",
        common::text(&out.stderr)
    );
    stdout
        .lines()
        .filter(|l| ["LP ", "PD ", "TR "].iter().any(|k| l.starts_with(k)))
        .map(|l| {
            let mut w = l.split_whitespace();
            let kind = w.next().unwrap().to_string();
            (kind, w.next().unwrap().parse().unwrap())
        })
        .collect()
}

/// AUTO-07p's folds (w) of the Duffing orbits for the default table, from W_LO to W_HI.
fn auto_folds() -> Vec<f64> {
    let t = Table::default();
    let args = [
        "frequency".to_string(),
        format!("{}", t.force),
        format!("{W_LO}"),
        format!("{W_HI}"),
    ];
    run_auto([W_LO, t.delta, t.alpha, t.beta, 0.0, 0.0], &args)
        .into_iter()
        .map(|(_, w)| w)
        .collect()
}

#[test]
fn duffing_folds_agree_with_auto_07p() {
    let lc = duffing_config();
    let fam = ConfigFamily {
        config: &lc,
        param: FREQUENCY,
    };
    let t = std::time::Instant::now();
    let b = continuation(
        &fam,
        W_LO / (2.0 * PI),
        &ContinuationOptions::new(W_HI / (2.0 * PI)),
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(b.reached, "{}", b.stop_reason);
    // f moves the clock, which the period map's f-sensitivity does not hold.
    assert!(
        matches!(
            b.derivative,
            workloop::sim::continuation::Derivative::FiniteDifference { .. }
        ),
        "{:?}",
        b.derivative
    );
    let ours: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == PointKind::Fold)
        .collect();
    let theirs = auto_folds();
    assert_eq!(theirs.len(), 2, "AUTO's folds: {theirs:?}");
    assert_eq!(ours.len(), 2, "{:?}", b.special);
    // Between the folds the orbit is a saddle (a multiplier > 1): the hysteresis loop.
    let (lo, hi) = (
        ours[0].point.min(ours[1].point),
        ours[0].point.max(ours[1].point),
    );
    assert!(b.points[..lo].iter().all(|q| q.stable));
    assert!(b.points[lo + 1..hi].iter().all(|q| !q.stable));
    assert!(b.points[hi + 1..].iter().all(|q| q.stable));
    for (o, w) in ours.iter().zip(&theirs) {
        let f_auto = w / (2.0 * PI);
        let d = (o.p - f_auto).abs();
        eprintln!(
            "fold: workloop f = {:.12} Hz (+- {:.1e}), AUTO-07p f = {f_auto:.12} Hz (w = {w}), |difference| {d:.1e}",
            o.p, o.p_uncertainty
        );
        assert!(o.refined, "{o:?}");
        assert!(d < 1e-6, "fold at {} vs AUTO's {f_auto}", o.p);
    }
    eprintln!(
        "{} points, {} period maps, {secs:.1} s",
        b.points.len(),
        b.period_maps
    );

    // The command line on the registered formulation (in-process): the same branch into the
    // HDF5 file, and the figure with its unstable (dashed) part between the folds.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("duffing.toml");
    std::fs::write(&cfg, &lc.source_text).unwrap();
    let out = dir.path().join("duffing.h5");
    let to = format!("{}", W_HI / (2.0 * PI));
    let code = cli(&[
        "continue",
        cfg.to_str().unwrap(),
        "--param",
        "excitation.frequency",
        "--to",
        &to,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, ExitCode::SUCCESS);
    let svg = std::fs::read_to_string(dir.path().join("duffing.svg")).unwrap();
    assert!(svg.contains("unstable") && svg.contains("fold"), "legend");
    let script = format!(
        "import h5py\nf = h5py.File({:?}, 'r')\nb = f['branch']\nprint(len(b['point']), int((b['stable'][:] == 0).sum()), f['special_points/kind'][:].tolist(), f.attrs['derivative'])",
        out.to_str().unwrap()
    );
    let py = std::process::Command::new("/usr/bin/python3")
        .args(["-c", &script])
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", common::text(&py.stderr));
    let line = common::text(&py.stdout);
    let unstable = b.points.iter().filter(|q| !q.stable).count();
    let kinds: Vec<String> = b
        .special
        .iter()
        .map(|s| (s.kind as i8).to_string())
        .collect();
    assert!(
        line.starts_with(&format!(
            "{} {unstable} [{}]",
            b.points.len(),
            kinds.join(", ")
        )),
        "{line}"
    );
    assert!(line.contains("finite difference"), "{line}");
}

// ---------------------------------------------------------------------------------------------
// The command line.

fn cli(args: &[&str]) -> ExitCode {
    let mut v = vec!["workloop"];
    v.extend_from_slice(args);
    workloop::cli::run(v)
}

#[test]
fn command_writes_the_branch_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("branch.h5");
    let o = common::run(
        dir.path(),
        &[
            "continue",
            common::example().to_str().unwrap(),
            "--param",
            "excitation.duty",
            "--to",
            "0.6",
            "-o",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", common::text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["parameter"], "excitation.duty");
    assert_eq!(v["reached"], true);
    assert_eq!(v["derivative"]["kind"], "sensitivity");
    // The shipped D is the optimiser's: an extremum of P* right at the start (5.2e-6 below it
    // at these tolerances, so the branch goes down in D).
    let sp = v["special"].as_array().unwrap();
    assert!(
        sp.iter().any(|s| s["kind"] == "extremum"
            && (s["p"].as_f64().unwrap() - 0.6686561136616741).abs() < 1e-5),
        "{sp:?}"
    );
    for ext in ["png", "svg", "pdf"] {
        assert!(dir.path().join(format!("branch.{ext}")).is_file(), "{ext}");
    }
    // Read back by h5py: the columns are the JSON's points.
    let script = format!(
        "import h5py, json\nf = h5py.File({:?}, 'r')\nb = f['branch']\nprint(json.dumps({{'p': list(b['excitation.duty'][:]), 'p_star': list(b['p_star'][:]), 'units': b['p_star'].attrs['units'], 'kind': f['special_points/kind'].attrs['flag_meanings'], 'n_special': len(f['special_points/special'])}}))",
        out.to_str().unwrap()
    );
    let py = std::process::Command::new("/usr/bin/python3")
        .args(["-c", &script])
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", common::text(&py.stderr));
    let h: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(h["p"].as_array().unwrap().len(), pts.len());
    for (i, p) in pts.iter().enumerate() {
        assert_eq!(h["p_star"][i].as_f64(), p["p_star"].as_f64());
        assert_eq!(h["p"][i].as_f64(), p["p"].as_f64());
    }
    assert_eq!(h["units"], "W kg-1");
    assert_eq!(h["n_special"].as_u64(), Some(sp.len() as u64));
    assert!(h["kind"].as_str().unwrap().contains("fold"));
}

#[test]
fn a_branch_that_stops_early_is_one_line_exit_1_after_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let ex = common::example();
    let o = common::run(
        dir.path(),
        &[
            "continue",
            ex.to_str().unwrap(),
            "--param",
            "excitation.duty",
            "--to",
            "0.8",
            "--max-points",
            "3",
            "-o",
            "b.h5",
        ],
    );
    let err = common::text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.starts_with("workloop: continuation in excitation.duty failed at excitation.duty = ")
            && last.contains("stopped before --to 0.8")
            && last.contains("3 points"),
        "{err}"
    );
    // The outputs hold the points computed, and say the branch did not reach --to.
    assert!(dir.path().join("b.h5").is_file() && dir.path().join("b.svg").is_file());
    let py = std::process::Command::new("/usr/bin/python3")
        .args([
            "-c",
            "import h5py; f = h5py.File('b.h5', 'r'); print(int(f.attrs['reached']), len(f['branch/point']))",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(common::text(&py.stdout).trim(), "0 3");
}

#[test]
fn bad_input_is_one_line_and_exit_2_with_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.h5");
    let ex = common::example();
    let ex = ex.to_str().unwrap();
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["--param", "excitation.frequence", "--to", "2"],
            "allowed: muscle.l0",
        ),
        (
            &["--param", "excitation.frequency", "--to", "1"],
            "is the start value",
        ),
        (
            &["--param", "excitation.frequency", "--to", "nan"],
            "finite",
        ),
        (
            &["--param", "excitation.frequency", "--to", "inf"],
            "finite",
        ),
        (
            &["--param", "excitation.duty", "--to", "1.5"],
            "must be in (0, 1)",
        ),
        (
            &[
                "--param",
                "excitation.duty",
                "--to",
                "0.7",
                "--max-step",
                "0",
            ],
            "--max-step",
        ),
        // Below the smallest step (1e-7) the run would only crawl to the point limit; a
        // relative difference step of 1e-300 leaves p unchanged.
        (
            &[
                "--param",
                "excitation.duty",
                "--to",
                "0.7",
                "--step",
                "1e-300",
            ],
            "--step",
        ),
        (
            &[
                "--param",
                "excitation.frequency",
                "--to",
                "1.2",
                "--fd-step",
                "1e-300",
            ],
            "--fd-step",
        ),
    ];
    for (args, expect) in cases {
        let mut all = vec!["continue", ex];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", o]);
        let r = common::run(dir.path(), &all);
        let err = common::text(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(err.contains("--"), "{args:?}: {err}");
        assert!(r.stdout.is_empty(), "{args:?}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?}"
        );
    }
    // In-process too: the same exit status.
    assert_eq!(
        cli(&["continue", ex, "--param", "nope", "--to", "2"]),
        ExitCode::from(2)
    );
}

#[test]
fn double_well_folds_and_period_doubling_agree_with_auto_07p() {
    // The twin-well oscillator x'' + 0.25 x' - x + x^3 = F cos t, its in-well orbit continued
    // in F (a parameter without sensitivities: finite differences): the resonance bends
    // back (two folds), and the large orbit then period-doubles (a multiplier through -1).
    let _ = register(&DOUBLE_WELL);
    let lc = oscillator_config(
        "duffing_double_well",
        "[model.duffing_double_well]\ndelta = 0.25\nalpha = 1.0\nbeta = 1.0\nforce = 0.1\n",
        1.0,
    );
    let (b, secs) = reached_branch(&lc, PARAMS_WELL[3], 0.1, 0.3);
    let ours: Vec<_> = b
        .special
        .iter()
        .filter(|s| matches!(s.kind, PointKind::Fold | PointKind::PeriodDoubling))
        .collect();
    let theirs = run_auto(
        [1.0, 0.25, -1.0, 1.0, 1.0, 0.0],
        &["force".to_string(), "0.3".to_string()],
    );
    assert_eq!(theirs.len(), 3, "AUTO: {theirs:?}");
    assert_eq!(ours.len(), 3, "{:?}", b.special);
    for (o, (kind, f)) in ours.iter().zip(&theirs) {
        let name = if kind == "LP" {
            "fold"
        } else {
            "period_doubling"
        };
        let d = (o.p - f).abs();
        eprintln!(
            "{name}: workloop F = {:.12} (+- {:.1e}), AUTO-07p F = {f}, |difference| {d:.1e}",
            o.p, o.p_uncertainty
        );
        assert_eq!(o.kind.name(), name);
        assert!(o.refined, "{o:?}");
        assert!(d < 1e-6, "{name} at {} vs AUTO's {f}", o.p);
    }
    // Past the period doubling a real multiplier is below -1.
    let last = b.points.last().unwrap();
    assert!(!last.stable && last.multipliers.iter().any(|m| m.1 == 0.0 && m.0 < -1.0));
    eprintln!(
        "{} points, {} period maps, {secs:.1} s",
        b.points.len(),
        b.period_maps
    );
}

#[test]
fn van_der_pol_torus_agrees_with_auto_07p() {
    // The forced van der Pol oscillator x'' - 0.5 (1 - x^2) x' + x = F cos(1.2 t), detuned from
    // its natural frequency: the small forced orbit is unstable (a complex pair outside the
    // unit circle) and gains stability as F grows, the pair crossing |mu| = 1 (the torus, or
    // Neimark-Sacker, bifurcation at the edge of quasi-periodic motion).
    let _ = register(&VAN_DER_POL);
    let lc = oscillator_config(
        "van_der_pol",
        "[model.van_der_pol]\ndelta = 0.5\nalpha = 1.0\nbeta = 0.0\nforce = 0.4\n",
        1.2,
    );
    let (b, secs) = reached_branch(&lc, PARAMS_VDP[3], 0.4, 1.2);
    let ours: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind != PointKind::Extremum)
        .collect();
    let theirs = run_auto(
        [1.2, -0.5, 1.0, 0.0, 0.0, 1.0],
        &["force".to_string(), "1.2".to_string()],
    );
    assert_eq!(theirs.len(), 1, "AUTO: {theirs:?}");
    assert_eq!(ours.len(), 1, "{:?}", b.special);
    let (o, (kind, f)) = (ours[0], &theirs[0]);
    assert_eq!((o.kind, kind.as_str()), (PointKind::Torus, "TR"));
    let d = (o.p - f).abs();
    eprintln!(
        "torus: workloop F = {:.12} (+- {:.1e}), AUTO-07p F = {f}, |difference| {d:.1e}; {} points, {} period maps, {secs:.1} s",
        o.p, o.p_uncertainty, b.points.len(), b.period_maps
    );
    assert!(o.refined, "{o:?}");
    assert!(d < 1e-6, "torus at {} vs AUTO's {f}", o.p);
    // Unstable before, stable after, and a complex pair of modulus 1 there.
    let i = o.point;
    assert!(b.points[..i].iter().all(|q| !q.stable));
    assert!(b.points[i + 1..].iter().all(|q| q.stable));
    let m = b.points[i].multipliers[0];
    assert!(m.1 != 0.0 && (m.0.hypot(m.1) - 1.0).abs() < 1e-6, "{m:?}");
}
