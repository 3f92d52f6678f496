//! The material-point driver: presets against closed forms and their constraints, the
//! run-time loaded UMAT path, a foreign UMAT with PNEWDT cut-backs, malformed scenes.

mod common;
use common::{built_library, c_library, cli};

use breakage_driver::point::material::Umat;
use breakage_driver::point::output::derived;
use breakage_driver::point::run::{run, Row, RunOptions};
use breakage_driver::point::scene::Scene;
use std::path::{Path, PathBuf};

fn example(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name);
    Scene::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn rows_of(
    scene: &Scene,
    umat: &Umat,
    check: bool,
) -> (Vec<Row>, breakage_driver::point::run::RunStats) {
    run(
        scene,
        umat,
        &RunOptions {
            check_tangent: check,
            tangent_tolerance: 0.0,
        },
        |_, _| {},
    )
    .unwrap()
}

#[test]
fn every_example_scene_runs_admissibly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let point = path
            .file_name()
            .is_some_and(|f| f.to_string_lossy().starts_with("point_"));
        if point && path.extension().is_some_and(|x| x == "toml") {
            let scene = Scene::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let (rows, stats) = rows_of(&scene, &Umat::builtin(), true);
            let umat = Umat::builtin();
            let layout = umat.breakage_layout(&scene);
            let c = breakage_driver::point::output::checks(&scene, &rows, layout).unwrap();
            let name = path.display();
            assert!(c.breakage_ok && c.dissipation_ok, "{name}");
            assert!(c.worst_yield < 1e-8, "{name}: y = {}", c.worst_yield);
            assert!(
                c.balance_error < 5e-3,
                "{name}: balance {}",
                c.balance_error
            );
            let t = stats.tangent.unwrap();
            assert!(t.worst < 1e-5 && t.exceeding == 0, "{name}: {t:?}");
            assert!(
                rows.last().unwrap().statev[0] > 0.05,
                "{name}: the scene should crush"
            );
            n += 1;
        }
    }
    assert_eq!(n, 6);
}

#[test]
fn isotropic_preset_follows_the_closed_form() {
    let scene = example("point_isotropic.toml");
    let par = scene.params.unwrap();
    let (rows, _) = rows_of(&scene, &Umat::builtin(), false);
    let pcr = par.crushing_pressure();
    let mut crushed = 0;
    for r in &rows {
        let d = derived(r);
        let b = r.statev[0];
        // The pressure is prescribed (mixed control) and reached to the tolerance.
        assert!(d.q.abs() < 1e-3, "q = {}", d.q);
        if b > 0.0 {
            let p_b = pcr * (1.0 - par.theta * b) / (1.0 - b);
            // To the default (Richardson) scheme's accuracy; backward Euler would hit it to
            // round-off, the extrapolated state may lie just inside the surface.
            assert!((d.p / p_b - 1.0).abs() < 1e-6, "p {} vs p(B) {p_b}", d.p);
            crushed += 1;
        } else {
            assert!(d.p <= pcr * (1.0 + 1e-12));
        }
    }
    assert!(crushed > 200);
    assert!((derived(rows.last().unwrap()).p - 40e6).abs() < 1e-2);
}

#[test]
fn oedometric_preset_keeps_the_lateral_strain_zero() {
    let scene = Scene::builtin_default();
    let (rows, _) = rows_of(&scene, &Umat::builtin(), false);
    for r in &rows {
        assert_eq!(&r.strain[1..], &[0.0; 5]);
    }
    assert!((rows[200].strain[0] + 0.2).abs() < 1e-12);
}

