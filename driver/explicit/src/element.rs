//! The 4-node quadrilateral: the mean-gradient B matrix of one-point integration, the
//! gradients at the 2 x 2 Gauss points of full integration, deformation gradient, polar
//! rotation, characteristic length, Flanagan–Belytschko hourglass shape vectors.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

/// The hourglass base vector h = (1, -1, 1, -1) of the four nodes.
pub const H: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Mean gradients `∂N_I/∂x` (rows x, y) of the shape functions of a quadrilateral at its
/// centre, and its area (m²).
#[inline]
pub fn gradients(x: &[[f64; 2]; 4]) -> ([[f64; 4]; 2], f64) {
    let [p1, p2, p3, p4] = *x;
    let a = 0.5 * ((p3[0] - p1[0]) * (p4[1] - p2[1]) + (p2[0] - p4[0]) * (p3[1] - p1[1]));
    let f = 0.5 / a;
    (
        [
            [
                f * (p2[1] - p4[1]),
                f * (p3[1] - p1[1]),
                f * (p4[1] - p2[1]),
                f * (p1[1] - p3[1]),
            ],
            [
                f * (p4[0] - p2[0]),
                f * (p1[0] - p3[0]),
                f * (p2[0] - p4[0]),
                f * (p3[0] - p1[0]),
            ],
        ],
        a,
    )
}

/// F = Σ x_I ⊗ ∂N_I/∂X, as [F11, F12, F21, F22]; with velocities and current gradients,
/// the velocity gradient L = Σ v_I ⊗ ∂N_I/∂x.
#[inline]
pub fn defgrad(x: &[[f64; 2]; 4], b0: &[[f64; 4]; 2]) -> [f64; 4] {
    let mut f = [0.0; 4];
    for i in 0..4 {
        f[0] += x[i][0] * b0[0][i];
        f[1] += x[i][0] * b0[1][i];
        f[2] += x[i][1] * b0[0][i];
        f[3] += x[i][1] * b0[1][i];
    }
    f
}

/// Rotation of the polar decomposition F = R U in 2D, as (cos, sin).
pub fn polar(f: &[f64; 4]) -> (f64, f64) {
    let (a, b) = (f[0] + f[3], f[2] - f[1]);
    let n = (a * a + b * b).sqrt();
    (a / n, b / n)
}

/// The angle of the rotation (cos, sin) = `(c, s)`, as `s.atan2(c)`; by its Taylor series
/// where the angle is below 1e-2 rad (every increment of a stable explicit step: the error,
/// below t^11/11 < 1e-23, is under f64 rounding), by `atan2` elsewhere.
pub fn small_angle(s: f64, c: f64) -> f64 {
    if c > 0.0 && s.abs() < 1e-2 * c {
        let t = s / c;
        let t2 = t * t;
        t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0 - t2 / 9.0))))
    } else {
        s.atan2(c)
    }
}

/// Characteristic length for the stable step: area over the largest edge or diagonal (m).
pub fn char_length(x: &[[f64; 2]; 4], area: f64) -> f64 {
    // The largest squared length, then one square root: the square root is monotone and
    // correctly rounded, so this is the largest of the six lengths bit for bit.
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let m2 = [
        d2(x[0], x[1]),
        d2(x[1], x[2]),
        d2(x[2], x[3]),
        d2(x[3], x[0]),
        d2(x[0], x[2]),
        d2(x[1], x[3]),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    area / m2.sqrt()
}

/// Natural coordinates (ξ, η) of the four nodes, counter-clockwise from (-1, -1).
pub const NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// The 2 x 2 Gauss points (ξ, η) = (±1/√3, ±1/√3), each of weight 1, in node order.
pub const GAUSS: [[f64; 2]; 4] = {
    let g = 0.577_350_269_189_625_8; // 1/√3
    [[-g, -g], [g, -g], [g, g], [-g, g]]
};

/// Natural coordinates of the centres of the four sub-quadrilaterals (the quarter of the
/// element around each 2 x 2 point, from a node to the edges' midpoints and the centre), in
/// Gauss-point order: the cells the ALE remap and a start from another run's state see.
pub const SUB_CENTRES: [[f64; 2]; 4] = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]];

/// Bilinear shape functions N_I at natural coordinates (ξ, η).
#[inline]
pub fn shape(xi: f64, eta: f64) -> [f64; 4] {
    std::array::from_fn(|i| 0.25 * (1.0 + NODES[i][0] * xi) * (1.0 + NODES[i][1] * eta))
}

/// The derivatives `∂N_I/∂ξ` and `∂N_I/∂η` of the bilinear shape functions at (ξ, η).
#[inline]
pub fn shape_derivatives(xi: f64, eta: f64) -> ([f64; 4], [f64; 4]) {
    (
        std::array::from_fn(|i| 0.25 * NODES[i][0] * (1.0 + NODES[i][1] * eta)),
        std::array::from_fn(|i| 0.25 * NODES[i][1] * (1.0 + NODES[i][0] * xi)),
    )
}

