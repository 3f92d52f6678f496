//! The breakage model (Einav 2007; Nguyen & Einav 2009): physics only.
//!
//! Compression is positive throughout this module, tensors are Mandel vectors
//! ([`tensor`]), and nothing here knows about any host's ordering or signs.
//!
//! # Equations
//!
//! Free energy, with elastic volumetric and shear strains `ε_ve`, `ε_se`:
//!
//! ```text
//! Ψ   = (1 - ϑB) [ ½ K ε_ve² + 3/2 G ε_se² ]
//! σ   = (1 - ϑB) [ K ε_ve I + 2G e_e ]          p = (1-ϑB) K ε_ve,  q = 3 (1-ϑB) G ε_se
//! E_B = -∂Ψ/∂B = ϑ [ ½ K ε_ve² + 3/2 G ε_se² ]
//! y   = (1-B)² E_B / E_c + (q / (M p))² - 1 ≤ 0
//! ```
//!
//! Flow rules with the multiplier `dλ ≥ 0` (here scaled, `λ = dλ / E_c`, dimensionless):
//!
//! ```text
//! dB     = 2 λ (1-B)² cos²ω
//! dε_vp  = 2 λ (1-B)² E_B sin²ω / p
//! dε_sp  = 2 λ E_c q / (M p)²
//! ```
//!
//! The plastic deviatoric flow is radial, so the backward-Euler return keeps the direction
//! `N` of the trial elastic strain deviator and reduces to four scalar unknowns
//! `X = (ε_ve, ε_se, B, λ)` with the residuals
//!
//! ```text
//! R_v = ε_ve - ε_ve^tr + 2λ(1-B)² E_B sin²ω / ((1-ϑB) K ε_ve)
//! R_s = ε_se - ε_se^tr + 6λ E_c G ε_se / (M² (1-ϑB) K² ε_ve²)
//! R_B = B - B_n - 2λ(1-B)² cos²ω
//! R_y = (1-B)² E_B / E_c + (3 G ε_se / (M K ε_ve))² - 1
//! ```
//!
//! solved by Newton's method with the analytic Jacobian `J = ∂R/∂X`. The consistent
//! tangent follows from the implicit-function theorem on the same system:
//! `dX/dε^tr = J⁻¹ ∂(-R)/∂ε^tr`. It is not symmetric, because the flow is not associated.
//!
//! Each step dissipates `D = E_B ΔB + p Δε_vp + q Δε_sp = 2 E_c λ (y + 1) = 2 E_c λ`,
//! reported as breakage, compaction and friction parts.
//!
//! # Non-local breakage
//!
//! A non-local material ([`Params::drive`], [`Drive`]) is given the neighbourhood's average
//! `E_B_bar` of the breakage energy for the increment, held fixed, and reads the driving
//! force `E_B* = max(0, (1 - m) E_B + m E_B_bar)` in place of `E_B` in the yield function
//! (so in `P_y` below, with `∂E_B*/∂E_B = 1 - m`). The flow rules, the stress, the free
//! energy, `E_B` and the three dissipations stay local: a step dissipates
//! `E_B ΔB + p Δε_vp + q Δε_sp = 2 λ ((1-B)² E_B + E_c (q/(Mp))²) ≥ 0`, which differs from
//! `2 E_c λ` where `E_B* ≠ E_B`. (With `E_B*` in `dε_vp` as well, a point beside crushed
//! ones has no return: `x (x_tr - x)` cannot exceed `x_tr²/4`, less than the compaction the
//! neighbourhood's drive asks for; with the local `E_B` there, `y(λ)` falls from `y_tr > 0`
//! to `-1` along the path of [`return_map`]'s bracketed solve, so a return always exists.)
//! Its crushing steps take the reduced Newton of the local material with `E_B*` in `f_y`
//! (one point at a time: the interleaved batch is the local material's), and the full
//! Newton where that fails or ends where `E_B*` would be clipped to zero.
//!
//! Where the elastic trial mean stress is not positive, the point opens: the stress is zero,
//! `B` is kept, and the elastic (deviatoric) energy stored at the moment the elastic trial
//! path crosses `p = 0` is released as a fourth, separately reported dissipation.

//!
//! # Modules, in the order they depend on each other
//!
//! [`params`] and [`tensor`], then [`state`] (the point's state, the settings, what an
//! increment returns), then [`return_map`] (one backward-Euler step), then [`scheme`] (the
//! composite schemes built from those steps, and the split fallback of explicit hosts).

pub mod energy;
mod lanes;
pub mod params;
pub mod return_map;
pub mod scheme;
pub mod state;
pub mod tensor;

pub use energy::{breakage_energy, elastic_moduli, elastic_strain, free_energy, yield_value};
pub use params::{Drive, ParamError, ParamId, Params, MAX_M, MAX_MODULUS};
pub use return_map::{backward_euler, elastic_compliance, elastic_tangent, ElasticStep};
pub use scheme::{integrate, integrate_split};
pub use state::{
    IntegrationError, Outcome, Scheme, Settings, State, StepJacobian, Update, DEFAULT_ACCURACY,
};
pub use tensor::{Sym, Tangent};
