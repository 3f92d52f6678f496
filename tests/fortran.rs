//! The ABAQUS drop-in kit: the Fortran shims `fortran_shim/umat.f` and `vumat.f`, compiled
//! with gfortran against stand-ins for ABA_PARAM.INC, VABA_PARAM.INC (single and double
//! precision), XIT, STDB_ABQERR, XPLB_ABQERR and XPLB_EXIT, and linked to the library built
//! as the kit builds it (without the `direct-abi` feature, in its own target directory).
//! Needs gfortran (`apt-get install gfortran`); CI installs it.

mod common;

use common::{assert_same, rows, rust_path, VumatBlock};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The kit's library: `cargo build --release -p breakage --lib --no-default-features` in
/// target/abaqus-kit (its own directory: the cdylib's file name has no hash, so two
/// variants in one directory would overwrite each other). `-p breakage` matters: without
/// it the driver, a default workspace member that depends on the library with its default
/// features, is built too, and feature unification turns `direct-abi` back on.
fn kit_lib_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let target = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .parent()
            .unwrap()
            .join("abaqus-kit");
        let status = Command::new(env!("CARGO"))
            .current_dir(root())
            .args([
                "build",
                "--release",
                "-p",
                "breakage",
                "--lib",
                "--no-default-features",
                "--offline",
                "--quiet",
            ])
            .arg("--target-dir")
            .arg(&target)
            .status()
            .expect("cannot run cargo");
        assert!(status.success(), "building the kit library failed");
        target.join("release")
    })
}

