//! Material-point throughput through the exported entry points: `umat_` (one point with
//! its tangent) and `vumat_` / `breakage_vumat_f32` (blocks of 136 points, no tangent),
//! each for an elastic and a crushing increment. Run with `cargo bench --bench material`.

#[path = "shared/mod.rs"]
mod shared;

use abaqus_host::UmatCall;
use breakage::ffi::{breakage_vumat_f32, umat_, vumat_};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use shared::{case, reference_library, vumat_case, NB, PROPS};
use std::hint::black_box;
use std::ptr::null_mut;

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
    // The same model's plain backward-Euler UMAT in C (one Newton solve, forward-difference
    // tangent): the peer of umat_ with PROPS(7) < 0.
    let peer_lib = reference_library("benches/c/breakage_be.c", "breakage_be_reference");
    // SAFETY: breakage_be.c's umat_ has the UMAT signature; `peer_lib` outlives the calls.
    let peer: abaqus_host::UmatFn = unsafe { peer_lib.function("umat_") }.unwrap();
    for crushing in [false, true] {
        let (s0, v0, d) = case(crushing);
        let name = if crushing { "crushing" } else { "elastic" };
        {
            // The peer integrates the same step: its stress and B are umat_'s plain backward
            // Euler's (to the Newton tolerances), or the timing compares nothing.
            let be = [&PROPS[..], &[-1.0]].concat();
            let run = |f: abaqus_host::UmatFn, props: Vec<f64>| {
                let mut call = UmatCall::new(3, 3, props, 9, "SAND");
                call.dstran = d;
                call.stress = s0;
                call.statev.copy_from_slice(&v0);
                // SAFETY: a UMAT; the call owns arrays of the declared sizes.
                unsafe { call.call(f) };
                (call.stress, call.statev[0], call.ddsdde)
            };
            let (ours, b_ours, t_ours) = run(umat_ as abaqus_host::UmatFn, be);
            let (theirs, b_theirs, t_theirs) = run(peer, PROPS.to_vec());
            let smax = ours.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let ds = ours
                .iter()
                .zip(&theirs)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let tmax = t_ours.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let dt = t_ours
                .iter()
                .zip(&t_theirs)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "umat_ {name}: the C peer's stress within {:.1e}, B within {:.1e}, tangent \
                 within {:.1e} of umat_'s backward Euler (relative to the largest)",
                ds / smax,
                (b_ours - b_theirs).abs(),
                dt / tmax
            );
            assert!(ds <= 1e-8 * smax && (b_ours - b_theirs).abs() <= 1e-10);
        }
        let mut call = UmatCall::new(3, 3, PROPS.to_vec(), 9, "SAND");
        call.dstran = d;
        g.bench_function(
            format!("{name}, plain C backward Euler, difference tangent (peer)"),
            |b| {
                b.iter(|| {
                    call.stress = s0;
                    call.statev.copy_from_slice(&v0);
                    call.pnewdt = 1e36;
                    // SAFETY: a UMAT; the call owns arrays of the declared sizes.
                    unsafe { call.call(black_box(peer)) };
                    black_box(call.stress)
                })
            },
        );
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
fn bench_vumat(c: &mut Criterion) {
    let reference = reference_library("benches/c/hooke.c", "hooke_reference");
    // SAFETY: hooke.c's vumat_ has the VUMAT signature; `reference` outlives the calls.
    let hooke: abaqus_host::VumatFn = unsafe { reference.function("vumat_") }.unwrap();
    let mut g = c.benchmark_group("vumat_136");
    g.throughput(Throughput::Elements(NB as u64));
    for crushing in [false, true] {
        let name = if crushing { "crushing" } else { "elastic" };
        let (mut block, dd) = vumat_case(crushing);
        let (so, vo) = (block.stress_old.clone(), block.state_old.clone());
        let rho = block.density.clone();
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
        let vn = block.state_new.clone();
        // The same block in single precision, as an ABAQUS/Explicit single-precision build
        // passes it to the library's f32 entry.
        let f = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<f32>>();
        let mut block32 = abaqus_host::VumatBlock::<f32>::new(block.shape(), f(&PROPS), "SAND");
        (block32.step_time, block32.total_time, block32.dt) = (
            block.step_time as f32,
            block.total_time as f32,
            block.dt as f32,
        );
        block32.stress_old.copy_from_slice(&f(&so));
        block32.state_old.copy_from_slice(&f(&vo));
        block32.density.copy_from_slice(&f(&rho));
        let dd32 = f(&dd);
        g.bench_function(BenchmarkId::new("f32", name), |b| {
            b.iter(|| unsafe {
                block32.strain_inc.copy_from_slice(&dd32);
                // SAFETY: the single-precision status entry; the block's arrays have the
                // sizes of its shape; a null message buffer of length 0 is allowed.
                let st = abaqus_host::call_vumat!(breakage_vumat_f32, &mut block32, null_mut(), 0);
                black_box((st, &block32.stress_new));
            })
        });
        // Sanity: the crushing block really crushes, the elastic one does not.
        assert_eq!(vn[..NB].iter().all(|&b| b > vo[0]), crushing);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench_umat, bench_vumat
}
criterion_main!(benches);
