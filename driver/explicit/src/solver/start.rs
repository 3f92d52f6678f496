//! Starting a run from another run's state on another mesh of the same region
//! ([`Solver::start_from`]): a coarser mesh of the same scene, or the neighbouring value of
//! a sweep, whose steady state is a better start than rest.
//!
//! Each of the new mesh's cells (an element, or for a fully integrated element the quarter
//! around each of its points, as the ALE remap sees it) takes the state of the saved cell
//! its centre lies in: the physical density (the saved element's), the stress (in the global frame; the new mesh
//! is the reference, F = I), the specific energies, every state variable, the stable
//! step's modulus and the non-local field. That is first order and monotone: no value
//! outside the saved ones, bounded variables stay in their bounds. A node takes the saved
//! velocity interpolated in the saved element it lies in. A centre or node outside the
//! saved mesh (a narrower channel, a boundary that moved) takes the nearest saved cell or
//! node. The mass the new mesh holds is what the saved densities give it, not the saved
//! mass: [`StartReport`] gives both. The contact nodes take the saved penetrations (scaled
//! to their share of the surface), so that the mapped stress is held from the start; the
//! tangential springs start unloaded. The account starts at zero with the mapped kinetic
//! and penalty energies as its initial ones.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::checkpoint::Saved;
use super::Solver;
use crate::elem::{to_global, Elem, NCOMP};
use crate::element::{shape, SUB_CENTRES};
use crate::error::SolveError;

/// The rigid surfaces of the run whose state is saved, which its contact nodes'
/// penetrations are measured against (another gap's roller, say); none: the contact nodes
/// are not moved.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SavedSurfaces {
    /// The saved run's roller.
    pub roller: Option<crate::Roller>,
    /// The saved run's wall.
    pub wall: Option<crate::Wall>,
}

/// What [`Solver::start_from`] mapped.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StartReport {
    /// Cells whose centre lay in a saved element.
    pub located: usize,
    /// Cells whose centre lay outside the saved mesh and took the nearest saved cell.
    pub nearest: usize,
    /// Nodes outside the saved mesh (their velocity is the nearest saved node's).
    pub nodes_nearest: usize,
    /// Physical mass the saved state held (kg per m of depth).
    pub saved_mass: f64,
    /// Physical mass the new mesh holds after the mapping (kg per m of depth).
    pub mass: f64,
    /// Time of the saved state (s).
    pub saved_time: f64,
}

/// The physical point at natural coordinates (ξ, η) of the quadrilateral `xs`.
fn at(xs: &[[f64; 2]; 4], xi: f64, eta: f64) -> [f64; 2] {
    let n = shape(xi, eta);
    let mut p = [0.0; 2];
    for i in 0..4 {
        p[0] += n[i] * xs[i][0];
        p[1] += n[i] * xs[i][1];
    }
    p
}

/// det J of the quadrilateral `xs` at (ξ, η): bilinear quads have det J linear in ξ and
/// η, so at a quarter's centre it is that quarter's area.
fn det_j(xs: &[[f64; 2]; 4], xi: f64, eta: f64) -> f64 {
    crate::element::point_gradients(xs, xi, eta).1
}

