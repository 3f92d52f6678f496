//! The explicit dynamic solver: updated Lagrangian, central differences with lumped mass,
//! one-point quads with hourglass control and bulk viscosity, the material through a VUMAT
//! (in blocks, in parallel), penalty contact with analytical rigid surfaces, prescribed
//! velocities, follower pressure and gravity, and the energy account.
//!
//! One step, from time n to n+1 (`Solver::step`):
//!
//! ```text
//! v(n+½) = v(n-½) + Δt(n+½) M⁻¹ f(n)        (prescribed velocities imposed, reactions kept)
//! W     += ½ (f(n-1) + f(n)) · (x(n) - x(n-1))   for every kind of force: the account
//! x(n+1) = x(n) + Δt(n+1) v(n+½)
//! f(n+1) = elements (strain increment → VUMAT → stress → internal, viscous, hourglass forces,
//!          next stable step) + contact + pressure and gravity
//! ```
//!
//! What an application adds (marking elements that cross a line, freezing material that has
//! left, carrying it along) comes in through [`Hooks`].

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::contact::{self, ContactNode, Roller, Surfaces, Wall};
use crate::element::{self, char_length, defgrad, gradients, polar};
use crate::energy::Energy;
use crate::material::{CallStatus, Material, MAX_INTEGRATED};
use crate::mesh::Mesh;
use crate::team::Team;
use abaqus_host::{BlockShape, VumatBlock};

/// Every numerical setting of the solver, with its unit and default.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// Factor on the stable time step (-). Default 0.9; lower it (0.6–0.8) if a run with
    /// strong distortion goes unstable.
    pub safety: f64,
    /// Linear bulk viscosity b1 (-). Default 0.06, as ABAQUS/Explicit; damps ringing.
    pub bulk_linear: f64,
    /// Quadratic bulk viscosity b2 (-). Default 1.2, as ABAQUS/Explicit; smears shocks.
    pub bulk_quadratic: f64,
    /// Flanagan–Belytschko hourglass stiffness, as a fraction of the element's effective
    /// dilatational modulus (-). Default 0.05; raise it if the hourglass energy is small but
    /// the mesh shows zig-zag modes, lower it if it exceeds a few % of the internal energy.
    pub hourglass_stiffness: f64,
    /// Hourglass viscosity, as a fraction of critical damping of a node (-). Default 0.1.
    pub hourglass_viscosity: f64,
    /// Normal (and tangential) penalty stiffness of a contact node, as a fraction of the
    /// material's initial dilatational modulus K + 4G/3 (N/m per m of depth over Pa).
    /// Default 0.5: penetrations of a few % of the gap at mill pressures. The stable step
    /// accounts for the springs of the nodes in contact, so a stiffer penalty costs time
    /// steps, not stability.
    pub contact_stiffness: f64,
    /// Elements per VUMAT call (-). Default 64 (ABAQUS uses 136); any size gives the same
    /// result.
    pub block: usize,
    /// Threads of the element pass (-), the calling thread included. Default 0: as many as
    /// rayon's global pool (`RAYON_NUM_THREADS`). Any number gives the same result.
    pub threads: usize,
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
            threads: 0,
        }
    }
}

/// What an application adds to the generic solver. Every method has a default that does
/// nothing. `marks` runs inside the parallel element pass; the others between steps.
pub trait Hooks: Sync {
    /// Whether an active element, whose centroid is at `centroid` (m) at the end of its
    /// update, is to be marked now (say, it crossed a line). An element is marked once;
    /// the solver records the time, the density then, and the marked mass.
    fn marks(&self, _centroid: [f64; 2]) -> bool {
        false
    }
    /// Whether an active element is to be frozen: taken out of the computation for good,
    /// with the kinetic energy its nodes have. Asked every [`FREEZE_INTERVAL`] steps with
    /// its centroid (m) and whether a node of it touches a rigid surface.
    fn freezes(&self, _centroid: [f64; 2], _touching: bool) -> bool {
        false
    }
    /// Velocity (m/s) at which nodes no element holds any more are carried along at time
    /// `t` (outside the account: for pictures). Default: they stay.
    fn carry_velocity(&self, _t: f64) -> [f64; 2] {
        [0.0; 2]
    }
}

/// Steps between two calls of [`Hooks::freezes`].
pub const FREEZE_INTERVAL: u64 = 50;

/// The hooks of a problem that needs none.
pub struct NoHooks;
impl Hooks for NoHooks {}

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
    /// The rigid wall, if any.
    pub wall: Option<Wall>,
    /// Nodes checked for contact with the roller and the wall.
    pub contact_nodes: Vec<usize>,
    /// Initial velocities (m/s), if not at rest.
    pub initial_velocity: Option<Vec<[f64; 2]>>,
    /// Numerical settings.
    pub params: SolverParams,
    /// What the application adds.
    pub hooks: &'a dyn Hooks,
}

impl<'a> Problem<'a> {
    /// A problem at rest on `mesh` with `material`: no mass scaling, loads, surfaces,
    /// constraints or hooks, default settings. Set what the problem needs on the result.
    pub fn new(mesh: Mesh, material: Material<'a>) -> Self {
        Problem {
            mesh,
            material,
            mass_scaling: 1.0,
            target_dt: 0.0,
            gravity: [0.0, 0.0],
            prescribed: Vec::new(),
            pressure_edges: Vec::new(),
            pressure: 0.0,
            pressure_ramp: 0.0,
            roller: None,
            wall: None,
            contact_nodes: Vec::new(),
            initial_velocity: None,
            params: SolverParams::default(),
            hooks: &NoHooks,
        }
    }

