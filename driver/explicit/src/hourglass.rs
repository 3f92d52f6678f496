//! Hourglass control of the one-point quadrilateral: the resistance of its two zero-energy
//! modes (the nodal pattern h = (1, -1, 1, -1) in x and in y, which the mean-gradient B
//! matrix does not see), as a stiffness on the hourglass stress, rotated with the element,
//! plus a viscosity.
//!
//! The hourglass velocity of an element is `q̇ = Σ γ_I v_I` with Flanagan and Belytschko's
//! shape vectors γ (orthogonal to every linear field, [`crate::element::hourglass_gamma`]);
//! the hourglass stress `Q` (N/m per m, one per direction) grows by `K q̇ Δt` each increment
//! and the nodal forces are `-(Q + C q̇) γ_I`. The forms differ in `K`.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::params::SolverParams;

/// One increment of an element, as its hourglass control needs it.
pub struct Increment<'k> {
    /// Shape vectors γ at mid-increment.
    pub gamma: &'k [f64; 4],
    /// Hourglass velocity `Σ γ_I v_I` in x and y (m/s).
    pub q: [f64; 2],
    /// Mean gradients at the end of the increment (rows x, y; 1/m).
    pub b: &'k [[f64; 4]; 2],
    /// Area at the end of the increment (m²).
    pub area: f64,
    /// Rotation of the element over the increment, (cos, sin).
    pub drot: (f64, f64),
    /// The element's effective dilatational modulus (Pa).
    pub modulus: f64,
    /// Its (mass-scaled) density (kg/m³) and wave speed (m/s).
    pub rho: f64,
    /// See `rho`.
    pub wave_speed: f64,
    /// The time increment (s).
    pub dt: f64,
}

/// Flanagan–Belytschko hourglass control: stiffness `K = 2 κ M A Σ_I |b_I|²` with `κ` the
/// scene's `hourglass_stiffness` and `M` the effective dilatational modulus, viscosity
/// `C = 4 c ρ c_w √A` with `c` the scene's `hourglass_viscosity`. Updates the element's
/// hourglass stress `q_hg` and writes the nodal forces (x, y of node 1, then node 2, ...).
pub fn flanagan_belytschko(
    q_hg: &mut [f64; 2],
    inc: &Increment<'_>,
    p: &SolverParams,
    force: &mut [f64; 8],
) {
    let (cd, sd) = inc.drot;
    let qh = *q_hg;
    let mut qrot = [cd * qh[0] - sd * qh[1], sd * qh[0] + cd * qh[1]];
    let bb: f64 = (0..4)
        .map(|i| inc.b[0][i].powi(2) + inc.b[1][i].powi(2))
        .sum();
    let k_hg = 2.0 * p.hourglass_stiffness * inc.modulus * inc.area * bb;
    let c_hg = 4.0 * p.hourglass_viscosity * inc.rho * inc.wave_speed * inc.area.sqrt();
    for dir in 0..2 {
        qrot[dir] += k_hg * inc.q[dir] * inc.dt;
    }
    *q_hg = qrot;
    for i in 0..4 {
        for dir in 0..2 {
            force[2 * i + dir] = -(qrot[dir] + c_hg * inc.q[dir]) * inc.gamma[i];
        }
    }
}
