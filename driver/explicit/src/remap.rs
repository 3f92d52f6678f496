//! The ALE remap, knowing no material: cell quantities carried from one quadrilateral mesh
//! to another of the same connectivity (the Lagrangian mesh after a step, and the mesh the
//! nodes are moved back to), by the volumes the cells' faces sweep as they move (Benson
//! 1992, CMAME 99, the operator-split ALE of hydrocodes).
//!
//! Each face's swept volume `dV` (positive into the cell on its left) carries the
//! upwind cell's material: a mass `rho dV` and, with it, every quantity per unit mass
//! (stress, state variables, specific energies, momentum per mass). The upwind value is
//! the cell's linear reconstruction at the swept region's centroid, its least-squares
//! gradient limited by Barth and Jespersen so that the reconstruction stays in the range of
//! the cell and its face neighbours (second order in smooth fields). A cell whose remapped
//! value would leave that range anyway takes the donor-cell (first-order) fluxes on its
//! faces, on both sides of each face, which keeps the remap monotone and conservative
//! (flux-corrected transport in its simplest form, Boris & Book; Zalesak 1979): mass and
//! every mass-weighted quantity are conserved to rounding, through walls nothing passes,
//! and through open faces what passes is counted ([`Tally`]).
//!
//! Faces on the boundary are walls (nothing passes: a node sliding along a wall sweeps no
//! material), an inflow (what enters has the inflow values, or the cell's own where the
//! inflow gives none) or an outflow (what leaves has the cell's values; what enters, the
//! cell's own).

// Index loops over components and cells read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::collections::HashMap;

/// What lies across a cell's face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// Another cell.
    Cell(usize),
    /// A wall: no material passes.
    Wall,
    /// An inflow boundary.
    Inflow,
    /// An outflow boundary.
    Outflow,
}

/// The cells of a mesh of quadrilaterals, by their corner points (counter-clockwise), and
/// what lies across each face (face `k` runs from corner `k` to corner `k + 1`).
#[derive(Debug, Clone)]
pub struct Cells {
    corners: Vec<[usize; 4]>,
    faces: Vec<[Face; 4]>,
}

impl Cells {
    /// The cells with corners `corners` (indices into the point arrays of
    /// [`Remapper::remap`]); a face two cells share is interior, every other face is what
    /// `boundary(a, b)` says of its corner points `a -> b`.
    pub fn new(corners: Vec<[usize; 4]>, boundary: impl Fn(usize, usize) -> Face) -> Cells {
        let mut by_edge: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
        let mut faces = vec![[Face::Wall; 4]; corners.len()];
        for (c, q) in corners.iter().enumerate() {
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                let key = (a.min(b), a.max(b));
                if let Some((c2, k2)) = by_edge.remove(&key) {
                    faces[c][k] = Face::Cell(c2);
                    faces[c2][k2] = Face::Cell(c);
                } else {
                    by_edge.insert(key, (c, k));
                }
            }
        }
        for (&_, &(c, k)) in by_edge.iter() {
            let q = corners[c];
            faces[c][k] = boundary(q[k], q[(k + 1) % 4]);
        }
        Cells { corners, faces }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// What lies across each face of cell `c`.
    pub fn faces(&self, c: usize) -> [Face; 4] {
        self.faces[c]
    }

    /// The corner points of cell `c`.
    pub fn corners(&self, c: usize) -> [usize; 4] {
        self.corners[c]
    }
}

/// The values material entering through an inflow face has: its density (kg/m³) and each
/// quantity per unit mass; `None` takes the cell's own.
#[derive(Debug, Clone, Default)]
pub struct Inflow {
    /// Density (kg/m³).
    pub density: Option<f64>,
    /// Each quantity (as many as the remap's).
    pub values: Vec<Option<f64>>,
}

/// What passed the open boundaries in a remap: mass (kg/m) and mass times each quantity.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tally {
    /// Mass in through inflow faces, net (kg/m).
    pub mass_in: f64,
    /// Mass out through outflow faces, net (kg/m).
    pub mass_out: f64,
    /// Mass × quantity in, per quantity.
    pub values_in: Vec<f64>,
    /// Mass × quantity out, per quantity.
    pub values_out: Vec<f64>,
}

impl Tally {
    fn add(&mut self, inflow: bool, m: f64, q: &[f64]) {
        let (mass, values) = if inflow {
            (&mut self.mass_in, &mut self.values_in)
        } else {
            (&mut self.mass_out, &mut self.values_out)
        };
        *mass += m;
        if values.len() < q.len() {
            values.resize(q.len(), 0.0);
        }
        for (v, &qi) in values.iter_mut().zip(q) {
            *v += m * qi;
        }
    }
}