/// Natural coordinates of `p` in the quadrilateral `xs`, if it lies in it (Newton on the
/// bilinear map from the centre; a point within 1e-9 of an edge counts as inside).
fn locate(xs: &[[f64; 2]; 4], p: [f64; 2]) -> Option<[f64; 2]> {
    let (lo, hi) = xs
        .iter()
        .fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), x| {
            (
                [lo[0].min(x[0]), lo[1].min(x[1])],
                [hi[0].max(x[0]), hi[1].max(x[1])],
            )
        });
    let pad = 1e-9 * (hi[0] - lo[0] + hi[1] - lo[1]);
    if p[0] < lo[0] - pad || p[0] > hi[0] + pad || p[1] < lo[1] - pad || p[1] > hi[1] + pad {
        return None;
    }
    let (mut xi, mut eta) = (0.0, 0.0);
    for _ in 0..20 {
        let q = at(xs, xi, eta);
        let r = [q[0] - p[0], q[1] - p[1]];
        let (dxi, deta) = crate::element::shape_derivatives(xi, eta);
        let [a, b, c, d] = crate::element::jacobian(xs, &dxi, &deta);
        let det = a * d - b * c;
        if det.abs() < f64::MIN_POSITIVE || !det.is_finite() {
            return None;
        }
        let dx = (d * r[0] - b * r[1]) / det;
        let de = (-c * r[0] + a * r[1]) / det;
        xi -= dx;
        eta -= de;
        if !(xi.is_finite() && eta.is_finite()) || xi.abs() > 3.0 || eta.abs() > 3.0 {
            return None;
        }
        if dx.abs().max(de.abs()) < 1e-13 {
            break;
        }
    }
    let tol = 1.0 + 1e-9;
    (xi.abs() <= tol && eta.abs() <= tol).then_some([xi, eta])
}

/// One saved cell's values: physical density, global stress, energies, modulus, the
/// one-point element's hourglass stresses, the non-local fields, and its state variables.
struct Cell<'s> {
    density: f64,
    stress: [f64; NCOMP],
    ener: [f64; 2],
    modulus: f64,
    measured: bool,
    hg: Option<[f64; 2]>,
    field: [f64; 4],
    field_old: [f64; 4],
    state: &'s [f64],
}

/// The saved cell of element `e` (at nodes `xs`) at natural coordinates (ξ, η).
fn cell<'s>(e: &'s Elem, xs: &[[f64; 2]; 4], nsv: usize, xi: f64, eta: f64) -> Cell<'s> {
    if e.pts.is_empty() {
        let area = det_j(xs, 0.0, 0.0) * 4.0;
        return Cell {
            density: e.mass_phys / area,
            stress: e.global_stress,
            ener: e.ener,
            modulus: e.modulus,
            measured: e.measured,
            hg: Some(e.hg),
            field: e.field,
            field_old: e.field_old,
            state: &e.state,
        };
    }
    let g = match (xi >= 0.0, eta >= 0.0) {
        (false, false) => 0,
        (true, false) => 1,
        (true, true) => 2,
        (false, true) => 3,
    };
    let pt = &e.pts[g];
    // The element's density: a point's share of the mass is its Gauss weight's until the
    // first remap, not its quarter's area.
    Cell {
        density: e.mass_phys / (4.0 * det_j(xs, 0.0, 0.0)),
        stress: to_global(&pt.stress, pt.f_old.map_or((1.0, 0.0), |f| f.1)),
        ener: pt.ener,
        modulus: e.modulus,
        measured: e.measured,
        hg: None,
        field: e.field,
        field_old: e.field_old,
        state: &e.pts_state[g * nsv..(g + 1) * nsv],
    }
}

/// Half the distance from `p` to its two nearest other points of `nodes` in `x` (the
/// share of a surface a node stands for, on a mesh whose surface nodes are spaced evenly
/// enough); `None` with fewer than two others.
fn share(x: &[[f64; 2]], nodes: impl Iterator<Item = usize>, me: usize) -> Option<f64> {
    let p = x[me];
    let mut d = [f64::INFINITY; 2];
    for j in nodes.filter(|&j| j != me) {
        let dj = (x[j][0] - p[0]).hypot(x[j][1] - p[1]);
        if dj < d[0] {
            d = [dj, d[0]];
        } else if dj < d[1] {
            d[1] = dj;
        }
    }
    d[1].is_finite().then(|| 0.5 * (d[0] + d[1]))
}

