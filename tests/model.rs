//! The model against independent checks: closed forms, finite-difference tangents,
//! energy balance, objectivity, admissibility, and every bad-input case.

use breakage::abaqus::standard::{standard_update, Failure, Fields, StandardResult, Where};
use breakage::abaqus::Hypothesis;
use breakage::model::tensor::{self, Sym};
use breakage::model::{
    breakage_energy, elastic_strain, free_energy, integrate, yield_value, Outcome, Params,
    Settings, State,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

fn sand() -> Params {
    Params::quartz_sand()
}

fn iso(dv: f64) -> Sym {
    tensor::identity() * (dv / 3.0)
}

// ---------------------------------------------------------------- closed forms

/// Volumetric strain of isotropic compression at breakage B, from the flow rule:
/// ε_v = ε_ve + ε_vp with ε_ve = p_cr / (K (1-B)) on the cap and
/// dε_vp = tan²ω E_B dB / p  ⇒  ε_vp = tan²ω E_c / (p_cr (1-ϑ)) ln((1-ϑB)/(1-B)).
fn iso_volumetric_strain(par: &Params, b: f64) -> f64 {
    let pcr = par.crushing_pressure();
    let tan2 = par.sin2 / par.cos2;
    pcr / (par.k * (1.0 - b))
        + tan2 * par.ec / (pcr * (1.0 - par.theta)) * ((1.0 - par.theta * b) / (1.0 - b)).ln()
}

#[test]
fn isotropic_onset_is_the_comminution_pressure() {
    let par = sand();
    let pcr = par.crushing_pressure();
    assert!((pcr - (2.0 * par.k * par.ec / par.theta).sqrt()).abs() < 1e-9 * pcr);
    let set = Settings::default();
    let below = integrate(
        &par,
        &State::virgin(),
        &iso(par.crushing_strain() * (1.0 - 1e-9)),
        &set,
        false,
    )
    .unwrap();
    assert_eq!(below.outcome, Outcome::Elastic);
    assert_eq!(below.state.b, 0.0);
    let above = integrate(
        &par,
        &State::virgin(),
        &iso(par.crushing_strain() * (1.0 + 1e-6)),
        &set,
        false,
    )
    .unwrap();
    assert_eq!(above.outcome, Outcome::Plastic);
    assert!(above.state.b > 0.0 && above.state.b < 1e-5);
    let (p, q) = tensor::stress_invariants(&above.state.stress);
    assert!((p / pcr - 1.0).abs() < 2e-6, "p = {p}, p_cr = {pcr}");
    assert!(q.abs() < 1e-6);
}

/// Runs isotropic compression to ε_v = 0.2 in steps `dv`, returns (worst |p/p(B)-1|,
/// worst |ε_v/ε_v(B)-1| over the plastic steps).
fn isotropic_errors(par: &Params, dv: f64, set: &Settings) -> (f64, f64) {
    let (mut st, mut ev) = (State::virgin(), 0.0);
    let (mut ep, mut evr) = (0.0f64, 0.0f64);
    let pcr = par.crushing_pressure();
    let n = (0.2 / dv).round() as usize;
    for _ in 0..n {
        let u = integrate(par, &st, &iso(dv), set, false).unwrap();
        st = u.state;
        ev += dv;
        if u.outcome == Outcome::Plastic {
            let (p, _) = tensor::stress_invariants(&st.stress);
            let b = st.b;
            ep = ep.max((p / (pcr * (1.0 - par.theta * b) / (1.0 - b)) - 1.0).abs());
            evr = evr.max((ev / iso_volumetric_strain(par, b) - 1.0).abs());
        }
    }
    assert!(st.b > 0.3, "the path must crush well (B = {})", st.b);
    (ep, evr)
}

#[test]
fn isotropic_crushing_follows_the_closed_forms() {
    for par in [sand(), Params::new(1e9, 5e8, 1e6, 1.1, 40.0, 0.6).unwrap()] {
        let be = Settings::backward_euler();
        let (ep_coarse, ev_coarse) = isotropic_errors(&par, 4e-3, &be);
        let (ep_fine, ev_fine) = isotropic_errors(&par, 1e-3, &be);
        let (ep_finest, ev_finest) = isotropic_errors(&par, 2.5e-4, &be);
        eprintln!(
            "isotropic: p(B) error {ep_finest:.1e}; eps_v error {ev_coarse:.2e} {ev_fine:.2e} {ev_finest:.2e}"
        );
        // The yield condition holds at the end of each step: p(B) to round-off.
        assert!(ep_coarse.max(ep_fine).max(ep_finest) < 1e-10);
        // ε_v(B) is integrated by backward Euler: first order, to the closed form.
        assert!(ev_finest < 2e-3, "eps_v error {ev_finest}");
        let (r1, r2) = (ev_coarse / ev_fine, ev_fine / ev_finest);
        assert!(
            r1 > 3.0 && r1 < 5.0 && r2 > 3.0 && r2 < 5.0,
            "order ratios {r1} {r2}"
        );
    }
}

#[test]
fn default_scheme_converges_faster_than_first_order_to_the_closed_form() {
    // Richardson-extrapolated backward Euler with the error control switched off (a loose
    // accuracy), so that the order shows.
    let par = sand();
    let loose = Settings {
        accuracy: 1.0,
        ..Settings::default()
    };
    let (p1, e1) = isotropic_errors(&par, 4e-3, &loose);
    let (p2, e2) = isotropic_errors(&par, 1e-3, &loose);
    eprintln!("Richardson isotropic: eps_v error {e1:.2e} at 4e-3, {e2:.2e} at 1e-3 (ratio {:.1}); p(B) error {p1:.1e}, {p2:.1e}", e1 / e2);
    // An extrapolated state may lie just inside the yield surface: p(B) then holds to the
    // scheme's accuracy, converging at second order, rather than to round-off.
    assert!(p1 < 1e-3 && p2 < p1 / 10.0, "p(B) errors {p1} {p2}");
    // Order about 1.5 over the path (the elastic-plastic kink inside a step costs half an
    // order), against 1 for backward Euler (ratio 4).
    assert!(e1 / e2 > 6.0, "not better than first order: {e1} {e2}");
    let (_, e_be) = isotropic_errors(&par, 4e-3, &Settings::backward_euler());
    assert!(e1 < e_be / 10.0, "Richardson {e1} vs backward Euler {e_be}");
    // With the default error control the 4e-3 steps meet the closed form better still.
    let (_, e_def) = isotropic_errors(&par, 4e-3, &Settings::default());
    assert!(e_def <= e1 * 1.0001);
}

#[test]
fn gsd_grading_index_of_the_mill_feed_is_the_builtin_theta() {
    let g = breakage::gsd::Grading::mill_feed();
    assert!((g.grading_index() - sand().theta).abs() < 5e-4);
}

// ---------------------------------------------------------------- consistent tangent

/// The host components of a 3D vector in ABAQUS order (11, 22, 33, 12, 13, 23).
fn voigt(h: Hypothesis, v: &[f64]) -> Vec<f64> {
    match h {
        Hypothesis::PlaneStress => vec![v[0], v[1], v[3]],
        _ => v[..h.ntens()].to_vec(),
    }
}

struct Host {
    h: Hypothesis,
    props: Vec<f64>,
    stress: Vec<f64>,
    statev: Vec<f64>,
}

impl Host {
    fn new(h: Hypothesis, props: &[f64]) -> Self {
        Host {
            h,
            props: props.to_vec(),
            stress: vec![0.0; h.ntens()],
            statev: vec![0.0; 9],
        }
    }
    fn call(&self, d: &[f64], set: &Settings) -> Result<StandardResult, Failure> {
        standard_update(
            self.h,
            &self.props,
            &self.stress,
            &self.statev,
            d,
            Fields::None,
            set,
            true,
            Where::default(),
        )
    }
    fn step(&mut self, d: &[f64]) -> StandardResult {
        let r = self.call(d, &Settings::default()).unwrap();
        self.stress = r.stress[..self.h.ntens()].to_vec();
        r.write_statev(&mut self.statev);
        r
    }
    /// Worst entry error of DDSDDE against central differences of the stress update.
    fn tangent_error(&self, d: &[f64]) -> (f64, StandardResult) {
        let n = self.h.ntens();
        let r = self.call(d, &Settings::default()).unwrap();
        let scale = r.ddsdde[..n * n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let hstep = 1e-8;
        let mut worst: f64 = 0.0;
        for j in 0..n {
            let (mut dp, mut dm) = (d.to_vec(), d.to_vec());
            dp[j] += hstep;
            dm[j] -= hstep;
            let sp = self.call(&dp, &Settings::default()).unwrap().stress;
            let sm = self.call(&dm, &Settings::default()).unwrap().stress;
            for i in 0..n {
                let fd = (sp[i] - sm[i]) / (2.0 * hstep);
                worst = worst.max((fd - r.ddsdde[j * n + i]).abs() / scale);
            }
        }
        (worst, r)
    }
}

/// Which part of the yield surface a plastic state is on: the share of the cone term.
fn cone_share(par: &Params, r: &StandardResult) -> f64 {
    let (p, q) = tensor::stress_invariants(&r.state.stress);
    let cone = (q / (par.m * p)).powi(2);
    let cap = (1.0 - r.state.b).powi(2) * breakage_energy(par, &r.state.stress, r.state.b) / par.ec;
    cone / (cone + cap)
}

#[test]
fn consistent_tangent_matches_finite_differences() {
    let mut worst_all: f64 = 0.0;
    // Plane stress needs M > 1.5 (see the plane-stress guard); the others use the sand.
    let steep = [3.0e8, 2.0e8, 3.0e5, 2.5, 70.0, 0.871];
    let cases: [(Hypothesis, &[f64]); 3] = [
        (Hypothesis::Tridimensional, &sand().to_array()),
        (Hypothesis::PlaneStrain, &sand().to_array()),
        (Hypothesis::PlaneStress, &steep),
    ];
    for (h, props) in cases {
        let par = Params::from_slice(props).unwrap();
        let all = [-1.0e-3, -0.7e-3, -0.8e-3, 0.3e-3, -0.2e-3, 0.25e-3];
        // (a) elastic: a small unloading after some loading.
        // (b) crushing cap: mostly volumetric compression past p_cr.
        // (c) friction cone: shear at moderate pressure.
        let cap_path = [-4e-3, -4e-3, -4e-3, 0.1e-3, 0.05e-3, -0.05e-3];
        let mut kinds = Vec::new();
        {
            let mut host = Host::new(h, props);
            for _ in 0..6 {
                host.step(&voigt(h, &cap_path));
            }
            let unload: Vec<f64> = voigt(h, &all).iter().map(|v| -0.2 * v).collect();
            let (e, r) = host.tangent_error(&unload);
            assert_eq!(r.iterations, 0, "{h:?}: the unloading step must be elastic");
            kinds.push(("elastic", e));
            let (e, r) = host.tangent_error(&voigt(h, &cap_path));
            assert!(
                r.iterations > 0 && r.state.b > 0.0,
                "{h:?}: cap step must crush"
            );
            if h != Hypothesis::PlaneStress {
                assert!(
                    cone_share(&par, &r) < 0.3,
                    "{h:?}: not on the cap: {}",
                    cone_share(&par, &r)
                );
            }
            let (p, _) = tensor::stress_invariants(&r.state.stress);
            assert!(
                p > 0.5 * par.crushing_pressure(),
                "{h:?}: cap state not loaded, p = {p}"
            );
            kinds.push(("cap", e));
        }
        {
            let mut host = Host::new(h, props);
            let pre = [-2e-3, -2e-3, -2e-3, 0.0, 0.0, 0.0];
            host.step(&voigt(h, &pre));
            // Plane stress keeps some biaxial compression so the point stays loaded.
            let shear = match h {
                Hypothesis::PlaneStress => [-0.5e-3, -0.4e-3, 0.0, 1.2e-3, 0.0, 0.0],
                _ => [-0.3e-3, 0.2e-3, 0.05e-3, 2e-3, 1e-3, -1.5e-3],
            };
            // Shear until the point yields, then one step more onto the cone.
            let mut yielded = false;
            for _ in 0..30 {
                if host.step(&voigt(h, &shear)).iterations > 0 {
                    yielded = true;
                    break;
                }
            }
            assert!(yielded, "{h:?}: the shear path never yields");
            host.step(&voigt(h, &shear));
            let (e, r) = host.tangent_error(&voigt(h, &shear));
            assert!(r.iterations > 0, "{h:?}: cone step must be plastic");
            assert!(
                cone_share(&par, &r) > 0.7,
                "{h:?}: not on the cone: {}",
                cone_share(&par, &r)
            );
            let (p, _) = tensor::stress_invariants(&r.state.stress);
            assert!(
                p > 0.02 * par.crushing_pressure(),
                "{h:?}: degenerate cone state, p = {p}"
            );
            kinds.push(("cone", e));
        }
        for (kind, e) in kinds {
            eprintln!("tangent {h:?} {kind}: worst entry error {e:.2e} (relative to max |DDSDDE|)");
            assert!(e < 1e-6, "{h:?} {kind}: tangent error {e}");
            worst_all = worst_all.max(e);
        }
    }
    eprintln!("tangent: worst over all cases {worst_all:.2e}");
}

/// Regression: with tiny shear perturbations the extrapolated plastic shear increment
/// (2 Δ_half - Δ_full, both near zero) changed sign, the extrapolation was rejected, and
/// the stress jumped by about 1 Pa: the tangent looked 1e-3 wrong at small isotropic
/// increments. Each scheme's tangent must match finite differences there.
#[test]
fn every_scheme_has_a_consistent_tangent_at_small_increments() {
    use breakage::model::Scheme;
    let par = sand();
    for scheme in [
        Scheme::BackwardEuler,
        Scheme::SplitAtOnset,
        Scheme::Substepping,
        Scheme::Richardson,
    ] {
        let set = Settings {
            scheme,
            ..Settings::default()
        };
        let (mut st, mut worst) = (State::virgin(), 0.0f64);
        for k in 0..1600 {
            let size = [1e-5, 3e-5, 1e-4, 3e-4][k % 4];
            let d = iso(size); // pure: the plastic shear increments are zero, not small
            let u = integrate(&par, &st, &d, &set, true).unwrap();
            if u.outcome == Outcome::Plastic {
                let c = u.tangent.unwrap();
                let h = 1e-9;
                for j in 0..6 {
                    let (mut dp, mut dm) = (d, d);
                    dp[j] += h;
                    dm[j] -= h;
                    let sp = integrate(&par, &st, &dp, &set, false).unwrap().state.stress;
                    let sm = integrate(&par, &st, &dm, &set, false).unwrap().state.stress;
                    for i in 0..6 {
                        // Best of the central and one-sided differences: the schemes change
                        // their number of sub-steps at points, where one side is smooth.
                        let s0 = u.state.stress[i];
                        let e = [
                            (sp[i] - sm[i]) / (2.0 * h),
                            (sp[i] - s0) / h,
                            (s0 - sm[i]) / h,
                        ]
                        .iter()
                        .map(|fd| (fd - c[(i, j)]).abs())
                        .fold(f64::INFINITY, f64::min);
                        worst = worst.max(e / c.amax());
                    }
                }
            }
            if k % 4 == 3 {
                st = u.state;
            }
        }
        eprintln!("{scheme:?}: worst tangent error at small increments {worst:.1e}");
        assert!(st.b > 0.2, "the path must crush");
        assert!(worst < 1e-6, "{scheme:?}: tangent error {worst}");
    }
}

#[test]
fn plane_stress_keeps_sigma33_zero_and_agrees_with_3d() {
    // The plane-stress layer against an independent solve: a 3D host whose thickness
    // strain increment is found here by bisection on its own sigma33.
    let props = [3.0e8, 2.0e8, 3.0e5, 2.5, 70.0, 0.871];
    let mut ps = Host::new(Hypothesis::PlaneStress, &props);
    let mut solid = Host::new(Hypothesis::Tridimensional, &props);
    let inc = [-1e-3, -0.6e-3, 0.4e-3];
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        let r = ps.step(&inc);
        assert!(r.state.stress[2].abs() < 1e-9 * r.state.stress.norm().max(1.0));
        let s33 = |d33: f64| {
            let d = [inc[0], inc[1], d33, inc[2], 0.0, 0.0];
            solid.call(&d, &Settings::default()).unwrap().stress[2]
        };
        // Tension positive: sigma33 grows with d33, and is zero once the point opens.
        let (mut lo, mut hi) = (-0.05, 0.05);
        assert!(s33(lo) < 0.0 && s33(hi) == 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if s33(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let r3 = solid.step(&[inc[0], inc[1], 0.5 * (lo + hi), inc[2], 0.0, 0.0]);
        for (a, b) in [
            (r.stress[0], r3.stress[0]),
            (r.stress[1], r3.stress[1]),
            (r.stress[2], r3.stress[3]),
        ] {
            worst = worst
                .max((a - b).abs() / r3.stress[..6].iter().fold(1.0f64, |m, v| m.max(v.abs())));
        }
        assert!((ps.statev[0] - solid.statev[0]).abs() < 1e-8);
    }
    eprintln!(
        "plane stress vs 3D with bisected thickness strain: worst stress difference {worst:.1e}"
    );
    assert!(worst < 1e-7);
    assert!(
        ps.statev[0] > 0.01,
        "the plane-stress path must crush (B = {})",
        ps.statev[0]
    );
}

// ---------------------------------------------------------------- energy

/// Runs a compressive path; returns (trapezoidal work, change of Ψ, total dissipation,
/// worst violation of the discrete backward-Euler energy identity).
fn energy_path(par: &Params, incs: &[Sym], substeps: usize) -> (f64, f64, f64, f64) {
    // The discrete energy identity checked here is that of one backward-Euler step.
    let set = Settings::backward_euler();
    let mut st = State::virgin();
    let (mut work, mut identity_err) = (0.0, 0.0f64);
    let psi0 = free_energy(par, &st.stress, st.b);
    for inc in incs {
        let d = inc / substeps as f64;
        for _ in 0..substeps {
            let u = integrate(par, &st, &d, &set, false).unwrap();
            let new = u.state;
            work += 0.5 * (st.stress + new.stress).dot(&d);
            if u.outcome != Outcome::Open {
                // σ_{n+1}:Δε = ΔΨ + ΔD + (E_B,n - E_B,n+1) ΔB + ½ (1-ϑB_{n+1}) Δε_e:C0:Δε_e
                let (bn, b1) = (st.b, new.b);
                let de = elastic_strain(par, &new.stress, b1) - elastic_strain(par, &st.stress, bn);
                let (dev, des) = tensor::strain_invariants(&de);
                let quad = (1.0 - par.theta * b1) * (par.k * dev * dev + 3.0 * par.g * des * des);
                let lhs = new.stress.dot(&d);
                let rhs = free_energy(par, &new.stress, b1) - free_energy(par, &st.stress, bn)
                    + new.dissipation()
                    - st.dissipation()
                    + (breakage_energy(par, &st.stress, bn)
                        - breakage_energy(par, &new.stress, b1))
                        * (b1 - bn)
                    + 0.5 * quad;
                let scale = new.stress.norm() * d.norm() + 1e-30;
                identity_err = identity_err.max((lhs - rhs).abs() / scale);
            }
            st = new;
        }
    }
    (
        work,
        free_energy(par, &st.stress, st.b) - psi0,
        st.dissipation(),
        identity_err,
    )
}

fn compressive_path(seed: &[f64], n: usize, size: f64) -> Vec<Sym> {
    (0..n)
        .map(|k| {
            let r = |i: usize| seed[(k * 6 + i) % seed.len()];
            // Volumetric compression with random deviatoric parts of similar size.
            iso(size * (1.0 + r(0)))
                + Sym::new(r(1), r(2), -r(1) - r(2), r(3), r(4), r(5)) * (0.6 * size)
        })
        .collect()
}

#[test]
fn energy_balance_converges_to_zero_with_the_step() {
    let par = sand();
    let seed: Vec<f64> = (0..60).map(|i| (i * 37 % 17) as f64 / 8.5 - 1.0).collect();
    let incs = compressive_path(&seed, 60, 2e-3);
    let mut errs = Vec::new();
    for sub in [1, 4, 16] {
        let (w, dpsi, d, ident) = energy_path(&par, &incs, sub);
        let err = (w - dpsi - d).abs() / w.abs();
        eprintln!("energy: substeps {sub}: work {w:.4e} J/m3, dPsi {dpsi:.4e}, D {d:.4e}, balance error {err:.2e}, BE identity {ident:.1e}");
        assert!(d > 0.2 * w, "the path must dissipate (D = {d}, W = {w})");
        assert!(ident < 1e-9, "discrete energy identity violated: {ident}");
        errs.push(err);
    }
    assert!(errs[2] < 2e-3, "balance error {errs:?}");
    assert!(
        errs[0] / errs[1] > 2.5 && errs[1] / errs[2] > 2.5,
        "not converging: {errs:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct(
            "tests/proptest-regressions/model.txt",
        ))),
        ..ProptestConfig::default()
    })]

    /// Random compressive paths: work = ΔΨ + the three dissipations (to the integration
    /// error), each dissipation and B non-decreasing, B < 1, y ≤ tol after each return,
    /// and the discrete backward-Euler energy identity to round-off.
    #[test]
    fn random_paths_balance_energy(seed in prop::collection::vec(-1.0f64..1.0, 6..120), size in 2e-4f64..3e-3) {
        let par = sand();
        let incs = compressive_path(&seed, 40, size);
        let set = Settings::default();
        let mut st = State::virgin();
        for inc in &incs {
            for _ in 0..8 {
                let u = integrate(&par, &st, &(inc / 8.0), &set, false).unwrap();
                let new = u.state;
                prop_assert!(new.b >= st.b && new.b < 1.0);
                prop_assert!(new.diss_breakage >= st.diss_breakage);
                prop_assert!(new.diss_compaction >= st.diss_compaction);
                prop_assert!(new.diss_friction >= st.diss_friction);
                prop_assert!(new.stress.iter().all(|v| v.is_finite()));
                if u.outcome == Outcome::Plastic {
                    prop_assert!(yield_value(&par, &new.stress, new.b).abs() < 1e-9);
                }
                st = new;
            }
        }
        let (w, dpsi, d, ident) = energy_path(&par, &incs, 8);
        prop_assert!(ident < 1e-8, "identity {}", ident);
        prop_assert!((w - dpsi - d).abs() <= 2e-2 * w.abs() + 1e-9, "W {} dPsi {} D {}", w, dpsi, d);
    }

    /// Any path, tension included, increments up to 10% strain: every increment converges,
    /// no NaN, B in [0, 1) and non-decreasing, the energy released at openings
    /// non-negative, stress zero where open, y <= tol elsewhere.
    #[test]
    fn any_path_stays_admissible(seed in prop::collection::vec(-1.0f64..1.0, 6..60), log_size in -5.0f64..-1.0, m in 0.5f64..2.5) {
        let size = 10f64.powf(log_size);
        let par = Params::new(3e8, 2e8, 3e5, m, 70.0, 0.871).unwrap();
        let set = Settings::default();
        let mut st = State::virgin();
        for k in 0..30 {
            let r = |i: usize| seed[(k * 6 + i) % seed.len()];
            let d = Sym::new(r(0), r(1), r(2), r(3), r(4), r(5)) * size;
            match integrate(&par, &st, &d, &set, true) {
                Ok(u) => {
                    prop_assert!(u.state.b >= st.b && u.state.b < 1.0);
                    prop_assert!(u.state.diss_opening >= st.diss_opening);
                    prop_assert!(u.state.stress.iter().all(|v| v.is_finite()));
                    prop_assert!(u.tangent.unwrap().iter().all(|v| v.is_finite()));
                    if u.outcome == Outcome::Open {
                        prop_assert!(u.state.stress.norm() == 0.0);
                    } else {
                        prop_assert!(yield_value(&par, &u.state.stress, u.state.b) < 1e-9);
                    }
                    st = u.state;
                }
                Err(e) => prop_assert!(false, "increment {} did not integrate: {}", k, e),
            }
        }
    }
}

