//! The ALE window of a mill scene (`mill.frame = "window"`): a mapped mesh of the channel
//! between the symmetry line and the hopper wall or roller, fixed in the mill's frame, its
//! rows of one height or graded (fine at and below the gap line, coarser above), its columns
//! optionally finer towards the roller, and where each ALE step puts its nodes back: every
//! row at its height, the symmetry line's nodes on it, the outer nodes along the boundary
//! so that the area it encloses stays (see [`Window::relocate`]), the interior nodes at
//! their fractions of the width between.

use super::scene::MillScene;
use explicit_fe::Mesh;

/// The window's mesh and its relocation.
#[derive(Debug, Clone)]
pub struct Window {
    nx: usize,
    ny: usize,
    /// Fractions of the channel's half-width at the nodes across, 0 to 1.
    xi: Vec<f64>,
    /// Heights of the node rows (m), bottom (outflow) to top (inflow).
    y: Vec<f64>,
    radius: f64,
    gap: f64,
    half_width: f64,
}

impl Window {
    /// The window of `scene`.
    pub fn of(scene: &MillScene) -> Window {
        let w = &scene.window;
        Window {
            nx: w.across,
            ny: w.rows,
            xi: column_fractions(w.across, w.column_grading),
            y: centre_on(
                row_heights(w.rows, w.bottom, scene.wall_bottom() + w.top, w.row_grading),
                scene.wall_bottom(),
            ),
            radius: scene.mill.radius,
            gap: scene.mill.gap,
            half_width: scene.feed.half_width,
        }
    }

    /// Half-width of the channel at height `y` (m): the hopper wall or the roller.
    fn channel(&self, y: f64) -> f64 {
        let r = self.radius;
        let roller = if y.abs() < r {
            0.5 * self.gap + r - (r * r - y * y).sqrt()
        } else {
            f64::INFINITY
        };
        roller.min(self.half_width)
    }

    fn node(&self, i: usize, j: usize) -> usize {
        j * (self.nx + 1) + i
    }

    /// The mesh in its place (node (i, j) is `j (nx + 1) + i`, row 0 at the outflow).
    pub fn mesh(&self) -> Mesh {
        let mut m = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, self.nx, self.ny);
        for j in 0..=self.ny {
            let (y, w) = (self.y[j], self.channel(self.y[j]));
            for i in 0..=self.nx {
                m.nodes[j * (self.nx + 1) + i] = [self.xi[i] * w, y];
            }
        }
        m
    }

    /// The inflow (top) edges, left to right.
    pub fn inflow_edges(&self) -> Vec<(usize, usize)> {
        (0..self.nx)
            .map(|i| (self.node(i, self.ny), self.node(i + 1, self.ny)))
            .collect()
    }

    /// The outflow (bottom) edges, left to right.
    pub fn outflow_edges(&self) -> Vec<(usize, usize)> {
        (0..self.nx)
            .map(|i| (self.node(i, 0), self.node(i + 1, 0)))
            .collect()
    }

    /// Where the nodes go from `x` (see the module's documentation). An outer node goes back
    /// to its row's height along the line through it parallel to the chord of its two
    /// neighbours on the boundary (its own segment at the ends): the area the boundary
    /// encloses stays what it was, so the remap (which lets nothing through a wall) keeps
    /// the boundary elements' density. A node sliding along the true wall instead (its own
    /// offset from the roller or the hopper wall kept) gains or trims, at every remap, the
    /// corner its Lagrangian travel cut off: where the hopper wall meets the roller that
    /// was a fifth of the outer column's throughput, its density off by 25 %, and the
    /// figures hung on whether a node row lay at the wall's foot. The contact puts the
    /// boundary back onto the surfaces in the Lagrangian steps between.
    pub fn relocate(&self, x: &[[f64; 2]], target: &mut [[f64; 2]]) {
        let outer = |k: usize| x[self.node(self.nx, k)];
        for j in 0..=self.ny {
            let yj = self.y[j];
            let (a, b) = (outer(j.saturating_sub(1)), outer((j + 1).min(self.ny)));
            let p = outer(j);
            let slope = if b[1] != a[1] {
                (b[0] - a[0]) / (b[1] - a[1])
            } else {
                0.0
            };
            let width = (p[0] + (yj - p[1]) * slope).max(1e-3 * self.channel(yj));
            for i in 0..=self.nx {
                target[self.node(i, j)] = [self.xi[i] * width, yj];
            }
        }
    }

    /// Heights of the node rows (m).
    pub fn heights(&self) -> &[f64] {
        &self.y
    }
}