/// How one remap went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Report {
    /// Cells whose faces fell back to donor-cell fluxes to stay in range.
    pub limited_cells: usize,
    /// The largest swept mass out of a cell over its mass (-): a remap's Courant number,
    /// which must stay under 1.
    pub courant: f64,
}

/// Why a remap could not be done.
#[derive(Debug, Clone, PartialEq)]
pub enum RemapError {
    /// A cell would lose more than its mass (the mesh moved too far for one remap).
    Courant {
        /// The cell.
        cell: usize,
        /// Its Courant number.
        courant: f64,
    },
    /// A cell has no positive area on the old or the new mesh.
    Degenerate {
        /// The cell.
        cell: usize,
    },
}

/// Orders of the remap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Donor cell: the upwind cell's mean.
    First,
    /// Limited linear reconstruction (the default).
    Second,
}

fn area_centroid(p: [[f64; 2]; 4]) -> (f64, [f64; 2]) {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for k in 0..4 {
        let (p0, p1) = (p[k], p[(k + 1) % 4]);
        let cr = p0[0] * p1[1] - p1[0] * p0[1];
        a += cr;
        cx += (p0[0] + p1[0]) * cr;
        cy += (p0[1] + p1[1]) * cr;
    }
    a *= 0.5;
    if a.abs() > 0.0 {
        (a, [cx / (6.0 * a), cy / (6.0 * a)])
    } else {
        (
            a,
            [
                0.25 * (p[0][0] + p[1][0] + p[2][0] + p[3][0]),
                0.25 * (p[0][1] + p[1][1] + p[2][1] + p[3][1]),
            ],
        )
    }
}

/// One face's flux: the swept volume (into `left`), the centroid of the swept region, the
/// cells on each side.
#[derive(Debug, Clone)]
struct Flux {
    left: usize,
    right: Face,
    dv: f64,
    at: [f64; 2],
}

/// Scratch of a remap, kept between remaps so that nothing is allocated after the first.
#[derive(Debug, Default, Clone)]
pub struct Remapper {
    area: Vec<f64>,
    centre: Vec<[f64; 2]>,
    rho: Vec<f64>,
    grad: Vec<[f64; 2]>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    low: Vec<bool>,
    new_mass: Vec<f64>,
    new_mq: Vec<f64>,
    fluxes: Vec<Flux>,
    courant_out: Vec<f64>,
    face_low: Vec<bool>,
    face_q: Vec<f64>,
    face_m: Vec<f64>,
}

