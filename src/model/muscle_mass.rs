//! The muscle with mass (formulation "muscle_mass"): the root muscle as a chain of N segments
//! in series, each a contractile and parallel elastic element of optimal length l0/N, with
//! the muscle's mass on the nodes between them (Günther, Röhrle, Haeufle & Schmitt 2012; the
//! mass effects of Ross & Wakeling 2016). One end is fixed, the other drives the oscillator.
//!
//! Node i = 1..N sits at z_i = l_tot - q_i, q_i its distance from the fixed end (so z_N is the
//! root model's oscillator position x). Segment i spans nodes i-1 and i (z_0 = l_tot fixed):
//!
//! ```text
//! l_i = z_{i-1} - z_i,  v_i = zdot_{i-1} - zdot_i,
//! F_i = F0 (a_i FA(lh_i) FV(vh_i) + FP(lh_i) + beta_f vh_i),  lh_i = l_i / (l0/N),  vh_i = v_i / (eps0 l0/N)
//! da_i/dt = (u - a_i (beta + u (1 - beta))) / tau_act
//! M_i zddot_i = F_i - F_{i+1}                          (i < N)
//! (m + M_N) zddot_N = F_N - k (z_N - x0) - b zdot_N
//! dW/dt = F_N zdot_N
//! ```
//!
//! Each segment has its own activation state: they all follow the same excitation and so stay
//! equal, but each segment's force then depends only on its neighbours' states, which keeps
//! the Jacobian banded (bandwidths 4 below, 3 above). With N = 1 the state is the root
//! model's [a, x, xdot] and every formula is the root model's with m replaced by m + M_1.
//!
//! The node masses: `lumped` (default) gives each segment's mass m_s = f_in m_m / N half to
//! each of its nodes, so M_i = m_s (i < N) and M_N = m_s / 2 (the fixed node's half rests on
//! the wall); `moving_end` (N = 1 only) puts f_in m_m on the moving node. P* = f W / m_m uses
//! the whole muscle mass m_m = rho l0 A, whatever the inertial fraction f_in.
//!
//! beta_f (default 0) is a fibre damper in each segment, in parallel with its contractile and
//! elastic elements. Without it, where the passive curve is slack and the activation low,
//! only the nodes' inertia and a FA FV' share the muscle's length among the segments, and the
//! chain's internal modes ring almost undamped (README, "Convergence in N" and "The same
//! chain with fibre damping").

use super::muscle::{ForceParts, Muscle};
use super::param::{Domain, Param};
use super::system::MuscleOscillator;
use super::{CurveInfo, Model, Quantity, RootSpec, StateVar, WorkLoopAxes};
use nalgebra::DMatrixViewMut;

/// The formulation's name.
pub const NAME: &str = "muscle_mass";

/// N: number of segments in series (an integer, 1 to [`MAX_SEGMENTS`]).
pub const SEGMENTS: Param = Param {
    name: "segments",
    symbol: "N",
    key: "model.muscle_mass.segments",
    units: "1",
    long_name: "number of muscle segments N in series",
    domain: Domain::Count(MAX_SEGMENTS as u32),
};
/// f_in: the fraction of the muscle mass m_m that is inertial (0: the massless root muscle).
pub const INERTIAL_FRACTION: Param = Param {
    name: "inertial_fraction",
    symbol: "f_in",
    key: "model.muscle_mass.inertial_fraction",
    units: "1",
    long_name: "fraction f_in of the muscle mass m_m carried by the nodes",
    // A share: more than the muscle's own mass (f_in = 100 was accepted) is no muscle.
    domain: Domain::UnitClosed,
};

/// beta_f: each segment's fibre damping, a linear damper in parallel with its contractile and
/// parallel elastic elements, F0 beta_f vh_i (OpenSim's `fiber_damping` of Millard et al.
/// 2013 and De Groote et al. 2016, in the same normalisation). 0 (the default): none.
pub const FIBRE_DAMPING: Param = Param {
    name: "fibre_damping",
    symbol: "beta_f",
    key: "model.muscle_mass.fibre_damping",
    units: "1",
    long_name: "fibre damping beta_f of each segment (force F0 beta_f v_i/(eps0 l0/N))",
    domain: Domain::NonNegative,
};

