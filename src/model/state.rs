//! What the return mapping and the schemes share: the state of a material point, the
//! numerical settings (with the scheme to use), and what an increment returns. Depends on
//! nothing else in the model.

use super::tensor::{Sym, Tangent};
use std::fmt;

/// State of one material point at the end of an increment (compression positive, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Stress σ (Pa), Mandel vector, compression positive.
    pub stress: Sym,
    /// Breakage `B` in `[0, 1)`.
    pub b: f64,
    /// Accumulated plastic volumetric (compaction) strain `Σ Δε_vp` (-).
    pub plastic_vol: f64,
    /// Accumulated plastic shear strain `Σ Δε_sp` (-).
    pub plastic_shear: f64,
    /// Breakage dissipation `Σ E_B ΔB` (J/m³).
    pub diss_breakage: f64,
    /// Compaction (rearrangement) dissipation `Σ p Δε_vp` (J/m³).
    pub diss_compaction: f64,
    /// Frictional dissipation `Σ q Δε_sp` (J/m³).
    pub diss_friction: f64,
    /// Elastic energy released where the point opened under tension (J/m³).
    pub diss_opening: f64,
}

impl State {
    /// An unbroken, stress-free state.
    pub fn virgin() -> Self {
        State::default()
    }
    /// An unbroken state at stress `stress` (compression positive).
    pub fn at_stress(stress: Sym) -> Self {
        State {
            stress,
            ..State::default()
        }
    }
    /// Total dissipation per unit volume (J/m³): the three dissipations of the model plus
    /// the energy released at openings.
    pub fn dissipation(&self) -> f64 {
        self.diss_breakage + self.diss_compaction + self.diss_friction + self.diss_opening
    }
}

/// Numerical settings of the local integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Tolerance on the scaled residuals of the return mapping (yield function value, and
    /// strain residuals relative to the strain scale). Default `1e-11`.
    pub tol: f64,
    /// Maximum Newton iterations. Default 60.
    pub max_iter: usize,
    /// The integration scheme. Default [`Scheme::Richardson`].
    pub scheme: Scheme,
    /// Accuracy of the error-controlled schemes: the largest accepted estimate of the local
    /// error, relative in stress and absolute in B. Default [`DEFAULT_ACCURACY`].
    pub accuracy: f64,
}

/// Default accuracy of the error-controlled schemes, chosen from the work-precision
/// benchmark: at 0.4 % strain increments it meets 0.2 % in stress and 5e-4 in B on the four
/// reference paths at no more cost than backward Euler with a forward-difference tangent.
pub const DEFAULT_ACCURACY: f64 = 5e-3;

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-11,
            max_iter: 60,
            scheme: Scheme::default(),
            accuracy: DEFAULT_ACCURACY,
        }
    }
}

impl Settings {
    /// Plain backward Euler (one step per increment), other settings default.
    pub fn backward_euler() -> Self {
        Settings {
            scheme: Scheme::BackwardEuler,
            ..Settings::default()
        }
    }
}

/// What happened in an increment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The trial state was admissible.
    Elastic,
    /// The return mapping ran (crushing cap and/or friction cone).
    Plastic,
    /// The elastic trial mean stress was not positive: the point is stress free.
    Open,
}

/// The result of a successful increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// The state at the end of the increment.
    pub state: State,
    /// `dσ/dΔε` (Mandel), when asked for. For an open point this is the exact tangent, zero.
    pub tangent: Option<Tangent>,
    /// What kind of step it was.
    pub outcome: Outcome,
    /// Newton iterations used (0 for elastic and open steps).
    pub iterations: usize,
    /// When asked for: `d(σ, B)/d(σ_n, B_n, Δε)` (7 × 13, Mandel), the sensitivities that
    /// chain steps into the consistent tangent of a composite scheme.
    pub jacobian: Option<StepJacobian>,
}

/// `d(σ, B)/d(σ_n, B_n, Δε)` of a step: rows σ (6) and B; columns σ_n (6), B_n, Δε (6).
pub type StepJacobian = nalgebra::SMatrix<f64, 7, 13>;

/// Why an increment could not be integrated. The state is never modified on error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegrationError {
    /// The strain increment holds a NaN or an infinity.
    NonFiniteIncrement,
    /// The incoming stress holds a NaN or an infinity.
    NonFiniteStress,
    /// The incoming breakage is outside `[0, 1)`.
    BreakageOutOfRange(f64),
    /// The update overflowed (absurd but finite input): the host's state is kept.
    Overflow,
    /// A non-local material's averaged breakage energy (J/m³) is not a finite, non-negative
    /// energy.
    NonFiniteField(f64),
    /// The return mapping did not converge.
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// Largest scaled residual left.
        residual: f64,
    },
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IntegrationError::NonFiniteIncrement => {
                write!(f, "the strain increment is not finite")
            }
            IntegrationError::NonFiniteStress => write!(f, "the incoming stress is not finite"),
            IntegrationError::Overflow => write!(f, "the update overflowed"),
            IntegrationError::NonFiniteField(v) => write!(
                f,
                "the averaged breakage energy {v} J/m^3 of the field variable is not a finite, \
                 non-negative energy"
            ),
            IntegrationError::BreakageOutOfRange(b) => {
                write!(f, "the incoming breakage B = {b} is outside [0, 1)")
            }
            IntegrationError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "the return mapping did not converge in {iterations} iterations \
                 (scaled residual {residual:e})"
            ),
        }
    }
}

impl std::error::Error for IntegrationError {}

/// The integration scheme of [`crate::model::integrate`]. A word wide, so that
/// [`Settings`] has no padding: copying padding bytes cost the UMAT's elastic call a
/// store-forwarding stall on every copy of its settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u64)]
pub enum Scheme {
    /// One backward-Euler step.
    BackwardEuler,
    /// The elastic part to the yield surface, then one backward-Euler step.
    SplitAtOnset,
    /// Error-controlled backward-Euler sub-steps (pairs of half steps kept).
    Substepping,
    /// Error-controlled, Richardson-extrapolated backward Euler (the default).
    #[default]
    Richardson,
}