    /// Settings a solver cannot run with: each would give a NaN or no time step.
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
            (m.moduli.0, "material.moduli (bulk)"),
            (m.density, "material.density"),
        ] {
            if !positive(v) {
                return bad(format!("{name} = {v} must be positive"));
            }
        }
        for (v, name) in [
            (m.moduli.1, "material.moduli (shear)"),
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
        if p.threads > 1024 {
            return bad(format!(
                "params.threads = {} is more than 1024 (0: as many as rayon's pool)",
                p.threads
            ));
        }
        if m.integrated_state.len() > MAX_INTEGRATED {
            return bad(format!(
                "material.integrated_state names {} state variables; at most {MAX_INTEGRATED}",
                m.integrated_state.len()
            ));
        }
        if let Some(&i) = m.integrated_state.iter().find(|&&i| i >= m.state0.len()) {
            return bad(format!(
                "material.integrated_state names state variable {} of {}",
                i + 1,
                m.state0.len()
            ));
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
    /// The material returned a non-finite or implausible stress: its fault, not the time
    /// step's.
    MaterialNonFinite {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
    },
    /// The problem itself is invalid (a setting out of range, an empty mesh).
    Invalid(String),
    /// A velocity became non-finite.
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
            SolveError::MaterialNonFinite { element, time } => write!(
                f,
                "the material (VUMAT) returned a non-finite or implausible (> 1e20 Pa) stress in \
                 element {} at t = {time:.6e} s: its update failed (check its PROPS and state \
                 variables), or the library is single precision (it is called with \
                 double-precision arrays)",
                element + 1
            ),
            SolveError::Unstable { time, what } => write!(
                f,
                "the run went unstable at t = {time:.6e} s: {what}; lower solver.safety"
            ),
        }
    }
}

const NCOMP: usize = 4; // 11, 22, 33, 12

/// A stress beyond this (Pa), or a non-finite one, is the material's failure: no material
/// carries it, and a single-precision VUMAT called with double-precision arrays returns
/// such values.
pub const IMPLAUSIBLE_STRESS: f64 = 1e20;

/// One increment's effective modulus counts up to this many times the first dilatational
/// modulus (a guard against increments whose stress change is not a stiffness).
pub const MODULUS_CAP: f64 = 10.0;

/// Time spent in each stage of the step (s).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timers {
    /// Element pass: kinematics, the VUMAT, stresses, forces, stable step.
    pub element_pass: f64,
    /// Contact with the rigid surfaces.
    pub contact: f64,
    /// Nodal update: velocities, positions, the account.
    pub nodal_update: f64,
}

/// Nodal forces by kind (N/m), each indexed by node.
#[derive(Clone)]
struct NodalForces {
    internal: Vec<[f64; 2]>,
    bulk_viscous: Vec<[f64; 2]>,
    hourglass: Vec<[f64; 2]>,
    contact: Vec<[f64; 2]>,
    external: Vec<[f64; 2]>,
    /// Reactions of the prescribed velocities.
    reaction: Vec<[f64; 2]>,
}

impl NodalForces {
    fn zero(n: usize) -> Self {
        let z = || vec![[0.0; 2]; n];
        NodalForces {
            internal: z(),
            bulk_viscous: z(),
            hourglass: z(),
            contact: z(),
            external: z(),
            reaction: z(),
        }
    }
    /// Every kind, mutably, in a fixed order.
    fn kinds_mut(&mut self) -> [&mut Vec<[f64; 2]>; 6] {
        [
            &mut self.internal,
            &mut self.bulk_viscous,
            &mut self.hourglass,
            &mut self.contact,
            &mut self.external,
            &mut self.reaction,
        ]
    }
}

/// Nodes per block of the parallel nodal passes.
const NODE_BLOCK: usize = 256;

/// Work of each kind of nodal force over one displacement (J/m).
#[derive(Debug, Clone, Copy, Default)]
struct NodalWork {
    internal: f64,
    bulk_viscous: f64,
    hourglass: f64,
    contact: f64,
    external: f64,
    reaction: f64,
}

/// What the last force evaluation found that the account books with the nodal work of the
/// same displacement, at the next step.
#[derive(Debug, Clone, Copy, Default)]
struct Pending {
    internal_elements: f64,
    inelastic: f64,
    state: [f64; MAX_INTEGRATED],
    friction: f64,
    penalty: f64,
    roller_work: f64,
}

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
    /// Effective dilatational modulus (Pa), and whether the material has shown it yet.
    modulus: f64,
    measured: bool,
    frozen: bool,
    marked: Option<(f64, f64)>,
    // Results of the last pass.
    force: [f64; 8],
    force_bv: [f64; 8],
    force_hg: [f64; 8],
    dt: f64,
    global_stress: [f64; NCOMP],
    area: f64,
    /// The deformation gradient and its polar rotation (cos, sin) at the end of the last
    /// increment, which start the next one (`None` before the first).
    f_old: Option<([f64; 4], (f64, f64))>,
}

/// The element kinematics of one increment that the force computation needs after the
/// VUMAT call.
#[derive(Clone, Copy, Default)]
struct Kin {
    area_mid: f64,
    area_new: f64,
    b_new: [[f64; 4]; 2],
    gamma: [f64; 4],
    q: [f64; 2],
    drot: (f64, f64),
    rot_new: (f64, f64),
    f_new: [f64; 4],
    deps: [f64; NCOMP],
    div: f64,
    len: f64,
    centroid: [f64; 2],
}

/// Per-block buffers (allocated once).
struct Scratch {
    idx: Vec<usize>,
    block: VumatBlock,
    kin: Vec<Kin>,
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
    hooks: &'s dyn Hooks,
    /// The first bulk and shear moduli, and the dilatational modulus K + 4G/3 (Pa).
    moduli0: (f64, f64),
    /// See `moduli0`.
    modulus0: f64,
    /// Zero increment at time 0 with the stress kept: the forces of the initial state.
    initial: bool,
}

#[derive(Clone, Copy)]
struct PassStats {
    dt: f64,
    dt_element: usize,
    internal: f64,
    inelastic: f64,
    state: [f64; MAX_INTEGRATED],
    error: Option<(usize, f64)>,
    nonfinite: Option<usize>,
    material_failures: u64,
    material_message: Option<[u8; 256]>,
    fatal: Option<[u8; 256]>,
    marked_mass: f64,
}

impl PassStats {
    fn empty() -> Self {
        PassStats {
            dt: f64::INFINITY,
            dt_element: 0,
            internal: 0.0,
            inelastic: 0.0,
            state: [0.0; MAX_INTEGRATED],
            error: None,
            nonfinite: None,
            material_failures: 0,
            material_message: None,
            fatal: None,
            marked_mass: 0.0,
        }
    }
    fn merge(mut self, o: PassStats) -> Self {
        if o.dt < self.dt {
            self.dt = o.dt;
            self.dt_element = o.dt_element;
        }
        self.internal += o.internal;
        self.inelastic += o.inelastic;
        for k in 0..MAX_INTEGRATED {
            self.state[k] += o.state[k];
        }
        self.error = match (self.error, o.error) {
            (Some(a), Some(b)) => Some(if a.0 < b.0 { a } else { b }),
            (a, b) => a.or(b),
        };
        self.nonfinite = match (self.nonfinite, o.nonfinite) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.material_failures += o.material_failures;
        self.material_message = self.material_message.or(o.material_message);
        self.fatal = self.fatal.or(o.fatal);
        self.marked_mass += o.marked_mass;
        self
    }
}