/// The parameters of `[model.muscle_mass]`.
pub const PARAMS: [Param; 3] = [SEGMENTS, INERTIAL_FRACTION, FIBRE_DAMPING];

/// The sensitivity parameters: the root model's oscillator coefficients (when it has them),
/// then beta_f.
const SENSITIVITY_WITH_OSCILLATOR: [Param; 5] = [
    super::oscillator::C1,
    super::oscillator::C2,
    super::oscillator::C3,
    super::oscillator::F_D,
    FIBRE_DAMPING,
];
const SENSITIVITY_DAMPING_ONLY: [Param; 1] = [FIBRE_DAMPING];

/// Most segments a chain may have (the state has 3 N components).
pub const MAX_SEGMENTS: usize = 1000;

/// How the muscle's mass is put on the nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distribution {
    /// Each segment's mass halved between its two nodes (the fixed node's half is lost to
    /// the wall).
    Lumped,
    /// All of it on the moving node (one segment only).
    MovingEnd,
}

impl Distribution {
    /// The config names, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["lumped", "moving_end"];

    /// The variant of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "lumped" => Some(Distribution::Lumped),
            "moving_end" => Some(Distribution::MovingEnd),
            _ => None,
        }
    }

    /// Its config name.
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Lumped => "lumped",
            Distribution::MovingEnd => "moving_end",
        }
    }
}

/// Why a chain cannot be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ChainError {
    /// The number of segments is not an integer in 1..=MAX_SEGMENTS.
    Segments(String),
    /// Massless interior nodes (f_in = 0 with N > 1) leave the chain's shape undetermined.
    MasslessInterior,
    /// `moving_end` needs one segment.
    MovingEndNeedsOneSegment,
}

impl std::fmt::Display for ChainError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChainError::Segments(v) => write!(
                f,
                "{v}: must be an integer from 1 to {MAX_SEGMENTS} (number of muscle segments N)"
            ),
            ChainError::MasslessInterior => write!(
                f,
                "inertial_fraction = 0 needs segments = 1 (massless interior nodes leave the chain's shape undetermined)"
            ),
            ChainError::MovingEndNeedsOneSegment => write!(
                f,
                "distribution = \"moving_end\" needs segments = 1 (with more, interior nodes would be massless)"
            ),
        }
    }
}

/// The observables, in order: the root model's for the whole muscle (FA, FV and FP of the
/// segment at the moving end), then the force at the fixed end, the segments' extreme
/// normalised lengths, and the power of the contractile, parallel elastic and damping
/// elements summed over the segments (delivered: -F v_i, shortening positive). Over a
/// steady cycle the elastic one's and the nodes' kinetic energy's net work is zero, so the
/// work W is the contractile elements' minus what the dampers dissipate.
pub const OBSERVABLES: [Quantity; 17] = [
    q("a", "1", "muscle activation (every segment's)"),
    q("l_m", "m", "muscle length"),
    q("v_m", "m s-1", "muscle velocity (shortening < 0)"),
    q("F_m", "N", "muscle force at the moving end"),
    q(
        "FA",
        "1",
        "active force-length factor of the segment at the moving end",
    ),
    q(
        "FV",
        "1",
        "force-velocity factor of the segment at the moving end",
    ),
    q(
        "FP",
        "1",
        "passive force-length factor of the segment at the moving end",
    ),
    q("power", "W", "power delivered by the muscle, F_m xdot"),
    q("lh", "1", "normalised muscle length l_m/l0"),
    q("vh", "1", "normalised muscle velocity v_m/(l0 eps0)"),
    q(
        "F_norm",
        "1",
        "normalised muscle force at the moving end F_m/F0",
    ),
    q("F_fixed", "N", "muscle force at the fixed end F_1"),
    q(
        "lh_min",
        "1",
        "shortest segment's normalised length min l_i/(l0/N)",
    ),
    q(
        "lh_max",
        "1",
        "longest segment's normalised length max l_i/(l0/N)",
    ),
    q(
        "power_ce",
        "W",
        "power of the contractile elements, sum of -F0 a_i FA FV v_i",
    ),
    q(
        "power_pe",
        "W",
        "power of the parallel elastic elements, sum of -F0 FP v_i",
    ),
    q(
        "power_damper",
        "W",
        "power of the fibre dampers, sum of -F0 beta_f vh_i v_i (<= 0)",
    ),
];

