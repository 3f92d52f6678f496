//! The ABAQUS/Explicit entry points: `vumat_` from a C host (blocks, packaging, single
//! precision, fatal input) and in-process (agreement with the UMAT, plane stress by name,
//! energies per unit mass, threads).

mod common;

use common::VumatBlock;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const PROPS: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];

fn host() -> &'static Path {
    static HOST: OnceLock<PathBuf> = OnceLock::new();
    HOST.get_or_init(|| common::compile("vumat_host"))
}

fn stdout(mode: &str) -> String {
    let out = common::run(host(), mode);
    assert!(
        out.status.success(),
        "{mode}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn blocks_of_1_7_136_match_single_point_calls() {
    let text = stdout("blocks");
    let mut seen = 0;
    for line in text.lines().filter(|l| l.starts_with("block")) {
        let v: Vec<usize> = line
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        let (n, mismatches, elastic, crushing, open) = (v[0], v[1], v[2], v[3], v[4]);
        assert_eq!(mismatches, 0, "{line}");
        assert_eq!(elastic + crushing + open, n);
        if n >= 7 {
            assert!(
                elastic > 0 && crushing > 0 && open > 0,
                "not a mixed block: {line}"
            );
        }
        seen += 1;
    }
    assert_eq!(seen, 3, "{text}");
}

#[test]
fn packaging_call_is_elastic_with_undamaged_moduli_and_keeps_the_state() {
    let text = stdout("packaging");
    let v: Vec<f64> = text
        .split_whitespace()
        .skip(1)
        .map(|w| w.parse().unwrap())
        .collect();
    let so = [-1e6, -2e6, -1.5e6, 1e5, -2e5, 3e5];
    let d = [-1e-3, 2e-4, -3e-4, 1e-4, 2e-4, -1e-4];
    let (k, g) = (PROPS[0], PROPS[1]);
    let lam = k - 2.0 / 3.0 * g;
    let tr = d[0] + d[1] + d[2];
    for i in 0..6 {
        // Tensor shear: σ_ij += λ tr ε δ_ij + 2G ε_ij, the state's B = 0.3 ignored.
        let expect = so[i] + if i < 3 { lam * tr } else { 0.0 } + 2.0 * g * d[i];
        assert!(
            (v[i] - expect).abs() < 1e-9 * expect.abs(),
            "component {i}: {} vs {expect}",
            v[i]
        );
    }
    assert_eq!(
        &v[6..15],
        &[0.3, 1e-3, 2e-3, 10.0, 20.0, 30.0, 0.0, 0.0, 4.0]
    );
    assert_eq!(&v[15..17], &[1.0, 2.0]);
}

#[test]
fn single_precision_kernel_agrees_with_double() {
    let text = stdout("single");
    let v: Vec<f64> = text
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let (worst, scale) = (v[0], v[1]);
    eprintln!("f32 vs f64 block: worst stress difference {worst:e} Pa of {scale:e} Pa");
    assert!(scale > 1e6 && worst < 2e-6 * scale, "{text}");
}

#[test]
fn non_positive_density_is_fatal() {
    let out = common::run(host(), "bad-density");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("density(1) = 0 kg/m^3 must be positive (block point 1)"),
        "{err}"
    );
    assert!(!String::from_utf8_lossy(&out.stdout).contains("returned"));
}

/// One VUMAT point (a block of one).
fn vpt(ncomp: usize) -> VumatBlock {
    VumatBlock::new(1, ncomp)
}

/// One UMAT point (in-process, through the exported symbol).
fn umat_step(
    props: &[f64],
    ndi: i32,
    nshr: i32,
    stress: &mut [f64],
    statev: &mut [f64; 9],
    dstran: &[f64],
) {
    let mut ddsdde = vec![0.0; stress.len() * stress.len()];
    assert_eq!(
        common::umat_call(props, ndi, nshr, stress, statev, dstran, &mut ddsdde),
        1e36
    );
}

