//! One backward-Euler step of the breakage model: elastic predictor, return mapping,
//! tension cutoff and the consistent tangent. See the module documentation of
//! [`crate::model`] for the equations. The composite schemes built from these steps are in
//! [`super::scheme`], which depends on this module (never the reverse).

use super::energy::elastic_strain;
use super::lanes::{Lanes, F4};
use super::params::{ParamError, Params};
use super::state::{IntegrationError, Outcome, Settings, State, StepJacobian, Update};
use super::tensor::{self, Sym, Tangent};
use nalgebra::{Matrix4, Vector4};
use std::ops::{Add, Div, Mul, Sub};

/// Undamaged elastic compliance `S0 = C0⁻¹ = I⊗I / (9K) + P / (2G)` (Mandel).
pub fn elastic_compliance(par: &Params) -> Tangent {
    let i = tensor::identity();
    i * i.transpose() / (9.0 * par.k) + tensor::deviatoric_projector() / (2.0 * par.g)
}

/// Elastic tangent `(1-ϑB) (K I⊗I + 2G P)` (Mandel).
pub fn elastic_tangent(par: &Params, b: f64) -> Tangent {
    let i = tensor::identity();
    (1.0 - par.theta * b)
        * (par.k * i * i.transpose() + 2.0 * par.g * tensor::deviatoric_projector())
}

/// Newton iterations from the trial state before the bracketed fallback takes over.
pub(crate) const FAST_PATH_ITERATIONS: usize = 20;

const R23: f64 = 0.816_496_580_927_726; // sqrt(2/3)
const R32: f64 = 1.224_744_871_391_589; // sqrt(3/2)

/// One backward-Euler step: integrates the strain increment `dstrain` (compression
/// positive, Mandel) from `state`.
///
/// Returns the end state, the consistent tangent when `want_tangent` is set, and the step's
/// full Jacobian with respect to its start state and increment when `want_jacobian` is. On
/// error nothing is returned but the reason; `state` is borrowed immutably, so the caller's
/// state is untouched.
pub fn backward_euler(
    par: &Params,
    state: &State,
    dstrain: &Sym,
    settings: &Settings,
    want_tangent: bool,
    want_jacobian: bool,
) -> Result<Update, IntegrationError> {
    let want_tangent = want_tangent || want_jacobian;
    let t = Trial::new(par, state, dstrain)?;
    let (eps_n, z_tr, w_n) = (t.eps_n, t.z_tr, t.w_n);
    // ∂ε_tr/∂σ_n = S0 / w_n and ∂ε_tr/∂B_n = ϑ ε_e,n / w_n (ε_e,n = S0 σ_n / w_n).
    match t.outcome(par, state.b, settings) {
        Outcome::Open => {
            let mut u = open_step(par, state, &eps_n, dstrain, want_tangent);
            if want_jacobian {
                let mut j = StepJacobian::zeros();
                j[(6, 6)] = 1.0; // B is kept; the stress is zero whatever the start.
                u.jacobian = Some(j);
            }
            return Ok(u);
        }
        Outcome::Elastic => {
            let jacobian = want_jacobian.then(|| {
                // σ = w_n C0 ε_tr: ∂σ/∂σ_n = I, ∂σ/∂B_n = -ϑ C0 Δε, ∂σ/∂Δε = w_n C0; B = B_n.
                let c0 = elastic_tangent(par, 0.0);
                let mut j = StepJacobian::zeros();
                j.fixed_view_mut::<6, 6>(0, 0)
                    .copy_from(&Tangent::identity());
                j.fixed_view_mut::<6, 1>(0, 6)
                    .copy_from(&(-par.theta * c0 * dstrain));
                j.fixed_view_mut::<6, 6>(0, 7).copy_from(&(w_n * c0));
                j[(6, 6)] = 1.0;
                j
            });
            return Ok(Update {
                state: t.elastic_state(par, state),
                tangent: want_tangent.then(|| elastic_tangent(par, state.b)),
                outcome: Outcome::Elastic,
                iterations: 0,
                jacobian,
            });
        }
        Outcome::Plastic => {}
    }

    let local = t.local(par, state.b);
    let (xs, iterations) = local.solve(settings)?;
    let [x, z, _, _] = [xs[0], xs[1], xs[2], xs[3]];
    let (new, n, sb, w) = t.plastic_state(par, state, &xs);
    let i = tensor::identity();

    let (tangent, jacobian) = if want_tangent {
        let lu = local.eval(&xs).1.lu();
        // dX/dx_tr = -J⁻¹ ∂P/∂x_tr with ∂P/∂x_tr = (-x, 0, 0, 0); likewise for z_tr, and
        // dX/dB_n = J⁻¹ (0, 0, 1, 0) since ∂P/∂B_n = (0, 0, -1, 0).
        let c0 = lu.solve(&Vector4::new(x, 0.0, 0.0, 0.0));
        let c1 = lu.solve(&Vector4::new(0.0, x * x, 0.0, 0.0));
        let cb = if want_jacobian {
            lu.solve(&Vector4::new(0.0, 0.0, 1.0, 0.0))
        } else {
            Some(Vector4::zeros())
        };
        match (c0, c1, cb) {
            (Some(c0), Some(c1), Some(cb)) => {
                // Gradient of unknown k with respect to the total strain.
                let grad = |k: usize| c0[k] * i + c1[k] * R23 * n;
                let ratio = if z_tr > 0.0 { z / z_tr } else { c1[1] };
                // C = -ϑ sb ⊗ ∇B + w (K I ⊗ ∇x + 2G √(3/2) n ⊗ ∇z + 2G r (P - n ⊗ n)),
                // entry by entry (P = 𝕀 - I⊗I/3).
                let (g0, g1, g2) = (grad(0), grad(1), grad(2));
                let c = Tangent::from_fn(|r, col| {
                    let p_rc = if r == col { 1.0 } else { 0.0 }
                        - if r < 3 && col < 3 { 1.0 / 3.0 } else { 0.0 };
                    -par.theta * sb[r] * g2[col]
                        + w * (par.k * i[r] * g0[col]
                            + 2.0 * par.g * R32 * n[r] * g1[col]
                            + 2.0 * par.g * ratio * (p_rc - n[r] * n[col]))
                });
                let jacobian = want_jacobian.then(|| {
                    // C S0 / w_n without the 6×6×6 product: S0 = I⊗I/(9K) + P/(2G), so
                    // C S0 = (C I) Iᵀ (1/(9K) - 1/(6G)) + C/(2G).
                    let ci = c * i;
                    let (a, h) = (1.0 / (9.0 * par.k) - 1.0 / (6.0 * par.g), 0.5 / par.g);
                    let c_s0 = Tangent::from_fn(|r, col| {
                        (if col < 3 { ci[r] * a } else { 0.0 } + c[(r, col)] * h) / w_n
                    });
                    // S0 g / w_n = (tr g / (9K) I + dev g / (2G)) / w_n.
                    let s0 = |g: &Sym| {
                        (tensor::trace(g) / (9.0 * par.k) * i + tensor::deviator(g) * h) / w_n
                    };
                    let de_db = par.theta / w_n * eps_n;
                    let gb = g2;
                    let ds_db_fixed = w * par.k * cb[0] * i + 2.0 * par.g * w * R32 * cb[1] * n
                        - par.theta * cb[2] * sb;
                    let mut j = StepJacobian::zeros();
                    j.fixed_view_mut::<6, 6>(0, 0).copy_from(&c_s0);
                    j.fixed_view_mut::<6, 1>(0, 6)
                        .copy_from(&(c * de_db + ds_db_fixed));
                    j.fixed_view_mut::<6, 6>(0, 7).copy_from(&c);
                    j.fixed_view_mut::<1, 6>(6, 0)
                        .copy_from(&s0(&gb).transpose());
                    j[(6, 6)] = gb.dot(&de_db) + cb[2];
                    j.fixed_view_mut::<1, 6>(6, 7).copy_from(&gb.transpose());
                    j
                });
                (Some(c), jacobian)
            }
            _ => {
                return Err(IntegrationError::NotConverged {
                    iterations,
                    residual: f64::NAN,
                })
            }
        }
    } else {
        (None, None)
    };

    Ok(Update {
        state: new,
        tangent,
        outcome: Outcome::Plastic,
        iterations,
        jacobian,
    })
}

