//! Fuzzing the C ABI with garbage sizes, values and NULLs: `breakage_umat`,
//! `breakage_integrate`, `breakage_vumat_f64`, `breakage_vumat_f32` and the GSD helpers.
//! Arrays are always allocated at the sizes the call declares (a host that lies about
//! its array lengths is beyond what any callee can check); everything else is arbitrary.
//! Property: no crash, no panic escaping, and on success no non-finite output.
#![no_main]

use breakage::ffi::*;
use libfuzzer_sys::fuzz_target;
use std::ffi::c_int;
use std::ptr::{null, null_mut};

struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    /// A size in -3..=60, mostly small and valid.
    fn size(&mut self) -> c_int {
        (self.u8() % 64) as c_int - 3
    }
    /// An f64: often plausible, sometimes any bit pattern (NaN, inf, subnormal).
    fn f64(&mut self, scale: f64) -> f64 {
        match self.u8() % 4 {
            0 => {
                let mut b = [0u8; 8];
                b.iter_mut().for_each(|x| *x = self.u8());
                f64::from_le_bytes(b)
            }
            _ => (self.u8() as f64 - 128.0) / 128.0 * scale,
        }
    }
    fn vec(&mut self, n: c_int, scale: f64) -> Vec<f64> {
        (0..n.max(0)).map(|_| self.f64(scale)).collect()
    }
    fn null(&mut self) -> bool {
        self.u8() % 16 == 0
    }
}

fn props(b: &mut Bytes, n: c_int) -> Vec<f64> {
    let base = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871, 0.0];
    (0..n.max(0) as usize)
        .map(|i| {
            if b.u8() % 3 == 0 {
                b.f64(1e9)
            } else {
                base.get(i).copied().unwrap_or(0.0)
            }
        })
        .collect()
}

