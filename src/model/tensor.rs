//! Symmetric second-order tensors in Mandel notation.
//!
//! A symmetric tensor `a` is stored as the 6-vector
//! `[a11, a22, a33, √2 a23, √2 a13, √2 a12]`, so that the double contraction is the
//! Euclidean dot product (`a:b = a·b`) and a fourth-order tensor with minor symmetries is
//! a plain 6×6 matrix acting on these vectors. This order is the model's own; it is *not*
//! ABAQUS's: the conversion lives in [`crate::abaqus`] alone.

use nalgebra::{Matrix3, Matrix6, Vector6};

/// A symmetric second-order tensor in Mandel notation.
pub type Sym = Vector6<f64>;
/// A fourth-order tensor with minor symmetries, acting on [`Sym`] (Mandel basis).
pub type Tangent = Matrix6<f64>;

/// √2, the Mandel shear weight.
pub const SQRT2: f64 = std::f64::consts::SQRT_2;

/// The second-order identity `I`.
pub fn identity() -> Sym {
    Sym::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
}

/// `tr(a)`.
pub fn trace(a: &Sym) -> f64 {
    a[0] + a[1] + a[2]
}

/// Deviatoric part `a - tr(a)/3 I`.
pub fn deviator(a: &Sym) -> Sym {
    // The third as a product: a division here sat on the return mapping's critical path.
    let m = trace(a) * (1.0 / 3.0);
    Sym::new(a[0] - m, a[1] - m, a[2] - m, a[3], a[4], a[5])
}

/// The deviatoric projector `P = 𝕀 - I⊗I/3` as a Mandel matrix.
pub fn deviatoric_projector() -> Tangent {
    let i = identity();
    Tangent::identity() - i * i.transpose() / 3.0
}

/// Mandel vector of a (symmetrised) 3×3 matrix.
pub fn from_matrix(m: &Matrix3<f64>) -> Sym {
    Sym::new(
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        SQRT2 * 0.5 * (m[(1, 2)] + m[(2, 1)]),
        SQRT2 * 0.5 * (m[(0, 2)] + m[(2, 0)]),
        SQRT2 * 0.5 * (m[(0, 1)] + m[(1, 0)]),
    )
}

/// 3×3 matrix of a Mandel vector.
pub fn to_matrix(a: &Sym) -> Matrix3<f64> {
    let (s23, s13, s12) = (a[3] / SQRT2, a[4] / SQRT2, a[5] / SQRT2);
    Matrix3::new(a[0], s12, s13, s12, a[1], s23, s13, s23, a[2])
}

/// Volumetric and shear invariants `(tr a, sqrt(2/3 e:e))` of a strain-like tensor.
pub fn strain_invariants(eps: &Sym) -> (f64, f64) {
    let e = deviator(eps);
    (trace(eps), (2.0 / 3.0 * e.dot(&e)).sqrt())
}

/// Mean stress and deviator stress `(p, q) = (tr σ/3, sqrt(3/2 s:s))`.
pub fn stress_invariants(sig: &Sym) -> (f64, f64) {
    let s = deviator(sig);
    (trace(sig) / 3.0, (1.5 * s.dot(&s)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mandel_round_trip_and_contraction() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 5.0, 6.0, 3.0, 6.0, 9.0);
        let a = from_matrix(&m);
        assert!((to_matrix(&a) - m).norm() < 1e-14);
        // a:a computed on the matrix equals the Mandel dot product.
        let full: f64 = m.component_mul(&m).sum();
        assert!((a.dot(&a) - full).abs() < 1e-12);
    }

    #[test]
    fn invariants_of_uniaxial_stress() {
        let sig = Sym::new(3.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (p, q) = stress_invariants(&sig);
        assert!((p - 1.0).abs() < 1e-15 && (q - 3.0).abs() < 1e-14);
    }
}
