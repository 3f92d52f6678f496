//! The nodal quantities of the step: forces by kind, the work of each kind over a
//! displacement.

/// Nodal forces by kind (N/m), each indexed by node.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct NodalForces {
    pub internal: Vec<[f64; 2]>,
    pub bulk_viscous: Vec<[f64; 2]>,
    pub hourglass: Vec<[f64; 2]>,
    pub contact: Vec<[f64; 2]>,
    pub external: Vec<[f64; 2]>,
    /// Reactions of the prescribed velocities.
    pub reaction: Vec<[f64; 2]>,
}

impl NodalForces {
    pub fn zero(n: usize) -> Self {
        let z = || vec![[0.0; 2]; n];
        NodalForces {
            internal: z(),
            bulk_viscous: z(),
            hourglass: z(),
            contact: z(),
            external: z(),
            reaction: z(),
        }
    }
    /// Every kind, mutably, in a fixed order.
    pub fn kinds_mut(&mut self) -> [&mut Vec<[f64; 2]>; 6] {
        [
            &mut self.internal,
            &mut self.bulk_viscous,
            &mut self.hourglass,
            &mut self.contact,
            &mut self.external,
            &mut self.reaction,
        ]
    }
}

/// Nodes per block of the parallel nodal passes.
pub(crate) const NODE_BLOCK: usize = 256;

/// Work of each kind of nodal force over one displacement (J/m).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct NodalWork {
    pub internal: f64,
    pub bulk_viscous: f64,
    pub hourglass: f64,
    pub contact: f64,
    pub external: f64,
    pub reaction: f64,
}
