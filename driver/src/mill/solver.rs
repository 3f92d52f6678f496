//! The explicit dynamic solver: plane strain, updated Lagrangian, 4-node quadrilaterals with
//! one-point integration, Flanagan–Belytschko hourglass control, linear and quadratic bulk
//! viscosity, central differences with lumped mass, Green–Naghdi corotational stress update
//! through a VUMAT (called in blocks, in parallel), penalty contact with regularised Coulomb
//! friction against an analytical rigid roller, a frictionless hopper wall, prescribed
//! velocities, follower pressure and gravity. Energies are accounted as ABAQUS/Explicit does.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::mesh::Mesh;
use super::vumat::{Entry, Vumat};
use breakage::ffi::BreakageStatus;
use rayon::prelude::*;

/// Every numerical setting of the solver, with its unit and default (the scene's
/// `[solver]` section).
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// Factor on the stable time step (-). Default 0.9; lower it (0.6–0.8) if a run with
    /// stiff contact or strong distortion goes unstable.
    pub safety: f64,
    /// Linear bulk viscosity b1 (-). Default 0.06, as ABAQUS/Explicit; damps ringing.
    pub bulk_linear: f64,
    /// Quadratic bulk viscosity b2 (-). Default 1.2, as ABAQUS/Explicit; smears shocks.
    pub bulk_quadratic: f64,
    /// Flanagan–Belytschko hourglass stiffness, as a fraction of the element's dilatational
    /// modulus (-). Default 0.05; raise it if the hourglass energy is small but the mesh
    /// shows zig-zag modes, lower it if it exceeds a few % of the internal energy.
    pub hourglass_stiffness: f64,
    /// Hourglass viscosity, as a fraction of critical damping of a node (-). Default 0.1.
    pub hourglass_viscosity: f64,
    /// Normal (and tangential) penalty stiffness of a contact node, as a fraction of the
    /// material's dilatational modulus K + 4G/3 (N/m per m of depth over Pa). Default 0.5:
    /// penetrations of a few % of the gap at mill pressures, at no cost in time step.
    pub contact_stiffness: f64,
    /// Elements per VUMAT call (-). Default 64 (ABAQUS uses 136); any size gives the same
    /// result.
    pub block: usize,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            safety: 0.9,
            bulk_linear: 0.06,
            bulk_quadratic: 1.2,
            hourglass_stiffness: 0.05,
            hourglass_viscosity: 0.1,
            contact_stiffness: 0.5,
            block: 64,
        }
    }
}

/// The material of every element.
pub struct Material<'a> {
    /// The VUMAT.
    pub vumat: &'a Vumat,
    /// PROPS.
    pub props: Vec<f64>,
    /// NSTATEV and the initial state variables.
    pub state0: Vec<f64>,
    /// Dilatational modulus K + 4G/3 of the undamaged material (Pa), for wave speeds.
    pub wave_modulus: f64,
    /// The breakage layout: STATEV(1) = B degrades the moduli by (1 - theta B) and
    /// STATEV(4..7) are the dissipations. `None` for other materials.
    pub breakage_theta: Option<f64>,
    /// Bulk density (kg/m³), physical (before mass scaling).
    pub density: f64,
}

/// An analytical rigid roller turning at a prescribed speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roller {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Peripheral speed after the ramp (m/s); positive turns counter-clockwise.
    pub speed: f64,
    /// Duration of the linear speed ramp (s).
    pub ramp: f64,
    /// Coulomb friction coefficient between the material and the roller (-).
    pub friction: f64,
}

impl Roller {
    /// Angular velocity at time `t` (rad/s).
    pub fn omega(&self, t: f64) -> f64 {
        let f = if self.ramp > 0.0 {
            (t / self.ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        f * self.speed / self.radius
    }
}

/// A frictionless wall `x <= x_wall` for `y >= y_min`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Position (m).
    pub x: f64,
    /// Lower end (m).
    pub y_min: f64,
}

/// A problem for the solver.
pub struct Problem<'a> {
    /// The mesh (reference configuration).
    pub mesh: Mesh,
    /// The material.
    pub material: Material<'a>,
    /// Mass-scaling factor on the density of every element (-); 1 for none.
    pub mass_scaling: f64,
    /// If positive, elements whose initial stable step is below it are mass scaled to it
    /// (s), on top of `mass_scaling`.
    pub target_dt: f64,
    /// Gravity (m/s²), acting on the physical mass.
    pub gravity: [f64; 2],
    /// Prescribed velocities: (node, direction 0 = x / 1 = y, velocity m/s).
    pub prescribed: Vec<(usize, usize, f64)>,
    /// Edges (a, b) loaded by the follower pressure, ordered so that the material lies to
    /// the left of a→b.
    pub pressure_edges: Vec<(usize, usize)>,
    /// Pressure on those edges (Pa), compressive positive.
    pub pressure: f64,
    /// Duration of the linear pressure ramp (s).
    pub pressure_ramp: f64,
    /// The rigid roller, if any.
    pub roller: Option<Roller>,
    /// The hopper wall, if any.
    pub wall: Option<Wall>,
    /// Nodes checked for contact with the roller and the wall.
    pub contact_nodes: Vec<usize>,
    /// Elements whose centroid falls below this height (m), with no node in contact, are
    /// frozen and dropped from the computation.
    pub freeze_below: Option<f64>,
    /// Initial velocities (m/s), if not at rest.
    pub initial_velocity: Option<Vec<[f64; 2]>>,
    /// Numerical settings.
    pub params: SolverParams,
}

