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
    /// Coordinates of the nodes at the end of the increment (m).
    pub x: &'k [[f64; 2]; 4],
    /// The element's effective dilatational modulus (Pa): the stiffest the material has
    /// shown in it (that of the stable step).
    pub modulus: f64,
    /// The plane-strain (bending) modulus over the dilatational one, of the material's
    /// first moduli: `E'` is taken as `modulus` times this.
    pub bending: f64,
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

/// The plane-strain modulus `E / (1 - ν²) = 4G (K + G/3) / (K + 4G/3)` (Pa) of bulk and
/// shear moduli `(k, g)`: the stiffness of a fibre in bending; 0 when both are 0.
pub fn plane_strain_modulus((k, g): (f64, f64)) -> f64 {
    let m = k + 4.0 * g / 3.0;
    if m > 0.0 {
        4.0 * g * (k + g / 3.0) / m
    } else {
        0.0
    }
}

/// The physical (assumed-strain) hourglass stiffness matrix of an element at `x` (N/m per
/// m, x and y): `K = (A/3) E' J⁻ᵀ J⁻¹` with `J` the Jacobian at the centre and `E'` the
/// plane-strain modulus. For the hourglass field u = q ξη it keeps, of the strain that the
/// gradient of ξη gives, the normal strain along ∇ξ (varying with η) and along ∇η (varying
/// with ξ), and drops the shear and transverse strains that make a fully integrated
/// element lock in bending: so a rectangle 2a x 2b carries pure bending exactly, with
/// `K = (4/3) E' diag(b/a, a/b)`, and the stiffness follows the shape of the element
/// (a flat element is soft in the mode it bends along and stiff across).
pub fn physical_stiffness(x: &[[f64; 2]; 4], e_prime: f64) -> [[f64; 2]; 2] {
    let (mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..4 {
        let [xi, eta] = crate::element::NODES[i];
        j11 += 0.25 * xi * x[i][0];
        j12 += 0.25 * eta * x[i][0];
        j21 += 0.25 * xi * x[i][1];
        j22 += 0.25 * eta * x[i][1];
    }
    let det = j11 * j22 - j12 * j21;
    // J⁻¹ = [[j22, -j12], [-j21, j11]] / det; J⁻ᵀ J⁻¹ = (J Jᵀ)⁻¹.
    let (a, b, c) = (
        j12 * j12 + j11 * j11, // (J Jᵀ)_11 = j11² + j12²
        j11 * j21 + j12 * j22, // (J Jᵀ)_12
        j21 * j21 + j22 * j22, // (J Jᵀ)_22
    );
    let area = 4.0 * det;
    let f = area / 3.0 * e_prime / (det * det);
    // (J Jᵀ)⁻¹ = [[c, -b], [-b, a]] / det(J Jᵀ), det(J Jᵀ) = det².
    [[f * c, -f * b], [-f * b, f * a]]
}

/// Physical hourglass control: the stiffness of [`physical_stiffness`] with the bending
/// modulus `E'` that the element's effective modulus (the stiffest response the material
/// has shown in it, as for the stable step) gives at the first moduli' Poisson ratio, times
/// `hourglass_scale`; the viscosity as in [`flanagan_belytschko`]. (With the moduli of each
/// increment instead, the plastic tangent, the default mill's 6 x 48 mesh collapsed at
/// 17 ms: a plastic tangent does not hold the mode.)
///
/// Returns the largest eigenvalue of the stiffness (N/m per m): the hourglass mode's own
/// frequency, `sqrt(λ / m)` for an element of mass `m`, which the stable step must allow.
pub fn physical(
    q_hg: &mut [f64; 2],
    inc: &Increment<'_>,
    p: &SolverParams,
    force: &mut [f64; 8],
) -> f64 {
    let (cd, sd) = inc.drot;
    let qh = *q_hg;
    let mut qrot = [cd * qh[0] - sd * qh[1], sd * qh[0] + cd * qh[1]];
    let e_prime = p.hourglass_scale * inc.bending * inc.modulus;
    let k = physical_stiffness(inc.x, e_prime);
    let c_hg = 4.0 * p.hourglass_viscosity * inc.rho * inc.wave_speed * inc.area.sqrt();
    for dir in 0..2 {
        qrot[dir] += (k[dir][0] * inc.q[0] + k[dir][1] * inc.q[1]) * inc.dt;
    }
    *q_hg = qrot;
    for i in 0..4 {
        for dir in 0..2 {
            force[2 * i + dir] = -(qrot[dir] + c_hg * inc.q[dir]) * inc.gamma[i];
        }
    }
    largest_eigenvalue(&k)
}

/// The largest eigenvalue of a symmetric 2 x 2 matrix.
pub fn largest_eigenvalue(k: &[[f64; 2]; 2]) -> f64 {
    let (m, d) = (0.5 * (k[0][0] + k[1][1]), 0.5 * (k[0][0] - k[1][1]));
    m + (d * d + k[0][1] * k[1][0]).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The energy ½ ∫ ε : C : ε of the exact pure-bending field whose nodal values are the
    /// hourglass mode u = q ξη along x of a rectangle 2a x 2b (plane strain: ε_xx = q η / a,
    /// σ_yy = 0 through the thickness direction y of the bent fibre, γ_xy = 0) is
    /// ½ E' q² (4ab/3) / a²: the physical stiffness must be that, for any rectangle and
    /// orientation.
    #[test]
    fn physical_stiffness_is_exact_pure_bending_of_a_rectangle() {
        let e_prime = plane_strain_modulus((3.0e8, 2.0e8));
        // E' = E / (1 - ν²) from E and ν.
        let (k, g) = (3.0e8f64, 2.0e8f64);
        let e = 9.0 * k * g / (3.0 * k + g);
        let nu = (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g));
        assert!((e_prime / (e / (1.0 - nu * nu)) - 1.0).abs() < 1e-14);
        for (a, b) in [(1.0, 1.0), (2.0, 0.1), (0.05, 0.7)] {
            for phi in [0.0f64, 0.4, 2.0] {
                let (c, s) = (phi.cos(), phi.sin());
                let x: [[f64; 2]; 4] = std::array::from_fn(|i| {
                    let [xi, eta] = crate::element::NODES[i];
                    let (lx, ly) = (a * xi, b * eta);
                    [3.0 + c * lx - s * ly, -1.0 + s * lx + c * ly]
                });
                let kk = physical_stiffness(&x, e_prime);
                // In the element's axes (ex, ey) = ((c, s), (-s, c)).
                let quad = |u: [f64; 2], v: [f64; 2]| {
                    u[0] * (kk[0][0] * v[0] + kk[0][1] * v[1])
                        + u[1] * (kk[1][0] * v[0] + kk[1][1] * v[1])
                };
                let (ex, ey) = ([c, s], [-s, c]);
                let kx = 4.0 / 3.0 * e_prime * b / a;
                let ky = 4.0 / 3.0 * e_prime * a / b;
                assert!((quad(ex, ex) / kx - 1.0).abs() < 1e-12, "{a} {b} {phi}");
                assert!((quad(ey, ey) / ky - 1.0).abs() < 1e-12, "{a} {b} {phi}");
                assert!(quad(ex, ey).abs() < 1e-12 * kx.max(ky));
                assert!((largest_eigenvalue(&kk) / kx.max(ky) - 1.0).abs() < 1e-12);
            }
        }
    }

    /// Against the direct integral: for a rectangle, the bending field's energy over the
    /// element by Gauss quadrature (exact for the quadratic integrand).
    #[test]
    fn physical_stiffness_matches_the_bending_energy_integral() {
        let (a, b) = (0.3, 0.05);
        let e_prime = 5.0e8;
        let x: [[f64; 2]; 4] = std::array::from_fn(|i| {
            let [xi, eta] = crate::element::NODES[i];
            [a * xi, b * eta]
        });
        let q = 1e-6;
        let mut energy = 0.0;
        for g in crate::element::GAUSS {
            let eps = q * g[1] / a; // ε_xx of u_x = q ξ η at this point
            energy += 0.5 * e_prime * eps * eps * (a * b); // det J = a b, weight 1
        }
        let k = physical_stiffness(&x, e_prime);
        assert!((0.5 * k[0][0] * q * q / energy - 1.0).abs() < 1e-12);
    }
}
