//! Foreign materials, written in Fortran as third parties write them (`tests/fortran/`) and
//! built by gfortran here, through both drivers exactly as through ours: a von Mises UMAT
//! with `CHARACTER*(*) CMNAME` and its own PROPS and STATEV, a UMAT with a tangent twenty
//! times too stiff, a UMAT that returns NaN, one built in single precision, and a
//! Johnson–Cook VUMAT with eleven PROPS through the mill. Needs gfortran (`apt-get install
//! gfortran`); CI installs it.

mod common;
use common::cli;

use breakage_driver::mill::material::Vumat;
use breakage_driver::mill::scene::MillScene;
use breakage_driver::mill::summary::summarize;
use breakage_driver::point::material::Umat;
use breakage_driver::point::run::{run, RunOptions};
use breakage_driver::point::scene::Scene;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// `tests/fortran/<name>.f90` built by gfortran as a shared library (once per test run).
fn library(name: &str) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap();
    let map = built.get_or_insert_with(HashMap::new);
    if let Some(p) = map.get(name) {
        return p.clone();
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fortran")
        .join(format!("{name}.f90"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("lib{name}.so"));
    let status = Command::new("gfortran")
        .args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&out)
        .arg(&src)
        .status()
        .unwrap_or_else(|e| panic!("gfortran is needed ({e}): apt-get install gfortran"));
    assert!(status.success(), "gfortran failed on {}", src.display());
    map.insert(name.into(), out.clone());
    out
}

fn triaxial(props: &str, nstatv: usize, increments: usize) -> String {
    format!(
        "title = \"foreign\"\n[material]\nname = \"j2plastic\"\nprops = {props}\nnstatv = {nstatv}\n\
         [[stage]]\npreset = \"isotropic\"\npressure = 1.0e5\nincrements = 10\n\
         [[stage]]\npreset = \"drained_triaxial\"\naxial_strain = 0.05\ncell_pressure = 1.0e5\nincrements = {increments}\n"
    )
}

fn opts(check: bool) -> RunOptions {
    RunOptions {
        check_tangent: check,
        tangent_tolerance: 0.0,
    }
}

/// The von Mises UMAT declares `CHARACTER*(*) CMNAME` and writes LEN(CMNAME) into its
/// STATEV(8): 80 on every increment means the hidden length arrives. Its PROPS and STATEV
/// are its own; the driver reads none of them as the breakage model's, follows the closed
/// form q = sy0 + H eps_p, writes the STATEV as columns, and checks the consistent tangent.
#[test]
fn a_j2_umat_with_an_assumed_length_name_runs_as_itself() {
    let umat = Umat::load(&library("j2_umat"), "umat_").unwrap();
    assert!(umat.breakage.is_none(), "{}", umat.origin);
    let (sy0, h) = (1.0e6, 1.0e7);
    let scene = Scene::from_toml(&triaxial(&format!("[2.0e8, 0.3, {sy0}, {h}]"), 9, 100)).unwrap();
    assert!(umat.breakage_layout(&scene).is_none());
    let (rows, stats) = run(&scene, &umat, &opts(true), |_, _| {}).unwrap();
    assert!(
        rows.iter().skip(1).all(|r| r.statev[7] == 80.0),
        "LEN(CMNAME) != 80"
    );
    let last = rows.last().unwrap();
    let q = breakage_driver::point::output::derived(last).q;
    let expect = sy0 + h * last.statev[0];
    assert!(last.statev[0] > 0.01, "no plastic flow: {:?}", last.statev);
    assert!((q - expect).abs() < 1e-6 * expect, "q {q} vs {expect}");
    // Its tangent is consistent: only the yield onset (a kink) differs, below 1e-3.
    let t = stats.tangent.unwrap();
    assert_eq!(t.checked, 110);
    assert!(t.worst < 1e-3 && t.exceeding == 0, "{t:?}");
    assert_eq!(stats.secant_increments, 0);
    // Written out as itself: STATEV columns, no breakage checks, its SSE/SPD balance.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("foreign_j2");
    let out = breakage_driver::point::run_point(&scene, &umat, &opts(false), &dir, true).unwrap();
    let csv = std::fs::read_to_string(&out.csv).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "statev_8").unwrap();
    let lens: Vec<f64> = csv
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(lens.iter().all(|&v| v == 80.0));
    assert!(
        out.report.contains("not the breakage material"),
        "{}",
        out.report
    );
    assert!(!out.report.contains("VIOLATED") && !out.report.contains("B = "));
    assert!(out.report.contains("balance error"), "{}", out.report);
    assert!(!dir.join("B_p.svg").exists() && dir.join("q_axial_strain.svg").exists());
}

