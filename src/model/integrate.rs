//! One increment of the breakage model: elastic predictor, backward-Euler return mapping,
//! tension cutoff and the consistent tangent. See the module documentation of
//! [`crate::model`] for the equations.

use super::params::Params;
use super::tensor::{self, Sym, Tangent};
use super::{breakage_energy, elastic_strain};
use nalgebra::{Matrix4, Vector4};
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
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-11,
            max_iter: 60,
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
}

/// Why an increment could not be integrated. The state is never modified on error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegrationError {
    /// The strain increment holds a NaN or an infinity.
    NonFiniteIncrement,
    /// The incoming stress holds a NaN or an infinity.
    NonFiniteStress,
    /// The incoming breakage is outside `[0, 1)`.
    BreakageOutOfRange(f64),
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

/// Elastic tangent `(1-ϑB) (K I⊗I + 2G P)` (Mandel).
pub fn elastic_tangent(par: &Params, b: f64) -> Tangent {
    let i = tensor::identity();
    (1.0 - par.theta * b)
        * (par.k * i * i.transpose() + 2.0 * par.g * tensor::deviatoric_projector())
}

const R23: f64 = 0.816_496_580_927_726; // sqrt(2/3)
const R32: f64 = 1.224_744_871_391_589; // sqrt(3/2)

/// Integrates one strain increment `dstrain` (compression positive, Mandel) from `state`.
///
/// Returns the end state, and the consistent tangent when `want_tangent` is set. On error
/// nothing is returned but the reason; `state` is borrowed immutably, so the caller's
/// state is untouched.
pub fn integrate(
    par: &Params,
    state: &State,
    dstrain: &Sym,
    settings: &Settings,
    want_tangent: bool,
) -> Result<Update, IntegrationError> {
    if !dstrain.iter().all(|v| v.is_finite()) {
        return Err(IntegrationError::NonFiniteIncrement);
    }
    if !state.stress.iter().all(|v| v.is_finite()) {
        return Err(IntegrationError::NonFiniteStress);
    }
    let b_n = state.b;
    if !(0.0..1.0).contains(&b_n) {
        return Err(IntegrationError::BreakageOutOfRange(b_n));
    }

    let eps_n = elastic_strain(par, &state.stress, b_n);
    let eps_tr = eps_n + dstrain;
    let x_tr = tensor::trace(&eps_tr);
    let e_tr = tensor::deviator(&eps_tr);
    let e_norm = e_tr.norm();
    let z_tr = R23 * e_norm;
    let w_n = 1.0 - par.theta * b_n;

    // Tension cutoff: no positive mean stress in the trial state.
    if x_tr < 0.0 || (x_tr == 0.0 && z_tr > 0.0) {
        return Ok(open_step(par, state, &eps_n, dstrain, want_tangent));
    }

    let y_tr = if x_tr > 0.0 {
        yield_of_strains(par, x_tr, z_tr, b_n)
    } else {
        -1.0 // x_tr == 0 and z_tr == 0: the stress-free apex itself.
    };
    if y_tr <= settings.tol {
        let mut new = *state;
        new.stress = w_n * (par.k * x_tr * tensor::identity() + 2.0 * par.g * e_tr);
        return Ok(Update {
            state: new,
            tangent: want_tangent.then(|| elastic_tangent(par, b_n)),
            outcome: Outcome::Elastic,
            iterations: 0,
        });
    }

    let local = Local {
        par,
        x_tr,
        z_tr,
        b_n,
        scale: x_tr.max(z_tr).max(par.crushing_strain()),
    };
    let (xs, jac, iterations) = local.solve(settings)?;
    let [x, z, b, lambda] = [xs[0], xs[1], xs[2], xs[3]];

    let w = 1.0 - par.theta * b;
    let n = if e_norm > 0.0 {
        e_tr / e_norm
    } else {
        Sym::zeros()
    };
    let i = tensor::identity();
    let sb = par.k * x * i + 2.0 * par.g * R32 * z * n;
    let stress = w * sb;
    let (p, q) = (w * par.k * x, 3.0 * w * par.g * z);
    let eb = breakage_energy(par, &stress, b);
    let (d_vp, d_sp, d_b) = (x_tr - x, z_tr - z, b - b_n);

    let mut new = *state;
    new.stress = stress;
    new.b = b;
    new.plastic_vol += d_vp;
    new.plastic_shear += d_sp;
    new.diss_breakage += eb * d_b;
    new.diss_compaction += p * d_vp;
    new.diss_friction += q * d_sp;
    debug_assert!(lambda >= 0.0);

    let tangent = if want_tangent {
        let lu = jac.lu();
        let c0 = lu.solve(&Vector4::new(1.0, 0.0, 0.0, 0.0));
        let c1 = lu.solve(&Vector4::new(0.0, 1.0, 0.0, 0.0));
        match (c0, c1) {
            (Some(c0), Some(c1)) => {
                // Gradient of unknown k with respect to the total strain.
                let grad = |k: usize| c0[k] * i + c1[k] * R23 * n;
                let ratio = if z_tr > 0.0 { z / z_tr } else { c1[1] };
                let pdev = tensor::deviatoric_projector();
                let c = -par.theta * sb * grad(2).transpose()
                    + w * (par.k * i * grad(0).transpose()
                        + 2.0 * par.g * R32 * n * grad(1).transpose()
                        + 2.0 * par.g * ratio * (pdev - n * n.transpose()));
                Some(c)
            }
            _ => {
                return Err(IntegrationError::NotConverged {
                    iterations,
                    residual: f64::NAN,
                })
            }
        }
    } else {
        None
    };

    Ok(Update {
        state: new,
        tangent,
        outcome: Outcome::Plastic,
        iterations,
    })
}