/// Indices of `power_ce`, `power_pe` and `power_damper` in [`OBSERVABLES`].
pub const POWER_CE: usize = super::index_of(&OBSERVABLES, "power_ce");
/// See [`POWER_CE`].
pub const POWER_PE: usize = super::index_of(&OBSERVABLES, "power_pe");
/// See [`POWER_CE`].
pub const POWER_DAMPER: usize = super::index_of(&OBSERVABLES, "power_damper");

/// Index of `lh_min`, the shortest segment's normalised length, in [`OBSERVABLES`].
pub const LH_MIN: usize = super::index_of(&OBSERVABLES, "lh_min");

const fn q(name: &'static str, units: &'static str, long_name: &'static str) -> Quantity {
    Quantity {
        name,
        units,
        long_name,
    }
}

/// The chain of N segments on the root model's oscillator.
pub struct MuscleMass {
    /// The root model it extends (muscle at full length l0, the oscillator, the curves).
    root: MuscleOscillator,
    /// One segment: the muscle with optimal length l0/N and velocity scale eps0 l0/N.
    segment: Muscle,
    n: usize,
    inertial_fraction: f64,
    /// beta_f (see [`FIBRE_DAMPING`]).
    damping: f64,
    distribution: Distribution,
    /// Node masses M_1..M_N (kg).
    node_mass: Vec<f64>,
    /// m + M_N (kg).
    end_mass: f64,
    states: Vec<StateVar>,
    roots: Vec<RootSpec>,
    lh_breaks: Vec<f64>,
    vh_breaks: Vec<f64>,
}

impl MuscleMass {
    /// The chain of `segments` on `root`'s muscle and oscillator, each segment with fibre
    /// damping `damping` (beta_f).
    pub fn new(
        root: MuscleOscillator,
        segments: f64,
        inertial_fraction: f64,
        damping: f64,
        distribution: Distribution,
    ) -> Result<Self, ChainError> {
        if !(segments.fract() == 0.0 && segments >= 1.0 && segments <= MAX_SEGMENTS as f64) {
            return Err(ChainError::Segments(super::param::fmt_value(segments)));
        }
        let n = segments as usize;
        if inertial_fraction == 0.0 && n > 1 {
            return Err(ChainError::MasslessInterior);
        }
        if distribution == Distribution::MovingEnd && n > 1 {
            return Err(ChainError::MovingEndNeedsOneSegment);
        }
        let g = root.muscle.geometry;
        let mut segment = root.muscle.clone();
        segment.geometry.l0 = g.l0 / n as f64;
        segment.geometry.v_scale = segment.geometry.l0 * root.muscle.params.strain_rate_max;
        let inertial = inertial_fraction * g.mass;
        let node_mass: Vec<f64> = match distribution {
            Distribution::MovingEnd => vec![inertial],
            Distribution::Lumped => {
                let m_s = inertial / n as f64;
                (1..=n)
                    .map(|i| if i < n { m_s } else { m_s / 2.0 })
                    .collect()
            }
        };
        let end_mass = root.oscillator.m + node_mass[n - 1];
        let mut states = Vec::with_capacity(3 * n);
        for i in 1..=n {
            for (j, sv) in root.states().iter().enumerate() {
                let mut sv = *sv;
                if n > 1 {
                    sv.quantity.name = super::interned(format!("{}_{i}", NODE_NAMES[j]));
                    sv.quantity.long_name = NODE_LONG_NAMES[j];
                }
                states.push(sv);
            }
        }
        let c = &root.muscle.curves;
        let lh_breaks: Vec<f64> = c.length_breakpoints().iter().map(|(b, _)| *b).collect();
        let vh_breaks: Vec<f64> = c.force_velocity().breakpoints();
        // One segment: the root model's root functions (its kinks and its turns). More: only
        // the whole muscle's turns. The segments' kinks are stepped through under error
        // control: their velocities ring about the FV breakpoints at low activation, and a
        // restart at every crossing cost 1.2 million restarts and 116 s where stepping
        // through took 1 s for the same P* to 1e-9 (examples/formulations/muscle_mass.toml,
        // rtol 1e-11).
        let mut roots = Vec::new();
        if n == 1 {
            for b in &lh_breaks {
                roots.push(RootSpec {
                    name: format!("lh = {b}"),
                    turn: false,
                });
            }
            for b in &vh_breaks {
                roots.push(RootSpec {
                    name: format!("vh = {b}"),
                    turn: *b == 0.0,
                });
            }
        }
        if n > 1 || !vh_breaks.contains(&0.0) {
            roots.push(RootSpec {
                name: "vh = 0 (turn)".into(),
                turn: true,
            });
        }
        Ok(MuscleMass {
            root,
            segment,
            n,
            inertial_fraction,
            damping,
            distribution,
            node_mass,
            end_mass,
            states,
            roots,
            lh_breaks,
            vh_breaks,
        })
    }

