//! The ALE settings of a problem: how often the nodes go back to their reference positions
//! (the application says where through [`crate::Hooks::relocate`]), which boundary edges
//! let material in or out, what material entering has, and what the remap has counted.

use crate::remap::{Order, Tally};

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
/// the hourglass stresses (2).
pub(crate) const LEADING: usize = 11;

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