/// The opening step: stress free, breakage kept, and the elastic energy stored where the
/// elastic trial path crosses `p = 0` released (it is all deviatoric there).
fn open_step(
    par: &Params,
    state: &State,
    eps_n: &Sym,
    dstrain: &Sym,
    want_tangent: bool,
) -> Update {
    let x_n = tensor::trace(eps_n).max(0.0);
    let dx = tensor::trace(dstrain);
    // x_n + α dx = 0 at α0 in [0, 1]; dx < 0 here unless x_n = 0 already.
    let alpha0 = if x_n > 0.0 && dx < 0.0 {
        (x_n / -dx).min(1.0)
    } else {
        0.0
    };
    let e0 = tensor::deviator(&(eps_n + alpha0 * dstrain));
    let w = 1.0 - par.theta * state.b;
    let released = w * par.g * e0.dot(&e0); // 3/2 G w ε_s² = G w e:e
    let mut new = *state;
    new.stress = Sym::zeros();
    new.diss_opening += released;
    Update {
        state: new,
        tangent: want_tangent.then(Tangent::zeros),
        outcome: Outcome::Open,
        iterations: 0,
    }
}

fn yield_of_strains(par: &Params, x: f64, z: f64, b: f64) -> f64 {
    let a = (1.0 - b).powi(2);
    let e = par.theta * (0.5 * par.k * x * x + 1.5 * par.g * z * z);
    let kq = 3.0 * par.g / (par.m * par.k * x);
    a * e / par.ec + (kq * z).powi(2) - 1.0
}

/// The local backward-Euler system in the unknowns `(ε_ve, ε_se, B, λ)`.
struct Local<'a> {
    par: &'a Params,
    x_tr: f64,
    z_tr: f64,
    b_n: f64,
    /// Strain scale for the two strain residuals.
    scale: f64,
}

