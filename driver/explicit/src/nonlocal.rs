//! Non-local averaging: one state variable of the material averaged over a radius, in the
//! current configuration, and handed back to the material as a field variable (the VUMAT's
//! `fieldOld` / `fieldNew`) for the next increment. The solver knows nothing of what the
//! variable means; the application names it ([`Averaging`]).
//!
//! The average at material point `i` is
//!
//! ```text
//! v̄_i = Σ_j w(|x_i - x_j|) V_j v_j / Σ_j w(|x_i - x_j|) V_j,   w(r) = (1 - r²/R²)² for r < R
//! ```
//!
//! over the active points `j` (the bell weight; `V_j` the area a point stands for at the end
//! of the increment, per unit depth), normalised by the weights present, so that a uniform
//! field stays uniform at walls and free surfaces. The neighbours are found through a grid
//! of cells at least `R` wide, rebuilt at every averaging from the current positions
//! (counting sort: no pair search). Each point's sum runs over its 3 x 3 cells in a fixed
//! order, by one thread, so the averages are the same bit for bit whatever the number of
//! threads.

use crate::elem::Elem;
use crate::element::{point_gradients, shape, GAUSS};
use crate::team::Team;

/// Which state variable is averaged into which field variable, over what radius, how often.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Averaging {
    /// The state variable averaged (0-based: STATEV(state + 1)).
    pub state: usize,
    /// The field variable it is passed as (0-based: fieldOld / fieldNew(:, field + 1)); the
    /// VUMAT is given `field + 1` field variables, the others zero.
    pub field: usize,
    /// The interaction radius R (m).
    pub radius: f64,
    /// Steps between two averagings (1: every step, but for one in [`STIFFNESS_PROBE`]);
    /// in between, the field is held. The solver measures the material's stiffness only on
    /// increments at a held field.
    pub interval: u64,
    /// Average element by element rather than point by point: each element of several
    /// integration points takes part as one point at its centroid, with its area and the
    /// area-weighted mean of its points' values, and every one of its points is given the
    /// average at its centroid. A coarser quadrature of the same integral (its error falls
    /// with `(h / R)²`), some `points²` times cheaper. No effect on one-point elements.
    pub per_element: bool,
}

/// With averaging every step, the averaging after every `STIFFNESS_PROBE`-th step is
/// skipped, so that the next increment runs at a held field and its stress change shows the
/// material's stiffness alone. The solver's stable step reads the stiffness from the stress
/// change an increment shows; an increment over which the field moved also shows the
/// material's response to the field (a point on its yield surface moves with the surface),
/// which no wave speed follows: measured on every step, the effective modulus of the
/// default mill reached the estimate's cap (10 times the first) and the run took 2.7 times
/// the steps. With `interval` 2 or more the field is held between averagings anyway.
pub const STIFFNESS_PROBE: u64 = 8;

/// Whether the averaging runs after step `step` (counted from 1) at `interval`.
pub(crate) fn averages_after(interval: u64, step: u64) -> bool {
    step.is_multiple_of(interval) && !(interval == 1 && step.is_multiple_of(STIFFNESS_PROBE))
}

/// Points per chunk of the parallel averaging pass.
const CHUNK: usize = 256;

/// Most cells in the grid; beyond, the cells are made wider than `R` (still correct).
const MAX_CELLS: usize = 1 << 22;

/// The averaging's buffers, kept between averagings (nothing is allocated once they have
/// grown to the mesh).
#[derive(Default)]
pub(crate) struct Averager {
    /// Position, area and value of each active point, element after element.
    pos: Vec<[f64; 2]>,
    area: Vec<f64>,
    value: Vec<f64>,
    /// The points sorted by cell (row after row of cells, in point order within a cell):
    /// x, y, area and area times value, so that the three cells of a row of neighbours are
    /// one contiguous run.
    sx: Vec<f64>,
    sy: Vec<f64>,
    sa: Vec<f64>,
    sv: Vec<f64>,
    /// The sorted points of cell c: `start[c]..start[c + 1]`.
    start: Vec<u32>,
    /// Each point's cell, and its place in the sorted arrays.
    cell: Vec<u32>,
    rank: Vec<u32>,
    fill: Vec<u32>,
    grid_dims: (usize, usize),
    /// The averages in sorted order, then point by point.
    sorted_out: Vec<f64>,
    out: Vec<f64>,
    chunks: Vec<()>,
    /// Seconds spent averaging.
    pub(crate) seconds: f64,
    /// Averagings done.
    pub(crate) count: u64,
}