/// The report's and the pictures' axial strain is the loaded direction's: a raw stage that
/// compresses along 22 (8 %, the others confined) reports e22, not the confined e11.
#[test]
fn the_axial_strain_is_the_loaded_directions() {
    use breakage_driver::point::output::{axial_strain, loaded_axis, report};
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/point_oedometric.toml"),
    )
    .unwrap();
    let head = base[..base.find("[[stage]]").unwrap()].to_string();
    let raw = |component: &str| {
        let mut e = ["e11", "e22", "e33"].map(|c| format!("{c} = 0"));
        e[["e11", "e22", "e33"]
            .iter()
            .position(|c| *c == component)
            .unwrap()] = format!("{component} = -0.08");
        format!(
            "{head}[[stage]]\nincrements = 80\nstrain = {{ {}, e12 = 0, e13 = 0, e23 = 0 }}\n",
            e.join(", ")
        )
    };
    let umat = Umat::builtin();
    for (component, axis) in [("e22", 1), ("e33", 2), ("e11", 0)] {
        let scene = Scene::from_toml(&raw(component)).unwrap();
        let (rows, stats) = rows_of(&scene, &umat, false);
        assert_eq!(loaded_axis(&rows), axis, "{component}");
        let last = rows.last().unwrap();
        assert!((axial_strain(last, axis) - 0.08).abs() < 1e-12);
        let text = report(&scene, &rows, &stats, &umat, 0.0);
        assert!(
            text.contains(&format!(
                "axial strain = 0.08000 ({component}, the loaded direction"
            )),
            "{text}"
        );
    }
}

/// The plane-strain presets on a linear elastic UMAT: `biaxial` to p, then `plane_strain`
/// by e at that lateral stress; e33 stays 0, s22 at -p, and s33 = nu (s11 + s22) (Hooke's
/// plane strain) with s11 = -p - E e / (1 - nu^2) from the stage's start.
#[test]
fn the_plane_strain_presets_follow_hookes_plane_strain() {
    let umat = Umat::load(&linear_umat(), "umat_").unwrap();
    let (e, nu, p, ea) = (1.0e8, 0.25, 1.0e5, 0.01);
    let scene = Scene::from_toml(&format!(
        "[material]\nprops = [{e}, {nu}]\nnstatv = 1\n\
         [[stage]]\npreset = \"biaxial\"\npressure = {p}\nincrements = 4\n\
         [[stage]]\npreset = \"plane_strain\"\naxial_strain = {ea}\ncell_pressure = {p}\nincrements = 5\n"
    ))
    .unwrap();
    let (rows, _) = rows_of(&scene, &umat, false);
    let (mid, last) = (&rows[4], rows.last().unwrap());
    for r in &rows {
        assert_eq!(r.strain[2], 0.0);
        assert!((r.stress[2] - nu * (r.stress[0] + r.stress[1])).abs() < 1e-6);
    }
    assert!((mid.stress[0] + p).abs() < 1e-6 && (mid.stress[1] + p).abs() < 1e-6);
    assert!((last.stress[1] + p).abs() < 1e-6);
    let ds11 = -e * ea / (1.0 - nu * nu);
    assert!(
        (last.stress[0] - (-p + ds11)).abs() < 1e-6,
        "{}",
        last.stress[0]
    );
    assert!((last.strain[0] - mid.strain[0] + ea).abs() < 1e-12);
    let bad = Scene::from_toml(&format!(
        "[material]\nprops = [{e}, {nu}]\nnstatv = 1\n[[stage]]\npreset = \"plane_strain\"\naxial_strain = 0.01\nincrements = 5\n"
    ))
    .unwrap_err();
    assert!(
        bad.contains("preset plane_strain needs cell_pressure"),
        "{bad}"
    );
}

#[test]
fn drained_triaxial_keeps_the_cell_pressure() {
    let scene = example("point_triaxial_drained.toml");
    let (rows, stats) = rows_of(&scene, &Umat::builtin(), false);
    let tol = scene.tolerances;
    let shearing: Vec<&Row> = rows.iter().filter(|r| r.stage == 1).collect();
    assert_eq!(shearing.len(), 250);
    for r in shearing {
        let scale = r.stress.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in [1, 2] {
            assert!(
                (r.stress[i] + 10e6).abs() <= tol.stress + tol.relative * scale,
                "s{i} = {}",
                r.stress[i]
            );
        }
    }
    let (typical, worst) = stats.newton_summary().unwrap();
    assert!(typical <= 3 && worst <= 6, "{typical} {worst}");
}