/// One backward-Euler step without a tangent: the end state, what kind of step it was and
/// the Newton iterations. The same result as [`backward_euler`] without its tangent, for
/// hosts that need none (the explicit update), and without building an [`Update`].
pub fn step(
    par: &Params,
    state: &State,
    dstrain: &Sym,
    settings: &Settings,
) -> Result<(State, Outcome, usize), IntegrationError> {
    let t = Trial::new(par, state, dstrain)?;
    match t.outcome(par, state.b, settings) {
        Outcome::Open => Ok((
            open_step(par, state, &t.eps_n, dstrain, false).state,
            Outcome::Open,
            0,
        )),
        Outcome::Elastic => Ok((t.elastic_state(par, state), Outcome::Elastic, 0)),
        Outcome::Plastic => {
            let (xs, iterations) = t.local(par, state.b).solve(settings)?;
            Ok((
                t.plastic_state(par, state, &xs).0,
                Outcome::Plastic,
                iterations,
            ))
        }
    }
}

/// Above this value of the yield function at the trial state the reduced Newton starts
/// from the shear return ([`Local::cone_start`]) where that is closer.
const CONE_START_ABOVE: f64 = 0.001;

/// Crushing steps one [`StepBatch`] keeps.
pub const BATCH: usize = 16;

/// Crushing systems solved at once, interleaved (the lanes of [`F4`]).
const LANES: usize = 4;

/// Backward-Euler steps without a tangent, as [`step`] takes them, gathered so that up to
/// [`BATCH`] crushing ones are solved together: their reduced Newton iterations run four at
/// a time, interleaved, a lane taking the next system as soon as its own is solved (see
/// `reduced_newton_lanes`). Each step gets the result it has alone, bit for bit, in less
/// time. A host with many points (the explicit update) offers each step to
/// [`StepBatch::push`]; the crushing ones are kept, the others are left to it.
pub struct StepBatch<'a> {
    par: &'a Params,
    settings: Settings,
    trials: [Option<(Trial, State)>; BATCH],
    tags: [usize; BATCH],
    len: usize,
    consts: LocalConstants,
}

impl<'a> StepBatch<'a> {
    /// An empty batch for the material `par`.
    pub fn new(par: &'a Params, settings: &Settings) -> Self {
        StepBatch {
            par,
            settings: *settings,
            trials: [None; BATCH],
            tags: [0; BATCH],
            len: 0,
            consts: LocalConstants::of(par),
        }
    }

    /// Keeps the step from `state` by `dstrain` under `tag` if it crushes, and says so;
    /// `false` for a step that is elastic, opens or has bad input, which the caller takes
    /// itself (with [`step`], which gives it cheaply). Room must be left ([`Self::is_full`]).
    pub fn push(&mut self, tag: usize, state: &State, dstrain: &Sym) -> bool {
        assert!(self.len < BATCH, "StepBatch::push on a full batch");
        if self.par.drive.is_some() {
            return false; // The reduced, interleaved Newton is the local material's.
        }
        let Ok(t) = Trial::new(self.par, state, dstrain) else {
            return false;
        };
        if t.outcome(self.par, state.b, &self.settings) != Outcome::Plastic {
            return false;
        }
        self.trials[self.len] = Some((t, *state));
        self.tags[self.len] = tag;
        self.len += 1;
        true
    }

    /// Steps kept.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether another step fits.
    pub fn is_full(&self) -> bool {
        self.len == BATCH
    }

    /// Whether no step is kept.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Solves the steps kept and hands each to `done` with its tag and what [`step`] gives
    /// for it, in the order they were kept; the batch is then empty.
    pub fn solve(
        &mut self,
        mut done: impl FnMut(usize, Result<(State, Outcome, usize), IntegrationError>),
    ) {
        let n = self.len;
        if n == 0 {
            return;
        }
        self.len = 0;
        let par = self.par;
        let consts = &self.consts;
        let trials = &self.trials;
        let kept = |i: usize| trials[i].as_ref().expect("a kept step in each slot used");
        // Slots past the last step repeat it (never solved).
        let locals: [Local<'_>; BATCH] = std::array::from_fn(|i| {
            let (t, state) = kept(i.min(n - 1));
            Local::with(par, consts, t.x_tr, t.z_tr, state.b)
        });
        let mut solved = [None; BATCH];
        let eval = |sys: &[usize; LANES], x: &[f64; LANES], l: &[f64; LANES]| {
            reduced4(sys.map(|k| &locals[k]), x, l)
        };
        reduced_newton_lanes(
            &locals[..n],
            &fast_settings(&self.settings),
            eval,
            &mut solved,
        );
        for i in 0..n {
            let (t, state) = kept(i);
            let result = match solved[i] {
                Some(ok) => Ok(ok),
                None => locals[i].fallback(&self.settings),
            };
            done(
                self.tags[i],
                result.map(|(xs, it)| (t.plastic_state(par, state, &xs).0, Outcome::Plastic, it)),
            );
        }
    }
}

/// The elastic trial state of a step.
#[derive(Clone, Copy)]
struct Trial {
    /// Elastic strain at the start.
    eps_n: Sym,
    /// Trial elastic volumetric strain, deviator, its norm and the shear invariant.
    x_tr: f64,
    e_tr: Sym,
    e_norm: f64,
    z_tr: f64,
    /// `1 - ϑ B_n`.
    w_n: f64,
}

impl Trial {
    /// Checks the input and forms the trial state.
    fn new(par: &Params, state: &State, dstrain: &Sym) -> Result<Self, IntegrationError> {
        // One branch-free test of every input; the error's kind only when it fails.
        let bad = dstrain
            .iter()
            .chain(state.stress.iter())
            .fold(0u8, |acc, v| acc | u8::from(!v.is_finite()));
        if bad != 0 {
            if !dstrain.iter().all(|v| v.is_finite()) {
                return Err(IntegrationError::NonFiniteIncrement);
            }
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
        Ok(Trial {
            eps_n,
            x_tr,
            e_tr,
            e_norm,
            z_tr: R23 * e_norm,
            w_n: 1.0 - par.theta * b_n,
        })
    }

    /// Whether the step opens (tension cutoff: no positive mean stress in the trial
    /// state), stays elastic or crushes.
    fn outcome(&self, par: &Params, b_n: f64, settings: &Settings) -> Outcome {
        if opens(par, self.x_tr, self.z_tr, b_n, settings) {
            return Outcome::Open;
        }
        let y_tr = if self.x_tr > 0.0 {
            yield_of_strains(par, self.x_tr, self.z_tr, b_n)
        } else {
            -1.0 // x_tr == 0 and z_tr == 0: the stress-free apex itself.
        };
        if y_tr <= settings.tol {
            Outcome::Elastic
        } else {
            Outcome::Plastic
        }
    }

    /// The end state of an elastic step.
    fn elastic_state(&self, par: &Params, state: &State) -> State {
        let mut new = *state;
        new.stress = self.w_n * (par.k * self.x_tr * tensor::identity() + 2.0 * par.g * self.e_tr);
        new
    }

    /// The local system of a crushing step.
    fn local<'a>(&self, par: &'a Params, b_n: f64) -> Local<'a> {
        Local::new(par, self.x_tr, self.z_tr, b_n)
    }

    /// The end state of a crushing step from the solution `xs = (x, z, B, λ)`, with the
    /// flow direction `n`, the undegraded stress `sb` and `w = 1 - ϑB`.
    fn plastic_state(
        &self,
        par: &Params,
        state: &State,
        xs: &Vector4<f64>,
    ) -> (State, Sym, Sym, f64) {
        let [x, z, b] = [xs[0], xs[1], xs[2]];
        let w = 1.0 - par.theta * b;
        let n = if self.e_norm > 0.0 {
            self.e_tr / self.e_norm
        } else {
            Sym::zeros()
        };
        let sb = par.k * x * tensor::identity() + 2.0 * par.g * R32 * z * n;
        let (p, q) = (w * par.k * x, 3.0 * w * par.g * z);
        // E_B = ϑ (½ K x² + 3/2 G z²), from the elastic strains.
        let eb = par.theta * (0.5 * par.k * x * x + 1.5 * par.g * z * z);
        let (d_vp, d_sp, d_b) = (self.x_tr - x, self.z_tr - z, b - state.b);
        debug_assert!(xs[3] >= 0.0);
        let mut new = *state;
        new.stress = w * sb;
        new.b = b;
        new.plastic_vol += d_vp;
        new.plastic_shear += d_sp;
        new.diss_breakage += eb * d_b;
        new.diss_compaction += p * d_vp;
        new.diss_friction += q * d_sp;
        (new, n, sb, w)
    }
}