    /// Number of segments N.
    pub fn segments(&self) -> usize {
        self.n
    }

    /// The root model it extends.
    pub fn root(&self) -> &MuscleOscillator {
        &self.root
    }

    /// Node masses M_1..M_N (kg).
    pub fn node_masses(&self) -> &[f64] {
        &self.node_mass
    }

    /// How the mass is put on the nodes.
    pub fn distribution(&self) -> Distribution {
        self.distribution
    }

    /// The bandwidths (upper, lower) of the Jacobian.
    pub const BANDWIDTHS: (usize, usize) = (3, 4);

    /// The Jacobian into any matrix indexed by (row, column), pre-zeroed: dense or band.
    fn fill_jacobian<J>(&self, y: &[f64], u: f64, jac: &mut J)
    where
        J: std::ops::IndexMut<(usize, usize), Output = f64> + ?Sized,
    {
        let n = self.n;
        let act = &self.root.muscle.activation;
        let o = &self.root.oscillator;
        for i in 1..=n {
            let b = 3 * (i - 1);
            jac[(b, b)] = act.d_rate_da(u);
            jac[(b + 1, b + 2)] = 1.0;
        }
        // Segment j's force enters node j's acceleration with +1 and node j-1's with -1.
        for j in 1..=n {
            let (l, v) = self.segment_lv(y, j);
            let (_, [d_a, d_l, d_v]) = self.force_partials(y[3 * (j - 1)], l, v);
            let mut add = |row_node: usize, sign: f64, mass: f64| {
                let r = 3 * (row_node - 1) + 2;
                let s = sign / mass;
                jac[(r, 3 * (j - 1))] += s * d_a;
                // l_j = z_{j-1} - z_j, v_j = zdot_{j-1} - zdot_j.
                jac[(r, 3 * (j - 1) + 1)] -= s * d_l;
                jac[(r, 3 * (j - 1) + 2)] -= s * d_v;
                if j > 1 {
                    jac[(r, 3 * (j - 2) + 1)] += s * d_l;
                    jac[(r, 3 * (j - 2) + 2)] += s * d_v;
                }
            };
            let mass_j = if j == n {
                self.end_mass
            } else {
                self.node_mass[j - 1]
            };
            add(j, 1.0, mass_j);
            if j > 1 {
                add(j - 1, -1.0, self.node_mass[j - 2]);
            }
        }
        let r = 3 * (n - 1) + 2;
        jac[(r, r - 1)] -= o.k / self.end_mass;
        jac[(r, r)] -= o.b / self.end_mass;
    }

