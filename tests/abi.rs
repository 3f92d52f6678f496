//! The real exported symbols, called from a C program compiled against
//! `include/breakage.h` and linked to the cdylib, exactly as ABAQUS calls a UMAT.

mod common;

use common::assert_same;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use common::{rows, rust_path, INCREMENT, NSTEPS, PROPS};

// The library's ABAQUS entry points have exactly the host layer's function types: a
// signature that drifts fails to compile here.
const _: abaqus_host::UmatFn = breakage::ffi::umat_;
const _: abaqus_host::VumatFn = breakage::ffi::vumat_;

fn host() -> &'static Path {
    static HOST: OnceLock<PathBuf> = OnceLock::new();
    HOST.get_or_init(|| common::compile("umat_host"))
}

fn run(mode: &str) -> Output {
    common::run(host(), mode)
}

#[test]
fn c_host_umat_agrees_with_rust_api() {
    let out = run("oedometer");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = rows(&out.stdout);
    let rust = rust_path();
    assert_same(&c, &rust, "umat_");
    // The path really crushes and shears: B grows, and the tangent is not symmetric.
    let last = rust.last().unwrap();
    assert!(last[6] > 0.05, "B at the end = {}", last[6]);
    let d = &last[15..51];
    let asym = (0..6)
        .flat_map(|i| (0..6).map(move |j| (i, j)))
        .map(|(i, j)| (d[j * 6 + i] - d[i * 6 + j]).abs())
        .fold(0.0, f64::max);
    assert!(asym > 1e-3 * d[0].abs(), "DDSDDE unexpectedly symmetric");
}

#[test]
fn unused_arguments_may_be_null() {
    let out = run("nulls");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_same(&rows(&out.stdout), &rust_path(), "umat_ with NULLs");
}

/// One oedometric path through the exported `umat_`, with its own increment scale.
fn umat_path(scale: f64) -> Vec<f64> {
    let (mut stress, mut statev, mut ddsdde) = ([0.0f64; 6], [0.0f64; 9], [0.0f64; 36]);
    let d: Vec<f64> = INCREMENT.iter().map(|v| v * scale).collect();
    let mut out = Vec::new();
    for _ in 0..NSTEPS {
        let pnewdt = common::umat_call(&PROPS, 3, 3, &mut stress, &mut statev, &d, &mut ddsdde);
        assert_eq!(pnewdt, 1e36);
        out.extend_from_slice(&stress);
        out.extend_from_slice(&statev);
        out.extend_from_slice(&ddsdde);
    }
    out
}

#[test]
fn concurrent_umat_calls_match_serial_bit_for_bit() {
    let scales: Vec<f64> = (0..16).map(|i| 0.5 + 0.1 * i as f64).collect();
    let serial: Vec<Vec<f64>> = scales.iter().map(|&s| umat_path(s)).collect();
    let parallel: Vec<Vec<f64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = scales
            .iter()
            .map(|&s| scope.spawn(move || umat_path(s)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in serial.iter().zip(&parallel) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn c_host_capi_agrees_and_reports_errors() {
    let out = run("capi");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_same(&rows(&out.stdout), &rust_path(), "breakage_integrate");
    assert!(text.contains(&format!("version {}", breakage::VERSION)));
    assert!(text.contains("prop 0 K Pa") && text.contains("prop 5 theta -"));
    assert!(text.contains("statev 0 B -") && text.contains("statev 8 NITER -"));
    let line = |key: &str| {
        text.lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("no line {key}"))
            .to_string()
    };
    assert!(line("bad-omega 2").contains("PROPS(5) = omega"));
    assert!(line("bad-omega").contains("0 <= omega < 90"));
    assert!(line("bad-nstatv 2").contains("NSTATV = 5"));
    assert!(line("bad-ndi 2").contains("NDI = 1, NSHR = 0"));
    assert!(line("null-props 2").contains("props is NULL"));
    assert!(line("nan-strain 1").contains("DSTRAN(1)"));
    assert_eq!(line("truncated"), "truncated 2 [breakag]");
    assert!(line("bad-table null").contains("smallest size must pass 0"));
    // GSD helpers against the Rust API.
    let g = breakage::gsd::Grading::mill_feed();
    let v: Vec<f64> = line("gsd")
        .split_whitespace()
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(v[0], g.grading_index());
    assert_eq!(v[1], g.characteristic_size(50.0, 0.5).unwrap());
    assert!((v[2] - 0.5).abs() < 1e-10);
    assert_eq!(v[3], g.specific_surface(0.5, 2650.0));
    assert_eq!(v[4], g.new_surface(0.5, 2650.0));
}

#[test]
fn c_host_nan_increment_cuts_back_and_leaves_state() {
    let out = run("cutback");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "state was modified on a cut-back: {text}"
    );
    assert!(text.contains("pnewdt 0.25\n"), "{text}");
    assert!(text.contains("pnewdt-calculix 0.25\n"), "{text}");
}

#[test]
fn c_host_fatal_input_stops_with_a_message() {
    for (mode, expect) in [
        (
            "bad-props",
            "PROPS(1) = K (bulk modulus) = -1e0 Pa is out of range: valid is 0 < K <= 1e12",
        ),
        ("bad-nstatv", "NSTATV = 4 is too small"),
        ("bad-ndi", "NDI = 1, NSHR = 0 is not supported"),
        ("bad-ntens", "NTENS = 5 does not equal NDI + NSHR = 6"),
        ("null-props", "PROPS is NULL"),
        ("huge-nstatv", "STATEV: length 1073741824 is not plausible"),
    ] {
        let out = run(mode);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{mode}: {err}");
        assert!(err.contains(expect), "{mode}: {err}");
        assert!(
            err.contains("(element 7, integration point 3)"),
            "{mode}: {err}"
        );
        assert!(!String::from_utf8_lossy(&out.stdout).contains("returned"));
    }
}