/// The elastic step, where the increment from a state stays inside the yield surface:
/// `σ_n + (1-ϑB_n) C0 Δε`, the stress of [`backward_euler`]'s elastic branch (up to
/// rounding) without the elastic strain, and the yield condition multiplied out so that it
/// needs neither a division nor a square root: `y ≤ tol` with `p > 0` is, times
/// `6 E_c G K M² p²`,
/// `(1-B)² ϑ M² (3G p² + K q²) p² + (1-ϑB)² 6 E_c G K (q² - M² (1 + tol) p²) ≤ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticStep {
    k: f64,
    g: f64,
    theta: f64,
    theta_m2: f64,
    g3: f64,
    ec6_gk: f64,
    m2_tol: f64,
    ec: f64,
    m2: f64,
}

impl ElasticStep {
    /// The constants of `par` and `settings` (no division).
    pub fn new(par: &Params, settings: &Settings) -> ElasticStep {
        Self::of([par.k, par.g, par.ec, par.m, par.theta], settings)
    }

    /// The constants of parameters in canonical order (`K, G, Ec, M, omega, theta`),
    /// checked as [`Params::from_slice`] checks them, without `Params`' trigonometry.
    #[inline(always)]
    pub fn from_slice(v: &[f64], settings: &Settings) -> Result<ElasticStep, ParamError> {
        Params::check_slice(v)?;
        Ok(Self::from_checked_slice(v, settings))
    }

    /// The constants of parameters in canonical order that have passed
    /// [`Params::check_slice`] (not checked again; at least six entries).
    #[inline(always)]
    pub fn from_checked_slice(v: &[f64], settings: &Settings) -> ElasticStep {
        debug_assert!(Params::check_slice(v).is_ok());
        Self::of([v[0], v[1], v[2], v[3], v[5]], settings)
    }

    #[inline]
    fn of([k, g, ec, m, theta]: [f64; 5], settings: &Settings) -> ElasticStep {
        let m2 = m * m;
        ElasticStep {
            k,
            g,
            theta,
            theta_m2: theta * m2,
            g3: 3.0 * g,
            ec6_gk: 6.0 * ec * g * k,
            m2_tol: m2 * (1.0 + settings.tol),
            ec,
            m2,
        }
    }

    /// The end stress where the step from `state` with `dstrain` is elastic; `None` where it
    /// crushes, opens, lies at the apex or is not finite: then the full step decides.
    #[inline]
    pub fn stress(&self, state: &State, dstrain: &Sym) -> Option<Sym> {
        let w = 1.0 - self.theta * state.b;
        let tr = tensor::trace(dstrain);
        let dev = tensor::deviator(dstrain);
        let stress = state.stress + w * (self.k * tr * tensor::identity() + 2.0 * self.g * dev);
        let p = tensor::trace(&stress) / 3.0;
        let s = tensor::deviator(&stress);
        self.admits(state.b, p, 1.5 * s.dot(&s)).then_some(stress)
    }

    /// Whether a trial state with breakage `b`, mean stress `p` (compression positive) and
    /// `q²` is elastic: inside the yield surface and clear of the apex (where x_tr = p/(wK)
    /// is at or below the apex strain the full step decides: opening or the apex).
    #[inline]
    pub fn admits(&self, b: f64, p: f64, q2: f64) -> bool {
        let w = 1.0 - self.theta * b;
        let u = 1.0 - b;
        let p2 = p * p;
        let y = u * u * self.theta_m2 * (self.g3 * p2 + self.k * q2) * p2
            + w * w * self.ec6_gk * (q2 - self.m2_tol * p2);
        // Branch-free (so that a sweep over points vectorises); a NaN p fails the first test.
        (p > APEX_STRAIN * w * self.k) & (y <= 0.0) & y.is_finite()
    }

    /// [`ElasticStep::admits`] for a non-local material, whose yield function reads the
    /// driving force `e_star` (J/m³, [`Params::driving`]) in place of `E_B`:
    /// `(1-B)² E_B* M² p² + E_c (q² - M² (1 + tol) p²) ≤ 0`, clear of the apex.
    #[inline]
    pub fn admits_driven(&self, b: f64, p: f64, q2: f64, e_star: f64) -> bool {
        let w = 1.0 - self.theta * b;
        let u = 1.0 - b;
        let p2 = p * p;
        let y = u * u * e_star * self.m2 * p2 + self.ec * (q2 - self.m2_tol * p2);
        (p > APEX_STRAIN * w * self.k) & (y <= 0.0) & y.is_finite()
    }

    /// The local breakage energy `E_B = ϑ Ψ / (1-ϑB)` (J/m³) at breakage `b` of a state
    /// whose free energy is `psi`.
    #[inline]
    pub fn breakage_energy(&self, b: f64, psi: f64) -> f64 {
        self.theta * psi / (1.0 - self.theta * b)
    }

    /// The degraded moduli `((1-ϑB) K, (1-ϑB) G)` of the elastic step at breakage `b`.
    #[inline]
    pub fn moduli(&self, b: f64) -> (f64, f64) {
        let w = 1.0 - self.theta * b;
        (w * self.k, w * self.g)
    }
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
        jacobian: None,
    }
}

/// Below this elastic volumetric trial strain a state outside the friction cone is at the
/// apex: its stress (under K · 1e-15, i.e. micropascals) is zero to any precision that
/// matters, and the return mapping's scaling breaks down (a fuzzed-by-nature case the
/// roller-mill solver met: B = 3e-48, x_tr = 4e-30, shear 2e-25).
pub const APEX_STRAIN: f64 = 1e-15;

/// Whether the trial state opens (is stress free): tension, or a plastic trial at the
/// apex.
fn opens(par: &Params, x_tr: f64, z_tr: f64, b: f64, settings: &Settings) -> bool {
    x_tr < 0.0
        || (x_tr == 0.0 && z_tr > 0.0)
        || (x_tr < APEX_STRAIN && z_tr > 0.0 && yield_of_strains(par, x_tr, z_tr, b) > settings.tol)
}

/// The local breakage energy `E_B = ϑ (K x²/2 + 3G z²/2)` (J/m³) of elastic strains `(x, z)`.
fn breakage_energy_of_strains(par: &Params, x: f64, z: f64) -> f64 {
    par.theta * (0.5 * par.k * x * x + 1.5 * par.g * z * z)
}

fn yield_of_strains(par: &Params, x: f64, z: f64, b: f64) -> f64 {
    let a = (1.0 - b).powi(2);
    let e = par.driving(breakage_energy_of_strains(par, x, z)).0;
    let kq = 3.0 * par.g / (par.m * par.k * x);
    a * e / par.ec + (kq * z).powi(2) - 1.0
}

/// The local backward-Euler system in the unknowns `X = (x, z, B, λ)` with
/// `x = ε_ve > 0`, `z = ε_se ≥ 0`.
///
/// The residuals of the module documentation are multiplied by powers of `x` so that they
/// are polynomial in `(x, z)` (same roots for `x > 0`, but no `1/x²` singularity for Newton
/// to trip over when the trial state is far outside the friction cone):
///
/// ```text
/// P_v = x (x - x_tr) + 2λ (1-B)² E_B sin²ω / ((1-ϑB) K)            = x  R_v
/// P_s = x² (z - z_tr) + 6λ E_c G z / (M² (1-ϑB) K²)                  = x² R_s
/// P_B = B - B_n - 2λ (1-B)² cos²ω                                     = R_B
/// P_y = x² ((1-B)² E_B / E_c - 1) + (3 G z / (M K))²                  = x² R_y
/// ```
#[derive(Clone, Copy)]
struct Local<'a> {
    par: &'a Params,
    x_tr: f64,
    z_tr: f64,
    b_n: f64,
    /// Strain scale for the two strain residuals, and its inverse (the reduced Newton's
    /// residuals are scaled by a product).
    scale: f64,
    inv_scale: f64,
    /// The material's constants, formed once for a batch of systems.
    k: LocalConstants,
}

/// The material's constants of [`Local`], formed once for a batch of systems.
#[derive(Clone, Copy)]
struct LocalConstants {
    crushing_strain: f64,
    /// The reduced system's constants: `6 E_c G / (M² K²)`, `2 sin²ω / K`, `(3G / (M K))²`.
    cs: f64,
    cv: f64,
    kz2: f64,
    /// The reduced system's factors ([`Local::factors`]), formed here rather than at every
    /// evaluation.
    factors: [f64; 7],
    /// The shear return's constants ([`Local::cone_start`]): `ϑK/(2E_c)`, `3ϑG/(2E_c)`,
    /// `1/c_s`.
    cone: [f64; 3],
}