#[test]
fn undrained_triaxial_keeps_the_volume() {
    let scene = example("point_triaxial_undrained.toml");
    let (rows, _) = rows_of(&scene, &Umat::builtin(), false);
    let start = rows.iter().rposition(|r| r.stage == 0).unwrap();
    let v0: f64 = rows[start].strain[..3].iter().sum();
    for r in rows.iter().filter(|r| r.stage == 1) {
        let v: f64 = r.strain[..3].iter().sum();
        assert!((v - v0).abs() < 1e-15, "volume changed by {}", v - v0);
    }
}

#[test]
fn runtime_loaded_library_gives_the_builtin_results() {
    let scene = example("point_triaxial_drained.toml");
    let loaded = Umat::load(&built_library(), "umat_").unwrap();
    // The library says it is the breakage material, and names its STATEV.
    assert_eq!(loaded.breakage, Umat::builtin().breakage);
    assert_eq!(loaded.breakage.as_ref().unwrap().index("B"), Some(0));
    let (a, _) = rows_of(&scene, &Umat::builtin(), false);
    let (b, _) = rows_of(&scene, &loaded, false);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.stress, y.stress);
        assert_eq!(x.statev, y.statev);
    }
    assert!(Umat::load(&built_library(), "no_such_symbol").is_err());
}

fn linear_umat() -> PathBuf {
    c_library("tests/c/linear_umat.c", "linear_umat", &["-lm"])
}

#[test]
fn foreign_umat_with_pnewdt_cutbacks_matches_linear_elasticity() {
    let umat = Umat::load(&linear_umat(), "umat_").unwrap();
    let (e, nu) = (1.0e8, 0.25);
    // Drained triaxial on an elastic material: the stage's increments (1e-2 axial) are
    // ten times what the UMAT accepts, so the driver must cut each one back.
    let scene = Scene::from_toml(&format!(
        "[material]\nprops = [{e}, {nu}]\nnstatv = 1\n\
         [[stage]]\npreset = \"isotropic\"\npressure = 1.0e5\nincrements = 10\n\
         [[stage]]\npreset = \"drained_triaxial\"\naxial_strain = 0.05\ncell_pressure = 1.0e5\nincrements = 5\n"
    ))
    .unwrap();
    assert!(
        scene.params.is_none(),
        "two PROPS are not the breakage model's"
    );
    let (rows, stats) = rows_of(&scene, &umat, true);
    assert!(
        stats.pnewdt_cuts > 0 && stats.cuts >= stats.pnewdt_cuts,
        "{stats:?}"
    );
    let last = rows.last().unwrap();
    // Closed form: lateral stresses held at -1e5; axial stress -1e5 + E * axial strain
    // increment beyond the isotropic stage.
    let iso_strain = -1e5 * (1.0 - 2.0 * nu) / e;
    let axial = last.strain[0] - iso_strain;
    assert!((axial + 0.05).abs() < 1e-12);
    assert!(
        (last.stress[0] - (-1e5 + e * axial)).abs() < 1e-3,
        "{}",
        last.stress[0]
    );
    assert!((last.stress[1] + 1e5).abs() < 1e-3 && (last.stress[2] + 1e5).abs() < 1e-3);
    assert!((last.strain[1] - (iso_strain - nu * axial)).abs() < 1e-12);
    let t = stats.tangent.unwrap();
    assert!(t.worst < 1e-6, "tangent check on a linear UMAT: {t:?}");
    let layout = umat.breakage_layout(&scene);
    assert!(
        layout.is_none(),
        "a foreign UMAT is never read as the breakage material"
    );
    assert!(breakage_driver::point::output::checks(&scene, &rows, layout).is_none());
}

