//! Component orderings, signs and shear conventions of ABAQUS/Standard.
//!
//! ABAQUS/Standard: tension positive; order 11, 22, 33, 12, 13, 23; stresses are tensor
//! components, strains carry engineering shear `γ = 2ε`; DDSDDE is `∂Δσ/∂Δε` in the same
//! ordering, column-major. The model: compression positive, Mandel order
//! 11, 22, 33, √2·23, √2·13, √2·12.

use crate::model::tensor::SQRT2;
use crate::model::{Sym, Tangent};

/// The supported element families, from (NDI, NSHR).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hypothesis {
    /// (3, 3): 3D solids, NTENS = 6, order 11, 22, 33, 12, 13, 23.
    Tridimensional,
    /// (3, 1): plane strain and axisymmetric, NTENS = 4, order 11, 22, 33, 12.
    PlaneStrain,
    /// (2, 1): plane stress, NTENS = 3, order 11, 22, 12; σ33 = 0 is enforced here.
    PlaneStress,
}

/// Mandel index of each ABAQUS/Standard (UMAT) component, 3D order 11, 22, 33, 12, 13, 23.
const UMAT_3D: [usize; 6] = [0, 1, 2, 5, 4, 3];
const UMAT_PE: [usize; 4] = [0, 1, 2, 5];
const UMAT_PS: [usize; 3] = [0, 1, 5];

impl Hypothesis {
    /// From NDI and NSHR; `None` for a combination the material does not support.
    pub fn from_ndi_nshr(ndi: i32, nshr: i32) -> Option<Self> {
        match (ndi, nshr) {
            (3, 3) => Some(Hypothesis::Tridimensional),
            (3, 1) => Some(Hypothesis::PlaneStrain),
            (2, 1) => Some(Hypothesis::PlaneStress),
            _ => None,
        }
    }
    /// NTENS.
    pub fn ntens(self) -> usize {
        self.mandel_indices().len()
    }
    /// NDI.
    pub fn ndi(self) -> usize {
        match self {
            Hypothesis::PlaneStress => 2,
            _ => 3,
        }
    }
    /// The Mandel index of each of the host's components, in the host's order.
    pub fn mandel_indices(self) -> &'static [usize] {
        match self {
            Hypothesis::Tridimensional => &UMAT_3D,
            Hypothesis::PlaneStrain => &UMAT_PE,
            Hypothesis::PlaneStress => &UMAT_PS,
        }
    }
    fn is_shear(self, i: usize) -> bool {
        i >= self.ndi()
    }
}

/// Host stress (tension positive, tensor shear) to model stress (compression positive).
/// Components the host does not carry are zero.
pub fn stress_from_host(h: Hypothesis, s: &[f64]) -> Sym {
    let mut m = Sym::zeros();
    for (i, &k) in h.mandel_indices().iter().enumerate() {
        m[k] = -s[i] * if h.is_shear(i) { SQRT2 } else { 1.0 };
    }
    m
}

/// Model stress to host stress, written into `out[..ntens]`.
pub fn stress_to_host(h: Hypothesis, m: &Sym, out: &mut [f64]) {
    for (i, &k) in h.mandel_indices().iter().enumerate() {
        out[i] = -m[k] / if h.is_shear(i) { SQRT2 } else { 1.0 };
    }
}

/// Host strain (tension positive, engineering shear) to model strain.
pub fn strain_from_host(h: Hypothesis, e: &[f64]) -> Sym {
    let mut m = Sym::zeros();
    for (i, &k) in h.mandel_indices().iter().enumerate() {
        m[k] = -e[i] / if h.is_shear(i) { SQRT2 } else { 1.0 };
    }
    m
}

/// Model strain to host strain (engineering shear), written into `out[..ntens]`.
pub fn strain_to_host(h: Hypothesis, m: &Sym, out: &mut [f64]) {
    for (i, &k) in h.mandel_indices().iter().enumerate() {
        out[i] = -m[k] * if h.is_shear(i) { SQRT2 } else { 1.0 };
    }
}