impl LocalConstants {
    fn of(par: &Params) -> Self {
        let kz2 = (3.0 * par.g / (par.m * par.k)).powi(2);
        LocalConstants {
            crushing_strain: par.crushing_strain(),
            cs: 6.0 * par.ec * par.g / (par.m * par.m * par.k * par.k),
            cv: 2.0 * par.sin2 / par.k,
            kz2,
            factors: [
                -2.0 * par.cos2,
                0.5 * par.k,
                1.5 * par.g,
                3.0 * par.g,
                3.0 * par.theta * par.g,
                1.0 / par.ec,
                2.0 * kz2,
            ],
            cone: [
                par.theta * 0.5 * par.k / par.ec,
                par.theta * 1.5 * par.g / par.ec,
                (par.m * par.m * par.k * par.k) / (6.0 * par.ec * par.g),
            ],
        }
    }
}

impl<'a> Local<'a> {
    fn new(par: &'a Params, x_tr: f64, z_tr: f64, b_n: f64) -> Self {
        Self::with(par, &LocalConstants::of(par), x_tr, z_tr, b_n)
    }

    /// [`Local::new`] with the material's constants formed already.
    #[inline]
    fn with(par: &'a Params, k: &LocalConstants, x_tr: f64, z_tr: f64, b_n: f64) -> Self {
        let scale = x_tr.max(z_tr).max(k.crushing_strain);
        Local {
            par,
            x_tr,
            z_tr,
            b_n,
            scale,
            inv_scale: 1.0 / scale,
            k: *k,
        }
    }

    /// Polynomial residuals `P` and their Jacobian `∂P/∂X` at `xs = (x, z, b, λ)`.
    fn eval(&self, xs: &Vector4<f64>) -> (Vector4<f64>, Matrix4<f64>) {
        let p = self.par;
        let (x, z, b, l) = (xs[0], xs[1], xs[2], xs[3]);
        let (s2, c2, th) = (p.sin2, p.cos2, p.theta);
        let u = 1.0 - b;
        let a = u * u;
        let w = 1.0 - th * b;
        let e = th * (0.5 * p.k * x * x + 1.5 * p.g * z * z);
        let (e_x, e_z) = (th * p.k * x, 3.0 * th * p.g * z);
        // The driving force E_B* of the yield function (E_B itself for a local material);
        // the volumetric flow rule reads the local E_B.
        let (d, d_x, d_z) = match p.drive {
            None => (e, e_x, e_z),
            Some(_) => {
                let (v, dv) = p.driving(e);
                (v, dv * e_x, dv * e_z)
            }
        };
        let kz = 3.0 * p.g / (p.m * p.k); // (3G/(MK))
        let cv = 2.0 * s2 / p.k; // P_v flow factor without a/w
        let cs = 6.0 * p.ec * p.g / (p.m * p.m * p.k * p.k); // P_s flow factor without 1/w
        let da_w = (-2.0 * u * w + th * a) / (w * w); // d(a/w)/dB

        let r = Vector4::new(
            x * (x - self.x_tr) + l * cv * a * e / w,
            x * x * (z - self.z_tr) + l * cs * z / w,
            b - self.b_n - 2.0 * l * a * c2,
            x * x * (a * d / p.ec - 1.0) + (kz * z).powi(2),
        );
        let j = Matrix4::new(
            2.0 * x - self.x_tr + l * cv * a * e_x / w,
            l * cv * a * e_z / w,
            l * cv * e * da_w,
            cv * a * e / w,
            //
            2.0 * x * (z - self.z_tr),
            x * x + l * cs / w,
            l * cs * z * th / (w * w),
            cs * z / w,
            //
            0.0,
            0.0,
            1.0 + 4.0 * l * u * c2,
            -2.0 * a * c2,
            //
            2.0 * x * (a * d / p.ec - 1.0) + x * x * a * d_x / p.ec,
            x * x * a * d_z / p.ec + 2.0 * kz * kz * z,
            -2.0 * x * x * u * d / p.ec,
            0.0,
        );
        (r, j)
    }

    /// Largest residual of the original (unmultiplied) system, strains relative to the
    /// strain scale: the convergence measure.
    fn scaled_norm(&self, xs: &Vector4<f64>, r: &Vector4<f64>) -> f64 {
        let x = xs[0];
        (r[0] / (x * self.scale))
            .abs()
            .max((r[1] / (x * x * self.scale)).abs())
            .max(r[2].abs())
            .max((r[3] / (x * x)).abs())
    }

    fn merit(&self, r: &Vector4<f64>) -> f64 {
        let s2 = self.scale * self.scale;
        (r[0] / s2).powi(2) + (r[1] / (s2 * self.scale)).powi(2) + r[2] * r[2] + (r[3] / s2).powi(2)
    }

    /// Solves the local system: the reduced Newton of [`Local::reduced_newton`] from the
    /// trial state (the fast path); where that fails, Newton on the full system from the
    /// trial state; where that fails too (trial states far outside the cone with large
    /// increments), the bracketed solve of [`Local::bracketed`], polished by Newton. All
    /// three stop on the same scaled residuals.
    fn solve(&self, settings: &Settings) -> Result<(Vector4<f64>, usize), IntegrationError> {
        match self.reduced_newton(&fast_settings(settings)) {
            // A non-local material's reduced system reads E_B* unclipped: a solution where
            // it would be clipped to zero is the full solve's.
            Some((xs, it)) if self.drive_positive(&xs) => Ok((xs, it)),
            _ => self.fallback(settings),
        }
    }

    /// A non-local material's driving force as `c1 E_B + c0`: `(1 - m, m E_B_bar)`, unclipped.
    #[inline(always)]
    fn drive_factors(&self) -> Option<(f64, f64)> {
        self.par.drive.map(|d| (1.0 - d.m, d.m * d.average))
    }

    /// Whether the driving force `(1-m) E_B + m E_B_bar` is positive at `xs` (always for a
    /// local material).
    fn drive_positive(&self, xs: &Vector4<f64>) -> bool {
        let p = self.par;
        match p.drive {
            None => true,
            Some(_) => p.driving(breakage_energy_of_strains(p, xs[0], xs[1])).0 > 0.0,
        }
    }

    /// What [`Local::solve`] does where the reduced Newton failed: Newton on the full
    /// system from the trial state, then the bracketed solve polished by Newton.
    fn fallback(&self, settings: &Settings) -> Result<(Vector4<f64>, usize), IntegrationError> {
        let fast = fast_settings(settings);
        let start = Vector4::new(self.x_tr, self.z_tr, self.b_n, 0.0);
        // Converging cases need at most ~15 iterations; beyond that, fall back early.
        match self.newton(start, &fast) {
            Ok((xs, _, it)) => Ok((xs, fast.max_iter + it)),
            Err(first) => {
                let Some(guess) = self.bracketed() else {
                    return Err(first);
                };
                let floor = ROUNDING_FLOOR * settings.tol;
                let (xs, _, it) = self
                    .newton_to(guess, settings, floor)
                    .map_err(|e| match e {
                        IntegrationError::NotConverged { residual, .. } => {
                            IntegrationError::NotConverged {
                                iterations: 2 * fast.max_iter + settings.max_iter,
                                residual,
                            }
                        }
                        e => e,
                    })?;
                Ok((xs, 2 * fast.max_iter + it))
            }
        }
    }

    /// The reduced residuals `(f_v, f_y) = (P_v / x, P_y / x²)` in the unknowns `(x, λ)`,
    /// with `B` and `z` eliminated in closed form from `P_B = 0` and `P_s = 0` (as in
    /// [`Local::state_at`]), their Jacobian `∂(f_v, f_y)/∂(x, λ)`, and `(z, B)`.
    fn reduced(&self, x: f64, l: f64) -> Reduced {
        if self.par.drive.is_some() {
            self.reduced_lanes::<f64, true>(self.x_tr, self.z_tr, self.b_n, x, l)
        } else {
            self.reduced_lanes::<f64, false>(self.x_tr, self.z_tr, self.b_n, x, l)
        }
    }

    /// The constant factors of [`Local::reduced_lanes`], each formed as the scalar formula
    /// forms it: `-2 cos²ω`, `K/2`, `3G/2`, `3G`, `3ϑG`, `1/E_c`, `2 (3G/(MK))²`.
    fn factors(&self) -> [f64; 7] {
        self.k.factors
    }

