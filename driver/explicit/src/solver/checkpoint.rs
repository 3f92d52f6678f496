//! The solver's state between two steps, owned and serialisable ([`Saved`]): what a restart
//! needs so that the continued run is the uninterrupted one bit for bit. It holds what the
//! steps change (nodes, elements with their stress, state variables and points, forces,
//! contact springs, the account, the step, the counters and the timers); what the problem
//! gives, or a step rebuilds before it reads it (the VUMAT blocks, the incidence, the
//! averaging's buffers), is not in it. The application writes it into its own file (format,
//! version and integrity are the application's).

use super::{Pending, Solver, Timers};
use crate::contact::ContactNode;
use crate::elem::Elem;
use crate::energy::Energy;
use crate::error::SolveError;
use crate::nodal::NodalForces;

/// The solver's state after a step (see the module's documentation).
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Saved {
    pub(super) nodes: usize,
    pub(super) elements: usize,
    pub(super) state_variables: usize,
    pub(super) x: Vec<[f64; 2]>,
    x_old: Vec<[f64; 2]>,
    pub(super) v: Vec<[f64; 2]>,
    pub(super) mass: Vec<f64>,
    mass_phys: Vec<f64>,
    f: NodalForces,
    f_prev: NodalForces,
    pub(super) elems: Vec<Elem>,
    pub(super) contact: Vec<ContactNode>,
    node_active: Vec<bool>,
    node_elems: Vec<u32>,
    ke_node: Vec<f64>,
    frozen_count: usize,
    mass_marked: f64,
    mass_added: f64,
    variable_factor: f64,
    pub(super) time: f64,
    dt: f64,
    dt_prev: f64,
    dt_element: usize,
    dt_elements: f64,
    dt0: f64,
    steps: u64,
    element_updates: u64,
    pub(super) energy: Energy,
    roller_power: f64,
    pending: Pending,
    moment: f64,
    separating_force: f64,
    penetration: f64,
    timers: Timers,
    field_moved: bool,
    material_failures: u64,
    material_message: Option<String>,
    averagings: u64,
    averaging_seconds: f64,
    pressure_edges: Vec<(usize, usize)>,
    ale: Option<crate::ale::AleCount>,
}

impl Saved {
    /// Simulated time it was saved at (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken when it was saved.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The same state with the wall times of its steps' stages ([`Timers`]) set to zero:
    /// what depends on the machine taken out, so that the same run saves the same bytes
    /// (a state kept for another run to start from, [`Solver::start_from`]).
    pub fn without_timers(mut self) -> Saved {
        self.timers = Timers::default();
        self.averaging_seconds = 0.0;
        self
    }
}

