//! The ALE settings of a problem: how often the nodes go back to their reference positions
//! (the application says where through [`crate::Hooks::relocate`]), which boundary edges
//! let material in or out, what material entering has, what the remap has counted, and the
//! remap's cells and buffers that the solver's ALE step works on.

use crate::remap::{Cells, Face, Order, Remapper, Tally};
use std::collections::HashMap;

/// An arbitrary Lagrangian–Eulerian step: every `interval` steps the nodes move to where
/// [`crate::Hooks::relocate`] puts them (by default back to the mesh's reference
/// coordinates: an Eulerian mesh) and the elements' mass, stress, state variables, specific
/// energies, hourglass stresses and the nodal momentum are remapped onto the moved mesh
/// ([`crate::remap`]): second order, limited, conservative. Edges on the boundary are walls
/// unless listed as inflow or outflow.
#[derive(Debug, Clone, PartialEq)]
pub struct Ale {
    /// Steps between two remaps (>= 1).
    pub interval: u64,
    /// Boundary edges (node pairs, either order) through which material enters.
    pub inflow_edges: Vec<(usize, usize)>,
    /// Boundary edges through which material leaves.
    pub outflow_edges: Vec<(usize, usize)>,
    /// Physical density of the material entering (kg/m³); `None`: the adjacent element's.
    pub inflow_density: Option<f64>,
    /// Its state variables; `None`: the adjacent element's. The problem's initial state is
    /// the usual choice (fresh feed).
    pub inflow_state: Option<Vec<f64>>,
    /// Its stress (global 11, 22, 33, 12; Pa, tension positive); `None`: the adjacent
    /// element's.
    pub inflow_stress: Option<[f64; 4]>,
    /// The remap's order (second, limited, by default).
    pub order: Order,
}

impl Ale {
    /// An Eulerian mesh remapped every `interval` steps, with the given open edges; what
    /// enters takes the adjacent element's values.
    pub fn new(
        interval: u64,
        inflow_edges: Vec<(usize, usize)>,
        outflow_edges: Vec<(usize, usize)>,
    ) -> Ale {
        Ale {
            interval,
            inflow_edges,
            outflow_edges,
            inflow_density: None,
            inflow_state: None,
            inflow_stress: None,
            order: Order::Second,
        }
    }
}

/// What the remaps of a run did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AleCount {
    /// Remaps done.
    pub remaps: u64,
    /// What passed the open edges (physical mass; the quantities in the order of
    /// [`AleCount::state_index`]).
    pub tally: Tally,
    /// Remapped points (cells) that fell back to donor cell, summed over the remaps.
    pub limited: u64,
    /// The largest Courant number of a remap (-).
    pub courant: f64,
}

/// Quantities per cell before the state variables: the global stress (4), the specific
/// energies (2), the mass-scaling factor, its product with each velocity component (2),
/// the hourglass stresses (2), the stable step's modulus (the stiffness the material has
/// shown travels with it).
pub(crate) const LEADING: usize = 12;

impl AleCount {
    /// Index into the tally's values of state variable `v`.
    pub fn state_index(v: usize) -> usize {
        LEADING + v
    }
    /// Mass that left through the outflow edges (kg/m).
    pub fn mass_out(&self) -> f64 {
        self.tally.mass_out
    }
    /// Mass × state variable `v` that left through the outflow edges.
    pub fn state_out(&self, v: usize) -> f64 {
        self.tally
            .values_out
            .get(Self::state_index(v))
            .copied()
            .unwrap_or(0.0)
    }
}

/// The remap's own state: the cells, the point arrays, the buffers.
pub(crate) struct AleState {
    pub(crate) cells: Cells,
    /// Per unique element edge, its two nodes (the midpoints follow the nodes in the point
    /// arrays, then the element centres).
    pub(crate) edges: Vec<(usize, usize)>,
    pub(crate) remapper: Remapper,
    pub(crate) old: Vec<[f64; 2]>,
    pub(crate) new: Vec<[f64; 2]>,
    pub(crate) target: Vec<[f64; 2]>,
    pub(crate) mass: Vec<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) momentum: Vec<[f64; 2]>,
    /// Nodal momentum during a remap (a buffer).
    pub(crate) nodal: Vec<[f64; 2]>,
    /// What enters through the inflow edges (built at the first remap).
    pub(crate) inflow: Option<crate::remap::Inflow>,
    /// What the remaps did (saved with the solver).
    pub(crate) count: AleCount,
    /// Per contact node (in the problem's order), the contact nodes it shares a boundary
    /// edge with: the surface along which its tangential spring is carried.
    pub(crate) surface: Vec<Vec<usize>>,
    /// The contact nodes' tangential forces before a remap (a buffer).
    pub(crate) ft: Vec<f64>,
}