fn gfortran(args: &[&str], dir: &Path) {
    let out = Command::new("gfortran")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| {
            panic!("gfortran is needed for the ABAQUS kit tests ({e}): apt-get install gfortran")
        });
    assert!(
        out.status.success(),
        "gfortran {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Builds the Fortran test host for `prec` ("sp" or "dp"): shims with -Wall -Werror.
fn host(prec: &'static str) -> PathBuf {
    static HOSTS: OnceLock<std::sync::Mutex<Vec<(&'static str, PathBuf)>>> = OnceLock::new();
    let hosts = HOSTS.get_or_init(Default::default);
    let mut hosts = hosts.lock().unwrap();
    if let Some((_, p)) = hosts.iter().find(|(k, _)| *k == prec) {
        return p.clone();
    }
    let lib = kit_lib_dir();
    let shim = root().join("fortran_shim");
    let t = shim.join("test");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fortran_{prec}"));
    std::fs::create_dir_all(&out).unwrap();
    let p = |x: &Path| x.to_str().unwrap().to_string();
    let (std_inc, prec_inc) = (p(&t.join("std")), p(&t.join(prec)));
    let o = |name: &str| p(&out.join(name));
    gfortran(
        &[
            "-c",
            "-Wall",
            "-Werror",
            "-I",
            &std_inc,
            &p(&shim.join("umat.f")),
            "-o",
            &o("umat.o"),
        ],
        &out,
    );
    gfortran(
        &[
            "-c",
            "-Wall",
            "-Werror",
            "-I",
            &prec_inc,
            &p(&shim.join("vumat.f")),
            "-o",
            &o("vumat.o"),
        ],
        &out,
    );
    gfortran(
        &[
            "-c",
            "-Wall",
            "-I",
            &prec_inc,
            &p(&t.join("host.f90")),
            "-o",
            &o("host.o"),
        ],
        &out,
    );
    gfortran(
        &["-c", "-Wall", &p(&t.join("stubs.f90")), "-o", &o("stubs.o")],
        &out,
    );
    let exe = out.join("host");
    gfortran(
        &[
            &o("host.o"),
            &o("umat.o"),
            &o("vumat.o"),
            &o("stubs.o"),
            &format!("-L{}", lib.display()),
            "-lbreakage",
            &format!("-Wl,-rpath,{}", lib.display()),
            "-o",
            &p(&exe),
        ],
        &out,
    );
    hosts.push((prec, exe.clone()));
    exe
}

fn run(prec: &'static str, mode: &str) -> Output {
    Command::new(host(prec))
        .arg(mode)
        .env("LD_LIBRARY_PATH", kit_lib_dir())
        .output()
        .unwrap()
}

fn exported(path: &Path) -> String {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(path)
        .output()
        .expect("nm");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn defines(symbols: &str, name: &str) -> bool {
    symbols
        .lines()
        .any(|l| l.split_whitespace().last() == Some(name) && l.contains(" T "))
}

#[test]
fn shim_umat_agrees_with_the_rust_api() {
    let out = run("dp", "umat");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_same(&rows(&out.stdout), &rust_path(), "Fortran UMAT shim");
}

#[test]
fn shim_umat_fatal_input_reaches_xit_with_the_message() {
    let out = run("dp", "umat-bad");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(3), "{text}");
    assert!(
        text.contains(
            "STDB_ABQERR -2 breakage UMAT: PROPS(1) = K (bulk modulus) = -1e0 Pa is out of range: \
         valid is 0 < K <= 1e12 (no granular material is stiffer than diamond, K = 4.4e11 Pa) \
         (element 7, integration point 3)"
        ),
        "{text}"
    );
    assert!(text.contains("XIT called"), "{text}");
}

/// The hosts' VUMAT block (7 points, 30 increments) through the in-process `vumat_` in
/// double precision: per point stress(6), state(9), enerIntern, enerInelas.
fn rust_vumat_block(step_time: f64, steps: usize, rho: f64) -> Vec<Vec<f64>> {
    const NB: usize = 7;
    let inc = |i: usize, c: usize| -> f64 {
        // i, c are 1-based as in the Fortran host.
        if c <= 3 {
            -(1.0 + ((i * 7 + c * 3) % 11) as f64 / 16.0) / 512.0
        } else {
            (((i * 5 + c) % 9) as f64 - 4.0) / 16384.0
        }
    };
    let mut b = VumatBlock::new(NB, 6);
    for _ in 0..steps {
        let mut d: Vec<f64> = (0..NB * 6).map(|j| inc(j % NB + 1, j / NB + 1)).collect();
        b.step(&common::PROPS, "", step_time, &[rho; NB], &mut d);
    }
    (0..NB)
        .map(|i| {
            let mut row: Vec<f64> = (0..6).map(|c| b.stress[i + c * NB]).collect();
            row.extend((0..9).map(|c| b.state[i + c * NB]));
            row.extend([b.ei[i], b.ed[i]]);
            row
        })
        .collect()
}

#[test]
fn shim_vumat_in_double_and_single_precision_agrees_with_rust() {
    let reference = rust_vumat_block(1.0, 30, 1590.0);
    assert!(
        reference.iter().any(|r| r[6] > 0.01),
        "the block must crush"
    );
    let dp = run("dp", "vumat");
    assert!(
        dp.status.success(),
        "{}",
        String::from_utf8_lossy(&dp.stdout)
    );
    assert_same(
        &rows(&dp.stdout),
        &reference,
        "Fortran VUMAT shim, double precision",
    );
    let sp = run("sp", "vumat");
    assert!(
        sp.status.success(),
        "{}",
        String::from_utf8_lossy(&sp.stdout)
    );
    let sp = rows(&sp.stdout);
    let mut worst: f64 = 0.0;
    for (a, b) in sp.iter().zip(&reference) {
        let scale = b[..6].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for c in 0..6 {
            worst = worst.max((a[c] - b[c]).abs() / scale);
        }
        assert!(
            (a[6] - b[6]).abs() < 1e-4,
            "B single {} vs double {}",
            a[6],
            b[6]
        );
    }
    eprintln!("Fortran VUMAT shim, single precision: worst stress difference {worst:.2e} of the stress scale");
    assert!(worst < 1e-5, "single precision differs by {worst}");
}

#[test]
fn shim_vumat_packaging_call_in_both_precisions() {
    let reference = rust_vumat_block(0.0, 1, 1590.0);
    for prec in ["dp", "sp"] {
        let out = run(prec, "vumat-pack");
        assert!(out.status.success());
        for (a, b) in rows(&out.stdout).iter().zip(&reference) {
            for (x, y) in a.iter().zip(b) {
                assert!(
                    (x - y).abs() <= 1e-6 * y.abs().max(1.0),
                    "{prec}: {x} vs {y}"
                );
            }
            assert!(
                a[6..15].iter().all(|&v| v == 0.0),
                "the packaging call changed the state"
            );
        }
    }
}

#[test]
fn shim_vumat_fatal_input_reaches_xplb_exit() {
    for prec in ["dp", "sp"] {
        let out = run(prec, "vumat-bad");
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(3), "{prec}: {text}");
        assert!(
            text.contains("XPLB_ABQERR -2 breakage VUMAT: density(1) = 0 kg/m^3 must be positive"),
            "{text}"
        );
        assert!(text.contains("XPLB_EXIT called"), "{text}");
    }
}

/// The shims own UMAT/VUMAT: the kit library exports only `breakage_*`, so the host's
/// `umat_`/`vumat_` are the shims' (defined in the executable), and nothing can silently
/// bind to the library's direct entry points. The default build does export them.
#[test]
fn shim_and_library_symbols_do_not_clash() {
    let kit = exported(&kit_lib_dir().join("libbreakage.so"));
    assert!(defines(&kit, "breakage_umat") && defines(&kit, "breakage_vumat_f32"));
    assert!(
        !defines(&kit, "umat_") && !defines(&kit, "vumat_"),
        "the kit library exports umat_/vumat_:\n{kit}"
    );
    let default = exported(&common::lib_dir().join("libbreakage.so"));
    assert!(defines(&default, "umat_") && defines(&default, "vumat_"));
    let exe = Command::new("nm")
        .arg("--defined-only")
        .arg(host("dp"))
        .output()
        .unwrap();
    let exe = String::from_utf8_lossy(&exe.stdout);
    assert!(
        defines(&exe, "umat_") && defines(&exe, "vumat_"),
        "the shims' symbols are missing"
    );
}