impl Remapper {
    /// Remaps the cells' masses `mass` (kg/m) and quantities `q` (per unit mass, `nq` per
    /// cell, cell after cell) from the corner points `old` to `new`; what passes the open
    /// faces is added to `tally`. Conservative: the sum of the masses and of mass × each
    /// quantity changes by what the tally counts, to rounding. On an error nothing is
    /// changed but the scratch.
    ///
    /// # Panics
    /// If `mass` does not hold one value per cell, or `q` not `nq` per cell.
    #[allow(clippy::too_many_arguments)]
    pub fn remap(
        &mut self,
        cells: &Cells,
        old: &[[f64; 2]],
        new: &[[f64; 2]],
        mass: &mut [f64],
        q: &mut [f64],
        nq: usize,
        inflow: &Inflow,
        order: Order,
        tally: &mut Tally,
    ) -> Result<Report, RemapError> {
        let n = cells.len();
        assert_eq!(mass.len(), n);
        assert_eq!(q.len(), n * nq);
        let nv = nq + 1; // density, then the quantities
        self.area.clear();
        self.centre.clear();
        self.rho.clear();
        for c in 0..n {
            let (a, x) = area_centroid(cells.corners[c].map(|i| old[i]));
            let (a1, _) = area_centroid(cells.corners[c].map(|i| new[i]));
            if !(a > 0.0 && a1 > 0.0 && mass[c] > 0.0) {
                return Err(RemapError::Degenerate { cell: c });
            }
            self.area.push(a);
            self.centre.push(x);
            self.rho.push(mass[c] / a);
        }
        // The value v of cell c: 0 the density, 1.. the quantities.
        let value = |rho: &[f64], q: &[f64], c: usize, v: usize| {
            if v == 0 {
                rho[c]
            } else {
                q[c * nq + v - 1]
            }
        };
        // Limited least-squares gradients, and each cell's range over its neighbours.
        self.grad.clear();
        self.grad.resize(n * nv, [0.0; 2]);
        self.lo.clear();
        self.hi.clear();
        self.lo.resize(n * nv, 0.0);
        self.hi.resize(n * nv, 0.0);
        for c in 0..n {
            let xc = self.centre[c];
            let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
            for f in cells.faces[c] {
                if let Face::Cell(o) = f {
                    let d = [self.centre[o][0] - xc[0], self.centre[o][1] - xc[1]];
                    sxx += d[0] * d[0];
                    sxy += d[0] * d[1];
                    syy += d[1] * d[1];
                }
            }
            let det = sxx * syy - sxy * sxy;
            let well = det > 1e-12 * (sxx + syy).powi(2);
            for v in 0..nv {
                let u = value(&self.rho, q, c, v);
                let (mut lo, mut hi) = (u, u);
                let (mut bx, mut by) = (0.0, 0.0);
                for f in cells.faces[c] {
                    if let Face::Cell(o) = f {
                        let w = value(&self.rho, q, o, v);
                        lo = lo.min(w);
                        hi = hi.max(w);
                        let d = [self.centre[o][0] - xc[0], self.centre[o][1] - xc[1]];
                        bx += d[0] * (w - u);
                        by += d[1] * (w - u);
                    }
                }
                self.lo[c * nv + v] = lo;
                self.hi[c * nv + v] = hi;
                if order == Order::First || !well {
                    continue;
                }
                let g = [(syy * bx - sxy * by) / det, (sxx * by - sxy * bx) / det];
                // Barth–Jespersen: the reconstruction at the corners stays in range.
                let mut phi: f64 = 1.0;
                for &p in &cells.corners[c] {
                    let dq = g[0] * (old[p][0] - xc[0]) + g[1] * (old[p][1] - xc[1]);
                    if dq > 0.0 {
                        phi = phi.min((hi - u) / dq);
                    } else if dq < 0.0 {
                        phi = phi.min((lo - u) / dq);
                    }
                }
                let phi = phi.clamp(0.0, 1.0);
                self.grad[c * nv + v] = [phi * g[0], phi * g[1]];
            }
        }
        // The faces' swept volumes, each interior face once.
        let mut fluxes = std::mem::take(&mut self.fluxes);
        fluxes.clear();
        for c in 0..n {
            for k in 0..4 {
                let right = cells.faces[c][k];
                if let Face::Cell(o) = right {
                    if o < c {
                        continue;
                    }
                }
                if right == Face::Wall {
                    continue;
                }
                let q4 = cells.corners[c];
                let (a, b) = (q4[k], q4[(k + 1) % 4]);
                // The region a0 b0 b1 a1: clockwise (negative area) when the face moves out
                // of the cell, so that the cell gains what it sweeps.
                let sw = [old[a], old[b], new[b], new[a]];
                let (sa, _) = area_centroid(sw);
                let at = [
                    0.25 * (sw[0][0] + sw[1][0] + sw[2][0] + sw[3][0]),
                    0.25 * (sw[0][1] + sw[1][1] + sw[2][1] + sw[3][1]),
                ];
                fluxes.push(Flux {
                    left: c,
                    right,
                    dv: -sa,
                    at,
                });
            }
        }
        // Face values, high and low order: [mass, mass × quantities] per face.
        let nf = fluxes.len();
        self.face_m.clear();
        self.face_m.resize(2 * nf, 0.0);
        self.face_q.clear();
        self.face_q.resize(2 * nf * nq, 0.0);
        let mut courant_out = std::mem::take(&mut self.courant_out);
        courant_out.clear();
        courant_out.resize(n, 0.0);
        for (i, fl) in fluxes.iter().enumerate() {
            let into_left = fl.dv > 0.0;
            // The upwind cell, or the boundary's values.
            let donor = match (into_left, fl.right) {
                (false, _) => Some(fl.left),
                (true, Face::Cell(o)) => Some(o),
                (true, _) => None,
            };
            for ord in 0..2 {
                let (m, qf) = (
                    &mut self.face_m[2 * i + ord],
                    &mut self.face_q[(2 * i + ord) * nq..(2 * i + ord + 1) * nq],
                );
                let dv = fl.dv.abs();
                match donor {
                    Some(d) => {
                        let dx = [fl.at[0] - self.centre[d][0], fl.at[1] - self.centre[d][1]];
                        let rec = |v: usize| {
                            let u = value(&self.rho, q, d, v);
                            if ord == 1 {
                                u
                            } else {
                                let g = self.grad[d * nv + v];
                                u + g[0] * dx[0] + g[1] * dx[1]
                            }
                        };
                        *m = rec(0).max(0.0) * dv;
                        for v in 0..nq {
                            qf[v] = rec(v + 1);
                        }
                    }
                    None => {
                        // Entering through an open face: the inflow's values, or the cell's.
                        let c = fl.left;
                        let rho = match (fl.right, inflow.density) {
                            (Face::Inflow, Some(r)) => r,
                            _ => self.rho[c],
                        };
                        *m = rho * dv;
                        for v in 0..nq {
                            qf[v] = match (fl.right, inflow.values.get(v).copied().flatten()) {
                                (Face::Inflow, Some(x)) => x,
                                _ => q[c * nq + v],
                            };
                        }
                    }
                }
            }
            if let Some(d) = donor {
                courant_out[d] += self.face_m[2 * i + 1] / mass[d];
            }
        }
        let mut report = Report::default();
        for &cfl in courant_out.iter() {
            report.courant = report.courant.max(cfl);
        }
        if let Some(c) = courant_out
            .iter()
            .position(|&cfl| cfl.is_nan() || cfl >= 1.0)
        {
            let courant = courant_out[c];
            self.fluxes = fluxes;
            self.courant_out = courant_out;
            return Err(RemapError::Courant { cell: c, courant });
        }
        // High order, then donor cell on the faces of any cell that leaves its range.
        self.low.clear();
        self.low.resize(n, order == Order::First);
        let mut face_low = std::mem::take(&mut self.face_low);
        face_low.clear();
        face_low.resize(nf, false);
        for _round in 0..4 {
            for (i, fl) in fluxes.iter().enumerate() {
                let r = match fl.right {
                    Face::Cell(o) => self.low[o],
                    _ => false,
                };
                face_low[i] = self.low[fl.left] || r;
            }
            self.new_mass.clear();
            self.new_mass.extend_from_slice(mass);
            self.new_mq.clear();
            for c in 0..n {
                let m = mass[c];
                self.new_mq
                    .extend(q[c * nq..(c + 1) * nq].iter().map(|&v| m * v));
            }
            for (i, fl) in fluxes.iter().enumerate() {
                let ord = face_low[i] as usize;
                let m = self.face_m[2 * i + ord];
                let s = if fl.dv > 0.0 { 1.0 } else { -1.0 };
                let qf = &self.face_q[(2 * i + ord) * nq..(2 * i + ord + 1) * nq];
                self.new_mass[fl.left] += s * m;
                for v in 0..nq {
                    self.new_mq[fl.left * nq + v] += s * m * qf[v];
                }
                if let Face::Cell(o) = fl.right {
                    self.new_mass[o] -= s * m;
                    for v in 0..nq {
                        self.new_mq[o * nq + v] -= s * m * qf[v];
                    }
                }
            }
            let mut again = false;
            for c in 0..n {
                if self.low[c] {
                    continue;
                }
                let m = self.new_mass[c];
                // Open faces bring in values of their own: those cells are not checked.
                let open = cells.faces[c]
                    .iter()
                    .any(|f| matches!(f, Face::Inflow | Face::Outflow));
                let out = m <= 0.0
                    || (!open
                        && (0..nq).any(|v| {
                            let x = self.new_mq[c * nq + v] / m;
                            let (lo, hi) = (self.lo[c * nv + v + 1], self.hi[c * nv + v + 1]);
                            let tol = 1e-12 * (hi.abs().max(lo.abs()));
                            x < lo - tol || x > hi + tol
                        }));
                if out {
                    self.low[c] = true;
                    again = true;
                    // The neighbours share its faces: their sums are redone with them.
                }
            }
            if !again {
                break;
            }
        }
        report.limited_cells = if order == Order::First {
            0
        } else {
            self.low.iter().filter(|&&l| l).count()
        };
        let bad = (0..n).find(|&c| self.new_mass[c].is_nan() || self.new_mass[c] <= 0.0);
        let result = match bad {
            Some(c) => Err(RemapError::Courant {
                cell: c,
                courant: courant_out[c],
            }),
            None => {
                // The open faces' passage, with the fluxes used.
                for (i, fl) in fluxes.iter().enumerate() {
                    let ord = face_low[i] as usize;
                    let m = self.face_m[2 * i + ord];
                    let qf = &self.face_q[(2 * i + ord) * nq..(2 * i + ord + 1) * nq];
                    let entering = fl.dv > 0.0;
                    match (fl.right, entering) {
                        (Face::Inflow, true) => tally.add(true, m, qf),
                        (Face::Inflow, false) => tally.add(true, -m, qf),
                        (Face::Outflow, false) => tally.add(false, m, qf),
                        (Face::Outflow, true) => tally.add(false, -m, qf),
                        _ => {}
                    }
                }
                for c in 0..n {
                    let m = self.new_mass[c];
                    mass[c] = m;
                    for v in 0..nq {
                        q[c * nq + v] = self.new_mq[c * nq + v] / m;
                    }
                }
                Ok(report)
            }
        };
        self.fluxes = fluxes;
        self.courant_out = courant_out;
        self.face_low = face_low;
        result
    }
}
