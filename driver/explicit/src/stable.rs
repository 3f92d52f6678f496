//! The stable time step and the material's effective modulus that sets it: ABAQUS/Explicit's
//! estimate for a VUMAT (the moduli an increment shows) and the stiffness ratio the solver
//! keeps per element.

use crate::params::SolverParams;

/// One increment's effective modulus counts up to this many times the first dilatational
/// modulus (a guard against increments whose stress change is not a stiffness).
pub const MODULUS_CAP: f64 = 10.0;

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
pub fn stiffness_ratio(dsig: &[f64; 4], deps: &[f64; 4], moduli0: (f64, f64)) -> Option<f64> {
    let (work, elastic) = stiffness_terms(dsig, deps, moduli0)?;
    let r = work / elastic;
    (elastic > 0.0 && r.is_finite()).then_some(r)
}

/// The two sides of [`stiffness_ratio`]: the material's `max(Δσ : Δε, 0)` and the elastic
/// law's `Δε : C Δε` (`None` for an increment too small to tell).
#[inline]
pub fn stiffness_terms(
    dsig: &[f64; 4],
    deps: &[f64; 4],
    (k0, g0): (f64, f64),
) -> Option<(f64, f64)> {
    let norm2 = deps[0] * deps[0] + deps[1] * deps[1] + deps[2] * deps[2] + 2.0 * deps[3] * deps[3];
    if norm2.is_nan() || norm2 <= 1e-28 {
        return None;
    }
    let work = dsig[0] * deps[0] + dsig[1] * deps[1] + dsig[2] * deps[2] + 2.0 * dsig[3] * deps[3];
    let tr = deps[0] + deps[1] + deps[2];
    let vol = tr * tr / 3.0;
    let elastic = 3.0 * k0 * vol + 2.0 * g0 * (norm2 - vol);
    Some((work.max(0.0), elastic))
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
}
