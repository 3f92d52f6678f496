//! The 4-node quadrilateral with one-point integration: mean-gradient B matrix, deformation
//! gradient, polar rotation, characteristic length, Flanagan–Belytschko hourglass shape
//! vectors, the effective modulus of an increment and the element's stable time step.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::solver::SolverParams;

/// The hourglass base vector h = (1, -1, 1, -1) of the four nodes.
pub const H: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Mean gradients `∂N_I/∂x` (rows x, y) of the shape functions of a quadrilateral at its
/// centre, and its area (m²).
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

/// Flanagan–Belytschko hourglass shape vector γ_I = ¼ (h_I - (h·x) ∂N_I/∂x) at
/// coordinates `x` with gradients `b`.
pub fn hourglass_gamma(x: &[[f64; 2]; 4], b: &[[f64; 4]; 2]) -> [f64; 4] {
    let hx: f64 = (0..4).map(|i| H[i] * x[i][0]).sum();
    let hy: f64 = (0..4).map(|i| H[i] * x[i][1]).sum();
    std::array::from_fn(|i| 0.25 * (H[i] - hx * b[0][i] - hy * b[1][i]))
}

/// Stable time step of an element (s): `safety (L/c) (sqrt(1 + ξ²) - ξ)` with the bulk
/// viscosity's damping ratio `ξ = b1 - b2² (L/c) min(div v, 0)`, for characteristic length
/// `len` (m), dilatational wave speed `c` (m/s) and volumetric strain rate `div` (1/s).
pub fn stable_dt(len: f64, c: f64, div: f64, p: &SolverParams) -> f64 {
    let xi = p.bulk_linear - p.bulk_quadratic.powi(2) * (len / c) * div.min(0.0);
    p.safety * (len / c) * ((1.0 + xi * xi).sqrt() - xi)
}

/// An increment's volumetric (deviatoric) part must carry at least this share of its squared
/// norm for the bulk (shear) modulus to be estimated from it. A nearly isochoric plastic
/// increment has a mean stress change from the plastic coupling, not from a bulk stiffness.
pub const VOLUMETRIC_SHARE: f64 = 0.1;

/// The dilatational modulus `K + 4G/3` (Pa) that a material showed over one increment, as
/// ABAQUS/Explicit estimates it for a VUMAT: `3K = Δσ_kk / Δε_kk` and
/// `2G = Δs : Δe / (Δe : Δe)` with `s`, `e` the deviators (2D components 11, 22, 33, 12,
/// tensor shear). Each part whose strain is negligible (below 1e-6 of the increment's norm,
/// or an increment below 1e-14) keeps `previous` (K, G); a negative part is taken as zero.
/// Returns the new (K, G).
pub fn effective_moduli(dsig: &[f64; 4], deps: &[f64; 4], previous: (f64, f64)) -> (f64, f64) {
    let norm2 = deps[0] * deps[0] + deps[1] * deps[1] + deps[2] * deps[2] + 2.0 * deps[3] * deps[3];
    if norm2.is_nan() || norm2 <= 1e-28 {
        return previous;
    }
    let tr_e = deps[0] + deps[1] + deps[2];
    let tr_s = dsig[0] + dsig[1] + dsig[2];
    let k = if tr_e * tr_e / 3.0 > VOLUMETRIC_SHARE * norm2 {
        (tr_s / (3.0 * tr_e)).max(0.0)
    } else {
        previous.0
    };
    let (me, ms) = (tr_e / 3.0, tr_s / 3.0);
    let de = [deps[0] - me, deps[1] - me, deps[2] - me];
    let ds = [dsig[0] - ms, dsig[1] - ms, dsig[2] - ms];
    let ee = de[0] * de[0] + de[1] * de[1] + de[2] * de[2] + 2.0 * deps[3] * deps[3];
    let se = ds[0] * de[0] + ds[1] * de[1] + ds[2] * de[2] + 2.0 * dsig[3] * deps[3];
    let g = if ee > VOLUMETRIC_SHARE * norm2 {
        (0.5 * se / ee).max(0.0)
    } else {
        previous.1
    };
    if k.is_finite() && g.is_finite() {
        (k, g)
    } else {
        previous
    }
}

