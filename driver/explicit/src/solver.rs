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
//! left, carrying it along) comes in through [`Hooks`](crate::Hooks).

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

mod ale;
pub mod checkpoint;
pub mod start;

use crate::contact::{self, ContactNode, Surfaces};
use crate::element::char_length;
use crate::energy::Energy;
use crate::error::{text, SolveError};
use crate::full;
use crate::hourglass;
use crate::material::MAX_INTEGRATED;
use crate::nodal::{NodalForces, NodalWork, NODE_BLOCK};
use crate::nonlocal::{averages_after, Averager};
use crate::params::Formulation;
use crate::pass::{
    element_block, fresh_element, fresh_shape, packaging_call, Ctx, Elem, Kin, PassStats, PointKin,
    Scratch,
};
use crate::problem::{Problem, FREEZE_INTERVAL, VARIABLE_CAP, VARIABLE_MARGIN};
use crate::team::Team;
use abaqus_host::{BlockShape, VumatBlock};

/// Time spent in each stage of the step (s).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Timers {
    /// Element pass: kinematics, the VUMAT, stresses, forces, stable step.
    pub element_pass: f64,
    /// Contact with the rigid surfaces.
    pub contact: f64,
    /// Nodal update: velocities, positions, the account.
    pub nodal_update: f64,
    /// Non-local averaging ([`crate::nonlocal`]).
    pub averaging: f64,
    /// ALE remaps ([`crate::Ale`]).
    #[serde(default)]
    pub remap: f64,
}
/// What the last force evaluation found that the account books with the nodal work of the
/// same displacement, at the next step.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct Pending {
    internal_elements: f64,
    inelastic: f64,
    state: [f64; MAX_INTEGRATED],
    friction: f64,
    penalty: f64,
    roller_work: f64,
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
    /// Mass that variable mass scaling added, over the run (kg/m; frozen elements' share
    /// included).
    pub mass_added: f64,
    /// The largest density factor (scaled over physical mass) variable mass scaling gave an
    /// element (-; 0 before it gave any).
    pub variable_factor: f64,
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
    /// Whether the stress changes of the next pass are not the material's stiffness alone:
    /// the field variables moved since the last element pass (an averaging ran), or an ALE
    /// remap carried stresses the material may return to its surface.
    field_moved: bool,
    /// VUMAT blocks in which some point could not be integrated (it kept its old stress and
    /// state), and the first message.
    pub material_failures: u64,
    /// See `material_failures`.
    pub material_message: Option<String>,
    averager: Averager,
    ale: Option<crate::ale::AleState>,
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
        // A fully integrated element brings its four points to the same VUMAT call.
        let np = problem.params.element.points();
        let mut scratch: Vec<Scratch> = (0..ne.div_ceil(block))
            .map(|_| Scratch {
                idx: Vec::with_capacity(block),
                pkin: vec![PointKin::default(); if np > 1 { block * np } else { 0 }],
                block: VumatBlock::new(
                    BlockShape {
                        nfieldv: problem.nonlocal.map_or(0, |a| a.field + 1),
                        ..BlockShape::two_d(block * np, nsv)
                    },
                    m.props.clone(),
                    &m.name,
                ),
                kin: vec![Kin::default(); block],
            })
            .collect();
        let packaged = packaging_call(&mut scratch[0].block, m)?;
        let moduli = packaged.unwrap_or(m.moduli);
        let modulus0 = moduli.0 + 4.0 / 3.0 * moduli.1;
        let mut min_len = f64::INFINITY;
        for (k, conn) in problem.mesh.elements.iter().enumerate() {
            let xs = conn.map(|i| problem.mesh.nodes[i]);
            let np = problem.params.element.points();
            let buffers = (
                Vec::with_capacity(nsv),
                Vec::with_capacity(if np > 1 { np } else { 0 }),
                Vec::with_capacity(if np > 1 { np * nsv } else { 0 }),
            );
            let e = fresh_element(*conn, &xs, &problem, modulus0, packaged.is_some(), buffers)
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
            mass_added: 0.0,
            variable_factor: 0.0,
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
            averager: Averager::default(),
            field_moved: false,
            ale: problem.ale.as_ref().map(|a| {
                crate::ale::AleState::new(
                    &problem.mesh.elements,
                    nn,
                    problem.params.element.points(),
                    &a.inflow_edges,
                    &a.outflow_edges,
                    &problem.contact_nodes,
                )
            }),
            problem,
        };
        s.build_incidence();
        s.element_pass(true)?;
        s.average();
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
            bending: hourglass::plane_strain_modulus(self.moduli0) / self.modulus0,
            initial,
            field: self.problem.nonlocal.map(|a| a.field),
            field_held: !self.field_moved,
            contract: self.problem.material.vumat.contract(),
        };
        self.field_moved = false;
        self.team.for_chunks(
            &mut self.elems,
            block,
            &mut self.scratch,
            &mut self.stats,
            |first, chunk, scr, st| {
                *st = match ctx.params.element {
                    Formulation::Reduced => element_block(first, chunk, scr, &ctx),
                    Formulation::Full => full::element_block(first, chunk, scr, &ctx, true),
                    Formulation::FullPlain => full::element_block(first, chunk, scr, &ctx, false),
                }
            },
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

    /// Variable mass scaling ([`Problem::variable_dt`]), after the element pass: the step
    /// it found stands (the larger masses only make it safer), and the nodal update and the
    /// contact springs' step already use the new masses.
    fn variable_mass_scaling(&mut self) {
        let floor = self.problem.variable_dt;
        let cap = VARIABLE_CAP * self.problem.mass_scaling;
        let mut ke = 0.0;
        for e in self.elems.iter_mut().filter(|e| !e.frozen && e.dt < floor) {
            // The step goes with the square root of the mass.
            let want = e.mass * (VARIABLE_MARGIN * floor / e.dt).powi(2);
            let dm = want.min(cap * e.mass_phys) - e.mass;
            if dm.is_nan() || dm <= 0.0 {
                continue;
            }
            e.mass += dm;
            self.variable_factor = self.variable_factor.max(e.mass / e.mass_phys);
            for &i in &e.n {
                let v2 = self.v[i][0].powi(2) + self.v[i][1].powi(2);
                ke += 0.5 * 0.25 * dm * v2;
                self.mass[i] += 0.25 * dm;
            }
            self.mass_added += dm;
        }
        self.energy.kinetic_scaled += ke;
        self.energy.kinetic += ke;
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
        self.timers.nodal_update += t0.elapsed().as_secs_f64();
        if let Some(a) = &self.problem.ale {
            if self.steps > 0 && self.steps.is_multiple_of(a.interval) {
                self.ale_step()?;
            }
        }
        let t0 = std::time::Instant::now();
        std::mem::swap(&mut self.f_prev, &mut self.f);
        self.update_positions(dt);
        let p_old = self.roller_power;
        self.dt_prev = dt;
        self.time += dt;
        self.steps += 1;
        self.timers.nodal_update += t0.elapsed().as_secs_f64();
        self.element_pass(false)?;
        if self
            .problem
            .nonlocal
            .is_some_and(|a| averages_after(a.interval, self.steps))
        {
            self.average();
        }
        if self.problem.variable_dt > 0.0 {
            self.variable_mass_scaling();
        }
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

    /// The non-local averaging of the problem, if any, from the state and positions now.
    fn average(&mut self) {
        let Some(a) = self.problem.nonlocal else {
            return;
        };
        let points = self.problem.params.element.points();
        let nsv = self.problem.material.state0.len();
        self.averager
            .average(&a, &mut self.elems, &self.x, points, nsv, &mut self.team);
        self.timers.averaging = self.averager.seconds;
        self.field_moved = true;
    }

    /// Averagings done so far (0 without non-local averaging).
    pub fn averagings(&self) -> u64 {
        self.averager.count
    }

    /// The non-local averages at the points of element `e` (the one-point element's at 0):
    /// the field the material gets as fieldNew at the next increment.
    pub fn field(&self, e: usize) -> [f64; 4] {
        self.elems[e].field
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
            // Its shape where it is born, before anything changes: a rebirth that fails
            // leaves the solver as it was.
            let xs = conn.map(|i| placed.iter().find(|p| p.0 == i).map_or(self.x[i], |p| p.1));
            if let Err(area) = fresh_shape(&xs, &self.problem) {
                return Err(SolveError::Inverted {
                    element,
                    time: self.time,
                    area,
                });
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
            let old = &mut self.elems[k];
            let buffers = (
                std::mem::take(&mut old.state),
                std::mem::take(&mut old.pts),
                std::mem::take(&mut old.pts_state),
            );
            let e = fresh_element(
                conn,
                &xs,
                &self.problem,
                self.modulus0,
                self.packaged,
                buffers,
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

    /// Sets the state variables of element `e` (of each of its points) to `state`, as
    /// ABAQUS's `*INITIAL CONDITIONS, TYPE=SOLUTION` does: for an imperfection, say. Meant
    /// before the first step; the values must be as many as the material's.
    ///
    /// # Panics
    /// If `state` has another length than the material's state variables.
    pub fn set_state(&mut self, e: usize, state: &[f64]) {
        let nsv = self.problem.material.state0.len();
        assert_eq!(state.len(), nsv, "set_state: {nsv} state variables");
        let el = &mut self.elems[e];
        el.state.copy_from_slice(state);
        for chunk in el.pts_state.chunks_mut(nsv) {
            chunk.copy_from_slice(state);
        }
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