/// Regression: a large increment whose trial state lies far outside the friction cone
/// made Newton from the trial state stall (λ < 0, B < B_n); the bracketed fallback must
/// take over and converge.
#[test]
fn large_increment_far_outside_the_cone_converges() {
    let par = sand();
    let set = Settings::default();
    let pre = integrate(
        &par,
        &State::virgin(),
        &(Sym::new(0.014, 0.0135, 0.0145, 0.0005, 0.0, 0.0008) * 0.2),
        &set,
        false,
    )
    .unwrap();
    assert_eq!(pre.outcome, Outcome::Elastic);
    let d = Sym::new(0.2, -0.6, 0.4, 0.8, -0.6, 1.0) * 0.04 + tensor::identity() * 0.004;
    let u = integrate(&par, &pre.state, &d, &set, true).unwrap();
    assert_eq!(u.outcome, Outcome::Plastic);
    assert!(
        u.iterations > 20,
        "expected the fallback to be needed ({} iterations)",
        u.iterations
    );
    assert!(yield_value(&par, &u.state.stress, u.state.b).abs() < 1e-9);
    assert!(u.tangent.unwrap().iter().all(|v| v.is_finite()));
}

#[test]
fn opening_releases_the_deviatoric_energy_at_p_zero() {
    let par = sand();
    let set = Settings::default();
    // Elastic state with some shear, then a large extension: the trial path crosses p = 0.
    let st = integrate(
        &par,
        &State::virgin(),
        &Sym::new(2e-3, 1e-3, 1e-3, 0.0, 0.0, 1e-4),
        &set,
        false,
    )
    .unwrap()
    .state;
    let d = Sym::new(-6e-3, -3e-3, -3e-3, 0.0, 0.0, 2e-4);
    let u = integrate(&par, &st, &d, &set, false).unwrap();
    assert_eq!(u.outcome, Outcome::Open);
    // Closed form: trial ε_v(α) = 4e-3 - 12e-3 α hits 0 at α = 1/3; the deviator there is
    // e(1/3) of ε_n + d/3 and the released energy G e:e (B = 0).
    let e = tensor::deviator(&(elastic_strain(&par, &st.stress, 0.0) + d / 3.0));
    assert!((u.state.diss_opening - par.g * e.dot(&e)).abs() < 1e-9 * u.state.diss_opening);
    assert_eq!(u.state.b, st.b);
}