/// How stiff a material was over one increment, relative to the elastic moduli `(k0, g0)`
/// along the same strain direction: the ratio of the work-conjugate stiffnesses
/// `(Δσ : Δε) / (Δε : Δε)` of the material and of the elastic law, tensor shear. 1 for the
/// elastic law itself, `1 - ϑB` for an elastic increment of a material degraded by that
/// factor, below 1 for a plastic increment; a negative value is taken as 0. `None` for an
/// increment too small to tell (below 1e-14).
pub fn stiffness_ratio(dsig: &[f64; 4], deps: &[f64; 4], (k0, g0): (f64, f64)) -> Option<f64> {
    let norm2 = deps[0] * deps[0] + deps[1] * deps[1] + deps[2] * deps[2] + 2.0 * deps[3] * deps[3];
    if norm2.is_nan() || norm2 <= 1e-28 {
        return None;
    }
    let work = dsig[0] * deps[0] + dsig[1] * deps[1] + dsig[2] * deps[2] + 2.0 * dsig[3] * deps[3];
    let tr = deps[0] + deps[1] + deps[2];
    let vol = tr * tr / 3.0;
    let elastic = 3.0 * k0 * vol + 2.0 * g0 * (norm2 - vol);
    let r = work.max(0.0) / elastic;
    (elastic > 0.0 && r.is_finite()).then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_moduli_of_linear_elasticity_are_its_moduli() {
        let (k, g) = (3.0e8, 2.0e8);
        let lambda = k - 2.0 * g / 3.0;
        let de = [-1e-5, 2e-6, 0.0, 3e-6];
        let tr = de[0] + de[1] + de[2];
        let ds = [
            lambda * tr + 2.0 * g * de[0],
            lambda * tr + 2.0 * g * de[1],
            lambda * tr + 2.0 * g * de[2],
            2.0 * g * de[3],
        ];
        let (ke, ge) = effective_moduli(&ds, &de, (1.0, 1.0));
        assert!((ke / k - 1.0).abs() < 1e-12 && (ge / g - 1.0).abs() < 1e-12);
        // A pure shear keeps the previous bulk modulus; a zero increment keeps both.
        let (k2, g2) = effective_moduli(&[0.0, 0.0, 0.0, 2e3], &[0.0, 0.0, 0.0, 1e-5], (7.0, 9.0));
        assert_eq!(k2, 7.0);
        assert!((g2 - 1e8).abs() < 1e-4);
        assert_eq!(
            effective_moduli(&[1.0; 4], &[0.0; 4], (7.0, 9.0)),
            (7.0, 9.0)
        );
    }

    #[test]
    fn stiffness_ratio_of_a_degraded_elastic_law_is_its_factor() {
        let (k, g) = (3.0e8, 2.0e8);
        let f = 0.48;
        for de in [
            [-1e-5, 2e-6, 0.0, 3e-6],
            [-1e-5, -1e-5, 0.0, 0.0],
            [1e-5, -1e-5, 0.0, 0.0],
        ] {
            let tr = de[0] + de[1] + de[2];
            let lambda = k - 2.0 * g / 3.0;
            let ds: [f64; 4] = std::array::from_fn(|c| {
                f * if c < 3 {
                    lambda * tr + 2.0 * g * de[c]
                } else {
                    2.0 * g * de[c]
                }
            });
            let r = stiffness_ratio(&ds, &de, (k, g)).unwrap();
            assert!((r - f).abs() < 1e-12, "{de:?}: {r}");
        }
        assert_eq!(stiffness_ratio(&[1.0; 4], &[0.0; 4], (k, g)), None);
        assert_eq!(
            stiffness_ratio(&[-1.0, 0.0, 0.0, 0.0], &[1e-5, 0.0, 0.0, 0.0], (k, g)),
            Some(0.0)
        );
    }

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
}
