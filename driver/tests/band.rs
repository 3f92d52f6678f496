//! The band test of non-local breakage (docs/nonlocal.md): the oedometric
//! specimen of `driver/tests/studies/band.rs` through the breakage VUMAT, local and non-local
//! (R = 0.84 mm = 1 d50 of the mill's feed, m = 1, EB averaged every step element by
//! element, the stable step's safety factor 0.6: `band::solver_default`), the band's width
//! measured as the microscale of the plastic shear strain field (see the module). The criterion: on the two finest meshes the non-local band's
//! width and the dissipation agree within 2 %; the local band follows the element and fails
//! it. The study with its three-grid estimate is `cargo bench -p breakage-driver --bench
//! band` (docs/nonlocal.md).

#[path = "studies/band.rs"]
mod band;

use band::{oedometer, Averaged, Outcome};

/// Relative difference of `f` between the finer run `b` and the coarser `a`.
fn change(a: &Outcome, b: &Outcome, f: impl Fn(&Outcome) -> f64) -> f64 {
    (f(b) - f(a)).abs() / f(b).abs()
}

/// The criterion on a coarse and a fine run: width and dissipation within 2 %.
fn converged(coarse: &Outcome, fine: &Outcome) -> bool {
    change(coarse, fine, |o| o.microscale) < 0.02 && change(coarse, fine, |o| o.dissipation) < 0.02
}

/// The weaker zone is the same square on every mesh.
#[test]
fn the_weak_zone_is_one_square_on_every_mesh() {
    for (n, want) in [(12, 1), (24, 4), (48, 16), (6, 1)] {
        let v = band::weak_elements(n, 2 * n);
        assert_eq!(v.len(), want, "{n}");
        let area = v.len() as f64 * (band::W / n as f64).powi(2);
        if n >= 12 {
            assert!((area - band::WEAK * band::WEAK).abs() < 1e-12 * area);
        }
        // Left column first, at mid-height.
        assert_eq!(v[0], n * n);
    }
}

/// The tests that take more than a few seconds (steady states, whole studies, every thread
/// count): `cargo test-fast` skips this module, the full suite runs it.
mod slow {
    use super::*;

    #[test]
    fn the_non_local_band_converges_and_the_local_band_follows_the_element() {
        let set = Averaged {
            m: 1.0,
            interval: 1,
            threads: 0,
            per_element: true,
            solver: band::solver_default(),
        };
        let local = [24, 48].map(|n| oedometer(n, 0.0, &set));
        let nonlocal = [24, 48].map(|n| oedometer(n, 0.84e-3, &set));
        let mm = |o: &Outcome| 1e3 * o.microscale;
        let widths = (local.each_ref().map(mm), nonlocal.each_ref().map(mm));
        // Non-local (safety 0.6): 0.804 and 0.798 mm (0.75 %), 80.308 and 80.363 J/m.
        assert!(converged(&nonlocal[0], &nonlocal[1]), "{widths:?}");
        // Local: the band thins with the element (0.344 and 0.202 mm), the criterion fails,
        // while the dissipation hardly moves (80.317 and 80.340 J/m).
        assert!(
            local[1].microscale < 0.75 * local[0].microscale,
            "{widths:?}"
        );
        assert!(!converged(&local[0], &local[1]), "{widths:?}");
        assert!(change(&local[0], &local[1], |o| o.dissipation) < 0.01);
        // The non-local band is wider than the local one of the same mesh, more so on the finer.
        assert!(
            nonlocal[1].microscale > 3.0 * local[1].microscale,
            "{widths:?}"
        );
        // Every run crushed and sheared; a return failed at most in a handful of calls.
        assert!(
            nonlocal.iter().all(|o| o.failures <= 10),
            "{:?}",
            nonlocal.map(|o| o.failures)
        );
        assert!(local.iter().chain(&nonlocal).all(|o| o.esp.0 > 0.05));
    }
}
