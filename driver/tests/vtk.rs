//! The ParaView frames of `breakage mill --vtk`: read back with `vtkio`, against the run's
//! own numbers and summary.json, and (where Python's `vtk` and `meshio` packages are
//! installed, as `.ci/run` installs them) checked by VTK's own readers.

use breakage_driver::mill::vtk::{cell_field_names, statev_names};
use std::path::{Path, PathBuf};
use std::process::Command;
use vtkio::model::{Attribute, DataSet, Piece, Vtk};

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

/// The cell fields of a `.vtu` file, by name.
fn cell_fields(path: &Path) -> (usize, Vec<(String, Vec<f64>)>) {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{} is not an unstructured grid", path.display())
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    let fields = p
        .data
        .cell
        .iter()
        .map(|a| match a {
            Attribute::DataArray(d) => (d.name.clone(), d.data.cast_into::<f64>().unwrap()),
            other => panic!("{other:?}"),
        })
        .collect();
    (p.num_points(), fields)
}

/// Times and files of part 0 (the sand) in a `.pvd` collection.
fn collection(pvd: &Path) -> Vec<(f64, String, String)> {
    let text = std::fs::read_to_string(pvd).unwrap();
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |k: &str| {
                let s = l.split(&format!("{k}=\"")).nth(1).unwrap();
                s[..s.find('"').unwrap()].to_string()
            };
            (
                attr("timestep").parse().unwrap(),
                attr("part"),
                attr("file"),
            )
        })
        .collect()
}

