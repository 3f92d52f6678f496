//! Stress testing through the real `umat_` ABI: random paths with increments up to 10 %
//! strain, reversals and tension, B close to 1, theta close to 1, omega = 0 and close to
//! 90 degrees, moduli over six decades, with the default scheme and plain backward Euler.
//! Every increment either gives an admissible state (no NaN, B non-decreasing in [0, 1),
//! dissipations non-negative and non-decreasing, y <= 1e-9 unless open) or is a clean
//! PNEWDT cut-back with STRESS and STATEV exactly as they came in.

mod common;

use breakage::abaqus::convert::stress_from_host;
use breakage::abaqus::Hypothesis;
use breakage::model::{yield_value, Params};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::sync::atomic::{AtomicUsize, Ordering};

static CASES: AtomicUsize = AtomicUsize::new(0);
static INCREMENTS: AtomicUsize = AtomicUsize::new(0);
static CUTBACKS: AtomicUsize = AtomicUsize::new(0);
static CRUSHING: AtomicUsize = AtomicUsize::new(0);
static OPEN: AtomicUsize = AtomicUsize::new(0);

fn omega() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(89.999), 0.0f64..89.999]
}

fn theta() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.999), 0.01f64..0.999]
}

fn initial_b() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        (1.0f64..9.0).prop_map(|k| 1.0 - 10f64.powf(-k)),
        0.0f64..0.99
    ]
}

/// One case: a material and a path, each increment checked.
#[allow(clippy::type_complexity)]
fn case(
    (log_k, g_ratio, log_ec_ratio, m, omega, theta, b0, scheme, incs): (
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        f64,
        Vec<([f64; 6], f64, bool)>,
    ),
) -> Result<(), TestCaseError> {
    let k = 10f64.powf(log_k);
    let props = [
        k,
        g_ratio * k,
        10f64.powf(log_ec_ratio) * k,
        m,
        omega,
        theta,
        scheme,
    ];
    let par = Params::from_slice(&props).unwrap();
    let (mut s, mut v, mut ddsdde) = ([0.0f64; 6], [0.0f64; 9], [0.0f64; 36]);
    v[0] = b0;
    for (dir, log_size, reverse) in incs {
        let size = 10f64.powf(log_size);
        let sign = if reverse { -1.0 } else { 1.0 };
        // Mostly compressive (tension positive host convention), any direction.
        let d: Vec<f64> = (0..6)
            .map(|i| sign * size * (dir[i] - if i < 3 { 0.3 } else { 0.0 }))
            .collect();
        let (s0, v0) = (s, v);
        let pnewdt = common::umat_call(&props, 3, 3, &mut s, &mut v, &d, &mut ddsdde);
        INCREMENTS.fetch_add(1, Ordering::Relaxed);
        if pnewdt < 1.0 {
            prop_assert!(s == s0 && v == v0, "a cut-back changed STRESS or STATEV");
            CUTBACKS.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        prop_assert!(
            s.iter().chain(&v).chain(&ddsdde).all(|x| x.is_finite()),
            "non-finite output"
        );
        prop_assert!(
            v[0] >= v0[0] && v[0] < 1.0,
            "B went from {} to {}",
            v0[0],
            v[0]
        );
        for i in 3..7 {
            prop_assert!(
                v[i] >= v0[i] && v[i] >= 0.0,
                "dissipation {} went from {} to {}",
                i + 1,
                v0[i],
                v[i]
            );
        }
        if v[7] == 1.0 {
            OPEN.fetch_add(1, Ordering::Relaxed);
            prop_assert!(s.iter().all(|&x| x == 0.0));
        } else {
            let y = yield_value(
                &par,
                &stress_from_host(Hypothesis::Tridimensional, &s),
                v[0],
            );
            prop_assert!(y <= 1e-9, "y = {} after the increment", y);
        }
        if v[0] > v0[0] {
            CRUSHING.fetch_add(1, Ordering::Relaxed);
        }
    }
    CASES.fetch_add(1, Ordering::Relaxed);
    Ok(())
}

const N_CASES: u32 = 3000;

#[test]
fn every_increment_is_admissible_or_a_clean_cutback() {
    let config = ProptestConfig {
        cases: N_CASES,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(
                "tests/proptest-regressions/stress.txt",
            ),
        )),
        ..ProptestConfig::default()
    };
    let strategy = (
        5.0f64..11.0,  // log10 K: six decades of moduli
        0.05f64..1.5,  // G / K
        -5.0f64..-1.0, // log10 Ec / K
        0.3f64..2.5,   // M
        omega(),
        theta(),
        initial_b(),
        prop_oneof![Just(0.0), Just(-1.0), Just(1e-3)], // PROPS(7): default, backward Euler, 1e-3
        prop::collection::vec(
            (
                prop::array::uniform6(-1.0f64..1.0),
                -6.0f64..-1.0,
                any::<bool>(),
            ),
            1..30,
        ),
    );
    let mut runner = proptest::test_runner::TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, case) {
        panic!("{e}");
    }
    let (cases, incs, crushing, open, cut) = (
        CASES.load(Ordering::Relaxed),
        INCREMENTS.load(Ordering::Relaxed),
        CRUSHING.load(Ordering::Relaxed),
        OPEN.load(Ordering::Relaxed),
        CUTBACKS.load(Ordering::Relaxed),
    );
    eprintln!("stress: {cases} cases, {incs} increments ({crushing} crushing, {open} open, {cut} clean cut-backs)");
    assert_eq!(cases, N_CASES as usize);
    assert!(
        crushing > incs / 10 && open > incs / 10,
        "the generator must cover crushing and opening"
    );
}