/// The node heights `y` (gap line at 0) moved smoothly (a hat over the rows above the gap
/// line, its peak at the row that holds `corner`) so that `corner` lies in the middle of a
/// row: a node near the corner where the hopper wall meets the roller would pass it between
/// two remaps, and a boundary that bends at a node it cannot follow (the chord of its
/// neighbours cuts or fills the corner by the node's travel at every remap). Heights
/// outside the rows above the gap line, or a corner outside them, are left as they are.
fn centre_on(mut y: Vec<f64>, corner: f64) -> Vec<f64> {
    let top = y[y.len() - 1];
    for _ in 0..4 {
        let Some(k) = y.windows(2).position(|p| p[0] <= corner && corner < p[1]) else {
            return y;
        };
        let (lo, hi) = (y[k], y[k + 1]);
        if lo < 0.0 || hi >= top {
            return y;
        }
        let m = 0.5 * (lo + hi);
        let shift = corner - m;
        for v in y.iter_mut().filter(|v| **v > 0.0 && **v < top) {
            let hat = if *v <= m {
                *v / m
            } else {
                (top - *v) / (top - m)
            };
            *v += shift * hat;
        }
    }
    y
}

/// Node fractions across: `n` columns whose widths shrink geometrically towards the roller,
/// the first `grading` times the last.
fn column_fractions(n: usize, grading: f64) -> Vec<f64> {
    let r = if n > 1 {
        grading.powf(-1.0 / (n - 1) as f64)
    } else {
        1.0
    };
    let widths: Vec<f64> = (0..n).map(|k| r.powi(k as i32)).collect();
    let total: f64 = widths.iter().sum();
    let mut xi = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    xi.push(0.0);
    for w in &widths {
        acc += w / total;
        xi.push(acc);
    }
    xi[n] = 1.0;
    xi
}

