//! The ALE window of a mill scene (`mill.frame = "window"`): a mapped mesh of the channel
//! between the symmetry line and the hopper wall or roller, fixed in the mill's frame, graded
//! in rows (fine at and below the gap line, coarser above) and in columns (finer towards the
//! roller), and where each ALE step puts its nodes back: every row at its height, the
//! symmetry line's nodes on it, the outer nodes on the channel's wall at the offset from it
//! they have (on the roller or the hopper wall they touch it; the flake's free surface keeps
//! its own), the interior nodes at their fractions of the width between.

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
            y: row_heights(w.rows, w.bottom, scene.wall_bottom() + w.top, w.row_grading),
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

    /// Where the nodes go from `x` (see the module's documentation). An outer node in
    /// contact with the wall keeps its own offset from it (its penetration); a free one
    /// slides along the boundary the outer nodes form now: it takes, at its row's height,
    /// the offset that boundary has there, interpolated between the outer nodes where they
    /// are (the flake's free surface, which a node moved only in height would drift off).
    pub fn relocate(&self, x: &[[f64; 2]], target: &mut [[f64; 2]]) {
        let outer = |k: usize| {
            let p = x[self.node(self.nx, k)];
            (p[1], p[0] - self.channel(p[1]))
        };
        let mut k = 0;
        for j in 0..=self.ny {
            let yj = self.y[j];
            // The segment of the boundary that spans yj (the end ones extrapolated).
            while k + 1 < self.ny && outer(k + 1).0 < yj {
                k += 1;
            }
            let ((y0, o0), (y1, o1)) = (outer(k), outer(k + 1));
            let t = if y1 > y0 { (yj - y0) / (y1 - y0) } else { 0.0 };
            // A node in contact keeps its own penetration (the penalty spring's energy is
            // the account's); a free one goes onto the surface, never into the wall.
            let own = outer(j).1;
            let offset = if own >= 0.0 {
                own
            } else {
                (o0 + t * (o1 - o0)).min(0.0)
            };
            let width = (self.channel(yj) + offset).max(1e-3 * self.channel(yj));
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
    }
}
