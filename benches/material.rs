//! Material-point throughput through the exported entry points: `umat_` (one point with
//! its tangent) and `vumat_` / `breakage_vumat_f32` (blocks of 136 points, no tangent),
//! each for an elastic and a crushing increment. Run with `cargo bench --bench material`.

#[path = "../tests/common/mod.rs"]
mod common;

use abaqus_host::{BlockShape, UmatCall, VumatBlock};
use breakage::ffi::{breakage_vumat_f32, umat_, vumat_};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::ptr::{null, null_mut};

const PROPS: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];
const NB: usize = 136;

/// A prestressed state (VUMAT order, tension positive) and an increment: elastic
/// unloading, or further crushing compression.
fn case(crushing: bool) -> ([f64; 6], [f64; 9], [f64; 6]) {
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
fn reference_library(src: &str, name: &str) -> abaqus_host::Library {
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

fn umat_call(s: &mut [f64; 6], v: &mut [f64; 9], d: &[f64; 6]) {
    let mut ddsdde = [0.0; 36];
    common::umat_call(&PROPS, 3, 3, s, v, d, &mut ddsdde);
}

fn bench_umat(c: &mut Criterion) {
    // The driver tests' plain linear-elastic C UMAT (PROPS: E, nu).
    let reference = reference_library("driver/tests/c/linear_umat.c", "linear_umat_reference");
    // SAFETY: linear_umat.c's umat_ has the UMAT signature; `reference` outlives the calls.
    let hooke: abaqus_host::UmatFn = unsafe { reference.function("umat_") }.unwrap();
    let (k, g) = (PROPS[0], PROPS[1]);
    let e_nu = vec![
        9.0 * k * g / (3.0 * k + g),
        (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g)),
    ];
    let mut g = c.benchmark_group("umat_");
    g.throughput(Throughput::Elements(1));
    {
        let (s0, v0, d) = case(false);
        let mut call = UmatCall::new(3, 3, e_nu, 9, "LINEAR");
        call.dstran = d;
        g.bench_function("plain C linear-elastic UMAT (reference)", |b| {
            b.iter(|| {
                call.stress = s0;
                call.statev.copy_from_slice(&v0);
                // SAFETY: a UMAT; the call owns arrays of the declared sizes.
                unsafe { call.call(black_box(hooke)) };
                black_box(call.stress)
            })
        });
    }
    for crushing in [false, true] {
        let (s0, v0, d) = case(crushing);
        let name = if crushing { "crushing" } else { "elastic" };
        // PROPS(7) < 0: plain backward Euler instead of the default error-controlled scheme.
        let be = [&PROPS[..], &[-1.0]].concat();
        for (label, props) in [
            (name.to_string(), PROPS.to_vec()),
            (format!("{name}, backward Euler (PROPS(7) < 0)"), be),
        ] {
            // One prepared call (the host layer's), as a host keeps per point.
            let mut call = UmatCall::new(3, 3, props, 9, "SAND");
            call.dstran = d;
            g.bench_function(label, |b| {
                b.iter(|| {
                    call.stress = s0;
                    call.statev.copy_from_slice(&v0);
                    call.pnewdt = 1e36;
                    // SAFETY: umat_ is a UMAT; the call owns arrays of the declared sizes.
                    unsafe { call.call(black_box(umat_ as abaqus_host::UmatFn)) };
                    black_box(call.stress)
                })
            });
        }
        // The C API's tangent flag: ddsdde NULL skips the tangent.
        for (label, want) in [("with tangent", true), ("no tangent", false)] {
            g.bench_function(format!("breakage_integrate {name}, {label}"), |b| {
                b.iter(|| {
                    let (mut s, mut v, mut dd) = (s0, v0, [0.0; 36]);
                    let t = if want { dd.as_mut_ptr() } else { null_mut() };
                    // SAFETY: arrays of the declared sizes.
                    unsafe {
                        breakage::ffi::breakage_integrate(
                            PROPS.as_ptr(),
                            6,
                            3,
                            3,
                            s.as_mut_ptr(),
                            v.as_mut_ptr(),
                            9,
                            black_box(&d).as_ptr(),
                            t,
                            null_mut(),
                            null_mut(),
                            null_mut(),
                            0,
                        );
                    }
                    black_box(s)
                })
            });
        }
    }
    g.finish();
}

/// Column-major (136, n) block of a per-point vector.
fn tile<const N: usize>(x: &[f64; N]) -> Vec<f64> {
    (0..N * NB).map(|j| x[j / NB]).collect()
}

fn bench_vumat(c: &mut Criterion) {
    let reference = reference_library("benches/c/hooke.c", "hooke_reference");
    // SAFETY: hooke.c's vumat_ has the VUMAT signature; `reference` outlives the calls.
    let hooke: abaqus_host::VumatFn = unsafe { reference.function("vumat_") }.unwrap();
    let mut g = c.benchmark_group("vumat_136");
    g.throughput(Throughput::Elements(NB as u64));
    let (nb, ndir, nshr, ns, nf, np, la) = (NB as i32, 3, 3, 9, 0, 6, 0);
    for crushing in [false, true] {
        let (s, v, d) = case(crushing);
        let vd = [d[0], d[1], d[2], d[3] / 2.0, d[5] / 2.0, d[4] / 2.0]; // tensor shear, VUMAT order
        let vs = [s[0], s[1], s[2], s[3], s[5], s[4]];
        let (so, vo, dd) = (tile(&vs), tile(&v), tile(&vd));
        let rho = vec![1590.0; NB];
        let name = if crushing { "crushing" } else { "elastic" };
        let t = 1.0;
        let mut block = VumatBlock::new(BlockShape::three_d(NB, 9), PROPS.to_vec(), "SAND");
        (block.step_time, block.total_time, block.dt) = (t, t, t);
        block.density.copy_from_slice(&rho);
        block.stress_old.copy_from_slice(&so);
        block.state_old.copy_from_slice(&vo);
        g.bench_function(BenchmarkId::new("f64", name), |b| {
            b.iter(|| {
                block.strain_inc.copy_from_slice(&dd);
                // SAFETY: vumat_ is a VUMAT; the block's arrays have the sizes of its shape.
                unsafe { block.call(black_box(vumat_ as abaqus_host::VumatFn)) };
                black_box(&block.stress_new);
            })
        });
        if !crushing {
            g.bench_function("f64/plain C Hooke VUMAT (reference)", |b| {
                b.iter(|| {
                    block.strain_inc.copy_from_slice(&dd);
                    // SAFETY: a VUMAT; the block's arrays have the sizes of its shape.
                    unsafe { block.call(black_box(hooke)) };
                    black_box(&block.stress_new);
                })
            });
        }
        // One call outside the timing, whatever the filter ran: the sanity check below.
        block.strain_inc.copy_from_slice(&dd);
        // SAFETY: as above.
        unsafe { block.call(vumat_ as abaqus_host::VumatFn) };
        let (vn, ei, ed) = (block.state_new.clone(), vec![0.0; NB], vec![0.0; NB]);
        let f = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<f32>>();
        let (so32, vo32, dd32, rho32, ei32, ed32) =
            (f(&so), f(&vo), f(&dd), f(&rho), f(&ei), f(&ed));
        let props32: Vec<f32> = PROPS.iter().map(|&v| v as f32).collect();
        let (mut sn32, mut vn32, mut ein32, mut edn32) = (
            vec![0f32; 6 * NB],
            vec![0f32; 9 * NB],
            vec![0f32; NB],
            vec![0f32; NB],
        );
        let mut inc32 = dd32.clone();
        let t32 = 1.0f32;
        g.bench_function(BenchmarkId::new("f32", name), |b| {
            b.iter(|| unsafe {
                inc32.copy_from_slice(&dd32);
                let st = breakage_vumat_f32(
                    &nb,
                    &ndir,
                    &nshr,
                    &ns,
                    &nf,
                    &np,
                    &la,
                    &t32,
                    &t32,
                    &t32,
                    null(),
                    null(),
                    null(),
                    props32.as_ptr(),
                    rho32.as_ptr(),
                    inc32.as_mut_ptr(),
                    null(),
                    null(),
                    null(),
                    null(),
                    null(),
                    so32.as_ptr(),
                    vo32.as_ptr(),
                    ei32.as_ptr(),
                    ed32.as_ptr(),
                    null(),
                    null(),
                    null(),
                    null(),
                    sn32.as_mut_ptr(),
                    vn32.as_mut_ptr(),
                    ein32.as_mut_ptr(),
                    edn32.as_mut_ptr(),
                    null_mut(),
                    0,
                );
                black_box((st, &sn32));
            })
        });
        // Sanity: the crushing block really crushes, the elastic one does not.
        assert_eq!(vn[..NB].iter().all(|&b| b > v[0]), crushing);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench_umat, bench_vumat
}
criterion_main!(benches);