    /// A segment's force parts at activation `a`, length `l` and velocity `v`, with `force`
    /// the whole segment force F_i = F0 (a FA FV + FP + beta_f vh).
    #[inline]
    fn segment_force(&self, a: f64, l: f64, v: f64) -> ForceParts {
        let mut f = self.segment.force(a, l, v);
        // Skipped at 0 so that the undamped chain does the root model's operations.
        if self.damping != 0.0 {
            f.force += self.segment.geometry.f0 * self.damping * f.vh;
        }
        f
    }

    /// A segment's force parts and the partial derivatives of F_i in (a_i, l_i, v_i).
    #[inline]
    fn force_partials(&self, a: f64, l: f64, v: f64) -> (ForceParts, [f64; 3]) {
        let sg = &self.segment.geometry;
        let f = self.segment_force(a, l, v);
        let d_a = sg.f0 * f.fa * f.fv;
        let d_l = sg.f0 * (a * f.dfa * f.fv + f.dfp) / sg.l0;
        let mut d_v = sg.f0 * a * f.fa * f.dfv / sg.v_scale;
        if self.damping != 0.0 {
            d_v += sg.f0 * self.damping / sg.v_scale;
        }
        (f, [d_a, d_l, d_v])
    }

    /// Segment i (1-based): length and velocity from the node states.
    #[inline]
    fn segment_lv(&self, y: &[f64], i: usize) -> (f64, f64) {
        let l_tot = self.root.muscle.geometry.l_tot;
        let (z, zd) = (y[3 * (i - 1) + 1], y[3 * (i - 1) + 2]);
        if i == 1 {
            // As the root model writes it (-zd, not 0 - zd: the sign of a zero velocity).
            (l_tot - z, -zd)
        } else {
            (y[3 * (i - 2) + 1] - z, y[3 * (i - 2) + 2] - zd)
        }
    }
}

const NODE_NAMES: [&str; 3] = ["a", "z", "zdot"];
const NODE_LONG_NAMES: [&str; 3] = [
    "activation of segment i",
    "position of node i, z_i = l_tot - q_i (z_N is the oscillator position x)",
    "velocity of node i",
];

impl Model for MuscleMass {
    fn states(&self) -> &[StateVar] {
        &self.states
    }

    fn initial_state(&self) -> Vec<f64> {
        let g = &self.root.muscle.geometry;
        let ls = self.segment.geometry.l0;
        let mut y = vec![0.0; 3 * self.n];
        for i in 1..=self.n {
            // The moving node exactly where the root model starts: x = l_tot - l0.
            y[3 * (i - 1) + 1] = if i == self.n {
                g.l_tot - g.l0
            } else {
                g.l_tot - i as f64 * ls
            };
        }
        y
    }

    fn initial_state_description(&self) -> String {
        "a_i = 0, every segment at l0/N (l_m = l0, z_N = l_tot - l0), at rest, at t = 0, the start of an on-phase".into()
    }

    fn rhs(&self, y: &[f64], u: f64, ydot: &mut [f64]) {
        let n = self.n;
        let act = &self.root.muscle.activation;
        let o = &self.root.oscillator;
        // F_i for i = 1..=N, computed left to right: F_{i+1} is needed for node i.
        let (l, v) = self.segment_lv(y, 1);
        let mut f_i = self.segment_force(y[0], l, v).force;
        for i in 1..=n {
            let b = 3 * (i - 1);
            ydot[b] = act.rate(y[b], u);
            ydot[b + 1] = y[b + 2];
            if i < n {
                let (l, v) = self.segment_lv(y, i + 1);
                let f_next = self.segment_force(y[b + 3], l, v).force;
                ydot[b + 2] = (f_i - f_next) / self.node_mass[i - 1];
                f_i = f_next;
            } else {
                ydot[b + 2] = (f_i - o.k * (y[b + 1] - o.x0) - o.b * y[b + 2]) / self.end_mass;
            }
        }
    }