    /// [`Local::reduced`] over lanes: the systems of the same material at trial states
    /// `(x_tr, z_tr, b_n)`, each lane the scalar result bit for bit (see [`super::lanes`]).
    #[inline(always)]
    fn reduced_lanes<T: Lanes, const DRIVEN: bool>(
        &self,
        x_tr: T,
        z_tr: T,
        b_n: T,
        x: T,
        l: T,
    ) -> ([T; 2], [[T; 2]; 2], T, T)
    where
        f64: Add<T, Output = T> + Sub<T, Output = T> + Mul<T, Output = T> + Div<T, Output = T>,
    {
        let p = self.par;
        let th = p.theta;
        // The material's constant factors (formed outside: in here `f64 * f64` would be
        // taken for the bound's `f64 * T`).
        let [c2m2, k_half, g_half3, g3, th3g, iec, kz2_2] = self.factors();
        let u_n = 1.0 - b_n;
        let u = 2.0 * u_n / (1.0 + (1.0 + 8.0 * l * p.cos2 * u_n).sqrt());
        let u_l = c2m2 * u * u / (1.0 + 4.0 * l * p.cos2 * u);
        let (a, a_l) = (u * u, 2.0 * u * u_l);
        let (w, w_l) = (1.0 - th * (1.0 - u), th * u_l);
        let iw = 1.0 / w;
        let kappa = l * self.k.cs * iw;
        let kappa_l = self.k.cs * iw * (1.0 - l * w_l * iw);
        let iden = 1.0 / (x * x + kappa);
        let r = x * x * iden;
        let z = r * z_tr;
        let z_x = 2.0 * x * z_tr * kappa * iden * iden;
        let z_l = -z * kappa_l * iden;
        let e = th * (k_half * x * x + g_half3 * z * z);
        let e_x = th * (p.k * x + g3 * z * z_x);
        let e_l = th3g * z * z_l;
        let cv = self.k.cv;
        let h = a * e * iw;
        let h_x = a * e_x * iw;
        let h_l = (a_l * e + a * e_l - h * w_l) * iw;
        let ix = 1.0 / x;
        let zx = z * ix;
        // The yield function's driving force: E_B itself, or a non-local material's
        // E_B* = (1-m) E_B + m E_B_bar (unclipped: [`Local::solve`] checks it is positive).
        // (`DRIVEN` is false for the local material, whose code is then as it was.)
        let (d, d_x, d_l) = match self.drive_factors().filter(|_| DRIVEN) {
            None => (e, e_x, e_l),
            Some((c1, c0)) => (c0 + c1 * e, c1 * e_x, c1 * e_l),
        };
        let f = [
            x - x_tr + l * cv * h * ix,
            a * d * iec - 1.0 + self.k.kz2 * zx * zx,
        ];
        let j = [
            [1.0 + l * cv * (h_x - h * ix) * ix, cv * (h + l * h_l) * ix],
            [
                a * d_x * iec + kz2_2 * zx * (z_x - zx) * ix,
                (a_l * d + a * d_l) * iec + kz2_2 * zx * z_l * ix,
            ],
        ];
        (f, j, z, 1.0 - u)
    }

    /// [`Local::reduced`] at the trial state `(x_tr, λ = 0)`, where it simplifies (`B = B_n`,
    /// `z = z_tr`, `f_v = 0`): two divisions instead of five and a square root.
    fn reduced_at_trial(&self) -> ([f64; 2], [[f64; 2]; 2]) {
        let p = self.par;
        let th = p.theta;
        let (x, z) = (self.x_tr, self.z_tr);
        let u = 1.0 - self.b_n;
        let u_l = -2.0 * p.cos2 * u * u;
        let (a, a_l) = (u * u, 2.0 * u * u_l);
        let iw = 1.0 / (1.0 - th * self.b_n);
        let ix = 1.0 / x;
        let kappa_l = self.k.cs * iw;
        let z_l = -z * kappa_l * ix * ix;
        let e = th * (0.5 * p.k * x * x + 1.5 * p.g * z * z);
        let e_x = th * p.k * x;
        let e_l = 3.0 * th * p.g * z * z_l;
        let zx = z * ix;
        let iec = 1.0 / p.ec;
        let (d, d_x, d_l) = match self.drive_factors() {
            None => (e, e_x, e_l),
            Some((c1, c0)) => (c0 + c1 * e, c1 * e_x, c1 * e_l),
        };
        let f = [0.0, a * d * iec - 1.0 + self.k.kz2 * zx * zx];
        let j = [
            [1.0, self.k.cv * a * e * iw * ix],
            [
                a * d_x * iec - 2.0 * self.k.kz2 * zx * zx * ix,
                (a_l * d + a * d_l) * iec + 2.0 * self.k.kz2 * zx * z_l * ix,
            ],
        ];
        (f, j)
    }

    /// The multiplier that brings the trial state back onto the yield surface by shear
    /// alone, its volumetric strain and breakage kept (`x = x_tr`, `B = B_n`): there the
    /// yield condition is `a θ (K x²/2 + 3G z²/2) / E_c - 1 + (3G z / (M K x))² = 0` with
    /// `a = (1-B)²`, a quadratic in `z`, and `P_s = 0` gives `κ = x² (z_tr / z - 1)`,
    /// `λ = κ (1 - θB) / c_s`. The start of the reduced Newton far outside the surface,
    /// where the shear carries the return (`None` where it does not).
    fn cone_start(&self) -> Option<f64> {
        let p = self.par;
        let x2 = self.x_tr * self.x_tr;
        let u = 1.0 - self.b_n;
        let a = u * u;
        let w = 1.0 - p.theta * self.b_n;
        // z² (c_z a + kz²/x²) = 1 - c_x a x² with c_x = ϑK/(2E_c), c_z = 3ϑG/(2E_c);
        // z_tr / z = z_tr sqrt(q) with q = (c_z a x² + kz²) / (x² (1 - c_x a x²)).
        let rhs = 1.0 - a * self.k.cone[0] * x2;
        let q = (a * self.k.cone[1] * x2 + self.k.kz2) / (x2 * rhs);
        let ratio = self.z_tr * q.sqrt();
        if !(rhs > 0.0 && ratio > 1.0) {
            return None;
        }
        let l = x2 * (ratio - 1.0) * w * self.k.cone[2];
        (l.is_finite() && l > 0.0).then_some(l)
    }

    /// Newton on the reduced system of [`Local::reduced`] from the trial state `(x_tr, 0)`:
    /// a 2 × 2 solve per iteration in place of the full system's 4 × 4, converged on the
    /// same scaled residuals (the eliminated two are zero up to rounding). Steps keep
    /// `x > 0`, `λ ≥ 0` and are backtracked on the residual merit; `None` where that does
    /// not converge, for the full solve to take over.
    fn reduced_newton(&self, settings: &Settings) -> Option<(Vector4<f64>, usize)> {
        let eval = |_: &[usize; 1], x: &[f64; 1], l: &[f64; 1]| [self.reduced(x[0], l[0])];
        let mut out = [None];
        reduced_newton_lanes(&[*self], settings, eval, &mut out);
        out[0]
    }

    /// Safeguarded Newton from `xs`: steps are shortened to keep `x > 0`, `z ≥ 0` and
    /// `B < 1`, then backtracked on the residual merit (Armijo).
    fn newton(
        &self,
        xs: Vector4<f64>,
        settings: &Settings,
    ) -> Result<(Vector4<f64>, Matrix4<f64>, usize), IntegrationError> {
        self.newton_to(xs, settings, settings.tol)
    }