/// A point's position and area at nodal coordinates `xn`: the centroid and the area for the
/// one-point element (`points == 1`), the Gauss point and its Jacobian otherwise.
fn point_at(xn: &[[f64; 2]; 4], points: usize, g: usize) -> ([f64; 2], f64) {
    if points == 1 {
        let c = [
            0.25 * (xn[0][0] + xn[1][0] + xn[2][0] + xn[3][0]),
            0.25 * (xn[0][1] + xn[1][1] + xn[2][1] + xn[3][1]),
        ];
        return (c, crate::element::gradients(xn).1);
    }
    let [xi, eta] = GAUSS[g];
    let n = shape(xi, eta);
    let p = [
        (0..4).map(|i| n[i] * xn[i][0]).sum::<f64>(),
        (0..4).map(|i| n[i] * xn[i][1]).sum::<f64>(),
    ];
    (p, point_gradients(xn, xi, eta).1)
}

impl Averager {
    /// Averages `a.state` over the active elements' points at nodal coordinates `x` and
    /// hands the result to each element: its last average becomes `field_old`, the new one
    /// `field`. `points` per element, `nsv` state variables per point.
    pub(crate) fn average(
        &mut self,
        a: &Averaging,
        elems: &mut [Elem],
        x: &[[f64; 2]],
        points: usize,
        nsv: usize,
        team: &mut Team,
    ) {
        let t0 = std::time::Instant::now();
        self.pos.clear();
        self.area.clear();
        self.value.clear();
        let sampled = if a.per_element { 1 } else { points };
        for e in elems.iter().filter(|e| !e.frozen) {
            let xn = e.n.map(|i| x[i]);
            if sampled < points {
                // The element as one point: its centroid, its area, its points' mean.
                let (mut area, mut av) = (0.0, 0.0);
                for g in 0..points {
                    let w = point_at(&xn, points, g).1.max(0.0);
                    area += w;
                    av += w * e.pts_state[g * nsv + a.state];
                }
                let v = if area > 0.0 {
                    av / area
                } else {
                    e.pts_state[a.state]
                };
                self.pos.push(point_at(&xn, 1, 0).0);
                self.area.push(area);
                self.value.push(v);
                continue;
            }
            for g in 0..points {
                let (p, area) = point_at(&xn, points, g);
                let v = if points == 1 {
                    e.state[a.state]
                } else {
                    e.pts_state[g * nsv + a.state]
                };
                self.pos.push(p);
                // An inverted point weighs nothing (the element pass stops the run anyway).
                self.area.push(area.max(0.0));
                self.value.push(v);
            }
        }
        let n = self.pos.len();
        self.out.clear();
        self.out.resize(n, 0.0);
        if n > 0 {
            self.grid(a.radius);
            self.averages(a.radius, team);
        }
        // Hand back, in the order gathered.
        let mut k = 0;
        for e in elems.iter_mut().filter(|e| !e.frozen) {
            for g in 0..points {
                e.field_old[g] = e.field[g];
                e.field[g] = self.out[k];
                if sampled == points {
                    k += 1;
                }
            }
            if sampled < points {
                k += 1;
            }
        }
        self.count += 1;
        self.seconds += t0.elapsed().as_secs_f64();
    }

    /// Cell size, grid origin and dimensions, and the points sorted into cells.
    fn grid(&mut self, radius: f64) {
        let (lo, hi) = self.pos.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        let mut h = radius;
        let dims = |h: f64| {
            (
                ((hi[0] - lo[0]) / h).floor() as usize + 1,
                ((hi[1] - lo[1]) / h).floor() as usize + 1,
            )
        };
        while dims(h).0.saturating_mul(dims(h).1) > MAX_CELLS {
            h *= 2.0;
        }
        let (nx, ny) = dims(h);
        let n = self.pos.len();
        self.start.clear();
        self.start.resize(nx * ny + 1, 0);
        self.cell.clear();
        for p in &self.pos {
            let cx = (((p[0] - lo[0]) / h) as usize).min(nx - 1);
            let cy = (((p[1] - lo[1]) / h) as usize).min(ny - 1);
            let c = (cy * nx + cx) as u32;
            self.cell.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..nx * ny {
            self.start[c + 1] += self.start[c];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..nx * ny]);
        self.rank.clear();
        self.rank.resize(n, 0);
        for v in [&mut self.sx, &mut self.sy, &mut self.sa, &mut self.sv] {
            v.clear();
            v.resize(n, 0.0);
        }
        for (i, &c) in self.cell.iter().enumerate() {
            let r = self.fill[c as usize] as usize;
            self.fill[c as usize] += 1;
            self.rank[i] = r as u32;
            self.sx[r] = self.pos[i][0];
            self.sy[r] = self.pos[i][1];
            self.sa[r] = self.area[i];
            self.sv[r] = self.area[i] * self.value[i];
        }
        self.grid_dims = (nx, ny);
    }

