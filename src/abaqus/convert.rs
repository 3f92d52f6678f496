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

/// Host vector (tension positive) to model Mandel vector (compression positive), for a host
/// whose component `i` is Mandel component `idx[i]`, the first `ndi` direct; a shear value
/// is multiplied by `shear` (√2 for a tensor component, 1/√2 for an engineering strain).
fn gather(idx: &[usize], ndi: usize, v: &[f64], shear: f64) -> Sym {
    let mut m = Sym::zeros();
    for (i, &k) in idx.iter().enumerate() {
        m[k] = -v[i] * if i >= ndi { shear } else { 1.0 };
    }
    m
}

/// The inverse of [`gather`], into `out[..idx.len()]`.
fn scatter(idx: &[usize], ndi: usize, m: &Sym, shear: f64, out: &mut [f64]) {
    let inv = 1.0 / shear;
    for (i, &k) in idx.iter().enumerate() {
        out[i] = -m[k] * if i >= ndi { inv } else { 1.0 };
    }
}

/// Host stress (tension positive, tensor shear) to model stress (compression positive).
/// Components the host does not carry are zero.
pub fn stress_from_host(h: Hypothesis, s: &[f64]) -> Sym {
    gather(h.mandel_indices(), h.ndi(), s, SQRT2)
}

/// Model stress to host stress, written into `out[..ntens]`.
pub fn stress_to_host(h: Hypothesis, m: &Sym, out: &mut [f64]) {
    scatter(h.mandel_indices(), h.ndi(), m, SQRT2, out)
}

/// Host strain (tension positive, engineering shear) to model strain.
pub fn strain_from_host(h: Hypothesis, e: &[f64]) -> Sym {
    gather(h.mandel_indices(), h.ndi(), e, 1.0 / SQRT2)
}

/// Model strain to host strain (engineering shear), written into `out[..ntens]`.
pub fn strain_to_host(h: Hypothesis, m: &Sym, out: &mut [f64]) {
    scatter(h.mandel_indices(), h.ndi(), m, 1.0 / SQRT2, out)
}

/// ABAQUS/Explicit (VUMAT) layouts: order 11, 22, 33, 12, 23, 31 in 3D and 11, 22, 33, 12
/// in 2D; tensor shear for stresses and strains alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExplicitLayout {
    /// (ndir, nshr) = (3, 3).
    Tridimensional,
    /// (ndir, nshr) = (3, 1): plane strain, axisymmetry, or plane stress (chosen by name).
    TwoDimensional,
}

const VUMAT_3D: [usize; 6] = [0, 1, 2, 5, 3, 4];
const VUMAT_2D: [usize; 4] = [0, 1, 2, 5];

impl ExplicitLayout {
    /// From ndir and nshr; `None` when unsupported.
    pub fn from_ndir_nshr(ndir: i32, nshr: i32) -> Option<Self> {
        match (ndir, nshr) {
            (3, 3) => Some(ExplicitLayout::Tridimensional),
            (3, 1) => Some(ExplicitLayout::TwoDimensional),
            _ => None,
        }
    }
    /// ndir + nshr.
    pub fn ncomp(self) -> usize {
        self.indices().len()
    }
    fn indices(self) -> &'static [usize] {
        match self {
            ExplicitLayout::Tridimensional => &VUMAT_3D,
            ExplicitLayout::TwoDimensional => &VUMAT_2D,
        }
    }
    /// Host stress or strain (tension positive, tensor shear) to the model.
    pub fn to_model(self, v: &[f64]) -> Sym {
        gather(self.indices(), 3, v, SQRT2)
    }
    /// Model stress or strain to the host, into `out[..ncomp]`.
    pub fn from_model(self, m: &Sym, out: &mut [f64]) {
        scatter(self.indices(), 3, m, SQRT2, out)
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

/// An isotropic tangent with bulk and shear moduli `k`, `g` (Pa) as the host's 3D or
/// plane-strain DDSDDE, column-major `ntens × ntens` into `out`: `k - 2g/3 + 2g δij` on the
/// direct block and `g` on the (engineering) shear diagonal. The same matrix as
/// [`tangent_to_host`] of the Mandel form `3k I⊗I/3 + 2g P`, without forming it.
pub fn isotropic_to_host(h: Hypothesis, k: f64, g: f64, out: &mut [f64]) {
    debug_assert!(h != Hypothesis::PlaneStress, "use plane_stress_tangent");
    let n = h.ntens();
    let lam = k - 2.0 / 3.0 * g;
    out[..n * n].iter_mut().for_each(|v| *v = 0.0);
    for j in 0..n {
        for i in 0..n {
            if !h.is_shear(i) && !h.is_shear(j) {
                out[j * n + i] = lam + if i == j { 2.0 * g } else { 0.0 };
            }
        }
        if h.is_shear(j) {
            out[j * n + j] = g;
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
    fn the_isotropic_ddsdde_is_the_converted_elastic_tangent() {
        let par = Params::quartz_sand();
        let b = 0.37;
        let (k, g) = crate::model::elastic_moduli(&par, b);
        for h in [Hypothesis::Tridimensional, Hypothesis::PlaneStrain] {
            let n = h.ntens();
            let (mut a, mut e) = ([7.0; 36], [0.0; 36]);
            isotropic_to_host(h, k, g, &mut a);
            tangent_to_host(h, &elastic_tangent(&par, b), &mut e);
            for i in 0..n * n {
                assert!(
                    (a[i] - e[i]).abs() <= 1e-14 * k,
                    "{h:?} entry {i}: {} vs {}",
                    a[i],
                    e[i]
                );
            }
        }
    }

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

    #[test]
    fn explicit_order_and_tensor_shear() {
        // VUMAT 3D order 11, 22, 33, 12, 23, 31 with tensor shear; UMAT 11, 22, 33, 12, 13, 23
        // with engineering shear: the same tensor must map to the same model vector.
        let vumat = [1.0, 2.0, 3.0, 0.4, 0.5, 0.6]; // ε12 = 0.4, ε23 = 0.5, ε31 = 0.6
        let umat = [1.0, 2.0, 3.0, 0.8, 1.2, 1.0]; // γ12, γ13, γ23
        let a = ExplicitLayout::Tridimensional.to_model(&vumat);
        let b = strain_from_host(Hypothesis::Tridimensional, &umat);
        assert!((a - b).norm() < 1e-15);
        let mut back = [0.0; 6];
        ExplicitLayout::Tridimensional.from_model(&a, &mut back);
        assert!(back.iter().zip(&vumat).all(|(x, y)| (x - y).abs() < 1e-15));
        assert_eq!(
            ExplicitLayout::from_ndir_nshr(3, 1),
            Some(ExplicitLayout::TwoDimensional)
        );
        assert_eq!(ExplicitLayout::from_ndir_nshr(2, 1), None);
    }
}