fn ptr<T>(b: &mut Bytes, v: &mut [T]) -> *mut T {
    if b.null() || v.is_empty() {
        if b.null() {
            null_mut()
        } else {
            v.as_mut_ptr()
        }
    } else {
        v.as_mut_ptr()
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let mut msg = [0 as std::ffi::c_char; 64];
    let which = b.u8() % 4;
    match which {
        0 | 1 => {
            // breakage_umat / breakage_integrate
            let (ndi, nshr) = ((b.u8() % 5) as c_int, (b.u8() % 5) as c_int);
            let ntens = if b.u8() % 8 == 0 {
                b.size()
            } else {
                ndi + nshr
            };
            let (nstatv, nprops) = (b.size(), b.size());
            let n = ntens.max(0).max(ndi + nshr);
            let mut stress = b.vec(n, 2e7);
            let mut statev = b.vec(nstatv.max(0), 1.0);
            if let Some(x) = statev.first_mut() {
                *x = x.abs().fract();
            }
            let dstran = b.vec(n, 0.05);
            let props = props(&mut b, nprops);
            let mut ddsdde = vec![0.0; (n * n) as usize];
            let (mut sse, mut spd, mut pnewdt) = (0.0, 0.0, 1e36);
            let st = if which == 0 {
                let (sp, vp, dp) = (
                    ptr(&mut b, &mut stress),
                    ptr(&mut b, &mut statev),
                    ptr(&mut b, &mut ddsdde),
                );
                let pp = if b.null() { null() } else { props.as_ptr() };
                unsafe {
                    breakage_umat(
                        sp,
                        vp,
                        dp,
                        &mut sse,
                        &mut spd,
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null(),
                        dstran.as_ptr(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        &ndi,
                        &nshr,
                        &ntens,
                        &nstatv,
                        pp,
                        &nprops,
                        null(),
                        null(),
                        &mut pnewdt,
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        msg.as_mut_ptr(),
                        msg.len() as c_int,
                    )
                }
            } else {
                let tangent = if b.null() {
                    null_mut()
                } else {
                    ddsdde.as_mut_ptr()
                };
                unsafe {
                    breakage_integrate(
                        props.as_ptr(),
                        nprops,
                        ndi,
                        nshr,
                        stress.as_mut_ptr(),
                        statev.as_mut_ptr(),
                        nstatv,
                        dstran.as_ptr(),
                        tangent,
                        &mut sse,
                        &mut spd,
                        msg.as_mut_ptr(),
                        msg.len(),
                    )
                }
            };
            if st == BreakageStatus::BreakageOk {
                let nt = (ndi + nshr) as usize;
                assert!(stress[..nt].iter().all(|v| v.is_finite()));
                assert!(ddsdde[..nt * nt].iter().all(|v| v.is_finite()));
                assert!(sse.is_finite() && spd.is_finite() && statev[0] < 1.0);
            } else {
                assert!(msg.contains(&0), "message not terminated");
            }
            assert!(pnewdt > 0.0);
        }
        2 => {
            // breakage_vumat_f64 / f32 on a small block
            let nblock = (b.u8() % 9) as c_int - 1;
            let (ndir, nshr) = ((b.u8() % 5) as c_int, (b.u8() % 5) as c_int);
            let (nstatev, nprops) = (b.size(), b.size());
            let nb = nblock.max(0);
            let nc = (ndir + nshr).max(0);
            let props = props(&mut b, nprops);
            let density = b.vec(nb, 3000.0);
            let mut inc = b.vec(nb * nc, 0.05);
            let so = b.vec(nb * nc, 2e7);
            let mut vo = b.vec(nb * nstatev.max(0), 1.0);
            for x in vo.iter_mut().take(nb as usize) {
                *x = x.abs().fract();
            }
            let (eio, edo) = (b.vec(nb, 1.0), b.vec(nb, 1.0));
            let (mut sn, mut vn) = (vec![0.0; so.len()], vec![0.0; vo.len()]);
            let (mut ein, mut edn) = (vec![0.0; nb as usize], vec![0.0; nb as usize]);
            let t = if b.u8() % 4 == 0 { 0.0 } else { 1.0 };
            let (nf, la) = (0, 0);
            let st = if b.u8() % 2 == 0 {
                let st = unsafe {
                    breakage_vumat_f64(
                        &nblock,
                        &ndir,
                        &nshr,
                        &nstatev,
                        &nf,
                        &nprops,
                        &la,
                        &t,
                        &t,
                        &t,
                        null(),
                        null(),
                        null(),
                        props.as_ptr(),
                        density.as_ptr(),
                        inc.as_mut_ptr(),
                        null(),
                        null(),
                        null(),
                        null(),
                        null(),
                        so.as_ptr(),
                        vo.as_ptr(),
                        eio.as_ptr(),
                        edo.as_ptr(),
                        null(),
                        null(),
                        null(),
                        null(),
                        sn.as_mut_ptr(),
                        vn.as_mut_ptr(),
                        ein.as_mut_ptr(),
                        edn.as_mut_ptr(),
                        msg.as_mut_ptr(),
                        msg.len() as c_int,
                    )
                };
                // On success every stress and every state variable the model owns is
                // finite: the inputs it read were checked, and overflow keeps old values.
                if st != BreakageStatus::BreakageInvalidInput && nstatev >= 6 {
                    assert!(sn.iter().all(|v| v.is_finite()), "non-finite stress");
                    assert!(
                        vn[..(6 * nb) as usize].iter().all(|v| v.is_finite()),
                        "non-finite state"
                    );
                }
                st
            } else {
                let f = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
                let (p32, d32, so32, vo32, ei32, ed32) =
                    (f(&props), f(&density), f(&so), f(&vo), f(&eio), f(&edo));
                let mut inc32 = f(&inc);
                let (mut sn32, mut vn32) = (vec![0f32; sn.len()], vec![0f32; vn.len()]);
                let (mut ein32, mut edn32) = (vec![0f32; ein.len()], vec![0f32; edn.len()]);
                let t32 = t as f32;
                unsafe {
                    breakage_vumat_f32(
                        &nblock,
                        &ndir,
                        &nshr,
                        &nstatev,
                        &nf,
                        &nprops,
                        &la,
                        &t32,
                        &t32,
                        &t32,
                        null(),
                        null(),
                        null(),
                        p32.as_ptr(),
                        d32.as_ptr(),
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
                        msg.as_mut_ptr(),
                        msg.len() as c_int,
                    )
                }
            };
            if st != BreakageStatus::BreakageOk {
                assert!(msg.contains(&0), "message not terminated");
            }
        }
        _ => {
            // GSD helpers
            let n = b.size();
            let sizes = b.vec(n, 1e-3);
            let passing = b.vec(n, 1.0);
            let (dm, dmax, a) = (b.f64(1e-3), b.f64(1e-2), 2.5 + b.f64(0.6));
            let sp = if b.null() { null() } else { sizes.as_ptr() };
            let g = unsafe {
                breakage_grading_new(
                    sp,
                    passing.as_ptr(),
                    n,
                    dm,
                    dmax,
                    a,
                    msg.as_mut_ptr(),
                    msg.len(),
                )
            };
            if !g.is_null() {
                let (mut out, mut s2) = (0.0, 0.0);
                let (x, bb) = (b.f64(100.0), b.f64(1.0));
                unsafe {
                    for st in [
                        breakage_grading_index(g, &mut out),
                        breakage_grading_passing(g, x, bb, &mut out),
                        breakage_grading_size(g, x, bb, &mut out),
                        breakage_grading_surface(g, bb, x, &mut out, &mut s2),
                    ] {
                        if st == BreakageStatus::BreakageOk {
                            assert!(out.is_finite());
                        }
                    }
                    breakage_grading_free(g);
                }
            }
        }
    }
});