// ---------------------------------------------------------------- objectivity

#[test]
fn rotated_path_gives_rotated_stress() {
    let par = sand();
    let set = Settings::default();
    let rot = Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)),
        0.9,
    );
    let q: Matrix3<f64> = *rot.matrix();
    let rotate = |a: &Sym| tensor::from_matrix(&(q * tensor::to_matrix(a) * q.transpose()));
    let inc = Sym::new(1.5e-3, 0.4e-3, 0.9e-3, 0.3e-3, -0.2e-3, 0.5e-3);
    let (mut a, mut b) = (State::virgin(), State::virgin());
    for _ in 0..60 {
        a = integrate(&par, &a, &inc, &set, false).unwrap().state;
        b = integrate(&par, &b, &rotate(&inc), &set, false)
            .unwrap()
            .state;
        let diff = (rotate(&a.stress) - b.stress).norm();
        assert!(diff < 1e-8 * a.stress.norm().max(1.0), "diff {diff}");
        assert!((a.b - b.b).abs() < 1e-12);
    }
    assert!(a.b > 0.05, "the path must crush (B = {})", a.b);
}

// ---------------------------------------------------------------- Newton statistics

#[test]
fn newton_converges_quadratically_in_few_iterations() {
    // Iterations of single backward-Euler solves (composite schemes sum theirs).
    let par = sand();
    let set = Settings::backward_euler();
    let mut hist = [0usize; 61];
    for (dir, size) in [
        (iso(1.0), 1e-3),
        (Sym::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0), 4e-3),
        (Sym::new(0.3, 0.3, 0.3, 0.0, 0.0, 0.9), 2e-3),
        (Sym::new(1.0, 0.2, 0.0, 0.4, 0.3, 0.2), 2e-2),
    ] {
        let mut st = State::virgin();
        for _ in 0..(0.25 / size) as usize {
            let u = integrate(&par, &st, &(dir * size), &set, false).unwrap();
            hist[u.iterations] += 1;
            st = u.state;
        }
    }
    let plastic: usize = hist[1..].iter().sum();
    let worst = hist.iter().rposition(|&c| c > 0).unwrap();
    let typical = (1..61).max_by_key(|&i| hist[i]).unwrap();
    eprintln!("newton: {plastic} plastic steps; typical {typical} iterations, worst {worst}; histogram {:?}", &hist[..=worst]);
    assert!(worst <= 10, "worst {worst}");
    assert!(typical <= 5);
}

