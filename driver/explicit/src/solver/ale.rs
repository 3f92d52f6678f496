//! The solver's ALE step ([`crate::Ale`]): the nodes moved to where the hooks put them, the
//! elements' (or, fully integrated, their points') mass, stress, state variables, energies
//! and hourglass stresses remapped onto the moved mesh, which becomes each element's
//! reference, and the nodal momentum by element-centre projection of its increment.
//!
//! A fully integrated element's four points each stand for the quarter of the element
//! around them (the sub-quadrilateral from a node to the edges' midpoints and the centre),
//! so that the remap sees a mesh of twice the resolution. The stress is remapped in the
//! global frame and the moved mesh is the new reference (F = I, R = I), so the
//! corotational stress the VUMAT gets next is the remapped global one.
//!
//! The nodal momentum: each cell carries the mass-scaled momentum per physical mass (the
//! velocity interpolated at its centre times the mass-scaling factor); the change of each
//! element's momentum goes a quarter to each of its nodes, which keeps a uniform velocity
//! uniform and the total momentum what the open edges let pass. The kinetic energy the
//! remap changes is booked as [`crate::Energy::remap_kinetic`], so that the balance closes.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::Solver;
use crate::ale::{AleCount, AleState, LEADING};
use crate::contact::{carry_springs, penalty_energy, Surfaces};
use crate::elem::{to_global, NCOMP};
use crate::element::{gradients, point_gradients, shape, GAUSS, SUB_CENTRES};
use crate::error::SolveError;
use crate::params::HourglassForm;
use crate::remap::{Inflow, RemapError};