/// Node heights of `rows` rows from `-bottom` to `top` (m): uniform rows below the gap line,
/// geometrically growing ones above it, the top row `grading` times the gap line's.
fn row_heights(rows: usize, bottom: f64, top: f64, grading: f64) -> Vec<f64> {
    // The rows' height at the gap line, found by fixed-point iteration with the split of the
    // rows below and above it.
    let mut h0 = (top + bottom) / rows as f64;
    let (mut nb, mut na) = (1, rows - 1);
    for _ in 0..50 {
        nb = ((bottom / h0).round() as usize).clamp(1, rows - 1);
        na = rows - nb;
        let q = if na > 1 {
            grading.powf(1.0 / (na - 1) as f64)
        } else {
            1.0
        };
        let sum = if (q - 1.0).abs() < 1e-12 {
            na as f64
        } else {
            (q.powi(na as i32) - 1.0) / (q - 1.0)
        };
        h0 = top / sum;
    }
    let q = if na > 1 {
        grading.powf(1.0 / (na - 1) as f64)
    } else {
        1.0
    };
    let mut y = Vec::with_capacity(rows + 1);
    for k in 0..=nb {
        y.push(-bottom + bottom * k as f64 / nb as f64);
    }
    let mut acc = 0.0;
    for k in 0..na {
        acc += h0 * q.powi(k as i32);
        y.push(acc);
    }
    y[rows] = top;
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_columns_are_graded_and_span_the_window() {
        let y = row_heights(80, 3e-3, 10e-3, 4.0);
        assert_eq!(y.len(), 81);
        assert_eq!((y[0], y[80]), (-3e-3, 10e-3));
        assert!(y.windows(2).all(|w| w[1] > w[0]));
        assert!(y.contains(&0.0));
        let h: Vec<f64> = y.windows(2).map(|w| w[1] - w[0]).collect();
        let h0 = h[y.iter().position(|&v| v == 0.0).unwrap()];
        // Below and at the gap line the rows are of one height; the top one 4 times that
        // (to the rounding of the rows below).
        assert!((h[79] / h0 - 4.0).abs() < 0.05, "{}", h[79] / h0);
        assert!((h[0] / h0 - 1.0).abs() < 0.1, "{}", h[0] / h0);
        let xi = column_fractions(9, 3.0);
        assert_eq!((xi[0], xi[9]), (0.0, 1.0));
        let first = xi[1] - xi[0];
        let last = xi[9] - xi[8];
        assert!((first / last - 3.0).abs() < 1e-12);
        assert_eq!(column_fractions(4, 1.0)[2], 0.5);
        // The corner in the middle of its row, the rows still growing.
        for rows in [36, 80, 81, 120] {
            let y = centre_on(row_heights(rows, 3e-3, 16.1e-3, 4.0), 14.1e-3);
            let k = y.windows(2).position(|p| p[0] <= 14.1e-3 && 14.1e-3 < p[1]);
            let k = k.unwrap();
            let mid = 0.5 * (y[k] + y[k + 1]);
            assert!(
                (mid - 14.1e-3).abs() < 0.02 * (y[k + 1] - y[k]),
                "{rows} rows"
            );
            assert!(y.windows(2).all(|w| w[1] > w[0]));
            assert!(y.contains(&0.0) && y[rows] == 16.1e-3);
        }
    }

    /// The mesh's area (shoelace over the elements).
    fn area(m: &Mesh, x: &[[f64; 2]]) -> f64 {
        m.elements
            .iter()
            .map(|e| {
                (0..4)
                    .map(|k| {
                        let (a, b) = (x[e[k]], x[e[(k + 1) % 4]]);
                        0.5 * (a[0] * b[1] - b[0] * a[1])
                    })
                    .sum::<f64>()
            })
            .sum()
    }

    #[test]
    fn relocation_keeps_the_area_the_boundary_encloses() {
        // Every node carried down the channel by d, the outer ones along the roller and the
        // hopper wall (around the corner where they meet), as material flowing along them
        // carries a Lagrangian mesh between two remaps.
        let scene = MillScene::builtin_default();
        let mut w = Window::of(&scene);
        // Rows not centred on the corner: on 80 rows a node lies 7 um below it, and passes
        // it in the travel d.
        let foot = scene.wall_bottom();
        w.y = row_heights(80, scene.window.bottom, foot + scene.window.top, 4.0);
        w.ny = 80;
        let d = 10e-6;
        assert!(w.y.iter().any(|&y| y < foot && y > foot - d));
        let m = w.mesh();
        let moved: Vec<[f64; 2]> = m
            .nodes
            .iter()
            .map(|&[x, y]| {
                let f = x / w.channel(y);
                [f * w.channel(y - d), y - d]
            })
            .collect();
        let mut target = moved.clone();
        w.relocate(&moved, &mut target);
        // Back at the rows' heights.
        for (t, p) in target.iter().zip(&m.nodes) {
            assert_eq!(t[1], p[1]);
        }
        // What the corner costs a node that slides along the true walls: the triangle of
        // its travel and its segment, opened by the angle between the wall and the roller.
        let slope = foot / (scene.mill.radius.powi(2) - foot * foot).sqrt();
        let h = w.y.windows(2).map(|p| p[1] - p[0]).fold(0.0, f64::max);
        let corner = 0.5 * d * h * slope.atan().sin();
        // What passed the open edges: the strips the top and the bottom row swept.
        let (top, bottom) = (w.y[w.ny], w.y[0]);
        let open = d * (w.channel(top - 0.5 * d) - w.channel(bottom - 0.5 * d));
        let change = (area(&m, &target) - area(&m, &moved) - open).abs();
        assert!(
            change < 0.05 * corner,
            "the relocation changed the area by {change:e} m2 (the corner: {corner:e})"
        );
    }
}