impl Local<'_> {
    /// Residuals and Jacobian at `xs = (x, z, b, λ)`.
    fn eval(&self, xs: &Vector4<f64>) -> (Vector4<f64>, Matrix4<f64>) {
        let p = self.par;
        let (x, z, b, l) = (xs[0], xs[1], xs[2], xs[3]);
        let (s2, c2, th) = (p.sin2, p.cos2, p.theta);
        let u = 1.0 - b;
        let a = u * u;
        let w = 1.0 - th * b;
        let e = th * (0.5 * p.k * x * x + 1.5 * p.g * z * z);
        let kq = 3.0 * p.g / (p.m * p.k * x);
        let rho = (kq * z).powi(2);

        let t0 = 2.0 * a * e * s2 / (w * p.k * x);
        let t1z = 6.0 * p.ec * p.g / (p.m * p.m * w * p.k * p.k * x * x);
        let t1 = t1z * z;

        let r = Vector4::new(
            x - self.x_tr + l * t0,
            z - self.z_tr + l * t1,
            b - self.b_n - 2.0 * l * a * c2,
            a * e / p.ec + rho - 1.0,
        );
        let j = Matrix4::new(
            1.0 + l * 2.0 * a * s2 / (w * p.k) * (th * p.k - e / (x * x)),
            l * 2.0 * a * s2 / (w * p.k * x) * 3.0 * th * p.g * z,
            l * 2.0 * s2 * e / (p.k * x) * (-2.0 * u * w + th * a) / (w * w),
            t0,
            //
            -2.0 * l * t1 / x,
            1.0 + l * t1z,
            l * t1 * th / w,
            t1,
            //
            0.0,
            0.0,
            1.0 + 4.0 * l * u * c2,
            -2.0 * a * c2,
            //
            a * th * p.k * x / p.ec - 2.0 * rho / x,
            3.0 * a * th * p.g * z / p.ec + 2.0 * kq * kq * z,
            -2.0 * u * e / p.ec,
            0.0,
        );
        (r, j)
    }

    fn scaled_norm(&self, r: &Vector4<f64>) -> f64 {
        (r[0] / self.scale)
            .abs()
            .max((r[1] / self.scale).abs())
            .max(r[2].abs())
            .max(r[3].abs())
    }

    fn merit(&self, r: &Vector4<f64>) -> f64 {
        (r[0] / self.scale).powi(2) + (r[1] / self.scale).powi(2) + r[2] * r[2] + r[3] * r[3]
    }

    /// Safeguarded Newton: steps are shortened to keep `ε_ve > 0`, `ε_se ≥ 0` and `B < 1`,
    /// then backtracked on the residual merit (Armijo).
    fn solve(
        &self,
        settings: &Settings,
    ) -> Result<(Vector4<f64>, Matrix4<f64>, usize), IntegrationError> {
        let mut xs = Vector4::new(self.x_tr, self.z_tr, self.b_n, 0.0);
        let (mut r, mut j) = self.eval(&xs);
        let mut res = self.scaled_norm(&r);
        for it in 0..settings.max_iter {
            if res <= settings.tol && it > 0 {
                if xs[3] < 0.0 || !xs.iter().all(|v| v.is_finite()) {
                    break;
                }
                return Ok((xs, j, it));
            }
            let Some(dx) = j.lu().solve(&(-r)) else { break };
            let mut alpha: f64 = 1.0;
            if dx[0] < 0.0 {
                alpha = alpha.min(0.9 * xs[0] / -dx[0]);
            }
            if dx[1] < 0.0 && xs[1] > 0.0 {
                alpha = alpha.min(0.9 * xs[1] / -dx[1]);
            }
            if dx[2] > 0.0 {
                alpha = alpha.min(0.9 * (1.0 - xs[2]) / dx[2]);
            }
            let m0 = self.merit(&r);
            loop {
                let trial = xs + alpha * dx;
                let (rt, jt) = self.eval(&trial);
                let mt = self.merit(&rt);
                if mt.is_finite() && (mt <= (1.0 - 1e-4 * alpha) * m0 || alpha < 1e-10) {
                    xs = trial;
                    r = rt;
                    j = jt;
                    break;
                }
                alpha *= 0.5;
            }
            res = self.scaled_norm(&r);
            if !res.is_finite() {
                break;
            }
        }
        if res <= settings.tol && xs[3] >= 0.0 && xs.iter().all(|v| v.is_finite()) {
            return Ok((xs, j, settings.max_iter));
        }
        Err(IntegrationError::NotConverged {
            iterations: settings.max_iter,
            residual: res,
        })
    }
}
