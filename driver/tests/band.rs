//! The band test of non-local breakage (MODEL.md, "Non-local breakage"): the oedometric
//! specimen of `breakage_driver::band` through the breakage VUMAT, local and non-local
//! (R = 0.84 mm = 1 d50 of the mill's feed, m = 1, EB averaged every step), the band's width
//! measured as the microscale of the plastic shear strain field (see the module). The study
//! on the finer mesh, with the three-grid estimate, is `cargo bench -p breakage-driver
//! --bench band` (README, "Non-local breakage").

use breakage_driver::band::{oedometer, Averaged, Outcome};

/// Whether the non-local band on the finer mesh is regularised against the local one of the
/// same mesh: at least 2.5 times as wide, and no thinner than on the coarser mesh by more
/// than the local band thins.
fn regularised(
    coarse: &Outcome,
    fine: &Outcome,
    local_coarse: &Outcome,
    local_fine: &Outcome,
) -> bool {
    let thinning = |a: &Outcome, b: &Outcome| b.microscale / a.microscale;
    fine.microscale > 2.5 * local_fine.microscale
        && thinning(coarse, fine) > thinning(local_coarse, local_fine)
}

#[test]
fn the_local_band_follows_the_element_and_the_non_local_band_does_not() {
    let set = Averaged {
        m: 1.0,
        interval: 1,
        threads: 0,
    };
    let local = [12, 24, 48].map(|n| oedometer(n, 0.0, &set));
    let nonlocal = [12, 24].map(|n| oedometer(n, 0.84e-3, &set));
    let mm = |o: &Outcome| 1e3 * o.microscale;
    let widths = (local.each_ref().map(mm), nonlocal.each_ref().map(mm));
    // Local: the bands thin with the element (0.48, 0.35, 0.19 mm on h = 0.33, 0.17, 0.083
    // mm) while the dissipation hardly moves (80.31, 80.38, 80.33 J/m).
    assert!(
        local[2].microscale < 0.75 * local[1].microscale
            && local[1].microscale < 0.8 * local[0].microscale,
        "{widths:?}"
    );
    assert!((local[2].dissipation - local[1].dissipation).abs() < 0.01 * local[2].dissipation);
    // Non-local: 1.18 and 1.01 mm (1.04 mm on 48 x 96, the bench), three times the local
    // band of the same mesh.
    assert!(
        regularised(&nonlocal[0], &nonlocal[1], &local[0], &local[1]),
        "{widths:?}"
    );
    // The criterion fails for the local material (R = 0) against itself.
    assert!(!regularised(&local[0], &local[1], &local[0], &local[1]));
    assert!((nonlocal[1].dissipation - local[1].dissipation).abs() < 0.01 * local[1].dissipation);
    // No point failed its return on these meshes, and every run crushed and sheared.
    assert!(
        nonlocal.iter().all(|o| o.failures == 0),
        "{:?}",
        nonlocal.map(|o| o.failures)
    );
    assert!(local.iter().chain(&nonlocal).all(|o| o.esp.0 > 0.05));
}