impl Problem<'_> {
    /// Settings a solver cannot run with (the mill scene validates its own values before;
    /// this guards a problem built directly): each would give a NaN or no time step.
    fn check(&self) -> Result<(), SolveError> {
        let bad = |m: String| Err(SolveError::Invalid(m));
        let p = &self.params;
        let m = &self.material;
        let n = self.mesh.nodes.len();
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if self.mesh.elements.is_empty() {
            return bad("the mesh has no elements".into());
        }
        if let Some(e) = self
            .mesh
            .elements
            .iter()
            .position(|c| c.iter().any(|&i| i >= n))
        {
            return bad(format!(
                "element {} names a node beyond the {n} nodes",
                e + 1
            ));
        }
        for (v, name) in [
            (p.safety, "params.safety"),
            (p.contact_stiffness, "params.contact_stiffness"),
            (self.mass_scaling, "mass_scaling"),
            (m.wave_modulus, "material.wave_modulus"),
            (m.density, "material.density"),
        ] {
            if !positive(v) {
                return bad(format!("{name} = {v} must be positive"));
            }
        }
        for (v, name) in [
            (p.bulk_linear, "params.bulk_linear"),
            (p.bulk_quadratic, "params.bulk_quadratic"),
            (p.hourglass_stiffness, "params.hourglass_stiffness"),
            (p.hourglass_viscosity, "params.hourglass_viscosity"),
            (self.target_dt, "target_dt"),
            (self.pressure_ramp, "pressure_ramp"),
        ] {
            if !non_negative(v) {
                return bad(format!("{name} = {v} must be >= 0"));
            }
        }
        if p.block == 0 {
            return bad("params.block must be at least 1".into());
        }
        if m.breakage_theta.is_some() && (m.props.len() < 2 || m.state0.is_empty()) {
            return bad("the breakage material needs PROPS(1..2) = K, G and STATEV(1) = B".into());
        }
        if let Some(&(node, dir, _)) = self.prescribed.iter().find(|&&(i, d, _)| i >= n || d > 1) {
            return bad(format!(
                "prescribed velocity on node {node}, direction {dir}"
            ));
        }
        if self.initial_velocity.as_ref().is_some_and(|v| v.len() != n) {
            return bad(format!("initial_velocity must give {n} velocities"));
        }
        if self.pressure_edges.iter().any(|&(a, b)| a >= n || b >= n) {
            return bad(format!("a pressure edge names a node beyond the {n} nodes"));
        }
        if let Some(&node) = self.contact_nodes.iter().find(|&&i| i >= n) {
            return bad(format!("contact node {node} beyond the {n} nodes"));
        }
        if let Some(r) = &self.roller {
            let ok = positive(r.radius)
                && non_negative(r.friction)
                && non_negative(r.ramp)
                && r.speed.is_finite();
            if !ok {
                return bad(format!(
                    "roller {r:?}: radius > 0, friction, ramp >= 0, finite speed"
                ));
            }
        }
        Ok(())
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// An element's area became non-positive.
    Inverted {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
        /// Its area (m²).
        area: f64,
    },
    /// An element's stable time step collapsed (it is being crushed flat).
    Collapsed {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
        /// Its stable step and the first one (s).
        dt: f64,
        /// See `dt`.
        dt0: f64,
    },
    /// The material rejected its input (fatal: bad PROPS, a corrupt state).
    Material {
        /// Time (s).
        time: f64,
        /// The material's message.
        message: String,
    },
    /// The problem itself is invalid (a setting out of range, an empty mesh).
    Invalid(String),
    /// Something became non-finite.
    Unstable {
        /// Time (s).
        time: f64,
        /// What.
        what: String,
    },
}

impl std::fmt::Display for SolveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolveError::Inverted {
                element,
                time,
                area,
            } => write!(
                f,
                "element {} inverted at t = {:.6e} s (area {:.3e} m^2): the mesh is too \
                 distorted; refine it, lower the speed or raise the hourglass stiffness",
                element + 1,
                time,
                area
            ),
            SolveError::Collapsed {
                element,
                time,
                dt,
                dt0,
            } => write!(
                f,
                "element {} is collapsing at t = {:.6e} s: its stable time step fell to {:.3e} s \
                 (from {:.3e} s); the mesh is too distorted: refine it, lower the speed or \
                 raise the hourglass stiffness",
                element + 1,
                time,
                dt,
                dt0
            ),
            SolveError::Invalid(m) => write!(f, "invalid problem: {m}"),
            SolveError::Material { time, message } => {
                write!(
                    f,
                    "the material stopped the run at t = {time:.6e} s: {message}"
                )
            }
            SolveError::Unstable { time, what } => write!(
                f,
                "the run went unstable at t = {time:.6e} s: {what}; lower solver.safety or \
                 solver.contact_stiffness"
            ),
        }
    }
}

/// The energy account (J per m of depth, half model where the scene is one).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Energy {
    /// Work of the roller on the material, ∫ M ω dt.
    pub roller_work: f64,
    /// Work of the pressure, gravity and prescribed velocities.
    pub external_work: f64,
    /// Internal energy ALLIE (work of the stresses).
    pub internal: f64,
    /// Internal energy as the elements compute it, ∫ σ : Δε dV (a cross-check of
    /// `internal`).
    pub internal_elements: f64,
    /// Breakage dissipation (part of the internal energy).
    pub breakage: f64,
    /// Compaction dissipation.
    pub compaction: f64,
    /// Frictional (shear) dissipation in the material.
    pub shear: f64,
    /// Elastic energy released at tension cut-off.
    pub tension: f64,
    /// Kinetic energy of the active nodes.
    pub kinetic: f64,
    /// Kinetic energy carried away by frozen material.
    pub kinetic_out: f64,
    /// Viscous (bulk viscosity) dissipation ALLVD.
    pub viscous: f64,
    /// Hourglass energy (stored and dissipated), ALLAE.
    pub artificial: f64,
    /// Contact friction dissipation ALLFD.
    pub friction: f64,
    /// Elastic energy in the contact penalty springs.
    pub penalty: f64,
    /// Work done on the material by the contact forces (internal to the account).
    pub contact_on_material: f64,
    /// Kinetic energy at time 0.
    pub initial_kinetic: f64,
}