/// A tangent twenty times too stiff: Newton on DDSDDE would contract by 0.95 per iteration
/// (24,812 increments and 24,562 cut-backs before); secant updates converge in two.
#[test]
fn a_too_stiff_tangent_converges_at_once_and_is_reported() {
    let umat = Umat::load(&library("stiff_umat"), "umat_").unwrap();
    let (e, nu) = (1.0e8, 0.25);
    let scene = Scene::from_toml(&triaxial(&format!("[{e}, {nu}]"), 1, 1000)).unwrap();
    let t0 = std::time::Instant::now();
    let (rows, stats) = run(&scene, &umat, &opts(false), |_, _| {}).unwrap();
    let seconds = t0.elapsed().as_secs_f64();
    assert_eq!(stats.cuts, 0, "{stats:?}");
    assert!(stats.secant_increments > 1000, "{stats:?}");
    let (_, worst) = stats.newton_summary().unwrap();
    assert!(worst <= 3, "{stats:?}");
    assert!(stats.worst_contraction > 0.9, "{stats:?}");
    // Linear elasticity: lateral stress held, axial stress -p + E * axial strain.
    let last = rows.last().unwrap();
    let iso = -1e5 * (1.0 - 2.0 * nu) / e;
    let axial = last.strain[0] - iso;
    assert!((last.stress[0] - (-1e5 + e * axial)).abs() < 1e-2);
    assert!((last.stress[1] + 1e5).abs() < 1e-2);
    let report = breakage_driver::point::output::report(&scene, &rows, &stats, &umat, seconds);
    assert!(
        report.contains("inconsistent with the stress update"),
        "{report}"
    );
}

/// A UMAT that returns NaN stops the run with a non-zero exit, the increment and the
/// component named, and nothing written.
#[test]
fn a_nan_umat_stops_with_the_increment_named() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("foreign_nan");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("nan.toml");
    std::fs::write(&scene, triaxial("[1.0e8, 0.25]", 1, 100)).unwrap();
    let out_dir = dir.join("out");
    let lib = library("nan_umat");
    let out = cli(&[
        "point",
        scene.to_str().unwrap(),
        "--umat",
        lib.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stage 2 (drained_triaxial), increment ")
            && err.contains("non-finite stress: STRESS(1)"),
        "{err}"
    );
    assert!(!out_dir.exists(), "something was written");
}

/// A library built in single precision reads and writes garbage through double-precision
/// arrays: refused with the reason, not plotted.
#[test]
fn a_single_precision_umat_is_refused() {
    let umat = Umat::load(&library("sp_umat"), "umat_").unwrap();
    let scene = Scene::from_toml(&triaxial("[1.0e8, 0.25]", 1, 10)).unwrap();
    let err = run(&scene, &umat, &opts(false), |_, _| {}).unwrap_err();
    assert!(err.contains("single precision"), "{err}");
}

/// A library that cannot be loaded: the loader's own reason.
#[test]
fn a_library_that_cannot_be_loaded_gives_the_loaders_reason() {
    let e = Umat::load(Path::new("/nonexistent/libx.so"), "umat_")
        .err()
        .unwrap();
    assert!(e.contains("No such file"), "{e}");
    let e = Vumat::load(&library("j2_umat"), "vumat_").err().unwrap();
    assert!(e.contains("undefined symbol: vumat_"), "{e}");
}

