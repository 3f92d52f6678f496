//! Discretisation error from three grids: the observed order, the Richardson-extrapolated
//! value and the grid convergence index (GCI) of Roache (1994), by the procedure of Celik
//! et al. (2008, *J. Fluids Eng.* 130, 078001; the one ASME V&V 20 adopts), which allows
//! refinement ratios that differ between the two pairs.
//!
//! Grids 1 (finest), 2, 3 (coarsest) of representative sizes h1 < h2 < h3 give the figure
//! φ1, φ2, φ3. With `r21 = h2/h1`, `r32 = h3/h2`, `ε21 = φ2 - φ1`, `ε32 = φ3 - φ2` and
//! `s = sign(ε32/ε21)`, the observed order solves
//! `p = |ln|ε32/ε21| + q(p)| / ln r21`, `q(p) = ln((r21^p - s) / (r32^p - s))` (by fixed-point
//! iteration), the extrapolated value is `φext = (r21^p φ1 - φ2) / (r21^p - 1)` and the
//! fine-grid index `GCI21 = 1.25 |(φ1 - φ2)/φ1| / (r21^p - 1)`. `s < 0` is oscillatory
//! convergence: the procedure still gives numbers, but they are not an error band. Nor are
//! they where the differences are monotone but do not shrink: the absolute value in `p`
//! turns a finest pair that differs more (per unit of ln r) than the coarser pair into a
//! positive order, though the grids diverge; that case is flagged `diverging`.
//!
//! Shared by the mill's mesh study and the band study (the driver's benches) and its tests
//! (`driver/tests/convergence.rs`), which include this file.

#![allow(dead_code)] // each includer uses part of it

/// What three grids say of one figure.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ThreeGrids {
    /// Observed order of convergence.
    pub order: f64,
    /// Richardson-extrapolated value.
    pub extrapolated: f64,
    /// Grid convergence index of the finest grid, relative (0.03 = 3 %).
    pub gci_fine: f64,
    /// The same of the middle grid.
    pub gci_coarse: f64,
    /// `GCI32 / (r21^p GCI21)`: near 1 when the grids are in the asymptotic range.
    pub asymptotic_ratio: f64,
    /// The differences change sign between the pairs (oscillatory convergence).
    pub oscillatory: bool,
    /// Monotone, but the finest pair differs no less than the coarser one, per unit of the
    /// logarithm of its ratio (`|ε21| / ln r21 >= |ε32| / ln r32`): the figure is not
    /// converging, whatever order the formula gives.
    pub diverging: bool,
    /// Relative change of the finest pair, |φ1 - φ2| / |φ1|.
    pub finest_change: f64,
    /// Whether the grids look asymptotic: monotone convergence (not diverging) with an
    /// observed order in [`ORDER_RANGE`]. Otherwise `gci_fine` is no error band.
    pub asymptotic: bool,
    /// The band Roache gives where the order cannot be trusted: the finest pair's change
    /// with order 1 and safety factor 3, `3 |(φ1 - φ2)/φ1| / (r21 - 1)`.
    pub conservative_gci: f64,
}

/// Observed orders taken as asymptotic; outside it (or oscillating) the GCI is replaced by
/// the conservative band. The elements here are second order in displacement, first in
/// stress and strain; an order far beyond 2 says the differences are not yet a power law.
pub const ORDER_RANGE: [f64; 2] = [0.5, 4.0];

/// The safety factor of the GCI for three grids.
pub const SAFETY: f64 = 1.25;

/// The three-grid estimate from sizes `h` and figures `phi`, finest first. `None` when a
/// value is not finite, the sizes do not grow, the two finest grids agree exactly (no
/// error to estimate) or the order iteration does not settle on a positive order.
pub fn three_grids(h: [f64; 3], phi: [f64; 3]) -> Option<ThreeGrids> {
    if phi.iter().chain(&h).any(|v| !v.is_finite()) || !(h[0] > 0.0 && h[0] < h[1] && h[1] < h[2]) {
        return None;
    }
    let (r21, r32) = (h[1] / h[0], h[2] / h[1]);
    let (e21, e32) = (phi[1] - phi[0], phi[2] - phi[1]);
    if e21 == 0.0 || e32 == 0.0 {
        return None;
    }
    let s = (e32 / e21).signum();
    let ln_ratio = (e32 / e21).abs().ln();
    let mut p = ln_ratio.abs() / r21.ln();
    let mut settled = false;
    for _ in 0..200 {
        let q = ((r21.powf(p) - s) / (r32.powf(p) - s)).ln();
        let next = (ln_ratio + q).abs() / r21.ln();
        if !next.is_finite() {
            return None;
        }
        if (next - p).abs() <= 1e-12 * next.max(1.0) {
            p = next;
            settled = true;
            break;
        }
        p = next;
    }
    if !settled || p <= 0.0 {
        return None;
    }
    let (a21, a32) = (r21.powf(p), r32.powf(p));
    let extrapolated = (a21 * phi[0] - phi[1]) / (a21 - 1.0);
    let gci_fine = SAFETY * (e21 / phi[0]).abs() / (a21 - 1.0);
    let gci_coarse = SAFETY * (e32 / phi[1]).abs() / (a32 - 1.0);
    let diverging = s > 0.0 && e21.abs() / r21.ln() >= e32.abs() / r32.ln();
    Some(ThreeGrids {
        order: p,
        extrapolated,
        gci_fine,
        gci_coarse,
        asymptotic_ratio: gci_coarse / (a21 * gci_fine),
        oscillatory: s < 0.0,
        diverging,
        finest_change: (e21 / phi[0]).abs(),
        asymptotic: s > 0.0 && !diverging && (ORDER_RANGE[0]..=ORDER_RANGE[1]).contains(&p),
        conservative_gci: 3.0 * (e21 / phi[0]).abs() / (r21 - 1.0),
    })
}
