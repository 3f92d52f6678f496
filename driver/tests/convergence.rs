//! The three-grid procedure of the mesh studies (observed order, Richardson extrapolation,
//! Roache's GCI by Celik et al. 2008): its tests, in the file the benches include.

#[path = "studies/convergence.rs"]
mod convergence;

use convergence::*;

#[test]
fn an_exact_power_law_gives_its_order_and_limit() {
    // φ(h) = 2 + 0.3 h^1.7 on grids refined by 1.5 and then 4/3 (6 x 48, 9 x 72, 12 x 96).
    let f = |h: f64| 2.0 + 0.3 * h.powf(1.7);
    let h = [1.0 / 12.0, 1.0 / 9.0, 1.0 / 6.0];
    let g = three_grids(h, h.map(f)).unwrap();
    assert!((g.order - 1.7).abs() < 1e-9, "{g:?}");
    assert!((g.extrapolated - 2.0).abs() < 1e-12, "{g:?}");
    assert!(!g.oscillatory && !g.diverging && g.asymptotic);
    // The fine-grid GCI is 1.25 times the true relative error of φ1 (here small, the
    // error relative to φ1 and to the limit nearly the same).
    let true_rel = (f(h[0]) - 2.0) / f(h[0]);
    assert!(
        (g.gci_fine / (SAFETY * true_rel) - 1.0).abs() < 1e-9,
        "{g:?}"
    );
    // In the asymptotic range the two indices are consistent.
    assert!(
        (g.asymptotic_ratio - f(h[0]) / f(h[1])).abs() < 1e-9,
        "{g:?}"
    );
}

#[test]
fn a_constant_ratio_is_richardson() {
    // Ratio 2, second order: p = ln(ε32/ε21)/ln 2 directly.
    let phi = [1.01, 1.04, 1.16];
    let g = three_grids([1.0, 2.0, 4.0], phi).unwrap();
    assert!((g.order - 2.0).abs() < 1e-12);
    assert!((g.extrapolated - 1.0).abs() < 1e-12);
    assert!((g.gci_fine - 1.25 * 0.03 / 1.01 / 3.0).abs() < 1e-12);
}

#[test]
fn oscillation_and_degenerate_input_are_flagged() {
    let g = three_grids([1.0, 2.0, 4.0], [1.0, 1.1, 0.9]).unwrap();
    assert!(g.oscillatory && !g.asymptotic);
    assert!((g.conservative_gci - 0.3).abs() < 1e-12);
    assert!(!g.diverging);
    assert!(three_grids([1.0, 2.0, 4.0], [1.0, 1.0, 1.2]).is_none());
    assert!(three_grids([1.0, 2.0, 4.0], [f64::NAN, 1.0, 1.2]).is_none());
    assert!(three_grids([2.0, 1.0, 4.0], [1.0, 1.1, 1.3]).is_none());
}

#[test]
fn differences_that_grow_towards_the_fine_grid_are_diverging() {
    // The plain fully integrated element's moment on 9 x 72, 12 x 96, 16 x 128 (N m/m):
    // 847, 839, 813. Celik's |ln| gives an order near 4 and a GCI of 2 %, but the finest
    // pair moved three times as far as the coarser one.
    let h = [1.0 / 16.0, 1.0 / 12.0, 1.0 / 9.0];
    let g = three_grids(h, [813.0, 839.0, 847.0]).unwrap();
    assert!(g.diverging && !g.oscillatory && !g.asymptotic, "{g:?}");
    assert!(
        g.gci_fine < 0.03,
        "the formula's own number is small: {g:?}"
    );
    // A power law that converges on the same grids is not.
    let f = |h: f64| 800.0 + 2000.0 * h * h;
    let g = three_grids(h, h.map(f)).unwrap();
    assert!(!g.diverging && g.asymptotic, "{g:?}");
    // Equal differences at a constant ratio: not converging either (order 0 is no
    // positive order: no estimate at all).
    assert!(three_grids([1.0, 2.0, 4.0], [1.0, 1.1, 1.2]).is_none_or(|g| g.diverging));
}
