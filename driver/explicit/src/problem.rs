//! A problem for the solver: the mesh, the material, loads, surfaces, constraints, the
//! settings, and what an application adds through [`Hooks`].

use crate::contact::{Roller, Wall};
use crate::error::SolveError;
use crate::material::{Material, MAX_INTEGRATED};
use crate::mesh::Mesh;
use crate::params::SolverParams;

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
    /// Where an ALE step ([`Problem::ale`]) moves the nodes, from their positions `x` now
    /// and the mesh's reference coordinates `reference`, into `target` (m), which holds the
    /// reference coordinates when called. Default: there (an Eulerian mesh). A node on a
    /// wall must stay on it, one on a free surface must keep to the surface.
    fn relocate(&self, _x: &[[f64; 2]], _reference: &[[f64; 2]], _target: &mut [[f64; 2]]) {}
}

/// Variable mass scaling raises an element's step to this many times
/// [`Problem::variable_dt`], so that an element is not scaled again at every increment as it
/// goes on compacting (the bulk viscosity's damping makes the step a little less than the
/// mass alone would).
pub const VARIABLE_MARGIN: f64 = 1.02;

/// Variable mass scaling gives an element at most this many times its physical mass times
/// [`Problem::mass_scaling`] (a guard for an element whose step the mass cannot restore:
/// one collapsing).
pub const VARIABLE_CAP: f64 = 100.0;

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
    /// If positive, variable mass scaling (s): during the run, an element whose stable step
    /// has fallen below it gets the mass that brings it to [`VARIABLE_MARGIN`] times it
    /// (ABAQUS/Explicit's `*VARIABLE MASS SCALING, TYPE=BELOW MIN`, every increment), up
    /// to [`VARIABLE_CAP`] times its physical mass scaled by `mass_scaling`. The mass it
    /// adds keeps the velocity of its nodes; its kinetic energy is booked as
    /// [`crate::Energy::kinetic_scaled`].
    pub variable_dt: f64,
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
    /// Non-local averaging of a state variable into a field variable, if the material
    /// needs one ([`crate::nonlocal`]).
    pub nonlocal: Option<crate::nonlocal::Averaging>,
    /// The ALE step, if the mesh is not to travel with the material ([`crate::Ale`]).
    pub ale: Option<crate::ale::Ale>,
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
            variable_dt: 0.0,
            gravity: [0.0, 0.0],
            prescribed: Vec::new(),
            pressure_edges: Vec::new(),
            pressure: 0.0,
            pressure_ramp: 0.0,
            roller: None,
            wall: None,
            contact_nodes: Vec::new(),
            initial_velocity: None,
            nonlocal: None,
            ale: None,
            params: SolverParams::default(),
            hooks: &NoHooks,
        }
    }

    /// Settings a solver cannot run with: each would give a NaN or no time step.
    pub(crate) fn check(&self) -> Result<(), SolveError> {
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
        p.check("params.").map_err(SolveError::Invalid)?;
        for (v, name) in [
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
            (self.target_dt, "target_dt"),
            (self.variable_dt, "variable_dt"),
            (self.pressure_ramp, "pressure_ramp"),
        ] {
            if !non_negative(v) {
                return bad(format!("{name} = {v} must be >= 0"));
            }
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
        if let Some(a) = &self.nonlocal {
            if !positive(a.radius) || a.interval == 0 || a.field > 63 {
                return bad(format!(
                    "nonlocal {a:?}: radius > 0, interval >= 1 step, field index at most 64"
                ));
            }
            if a.state >= m.state0.len() {
                return bad(format!(
                    "nonlocal averages state variable {} of {}",
                    a.state + 1,
                    m.state0.len()
                ));
            }
        }
        if let Some(a) = &self.ale {
            if a.interval == 0 {
                return bad("ale.interval must be at least 1 step".into());
            }
            if p.hourglass == crate::params::HourglassForm::PhysicalTotal
                && p.element == crate::params::Formulation::Reduced
            {
                return bad(
                    "the ALE step does not take the total physical hourglass form (its energy \
                     is tied to each element's birth shape): use the rate form (physical) or \
                     Flanagan-Belytschko"
                        .into(),
                );
            }
            let edge_ok = |&(p, q): &(usize, usize)| p < n && q < n && p != q;
            if !a.inflow_edges.iter().chain(&a.outflow_edges).all(edge_ok) {
                return bad(format!(
                    "an ALE inflow or outflow edge names a node beyond the {n} nodes"
                ));
            }
            if a.inflow_density.is_some_and(|d| !positive(d)) {
                return bad(format!(
                    "ale.inflow_density = {:?} must be positive",
                    a.inflow_density
                ));
            }
            if a.inflow_state
                .as_ref()
                .is_some_and(|s| s.len() != m.state0.len())
            {
                return bad(format!(
                    "ale.inflow_state must give the material's {} state variables",
                    m.state0.len()
                ));
            }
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