#[test]
fn malformed_scenes_are_named_and_write_nothing() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad_scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let base = "[material]\nK = 3e8\nG = 2e8\nEc = 3e5\nM = 1.3\nomega = 70\ntheta = 0.871\n";
    let stage = "[[stage]]\npreset = \"oedometric\"\naxial_strain = 0.1\nincrements = 10\n";
    let cases = [
        ("unknown_key", format!("{base}colour = 3\n{stage}"), "line 8"),
        ("unknown_key2", format!("{base}{stage}axial_strian = 0.2\n"), "unknown field `axial_strian`"),
        ("missing", format!("[material]\nK = 3e8\nG = 2e8\nM = 1.3\nomega = 70\ntheta = 0.871\n{stage}"), "material.Ec is missing"),
        ("bad_value", format!("{}{stage}", base.replace("M = 1.3", "M = -1.3")), "material.M (critical state stress ratio) = -1.3e0"),
        ("both", format!("{base}[[stage]]\nincrements = 5\nstrain = {{ e11 = -0.01, e22 = 0, e33 = 0, e12 = 0, e13 = 0, e23 = 0 }}\nstress = {{ s11 = -1e6 }}\n"), "component 1 is given as both strain (e11) and stress (s11)"),
        ("missing_component", format!("{base}[[stage]]\nincrements = 5\nstrain = {{ e11 = -0.01, e22 = 0, e33 = 0, e12 = 0, e13 = 0 }}\n"), "component 6 is not controlled"),
        ("preset_key", format!("{base}[[stage]]\npreset = \"oedometric\"\ncell_pressure = 1e6\naxial_strain = 0.1\nincrements = 5\n"), "cell_pressure does not apply to preset oedometric"),
        ("syntax", format!("{base}[[stage]\n"), "line 8"),
    ];
    for (name, text, expect) in cases {
        let scene = dir.join(format!("{name}.toml"));
        std::fs::write(&scene, text).unwrap();
        let out_dir = dir.join(format!("{name}_out"));
        let _ = std::fs::remove_dir_all(&out_dir);
        let out = cli(&[
            "point",
            scene.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(expect),
            "{name}: expected {expect:?} in:\n{err}"
        );
        assert!(
            err.contains(&format!("{name}.toml")),
            "{name}: the file is not named: {err}"
        );
        assert!(!out_dir.exists(), "{name}: something was written");
    }
}