    /// [`Local::newton`], which iterates to `settings.tol` but, where it ends without
    /// reaching it (its iterations spent, or no step lowering the merit: rounding), accepts
    /// an admissible state whose scaled residual is at most `floor`.
    fn newton_to(
        &self,
        mut xs: Vector4<f64>,
        settings: &Settings,
        floor: f64,
    ) -> Result<(Vector4<f64>, Matrix4<f64>, usize), IntegrationError> {
        let (mut r, mut j) = self.eval(&xs);
        let mut res = self.scaled_norm(&xs, &r);
        let accept = |xs: &Vector4<f64>| {
            xs[3] >= 0.0 && xs[2] >= self.b_n && xs[2] < 1.0 && xs.iter().all(|v| v.is_finite())
        };
        for it in 0..settings.max_iter {
            if res <= settings.tol && it > 0 {
                if !accept(&xs) {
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
            // Backtracking ends when the merit decreases enough or the step is negligible;
            // a merit that stays non-finite (overflow from absurd input) ends the solve.
            let mut finite = true;
            loop {
                let trial = xs + alpha * dx;
                let (rt, jt) = self.eval(&trial);
                let mt = self.merit(&rt);
                let small = alpha < 1e-10;
                if mt.is_finite() && (mt <= (1.0 - 1e-4 * alpha) * m0 || small) {
                    xs = trial;
                    r = rt;
                    j = jt;
                    break;
                }
                if small {
                    finite = false;
                    break;
                }
                alpha *= 0.5;
            }
            if !finite {
                break;
            }
            res = self.scaled_norm(&xs, &r);
            if !res.is_finite() {
                break;
            }
        }
        if res <= settings.tol.max(floor) && accept(&xs) {
            return Ok((xs, j, settings.max_iter));
        }
        Err(IntegrationError::NotConverged {
            iterations: settings.max_iter,
            residual: res,
        })
    }

    /// The state reached with multiplier `λ`: `B` from `P_B = 0` in closed form, `x` the
    /// unique root in `(0, x_tr]` of `P_v / x` with `z = x² z_tr / (x² + κ)` from `P_s = 0`
    /// (`κ = 6λ E_c G / (M² (1-ϑB) K²)`), by Brent's method. Returns `(x, z, b)`.
    fn state_at(&self, l: f64) -> Option<(f64, f64, f64)> {
        let p = self.par;
        let u_n = 1.0 - self.b_n;
        let u = 2.0 * u_n / (1.0 + (1.0 + 8.0 * l * p.cos2 * u_n).sqrt());
        let b = 1.0 - u;
        let w = 1.0 - p.theta * b;
        let kappa = l * 6.0 * p.ec * p.g / (p.m * p.m * w * p.k * p.k);
        let cv = l * 2.0 * p.sin2 * u * u / (w * p.k);
        let z_of = |x: f64| {
            if x > 0.0 {
                x * x * self.z_tr / (x * x + kappa)
            } else {
                0.0
            }
        };
        let g = |x: f64| {
            if x <= 0.0 {
                return -self.x_tr;
            }
            let z = z_of(x);
            x - self.x_tr + cv * breakage_energy_of_strains(p, x, z) / x
        };
        let x = brent(g, 0.0, self.x_tr, 1e-15 * self.x_tr)?;
        Some((x, z_of(x), b))
    }

    /// Bracketed solve of the yield condition `y(λ) = 0` along [`Local::state_at`]:
    /// `y(0) = y_tr > 0` and `y → -1` as `λ → ∞`, so a root is bracketed by growing `λ`.
    fn bracketed(&self) -> Option<Vector4<f64>> {
        let y = |l: f64| {
            let (x, z, b) = self.state_at(l)?;
            (x > 0.0).then(|| yield_of_strains(self.par, x, z, b))
        };
        let mut hi = 1e-12;
        let mut y_hi = y(hi)?;
        let mut grow = 0;
        while y_hi > 0.0 {
            hi *= 4.0;
            y_hi = y(hi)?;
            grow += 1;
            if grow > 200 {
                return None;
            }
        }
        let f = |l: f64| {
            if l == 0.0 {
                1.0
            } else {
                y(l).unwrap_or(f64::NAN)
            }
        };
        let l = brent(f, 0.0, hi, 1e-15 * hi)?;
        let (x, z, b) = self.state_at(l)?;
        Some(Vector4::new(x, z, b, l))
    }
}

/// Where the return mapping's last resort (the bracketed solve polished by Newton) ends
/// short of the tolerance, it accepts a scaled residual of up to this many times it:
/// 1e-8 at the default 1e-11, far inside the accuracy the schemes ask (5e-3 in stress).
/// Measured on the mill with the plain fully integrated element (9 x 72): in 101 of its VUMAT
/// calls (1.6 G point updates) a point ended its polish at 1.2e-11 to 1.5e-10, where rounding
/// in the residuals of states deep in compaction stops Newton, and kept its stress and state
/// for it.
pub const ROUNDING_FLOOR: f64 = 1e3;

/// The settings of the fast path: at most [`FAST_PATH_ITERATIONS`] iterations.
fn fast_settings(settings: &Settings) -> Settings {
    Settings {
        max_iter: settings.max_iter.min(FAST_PATH_ITERATIONS),
        ..*settings
    }
}

/// What [`Local::reduced`] gives: `(f_v, f_y)`, their Jacobian, `z` and `B`.
type Reduced = ([f64; 2], [[f64; 2]; 2], f64, f64);

/// [`Local::reduced`] of four systems of the same material at once, each as alone.
fn reduced4(ls: [&Local<'_>; LANES], x: &[f64; LANES], l: &[f64; LANES]) -> [Reduced; LANES] {
    let lane = |v: fn(&Local<'_>) -> f64| F4::new(ls.map(v));
    let (f, j, z, b) = ls[0].reduced_lanes::<_, false>(
        lane(|c| c.x_tr),
        lane(|c| c.z_tr),
        lane(|c| c.b_n),
        F4::new(*x),
        F4::new(*l),
    );
    let ([f0, f1], [[j00, j01], [j10, j11]]) = (f.map(F4::lanes), j.map(|r| r.map(F4::lanes)));
    let (z, b) = (z.lanes(), b.lanes());
    std::array::from_fn(|i| {
        (
            [f0[i], f1[i]],
            [[j00[i], j01[i]], [j10[i], j11[i]]],
            z[i],
            b[i],
        )
    })
}

/// One system's progress in [`reduced_newton_lanes`].
#[derive(Clone, Copy, Default)]
struct Lane {
    /// The system solved (an index into the systems).
    sys: usize,
    x: f64,
    l: f64,
    f: [f64; 2],
    j: [[f64; 2]; 2],
    /// The Newton direction, the step length along it, the merit at its start.
    dx: f64,
    dl: f64,
    alpha: f64,
    m0: f64,
    /// The point being tried.
    xt: f64,
    lt: f64,
    /// Iterations done.
    it: usize,
    /// Still iterating; backtracking along the current direction.
    live: bool,
    search: bool,
    /// About to evaluate the shear return (at `xt`, `lt`) as its start; started from there
    /// rather than the trial state.
    pending: bool,
    predicted: bool,
}

impl Lane {
    /// Starts an iteration: the Newton direction and the longest step along it that keeps
    /// `x > 0` and `λ ≥ 0`. `false` where there is none (the solve has failed).
    fn direction(&mut self, merit: impl Fn(&[f64; 2]) -> f64) -> bool {
        let (f, j) = (self.f, self.j);
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if !(det.is_finite() && det != 0.0) {
            return false;
        }
        let inv = 1.0 / det;
        self.dx = (-f[0] * j[1][1] + f[1] * j[0][1]) * inv;
        self.dl = (-f[1] * j[0][0] + f[0] * j[1][0]) * inv;
        let mut alpha: f64 = 1.0;
        if self.dx < 0.0 {
            alpha = alpha.min(0.9 * self.x / -self.dx);
        }
        if self.dl < 0.0 {
            if self.l <= 0.0 {
                return false;
            }
            alpha = alpha.min(0.9 * self.l / -self.dl);
        }
        self.alpha = alpha;
        self.m0 = merit(&f);
        true
    }
}

/// The reduced Newton of [`Local::reduced_newton`] on the systems `ls`, `N` at a time: a
/// lane takes the next system as soon as its own is solved or has failed, and `out[k]` is
/// the result for `ls[k]` (left `None` where it fails). Each system takes exactly the steps
/// it takes alone (the same operations in the same order, so the same result bit for bit);
/// what changes is that the square roots and divisions of `N` independent systems overlap
/// in the processor instead of each waiting for the last. `eval(sys, x, λ)` is
/// [`Local::reduced`] of system `sys[i]` at `(x[i], λ[i])` for each lane; idle lanes are
/// evaluated too and ignored.
fn reduced_newton_lanes<const N: usize>(
    ls: &[Local<'_>],
    settings: &Settings,
    eval: impl Fn(&[usize; N], &[f64; N], &[f64; N]) -> [Reduced; N],
    out: &mut [Option<(Vector4<f64>, usize)>],
) {
    let merit = |c: &Local<'_>, f: &[f64; 2]| (f[0] * c.inv_scale).powi(2) + f[1] * f[1];
    let converged =
        |c: &Local<'_>, f: &[f64; 2]| (f[0] * c.inv_scale).abs().max(f[1].abs()) <= settings.tol;
    // B is reached as 1 - u: near zero it is resolved to the rounding of 1 (a state with
    // B_n = 5e-21 comes back with B = 0), so it may fall short of B_n by that much, and
    // the state returned keeps B_n then.
    let admissible = |c: &Local<'_>, x: f64, l: f64, z: f64, b: f64| {
        l >= 0.0 && b >= c.b_n - f64::EPSILON && b < 1.0 && x > 0.0 && z >= 0.0 && z.is_finite()
    };
    let mut next = 0;
    // A lane on system `sys` at the trial state or, where `predict` allows and the yield
    // function there is above CONE_START_ABOVE, about to try the shear return: from the
    // trial state Newton closes in slowly far outside the surface (the yield function falls
    // like 1/(1 + cλ)²). The start's evaluation, in the lanes with the others' iterations,
    // counts as an iteration.
    let start = |sys: usize, predict: bool| {
        let c = &ls[sys];
        let (f, j) = c.reduced_at_trial();
        let mut s = Lane {
            sys,
            x: c.x_tr,
            f,
            j,
            live: true,
            ..Lane::default()
        };
        if predict && f[1] > CONE_START_ABOVE {
            if let Some(l0) = c.cone_start() {
                (s.xt, s.lt, s.pending) = (c.x_tr, l0, true);
            }
        }
        s
    };
    // A lane that failed from the shear return starts again from the trial state (its
    // iterations carried on); `false` where it had started there.
    let restart = |s: &mut Lane| {
        if !s.predicted {
            return false;
        }
        let it = s.it;
        *s = start(s.sys, false);
        s.it = it;
        true
    };
    let mut take = |s: &mut Lane| {
        if next < ls.len() {
            *s = start(next, true);
            next += 1;
        } else {
            s.live = false;
        }
    };
    let mut lanes = [Lane::default(); N];
    lanes.iter_mut().for_each(&mut take);
    loop {
        let mut any = false;
        for s in lanes.iter_mut() {
            // A lane starting an iteration without a direction has failed: the next system.
            while s.live && !s.search && !s.pending && {
                let c = &ls[s.sys];
                !(s.it < settings.max_iter && s.direction(|f| merit(c, f)))
            } {
                if !restart(s) {
                    take(s);
                }
            }
            if !s.pending {
                (s.xt, s.lt) = (s.x + s.alpha * s.dx, s.l + s.alpha * s.dl);
            }
            any |= s.live;
        }
        if !any {
            return;
        }
        let tried = eval(
            &lanes.map(|s| s.sys),
            &lanes.map(|s| s.xt),
            &lanes.map(|s| s.lt),
        );
        for (s, (ft, jt, z, b)) in lanes.iter_mut().zip(tried) {
            if !s.live {
                continue;
            }
            let c = &ls[s.sys];
            let mt = merit(c, &ft);
            if s.pending {
                // The shear return, where it is closer than the trial state; it may be the
                // solution already (where the volumetric flow is negligible: then no Newton
                // step could lower the merit).
                s.pending = false;
                if mt < merit(c, &s.f) {
                    (s.l, s.f, s.j, s.it, s.predicted) = (s.lt, ft, jt, 1, true);
                    if converged(c, &ft) && admissible(c, s.x, s.l, z, b) {
                        out[s.sys] = Some((Vector4::new(s.x, z, b.max(c.b_n), s.l), s.it));
                        take(s);
                    }
                }
                continue;
            }
            if mt.is_finite() && mt <= (1.0 - 1e-4 * s.alpha) * s.m0 {
                (s.x, s.l, s.f, s.j, s.search) = (s.xt, s.lt, ft, jt, false);
                if converged(c, &ft) {
                    if admissible(c, s.x, s.l, z, b) {
                        out[s.sys] = Some((Vector4::new(s.x, z, b.max(c.b_n), s.l), s.it + 1));
                    } else if restart(s) {
                        continue;
                    }
                    take(s);
                } else {
                    s.it += 1;
                }
            } else {
                s.alpha *= 0.5;
                s.search = true;
                if s.alpha < 1e-6 && !restart(s) {
                    take(s);
                }
            }
        }
    }
}

/// What the step from `state` with `dstrain` is, from its trial state alone (no solve).
/// Input the step refuses (non-finite, B out of range) counts as plastic: the full step
/// then reports it.
pub(crate) fn trial_outcome(
    par: &Params,
    state: &State,
    dstrain: &Sym,
    settings: &Settings,
) -> Outcome {
    Trial::new(par, state, dstrain).map_or(Outcome::Plastic, |t| t.outcome(par, state.b, settings))
}

/// Brent's method for a root of `f` in `[a, b]`, where `f(a)` and `f(b)` have opposite
/// signs (or one is zero). `None` when they do not or `f` is not finite.
pub(crate) fn brent(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, xtol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (f(a), f(b));
    if !(fa.is_finite() && fb.is_finite()) || fa * fb > 0.0 {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb * fc > 0.0 {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol * m.signum() };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Trial states on the cap, on the cone and in between, from just outside the surface
    /// to far outside, at several B_n.
    /// The local sand and non-local ones (E_B* with m = 1, 1.5 and 2, averages about E_c).
    fn materials() -> Vec<Params> {
        let par = Params::quartz_sand();
        let mut v = vec![par];
        for (m, f) in [(1.0, 1.5), (1.5, 2.0), (2.0, 0.8)] {
            let drive = crate::model::Drive::new(m, f * par.ec).unwrap();
            v.push(par.with_drive(Some(drive)));
        }
        v
    }

    fn cases(par: &Params) -> Vec<Local<'_>> {
        let xc = par.crushing_strain();
        let mut v = Vec::new();
        for &b_n in &[0.0, 0.3, 0.9] {
            for &(fx, fz) in &[
                (1.01, 0.0),
                (1.5, 0.1),
                (3.0, 0.5),
                (0.5, 0.6),
                (0.2, 0.5),
                (1.0, 1.0),
            ] {
                let (x_tr, z_tr) = (fx * xc, fz * xc);
                if yield_of_strains(par, x_tr, z_tr, b_n) > 1e-6 {
                    v.push(Local::new(par, x_tr, z_tr, b_n));
                }
            }
        }
        v
    }

    #[test]
    fn the_reduced_jacobian_is_the_derivative_of_the_reduced_residuals() {
        let pars = materials();
        for c in pars.iter().flat_map(cases) {
            for &(fx, l) in &[(1.0, 1e-3), (0.8, 0.3), (0.95, 5.0)] {
                let x = fx * c.x_tr;
                let (_, j, _, _) = c.reduced(x, l);
                let (hx, hl) = (1e-6 * x, 1e-6 * l);
                for (r, jr) in j.iter().enumerate() {
                    let dfx = (c.reduced(x + hx, l).0[r] - c.reduced(x - hx, l).0[r]) / (2.0 * hx);
                    let dfl = (c.reduced(x, l + hl).0[r] - c.reduced(x, l - hl).0[r]) / (2.0 * hl);
                    let sx = dfx.abs().max(jr[1].abs() * l / x).max(1e-12);
                    let sl = dfl.abs().max(jr[0].abs() * x / l).max(1e-12);
                    assert!(
                        (dfx - jr[0]).abs() <= 1e-6 * sx,
                        "d f{r}/dx: {dfx} vs {}",
                        jr[0]
                    );
                    assert!(
                        (dfl - jr[1]).abs() <= 1e-6 * sl,
                        "d f{r}/dl: {dfl} vs {}",
                        jr[1]
                    );
                }
            }
        }
    }

    #[test]
    fn the_reduced_system_at_the_trial_state_is_its_general_form_there() {
        let pars = materials();
        for c in pars.iter().flat_map(cases) {
            let (f0, j0) = c.reduced_at_trial();
            let (f, j, _, _) = c.reduced(c.x_tr, 0.0);
            for r in 0..2 {
                assert!(
                    (f0[r] - f[r]).abs() <= 1e-13 * (1.0 + f[r].abs()),
                    "f{r}: {f0:?} {f:?}"
                );
                for k in 0..2 {
                    let s = j[r][k].abs().max(1e-300);
                    assert!(
                        (j0[r][k] - j[r][k]).abs() <= 1e-12 * s,
                        "j{r}{k}: {j0:?} {j:?}"
                    );
                }
            }
        }
    }

    /// A deterministic stream of numbers in [0, 1) (xorshift64*).
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn a_batch_gives_each_step_what_it_gets_alone_bit_for_bit() {
        let par = Params::quartz_sand();
        let settings = Settings::backward_euler();
        let mut rng = Stream(0x9e37_79b9_7f4a_7c15);
        // Start states along compression paths that crush (B up to about 0.9).
        let mut starts = Vec::new();
        for path in 0..12 {
            let mut st = State::virgin();
            let shear = 0.15 * path as f64 / 11.0;
            let d =
                Sym::from_column_slice(&[3e-3, 3e-3 - shear * 1e-2, 3e-3, shear * 4e-3, 0.0, 0.0]);
            for _ in 0..30 {
                st = step(&par, &st, &d, &settings).map_or(st, |r| r.0);
                starts.push(st);
            }
        }
        // Increments from 1e-8 to 3 in random directions, mostly compressive (crushing),
        // some tensile (elastic, opening), a few non-finite (bad input).
        let (mut crushing, mut fallback, mut others) = (0, 0, 0);
        let mut batch = StepBatch::new(&par, &settings);
        let mut kept = Vec::new();
        let mut check = |tag: usize,
                         got: Result<(State, Outcome, usize), IntegrationError>,
                         kept: &[(State, Sym)]| {
            let (st, d) = &kept[tag];
            let alone = step(&par, st, d, &settings);
            assert_eq!(format!("{got:?}"), format!("{alone:?}"), "step {tag}");
            if matches!(got, Ok((_, _, it)) if it > FAST_PATH_ITERATIONS) {
                fallback += 1;
            }
        };
        for k in 0..6000 {
            let st = starts[(rng.next() * starts.len() as f64) as usize];
            let size = 10f64.powf(-8.0 + 8.5 * rng.next());
            let bias = if rng.next() < 0.85 { 1.0 } else { -1.0 };
            let mut d = Sym::from_fn(|i, _| {
                let r = 2.0 * rng.next() - 1.0;
                size * if i < 3 { bias * 0.6 + 0.5 * r } else { 0.4 * r }
            });
            if k % 997 == 0 {
                d[1] = f64::NAN;
            }
            kept.push((st, d));
            let tag = kept.len() - 1;
            if batch.push(tag, &st, &d) {
                crushing += 1;
                if batch.is_full() || rng.next() < 0.05 {
                    // Full batches and, now and then, part-filled ones.
                    batch.solve(|t, r| check(t, r, &kept));
                }
            } else {
                others += 1;
            }
        }
        batch.solve(|t, r| check(t, r, &kept));
        assert!(batch.is_empty());
        assert!(
            crushing > 3000 && others > 500,
            "{crushing} crushing, {others} others"
        );
        assert!(
            fallback > 0,
            "no step needed the fallback: the test misses that path"
        );
    }

    #[test]
    fn the_reduced_newton_solves_the_full_system() {
        for par in materials() {
            reduced_newton_solves_the_full_system(&par);
        }
    }

    /// [`the_reduced_newton_solves_the_full_system`] for one material.
    fn reduced_newton_solves_the_full_system(par: &Params) {
        let settings = Settings::backward_euler();
        let all = cases(par);
        let total = all.len();
        assert!(total >= 6, "{total} cases");
        let mut solved = 0;
        for c in all {
            let Some((xs, it)) = c.reduced_newton(&settings) else {
                continue;
            };
            if !c.drive_positive(&xs) {
                // E_B* clipped at the solution: Local::solve leaves it to the full solve.
                continue;
            }
            solved += 1;
            assert!(it <= FAST_PATH_ITERATIONS);
            let (r, _) = c.eval(&xs);
            assert!(
                c.scaled_norm(&xs, &r) <= 1e-10,
                "full residual {r:?} at {xs:?}"
            );
            // The full system's solve: Newton from the trial state, or where that diverges
            // (a trial far outside the cone, which the reduced Newton now takes from the
            // shear return) the bracketed solve polished by Newton.
            let (full, _) = c.fallback(&settings).expect("the full system is solved");
            for k in 0..4 {
                let s = full[k].abs().max(c.scale * 1e-3);
                assert!(
                    (xs[k] - full[k]).abs() <= 1e-8 * s,
                    "unknown {k}: {xs:?} vs {full:?}"
                );
            }
        }
        // The local material's every case; a non-local one's most (the rest take the full
        // solve, as [`Local::solve`] does).
        let want = if par.drive.is_none() { 12 } else { total / 2 };
        assert!(
            solved >= want,
            "the reduced Newton solved only {solved} of {total} cases ({:?})",
            par.drive
        );
    }

    /// Trial states far outside the friction cone at nearly zero pressure, two of the
    /// roller mill's free surface (dumped from the default scene): from the trial state the
    /// reduced Newton closed in by a factor of about 2.3 an iteration and spent its 20 (the
    /// full system took them, 12 iterations more); from the shear return
    /// ([`Local::cone_start`]) it takes one or two, and ends where the full system's Newton
    /// does. In the second the shear return is the solution already. Both have a B below
    /// the rounding of 1 (5e-21 and 0), which the reduced Newton's B (reached as 1 - u) does
    /// not resolve: the solution keeps B_n.
    #[test]
    fn far_outside_the_cone_the_reduced_newton_starts_from_the_shear_return() {
        let par = Params::from_slice(&[3e8, 2e8, 3e5, 1.3, 70.0, 0.871_038_344_059_701_2]).unwrap();
        let settings = Settings::backward_euler();
        let r2 = std::f64::consts::SQRT_2;
        // Host stress and strain increment (11, 22, 33, 12; tension positive, tensor shear)
        // to the model's Mandel form; B.
        let model = |h: [f64; 4]| Sym::new(-h[0], -h[1], -h[2], 0.0, 0.0, -r2 * h[3]);
        let cases = [
            (
                [
                    -2.020_512_692_548_125_5e-5,
                    -1.416_232_651_696_809e-4,
                    -8.083_339_816_873_05e-5,
                    -3.944_233_284_457_129e-7,
                ],
                [
                    1.028_763_006_840_691_6e-10,
                    -1.035_653_722_499_831_8e-10,
                    0.0,
                    -2.229_869_502_187_287_5e-12,
                ],
                4.788_677_260_419_608e-21,
            ),
            (
                [0.0; 4],
                [
                    1.011_589_045_115_708_2e-10,
                    -1.014_285_287_229_751_5e-10,
                    0.0,
                    -6.580_994_476_866_017e-13,
                ],
                0.0,
            ),
        ];
        for (k, (sig, d, b)) in cases.into_iter().enumerate() {
            let state = State {
                stress: model(sig),
                b,
                ..State::default()
            };
            let t = Trial::new(&par, &state, &model(d)).unwrap();
            assert_eq!(t.outcome(&par, b, &settings), Outcome::Plastic);
            let c = t.local(&par, b);
            assert!(c.cone_start().is_some(), "case {k}");
            let (xs, it) = c
                .reduced_newton(&settings)
                .expect("the reduced Newton converges");
            assert!(it <= 2, "case {k}: {it} iterations");
            assert!(xs[2] >= b, "case {k}: B {} below B_n {b}", xs[2]);
            let start = Vector4::new(c.x_tr, c.z_tr, c.b_n, 0.0);
            let (full, _, _) = c
                .newton(start, &settings)
                .expect("the full Newton converges");
            for i in 0..2 {
                assert!(
                    (xs[i] - full[i]).abs() <= 1e-8 * full[i].abs(),
                    "case {k}, unknown {i}: {xs:?} vs {full:?}"
                );
            }
        }
    }

    /// A Newton that cannot reach its tolerance (here one below rounding) fails, unless the
    /// floor it is given admits where it ended; what it then accepts is the converged state.
    #[test]
    fn newton_accepts_up_to_its_floor_where_rounding_stops_it() {
        let par = Params::quartz_sand();
        let settings = Settings::backward_euler();
        let unreachable = Settings {
            tol: 1e-30,
            max_iter: 30,
            ..settings
        };
        let mut checked = 0;
        for c in cases(&par) {
            let start = Vector4::new(c.x_tr, c.z_tr, c.b_n, 0.0);
            let Ok((good, _, _)) = c.newton(start, &settings) else {
                continue;
            };
            assert!(matches!(
                c.newton(start, &unreachable),
                Err(IntegrationError::NotConverged { .. })
            ));
            let (xs, _, it) = c
                .newton_to(start, &unreachable, ROUNDING_FLOOR * settings.tol)
                .expect("accepted at the floor");
            assert_eq!(it, unreachable.max_iter);
            let (r, _) = c.eval(&xs);
            assert!(c.scaled_norm(&xs, &r) <= ROUNDING_FLOOR * settings.tol);
            for k in 0..4 {
                let s = good[k].abs().max(c.scale * 1e-3);
                assert!((xs[k] - good[k]).abs() <= 1e-8 * s, "{k}: {xs:?} {good:?}");
            }
            checked += 1;
        }
        assert!(checked >= 12, "{checked} cases");
    }
}