impl Solver<'_> {
    /// What the remaps did so far (`None` without [`crate::Problem::ale`]).
    pub fn ale_count(&self) -> Option<&AleCount> {
        self.ale.as_ref().map(|a| &a.count)
    }

    /// The ALE step now, between two steps: nodes to their relocated positions, the
    /// elements and the momentum remapped, the forces of the remapped state on the moved
    /// mesh. Called by [`Solver::step`] every [`crate::Ale::interval`] steps, after the
    /// last displacement's work is booked and before the next positions.
    pub(crate) fn ale_step(&mut self) -> Result<(), SolveError> {
        let Some(mut st) = self.ale.take() else {
            return Ok(());
        };
        let r = self.ale_remap(&mut st);
        self.ale = Some(st);
        r
    }

    fn ale_remap(&mut self, st: &mut AleState) -> Result<(), SolveError> {
        let t0 = std::time::Instant::now();
        if self.frozen_count > 0 {
            return Err(SolveError::Invalid(
                "ALE: a remapped mesh cannot hold frozen elements".into(),
            ));
        }
        let Some(ale) = self.problem.ale.as_ref() else {
            return Ok(());
        };
        let nsv = self.problem.material.state0.len();
        let nq = LEADING + nsv;
        let np = self.problem.params.element.points();
        let ne = self.elems.len();
        let nn = self.x.len();
        // Where the nodes go.
        st.target.clear();
        st.target.extend_from_slice(&self.problem.mesh.nodes);
        self.problem
            .hooks
            .relocate(&self.x, &self.problem.mesh.nodes, &mut st.target);
        let mut old = std::mem::take(&mut st.old);
        let mut new = std::mem::take(&mut st.new);
        st.points(&self.x, self.elems.iter().map(|e| e.n), &mut old);
        st.points(&st.target, self.elems.iter().map(|e| e.n), &mut new);
        // The cells' masses and quantities.
        let ncell = ne * np;
        st.mass.clear();
        st.mass.resize(ncell, 0.0);
        st.q.clear();
        st.q.resize(ncell * nq, 0.0);
        st.momentum.clear();
        st.momentum.resize(ne, [0.0; 2]);
        for (k, e) in self.elems.iter().enumerate() {
            let vn = e.n.map(|i| self.v[i]);
            let scale = e.mass / e.mass_phys;
            for g in 0..np {
                let c = k * np + g;
                let q = &mut st.q[c * nq..(c + 1) * nq];
                let (m, stress, ener, state): (f64, [f64; NCOMP], [f64; 2], &[f64]) = if np == 1 {
                    (e.mass_phys, e.global_stress, e.ener, &e.state)
                } else {
                    let pt = &e.pts[g];
                    let rot = pt.f_old.map_or((1.0, 0.0), |f| f.1);
                    (
                        e.mass_phys * pt.share,
                        to_global(&pt.stress, rot),
                        pt.ener,
                        &e.pts_state[g * nsv..(g + 1) * nsv],
                    )
                };
                let w = if np == 1 {
                    [0.25; 4]
                } else {
                    shape(SUB_CENTRES[g][0], SUB_CENTRES[g][1])
                };
                let mut vc = [0.0; 2];
                for i in 0..4 {
                    vc[0] += w[i] * vn[i][0];
                    vc[1] += w[i] * vn[i][1];
                }
                st.mass[c] = m;
                q[..4].copy_from_slice(&stress);
                q[4] = ener[0];
                q[5] = ener[1];
                q[6] = scale;
                q[7] = scale * vc[0];
                q[8] = scale * vc[1];
                q[9] = if np == 1 { e.hg[0] } else { 0.0 };
                q[10] = if np == 1 { e.hg[1] } else { 0.0 };
                q[11] = e.modulus;
                q[LEADING..].copy_from_slice(state);
                st.momentum[k][0] -= m * q[7];
                st.momentum[k][1] -= m * q[8];
            }
        }
        // What enters through an inflow edge: the same at every remap, built at the first.
        if st.inflow.is_none() {
            let mut values = vec![None; nq];
            if let Some(s) = ale.inflow_stress {
                for k in 0..4 {
                    values[k] = Some(s[k]);
                }
            }
            if let Some(s) = &ale.inflow_state {
                for (v, &x) in s.iter().enumerate().take(nsv) {
                    values[LEADING + v] = Some(x);
                }
            }
            if ale.inflow_stress.is_some() || ale.inflow_state.is_some() {
                // Fresh material: no energy yet.
                values[4] = Some(0.0);
                values[5] = Some(0.0);
            }
            st.inflow = Some(Inflow {
                density: ale.inflow_density,
                values,
            });
        }
        let inflow = st.inflow.take().unwrap_or_default();
        let report = st.remapper.remap(
            &st.cells,
            &old,
            &new,
            &mut st.mass,
            &mut st.q,
            nq,
            &inflow,
            ale.order,
            &mut st.count.tally,
        );
        st.inflow = Some(inflow);
        st.old = old;
        st.new = new;
        let report = report.map_err(|e| match e {
            RemapError::Courant { cell, courant } => SolveError::Unstable {
                time: self.time,
                what: format!(
                    "ALE: the mesh moved too far for one remap (element {}, Courant number \
                     {courant:.3}): remap more often",
                    cell / np + 1
                ),
            },
            RemapError::Degenerate { cell } => SolveError::Inverted {
                element: cell / np,
                time: self.time,
                area: 0.0,
            },
        })?;
        st.count.remaps += 1;
        st.count.limited += report.limited_cells as u64;
        st.count.courant = st.count.courant.max(report.courant);
        // Back into the elements, on the moved mesh as their reference.
        let total_hg = self.problem.params.hourglass == HourglassForm::PhysicalTotal;
        for (k, e) in self.elems.iter_mut().enumerate() {
            let xs = e.n.map(|i| st.target[i]);
            let (b0, area) = gradients(&xs);
            let (mut mp, mut ms) = (0.0, 0.0);
            for g in 0..np {
                let c = k * np + g;
                mp += st.mass[c];
                ms += st.mass[c] * st.q[c * nq + 6];
            }
            e.b0 = b0;
            e.area = area;
            e.mass_phys = mp;
            e.mass = ms;
            e.density0 = mp / area;
            e.f_old = None;
            // The stable step's modulus: the stiffest of its points' remapped ones.
            e.modulus = (0..np)
                .map(|g| st.q[(k * np + g) * nq + 11])
                .fold(0.0, f64::max);
            if np == 1 {
                let q = &st.q[k * nq..(k + 1) * nq];
                e.stress.copy_from_slice(&q[..4]);
                e.global_stress.copy_from_slice(&q[..4]);
                e.ener = [q[4], q[5]];
                // The total form's keystone is the shape the element holds no hourglass
                // energy in: it stays (an element moved back to its birth shape holds none).
                if !total_hg {
                    e.hg = [q[9], q[10]];
                }
                e.state.copy_from_slice(&q[LEADING..]);
            } else {
                e.stress = [0.0; NCOMP];
                e.global_stress = [0.0; NCOMP];
                e.ener = [0.0; 2];
                e.state.iter_mut().for_each(|v| *v = 0.0);
                for g in 0..np {
                    let c = k * np + g;
                    let q = &st.q[c * nq..(c + 1) * nq];
                    let share = st.mass[c] / mp;
                    let pt = &mut e.pts[g];
                    pt.b0 = point_gradients(&xs, GAUSS[g][0], GAUSS[g][1]).0;
                    pt.share = share;
                    pt.stress.copy_from_slice(&q[..4]);
                    pt.ener = [q[4], q[5]];
                    pt.f_old = None;
                    e.pts_state[g * nsv..(g + 1) * nsv].copy_from_slice(&q[LEADING..]);
                    for comp in 0..NCOMP {
                        e.stress[comp] += share * q[comp];
                        e.global_stress[comp] += share * q[comp];
                    }
                    e.ener[0] += share * q[4];
                    e.ener[1] += share * q[5];
                    for v in 0..nsv {
                        e.state[v] += share * q[LEADING + v];
                    }
                }
            }
            for g in 0..np {
                let c = k * np + g;
                st.momentum[k][0] += st.mass[c] * st.q[c * nq + 7];
                st.momentum[k][1] += st.mass[c] * st.q[c * nq + 8];
            }
        }
        // Nodal masses from the elements, momentum by the elements' increments.
        let ke_before = self.kinetic();
        let mut p = std::mem::take(&mut st.nodal);
        p.clear();
        p.extend((0..nn).map(|i| [self.mass[i] * self.v[i][0], self.mass[i] * self.v[i][1]]));
        self.mass.iter_mut().for_each(|m| *m = 0.0);
        self.mass_phys.iter_mut().for_each(|m| *m = 0.0);
        for (k, e) in self.elems.iter().enumerate() {
            for &i in &e.n {
                self.mass[i] += 0.25 * e.mass;
                self.mass_phys[i] += 0.25 * e.mass_phys;
                p[i][0] += 0.25 * st.momentum[k][0];
                p[i][1] += 0.25 * st.momentum[k][1];
            }
        }
        for i in 0..nn {
            if self.mass[i] > 0.0 {
                for d in 0..2 {
                    self.v[i][d] = match self.presc[i][d] {
                        Some(vp) => vp,
                        None => p[i][d] / self.mass[i],
                    };
                }
            }
        }
        st.nodal = p;
        self.energy.remap_kinetic += self.kinetic() - ke_before;
        // The contact's tangential springs go with the material they hold, as the state
        // does: a spring left at a node the mesh holds in place would stand for no
        // material (in a stick zone it would never change again).
        let surfaces = Surfaces {
            roller: self.problem.roller.as_ref(),
            wall: self.problem.wall.as_ref(),
            k: self.k_contact,
        };
        let before = penalty_energy(&self.contact, &surfaces, &self.x, &self.node_active);
        carry_springs(
            &mut self.contact,
            &st.surface,
            &self.x,
            &st.target,
            &mut st.ft,
        );
        let after = penalty_energy(&self.contact, &surfaces, &st.target, &self.node_active);
        self.energy.remap_contact += after - before;
        self.x.copy_from_slice(&st.target);
        self.x_old.copy_from_slice(&st.target);
        // The remapped state's forces on the moved mesh (no increment: the material is not
        // called), and the loads there; the contact forces stand until the next pass.
        let (dt, updates) = (self.dt, self.element_updates);
        self.dt = 0.0;
        let r = self.element_pass(true);
        self.dt = dt;
        self.element_updates = updates;
        r?;
        self.external_forces();
        // The next increment starts from remapped stresses, which the material may return
        // to its yield surface: that change is not its stiffness, so it sets no modulus.
        self.field_moved = true;
        self.timers.remap += t0.elapsed().as_secs_f64();
        Ok(())
    }
}