/// The strain increment, spin and stretches of one element over the increment, and the
/// VUMAT inputs of point `j` of the block.
fn kinematics(e: &Elem, j: usize, b: &mut VumatBlock, c: &Ctx<'_, '_>) -> Result<Kin, f64> {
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
        return Err(an);
    }
    // Velocity gradient at mid-increment, [L11, L12, L21, L22].
    let l = defgrad(&vh, &bm);
    let d = [l[0], l[3], 0.5 * (l[1] + l[2])];
    let spin = 0.5 * (l[2] - l[1]);
    // The start of the increment is the end of the last one (the same coordinates).
    let (fo, (co, so)) = e.f_old.unwrap_or_else(|| {
        let fo = defgrad(&xo, &e.b0);
        (fo, polar(&fo))
    });
    let fnew = defgrad(&xn, &e.b0);
    let fm: [f64; 4] = std::array::from_fn(|i| 0.5 * (fo[i] + fnew[i]));
    let ((cn, sn), (cm, sm)) = (polar(&fnew), polar(&fm));
    let dt = c.dt;
    // Green–Naghdi: strainInc = R_midᵀ D R_mid dt.
    let e11 = (cm * cm * d[0] + 2.0 * cm * sm * d[2] + sm * sm * d[1]) * dt;
    let e22 = (sm * sm * d[0] - 2.0 * cm * sm * d[2] + cm * cm * d[1]) * dt;
    let e12 = ((cm * cm - sm * sm) * d[2] + cm * sm * (d[1] - d[0])) * dt;
    // Rotation of the corotational frame over the increment.
    let (cd, sd) = (cn * co + sn * so, sn * co - cn * so);
    let dphi = element::small_angle(sd, cd);
    let gamma = element::hourglass_gamma(&xm, &bm);
    let q = [
        (0..4).map(|i| gamma[i] * vh[i][0]).sum::<f64>(),
        (0..4).map(|i| gamma[i] * vh[i][1]).sum::<f64>(),
    ];
    let centroid = [
        0.25 * (xn[0][0] + xn[1][0] + xn[2][0] + xn[3][0]),
        0.25 * (xn[0][1] + xn[1][1] + xn[2][1] + xn[3][1]),
    ];
    // VUMAT inputs, component-major with stride nblock.
    let nb = b.len();
    let at = |c: usize| j + c * nb;
    b.density[j] = e.mass_phys / am;
    let cx: f64 = xm.iter().map(|p| p[0]).sum::<f64>() * 0.25;
    let cy: f64 = xm.iter().map(|p| p[1]).sum::<f64>() * 0.25;
    b.coord_mp[at(0)] = cx;
    b.coord_mp[at(1)] = cy;
    b.coord_mp[at(2)] = 0.0;
    b.char_length[j] = am.sqrt();
    for (comp, v) in [e11, e22, 0.0, e12].into_iter().enumerate() {
        b.strain_inc[at(comp)] = v;
    }
    b.rel_spin_inc[j] = -(spin * dt - dphi);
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
        b.stretch_old[at(comp)] = uo[comp];
        b.stretch_new[at(comp)] = un[comp];
        b.stress_old[at(comp)] = e.stress[comp];
    }
    let (go, gn) = (
        [fo[0], fo[3], 1.0, fo[1], fo[2]],
        [fnew[0], fnew[3], 1.0, fnew[1], fnew[2]],
    );
    for comp in 0..5 {
        b.defgrad_old[at(comp)] = go[comp];
        b.defgrad_new[at(comp)] = gn[comp];
    }
    for (v, &value) in e.state.iter().enumerate() {
        b.state_old[at(v)] = value;
    }
    b.ener_intern_old[j] = e.ener[0];
    b.ener_inelas_old[j] = e.ener[1];
    Ok(Kin {
        area_mid: am,
        area_new: an,
        b_new: bn,
        gamma,
        q,
        drot: (cd, sd),
        rot_new: (cn, sn),
        f_new: fnew,
        deps: [e11, e22, 0.0, e12],
        div: d[0] + d[1],
        len: char_length(&xn, an),
        centroid,
    })
}