impl AleState {
    /// The cells of a mesh: elements (one point) or their quarters (`points` = 4).
    pub(crate) fn new(
        conn: &[[usize; 4]],
        nodes: usize,
        points: usize,
        inflow: &[(usize, usize)],
        outflow: &[(usize, usize)],
        contact: &[usize],
    ) -> AleState {
        let key = |a: usize, b: usize| (a.min(b), a.max(b));
        let mut edge_ix: HashMap<(usize, usize), usize> = HashMap::new();
        let mut edges = Vec::new();
        let elem_edges: Vec<[usize; 4]> = conn
            .iter()
            .map(|n| {
                std::array::from_fn(|k| {
                    let kk = key(n[k], n[(k + 1) % 4]);
                    *edge_ix.entry(kk).or_insert_with(|| {
                        edges.push(kk);
                        edges.len() - 1
                    })
                })
            })
            .collect();
        let kind_of = |a: usize, b: usize| {
            let k = key(a, b);
            if inflow.iter().any(|&(p, q)| key(p, q) == k) {
                Face::Inflow
            } else if outflow.iter().any(|&(p, q)| key(p, q) == k) {
                Face::Outflow
            } else {
                Face::Wall
            }
        };
        let ne = conn.len();
        let ned = edges.len();
        let cells = if points == 1 {
            Cells::new(conn.to_vec(), kind_of)
        } else {
            let mid = |e: usize, k: usize| nodes + elem_edges[e][k];
            let corners: Vec<[usize; 4]> = (0..ne)
                .flat_map(|e| {
                    let n = conn[e];
                    let c = nodes + ned + e;
                    let (m01, m12, m23, m30) = (mid(e, 0), mid(e, 1), mid(e, 2), mid(e, 3));
                    [
                        [n[0], m01, c, m30],
                        [m01, n[1], m12, c],
                        [c, m12, n[2], m23],
                        [m30, c, m23, n[3]],
                    ]
                })
                .collect();
            // A boundary sub-face joins a node and the midpoint of the element edge it
            // lies on: that edge's kind.
            let edges_c = edges.clone();
            Cells::new(corners, move |a, b| {
                let (node, m) = if a < nodes { (a, b) } else { (b, a) };
                if node >= nodes || m < nodes || m >= nodes + ned {
                    return Face::Wall;
                }
                let (p, q) = edges_c[m - nodes];
                debug_assert!(p == node || q == node);
                kind_of(p, q)
            })
        };
        // Boundary edges (of one element) between two contact nodes.
        let mut uses = vec![0u32; edges.len()];
        for ee in &elem_edges {
            for &i in ee {
                uses[i] += 1;
            }
        }
        let slot: HashMap<usize, usize> =
            contact.iter().enumerate().map(|(c, &n)| (n, c)).collect();
        let mut surface = vec![Vec::new(); contact.len()];
        for (&(a, b), _) in edges.iter().zip(&uses).filter(|&(_, &u)| u == 1) {
            if let (Some(&ca), Some(&cb)) = (slot.get(&a), slot.get(&b)) {
                surface[ca].push(cb);
                surface[cb].push(ca);
            }
        }
        AleState {
            surface,
            ft: Vec::new(),
            cells,
            edges,
            remapper: Remapper::default(),
            old: Vec::new(),
            new: Vec::new(),
            target: Vec::new(),
            mass: Vec::new(),
            q: Vec::new(),
            momentum: Vec::new(),
            nodal: Vec::new(),
            inflow: None,
            count: AleCount::default(),
        }
    }

    /// The point arrays (nodes, edge midpoints, element centres) at nodal positions `x`.
    pub(crate) fn points(
        &self,
        x: &[[f64; 2]],
        conn: impl Iterator<Item = [usize; 4]>,
        out: &mut Vec<[f64; 2]>,
    ) {
        out.clear();
        out.extend_from_slice(x);
        for &(a, b) in &self.edges {
            out.push([0.5 * (x[a][0] + x[b][0]), 0.5 * (x[a][1] + x[b][1])]);
        }
        for n in conn {
            let mut c = [0.0; 2];
            for i in n {
                c[0] += 0.25 * x[i][0];
                c[1] += 0.25 * x[i][1];
            }
            out.push(c);
        }
    }
}
