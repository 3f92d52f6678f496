//! The model's closed forms at a stress state: the free energy, the breakage energy, the
//! degraded moduli, the yield function and the elastic strain. The return mapping and the
//! schemes build on them; they know neither.

use super::params::Params;
use super::tensor::{self, Sym};

/// Free energy per unit volume `Ψ` (J/m³) of a stress state (compression positive) at
/// breakage `b`.
pub fn free_energy(par: &Params, sig: &Sym, b: f64) -> f64 {
    let (p, q) = tensor::stress_invariants(sig);
    (p * p / par.k + q * q / (3.0 * par.g)) / (2.0 * (1.0 - par.theta * b))
}

/// Breakage energy `E_B = -∂Ψ/∂B` (J/m³) of a stress state at breakage `b`.
pub fn breakage_energy(par: &Params, sig: &Sym, b: f64) -> f64 {
    let w = 1.0 - par.theta * b;
    par.theta * free_energy(par, sig, b) / w
}

/// The degraded elastic moduli `((1-ϑB) K, (1-ϑB) G)` (Pa) at breakage `b`.
pub fn elastic_moduli(par: &Params, b: f64) -> (f64, f64) {
    let w = 1.0 - par.theta * b;
    (w * par.k, w * par.g)
}

/// Yield function `y` (dimensionless; `y ≤ 0` is admissible) of a stress state with `p > 0`.
/// Returns `+∞` for `p ≤ 0` with `q > 0` (outside the cone) and `-1` at the stress-free apex.
/// A non-local material ([`Params::drive`]) reads its driving force `E_B*` in place of `E_B`.
pub fn yield_value(par: &Params, sig: &Sym, b: f64) -> f64 {
    let (p, q) = tensor::stress_invariants(sig);
    if p <= 0.0 {
        return if q > 0.0 { f64::INFINITY } else { -1.0 };
    }
    let eb = par.driving(breakage_energy(par, sig, b)).0;
    (1.0 - b).powi(2) * eb / par.ec + (q / (par.m * p)).powi(2) - 1.0
}

/// Elastic strain `ε_e` (compression positive) that carries the stress `sig` at breakage `b`.
pub fn elastic_strain(par: &Params, sig: &Sym, b: f64) -> Sym {
    let w = 1.0 - par.theta * b;
    let p = tensor::trace(sig) * (1.0 / 3.0);
    let s = tensor::deviator(sig);
    // Two divisions, independent of the stress (they overlap), not one a component.
    let (inv_k, inv_g) = (1.0 / (3.0 * w * par.k), 1.0 / (2.0 * w * par.g));
    tensor::identity() * (p * inv_k) + s * inv_g
}