    fn jacobian(&self, y: &[f64], u: f64, jac: &mut DMatrixViewMut<'_, f64>) {
        self.fill_jacobian(y, u, jac)
    }

    fn bandwidths(&self) -> Option<(usize, usize)> {
        Some(Self::BANDWIDTHS)
    }

    fn jacobian_band(&self, y: &[f64], u: f64, jac: &mut crate::solver::BandMut<'_>) {
        self.fill_jacobian(y, u, jac)
    }

    fn power(&self, y: &[f64], _u: f64) -> f64 {
        let (l, v) = self.segment_lv(y, self.n);
        let b = 3 * (self.n - 1);
        self.segment_force(y[b], l, v).force * y[b + 2]
    }

    fn work_scale(&self) -> f64 {
        self.root.work_scale()
    }

    fn muscle_mass(&self) -> f64 {
        self.root.muscle_mass()
    }

    fn roots(&self) -> &[RootSpec] {
        &self.roots
    }

    fn eval_roots(&self, y: &[f64], g: &mut [f64]) {
        let mut k = 0;
        if self.n == 1 {
            let sg = &self.segment.geometry;
            let (l, v) = self.segment_lv(y, 1);
            let (lh, vh) = (l / sg.l0, v / sg.v_scale);
            for b in &self.lh_breaks {
                g[k] = lh - b;
                k += 1;
            }
            for b in &self.vh_breaks {
                g[k] = vh - b;
                k += 1;
            }
        }
        if k < g.len() {
            g[k] = -y[3 * self.n - 1] / self.root.muscle.geometry.v_scale;
        }
    }

    fn observables(&self) -> &[Quantity] {
        &OBSERVABLES
    }

    fn observe(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        let g = &self.root.muscle.geometry;
        let n = self.n;
        let b = 3 * (n - 1);
        let l_m = g.l_tot - y[b + 1];
        let v_m = -y[b + 2];
        let sg = &self.segment.geometry;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut p_ce, mut p_pe, mut p_damper) = (0.0, 0.0, 0.0);
        // Each segment's force once: the fixed end's (segment 1) and the moving end's (N)
        // are kept for their observables.
        let (mut f_fixed, mut f) = (0.0, None);
        for i in 1..=n {
            let (l_i, v_i) = self.segment_lv(y, i);
            let lh = l_i / sg.l0;
            lo = lo.min(lh);
            hi = hi.max(lh);
            let a_i = y[3 * (i - 1)];
            let parts = self.segment_force(a_i, l_i, v_i);
            p_ce -= sg.f0 * a_i * parts.fa * parts.fv * v_i;
            p_pe -= sg.f0 * parts.fp * v_i;
            p_damper -= sg.f0 * self.damping * parts.vh * v_i;
            if i == 1 {
                f_fixed = parts.force;
            }
            if i == n {
                f = Some(parts);
            }
        }
        let f = f.expect("n >= 1 segments");
        let vals = [
            y[b],
            l_m,
            v_m,
            f.force,
            f.fa,
            f.fv,
            f.fp,
            // Model::power, from the force computed above.
            f.force * y[b + 2],
            l_m / g.l0,
            v_m / g.v_scale,
            f.force / g.f0,
            f_fixed,
            lo,
            hi,
            p_ce,
            p_pe,
            p_damper,
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }

    /// The shortest segment, not the whole muscle: one segment can collapse while the
    /// chain's length stays positive.
    fn shortest_length(&self) -> Option<usize> {
        Some(LH_MIN)
    }

    fn work_loop(&self) -> WorkLoopAxes {
        // lh, vh, F_norm at the root model's indices.
        self.root.work_loop()
    }

