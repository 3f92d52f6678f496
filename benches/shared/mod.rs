//! What the material benchmarks share: the parameters, the two material-point cases, the
//! 136-point VUMAT blocks built from them and the plain C reference materials.

#![allow(dead_code)]

#[path = "../../tests/common/mod.rs"]
mod common;

use abaqus_host::{BlockShape, VumatBlock};

pub const PROPS: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];
pub const NB: usize = 136;

/// A prestressed state (VUMAT order, tension positive) and an increment: elastic
/// unloading, or further crushing compression.
pub fn case(crushing: bool) -> ([f64; 6], [f64; 9], [f64; 6]) {
    // Isotropic precompression past p_cr (B about 0.1), computed once through the UMAT.
    let (mut s, mut v) = ([0.0; 6], [0.0; 9]);
    for _ in 0..20 {
        umat_call(&mut s, &mut v, &[-3e-3, -3e-3, -3e-3, 0.0, 0.0, 0.0]);
    }
    let d = if crushing {
        [-1e-4, -0.8e-4, -0.9e-4, 2e-5, -1e-5, 1.5e-5]
    } else {
        [1e-5, 0.5e-5, 0.8e-5, 1e-6, 0.0, -1e-6]
    };
    (s, v, d)
}

/// A plain C reference material compiled here with the system's C compiler at -O2: `src`
/// (relative to the crate) into `lib<name>.so`.
pub fn reference_library(src: &str, name: &str) -> abaqus_host::Library {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let out = dir.join(format!("lib{name}.so"));
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(src);
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let ok = std::process::Command::new(&cc)
        .args([
            "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&out)
        .arg(&src)
        .arg("-lm")
        .status()
        .unwrap_or_else(|e| panic!("{cc}: {e}"))
        .success();
    assert!(ok, "{} did not compile", src.display());
    abaqus_host::Library::open(&out).expect("the reference library loads")
}

pub fn umat_call(s: &mut [f64; 6], v: &mut [f64; 9], d: &[f64; 6]) {
    let mut ddsdde = [0.0; 36];
    common::umat_call(&PROPS, 3, 3, s, v, d, &mut ddsdde);
}

pub fn tile<const N: usize>(x: &[f64; N]) -> Vec<f64> {
    (0..N * NB).map(|j| x[j / NB]).collect()
}

/// The 136-point VUMAT block (3D, 9 state variables) of a case, every point alike, ready to
/// call, and its strain increments (to copy in before each call: a VUMAT may write them).
pub fn vumat_case(crushing: bool) -> (VumatBlock, Vec<f64>) {
    let (s, v, d) = case(crushing);
    let vd = [d[0], d[1], d[2], d[3] / 2.0, d[5] / 2.0, d[4] / 2.0]; // tensor shear, VUMAT order
    let vs = [s[0], s[1], s[2], s[3], s[5], s[4]];
    let (so, vo, dd) = (tile(&vs), tile(&v), tile(&vd));
    let t = 1.0;
    let mut block = VumatBlock::new(BlockShape::three_d(NB, 9), PROPS.to_vec(), "SAND");
    (block.step_time, block.total_time, block.dt) = (t, t, t);
    block.density.fill(1590.0);
    block.stress_old.copy_from_slice(&so);
    block.state_old.copy_from_slice(&vo);
    block.strain_inc.copy_from_slice(&dd);
    (block, dd)
}
