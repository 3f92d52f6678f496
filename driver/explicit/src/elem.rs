//! The elements' own state between two steps: each element's nodes, reference gradients,
//! masses, the material's stress and state at its points, its hourglass stresses, the
//! stiffness it has shown and the results of its last update. The element pass
//! ([`crate::pass`]) updates it, the non-local averaging and the ALE remap
//! ([`crate::remap`]) read and rewrite it, and a checkpoint saves it.

/// Stress components of a plane-strain point: 11, 22, 33, 12.
pub(crate) const NCOMP: usize = 4;

/// Global stress from the corotational stress `s` in a frame turned by (cos, sin): what the
/// ALE remap and a start from another run's state carry (the moved mesh is the new
/// reference).
#[inline]
pub(crate) fn to_global(s: &[f64; NCOMP], (c, sn): (f64, f64)) -> [f64; NCOMP] {
    [
        c * c * s[0] - 2.0 * c * sn * s[3] + sn * sn * s[1],
        sn * sn * s[0] + 2.0 * c * sn * s[3] + c * c * s[1],
        s[2],
        c * sn * (s[0] - s[1]) + (c * c - sn * sn) * s[3],
    ]
}

/// An element: its nodes, reference gradients, masses, the material's stress and state at
/// its point, its hourglass stresses, what it showed of the material's stiffness, and the
/// results of its last update.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Elem {
    pub(crate) n: [usize; 4],
    pub(crate) b0: [[f64; 4]; 2],
    pub(crate) mass: f64,
    pub(crate) mass_phys: f64,
    /// The physical density of the reference configuration (kg/m³): the problem's for
    /// fresh material, the remapped one after an ALE remap ([`crate::remap`]), which makes
    /// the remapped mesh the reference.
    pub(crate) density0: f64,
    pub(crate) stress: [f64; NCOMP],
    pub(crate) state: Vec<f64>,
    pub(crate) ener: [f64; 2],
    /// The hourglass control's own state: the hourglass stress of the rate forms
    /// (Flanagan–Belytschko, physical), or for the total physical form the element's
    /// keystone at birth ([`crate::hourglass::keystone`]), the shape it holds no energy in.
    pub(crate) hg: [f64; 2],
    /// The points of a fully integrated element (empty for the one-point element): the
    /// element's `stress`, `state` and `ener` are then their averages, for output.
    pub(crate) pts: Vec<Point>,
    /// Their state variables, point after point (empty for the one-point element).
    pub(crate) pts_state: Vec<f64>,
    /// Effective dilatational modulus (Pa), and whether the material has shown it yet.
    pub(crate) modulus: f64,
    pub(crate) measured: bool,
    pub(crate) frozen: bool,
    pub(crate) marked: Option<(f64, f64)>,
    // Results of the last pass.
    pub(crate) force: [f64; 8],
    pub(crate) force_bv: [f64; 8],
    pub(crate) force_hg: [f64; 8],
    pub(crate) dt: f64,
    pub(crate) global_stress: [f64; NCOMP],
    pub(crate) area: f64,
    /// The deformation gradient and its polar rotation (cos, sin) at the end of the last
    /// increment, which start the next one (`None` before the first).
    pub(crate) f_old: Option<([f64; 4], (f64, f64))>,
    /// The non-local average at each point (the one-point element's at 0), passed as
    /// fieldNew, and the one before it, passed as fieldOld ([`crate::nonlocal`]).
    pub(crate) field: [f64; 4],
    /// See `field`.
    pub(crate) field_old: [f64; 4],
}

/// A material point of a fully integrated element.
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
pub(crate) struct Point {
    /// Gradients `∂N_I/∂X` at the point in the reference configuration (rows x, y).
    pub b0: [[f64; 4]; 2],
    /// The point's share of the element's reference area (and mass).
    pub share: f64,
    /// Stress (corotational, 11, 22, 33, 12; Pa) and the specific energies (J/kg).
    pub stress: [f64; NCOMP],
    /// See `stress`.
    pub ener: [f64; 2],
    /// The (mean-dilatation) deformation gradient and its rotation at the end of the last
    /// increment (`None` before the first).
    pub f_old: Option<([f64; 4], (f64, f64))>,
}