/// Calls the VUMAT for the block's points in use; `false` if the run must stop.
fn call_material(s: &mut Scratch, c: &Ctx<'_, '_>, st: &mut PassStats) -> bool {
    let b = &mut s.block;
    if c.initial {
        // The initial state's forces: the stress as it is, nothing called.
        let n = b.len() * NCOMP;
        let ns = b.len() * b.shape().nstatev;
        b.stress_new[..n].copy_from_slice(&b.stress_old[..n]);
        b.state_new[..ns].copy_from_slice(&b.state_old[..ns]);
        let m = b.len();
        b.ener_intern_new[..m].copy_from_slice(&b.ener_intern_old[..m]);
        b.ener_inelas_new[..m].copy_from_slice(&b.ener_inelas_old[..m]);
        return true;
    }
    (b.step_time, b.total_time, b.dt) = (c.time, c.time, c.dt);
    // What a VUMAT leaves unwritten keeps its old value (many leave unchanged state
    // variables, or enerInelasNew, alone), never another element's from the last call.
    let (n, ns) = (b.len(), b.len() * b.shape().nstatev);
    b.state_new[..ns].copy_from_slice(&b.state_old[..ns]);
    b.ener_intern_new[..n].copy_from_slice(&b.ener_intern_old[..n]);
    b.ener_inelas_new[..n].copy_from_slice(&b.ener_inelas_old[..n]);
    let mut msg = [0u8; 256];
    match c.material.vumat.call(b, &mut msg) {
        CallStatus::Ok => true,
        CallStatus::Warned => {
            st.material_failures += 1;
            if st.material_message.is_none() {
                st.material_message = Some(msg);
            }
            true
        }
        CallStatus::Fatal => {
            st.fatal = Some(msg);
            false
        }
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
    s.block.set_len(nb);
    for (j, &k) in s.idx.iter().enumerate() {
        match kinematics(&elems[k], j, &mut s.block, c) {
            Ok(kin) => s.kin[j] = kin,
            Err(area) => {
                let el = first + k;
                if st.error.is_none_or(|(e0, _)| el < e0) {
                    st.error = Some((el, area));
                }
            }
        }
    }
    if st.error.is_some() || !call_material(s, c, &mut st) {
        return st;
    }
    let p = c.params;
    let nsv = s.block.shape().nstatev;
    let b = &s.block;
    for (j, &k) in s.idx.iter().enumerate() {
        let kin = s.kin[j];
        let e = &mut elems[k];
        let mut sig = [0.0; NCOMP];
        let mut dsig = [0.0; NCOMP];
        let mut work = 0.0;
        for comp in 0..NCOMP {
            sig[comp] = b.stress_new[b.at(j, comp)];
            dsig[comp] = sig[comp] - e.stress[comp];
            let w = if comp == 3 { 2.0 } else { 1.0 };
            work += w * 0.5 * (e.stress[comp] + sig[comp]) * kin.deps[comp];
        }
        if sig
            .iter()
            .any(|v| v.is_nan() || v.abs() > IMPLAUSIBLE_STRESS)
        {
            st.nonfinite = Some(st.nonfinite.map_or(first + k, |o| o.min(first + k)));
            continue;
        }
        st.internal += work * kin.area_mid;
        for (slot, &v) in c.material.integrated_state.iter().enumerate() {
            st.state[slot] += (b.state_new[b.at(j, v)] - e.state[v]) * kin.area_mid;
        }
        st.inelastic += (b.ener_inelas_new[j] - e.ener[1]) * e.mass_phys;
        // The material's dilatational modulus: its stiffest response so far, relative to
        // the first elastic one along each increment's direction, times the first modulus
        // (never softer than it has shown, so that unloading after softening stays
        // stable). An increment that ends stress free (an opening, a fracture) shows no
        // stiffness; one estimate counts up to MODULUS_CAP times the first modulus.
        let norm = |v: &[f64; NCOMP]| v[0].abs().max(v[1].abs()).max(v[2].abs()).max(v[3].abs());
        if !c.initial && norm(&sig) > 1e-9 * norm(&e.stress) {
            if let Some(r) = element::stiffness_ratio(&dsig, &kin.deps, c.moduli0) {
                let m = r.min(MODULUS_CAP) * c.modulus0;
                e.modulus = if e.measured { e.modulus.max(m) } else { m };
                e.measured = true;
            }
        }
        e.stress = sig;
        e.f_old = Some((kin.f_new, kin.rot_new));
        for v in 0..nsv {
            e.state[v] = b.state_new[b.at(j, v)];
        }
        e.ener = [b.ener_intern_new[j], b.ener_inelas_new[j]];
        // Cauchy stress in the global frame.
        let (cr, sr) = kin.rot_new;
        let g11 = cr * cr * sig[0] - 2.0 * cr * sr * sig[3] + sr * sr * sig[1];
        let g22 = sr * sr * sig[0] + 2.0 * cr * sr * sig[3] + cr * cr * sig[1];
        let g12 = cr * sr * (sig[0] - sig[1]) + (cr * cr - sr * sr) * sig[3];
        e.global_stress = [g11, g22, sig[2], g12];
        e.area = kin.area_new;
        if e.marked.is_none() && c.hooks.marks(kin.centroid) {
            e.marked = Some((c.time, e.mass_phys / kin.area_new));
            st.marked_mass += e.mass_phys;
        }
        // Wave speed of the effective modulus, scaled density.
        let rho = e.mass / kin.area_new;
        let modulus = e.modulus.max(f64::MIN_POSITIVE);
        let cw = (modulus / rho).sqrt();
        let len = kin.len;
        // Bulk viscosity (tension positive).
        let div = kin.div;
        let mut sbv = p.bulk_linear * rho * cw * len * div;
        if div < 0.0 {
            sbv -= rho * (p.bulk_quadratic * len).powi(2) * div * div;
        }
        e.dt = element::stable_dt(len, cw, div, p);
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

/// The solver's state.
pub struct Solver<'a> {
    /// The problem.
    pub problem: Problem<'a>,
    /// Current nodal coordinates (m). Read them; move nodes only through [`Solver::rebirth`]
    /// (each element keeps the deformation gradient it reached, the start of its next
    /// increment).
    pub x: Vec<[f64; 2]>,
    x_old: Vec<[f64; 2]>,
    /// Nodal velocities at the last half step (m/s).
    pub v: Vec<[f64; 2]>,
    /// Lumped (scaled) nodal mass (kg/m).
    pub mass: Vec<f64>,
    mass_phys: Vec<f64>,
    presc: Vec<[Option<f64>; 2]>,
    // Nodal forces by kind, now and at the previous step.
    f: NodalForces,
    f_prev: NodalForces,
    elems: Vec<Elem>,
    scratch: Vec<Scratch>,
    /// Each block's statistics of the last element pass.
    stats: Vec<PassStats>,
    team: Team,
    contact: Vec<ContactNode>,
    k_contact: f64,
    /// A node this close to a surface counts as about to touch (m): 5 % of the smallest
    /// element's characteristic length.
    contact_margin: f64,
    moduli0: (f64, f64),
    modulus0: f64,
    /// Whether the packaging call gave the first moduli (then fresh elements have shown
    /// their modulus).
    packaged: bool,
    node_active: Vec<bool>,
    node_elems: Vec<u32>,
    /// The elements at each node, in element order: `inc[inc_start[n]..inc_start[n + 1]]`
    /// holds `4 e + i` for node `i` of element `e` (rebuilt when elements are born).
    inc_start: Vec<u32>,
    inc: Vec<u32>,
    /// Each node block's work and kinetic energy at the last nodal update.
    node_sums: Vec<(NodalWork, f64)>,
    frozen_count: usize,
    /// Physical mass of the elements the hooks marked (kg/m).
    pub mass_marked: f64,
    ke_node: Vec<f64>,
    touching_buf: Vec<bool>,
    /// Time (s).
    pub time: f64,
    /// The current time step (s).
    pub dt: f64,
    dt_prev: f64,
    dt_element: usize,
    /// The elements' smallest stable step, before the contact springs (s).
    pub dt_elements: f64,
    /// The first stable time step (s).
    pub dt0: f64,
    /// Steps taken.
    pub steps: u64,
    /// Element updates done (active elements summed over steps).
    pub element_updates: u64,
    /// The energy account.
    pub energy: Energy,
    roller_power: f64,
    pending: Pending,
    /// Drive moment on the roller (N·m per m), positive in the turning sense.
    pub moment: f64,
    /// Sum of the contact normal forces' x component on the roller (N/m).
    pub separating_force: f64,
    /// Largest contact penetration at the last step (m).
    pub penetration: f64,
    /// Time spent per stage.
    pub timers: Timers,
    /// VUMAT blocks in which some point could not be integrated (it kept its old stress and
    /// state), and the first message.
    pub material_failures: u64,
    /// See `material_failures`.
    pub material_message: Option<String>,
}

fn text(m: &[u8; 256]) -> String {
    let n = m.iter().position(|&b| b == 0).unwrap_or(m.len());
    String::from_utf8_lossy(&m[..n]).trim_end().to_string()
}

impl<'a> Solver<'a> {
    /// Sets up a problem: masses, ABAQUS's packaging call (a small fictitious increment
    /// whose elastic response gives the first effective moduli), the initial forces and the
    /// first stable step.
    pub fn new(problem: Problem<'a>) -> Result<Solver<'a>, SolveError> {
        problem.check()?;
        let nn = problem.mesh.nodes.len();
        let ne = problem.mesh.elements.len();
        let nsv = problem.material.state0.len();
        let mut elems = Vec::with_capacity(ne);
        let mut node_elems = vec![0u32; nn];
        let m = &problem.material;
        let block = problem.params.block.max(1);
        let mut scratch: Vec<Scratch> = (0..ne.div_ceil(block))
            .map(|_| Scratch {
                idx: Vec::with_capacity(block),
                block: VumatBlock::new(BlockShape::two_d(block, nsv), m.props.clone(), &m.name),
                kin: vec![Kin::default(); block],
            })
            .collect();
        let packaged = packaging_call(&mut scratch[0].block, m)?;
        let moduli = packaged.unwrap_or(m.moduli);
        let modulus0 = moduli.0 + 4.0 / 3.0 * moduli.1;
        let mut min_len = f64::INFINITY;
        for (k, conn) in problem.mesh.elements.iter().enumerate() {
            let xs = conn.map(|i| problem.mesh.nodes[i]);
            let state = Vec::with_capacity(nsv);
            let e = fresh_element(*conn, &xs, &problem, modulus0, packaged.is_some(), state)
                .map_err(|area| SolveError::Inverted {
                    element: k,
                    time: 0.0,
                    area,
                })?;
            min_len = min_len.min(char_length(&xs, e.area));
            for &i in conn {
                node_elems[i] += 1;
            }
            elems.push(e);
        }
        let contact_margin = 0.05 * min_len;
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
        let k_contact = problem.params.contact_stiffness * modulus0;
        let mut s = Solver {
            x_old: x.clone(),
            x,
            v,
            mass,
            mass_phys,
            presc,
            f: NodalForces::zero(nn),
            f_prev: NodalForces::zero(nn),
            elems,
            stats: vec![PassStats::empty(); scratch.len()],
            scratch,
            team: Team::new(match problem.params.threads {
                0 => rayon::current_num_threads(),
                n => n,
            }),
            contact,
            k_contact,
            contact_margin,
            moduli0: moduli,
            modulus0,
            packaged: packaged.is_some(),
            node_active: vec![true; nn],
            node_elems,
            inc_start: vec![0; nn + 1],
            inc: vec![0; 4 * ne],
            node_sums: vec![(NodalWork::default(), 0.0); nn.div_ceil(NODE_BLOCK)],
            frozen_count: 0,
            mass_marked: 0.0,
            ke_node: vec![0.0; nn],
            touching_buf: Vec::with_capacity(nn),
            time: 0.0,
            dt: 0.0,
            dt_prev: 0.0,
            dt_element: 0,
            dt_elements: 0.0,
            dt0: 0.0,
            steps: 0,
            element_updates: 0,
            energy: Energy::default(),
            roller_power: 0.0,
            pending: Pending::default(),
            moment: 0.0,
            separating_force: 0.0,
            penetration: 0.0,
            timers: Timers::default(),
            material_failures: 0,
            material_message: None,
            problem,
        };
        s.build_incidence();
        s.element_pass(true)?;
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
    /// `initial`: the forces of the initial state, without calling the material.
    fn element_pass(&mut self, initial: bool) -> Result<(), SolveError> {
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
            hooks: self.problem.hooks,
            moduli0: self.moduli0,
            modulus0: self.modulus0,
            initial,
        };
        self.team.for_chunks(
            &mut self.elems,
            block,
            &mut self.scratch,
            &mut self.stats,
            |first, chunk, scr, st| *st = element_block(first, chunk, scr, &ctx),
        );
        let st = self
            .stats
            .iter()
            .fold(PassStats::empty(), |a, b| a.merge(*b));
        if let Some((element, area)) = st.error {
            return Err(SolveError::Inverted {
                element,
                time: self.time,
                area,
            });
        }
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
        if let Some(element) = st.nonfinite {
            return Err(SolveError::MaterialNonFinite {
                element,
                time: self.time,
            });
        }
        // Booked with the nodal work of the same displacement, at the next step.
        self.pending.internal_elements = st.internal;
        self.pending.inelastic = st.inelastic;
        self.pending.state = st.state;
        // Each node gathers its elements' forces, in element order (the sums of a scatter
        // over the elements, bit for bit), in parallel over blocks of nodes.
        let (elems, start, inc) = (&self.elems, &self.inc_start, &self.inc);
        let f = &mut self.f;
        self.team.for_zip3(
            &mut f.internal,
            &mut f.bulk_viscous,
            &mut f.hourglass,
            NODE_BLOCK,
            &mut self.node_sums,
            |first, fi, fb, fh, _| {
                for k in 0..fi.len() {
                    let n = first + k;
                    let (mut a, mut b, mut c) = ([0.0; 2], [0.0; 2], [0.0; 2]);
                    for &code in &inc[start[n] as usize..start[n + 1] as usize] {
                        let e = &elems[(code >> 2) as usize];
                        if e.frozen {
                            continue;
                        }
                        let i = (code & 3) as usize;
                        for d in 0..2 {
                            a[d] += e.force[2 * i + d];
                            b[d] += e.force_bv[2 * i + d];
                            c[d] += e.force_hg[2 * i + d];
                        }
                    }
                    (fi[k], fb[k], fh[k]) = (a, b, c);
                }
            },
        );
        self.element_updates += (self.elems.len() - self.frozen_count) as u64;
        self.mass_marked += st.marked_mass;
        if st.dt.is_finite() {
            self.dt_elements = st.dt;
            self.dt_element = st.dt_element;
        }
        self.timers.element_pass += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Contact forces at the current configuration, with the slip of the last half step;
    /// then the stable step with the penalty springs of the nodes in contact.
    fn contact_pass(&mut self) {
        let t0 = std::time::Instant::now();
        self.f.contact.iter_mut().for_each(|f| *f = [0.0; 2]);
        let dt = self.dt_prev;
        let surfaces = Surfaces {
            roller: self.problem.roller.as_ref(),
            wall: self.problem.wall.as_ref(),
            k: self.k_contact,
        };
        let r = contact::pass(
            &mut self.contact,
            &surfaces,
            &self.x,
            &self.v,
            &self.node_active,
            self.time - 0.5 * dt,
            dt,
            self.dt_elements,
            self.contact_margin,
            &mut self.f.contact,
        );
        self.moment = r.moment;
        self.separating_force = r.separating;
        self.penetration = r.penetration;
        self.pending.friction = r.friction;
        self.pending.penalty = r.penalty;
        self.roller_power = match &self.problem.roller {
            Some(ro) => r.moment * ro.omega(self.time),
            None => 0.0,
        };
        // A node on a penalty spring k oscillates at sqrt((k_elements + k) / m): the
        // elements' step and the spring's 2 sqrt(m / k) combine as 1/dt² = 1/dt_e² + 1/dt_k²,
        // over the nodes touching or about to touch.
        let mut m_min = f64::INFINITY;
        for cn in self.contact.iter().filter(|c| c.near) {
            m_min = m_min.min(self.mass[cn.node]);
        }
        self.dt = if m_min.is_finite() {
            let dt_k = self.problem.params.safety * 2.0 * (m_min / self.k_contact).sqrt();
            1.0 / (self.dt_elements.powi(-2) + dt_k.powi(-2)).sqrt()
        } else {
            self.dt_elements
        };
        self.timers.contact += t0.elapsed().as_secs_f64();
    }

    /// Pressure (follower) and gravity.
    fn external_forces(&mut self) {
        let fe = &mut self.f.external;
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

    /// Velocities at n+½ from the forces at n, the work of every force over the last
    /// displacement, and the kinetic energy at mid-step.
    fn update_velocities(&mut self, dt_avg: f64) -> (NodalWork, f64) {
        let (x, x_old, mass, presc, active) = (
            &self.x,
            &self.x_old,
            &self.mass,
            &self.presc,
            &self.node_active,
        );
        let (p, f) = (&self.f_prev, &mut self.f);
        let (internal, bulk_viscous, hourglass, contact, external) = (
            &f.internal,
            &f.bulk_viscous,
            &f.hourglass,
            &f.contact,
            &f.external,
        );
        // In parallel over blocks of nodes; the blocks' sums added in block order, so the
        // account does not depend on the number of threads.
        self.team.for_zip3(
            &mut self.v,
            &mut f.reaction,
            &mut self.ke_node,
            NODE_BLOCK,
            &mut self.node_sums,
            |first, v, reaction, ke_node, sums| {
                let mut w = NodalWork::default();
                let mut ke = 0.0;
                for k in 0..v.len() {
                    let i = first + k;
                    if !active[i] {
                        continue;
                    }
                    let mut ftot = [0.0; 2];
                    for kind in [internal, bulk_viscous, hourglass, contact, external] {
                        ftot[0] += kind[i][0];
                        ftot[1] += kind[i][1];
                    }
                    let vold = v[k];
                    let mut vnew = [
                        vold[0] + dt_avg * ftot[0] / mass[i],
                        vold[1] + dt_avg * ftot[1] / mass[i],
                    ];
                    let mut r = [0.0; 2];
                    for d in 0..2 {
                        if let Some(vp) = presc[i][d] {
                            vnew[d] = vp;
                            r[d] = mass[i] * (vp - vold[d]) / dt_avg - ftot[d];
                        }
                    }
                    reaction[k] = r;
                    let dx = [x[i][0] - x_old[i][0], x[i][1] - x_old[i][1]];
                    let work = |prev: [f64; 2], now: [f64; 2]| {
                        0.5 * ((prev[0] + now[0]) * dx[0] + (prev[1] + now[1]) * dx[1])
                    };
                    w.internal += work(p.internal[i], internal[i]);
                    w.bulk_viscous += work(p.bulk_viscous[i], bulk_viscous[i]);
                    w.hourglass += work(p.hourglass[i], hourglass[i]);
                    w.contact += work(p.contact[i], contact[i]);
                    w.external += work(p.external[i], external[i]);
                    w.reaction += work(p.reaction[i], r);
                    let vm = [0.5 * (vold[0] + vnew[0]), 0.5 * (vold[1] + vnew[1])];
                    let ke_i = 0.5 * mass[i] * (vm[0] * vm[0] + vm[1] * vm[1]);
                    ke_node[k] = ke_i;
                    ke += ke_i;
                    v[k] = vnew;
                }
                *sums = (w, ke);
            },
        );
        self.node_sums
            .iter()
            .fold((NodalWork::default(), 0.0), |(a, ka), (b, kb)| {
                (
                    NodalWork {
                        internal: a.internal + b.internal,
                        bulk_viscous: a.bulk_viscous + b.bulk_viscous,
                        hourglass: a.hourglass + b.hourglass,
                        contact: a.contact + b.contact,
                        external: a.external + b.external,
                        reaction: a.reaction + b.reaction,
                    },
                    ka + kb,
                )
            })
    }

    /// Books the last displacement's work and what the force evaluation left pending.
    fn book(&mut self, w: &NodalWork, ke: f64) {
        let e = &mut self.energy;
        let p = &self.pending;
        e.internal -= w.internal;
        e.viscous -= w.bulk_viscous;
        e.artificial -= w.hourglass;
        e.contact_on_material += w.contact;
        e.external_work += w.external + w.reaction;
        e.kinetic = ke;
        e.internal_elements += p.internal_elements;
        e.inelastic += p.inelastic;
        for k in 0..MAX_INTEGRATED {
            e.state_integrals[k] += p.state[k];
        }
        e.friction += p.friction;
        e.penalty = p.penalty;
        e.roller_work += p.roller_work;
    }

    /// Positions at n+1; nodes no element holds any more are carried along by the hooks.
    fn update_positions(&mut self, dt: f64) {
        let carry = self.problem.hooks.carry_velocity(self.time);
        for i in 0..self.x.len() {
            self.x_old[i] = self.x[i];
            let v = if self.node_active[i] {
                self.v[i]
            } else {
                carry
            };
            self.x[i][0] += dt * v[0];
            self.x[i][1] += dt * v[1];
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
        let (work, ke) = self.update_velocities(dt_avg);
        if self.steps > 0 {
            self.book(&work, ke);
        }
        if !ke.is_finite() {
            return Err(SolveError::Unstable {
                time: self.time,
                what: "a velocity became non-finite".into(),
            });
        }
        std::mem::swap(&mut self.f_prev, &mut self.f);
        self.update_positions(dt);
        let p_old = self.roller_power;
        self.dt_prev = dt;
        self.time += dt;
        self.steps += 1;
        self.timers.nodal_update += t0.elapsed().as_secs_f64();
        self.element_pass(false)?;
        self.contact_pass();
        self.external_forces();
        self.pending.roller_work = 0.5 * (p_old + self.roller_power) * dt;
        if self.dt < 1e-4 * self.dt0 {
            return Err(SolveError::Collapsed {
                element: self.dt_element,
                time: self.time,
                dt: self.dt,
                dt0: self.dt0,
            });
        }
        if self.steps.is_multiple_of(FREEZE_INTERVAL) {
            self.freeze();
        }
        Ok(())
    }

    /// The element-node incidence of [`Solver::inc`] from the connectivity: a counting sort
    /// over the elements in order, into the preallocated tables (nothing is allocated).
    fn build_incidence(&mut self) {
        let (start, inc) = (&mut self.inc_start, &mut self.inc);
        start.iter_mut().for_each(|v| *v = 0);
        for e in &self.elems {
            for &n in &e.n {
                start[n + 1] += 1;
            }
        }
        for n in 0..start.len() - 1 {
            start[n + 1] += start[n];
        }
        // Fill from each node's end backwards over the elements in reverse order, so that
        // each list ends up in element order and `start` is restored.
        for (k, e) in self.elems.iter().enumerate().rev() {
            for (i, &n) in e.n.iter().enumerate().rev() {
                start[n + 1] -= 1;
                inc[start[n + 1] as usize] = (4 * k + i) as u32;
            }
        }
        // start[n + 1] now holds the first entry of node n: shift back into place.
        for n in 0..start.len() - 1 {
            start[n] = start[n + 1];
        }
        let last = start.len() - 1;
        start[last] = inc.len() as u32;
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
        let mut touching = std::mem::take(&mut self.touching_buf);
        touching.clear();
        touching.resize(self.x.len(), false);
        for c in &self.contact {
            touching[c.node] = c.touching;
        }
        for k in 0..self.elems.len() {
            if self.elems[k].frozen {
                continue;
            }
            let n = self.elems[k].n;
            let touches = n.iter().any(|&i| touching[i]);
            if !self.problem.hooks.freezes(self.centroid(k), touches) {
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
                    for f in self.f.kinds_mut() {
                        f[i] = [0.0; 2];
                    }
                    for f in self.f_prev.kinds_mut() {
                        f[i] = [0.0; 2];
                    }
                }
            }
        }
        self.touching_buf = touching;
    }

    /// Element birth at an inflow boundary, between steps: frozen elements re-enter as
    /// fresh material (the problem's density, zero stress, the initial state) on new
    /// connectivity, and nodes that no active element holds are first placed at new
    /// positions with new velocities. `placed` lists (node, position, velocity), `born`
    /// (element, counter-clockwise nodes); every node of a born element must be active or
    /// placed. The mass the born elements add to nodes already moving brings its kinetic
    /// energy in with it, booked as [`Energy::kinetic_in`]. Nothing is allocated.
    pub fn rebirth(
        &mut self,
        placed: &[(usize, [f64; 2], [f64; 2])],
        born: &[(usize, [usize; 4])],
    ) -> Result<(), SolveError> {
        let nn = self.x.len();
        for &(node, _, _) in placed {
            if node >= nn || self.node_active[node] {
                return Err(SolveError::Invalid(format!(
                    "rebirth: node {node} is held by an active element (or out of range)"
                )));
            }
        }
        for &(element, conn) in born {
            if element >= self.elems.len() || !self.elems[element].frozen {
                return Err(SolveError::Invalid(format!(
                    "rebirth: element {} is not frozen (or out of range)",
                    element + 1
                )));
            }
            let ok = conn
                .iter()
                .all(|&i| i < nn && (self.node_active[i] || placed.iter().any(|p| p.0 == i)));
            if !ok {
                return Err(SolveError::Invalid(format!(
                    "rebirth: element {} would hold a node that is neither active nor placed",
                    element + 1
                )));
            }
        }
        for &(node, x, v) in placed {
            self.x[node] = x;
            self.x_old[node] = x;
            self.v[node] = v;
            self.mass[node] = 0.0;
            self.mass_phys[node] = 0.0;
            self.ke_node[node] = 0.0;
            for f in self.f.kinds_mut() {
                f[node] = [0.0; 2];
            }
            for f in self.f_prev.kinds_mut() {
                f[node] = [0.0; 2];
            }
            for c in self.contact.iter_mut().filter(|c| c.node == node) {
                *c = ContactNode {
                    node,
                    ..Default::default()
                };
            }
        }
        let mut ke_in = 0.0;
        for &(k, conn) in born {
            let xs = conn.map(|i| self.x[i]);
            let state = std::mem::take(&mut self.elems[k].state);
            let e = fresh_element(
                conn,
                &xs,
                &self.problem,
                self.modulus0,
                self.packaged,
                state,
            )
            .map_err(|area| SolveError::Inverted {
                element: k,
                time: self.time,
                area,
            })?;
            for &i in &conn {
                let v2 = self.v[i][0].powi(2) + self.v[i][1].powi(2);
                ke_in += 0.5 * 0.25 * e.mass * v2;
                self.mass[i] += 0.25 * e.mass;
                self.mass_phys[i] += 0.25 * e.mass_phys;
                self.node_elems[i] += 1;
                self.node_active[i] = true;
            }
            self.elems[k] = e;
            self.frozen_count -= 1;
        }
        self.energy.kinetic_in += ke_in;
        self.energy.kinetic += ke_in;
        self.build_incidence();
        Ok(())
    }

    /// The edges the feed pressure acts on, replaced (as an inflow boundary moves); the
    /// same number of edges allocates nothing.
    pub fn set_pressure_edges(&mut self, edges: impl IntoIterator<Item = (usize, usize)>) {
        self.problem.pressure_edges.clear();
        self.problem.pressure_edges.extend(edges);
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

    /// Per element: the effective dilatational modulus of the stable step (Pa).
    pub fn modulus(&self, e: usize) -> f64 {
        self.elems[e].modulus
    }

    /// Per element: physical mass (kg/m).
    pub fn element_mass(&self, e: usize) -> f64 {
        self.elems[e].mass_phys
    }

    /// Per element: current area (m²).
    pub fn element_area(&self, e: usize) -> f64 {
        self.elems[e].area
    }

    /// Per element: when the hooks marked it, and its density then (s, kg/m³).
    pub fn marked(&self, e: usize) -> Option<(f64, f64)> {
        self.elems[e].marked
    }

    /// Per element: its nodes, counter-clockwise (they change when it is born again).
    pub fn connectivity(&self, e: usize) -> [usize; 4] {
        self.elems[e].n
    }

    /// The element whose stable step set the last step (before the contact springs).
    pub fn dt_element(&self) -> usize {
        self.dt_element
    }

    /// Per element: frozen?
    pub fn frozen(&self, e: usize) -> bool {
        self.elems[e].frozen
    }

    /// Nodal internal forces of the last pass (N/m), for patch tests.
    pub fn internal_force(&self, n: usize) -> [f64; 2] {
        self.f.internal[n]
    }

    /// Number of contact nodes touching or about to (their springs count in the step).
    pub fn near(&self) -> usize {
        self.contact.iter().filter(|c| c.near).count()
    }

    /// Number of contact nodes touching.
    pub fn touching(&self) -> usize {
        self.contact.iter().filter(|c| c.touching).count()
    }

    /// Contact force of node `n` (N/m).
    pub fn contact_force(&self, n: usize) -> [f64; 2] {
        self.f.contact[n]
    }

    /// The first dilatational modulus K + 4G/3 (Pa): the packaging call's, or the problem's.
    pub fn initial_modulus(&self) -> f64 {
        self.modulus0
    }

    /// The penalty stiffness of a contact node (N/m per m).
    pub fn contact_stiffness(&self) -> f64 {
        self.k_contact
    }
}

/// An element of fresh material on nodes `conn` at reference coordinates `xs`: the
/// problem's density (mass scaled), zero stress, the initial state. `Err(area)` if its area
/// is not positive.
fn fresh_element(
    conn: [usize; 4],
    xs: &[[f64; 2]; 4],
    problem: &Problem<'_>,
    modulus0: f64,
    measured: bool,
    mut state: Vec<f64>,
) -> Result<Elem, f64> {
    let m = &problem.material;
    let (b0, a0) = gradients(xs);
    if a0 <= 0.0 || !a0.is_finite() {
        return Err(a0);
    }
    let len = char_length(xs, a0);
    let mut scale = problem.mass_scaling;
    if problem.target_dt > 0.0 {
        let dt = problem.params.safety * len / (modulus0 / (m.density * scale)).sqrt();
        if dt < problem.target_dt {
            scale *= (problem.target_dt / dt).powi(2);
        }
    }
    Ok(Elem {
        n: conn,
        b0,
        mass: m.density * scale * a0,
        mass_phys: m.density * a0,
        stress: [0.0; NCOMP],
        state: {
            state.clear();
            state.extend_from_slice(&m.state0);
            state
        },
        ener: [0.0; 2],
        q_hg: [0.0; 2],
        modulus: modulus0,
        measured,
        frozen: false,
        marked: None,
        force: [0.0; 8],
        force_bv: [0.0; 8],
        force_hg: [0.0; 8],
        dt: f64::INFINITY,
        global_stress: [0.0; NCOMP],
        area: a0,
        f_old: None,
    })
}

/// ABAQUS's packaging call: time 0 and a small fictitious compressive increment, whose
/// elastic response gives the material's effective moduli; nothing is kept but them.
/// `None` when the response gives no positive modulus (a material stress free at zero
/// stress, say): then the moduli of the problem stand.
fn packaging_call(b: &mut VumatBlock, m: &Material<'_>) -> Result<Option<(f64, f64)>, SolveError> {
    b.set_len(1);
    let de = [-1.0e-7, -0.5e-7, -0.25e-7, 0.25e-7];
    for c in 0..NCOMP {
        b.strain_inc[c] = de[c];
        b.stress_old[c] = 0.0;
    }
    for (v, &s) in m.state0.iter().enumerate() {
        b.state_old[v] = s;
    }
    b.density[0] = m.density;
    b.char_length[0] = 1.0;
    (b.step_time, b.total_time, b.dt) = (0.0, 0.0, 0.0);
    let mut msg = [0u8; 256];
    if m.vumat.call(b, &mut msg) == CallStatus::Fatal {
        return Err(SolveError::Material {
            time: 0.0,
            message: text(&msg),
        });
    }
    let ds: [f64; NCOMP] = std::array::from_fn(|c| b.stress_new[c]);
    let (k, g) = element::effective_moduli(&ds, &de, (f64::NAN, f64::NAN));
    Ok((k > 0.0 && g >= 0.0 && k.is_finite() && g.is_finite()).then_some((k, g)))
}