#[test]
fn vumat_and_umat_give_the_same_stress_and_breakage() {
    // Tensor shears ε12, ε23, ε31 all non-zero; the UMAT takes γ = 2ε in order 12, 13, 23.
    let vinc = [-1.2e-3, -0.4e-3, -0.7e-3, 0.3e-3, -0.25e-3, 0.15e-3];
    let uinc = [
        vinc[0],
        vinc[1],
        vinc[2],
        2.0 * vinc[3],
        2.0 * vinc[5],
        2.0 * vinc[4],
    ];
    let mut v = vpt(6);
    let (mut s, mut st) = (vec![0.0; 6], [0.0; 9]);
    let mut worst: f64 = 0.0;
    // The VUMAT integrates with plain backward Euler (explicit increments are tiny); the
    // UMAT asks for the same scheme with PROPS(7) < 0, so the two must agree to round-off.
    let be_props = [PROPS.as_slice(), &[-1.0]].concat();
    for _ in 0..80 {
        let mut d = vinc;
        v.step(&PROPS, "SAND", 1.0, &[1590.0], &mut d);
        umat_step(&be_props, 3, 3, &mut s, &mut st, &uinc);
        let u_as_v = [s[0], s[1], s[2], s[3], s[5], s[4]];
        let scale = s.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (a, b) in v.stress.iter().zip(&u_as_v) {
            worst = worst.max((a - b).abs() / scale);
        }
        assert!((v.state[0] - st[0]).abs() < 1e-12);
    }
    eprintln!(
        "VUMAT vs UMAT: worst relative stress difference {worst:e}, B = {}",
        st[0]
    );
    assert!(worst < 1e-12 && st[0] > 0.05);
}

#[test]
fn plane_stress_by_name_enforces_sigma33_zero_like_the_umat() {
    let props = [3.0e8, 2.0e8, 3.0e5, 2.5, 70.0, 0.871];
    let mut v = vpt(4);
    let (mut s, mut st) = (vec![0.0; 3], [0.0; 9]);
    for _ in 0..40 {
        let mut d = [-1e-3, -0.6e-3, 0.0, 0.2e-3];
        v.step(&props, "sand_pstress", 1.0, &[1590.0], &mut d);
        assert!(v.stress[2].abs() < 1e-6 * v.stress[0].abs().max(1.0));
        assert!(
            d[2] > 0.0,
            "thickness strain increment not written back: {}",
            d[2]
        );
        umat_step(
            &[props.as_slice(), &[-1.0]].concat(),
            2,
            1,
            &mut s,
            &mut st,
            &[-1e-3, -0.6e-3, 0.4e-3],
        );
        for (a, b) in [
            (v.stress[0], s[0]),
            (v.stress[1], s[1]),
            (v.stress[3], s[2]),
        ] {
            assert!((a - b).abs() < 1e-9 * s[0].abs(), "{a} vs {b}");
        }
    }
    assert!(st[0] > 0.01);
    // Without the name, the same 2D call is plane strain: sigma33 is not zero.
    let mut pe = vpt(4);
    let mut d = [-1e-3, -0.6e-3, 0.0, 0.2e-3];
    pe.step(&props, "SAND", 1.0, &[1590.0], &mut d);
    assert!(pe.stress[2] < -1e5 && d[2] == 0.0);
}

#[test]
fn energies_are_per_unit_mass() {
    let rho = 1590.0;
    let mut v = vpt(6);
    let mut work = 0.0;
    for k in 0..60 {
        let mut d = [-1.5e-3, -0.3e-3, -0.3e-3, 0.2e-3, 0.1e-3, -0.1e-3];
        if k > 45 {
            d.iter_mut().for_each(|x| *x = -*x * 0.3); // some unloading
        }
        let old = v.stress.clone();
        v.step(&PROPS, "SAND", 1.0, &[rho], &mut d);
        // Stress power with tensor shears counted twice.
        work += (0..6)
            .map(|i| 0.5 * (old[i] + v.stress[i]) * d[i] * if i < 3 { 1.0 } else { 2.0 })
            .sum::<f64>();
    }
    let dissipation: f64 = v.state[3..7].iter().sum();
    assert!(dissipation > 0.0);
    assert!(
        (v.ed[0] * rho - dissipation).abs() < 1e-9 * dissipation,
        "{} vs {dissipation}",
        v.ed[0] * rho
    );
    assert!(
        (v.ei[0] * rho - work).abs() < 1e-9 * work.abs(),
        "{} vs {work}",
        v.ei[0] * rho
    );
}