/// The Jacobian (x_ξ, x_η, y_ξ, y_η) of the bilinear map of the quadrilateral `x`, from the
/// shape functions' derivatives at a point ([`shape_derivatives`]).
#[inline]
pub fn jacobian(x: &[[f64; 2]; 4], dxi: &[f64; 4], deta: &[f64; 4]) -> [f64; 4] {
    let (mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..4 {
        j11 += x[i][0] * dxi[i];
        j12 += x[i][0] * deta[i];
        j21 += x[i][1] * dxi[i];
        j22 += x[i][1] * deta[i];
    }
    [j11, j12, j21, j22]
}

/// The gradients of [`point_gradients`] times det J, and det J: the adjugate of the
/// Jacobian applied to the shape functions' derivatives, without a division (what the
/// nodal forces `det J σ ∇N_I` need).
#[inline]
pub fn point_gradients_det(x: &[[f64; 2]; 4], xi: f64, eta: f64) -> ([[f64; 4]; 2], f64) {
    let (dxi, deta) = shape_derivatives(xi, eta);
    let [j11, j12, j21, j22] = jacobian(x, &dxi, &deta);
    (
        [
            std::array::from_fn(|i| j22 * dxi[i] - j21 * deta[i]),
            std::array::from_fn(|i| -j12 * dxi[i] + j11 * deta[i]),
        ],
        j11 * j22 - j12 * j21,
    )
}

/// Gradients `∂N_I/∂x` (rows x, y) of the bilinear shape functions at natural coordinates
/// (ξ, η) of a quadrilateral at `x`, and det J (m²: with Gauss weight 1, the area the point
/// stands for; the four 2 x 2 points' sum to the area exactly): [`point_gradients_det`]
/// over det J.
#[inline]
pub fn point_gradients(x: &[[f64; 2]; 4], xi: f64, eta: f64) -> ([[f64; 4]; 2], f64) {
    let (b, det) = point_gradients_det(x, xi, eta);
    let f = 1.0 / det;
    (b.map(|row| row.map(|v| f * v)), det)
}

/// Flanagan–Belytschko hourglass shape vector γ_I = ¼ (h_I - (h·x) ∂N_I/∂x) at
/// coordinates `x` with gradients `b`.
pub fn hourglass_gamma(x: &[[f64; 2]; 4], b: &[[f64; 4]; 2]) -> [f64; 4] {
    let hx: f64 = (0..4).map(|i| H[i] * x[i][0]).sum();
    let hy: f64 = (0..4).map(|i| H[i] * x[i][1]).sum();
    std::array::from_fn(|i| 0.25 * (H[i] - hx * b[0][i] - hy * b[1][i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angles_are_atan2() {
        for k in -400..=400 {
            let phi = k as f64 * 2.6e-5 + 1e-9;
            let (s, c) = phi.sin_cos();
            let (a, b) = (small_angle(s, c), s.atan2(c));
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                "{phi}: {a} vs {b}"
            );
            // Off the unit circle (products of rotations are not normalised).
            let (a, b) = (small_angle(1.3 * s, 1.3 * c), (1.3 * s).atan2(1.3 * c));
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                "{phi}: {a} vs {b}"
            );
        }
        for phi in [0.5f64, 2.0, -3.0, 0.0101] {
            let (s, c) = phi.sin_cos();
            assert_eq!(small_angle(s, c), s.atan2(c));
        }
    }

    #[test]
    fn gradients_of_a_unit_square() {
        let (b, a) = gradients(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!((a - 1.0).abs() < 1e-15);
        assert_eq!(b[0], [-0.5, 0.5, 0.5, -0.5]);
        assert_eq!(b[1], [-0.5, -0.5, 0.5, 0.5]);
        let x = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let g = hourglass_gamma(&x, &b);
        assert_eq!(g, [0.25, -0.25, 0.25, -0.25]);
        assert!((char_length(&x, a) - 1.0 / 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn gauss_point_gradients_integrate_to_the_mean_gradient() {
        // A distorted quad: the four points' det J sum to its area, and their gradients,
        // weighted by det J, to the mean gradient times the area (both exact for 2 x 2).
        let x = [[0.1, -0.2], [1.3, 0.1], [1.1, 0.9], [-0.2, 1.4]];
        let (b, a) = gradients(&x);
        let mut sum_det = 0.0;
        let mut sum_b = [[0.0; 4]; 2];
        for g in GAUSS {
            let (bg, det) = point_gradients(&x, g[0], g[1]);
            assert!(det > 0.0);
            sum_det += det;
            for r in 0..2 {
                for i in 0..4 {
                    sum_b[r][i] += det * bg[r][i];
                }
            }
            // The gradients reproduce a linear field exactly: ∇(a·x) = a.
            let (gx, gy): (f64, f64) = (
                (0..4)
                    .map(|i| bg[0][i] * (2.0 * x[i][0] - 3.0 * x[i][1]))
                    .sum(),
                (0..4)
                    .map(|i| bg[1][i] * (2.0 * x[i][0] - 3.0 * x[i][1]))
                    .sum(),
            );
            assert!((gx - 2.0).abs() < 1e-12 && (gy + 3.0).abs() < 1e-12);
            let n = shape(g[0], g[1]);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        }
        assert!((sum_det - a).abs() < 1e-14);
        for r in 0..2 {
            for i in 0..4 {
                assert!((sum_b[r][i] - a * b[r][i]).abs() < 1e-14, "{r} {i}");
            }
        }
    }
}