#[test]
fn default_scene_writes_the_csv_and_the_plots() {
    let out_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("default_scene");
    let _ = std::fs::remove_dir_all(&out_dir);
    let out = cli(&["point", "--out", out_dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(out_dir.join("point.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[..7],
        ["time_s", "e11", "e22", "e33", "e12", "e13", "e23"]
    );
    assert!(header.contains(&"D50_m") && header.contains(&"diss_breakage_J_m3"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 221);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // Full precision: the values round-trip to the run's numbers.
    let scene = Scene::builtin_default();
    let (mem, _) = rows_of(&scene, &Umat::builtin(), false);
    let s11 = header.iter().position(|h| *h == "s11_Pa").unwrap();
    assert_eq!(rows[150][s11].parse::<f64>().unwrap(), mem[150].stress[0]);
    for plot in [
        "q_axial_strain.svg",
        "p_eps_v.svg",
        "B_p.svg",
        "energy_split.svg",
        "gsd.svg",
    ] {
        let svg = std::fs::read_to_string(out_dir.join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("polyline"),
            "{plot}"
        );
    }
    let report = std::fs::read_to_string(out_dir.join("report.txt")).unwrap();
    assert!(
        report.contains("B in [0, 1) and non-decreasing: ok"),
        "{report}"
    );
    // Soil notation flips the signs of the strain and stress columns only.
    let soil_dir = out_dir.with_file_name("default_scene_soil");
    let out = cli(&[
        "point",
        "--soil",
        "--no-plots",
        "--out",
        soil_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let soil = std::fs::read_to_string(soil_dir.join("point.csv")).unwrap();
    let r150: Vec<&str> = soil.lines().nth(151).unwrap().split(',').collect();
    assert_eq!(r150[s11].parse::<f64>().unwrap(), -mem[150].stress[0]);
    assert_eq!(
        r150[s11 + 6],
        rows[150][s11 + 6],
        "p is compression positive in both"
    );
}

/// The piston-die series: the same test as a scene of its own gives the same peak; the
/// product coarsens and the energy falls with the peak stress; the table, its Bond work
/// index and the charts are written; a foreign UMAT (no B) is refused.
#[test]
fn the_piston_die_series_is_the_oedometric_test_to_each_peak() {
    use breakage_driver::energy_size::Law;
    use breakage_driver::point::piston::{series, write};
    let scene = Scene::builtin_default();
    let umat = Umat::builtin();
    let peaks = [14e6, 16e6, 18e6];
    let density = 1590.0;
    let tests = series(&scene, &umat, &peaks, density, 400).unwrap();
    // The 16 MPa test as an ordinary scene, written by hand.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/point_oedometric.toml"),
    )
    .unwrap();
    let text = text[..text.find("[[stage]]").unwrap()].to_string()
        + "[[stage]]\npreset = \"oedometric\"\naxial_stress = 16.0e6\nincrements = 400\n";
    let own = Scene::from_toml(&text).unwrap();
    let (rows, _) = rows_of(&own, &umat, false);
    let end = rows.last().unwrap();
    let t = &tests[1];
    assert_eq!(t.b, end.statev[0]);
    assert_eq!(t.work_j_per_m3, end.work);
    assert!(
        (-end.stress[0] - 16e6).abs() < 1e-6 * 16e6,
        "{}",
        end.stress[0]
    );
    // Work per unit mass in kWh/t: J/m3 / (kg/m3) / 3600.
    assert!((t.point.specific_energy_kwh_per_t - end.work / density / 3600.0).abs() < 1e-15);
    for w in tests.windows(2) {
        assert!(w[1].b > w[0].b && w[1].point.p80_m < w[0].point.p80_m);
        assert!(w[1].point.specific_energy_kwh_per_t > w[0].point.specific_energy_kwh_per_t);
        assert!(w[1].point.new_surface_m2_per_kg > w[0].point.new_surface_m2_per_kg);
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("piston_die");
    let _ = std::fs::remove_dir_all(&dir);
    let (files, table) = write(&dir, &scene, &tests).unwrap();
    assert_eq!(files.len(), 4, "{files:?}");
    assert!(table.contains("16.0"), "{table}");
    let csv = std::fs::read_to_string(dir.join("piston_die.csv")).unwrap();
    let row: Vec<f64> = csv
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let f80 = scene
        .gsd
        .as_ref()
        .unwrap()
        .grading
        .characteristic_size(80.0, 0.0)
        .unwrap();
    let wi = Law::Bond.constant_through(f80 * 1e6, row[5], row[4]);
    assert!((row[8] - wi).abs() < 1e-3 * wi, "{} vs {wi}", row[8]);
    let svg = std::fs::read_to_string(dir.join("piston_die_energy_size_p80.svg")).unwrap();
    assert!(svg.contains("Bond, Wi"));
    // Through the command, and a foreign UMAT is refused with the reason.
    let out = cli(&[
        "point",
        "--piston-die",
        "1.4e7,1.6e7",
        "--out",
        dir.join("cli").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.join("cli/piston_die_new_surface_energy.svg").exists());
    let foreign = Umat::load(&linear_umat(), "umat_").unwrap();
    let mut lin = scene.clone();
    lin.props = vec![1e8, 0.3];
    let e = series(&lin, &foreign, &peaks, density, 50).unwrap_err();
    assert!(e.contains("breakage material"), "{e}");
}
