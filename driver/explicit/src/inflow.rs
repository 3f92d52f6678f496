//! A continuous feed for a structured column mesh ([`Mesh::rectangle`]): once the bottom row
//! of elements and the row above it are frozen (the material has left), the bottom row is
//! born again on top of the column as fresh material, one row height above the top nodes and
//! moving with them, and the feed pressure moves onto its top edges. The element and node
//! counts stay fixed; the mesh is a ring of rows.

use crate::error::SolveError;
use crate::mesh::Mesh;
use crate::solver::Solver;
use std::collections::VecDeque;

/// The row ring of a column mesh fed at its top.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ColumnInflow {
    nx: usize,
    /// Element rows, bottom first (row `j` holds elements `j nx .. (j + 1) nx`).
    rows: VecDeque<usize>,
    /// Node rows, bottom first.
    node_rows: VecDeque<usize>,
    /// Reference height of a born row (m).
    row_height: f64,
    placed: Vec<(usize, [f64; 2], [f64; 2])>,
    born: Vec<(usize, [usize; 4])>,
    /// Rows born so far.
    pub births: u64,
}

impl ColumnInflow {
    /// The ring of `mesh` (structured, rows along y), born rows `row_height` high (m).
    pub fn new(mesh: &Mesh, row_height: f64) -> ColumnInflow {
        ColumnInflow {
            nx: mesh.nx,
            rows: (0..mesh.ny).collect(),
            node_rows: (0..=mesh.ny).collect(),
            row_height,
            placed: Vec::with_capacity(mesh.nx + 1),
            born: Vec::with_capacity(mesh.nx),
            births: 0,
        }
    }

    fn node(&self, i: usize, j: usize) -> usize {
        j * (self.nx + 1) + i
    }

    /// Where element `e`'s row is now, counted from the bottom (0-based).
    pub fn row_position(&self, e: usize) -> usize {
        let r = e / self.nx;
        self.rows.iter().position(|&q| q == r).unwrap_or(r)
    }

    /// The elements of the bottom row now, left to right.
    pub fn bottom_row(&self) -> impl Iterator<Item = usize> + '_ {
        let r = self.rows[0];
        (0..self.nx).map(move |i| r * self.nx + i)
    }

    /// The top edges now, for the feed pressure (right to left along each edge, the
    /// material below).
    pub fn top_edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let j = *self.node_rows.back().expect("a column has node rows");
        (0..self.nx).map(move |i| (self.node(i + 1, j), self.node(i, j)))
    }

    fn row_frozen(&self, s: &Solver<'_>, r: usize) -> bool {
        (0..self.nx).all(|i| s.frozen(r * self.nx + i))
    }

    /// Rebirths every bottom row that is ready (it and the row above frozen), after
    /// `leaving` has seen each of its elements as it was; returns the number of rows born.
    pub fn cycle(
        &mut self,
        s: &mut Solver<'_>,
        mut leaving: impl FnMut(&Solver<'_>, usize),
    ) -> Result<usize, SolveError> {
        let mut n = 0;
        while self.rows.len() >= 2
            && self.row_frozen(s, self.rows[0])
            && self.row_frozen(s, self.rows[1])
        {
            let r = self.rows[0];
            for e in self.bottom_row() {
                leaving(s, e);
            }
            let bottom = self.node_rows[0];
            let top = *self.node_rows.back().expect("node rows");
            self.placed.clear();
            self.born.clear();
            for i in 0..=self.nx {
                let t = self.node(i, top);
                let x = [s.x[t][0], s.x[t][1] + self.row_height];
                self.placed.push((self.node(i, bottom), x, s.v[t]));
            }
            for i in 0..self.nx {
                self.born.push((
                    r * self.nx + i,
                    [
                        self.node(i, top),
                        self.node(i + 1, top),
                        self.node(i + 1, bottom),
                        self.node(i, bottom),
                    ],
                ));
            }
            s.rebirth(&self.placed, &self.born)?;
            self.rows.rotate_left(1);
            self.node_rows.rotate_left(1);
            s.set_pressure_edges(self.top_edges());
            self.births += 1;
            n += 1;
        }
        Ok(n)
    }
}