impl Solver<'_> {
    /// The node positions with each contact node moved into the roller or the wall by the
    /// saved penetration there (into the saved run's surfaces), scaled by the ratio of the node's surface share to the
    /// saved node's (see [`Solver::start_from`]).
    fn contact_penetrations(&self, saved: &Saved, surfaces: SavedSurfaces) -> Vec<[f64; 2]> {
        let mut x = self.x.clone();
        let saved_nodes = || {
            saved
                .contact
                .iter()
                .map(|c| c.node)
                .filter(|&j| j < saved.x.len())
        };
        let new_nodes = || self.contact.iter().map(|c| c.node);
        for c in &self.contact {
            let i = c.node;
            let p = self.x[i];
            let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
            let Some(j) = saved
                .contact
                .iter()
                .filter(|s| s.touching && s.node < saved.x.len())
                .map(|s| s.node)
                .min_by(|&a, &b| d2(saved.x[a]).total_cmp(&d2(saved.x[b])))
            else {
                continue;
            };
            let (Some(mine), Some(theirs)) = (
                share(&self.x, new_nodes(), i),
                share(&saved.x, saved_nodes(), j),
            ) else {
                continue;
            };
            let scale = mine / theirs.max(f64::MIN_POSITIVE);
            let q = saved.x[j];
            if let (Some(r), Some(r_saved)) = (self.problem.roller.as_ref(), surfaces.roller) {
                let (_, _, gap_saved) = r_saved.gap(q);
                let (d, dist, gap) = r.gap(p);
                // On the surface (to a thousandth of its share) and the saved node in it.
                if gap_saved < 0.0 && gap.abs() <= 1e-3 * mine && dist > 0.0 {
                    let to = r.radius + gap_saved * scale;
                    x[i] = [
                        r.center[0] + d[0] / dist * to,
                        r.center[1] + d[1] / dist * to,
                    ];
                    continue;
                }
            }
            if let (Some(w), Some(w_saved)) = (self.problem.wall.as_ref(), surfaces.wall) {
                if let Some(pen) = w_saved.penetration(q) {
                    if p[1] >= w.y_min && (p[0] - w.x).abs() <= 1e-3 * mine {
                        x[i][0] = w.x + pen * scale;
                    }
                }
            }
        }
        x
    }

    /// Takes the state of `saved`, another run's, possibly on another mesh of the same
    /// region (see the module's documentation), as this run's initial state; `surfaces`
    /// are that run's rigid surfaces. Only a solver
    /// that has not stepped yet, without frozen material, can start so; the saved state
    /// must have this material's number of state variables. Returns what it mapped; a
    /// saved state that does not fit is refused with the solver as it was.
    pub fn start_from(
        &mut self,
        saved: &Saved,
        surfaces: SavedSurfaces,
    ) -> Result<StartReport, SolveError> {
        let bad = |why: String| SolveError::Invalid(format!("start from a saved state: {why}"));
        if self.steps > 0 || self.frozen_count > 0 {
            return Err(bad("the run has already stepped".into()));
        }
        let nsv = self.problem.material.state0.len();
        if saved.state_variables != nsv {
            return Err(bad(format!(
                "it has {} state variables, this material {nsv}",
                saved.state_variables
            )));
        }
        let snn = saved.x.len();
        if saved.elems.is_empty()
            || snn != saved.nodes
            || saved.v.len() != snn
            || saved.elems.len() != saved.elements
        {
            return Err(bad("its arrays do not match its counts".into()));
        }
        for (k, e) in saved.elems.iter().enumerate() {
            let fits = e.n.iter().all(|&i| i < snn)
                && e.state.len() == nsv
                && (e.pts.is_empty() || (e.pts.len() == 4 && e.pts_state.len() == 4 * nsv))
                && e.mass_phys.is_finite()
                && e.mass_phys > 0.0;
            if !fits {
                return Err(bad(format!("its element {} does not fit", k + 1)));
            }
        }
        // The contact nodes first: each takes the penetration of the saved contact node
        // nearest to it into the surface it lies on, so that the mapped stress is held by
        // the penalty springs from the start (a mesh on the surface would let the stress
        // push its boundary in, a shock). The penalty force of a node is k times its
        // penetration and stands for the traction over its share of the surface, so the
        // penetration scales with that share (half the distance to its two nearest
        // neighbours on the surface).
        let moved = self.contact_penetrations(saved, surfaces);
        let old_xs: Vec<[[f64; 2]; 4]> = saved
            .elems
            .iter()
            .map(|e| e.n.map(|i| saved.x[i]))
            .collect();
        let old_centres: Vec<[f64; 2]> = old_xs.iter().map(|xs| at(xs, 0.0, 0.0)).collect();
        let find = |p: [f64; 2]| -> (usize, [f64; 2], bool) {
            for (k, xs) in old_xs.iter().enumerate() {
                if let Some(nat) = locate(xs, p) {
                    return (k, nat, true);
                }
            }
            // Outside: the nearest saved element, at its nearest quarter's centre.
            let d2 = |c: [f64; 2]| (c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2);
            let k = (0..old_centres.len())
                .min_by(|&a, &b| d2(old_centres[a]).total_cmp(&d2(old_centres[b])))
                .unwrap_or(0);
            let nat = (0..4)
                .min_by(|&a, &b| {
                    let pa = at(&old_xs[k], SUB_CENTRES[a][0], SUB_CENTRES[a][1]);
                    let pb = at(&old_xs[k], SUB_CENTRES[b][0], SUB_CENTRES[b][1]);
                    d2(pa).total_cmp(&d2(pb))
                })
                .map_or([0.0; 2], |g| SUB_CENTRES[g]);
            (k, nat, false)
        };
        let np = self.problem.params.element.points();
        let mut report = StartReport {
            located: 0,
            nearest: 0,
            nodes_nearest: 0,
            saved_mass: saved.elems.iter().map(|e| e.mass_phys).sum(),
            mass: 0.0,
            saved_time: saved.time,
        };
        let total_hg = self.problem.params.hourglass == crate::params::HourglassForm::PhysicalTotal;
        let mut elems = self.elems.clone();
        for e in elems.iter_mut() {
            let xs = e.n.map(|i| moved[i]);
            // The moved mesh is the elements' reference, as after a remap.
            let (b0, area) = crate::element::gradients(&xs);
            e.b0 = b0;
            e.area = area;
            for (g, pt) in e.pts.iter_mut().enumerate() {
                let (pb0, det) = crate::element::point_gradients(
                    &xs,
                    crate::element::GAUSS[g][0],
                    crate::element::GAUSS[g][1],
                );
                pt.b0 = pb0;
                pt.share = det / area;
            }
            let scale = e.mass / e.mass_phys;
            let centres: Vec<[f64; 2]> = if np == 1 {
                vec![[0.0, 0.0]]
            } else {
                SUB_CENTRES.to_vec()
            };
            let mut mp = 0.0;
            let mut masses = [0.0; 4];
            let mut modulus = 0.0f64;
            let mut measured = false;
            for (g, nat) in centres.iter().enumerate() {
                let p = at(&xs, nat[0], nat[1]);
                let (k, onat, inside) = find(p);
                if inside {
                    report.located += 1;
                } else {
                    report.nearest += 1;
                }
                let c = cell(&saved.elems[k], &old_xs[k], nsv, onat[0], onat[1]);
                // The new point's own share of the element (its Gauss weight's, as the
                // solver built it) at the saved density.
                let share = if np == 1 { 1.0 } else { e.pts[g].share };
                masses[g] = c.density * 4.0 * det_j(&xs, 0.0, 0.0) * share;
                mp += masses[g];
                modulus = modulus.max(c.modulus);
                measured |= c.measured;
                if np == 1 {
                    e.stress = c.stress;
                    e.global_stress = c.stress;
                    e.ener = c.ener;
                    e.state.copy_from_slice(c.state);
                    // The total form's keystone is the element's birth shape: it stays.
                    if !total_hg {
                        e.hg = c.hg.unwrap_or([0.0; 2]);
                    }
                } else {
                    let pt = &mut e.pts[g];
                    pt.stress = c.stress;
                    pt.ener = c.ener;
                    pt.f_old = None;
                    e.pts_state[g * nsv..(g + 1) * nsv].copy_from_slice(c.state);
                }
                if g == 0 {
                    e.field = c.field;
                    e.field_old = c.field_old;
                }
            }
            if !(mp.is_finite() && mp > 0.0) {
                return Err(bad("a mapped density is not positive".into()));
            }
            e.mass_phys = mp;
            e.mass = scale * mp;
            e.density0 = mp / e.area.max(f64::MIN_POSITIVE);
            e.modulus = modulus;
            e.measured = measured;
            e.f_old = None;
            if np > 1 {
                e.stress = [0.0; NCOMP];
                e.ener = [0.0; 2];
                e.state.iter_mut().for_each(|v| *v = 0.0);
                for g in 0..np {
                    let share = masses[g] / mp;
                    let pt = &mut e.pts[g];
                    pt.share = share;
                    for comp in 0..NCOMP {
                        e.stress[comp] += share * pt.stress[comp];
                    }
                    e.ener[0] += share * pt.ener[0];
                    e.ener[1] += share * pt.ener[1];
                    for v in 0..nsv {
                        e.state[v] += share * e.pts_state[g * nsv + v];
                    }
                }
                e.global_stress = e.stress;
            }
            report.mass += mp;
        }
        // Nodal velocities, interpolated in the saved element each node lies in.
        let mut v = self.v.clone();
        for (i, vi) in v.iter_mut().enumerate() {
            let p = moved[i];
            let located = old_xs
                .iter()
                .enumerate()
                .find_map(|(k, xs)| locate(xs, p).map(|nat| (k, nat)));
            let vel = match located {
                Some((k, nat)) => {
                    let w = shape(nat[0], nat[1]);
                    let mut s = [0.0; 2];
                    for (j, &n) in saved.elems[k].n.iter().enumerate() {
                        s[0] += w[j] * saved.v[n][0];
                        s[1] += w[j] * saved.v[n][1];
                    }
                    s
                }
                None => {
                    report.nodes_nearest += 1;
                    let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
                    let j = (0..snn)
                        .min_by(|&a, &b| d2(saved.x[a]).total_cmp(&d2(saved.x[b])))
                        .unwrap_or(0);
                    saved.v[j]
                }
            };
            for d in 0..2 {
                vi[d] = self.presc[i][d].unwrap_or(vel[d]);
            }
        }
        if elems
            .iter()
            .any(|e| e.stress.iter().any(|x| !x.is_finite()) || !e.mass.is_finite())
            || v.iter().flatten().any(|x| !x.is_finite())
        {
            return Err(bad(
                "its stresses, masses or velocities are not finite".into()
            ));
        }
        // Nothing failed: the mapped state is the solver's.
        self.elems = elems;
        self.v = v;
        self.x.copy_from_slice(&moved);
        self.x_old.copy_from_slice(&moved);
        self.mass.iter_mut().for_each(|m| *m = 0.0);
        self.mass_phys.iter_mut().for_each(|m| *m = 0.0);
        for e in &self.elems {
            for &i in &e.n {
                self.mass[i] += 0.25 * e.mass;
                self.mass_phys[i] += 0.25 * e.mass_phys;
            }
        }
        self.field_moved = true;
        self.dt = 0.0;
        self.element_pass(true)?;
        self.average();
        self.contact_pass();
        self.external_forces();
        self.dt0 = self.dt;
        self.element_updates = 0;
        self.energy = crate::energy::Energy::default();
        self.energy.kinetic = self.kinetic();
        self.energy.initial_kinetic = self.energy.kinetic;
        self.energy.penalty = self.pending.penalty;
        self.energy.initial_penalty = self.pending.penalty;
        self.f_prev = self.f.clone();
        Ok(report)
    }
}