impl Energy {
    /// Stored (recoverable) energy: internal minus the material dissipations.
    pub fn stored(&self) -> f64 {
        self.internal - self.breakage - self.compaction - self.shear - self.tension
    }
    /// ETOTAL: what the account misses (zero for an exact balance).
    pub fn balance(&self) -> f64 {
        self.internal
            + self.kinetic
            + self.kinetic_out
            + self.viscous
            + self.artificial
            + self.friction
            + self.penalty
            - self.roller_work
            - self.external_work
            - self.initial_kinetic
    }
    /// The balance error relative to the largest energy in the account.
    pub fn balance_error(&self) -> f64 {
        let scale = [
            self.roller_work.abs(),
            self.external_work.abs(),
            self.internal.abs(),
            self.kinetic.abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        if scale > 0.0 {
            self.balance().abs() / scale
        } else {
            0.0
        }
    }
}

const NCOMP: usize = 4; // 11, 22, 33, 12
const NDEFGRAD: usize = 5; // 11, 22, 33, 12, 21
const H: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

#[derive(Clone)]
struct Elem {
    n: [usize; 4],
    b0: [[f64; 4]; 2],
    mass: f64,
    mass_phys: f64,
    stress: [f64; NCOMP],
    state: Vec<f64>,
    ener: [f64; 2],
    q_hg: [f64; 2],
    frozen: bool,
    crossed: Option<(f64, f64)>,
    // Results of the last pass.
    force: [f64; 8],
    force_bv: [f64; 8],
    force_hg: [f64; 8],
    dt: f64,
    global_stress: [f64; NCOMP],
    area: f64,
}

/// Per-block buffers for the VUMAT call (allocated once).
struct Scratch {
    cap: usize,
    nstatev: usize,
    idx: Vec<usize>,
    density: Vec<f64>,
    coord: Vec<f64>,
    char_length: Vec<f64>,
    strain_inc: Vec<f64>,
    rel_spin: Vec<f64>,
    temp: Vec<f64>,
    stretch_old: Vec<f64>,
    stretch_new: Vec<f64>,
    defgrad_old: Vec<f64>,
    defgrad_new: Vec<f64>,
    stress_old: Vec<f64>,
    stress_new: Vec<f64>,
    state_old: Vec<f64>,
    state_new: Vec<f64>,
    ei_old: Vec<f64>,
    ei_new: Vec<f64>,
    ed_old: Vec<f64>,
    ed_new: Vec<f64>,
    kin: Vec<Kin>,
}

#[derive(Clone, Copy, Default)]
struct Kin {
    area_mid: f64,
    area_new: f64,
    b_new: [[f64; 4]; 2],
    gamma: [f64; 4],
    q: [f64; 2],
    drot: (f64, f64),
    rot_new: (f64, f64),
    deps: [f64; NCOMP],
    div: f64,
    len: f64,
    centroid_y: f64,
}

impl Scratch {
    fn new(cap: usize, nstatev: usize) -> Scratch {
        let z = |k: usize| vec![0.0; cap * k];
        Scratch {
            cap,
            nstatev,
            idx: Vec::with_capacity(cap),
            density: z(1),
            coord: z(2),
            char_length: z(1),
            strain_inc: z(NCOMP),
            rel_spin: z(1),
            temp: z(1),
            stretch_old: z(NCOMP),
            stretch_new: z(NCOMP),
            defgrad_old: z(NDEFGRAD),
            defgrad_new: z(NDEFGRAD),
            stress_old: z(NCOMP),
            stress_new: z(NCOMP),
            state_old: z(nstatev.max(1)),
            state_new: z(nstatev.max(1)),
            ei_old: z(1),
            ei_new: z(1),
            ed_old: z(1),
            ed_new: z(1),
            kin: vec![Kin::default(); cap],
        }
    }
}

/// Mean gradients of the shape functions of a quadrilateral at its centre, and its area.
fn gradients(x: &[[f64; 2]; 4]) -> ([[f64; 4]; 2], f64) {
    let [p1, p2, p3, p4] = *x;
    let a = 0.5 * ((p3[0] - p1[0]) * (p4[1] - p2[1]) + (p2[0] - p4[0]) * (p3[1] - p1[1]));
    let f = 0.5 / a;
    (
        [
            [
                f * (p2[1] - p4[1]),
                f * (p3[1] - p1[1]),
                f * (p4[1] - p2[1]),
                f * (p1[1] - p3[1]),
            ],
            [
                f * (p4[0] - p2[0]),
                f * (p1[0] - p3[0]),
                f * (p2[0] - p4[0]),
                f * (p3[0] - p1[0]),
            ],
        ],
        a,
    )
}

/// F = Σ x_I ⊗ ∂N_I/∂X, as [F11, F12, F21, F22].
fn defgrad(x: &[[f64; 2]; 4], b0: &[[f64; 4]; 2]) -> [f64; 4] {
    let mut f = [0.0; 4];
    for i in 0..4 {
        f[0] += x[i][0] * b0[0][i];
        f[1] += x[i][0] * b0[1][i];
        f[2] += x[i][1] * b0[0][i];
        f[3] += x[i][1] * b0[1][i];
    }
    f
}

/// Rotation of the polar decomposition F = R U in 2D, as (cos, sin).
fn polar(f: &[f64; 4]) -> (f64, f64) {
    let (a, b) = (f[0] + f[3], f[2] - f[1]);
    let n = (a * a + b * b).sqrt();
    (a / n, b / n)
}

/// Characteristic length: area over the largest edge or diagonal.
fn char_length(x: &[[f64; 2]; 4], area: f64) -> f64 {
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let m = [
        d(x[0], x[1]),
        d(x[1], x[2]),
        d(x[2], x[3]),
        d(x[3], x[0]),
        d(x[0], x[2]),
        d(x[1], x[3]),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    area / m
}

/// Read-only view of what an element pass needs.
struct Ctx<'s, 'a> {
    x: &'s [[f64; 2]],
    x_old: &'s [[f64; 2]],
    v: &'s [[f64; 2]],
    dt: f64,
    time: f64,
    material: &'s Material<'a>,
    params: &'s SolverParams,
    name: &'s [u8; 81],
}

#[derive(Clone, Copy)]
struct PassStats {
    dt: f64,
    dt_element: usize,
    internal: f64,
    diss: [f64; 4],
    error: Option<(usize, f64)>,
    nonfinite: bool,
    material_failures: u64,
    material_message: Option<[u8; 256]>,
    fatal: Option<[u8; 256]>,
    crossed_mass: f64,
}

impl PassStats {
    fn empty() -> Self {
        PassStats {
            dt: f64::INFINITY,
            dt_element: 0,
            internal: 0.0,
            diss: [0.0; 4],
            error: None,
            nonfinite: false,
            material_failures: 0,
            material_message: None,
            fatal: None,
            crossed_mass: 0.0,
        }
    }
    fn merge(mut self, o: PassStats) -> Self {
        if o.dt < self.dt {
            self.dt = o.dt;
            self.dt_element = o.dt_element;
        }
        self.internal += o.internal;
        for k in 0..4 {
            self.diss[k] += o.diss[k];
        }
        self.error = match (self.error, o.error) {
            (Some(a), Some(b)) => Some(if a.0 < b.0 { a } else { b }),
            (a, b) => a.or(b),
        };
        self.nonfinite |= o.nonfinite;
        self.material_failures += o.material_failures;
        self.material_message = self.material_message.or(o.material_message);
        self.fatal = self.fatal.or(o.fatal);
        self.crossed_mass += o.crossed_mass;
        self
    }
}

fn wave_modulus(m: &Material<'_>, state: &[f64]) -> f64 {
    match m.breakage_theta {
        Some(theta) => m.wave_modulus * (1.0 - theta * state.first().copied().unwrap_or(0.0)),
        None => m.wave_modulus,
    }
}

/// Updates one block of elements: kinematics, the VUMAT call, forces, time step.
fn element_block(first: usize, elems: &mut [Elem], s: &mut Scratch, c: &Ctx<'_, '_>) -> PassStats {
    let mut st = PassStats::empty();
    s.idx.clear();
    for (k, e) in elems.iter().enumerate() {
        if !e.frozen {
            s.idx.push(k);
        }
    }
    let nb = s.idx.len();
    if nb == 0 {
        return st;
    }
    debug_assert!(nb <= s.cap);
    let nsv = s.nstatev;
    let p = c.params;
    for (j, &k) in s.idx.iter().enumerate() {
        let e = &elems[k];
        let xo = e.n.map(|i| c.x_old[i]);
        let xn = e.n.map(|i| c.x[i]);
        let vh = e.n.map(|i| c.v[i]);
        let mut xm = [[0.0; 2]; 4];
        for i in 0..4 {
            xm[i] = [0.5 * (xo[i][0] + xn[i][0]), 0.5 * (xo[i][1] + xn[i][1])];
        }
        let (bm, am) = gradients(&xm);
        let (bn, an) = gradients(&xn);
        if an <= 0.0 || am <= 0.0 || !an.is_finite() {
            let el = first + k;
            if st.error.is_none_or(|(e0, _)| el < e0) {
                st.error = Some((el, an));
            }
            continue;
        }
        // Velocity gradient at mid-increment.
        let mut l = [0.0; 4];
        for i in 0..4 {
            l[0] += vh[i][0] * bm[0][i];
            l[1] += vh[i][0] * bm[1][i];
            l[2] += vh[i][1] * bm[0][i];
            l[3] += vh[i][1] * bm[1][i];
        }
        let d = [l[0], l[3], 0.5 * (l[1] + l[2])];
        let spin = 0.5 * (l[2] - l[1]);
        let fo = defgrad(&xo, &e.b0);
        let fnew = defgrad(&xn, &e.b0);
        let fm: [f64; 4] = std::array::from_fn(|i| 0.5 * (fo[i] + fnew[i]));
        let ((co, so), (cn, sn), (cm, sm)) = (polar(&fo), polar(&fnew), polar(&fm));
        let dt = c.dt;
        let e11 = (cm * cm * d[0] + 2.0 * cm * sm * d[2] + sm * sm * d[1]) * dt;
        let e22 = (sm * sm * d[0] - 2.0 * cm * sm * d[2] + cm * cm * d[1]) * dt;
        let e12 = ((cm * cm - sm * sm) * d[2] + cm * sm * (d[1] - d[0])) * dt;
        // Rotation of the corotational frame over the increment.
        let (cd, sd) = (cn * co + sn * so, sn * co - cn * so);
        let dphi = sd.atan2(cd);
        // Hourglass shape vectors at mid-increment.
        let hx: f64 = (0..4).map(|i| H[i] * xm[i][0]).sum();
        let hy: f64 = (0..4).map(|i| H[i] * xm[i][1]).sum();
        let gamma: [f64; 4] =
            std::array::from_fn(|i| 0.25 * (H[i] - hx * bm[0][i] - hy * bm[1][i]));
        let q = [
            (0..4).map(|i| gamma[i] * vh[i][0]).sum::<f64>(),
            (0..4).map(|i| gamma[i] * vh[i][1]).sum::<f64>(),
        ];
        s.kin[j] = Kin {
            area_mid: am,
            area_new: an,
            b_new: bn,
            gamma,
            q,
            drot: (cd, sd),
            rot_new: (cn, sn),
            deps: [e11, e22, 0.0, e12],
            div: d[0] + d[1],
            len: char_length(&xn, an),
            centroid_y: 0.25 * (xn[0][1] + xn[1][1] + xn[2][1] + xn[3][1]),
        };
        // VUMAT arrays, component-major with stride nb.
        s.density[j] = e.mass_phys / am;
        let cx: f64 = xm.iter().map(|p| p[0]).sum::<f64>() * 0.25;
        let cy: f64 = xm.iter().map(|p| p[1]).sum::<f64>() * 0.25;
        s.coord[j] = cx;
        s.coord[j + nb] = cy;
        s.char_length[j] = am.sqrt();
        s.temp[j] = 0.0;
        for (comp, v) in [e11, e22, 0.0, e12].into_iter().enumerate() {
            s.strain_inc[j + comp * nb] = v;
        }
        s.rel_spin[j] = -(spin * dt - dphi);
        let stretch = |f: &[f64; 4], (cp, sp): (f64, f64)| {
            [
                cp * f[0] + sp * f[2],
                -sp * f[1] + cp * f[3],
                1.0,
                cp * f[1] + sp * f[3],
            ]
        };
        let (uo, un) = (stretch(&fo, (co, so)), stretch(&fnew, (cn, sn)));
        for comp in 0..NCOMP {
            s.stretch_old[j + comp * nb] = uo[comp];
            s.stretch_new[j + comp * nb] = un[comp];
            s.stress_old[j + comp * nb] = e.stress[comp];
        }
        let (go, gn) = (
            [fo[0], fo[3], 1.0, fo[1], fo[2]],
            [fnew[0], fnew[3], 1.0, fnew[1], fnew[2]],
        );
        for comp in 0..NDEFGRAD {
            s.defgrad_old[j + comp * nb] = go[comp];
            s.defgrad_new[j + comp * nb] = gn[comp];
        }
        for (v, &value) in e.state.iter().enumerate() {
            s.state_old[j + v * nb] = value;
        }
        s.ei_old[j] = e.ener[0];
        s.ed_old[j] = e.ener[1];
    }
    if st.error.is_some() {
        return st;
    }
    let (nbi, ndir, nshr, nsvi, nfield, nprops, lanneal) = (
        nb as i32,
        3i32,
        1i32,
        nsv as i32,
        0i32,
        c.material.props.len() as i32,
        0i32,
    );
    // Step time and total time coincide: the solver runs one step. Time 0 with a zero
    // increment is ABAQUS's packaging (data-check) call.
    let (step_time, total_time) = (c.time, c.time);
    let field = 0.0f64;
    // The 33 arguments of the VUMAT, then whatever the entry adds.
    macro_rules! vumat {
        ($f:expr $(, $extra:expr)*) => {
            $f(
                &nbi,
                &ndir,
                &nshr,
                &nsvi,
                &nfield,
                &nprops,
                &lanneal,
                &step_time,
                &total_time,
                &c.dt,
                c.name.as_ptr().cast(),
                s.coord.as_ptr(),
                s.char_length.as_ptr(),
                c.material.props.as_ptr(),
                s.density.as_ptr(),
                s.strain_inc.as_mut_ptr(),
                s.rel_spin.as_ptr(),
                s.temp.as_ptr(),
                s.stretch_old.as_ptr(),
                s.defgrad_old.as_ptr(),
                &field,
                s.stress_old.as_ptr(),
                s.state_old.as_ptr(),
                s.ei_old.as_ptr(),
                s.ed_old.as_ptr(),
                s.temp.as_ptr(),
                s.stretch_new.as_ptr(),
                s.defgrad_new.as_ptr(),
                &field,
                s.stress_new.as_mut_ptr(),
                s.state_new.as_mut_ptr(),
                s.ei_new.as_mut_ptr(),
                s.ed_new.as_mut_ptr()
                $(, $extra)*
            )
        };
    }
    let mut msg = [0u8; 256];
    match c.material.vumat.f {
        // SAFETY: every array holds nb points of the sizes the VUMAT contract gives for
        // ndir = 3, nshr = 1, nstatev = nsv and nprops; old and new arrays are distinct.
        Entry::Abaqus(f) => unsafe { vumat!(f) },
        // SAFETY: as above; the message buffer holds its length.
        Entry::Status(f) => {
            let status = unsafe { vumat!(f, msg.as_mut_ptr().cast(), msg.len() as i32) };
            match status {
                BreakageStatus::BreakageOk => {}
                BreakageStatus::BreakageCutBack => {
                    st.material_failures += 1;
                    if st.material_message.is_none() {
                        st.material_message = Some(msg);
                    }
                }
                _ => {
                    st.fatal = Some(msg);
                    return st;
                }
            }
        }
    }
    for (j, &k) in s.idx.iter().enumerate() {
        let kin = s.kin[j];
        let e = &mut elems[k];
        let mut sig = [0.0; NCOMP];
        let mut work = 0.0;
        for comp in 0..NCOMP {
            sig[comp] = s.stress_new[j + comp * nb];
            let w = if comp == 3 { 2.0 } else { 1.0 };
            work += w * 0.5 * (e.stress[comp] + sig[comp]) * kin.deps[comp];
        }
        if sig.iter().any(|v| !v.is_finite()) {
            st.nonfinite = true;
            continue;
        }
        st.internal += work * kin.area_mid;
        if c.material.breakage_theta.is_some() && nsv >= 7 {
            for q in 0..4 {
                st.diss[q] += (s.state_new[j + (3 + q) * nb] - e.state[3 + q]) * kin.area_mid;
            }
        }
        e.stress = sig;
        for v in 0..nsv {
            e.state[v] = s.state_new[j + v * nb];
        }
        e.ener = [s.ei_new[j], s.ed_new[j]];
        // Cauchy stress in the global frame.
        let (cr, sr) = kin.rot_new;
        let g11 = cr * cr * sig[0] - 2.0 * cr * sr * sig[3] + sr * sr * sig[1];
        let g22 = sr * sr * sig[0] + 2.0 * cr * sr * sig[3] + cr * cr * sig[1];
        let g12 = cr * sr * (sig[0] - sig[1]) + (cr * cr - sr * sr) * sig[3];
        e.global_stress = [g11, g22, sig[2], g12];
        e.area = kin.area_new;
        // First crossing of the gap line (centroid at the end of the increment).
        if e.crossed.is_none() && kin.centroid_y < 0.0 {
            e.crossed = Some((c.time, e.mass_phys / kin.area_new));
            st.crossed_mass += e.mass_phys;
        }
        // Wave speed of the current state, scaled density.
        let rho = e.mass / kin.area_new;
        let modulus = wave_modulus(c.material, &e.state);
        let cw = (modulus / rho).sqrt();
        let len = kin.len;
        // Bulk viscosity (tension positive).
        let div = kin.div;
        let mut sbv = p.bulk_linear * rho * cw * len * div;
        if div < 0.0 {
            sbv -= rho * (p.bulk_quadratic * len).powi(2) * div * div;
        }
        let xi = p.bulk_linear - p.bulk_quadratic.powi(2) * (len / cw) * div.min(0.0);
        e.dt = p.safety * (len / cw) * ((1.0 + xi * xi).sqrt() - xi);
        if e.dt < st.dt {
            st.dt = e.dt;
            st.dt_element = first + k;
        }
        // Hourglass: stiffness part rotated with the element, plus viscosity.
        let (cd, sd) = kin.drot;
        let qh = e.q_hg;
        let mut qrot = [cd * qh[0] - sd * qh[1], sd * qh[0] + cd * qh[1]];
        let bb: f64 = (0..4)
            .map(|i| kin.b_new[0][i].powi(2) + kin.b_new[1][i].powi(2))
            .sum();
        let k_hg = 2.0 * p.hourglass_stiffness * modulus * kin.area_new * bb;
        let c_hg = 4.0 * p.hourglass_viscosity * rho * cw * kin.area_new.sqrt();
        for dir in 0..2 {
            qrot[dir] += k_hg * kin.q[dir] * c.dt;
        }
        e.q_hg = qrot;
        let an = kin.area_new;
        for i in 0..4 {
            let (bx, by) = (kin.b_new[0][i], kin.b_new[1][i]);
            e.force[2 * i] = -an * (g11 * bx + g12 * by);
            e.force[2 * i + 1] = -an * (g12 * bx + g22 * by);
            e.force_bv[2 * i] = -an * sbv * bx;
            e.force_bv[2 * i + 1] = -an * sbv * by;
            for dir in 0..2 {
                e.force_hg[2 * i + dir] = -(qrot[dir] + c_hg * kin.q[dir]) * kin.gamma[i];
            }
        }
    }
    st
}

#[derive(Clone, Copy, Default)]
struct ContactNode {
    node: usize,
    ft: f64,
    touching: bool,
}

/// The solver's state.
pub struct Solver<'a> {
    /// The problem.
    pub problem: Problem<'a>,
    name: [u8; 81],
    /// Current nodal coordinates (m).
    pub x: Vec<[f64; 2]>,
    x_old: Vec<[f64; 2]>,
    /// Nodal velocities at the last half step (m/s).
    pub v: Vec<[f64; 2]>,
    /// Lumped (scaled) nodal mass (kg/m).
    pub mass: Vec<f64>,
    mass_phys: Vec<f64>,
    presc: Vec<[Option<f64>; 2]>,
    // Nodal forces by kind, now and at the previous step.
    f: [Vec<[f64; 2]>; 6],
    f_prev: [Vec<[f64; 2]>; 6],
    elems: Vec<Elem>,
    scratch: Vec<Scratch>,
    contact: Vec<ContactNode>,
    k_contact: f64,
    node_active: Vec<bool>,
    node_elems: Vec<u32>,
    frozen_count: usize,
    /// Physical mass whose centroid has crossed the gap line y = 0 (kg/m).
    pub mass_passed: f64,
    ke_node: Vec<f64>,
    touching_buf: Vec<bool>,
    /// Time (s).
    pub time: f64,
    /// The current time step (s).
    pub dt: f64,
    dt_prev: f64,
    dt_element: usize,
    /// The first stable time step (s).
    pub dt0: f64,
    /// Steps taken.
    pub steps: u64,
    /// Element updates done (active elements summed over steps).
    pub element_updates: u64,
    /// The energy account.
    pub energy: Energy,
    roller_power: f64,
    pending: [f64; 5],
    // Contact: friction dissipated, penalty energy, roller work of the last step, booked
    // with the nodal work of the same displacement at the next step.
    pending_contact: [f64; 3],
    /// Drive moment on the roller (N·m per m), positive in the turning sense.
    pub moment: f64,
    /// Sum of the contact normal forces' x component on the roller (N/m).
    pub separating_force: f64,
    /// Largest contact penetration at the last step (m).
    pub penetration: f64,
    /// Time spent in the element pass, the contact and the nodal update (s).
    pub timing: [f64; 3],
    /// VUMAT blocks in which some point could not be integrated (it kept its old stress and
    /// state), and the first message.
    pub material_failures: u64,
    /// See `material_failures`.
    pub material_message: Option<String>,
}

const F_INT: usize = 0;
const F_BV: usize = 1;
const F_HG: usize = 2;
const F_CON: usize = 3;
const F_EXT: usize = 4;
const F_BC: usize = 5;

impl<'a> Solver<'a> {
    /// Sets up a problem: masses, the first stable step and the packaging call.
    pub fn new(problem: Problem<'a>) -> Result<Solver<'a>, SolveError> {
        problem.check()?;
        let nn = problem.mesh.nodes.len();
        let ne = problem.mesh.elements.len();
        let nsv = problem.material.state0.len();
        let mut name = [0u8; 81];
        name[..4].copy_from_slice(b"SAND");
        let mut elems = Vec::with_capacity(ne);
        let mut node_elems = vec![0u32; nn];
        let m = &problem.material;
        for (k, conn) in problem.mesh.elements.iter().enumerate() {
            let xs = conn.map(|i| problem.mesh.nodes[i]);
            let (b0, a0) = gradients(&xs);
            if a0 <= 0.0 {
                return Err(SolveError::Inverted {
                    element: k,
                    time: 0.0,
                    area: a0,
                });
            }
            let len = char_length(&xs, a0);
            let mut scale = problem.mass_scaling;
            if problem.target_dt > 0.0 {
                let dt =
                    problem.params.safety * len / (m.wave_modulus / (m.density * scale)).sqrt();
                if dt < problem.target_dt {
                    scale *= (problem.target_dt / dt).powi(2);
                }
            }
            for &i in conn {
                node_elems[i] += 1;
            }
            elems.push(Elem {
                n: *conn,
                b0,
                mass: m.density * scale * a0,
                mass_phys: m.density * a0,
                stress: [0.0; NCOMP],
                state: m.state0.clone(),
                ener: [0.0; 2],
                q_hg: [0.0; 2],
                frozen: false,
                crossed: None,
                force: [0.0; 8],
                force_bv: [0.0; 8],
                force_hg: [0.0; 8],
                dt: f64::INFINITY,
                global_stress: [0.0; NCOMP],
                area: a0,
            });
        }
        let mut mass = vec![0.0; nn];
        let mut mass_phys = vec![0.0; nn];
        for e in &elems {
            for &i in &e.n {
                mass[i] += 0.25 * e.mass;
                mass_phys[i] += 0.25 * e.mass_phys;
            }
        }
        let mut presc = vec![[None; 2]; nn];
        for &(node, dir, vel) in &problem.prescribed {
            presc[node][dir] = Some(vel);
        }
        let block = problem.params.block.max(1);
        let scratch = (0..ne.div_ceil(block))
            .map(|_| Scratch::new(block, nsv))
            .collect();
        let x = problem.mesh.nodes.clone();
        let v = problem
            .initial_velocity
            .clone()
            .unwrap_or_else(|| vec![[0.0; 2]; nn]);
        let contact = problem
            .contact_nodes
            .iter()
            .map(|&node| ContactNode {
                node,
                ..Default::default()
            })
            .collect();
        let k_contact = problem.params.contact_stiffness * m.wave_modulus;
        let z = || vec![[0.0; 2]; nn];
        let mut s = Solver {
            name,
            x_old: x.clone(),
            x,
            v,
            mass,
            mass_phys,
            presc,
            f: [z(), z(), z(), z(), z(), z()],
            f_prev: [z(), z(), z(), z(), z(), z()],
            elems,
            scratch,
            contact,
            k_contact,
            node_active: vec![true; nn],
            node_elems,
            frozen_count: 0,
            mass_passed: 0.0,
            ke_node: vec![0.0; nn],
            touching_buf: Vec::with_capacity(nn),
            time: 0.0,
            dt: 0.0,
            dt_prev: 0.0,
            dt_element: 0,
            dt0: 0.0,
            steps: 0,
            element_updates: 0,
            energy: Energy::default(),
            roller_power: 0.0,
            pending: [0.0; 5],
            pending_contact: [0.0; 3],
            moment: 0.0,
            separating_force: 0.0,
            penetration: 0.0,
            timing: [0.0; 3],
            material_failures: 0,
            material_message: None,
            problem,
        };
        // Packaging call (time 0, zero increment) gives the first forces and time step.
        let v0 = s.v.clone();
        let vz = vec![[0.0; 2]; nn];
        s.v = vz;
        s.element_pass()?;
        s.v = v0;
        s.contact_pass();
        s.external_forces();
        s.dt0 = s.dt;
        s.energy.kinetic = s.kinetic();
        s.energy.initial_kinetic = s.energy.kinetic;
        s.f_prev = s.f.clone();
        Ok(s)
    }

    fn kinetic(&self) -> f64 {
        (0..self.x.len())
            .filter(|&i| self.node_active[i])
            .map(|i| 0.5 * self.mass[i] * (self.v[i][0].powi(2) + self.v[i][1].powi(2)))
            .sum()
    }

    /// The element pass at the current time: stresses, forces, the next time step.
    fn element_pass(&mut self) -> Result<(), SolveError> {
        let t0 = std::time::Instant::now();
        let block = self.problem.params.block.max(1);
        let ctx = Ctx {
            x: &self.x,
            x_old: &self.x_old,
            v: &self.v,
            dt: self.dt,
            time: self.time,
            material: &self.problem.material,
            params: &self.problem.params,
            name: &self.name,
        };
        let st = self
            .elems
            .par_chunks_mut(block)
            .zip(self.scratch.par_iter_mut())
            .enumerate()
            .map(|(b, (chunk, scr))| element_block(b * block, chunk, scr, &ctx))
            .reduce(PassStats::empty, PassStats::merge);
        if let Some((element, area)) = st.error {
            return Err(SolveError::Inverted {
                element,
                time: self.time,
                area,
            });
        }
        let text = |m: &[u8; 256]| {
            let n = m.iter().position(|&b| b == 0).unwrap_or(m.len());
            String::from_utf8_lossy(&m[..n]).into_owned()
        };
        if let Some(m) = &st.fatal {
            return Err(SolveError::Material {
                time: self.time,
                message: text(m),
            });
        }
        if st.material_failures > 0 {
            self.material_failures += st.material_failures;
            if self.material_message.is_none() {
                self.material_message = st
                    .material_message
                    .as_ref()
                    .map(|m| format!("t = {:.6e} s: {}", self.time, text(m)));
            }
        }
        if st.nonfinite {
            return Err(SolveError::Unstable {
                time: self.time,
                what: "the material returned a non-finite stress".into(),
            });
        }
        // Booked with the nodal work of the same displacement, at the next step.
        self.pending = [st.internal, st.diss[0], st.diss[1], st.diss[2], st.diss[3]];
        for k in [F_INT, F_BV, F_HG] {
            self.f[k].iter_mut().for_each(|f| *f = [0.0; 2]);
        }
        let mut active = 0u64;
        for e in self.elems.iter().filter(|e| !e.frozen) {
            active += 1;
            for (i, &n) in e.n.iter().enumerate() {
                for d in 0..2 {
                    self.f[F_INT][n][d] += e.force[2 * i + d];
                    self.f[F_BV][n][d] += e.force_bv[2 * i + d];
                    self.f[F_HG][n][d] += e.force_hg[2 * i + d];
                }
            }
        }
        self.element_updates += active;
        self.mass_passed += st.crossed_mass;
        if st.dt.is_finite() {
            self.dt = st.dt;
            self.dt_element = st.dt_element;
        }
        self.timing[0] += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Contact forces at the current configuration, with the slip of the last half step.
    fn contact_pass(&mut self) {
        let t0 = std::time::Instant::now();
        self.f[F_CON].iter_mut().for_each(|f| *f = [0.0; 2]);
        let (k, dt) = (self.k_contact, self.dt_prev);
        let mut moment = 0.0;
        let mut sep = 0.0;
        let mut pen = 0.0f64;
        let mut penalty = 0.0;
        let mut friction = 0.0;
        let t_mid = self.time - 0.5 * dt;
        for cn in self.contact.iter_mut() {
            let n = cn.node;
            if !self.node_active[n] {
                cn.ft = 0.0;
                cn.touching = false;
                continue;
            }
            let p = self.x[n];
            let mut force = [0.0; 2];
            cn.touching = false;
            if let Some(r) = &self.problem.roller {
                let d = [p[0] - r.center[0], p[1] - r.center[1]];
                let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let g = dist - r.radius;
                if g < 0.0 && dist > 0.0 {
                    let nrm = [d[0] / dist, d[1] / dist];
                    let t = [-nrm[1], nrm[0]];
                    let fnorm = -k * g;
                    let vs = r.omega(t_mid) * r.radius;
                    let vn = self.v[n];
                    let slip = (vs - (vn[0] * t[0] + vn[1] * t[1])) * dt;
                    let old = cn.ft;
                    let lim = r.friction * fnorm;
                    let ft = (old + k * slip).clamp(-lim, lim);
                    friction += ft * (slip - (ft - old) / k);
                    cn.ft = ft;
                    force = [fnorm * nrm[0] + ft * t[0], fnorm * nrm[1] + ft * t[1]];
                    moment += r.radius * ft;
                    sep -= fnorm * nrm[0];
                    pen = pen.max(-g);
                    penalty += 0.5 * k * g * g + 0.5 * ft * ft / k;
                    cn.touching = true;
                } else {
                    // Opening releases the tangential spring: dissipated.
                    friction += 0.5 * cn.ft * cn.ft / k;
                    cn.ft = 0.0;
                }
            }
            if let Some(w) = &self.problem.wall {
                if p[1] >= w.y_min && p[0] > w.x {
                    let g = p[0] - w.x;
                    force[0] -= k * g;
                    penalty += 0.5 * k * g * g;
                    pen = pen.max(g);
                    cn.touching = true;
                }
            }
            self.f[F_CON][n] = force;
        }
        self.moment = moment;
        self.separating_force = sep;
        self.penetration = pen;
        self.pending_contact[0] = friction;
        self.pending_contact[1] = penalty;
        self.roller_power = match &self.problem.roller {
            Some(r) => moment * r.omega(self.time),
            None => 0.0,
        };
        self.timing[1] += t0.elapsed().as_secs_f64();
    }

    /// Pressure (follower) and gravity.
    fn external_forces(&mut self) {
        let fe = &mut self.f[F_EXT];
        fe.iter_mut().for_each(|f| *f = [0.0; 2]);
        let pb = &self.problem;
        let ramp = if pb.pressure_ramp > 0.0 {
            (self.time / pb.pressure_ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let p = pb.pressure * ramp;
        if p != 0.0 {
            for &(a, b) in &pb.pressure_edges {
                if !self.node_active[a] && !self.node_active[b] {
                    continue;
                }
                let d = [self.x[b][0] - self.x[a][0], self.x[b][1] - self.x[a][1]];
                // Outward normal × length = (dy, -dx) for material on the left of a→b.
                let f = [-0.5 * p * d[1], 0.5 * p * d[0]];
                for n in [a, b] {
                    fe[n][0] += f[0];
                    fe[n][1] += f[1];
                }
            }
        }
        let g = pb.gravity;
        if g != [0.0, 0.0] {
            for (i, f) in fe.iter_mut().enumerate() {
                if self.node_active[i] {
                    f[0] += self.mass_phys[i] * g[0];
                    f[1] += self.mass_phys[i] * g[1];
                }
            }
        }
    }

    /// One explicit step.
    pub fn step(&mut self) -> Result<(), SolveError> {
        let t0 = std::time::Instant::now();
        let dt = self.dt;
        let dt_avg = if self.steps == 0 {
            0.5 * dt
        } else {
            0.5 * (dt + self.dt_prev)
        };
        let nn = self.x.len();
        // Work of the forces at the previous and the current step over the last
        // displacement (trapezoidal rule), then the velocity update.
        let mut dw = [0.0; 6];
        let mut ke = 0.0;
        for i in 0..nn {
            if !self.node_active[i] {
                continue;
            }
            let mut ftot = [0.0; 2];
            for k in 0..5 {
                ftot[0] += self.f[k][i][0];
                ftot[1] += self.f[k][i][1];
            }
            let vold = self.v[i];
            let mut vnew = [
                vold[0] + dt_avg * ftot[0] / self.mass[i],
                vold[1] + dt_avg * ftot[1] / self.mass[i],
            ];
            let mut reaction = [0.0; 2];
            for d in 0..2 {
                if let Some(vp) = self.presc[i][d] {
                    vnew[d] = vp;
                    reaction[d] = self.mass[i] * (vp - vold[d]) / dt_avg - ftot[d];
                }
            }
            self.f[F_BC][i] = reaction;
            let dx = [
                self.x[i][0] - self.x_old[i][0],
                self.x[i][1] - self.x_old[i][1],
            ];
            for k in 0..6 {
                dw[k] += 0.5
                    * ((self.f_prev[k][i][0] + self.f[k][i][0]) * dx[0]
                        + (self.f_prev[k][i][1] + self.f[k][i][1]) * dx[1]);
            }
            let vm = [0.5 * (vold[0] + vnew[0]), 0.5 * (vold[1] + vnew[1])];
            let ke_i = 0.5 * self.mass[i] * (vm[0] * vm[0] + vm[1] * vm[1]);
            self.ke_node[i] = ke_i;
            ke += ke_i;
            self.v[i] = vnew;
        }
        if self.steps > 0 {
            let e = &mut self.energy;
            e.internal -= dw[F_INT];
            e.viscous -= dw[F_BV];
            e.artificial -= dw[F_HG];
            e.contact_on_material += dw[F_CON];
            e.external_work += dw[F_EXT] + dw[F_BC];
            e.kinetic = ke;
            e.internal_elements += self.pending[0];
            e.breakage += self.pending[1];
            e.compaction += self.pending[2];
            e.shear += self.pending[3];
            e.tension += self.pending[4];
            e.friction += self.pending_contact[0];
            e.penalty = self.pending_contact[1];
            e.roller_work += self.pending_contact[2];
        }
        if !ke.is_finite() {
            return Err(SolveError::Unstable {
                time: self.time,
                what: "a velocity became non-finite".into(),
            });
        }
        for k in 0..6 {
            std::mem::swap(&mut self.f_prev[k], &mut self.f[k]);
        }
        // Positions. Frozen material is conveyed away rigidly at the roller's peripheral
        // speed (it is force free and out of the account; this only keeps the product in
        // one piece for the pictures).
        let convey = self
            .problem
            .roller
            .map_or(0.0, |r| r.omega(self.time) * r.radius);
        for i in 0..nn {
            self.x_old[i] = self.x[i];
            if self.node_active[i] {
                self.x[i][0] += dt * self.v[i][0];
                self.x[i][1] += dt * self.v[i][1];
            } else {
                self.x[i][1] -= dt * convey;
            }
        }
        let p_old = self.roller_power;
        self.dt_prev = dt;
        self.time += dt;
        self.steps += 1;
        self.timing[2] += t0.elapsed().as_secs_f64();
        self.element_pass()?;
        self.contact_pass();
        self.external_forces();
        self.pending_contact[2] = 0.5 * (p_old + self.roller_power) * dt;
        if self.dt < 1e-4 * self.dt0 {
            return Err(SolveError::Collapsed {
                element: self.dt_element,
                time: self.time,
                dt: self.dt,
                dt0: self.dt0,
            });
        }
        if self.steps.is_multiple_of(50) {
            self.freeze();
        }
        Ok(())
    }

    /// The centroid of element `e` (m).
    pub fn centroid(&self, e: usize) -> [f64; 2] {
        let n = self.elems[e].n;
        let mut c = [0.0; 2];
        for i in n {
            c[0] += 0.25 * self.x[i][0];
            c[1] += 0.25 * self.x[i][1];
        }
        c
    }

    fn freeze(&mut self) {
        let Some(y) = self.problem.freeze_below else {
            return;
        };
        let mut touching = std::mem::take(&mut self.touching_buf);
        touching.clear();
        touching.resize(self.x.len(), false);
        for c in &self.contact {
            touching[c.node] = c.touching;
        }
        for k in 0..self.elems.len() {
            if self.elems[k].frozen || self.centroid(k)[1] >= y {
                continue;
            }
            let n = self.elems[k].n;
            if n.iter().any(|&i| touching[i]) {
                continue;
            }
            self.elems[k].frozen = true;
            self.frozen_count += 1;
            for i in n {
                self.node_elems[i] -= 1;
                if self.node_elems[i] == 0 && self.node_active[i] {
                    self.node_active[i] = false;
                    // The node leaves with the kinetic energy it had at this time.
                    let ke = self.ke_node[i];
                    self.energy.kinetic_out += ke;
                    self.energy.kinetic -= ke;
                    self.ke_node[i] = 0.0;
                    for k in 0..6 {
                        self.f[k][i] = [0.0; 2];
                        self.f_prev[k][i] = [0.0; 2];
                    }
                }
            }
        }
        self.touching_buf = touching;
    }

    /// True when every element is frozen.
    pub fn all_frozen(&self) -> bool {
        self.frozen_count == self.elems.len()
    }

    /// Number of active (not frozen) elements.
    pub fn active_elements(&self) -> usize {
        self.elems.len() - self.frozen_count
    }

    /// Number of elements.
    pub fn num_elements(&self) -> usize {
        self.elems.len()
    }

    /// Per element: global Cauchy stress (11, 22, 33, 12; Pa, tension positive).
    pub fn stress(&self, e: usize) -> [f64; 4] {
        self.elems[e].global_stress
    }

    /// Per element: state variables.
    pub fn state(&self, e: usize) -> &[f64] {
        &self.elems[e].state
    }

    /// Per element: physical mass (kg/m).
    pub fn element_mass(&self, e: usize) -> f64 {
        self.elems[e].mass_phys
    }

    /// Per element: current area (m²).
    pub fn element_area(&self, e: usize) -> f64 {
        self.elems[e].area
    }

    /// Per element: when its centroid first crossed y = 0 and its density then (s, kg/m³).
    pub fn crossing(&self, e: usize) -> Option<(f64, f64)> {
        self.elems[e].crossed
    }

    /// Per element: frozen?
    pub fn frozen(&self, e: usize) -> bool {
        self.elems[e].frozen
    }

    /// Nodal internal forces of the last pass (N/m), for patch tests.
    pub fn internal_force(&self, n: usize) -> [f64; 2] {
        self.f[F_INT][n]
    }

    /// Number of contact nodes touching.
    pub fn touching(&self) -> usize {
        self.contact.iter().filter(|c| c.touching).count()
    }

    /// Contact normal force of each touching roller contact node (N/m).
    pub fn contact_force(&self, n: usize) -> [f64; 2] {
        self.f[F_CON][n]
    }
}