// ---------------------------------------------------------------- bad input

fn call(
    h: Hypothesis,
    props: &[f64],
    statev: &[f64],
    d: &[f64],
) -> Result<StandardResult, Failure> {
    let at = Where {
        noel: Some(12),
        npt: Some(4),
    };
    standard_update(
        h,
        props,
        &vec![0.0; h.ntens()],
        statev,
        d,
        Fields::None,
        &Settings::default(),
        true,
        at,
    )
}

#[test]
fn each_bad_input_is_fatal_and_named() {
    use breakage::abaqus::standard::check_sizes;
    let good = sand().to_array();
    let at = Where {
        noel: Some(12),
        npt: Some(4),
    };
    fn fatal<T: std::fmt::Debug>(r: Result<T, Failure>) -> String {
        match r {
            Err(Failure::Fatal(m)) => m,
            other => panic!("expected a fatal error, got {other:?}"),
        }
    }
    let suffix = "(element 12, integration point 4)";
    let bad = [
        (0, -1.0, "PROPS(1) = K"),
        (1, 0.0, "PROPS(2) = G"),
        (2, f64::NAN, "PROPS(3) = Ec"),
        (3, -2.0, "PROPS(4) = M"),
        (4, 90.0, "PROPS(5) = omega"),
        (5, 1.0, "PROPS(6) = theta"),
    ];
    for (i, v, name) in bad {
        let mut p = good;
        p[i] = v;
        let m = fatal(call(Hypothesis::Tridimensional, &p, &[0.0; 6], &[-1e-4; 6]));
        assert!(
            m.contains(name) && m.contains("valid is") && m.ends_with(suffix),
            "{m}"
        );
    }
    let m = fatal(check_sizes(3, 3, 6, 5, 6, at).map(|_| ()));
    assert!(
        m.contains("NSTATV = 5 is too small") && m.ends_with(suffix),
        "{m}"
    );
    let m = fatal(check_sizes(3, 3, 6, 6, 5, at).map(|_| ()));
    assert!(m.contains("NPROPS = 5 is too small"), "{m}");
    let m = fatal(check_sizes(1, 2, 3, 6, 6, at).map(|_| ()));
    assert!(m.contains("NDI = 1, NSHR = 2 is not supported"), "{m}");
    let m = fatal(check_sizes(3, 1, 6, 6, 6, at).map(|_| ()));
    assert!(m.contains("NTENS = 6 does not equal NDI + NSHR = 4"), "{m}");
    assert!(check_sizes(2, 1, 3, 6, 6, at).is_ok() && check_sizes(3, 1, 4, 9, 7, at).is_ok());
    let m = fatal(call(
        Hypothesis::Tridimensional,
        &good,
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.0; 6],
    ));
    assert!(m.contains("STATEV(1) = B = 1"), "{m}");
    let m = fatal(call(
        Hypothesis::Tridimensional,
        &good,
        &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
        &[0.0; 6],
    ));
    assert!(m.contains("STATEV(3) = NaN is not finite"), "{m}");
    let m = fatal(standard_update(
        Hypothesis::PlaneStrain,
        &good,
        &[0.0, f64::INFINITY, 0.0, 0.0],
        &[0.0; 6],
        &[0.0; 4],
        Fields::None,
        &Settings::default(),
        true,
        at,
    ));
    assert!(m.contains("STRESS(2) = inf is not finite"), "{m}");
    let m = fatal(call(Hypothesis::PlaneStress, &good, &[0.0; 6], &[-1e-4; 3]));
    assert!(m.contains("too small for plane stress"), "{m}");
}