    /// Every point's average, in parallel over chunks of the sorted points (neighbours in a
    /// chunk share their rows of cells, which stay in cache).
    fn averages(&mut self, radius: f64, team: &mut Team) {
        let (nx, ny) = self.grid_dims;
        let ir2 = 1.0 / (radius * radius);
        let n = self.pos.len();
        self.sorted_out.clear();
        self.sorted_out.resize(n, 0.0);
        let (sx, sy, sa, sv, start) = (&self.sx, &self.sy, &self.sa, &self.sv, &self.start);
        // The sorted points' cells, from the cell starts.
        let cell_of = |r: usize| start.partition_point(|&s| s as usize <= r) - 1;
        let chunks = n.div_ceil(CHUNK);
        self.chunks.resize(chunks, ());
        let mut unit = vec![(); chunks]; // zero-sized: no allocation
        team.for_chunks(
            &mut self.sorted_out,
            CHUNK,
            &mut self.chunks,
            &mut unit,
            |first, out, _, _| {
                let mut c = cell_of(first);
                for (k, o) in out.iter_mut().enumerate() {
                    let i = first + k;
                    while start[c + 1] as usize <= i {
                        c += 1;
                    }
                    let (px, py) = (sx[i], sy[i]);
                    let (cx, cy) = (c % nx, c / nx);
                    let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
                    let (mut num, mut den) = (0.0, 0.0);
                    for gy in cy.saturating_sub(1)..(cy + 2).min(ny) {
                        // The row's three cells are one run of the sorted points.
                        let run = start[gy * nx + x0] as usize..start[gy * nx + x1 + 1] as usize;
                        let (rn, rd) = row_sums(
                            &sx[run.clone()],
                            &sy[run.clone()],
                            &sa[run.clone()],
                            &sv[run],
                            px,
                            py,
                            ir2,
                        );
                        num += rn;
                        den += rd;
                    }
                    // The point itself weighs its area: den > 0 unless every area is 0.
                    *o = if den > 0.0 { num / den } else { f64::NAN };
                }
            },
        );
        for i in 0..n {
            let r = self.rank[i] as usize;
            let v = self.sorted_out[r];
            self.out[i] = if v.is_nan() { self.value[i] } else { v };
        }
    }
}

/// The bell-weighted sums `(Σ w a v, Σ w a)` of a run of points about `(px, py)`:
/// branch-free, in four interleaved partial sums (which the compiler keeps in vector
/// registers), added in a fixed order.
#[inline(always)]
fn row_sums(x: &[f64], y: &[f64], a: &[f64], av: &[f64], px: f64, py: f64, ir2: f64) -> (f64, f64) {
    let n = x.len().min(y.len()).min(a.len()).min(av.len());
    let (mut num, mut den) = ([0.0f64; 4], [0.0f64; 4]);
    let weight = |j: usize| {
        let (dx, dy) = (x[j] - px, y[j] - py);
        let t = (1.0 - (dx * dx + dy * dy) * ir2).max(0.0);
        t * t
    };
    let mut j = 0;
    while j + 4 <= n {
        for l in 0..4 {
            let w = weight(j + l);
            num[l] += w * av[j + l];
            den[l] += w * a[j + l];
        }
        j += 4;
    }
    for l in 0..n - j {
        let w = weight(j + l);
        num[l] += w * av[j + l];
        den[l] += w * a[j + l];
    }
    (
        (num[0] + num[1]) + (num[2] + num[3]),
        (den[0] + den[1]) + (den[2] + den[3]),
    )
}