/// Runs the python checker if its packages are there; where `BREAKAGE_REQUIRE_VTK` is set
/// (CI) their absence fails the test.
fn python_check(dir: &Path) {
    let have = Command::new("python3")
        .args(["-c", "import vtkmodules.vtkIOXML, meshio"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        assert!(
            std::env::var_os("BREAKAGE_REQUIRE_VTK").is_none(),
            "BREAKAGE_REQUIRE_VTK is set but python3 cannot import vtk and meshio \
             (pip install vtk meshio)"
        );
        eprintln!("skipped the check by VTK's readers: pip install vtk meshio to run it");
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/check_vtk.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("check_vtk: OK"), "{text}");
    eprintln!("{text}");
}

/// Runs `breakage mill` with `args` into `dir` and returns its summary.json.
fn mill(args: &[&str], dir: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .arg("mill")
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn the_field_history_reads_back_and_matches_the_summary() {
    let dir = out_dir("vtk_column");
    let column = example("mill_column.toml");
    let summary = mill(
        &[
            &column,
            "--no-plots",
            "--set",
            "mesh.across=3",
            "--set",
            "mesh.along=24",
            "--vtk-interval",
            "0.01",
        ],
        &dir,
    );
    let t_end = summary["time_s"].as_f64().unwrap();
    let entries = collection(&dir.join("vtk/mill.pvd"));
    let sand: Vec<_> = entries.iter().filter(|e| e.1 == "0").collect();
    // At t = 0, every 0.01 s and at the end.
    let expected = (t_end / 0.01).floor() as usize + 2;
    assert!(
        sand.len() == expected || sand.len() == expected - 1,
        "{} frames for {t_end} s",
        sand.len()
    );
    assert_eq!(sand[0].0, 0.0);
    assert_eq!(sand.last().unwrap().0, t_end);
    for part in ["1", "2"] {
        assert_eq!(entries.iter().filter(|e| e.1 == part).count(), sand.len());
    }
    // Every file the collection names exists; the sand frames read back with their fields.
    let names = cell_field_names(&statev_names(None, 0));
    for (_, _, file) in &entries {
        assert!(dir.join("vtk").join(file).exists(), "{file}");
    }
    let (points, last) = cell_fields(&dir.join("vtk").join(&sand.last().unwrap().2));
    assert_eq!(points, 4 * 25);
    let get = |n: &str| &last.iter().find(|f| f.0 == n).unwrap().1;
    for n in names.iter().chain(
        ["B", "EVP", "ESP", "DB", "DV", "DQ"]
            .map(String::from)
            .iter(),
    ) {
        assert_eq!(get(n).len(), 3 * 24, "{n}");
    }
    // Against the summary: the cells' mass is the feed; the passed cells' mass-weighted B
    // is the product's (a finite column, nothing left the computation).
    assert_eq!(summary["rows_born"].as_u64(), Some(0));
    let mass: f64 = get("mass").iter().sum();
    let feed = summary["initial_mass_kg_per_m"].as_f64().unwrap();
    assert!((mass - feed).abs() < 1e-12 * feed, "{mass} vs {feed}");
    let (mut mb, mut m) = (0.0, 0.0);
    for ((b, w), passed) in get("B").iter().zip(get("mass")).zip(get("passed")) {
        if *passed > 0.5 {
            mb += b * w;
            m += w;
        }
    }
    let product_b = summary["product_b"].as_f64().unwrap();
    assert!(
        (mb / m - product_b).abs() < 1e-12,
        "{} vs {product_b}",
        mb / m
    );
    // All went through: every cell passed and, at the end, froze.
    assert!(get("passed").iter().all(|&v| v == 1.0));
    assert!(get("frozen").iter().all(|&v| v == 1.0));
    // The stress invariants are those of compression; B is in [0, 1).
    assert!(get("p").iter().all(|v| v.is_finite()));
    assert!(get("q").iter().all(|&v| v >= 0.0));
    assert!(get("B").iter().all(|&v| (0.0..1.0).contains(&v)));
    python_check(&dir);
}

#[test]
fn a_foreign_materials_state_variables_are_named_by_position() {
    assert_eq!(statev_names(None, 2), ["SDV1", "SDV2"]);
    let named = ["B".to_string(), "EVP".to_string()];
    assert_eq!(statev_names(Some(&named), 3), ["B", "EVP", "SDV3"]);
    let fields = cell_field_names(&statev_names(None, 2));
    assert_eq!(&fields[fields.len() - 2..], ["SDV1", "SDV2"]);
}

#[test]
fn no_frames_are_kept_or_written_unless_asked() {
    let dir = out_dir("vtk_off");
    let column = example("mill_column.toml");
    mill(
        &[
            &column,
            "--no-plots",
            "--set",
            "mesh.across=2",
            "--set",
            "mesh.along=16",
            "--set",
            "run.end_time=0.002",
        ],
        &dir,
    );
    assert!(dir.join("summary.json").exists() && !dir.join("vtk").exists());
    // A bad interval is refused with the key named.
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(["mill", "--vtk-interval=-1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("run.vtk_interval"));
}

/// A continuous feed moves rows from the bottom of the column to its top: every frame still
/// has every cell, and reads back (by VTK's readers too, where installed).
#[test]
fn a_continuous_feeds_frames_follow_the_reborn_rows() {
    let dir = out_dir("vtk_feed");
    let summary = mill(
        &[
            "--no-plots",
            "--vtk",
            "--set",
            "mesh.across=3",
            "--set",
            "mesh.along=24",
            "--set",
            "run.end_time=0.02",
        ],
        &dir,
    );
    assert!(
        summary["rows_born"].as_u64().unwrap() > 0,
        "no row was born"
    );
    let entries = collection(&dir.join("vtk/mill.pvd"));
    let sand: Vec<_> = entries.iter().filter(|e| e.1 == "0").collect();
    assert_eq!(
        sand.len(),
        101 + 1 - usize::from(sand.len() == 101),
        "{}",
        sand.len()
    );
    let cells = |f: &str| cell_fields(&dir.join("vtk").join(f)).1[0].1.len();
    let n0 = cells(&sand[0].2);
    assert!(sand.iter().all(|e| cells(&e.2) == n0));
    python_check(&dir);
}