/// A Johnson–Cook VUMAT with its own eleven PROPS and two STATEV runs the mill: the account
/// closes with the dissipation it reports (enerInelas), and no breakage figure is made up.
#[test]
fn a_johnson_cook_vumat_runs_the_mill() {
    let lib = library("jc_vumat");
    let text = "title = \"Johnson-Cook through the mill\"\n[mill]\ngap = 2.0e-3\n\
        [feed]\nheight = 6.0e-3\nbottom = 1.0\ninflow = false\n\
        [material]\nname = \"CLAY_JC\"\n\
        props = [5.0e8, 0.25, 1.0e6, 4.0e6, 0.5, 0.0, 1.0, 1.0, 1000.0, 293.0, 0.9]\n\
        nstatev = 2\nK = 3.333e8\nG = 2.0e8\n[mesh]\nacross = 4\nalong = 32\n";
    let scene = MillScene::from_toml(text).unwrap();
    let v = Vumat::load(&lib, "vumat_").unwrap();
    assert!(v.breakage.is_none());
    let r = breakage_driver::mill::run::run(&scene, &v, &mut |_| {}).unwrap();
    let s = summarize(&r).unwrap();
    let e = &r.energy;
    assert!(r.ended.contains("all material passed"), "{}", r.ended);
    assert!(s.balance_error < 1e-3, "{e:?}");
    assert!(e.inelastic > 0.5 * e.internal && e.stored() > 0.0, "{e:?}");
    assert!(s.product.is_none() && s.dissipation_split.is_none());
    assert!(s
        .product_missing
        .as_deref()
        .unwrap()
        .contains("need the breakage material"));
    assert!(r.elements.iter().all(|el| el.b.is_nan()));
    // Through the command: no B picture, no breakage keys in summary.json.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("foreign_jc");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene_file = dir.join("jc.toml");
    std::fs::write(&scene_file, text).unwrap();
    let out = cli(&[
        "mill",
        scene_file.to_str().unwrap(),
        "--vumat",
        lib.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--vtk",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The ParaView frames carry its two state variables by position, and no B.
    let vtu = std::fs::read_to_string(dir.join("out/vtk/sand_0001.vtu")).unwrap();
    assert!(
        vtu.contains("Name=\"SDV1\"")
            && vtu.contains("Name=\"SDV2\"")
            && !vtu.contains("Name=\"B\""),
        "{}",
        &vtu[..vtu.len().min(2000)]
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("foreign VUMAT") && !stdout.contains("breakage B"),
        "{stdout}"
    );
    let json = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
    assert!(
        !json.contains("product_b") && json.contains("product_missing"),
        "{json}"
    );
    assert!(!dir.join("out/field_B.svg").exists() && dir.join("out/field_p.svg").exists());
}

/// A foreign UMAT whose six PROPS happen to be valid breakage parameters, with NSTATV = 9,
/// is still run as itself: no B, no breakage checks, no breakage plots.
#[test]
fn breakage_like_props_do_not_make_a_foreign_umat_the_breakage_material() {
    let umat = Umat::load(&library("stiff_umat"), "umat_").unwrap();
    let scene =
        Scene::from_toml(&triaxial("[3.0e8, 0.25, 3.0e5, 1.3, 70.0, 0.871]", 9, 20)).unwrap();
    assert!(
        scene.params.is_some(),
        "the PROPS are valid breakage parameters"
    );
    assert!(umat.breakage_layout(&scene).is_none());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("foreign_breakage_like");
    let out = breakage_driver::point::run_point(&scene, &umat, &opts(false), &dir, true).unwrap();
    assert!(
        !out.report.contains("B = ") && !out.report.contains("VIOLATED"),
        "{}",
        out.report
    );
    assert!(!dir.join("B_p.svg").exists() && !dir.join("gsd.svg").exists());
    let csv = std::fs::read_to_string(&out.csv).unwrap();
    assert!(csv.lines().next().unwrap().ends_with("statev_9"));
}

/// The Johnson–Cook VUMAT runs through the ALE window too: its two state variables are
/// remapped with the rest (the remap reads none by name), the outflow carries them out, the
/// mass balances and the account closes.
#[test]
fn a_johnson_cook_vumat_runs_through_the_window() {
    let lib = library("jc_vumat");
    let text =
        "title = \"Johnson-Cook through the window\"\n[mill]\ngap = 2.0e-3\nframe = \"window\"\n\
        [material]\nname = \"CLAY_JC\"\n\
        props = [5.0e8, 0.25, 1.0e6, 4.0e6, 0.5, 0.0, 1.0, 1.0, 1000.0, 293.0, 0.9]\n\
        nstatev = 2\nK = 3.333e8\nG = 2.0e8\n\
        [window]\nacross = 4\nrows = 30\n[run]\nend_time = 0.01\n";
    let scene = MillScene::from_toml(text).unwrap();
    let v = Vumat::load(&lib, "vumat_").unwrap();
    let r = breakage_driver::mill::run::run(&scene, &v, &mut |_| {}).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let s = summarize(&r).unwrap();
    let a = r.ale.as_ref().unwrap();
    assert!(a.remaps > 20 && a.tally.mass_out > 0.0, "{a:?}");
    // Its equivalent plastic strain (STATEV 1) leaves with the flake, never negative.
    let eqps_out = a.state_out(0) / a.mass_out();
    assert!(eqps_out > 0.0 && eqps_out.is_finite(), "{eqps_out}");
    assert!(s.balance_error < 1e-3, "{:?}", r.energy);
    assert!(r.energy.roller_work > 0.0);
    assert!(s.product.is_none());
}