impl Solver<'_> {
    /// The state after the last step, for [`Solver::restore`].
    pub fn save(&self) -> Saved {
        Saved {
            nodes: self.x.len(),
            elements: self.elems.len(),
            state_variables: self.problem.material.state0.len(),
            x: self.x.clone(),
            x_old: self.x_old.clone(),
            v: self.v.clone(),
            mass: self.mass.clone(),
            mass_phys: self.mass_phys.clone(),
            f: self.f.clone(),
            f_prev: self.f_prev.clone(),
            elems: self.elems.clone(),
            contact: self.contact.clone(),
            node_active: self.node_active.clone(),
            node_elems: self.node_elems.clone(),
            ke_node: self.ke_node.clone(),
            frozen_count: self.frozen_count,
            mass_marked: self.mass_marked,
            mass_added: self.mass_added,
            variable_factor: self.variable_factor,
            time: self.time,
            dt: self.dt,
            dt_prev: self.dt_prev,
            dt_element: self.dt_element,
            dt_elements: self.dt_elements,
            dt0: self.dt0,
            steps: self.steps,
            element_updates: self.element_updates,
            energy: self.energy,
            roller_power: self.roller_power,
            pending: self.pending,
            moment: self.moment,
            separating_force: self.separating_force,
            penetration: self.penetration,
            timers: self.timers,
            field_moved: self.field_moved,
            material_failures: self.material_failures,
            material_message: self.material_message.clone(),
            averagings: self.averager.count,
            averaging_seconds: self.averager.seconds,
            pressure_edges: self.problem.pressure_edges.clone(),
            ale: self.ale.as_ref().map(|a| a.count.clone()),
        }
    }

    /// Continues from `saved`: a solver built by [`Solver::new`] from the problem that was
    /// saved takes the state it had, and its next step is the one the saved run would have
    /// taken. A state of another mesh (its node, element or state-variable count, or an
    /// element's node or point count) is refused, and the solver is then as it was.
    pub fn restore(&mut self, saved: Saved) -> Result<(), SolveError> {
        let nsv = self.problem.material.state0.len();
        let shape = |what: &str, have: usize, want: usize| {
            SolveError::Invalid(format!(
                "restore: the saved state has {have} {what}, this problem {want}"
            ))
        };
        if saved.nodes != self.x.len() {
            return Err(shape("nodes", saved.nodes, self.x.len()));
        }
        if saved.elements != self.elems.len() {
            return Err(shape("elements", saved.elements, self.elems.len()));
        }
        if saved.state_variables != nsv {
            return Err(shape("state variables", saved.state_variables, nsv));
        }
        let nn = self.x.len();
        let lengths = [
            saved.x.len(),
            saved.x_old.len(),
            saved.v.len(),
            saved.mass.len(),
            saved.mass_phys.len(),
            saved.node_active.len(),
            saved.node_elems.len(),
            saved.ke_node.len(),
            saved.f.internal.len(),
            saved.f_prev.internal.len(),
        ];
        if lengths.iter().any(|&l| l != nn) || saved.elems.len() != self.elems.len() {
            return Err(SolveError::Invalid(
                "restore: the saved state's arrays do not match its counts".into(),
            ));
        }
        for (k, (new, old)) in saved.elems.iter().zip(&self.elems).enumerate() {
            let points_ok = new.pts.len() == old.pts.len()
                && new.pts_state.len() == old.pts_state.len()
                && new.state.len() == old.state.len();
            if !points_ok || new.n.iter().any(|&i| i >= nn) {
                return Err(SolveError::Invalid(format!(
                    "restore: element {} of the saved state does not fit this problem",
                    k + 1
                )));
            }
        }
        if saved.contact.len() != self.contact.len()
            || saved.pressure_edges.iter().any(|e| e.0 >= nn || e.1 >= nn)
        {
            return Err(SolveError::Invalid(
                "restore: the saved contact nodes or pressure edges do not fit this problem".into(),
            ));
        }
        self.x = saved.x;
        self.x_old = saved.x_old;
        self.v = saved.v;
        self.mass = saved.mass;
        self.mass_phys = saved.mass_phys;
        self.f = saved.f;
        self.f_prev = saved.f_prev;
        self.elems = saved.elems;
        self.contact = saved.contact;
        self.node_active = saved.node_active;
        self.node_elems = saved.node_elems;
        self.ke_node = saved.ke_node;
        self.frozen_count = saved.frozen_count;
        self.mass_marked = saved.mass_marked;
        self.mass_added = saved.mass_added;
        self.variable_factor = saved.variable_factor;
        self.time = saved.time;
        self.dt = saved.dt;
        self.dt_prev = saved.dt_prev;
        self.dt_element = saved.dt_element;
        self.dt_elements = saved.dt_elements;
        self.dt0 = saved.dt0;
        self.steps = saved.steps;
        self.element_updates = saved.element_updates;
        self.energy = saved.energy;
        self.roller_power = saved.roller_power;
        self.pending = saved.pending;
        self.moment = saved.moment;
        self.separating_force = saved.separating_force;
        self.penetration = saved.penetration;
        self.timers = saved.timers;
        self.field_moved = saved.field_moved;
        self.material_failures = saved.material_failures;
        self.material_message = saved.material_message;
        self.averager.count = saved.averagings;
        self.averager.seconds = saved.averaging_seconds;
        self.problem.pressure_edges = saved.pressure_edges;
        if let (Some(a), Some(count)) = (self.ale.as_mut(), saved.ale) {
            a.count = count;
        }
        self.build_incidence();
        Ok(())
    }
}