    fn name(&self) -> &'static str {
        NAME
    }

    fn parameters(&self) -> Vec<(Param, f64)> {
        let mut p = self.root.parameters();
        p.extend([
            (SEGMENTS, self.n as f64),
            (INERTIAL_FRACTION, self.inertial_fraction),
            (FIBRE_DAMPING, self.damping),
        ]);
        p
    }

    fn derived(&self) -> Vec<(Quantity, f64)> {
        let mut d = self.root.derived();
        let inertial = self.node_mass.iter().sum::<f64>();
        d.push((
            q(
                "segment_l0",
                "m",
                "optimal length of one segment l0/N (at scale lambda)",
            ),
            self.segment.geometry.l0,
        ));
        d.push((
            q(
                "moving_mass",
                "kg",
                "muscle mass carried by the moving nodes, sum of M_i",
            ),
            inertial,
        ));
        d.push((
            q(
                "end_node_mass",
                "kg",
                "muscle mass on the moving end M_N (it moves with the oscillator mass m)",
            ),
            self.node_mass[self.n - 1],
        ));
        d
    }

    fn curves(&self) -> Vec<CurveInfo<'_>> {
        self.root.curves()
    }

    fn sensitivity_params(&self) -> &[Param] {
        if self.root.sensitivity_params().is_empty() {
            &SENSITIVITY_DAMPING_ONLY
        } else {
            &SENSITIVITY_WITH_OSCILLATOR
        }
    }

    fn d_rhs_d_u(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let act = &self.root.muscle.activation;
        for i in 0..self.n {
            out[3 * i] = (1.0 - y[3 * i] * (1.0 - act.beta)) / act.tau_act;
        }
    }

    /// The oscillator's coefficients enter only the moving node's acceleration, whose mass
    /// is m + M_N; beta_f every node's, through dF_i/dbeta_f = F0 vh_i.
    fn d_rhs_d_param(&self, k: usize, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let n = self.n;
        if k == self.root.sensitivity_params().len() {
            let sg = &self.segment.geometry;
            let d_force = |i: usize| sg.f0 * self.segment_lv(y, i).1 / sg.v_scale;
            let mut d_i = d_force(1);
            for i in 1..=n {
                let r = 3 * (i - 1) + 2;
                if i < n {
                    let d_next = d_force(i + 1);
                    out[r] = (d_i - d_next) / self.node_mass[i - 1];
                    d_i = d_next;
                } else {
                    out[r] = d_i / self.end_mass;
                }
            }
            return;
        }
        let b = 3 * (n - 1);
        let (l, v) = self.segment_lv(y, self.n);
        let force = self.segment_force(y[b], l, v).force;
        out[b + 2] = self.root.d_accel_d_coefficient(
            k,
            y[b + 1],
            y[b + 2],
            force,
            self.node_mass[self.n - 1],
        );
    }

    /// power = F_N zdot_N depends on beta_f directly: dF_N/dbeta_f = F0 vh_N.
    fn d_power_d_param(&self, k: usize, y: &[f64], _u: f64) -> f64 {
        if k != self.root.sensitivity_params().len() {
            return 0.0;
        }
        let sg = &self.segment.geometry;
        let v = self.segment_lv(y, self.n).1;
        sg.f0 * (v / sg.v_scale) * y[3 * self.n - 1]
    }

    /// power = F_N zdot_N; F_N depends on a_N, z_{N-1}, z_N, zdot_{N-1}, zdot_N.
    fn d_power_dy(&self, y: &[f64], _u: f64, out: &mut [f64]) {
        out.fill(0.0);
        let n = self.n;
        let b = 3 * (n - 1);
        let (l, v) = self.segment_lv(y, n);
        let (f, [d_a, d_l, d_v]) = self.force_partials(y[b], l, v);
        let zd = y[b + 2];
        out[b] = d_a * zd;
        out[b + 1] = -d_l * zd;
        out[b + 2] = -d_v * zd + f.force;
        if n > 1 {
            out[b - 2] = d_l * zd;
            out[b - 1] = d_v * zd;
        }
    }
}