/// The model tangent (Mandel) as the host's 3D or plane-strain DDSDDE, column-major
/// `ntens × ntens` into `out`. Signs cancel; a shear row carries 1/√2 (tensor stress) and a
/// shear column 1/√2 (engineering strain).
pub fn tangent_to_host(h: Hypothesis, c: &Tangent, out: &mut [f64]) {
    debug_assert!(h != Hypothesis::PlaneStress, "use plane_stress_tangent");
    let idx = h.mandel_indices();
    let n = idx.len();
    let w = |i: usize| if h.is_shear(i) { 1.0 / SQRT2 } else { 1.0 };
    for j in 0..n {
        for i in 0..n {
            out[j * n + i] = w(i) * w(j) * c[(idx[i], idx[j])];
        }
    }
}

/// The plane-stress (condensed) DDSDDE, column-major 3×3, from the full model tangent:
/// `D_ab - D_a3 D_3b / D_33` with `a, b` in (11, 22, 12). Returns `false` (and writes
/// nothing) when `D_33` vanishes.
pub fn plane_stress_tangent(c: &Tangent, out: &mut [f64]) -> bool {
    let mut full = [0.0; 16];
    tangent_to_host(Hypothesis::PlaneStrain, c, &mut full);
    let d = |i: usize, j: usize| full[j * 4 + i];
    let d33 = d(2, 2);
    if d33.abs() < f64::MIN_POSITIVE || !d33.is_finite() {
        return false;
    }
    let keep = [0usize, 1, 3];
    for (jj, &j) in keep.iter().enumerate() {
        for (ii, &i) in keep.iter().enumerate() {
            out[jj * 3 + ii] = d(i, j) - d(i, 2) * d(2, j) / d33;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{elastic_tangent, Params};

    #[test]
    fn elastic_ddsdde_is_the_textbook_matrix() {
        let par = Params::quartz_sand();
        let c = elastic_tangent(&par, 0.0);
        let mut d = [0.0; 36];
        tangent_to_host(Hypothesis::Tridimensional, &c, &mut d);
        let (k, g) = (par.k, par.g);
        for j in 0..6 {
            for i in 0..6 {
                let expect = match (i < 3, j < 3) {
                    (true, true) => {
                        k + if i == j {
                            4.0 / 3.0 * g
                        } else {
                            -2.0 / 3.0 * g
                        }
                    }
                    (false, false) if i == j => g,
                    _ => 0.0,
                };
                assert!((d[j * 6 + i] - expect).abs() < 1e-6 * k, "({i},{j})");
            }
        }
        // Plane stress: E/(1-ν²) [[1, ν], [ν, 1]] and G.
        let mut ps = [0.0; 9];
        assert!(plane_stress_tangent(&c, &mut ps));
        let e = 9.0 * k * g / (3.0 * k + g);
        let nu = (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g));
        assert!((ps[0] - e / (1.0 - nu * nu)).abs() < 1e-6 * k);
        assert!((ps[3] - nu * e / (1.0 - nu * nu)).abs() < 1e-6 * k);
        assert!((ps[8] - g).abs() < 1e-6 * k);
    }

    #[test]
    fn conversions_round_trip() {
        for h in [
            Hypothesis::Tridimensional,
            Hypothesis::PlaneStrain,
            Hypothesis::PlaneStress,
        ] {
            let v: Vec<f64> = (0..h.ntens()).map(|i| 1.0 + i as f64).collect();
            let mut back = vec![0.0; h.ntens()];
            stress_to_host(h, &stress_from_host(h, &v), &mut back);
            assert_eq!(v, back);
            strain_to_host(h, &strain_from_host(h, &v), &mut back);
            for (a, b) in v.iter().zip(&back) {
                assert!((a - b).abs() < 1e-15);
            }
        }
        // Tension positive 11 becomes compression negative; γ12 = 2 ε12.
        let m = strain_from_host(Hypothesis::Tridimensional, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
        assert_eq!(m[0], -1.0);
        assert!((m[5] + SQRT2).abs() < 1e-15); // √2 ε12 with ε12 = -1 in compression sign
    }
}