/// Regression (found by the fuzzer): a finite but absurd stress (-4.5e306 Pa) overflowed
/// the residuals to infinity, and the line search halved its step forever. It must come
/// back at once as a cut-back.
#[test]
fn absurd_finite_stress_is_a_prompt_cut_back() {
    let stress = [
        -17656250.0,
        -1.5e-285,
        -4.494231235309512e306,
        19843750.0,
        19843750.0,
        19843750.0,
    ];
    let statev = [0.1953125, 0.0, 0.0, 0.0, 0.0, 0.0];
    let d = [-0.0059, 0.0496, 0.0496, 0.0496, 0.0496, -0.0059];
    let t = std::time::Instant::now();
    let r = standard_update(
        Hypothesis::Tridimensional,
        &sand().to_array(),
        &stress,
        &statev,
        &d,
        Fields::None,
        &Settings::default(),
        true,
        Where::default(),
    );
    assert!(matches!(r, Err(Failure::CutBack(_))), "{r:?}");
    assert!(t.elapsed().as_secs_f64() < 1.0, "took {:?}", t.elapsed());
}

#[test]
fn failed_increments_ask_for_a_cut_back() {
    let good = sand().to_array();
    let mut d = [-1e-4; 6];
    d[4] = f64::NAN;
    match call(Hypothesis::Tridimensional, &good, &[0.0; 6], &d) {
        Err(Failure::CutBack(m)) => assert!(m.contains("DSTRAN(5) = NaN"), "{m}"),
        other => panic!("{other:?}"),
    }
    // A local solve that cannot converge (an unreachable tolerance) is a cut-back.
    let tight = Settings {
        tol: 0.0,
        max_iter: 3,
        ..Settings::default()
    };
    let r = standard_update(
        Hypothesis::Tridimensional,
        &good,
        &[0.0; 6],
        &[0.0; 6],
        &[-0.1, -0.1, -0.1, 0.0, 0.0, 0.0],
        Fields::None,
        &tight,
        true,
        Where::default(),
    );
    match r {
        Err(Failure::CutBack(m)) => assert!(m.contains("did not converge"), "{m}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn props7_selects_the_scheme_and_its_accuracy() {
    use breakage::abaqus::standard::settings_from_props;
    use breakage::model::Scheme;
    let base = Settings::default();
    let at = Where::default();
    let p = |v: Option<f64>| {
        let mut p = sand().to_array().to_vec();
        p.extend(v);
        p
    };
    assert_eq!(settings_from_props(&p(None), &base, at).unwrap(), base);
    assert_eq!(settings_from_props(&p(Some(0.0)), &base, at).unwrap(), base);
    assert_eq!(
        settings_from_props(&p(Some(-1.0)), &base, at)
            .unwrap()
            .scheme,
        Scheme::BackwardEuler
    );
    let s = settings_from_props(&p(Some(1e-4)), &base, at).unwrap();
    assert_eq!((s.scheme, s.accuracy), (Scheme::Richardson, 1e-4));
    for bad in [0.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        match settings_from_props(&p(Some(bad)), &base, at) {
            Err(Failure::Fatal(m)) => assert!(
                m.contains("PROPS(7) = ") && m.contains("integration accuracy"),
                "{m}"
            ),
            other => panic!("{bad}: {other:?}"),
        }
    }
    // And it reaches the update: backward Euler and the default differ on a crushing step.
    let run = |props: &[f64]| {
        standard_update(
            Hypothesis::Tridimensional,
            props,
            &[0.0; 6],
            &[0.0; 9],
            &[-0.06, -0.06, -0.06, 0.0, 0.0, 0.0],
            Fields::None,
            &base,
            true,
            at,
        )
        .unwrap()
        .state
        .b
    };
    let (b_default, b_be, b_be_direct) = (run(&p(None)), run(&p(Some(-1.0))), {
        let u = breakage::model::backward_euler(
            &sand(),
            &State::virgin(),
            &iso(0.18),
            &base,
            false,
            false,
        )
        .unwrap();
        u.state.b
    });
    assert_eq!(b_be, b_be_direct);
    assert!((b_default - b_be).abs() > 1e-4, "{b_default} vs {b_be}");
}

/// Vanishing trial states outside the friction cone (what an explicit solver feeds a point
/// that has just opened: a 1e-30 strain with a 1e-25 shear, B = 3e-48) are at the apex: every
/// scheme returns the stress-free state instead of failing to converge.
#[test]
fn vanishing_trial_states_at_the_apex_open() {
    let par = sand();
    let r2 = std::f64::consts::SQRT_2;
    // The case the roller-mill solver met (ABAQUS e11 = -3.78e-30, e12 = -1.86e-25).
    let mut st = State::virgin();
    st.b = 2.614589110407372e-48;
    let seen = Sym::from_column_slice(&[3.78e-30, 0.0, 0.0, 0.0, 0.0, r2 * 1.86e-25]);
    let mut cases = vec![(st, seen)];
    for ex in [-13, -16, -20, -25, -30, -40, -300] {
        for ratio in [1e2, 1e4, 1e6] {
            let x = 10f64.powi(ex);
            let d = Sym::from_column_slice(&[x, 0.0, 0.0, 0.0, 0.0, r2 * ratio * x]);
            cases.push((State::virgin(), d));
        }
    }
    for (state, d) in cases {
        for set in [Settings::default(), Settings::backward_euler()] {
            let u =
                integrate(&par, &state, &d, &set, true).unwrap_or_else(|e| panic!("{d:?}: {e:?}"));
            assert!(u.state.stress.iter().all(|v| v.is_finite()));
            let p = tensor::trace(&u.state.stress) / 3.0;
            // Either a proper return (x_tr at or above the floor) or the apex.
            assert!(p >= 0.0 && p < par.k * 1e-12, "{d:?}: p = {p}");
            assert!(u.state.b >= state.b && u.state.b < 1e-6);
        }
    }
}

/// The return mapping's 2 x 2 Newton (B and eps_se eliminated) converges by itself on 300
/// random paths of 60 increments each, with sizes from 1e-5 to 3e-2 and shear: no crushing
/// step needs the 4 x 4 fallback (which would report more than 20 iterations). Continued
/// crushing at the explicit solver's increments (1e-7 to 1e-5) takes 2 iterations.
#[test]
fn the_reduced_newton_needs_no_fallback_on_random_paths() {
    use breakage::model::return_map::step;
    let par = sand();
    let set = Settings::backward_euler();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let (mut plastic, mut worst, mut total) = (0usize, 0usize, 0usize);
    for case in 0..300 {
        let mut st = State::virgin();
        let size = [1e-5, 1e-4, 1e-3, 1e-2, 3e-2][case % 5];
        for _ in 0..60 {
            let c = 0.6 + 0.4 * rnd();
            let d = Sym::new(
                size * (c + 0.5 * rnd()),
                size * (c + 0.5 * rnd()),
                size * (c + 0.5 * rnd()),
                size * 0.5 * rnd(),
                size * 0.5 * rnd(),
                size * 0.5 * rnd(),
            );
            let (new, outcome, it) = step(&par, &st, &d, &set).expect("every increment converges");
            if outcome == Outcome::Plastic {
                plastic += 1;
                total += it;
                worst = worst.max(it);
            }
            st = new;
        }
    }
    eprintln!(
        "reduced Newton: {plastic} crushing steps, mean {:.2} iterations, worst {worst}",
        total as f64 / plastic as f64
    );
    assert!(plastic > 5000, "{plastic} crushing steps");
    assert!(
        worst <= 20,
        "a step fell back to the 4 x 4 system ({worst} iterations)"
    );
    // Continued crushing at small increments from a precompressed state.
    for size in [1e-7, 1e-6, 1e-5] {
        let mut st = State::virgin();
        for _ in 0..20 {
            st = step(&par, &st, &Sym::new(3e-3, 3e-3, 3e-3, 0.0, 0.0, 0.0), &set)
                .unwrap()
                .0;
        }
        for k in 0..500 {
            let ph = k as f64 * 0.01;
            let d = Sym::new(
                size * (1.0 + 0.3 * ph.sin()),
                size * 0.8,
                size * 0.9,
                size * 0.3 * ph.cos(),
                0.1 * size,
                0.2 * size,
            );
            let (new, outcome, it) = step(&par, &st, &d, &set).unwrap();
            assert_eq!(outcome, Outcome::Plastic, "size {size}: still crushing");
            assert!(it <= 2, "size {size}: {it} iterations");
            st = new;
        }
    }
}

/// The UMAT's elastic fast path, worked in the host's layout, against the model's own
/// integration of the same increment (Mandel form, its own elastic test): the same
/// classification, stress, SSE, SPD and DDSDDE, in 3D and plane strain, from crushed states
/// along random unloading and reloading increments.
#[test]
fn the_host_layout_elastic_step_is_the_models_elastic_step() {
    use breakage::abaqus::standard::{check_inputs, elastic_step};
    use breakage::abaqus::{convert, layout};
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (mut elastic, mut other) = (0, 0);
    for h in [Hypothesis::Tridimensional, Hypothesis::PlaneStrain] {
        let n = h.ntens();
        let mut host = Host::new(h, &sand().to_array());
        let mut pre = vec![-2e-3; n];
        pre[3..].iter_mut().for_each(|v| *v = 0.0);
        for _ in 0..6 {
            host.step(&pre); // crushed: B > 0, dissipations non-zero
        }
        for _ in 0..400 {
            // Compressive on average, so that some increments crush and some unload.
            let d: Vec<f64> = (0..n)
                .map(|i| 2e-4 * rand() - if i < 3 { 0.7e-4 } else { 0.0 })
                .collect();
            let set = check_inputs(
                h,
                &host.props,
                &host.stress,
                &host.statev,
                &d,
                &Settings::default(),
                Where::default(),
            )
            .unwrap();
            // The model's own integration of the same increment, its conversions written out.
            let par = sand();
            let state =
                layout::state_from_statev(&host.statev, convert::stress_from_host(h, &host.stress));
            let u = integrate(&par, &state, &convert::strain_from_host(h, &d), &set, true).unwrap();
            let mut full_stress = [0.0; 6];
            convert::stress_to_host(h, &u.state.stress, &mut full_stress);
            let mut full_ddsdde = [0.0; 36];
            convert::tangent_to_host(h, &u.tangent.unwrap(), &mut full_ddsdde);
            let full_sse = free_energy(&par, &u.state.stress, u.state.b);
            let elastic_outcome = u.outcome == Outcome::Elastic;
            let fast = elastic_step(h, &host.props, &set, &host.stress, &host.statev, &d);
            let Some(e) = fast else {
                assert!(!elastic_outcome, "{h:?} {d:?}: elastic missed");
                other += 1;
                host.step(&d);
                continue;
            };
            elastic += 1;
            assert!(elastic_outcome && u.iterations == 0, "{h:?} {d:?}");
            let scale = full_stress[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (a, b)) in e.stress[..n].iter().zip(&full_stress[..n]).enumerate() {
                assert!((a - b).abs() <= 1e-13 * scale, "{h:?} {i}");
            }
            assert!((e.sse - full_sse).abs() <= 1e-12 * full_sse);
            assert_eq!(e.spd, u.state.dissipation());
            let mut dd = [0.0; 36];
            breakage::abaqus::convert::isotropic_to_host(h, e.k, e.g, &mut dd);
            for (a, b) in dd[..n * n].iter().zip(&full_ddsdde[..n * n]) {
                assert!((a - b).abs() <= 1e-12 * sand().k, "{h:?}: {a} vs {b}");
            }
            host.step(&d);
        }
    }
    // Both branches are exercised.
    assert!(
        elastic > 200 && other > 50,
        "{elastic} elastic, {other} not"
    );
}