/// A block of `n` points with distinct increments, through `vumat_`, 30 increments.
fn block_run(n: usize, seed: f64) -> Vec<f64> {
    let mut b = VumatBlock::new(n, 6);
    let rho = vec![1590.0; n];
    for _ in 0..30 {
        let mut d: Vec<f64> = (0..n * 6)
            .map(|j| {
                let (i, c) = (j % n, j / n);
                let x = ((i * 7 + c * 3) as f64 * 0.37 + seed).sin();
                if c < 3 {
                    -2e-3 * (1.0 + 0.5 * x)
                } else {
                    3e-4 * x
                }
            })
            .collect();
        b.step(&PROPS, "", 1.0, &rho, &mut d);
    }
    [b.stress, b.state, b.ei, b.ed].concat()
}

#[test]
fn many_threads_give_bit_identical_results() {
    let seeds: Vec<f64> = (0..12).map(|i| i as f64 * 0.61).collect();
    let serial: Vec<Vec<f64>> = seeds.iter().map(|&s| block_run(136, s)).collect();
    let parallel: Vec<Vec<f64>> = std::thread::scope(|scope| {
        let hs: Vec<_> = seeds
            .iter()
            .map(|&s| scope.spawn(move || block_run(136, s)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in serial.iter().zip(&parallel) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    // The blocks crushed: B > 0 somewhere.
    assert!(serial[0][136 * 6..136 * 7].iter().any(|&b| b > 0.01));
}

/// Absurd but finite inputs must not make a non-finite value leave the library: a point
/// whose update would overflow (in f64, or on the way back to f32) keeps its old stress
/// and state, and the call reports it.
#[test]
fn overflowing_points_keep_their_state_and_outputs_stay_finite() {
    // f64: a stress near the top of the range and a large increment.
    let mut b = VumatBlock::new(2, 6);
    b.stress = vec![
        -1e307, -1e5, -1e307, -1e5, -1e307, -1e5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let mut d = vec![
        -0.5, -1e-4, -0.5, -1e-4, -0.5, -1e-4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let old = b.stress.clone();
    b.step(&PROPS, "SAND", 1.0, &[1590.0, 1590.0], &mut d);
    assert!(
        b.stress
            .iter()
            .chain(&b.state)
            .chain(&b.ei)
            .chain(&b.ed)
            .all(|v| v.is_finite()),
        "{:?}",
        b.stress
    );
    assert_eq!(
        b.stress[0], old[0],
        "the overflowing point must keep its stress"
    );
    // f32: a stress that is finite in f32, whose update is not.
    let p32: Vec<f32> = PROPS.iter().map(|&v| v as f32).collect();
    let mut b32 =
        abaqus_host::VumatBlock::<f32>::new(abaqus_host::BlockShape::three_d(1, 9), p32, "SAND");
    (b32.step_time, b32.total_time, b32.dt) = (1.0, 1.0, 1.0);
    b32.density[0] = 1590.0;
    let so = [-3.0e38f32, -3.0e38, -3.0e38, 0.0, 0.0, 0.0];
    b32.stress_old.copy_from_slice(&so);
    b32.strain_inc
        .copy_from_slice(&[-0.5f32, -0.5, -0.5, 0.0, 0.0, 0.0]);
    let mut msg = [0 as std::ffi::c_char; 256];
    // SAFETY: breakage_vumat_f32 is the single-precision status entry; the block's arrays
    // have the sizes of its shape, the message buffer its length.
    let st = unsafe {
        abaqus_host::call_vumat!(
            breakage::ffi::breakage_vumat_f32,
            &mut b32,
            msg.as_mut_ptr(),
            msg.len() as i32
        )
    };
    let (sn, vn, ein, edn) = (
        &b32.stress_new,
        &b32.state_new,
        b32.ener_intern_new[0],
        b32.ener_inelas_new[0],
    );
    assert!(
        sn.iter()
            .chain(vn)
            .chain([&ein, &edn])
            .all(|v| v.is_finite()),
        "{sn:?} {ein} {edn}"
    );
    assert_eq!(st, breakage::ffi::BreakageStatus::BreakageCutBack);
    assert_eq!(sn[..], so);
}
