//! The roller-mill case end to end, on a coarse mesh: the run, its account and report, and
//! the `breakage mill` / `breakage sweep` commands.

mod common;
use common::{built_library, c_library};

use breakage_driver::mill::material::Vumat;
use breakage_driver::mill::report;
use breakage_driver::mill::run::run;
use breakage_driver::mill::scene::MillScene;
use breakage_driver::mill::summary::{self, summarize};
use std::path::PathBuf;
use std::process::Command;

/// The scene of an example file.
fn example(name: &str) -> MillScene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name);
    MillScene::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The finite column of the first version (`examples/mill_column.toml`) on a coarse mesh.
fn coarse() -> MillScene {
    let mut s = example("mill_column.toml");
    s.set("mesh.across", "4").unwrap();
    s.set("mesh.along", "32").unwrap();
    s
}

/// Runs `breakage` with `args` and then `dir` (the output directory); returns its standard
/// output after checking that it succeeded.
fn breakage_ok(args: &[&str], dir: &std::path::Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(args)
        .arg(dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn coarse_mill_run_closes_its_account() {
    closes_its_account(coarse());
}

/// The account closes with the other element technologies too: the fully integrated
/// element with and without the mean dilatation and physical hourglass control in rate and
/// total form (a bare word is a string for `--set`), over the
/// column's first 60 ms, the rollers working on it (the fully integrated column's elements at
/// the roller invert at 96 ms, sheared flat: that element's limit, measured, not the
/// account's).
#[test]
fn coarse_mill_run_closes_its_account_with_every_element() {
    for (key, value, named) in [
        ("solver.element", "full", "mean dilatation"),
        ("solver.element", "full-plain", "each its own dilatation"),
        ("solver.hourglass", "physical", "physical"),
        ("solver.hourglass", "physical-total", "in total form"),
    ] {
        let mut scene = coarse();
        scene.set(key, value).unwrap();
        scene.set("run.end_time", "0.06").unwrap();
        let r = run(&scene, &Vumat::builtin(), &mut |_| {}).unwrap();
        let s = summarize(&r).unwrap();
        account_closes(&r.energy, &s);
        assert!(r.energy.roller_work > 0.0, "{value}");
        assert!(
            report::text(&r, &s).contains(named),
            "the report names the element {value}"
        );
    }
    let mut scene = coarse();
    assert!(scene
        .set("solver.element", "fool")
        .unwrap_err()
        .contains("unknown variant"));
}

/// A run stopped by the solver (the fully integrated coarse column inverts an element at the
/// roller at 96 ms) still writes what it had, says where it stopped, and exits non-zero
/// naming the element.
#[test]
fn a_failed_run_writes_what_it_had_and_fails() {
    let dir = out_dir("failed_run");
    let scene =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/mill_column.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .arg("mill")
        .arg(&scene)
        .args(["--set", "mesh.across=4", "--set", "mesh.along=32"])
        .args(["--set", "solver.element=full", "--set", "run.end_time=0.12"])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("inverted") && err.contains("column 4 of 4"),
        "{err}"
    );
    assert!(err.contains(&dir.display().to_string()), "{err}");
    let report = std::fs::read_to_string(dir.join("report.txt")).unwrap();
    assert!(report.contains("stopped at t = 0.09"), "{report}");
    let csv = std::fs::read_to_string(dir.join("mill.csv")).unwrap();
    assert!(
        csv.lines().count() > 400,
        "the time series up to 96 ms (2e-4 s a row)"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["ended"].as_str().unwrap().contains("inverted"));
}

/// The energy account of a mill run closes: the balance, the nodal against the elements'
/// internal work, the material's split against its enerInelas, the contact's own account.
fn account_closes(e: &explicit_fe::Energy, s: &summary::Summary) {
    assert!(s.balance_error < 1e-3, "balance {:?}", e);
    // The nodal work of the internal forces equals the elements' sum of sigma : d eps.
    assert!(
        (e.internal - e.internal_elements).abs() < 1e-3 * e.internal,
        "{} vs {}",
        e.internal,
        e.internal_elements
    );
    // The material dissipates; the split (its STATEV DB, DV, DQ, DT over the volume) is
    // non-negative and adds up to what the VUMAT reports as enerInelas.
    let split = s.dissipation_split.expect("the breakage material's split");
    for d in [
        split.breakage,
        split.compaction,
        split.shear,
        e.friction,
        e.viscous,
    ] {
        assert!(d >= 0.0, "{e:?}");
    }
    let total = split.material() + split.tension;
    assert!(
        (total - e.inelastic).abs() < 1e-9 * e.inelastic,
        "split {total} vs enerInelas {}",
        e.inelastic
    );
    assert!(e.stored() > -1e-9 * e.internal, "{e:?}");
    // The contact's own account: what the roller put in, less what the contact forces did
    // on the sand, is the friction dissipated (from the slip) plus the penalty energy
    // (measured 8e-5 of the roller work), less what the ALE remaps changed in its springs.
    let contact = e.roller_work + e.remap_contact + e.initial_penalty
        - e.contact_on_material
        - e.friction
        - e.penalty;
    assert!(
        contact.abs() < 1e-3 * e.roller_work,
        "contact account {contact} of {e:?}"
    );
}

fn closes_its_account(scene: MillScene) {
    let v = Vumat::builtin();
    let r = run(&scene, &v, &mut |_| {}).unwrap();
    let s = summarize(&r).unwrap();
    let e = &r.energy;
    // Everything went through, and the account closes.
    assert!(r.ended.contains("all material passed"), "{}", r.ended);
    assert!((s.mass_passed_kg_per_m - s.feed_mass_kg_per_m).abs() < 1e-12);
    let feed = scene.feed.density * scene.feed.half_width * scene.feed.height;
    assert!((s.feed_mass_kg_per_m - feed).abs() < 1e-9 * feed);
    account_closes(e, &s);
    // The rollers do (almost) all the work; the feed pressure a little.
    assert!(e.roller_work > 10.0 * e.external_work.abs());
    // Crushing happened, the product is finer and the figures are consistent.
    assert!(
        s.fig(|p| p.product_b) > 0.2 && s.fig(|p| p.product_b) < 0.95,
        "B = {}",
        s.fig(|p| p.product_b)
    );
    assert!(s.fig(|p| p.product_d10_d50_d80_m[1]) < s.fig(|p| p.feed_d10_d50_d80_m[1]));
    assert!(s.fig(|p| p.reduction_ratio) > 1.0);
    let expect_e = e.roller_work / s.mass_passed_kg_per_m;
    assert!((s.specific_energy_j_per_kg - expect_e).abs() < 1e-9 * expect_e);
    assert!((s.specific_energy_kwh_per_t * 3600.0 - expect_e).abs() < 1e-9 * expect_e);
    let ds = scene
        .grading()
        .unwrap()
        .new_surface(s.fig(|p| p.product_b), 2650.0);
    assert!(
        (s.fig(|p| p.new_surface_per_work_m2_per_j) - ds * s.mass_passed_kg_per_m / e.roller_work)
            .abs()
            < 1e-12
    );
    assert!(s.fig(|p| p.breakage_share_of_work) > 0.0 && s.fig(|p| p.breakage_share_of_work) < 1.0);
    // Throughput within a factor of two of the classical estimate.
    let ratio = s.throughput_kg_per_s_per_m / s.throughput_classical_kg_per_s_per_m;
    assert!(ratio > 0.5 && ratio < 2.0, "throughput ratio {ratio}");
    assert!(s.max_penetration_over_half_gap < 0.1);
    // The finite column is one pulse: it never reaches steady state, and says so.
    assert!(s.steady_state.steady.is_none(), "{:?}", s.steady_state);
    assert!(s.steady_state.pairs > 5 && s.steady_state.closest > 0.05);
    assert!(s.specific_throughput_constant_t_s_per_h_m3.is_none());
    assert!(report::text(&r, &s).contains("never reached steady state"));
    // All of it passed and froze: no row is left for the banding measure.
    assert!(s.banding.rows == 0 && s.banding.eps_v_mean_step.is_nan());
}

#[test]
fn malformed_scenes_get_clear_errors() {
    let cases = [
        (
            "[mill]\ngap = -1.0\n",
            "mill.gap = -1 must be a positive number",
        ),
        ("[mill]\ngapp = 1.0\n", "unknown field `gapp`"),
        ("[feed]\nhalf_width = 0.2e-3\n", "must exceed half the gap"),
        ("[material]\nomega = 95.0\n", "omega"),
        ("[mesh]\nacross = 0\n", "mesh.across = 0"),
        ("[run]\nstop_fraction = 2.0\n", "run.stop_fraction"),
        (
            "[mass_scaling]\nvariable_dt = -1e-7\n",
            "mass_scaling.variable_dt must be >= 0 (s)",
        ),
        ("title = 3\n", "invalid type"),
    ];
    for (text, expect) in cases {
        let e = MillScene::from_toml(text).unwrap_err();
        assert!(e.contains(expect), "{text:?}: {e}");
    }
    let mut s = MillScene::builtin_default();
    assert!(s
        .set("mill.gapp", "1")
        .unwrap_err()
        .contains("unknown scene key"));
    assert!(s.set("mill.gap", "0").unwrap_err().contains("mill.gap"));
    s.set("mill.gap", "8e-4").unwrap();
    assert_eq!(s.mill.gap, 8e-4);
    // Several keys in one table, validated once; on an error the scene stays as it was.
    s.set_all(&[
        ("mill.gap", "9e-4"),
        ("solver.block", "16"),
        ("solver.element", "full"),
    ])
    .unwrap();
    assert_eq!((s.mill.gap, s.solver.block), (9e-4, 16));
    let before = s.clone();
    let e = s
        .set_all(&[("mill.gap", "7e-4"), ("solver.block", "0")])
        .unwrap_err();
    assert!(e.contains("solver.block = 0 must be in 1..=4096"), "{e}");
    assert_eq!(s, before);
    // Through the command: the file and the key are named, and nothing runs.
    let dir = out_dir("bad_scene");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[mill]\nradius = 0.0\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .arg("mill")
        .arg(&path)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("mill.radius"),
        "{err}"
    );
}

#[test]
fn every_mill_example_parses() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("mill_") && name.ends_with(".toml") {
            MillScene::from_toml(&std::fs::read_to_string(&path).unwrap())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            n += 1;
        }
    }
    assert!(n >= 2);
    assert_eq!(
        MillScene::from_toml(breakage_driver::mill::scene::SPEED_SCENE)
            .unwrap()
            .feed
            .bottom,
        Some(1e-3)
    );
}

#[test]
fn default_scene_is_the_documented_one() {
    let s = MillScene::builtin_default();
    assert_eq!(
        s,
        MillScene {
            title: s.title.clone(),
            ..Default::default()
        }
    );
    // Where the hopper wall meets the roller: sqrt(R^2 - (R - (w0 - s/2))^2) = 14.1 mm.
    assert!((s.wall_bottom() - 199e-6f64.sqrt()).abs() < 1e-12);
    assert!((s.props().unwrap()[5] - 0.871).abs() < 1e-3);
}

/// The mill's element is the plain fully integrated one wherever a scene does not name
/// another, also when its `[solver]` table sets other keys (its block likewise); the keys
/// it does set are its own, and a misspelt one is named.
#[test]
fn the_mill_defaults_to_the_plain_fully_integrated_element() {
    use explicit_fe::Formulation;
    assert_eq!(
        MillScene::builtin_default().solver.element,
        Formulation::FullPlain
    );
    let s = MillScene::from_toml("").unwrap();
    assert_eq!(s.solver.element, Formulation::FullPlain);
    let s = MillScene::from_toml("[solver]\nsafety = 0.8\n").unwrap();
    assert_eq!(
        (s.solver.element, s.solver.safety),
        (Formulation::FullPlain, 0.8)
    );
    // The block is the mill's too; every other setting is the solver's own default.
    let generic = explicit_fe::SolverParams::default();
    assert_eq!(s.solver.hourglass_stiffness, generic.hourglass_stiffness);
    assert_eq!(s.solver.block, breakage_driver::mill::scene::MILL_BLOCK);
    assert_ne!(generic.block, breakage_driver::mill::scene::MILL_BLOCK);
    let s = MillScene::from_toml(
        "[solver]
block = 16
",
    )
    .unwrap();
    assert_eq!(
        (s.solver.element, s.solver.block),
        (Formulation::FullPlain, 16)
    );
    let s = MillScene::from_toml("[solver]\nelement = \"reduced\"\n").unwrap();
    assert_eq!(s.solver.element, Formulation::Reduced);
    let e = MillScene::from_toml("[solver]\nelemnt = \"reduced\"\n").unwrap_err();
    assert!(e.contains("line 2") && e.contains("elemnt"), "{e}");
    let e = MillScene::from_toml("[solver]\nelement = \"fool\"\n").unwrap_err();
    assert!(e.contains("fool"), "{e}");
    // The examples measured with the one-point element keep it.
    for name in [
        "mill_column.toml",
        "mill_speed.toml",
        "mill_johnson_cook.toml",
    ] {
        assert_eq!(example(name).solver.element, Formulation::Reduced, "{name}");
    }
}

#[test]
fn gap_sweep_runs_in_parallel_and_marks_the_optimum() {
    let dir = out_dir("sweep_cmd");
    let column =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/mill_column.toml");
    let column = column.to_str().unwrap();
    let args = [
        "sweep",
        column,
        "--param",
        "gap",
        "--values",
        "0.8e-3,1.2e-3",
        "--set",
        "mesh.across=3",
        "--set",
        "mesh.along=24",
        "--no-plots",
    ];
    let stdout = breakage_ok(&[&args[..], &["--out"]].concat(), &dir);
    assert!(
        stdout.contains("(among runs the rollers mill) at gap = "),
        "{stdout}"
    );
    let table = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    assert!(table.lines().skip(1).all(|l| l.contains(",ok,")), "{table}");
    for f in ["sweep_surface_per_work.svg", "sweep_specific_energy.svg"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(dir.join("gap_8e-4").join("summary.json").exists());

    // The same sweep exported, run by its Slurm script (array tasks emulated) and by its
    // local xargs runner, and collected: the same table (but for the runs' wall times).
    let without_wall = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
            .collect()
    };
    let expected = without_wall(&table);
    for runner in ["slurm.sh", "run_local.sh"] {
        let exp = out_dir(&format!("sweep_export_{runner}"));
        let stdout = breakage_ok(&[&args[..], &["--export"]].concat(), &exp);
        assert!(stdout.contains("--collect"), "{stdout}");
        for f in [
            "000.toml",
            "001.toml",
            "sweep.json",
            "slurm.sh",
            "run_local.sh",
        ] {
            assert!(exp.join(f).exists(), "{f}");
        }
        // Each exported scene is complete: it parses on its own.
        MillScene::from_toml(&std::fs::read_to_string(exp.join("001.toml")).unwrap()).unwrap();
        // Before any run: every row says its run has not finished.
        let stdout = breakage_ok(&["sweep", "--collect"], &exp);
        assert!(stdout.contains("0 of 2 runs"), "{stdout}");
        let pending = std::fs::read_to_string(exp.join("sweep.csv")).unwrap();
        assert!(pending.contains("never started"), "{pending}");
        let tasks: &[Option<&str>] = if runner == "slurm.sh" {
            &[Some("0"), Some("1")]
        } else {
            &[None]
        };
        for task in tasks {
            let mut cmd = Command::new(if runner == "slurm.sh" { "bash" } else { "sh" });
            cmd.arg(exp.join(runner))
                .env("BREAKAGE", env!("CARGO_BIN_EXE_breakage"))
                .env("JOBS", "2");
            if let Some(t) = task {
                cmd.env("SLURM_ARRAY_TASK_ID", t)
                    .env("SLURM_CPUS_PER_TASK", "1");
            }
            let out = cmd.output().unwrap();
            assert!(
                out.status.success(),
                "{runner}: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let stdout = breakage_ok(&["sweep", "--collect"], &exp);
        assert!(stdout.contains("2 of 2 runs"), "{stdout}");
        let collected = std::fs::read_to_string(exp.join("sweep.csv")).unwrap();
        assert_eq!(without_wall(&collected), expected, "{runner}");
        assert!(exp.join("sweep_specific_energy.svg").exists());
    }
}

/// The three ways to reach the material give the same run, bit for bit: the status entry
/// `breakage_vumat_f64` (the default), the plain ABAQUS `vumat_`, and `vumat_` loaded from
/// the shared library at run time (as `--vumat` does). The first is passed only what the
/// material reads and its outputs are not preset (its contract); the others get every
/// argument ABAQUS passes, so this is also the check that the shorter contract changes
/// nothing.
#[test]
fn every_vumat_entry_gives_the_same_run() {
    let mut scene = coarse();
    scene.set("mesh.across", "3").unwrap();
    scene.set("mesh.along", "24").unwrap();
    let entries = [
        Vumat::builtin(),
        Vumat::builtin_abaqus(),
        Vumat::load(&built_library(), "vumat_").unwrap(),
    ];
    let short = explicit_fe::Contract {
        kinematics: false,
        writes_all: true,
    };
    assert_eq!(entries[0].entry().contract(), short);
    for v in &entries[1..] {
        assert_eq!(v.entry().contract(), explicit_fe::Contract::ABAQUS);
    }
    let runs: Vec<_> = entries
        .iter()
        .map(|v| run(&scene, v, &mut |_| {}).unwrap())
        .collect();
    for r in &runs[1..] {
        assert_eq!(r.energy, runs[0].energy);
        assert_eq!(r.steps, runs[0].steps);
        assert_eq!(
            r.elements.iter().map(|e| e.b).collect::<Vec<_>>(),
            runs[0].elements.iter().map(|e| e.b).collect::<Vec<_>>()
        );
    }
    assert!(Vumat::load(&built_library(), "no_such_symbol").is_err());
}

/// The recording VUMAT the increment counts of docs/model.md come from (`benches/c/record_increments.c`,
/// a C VUMAT that forwards to this build's `vumat_` and counts what passes) is transparent and
/// counts every material call: through `--vumat` the run's mechanics are the direct run's bit
/// for bit (the breakage columns aside, which a foreign VUMAT does not get), and its point
/// updates are four a solver's element update (the mill's fully integrated element) less the
/// first pass, which calls no material.
#[test]
fn the_recording_vumat_counts_every_update_and_changes_nothing() {
    let lib = c_library(
        "../benches/c/record_increments.c",
        "record_increments",
        &["-ldl", "-lm"],
    );
    let dir = out_dir("recording_vumat");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("column.toml");
    std::fs::write(
        &scene,
        "title = \"recorded\"\n[mill]\ngap = 2.0e-3\n[feed]\nheight = 6.0e-3\nbottom = 1.0\n\
         inflow = false\n[mesh]\nacross = 4\nalong = 32\n[run]\nend_time = 0.01\n",
    )
    .unwrap();
    let scene = scene.to_str().unwrap();
    let direct = breakage_ok(&["mill", scene, "--out"], &dir.join("direct"));
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .env("BREAKAGE_LIB", built_library())
        .args(["mill", scene, "--vumat", lib.to_str().unwrap(), "--out"])
        .arg(dir.join("recorded"))
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    // "Run: N steps, ..., M element updates in ..."
    let run_line = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("Run: "))
            .unwrap()
            .to_string()
    };
    let updates = |line: &str| -> u64 {
        let before = line.split(" element updates").next().unwrap();
        before.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let (l_direct, l_recorded) = (run_line(&direct), run_line(&stdout));
    let steps = |l: &str| l.split(" steps").next().unwrap().to_string();
    assert_eq!(steps(&l_direct), steps(&l_recorded));
    assert_eq!(updates(&l_direct), updates(&l_recorded));
    // "record_increments: P point updates, C crushing (..."
    let counts = stderr
        .lines()
        .find_map(|l| l.strip_prefix("record_increments: "))
        .and_then(|l| l.split_once(" point updates, "))
        .unwrap_or_else(|| panic!("no counts on stderr:\n{stderr}"));
    let points: u64 = counts.0.parse().unwrap();
    let crushing: u64 = counts.1.split(' ').next().unwrap().parse().unwrap();
    // The mill's element has four material points (the report says so); the first pass
    // updates the elements without calling the material.
    assert!(
        l_direct.contains("material point updates, 4 an element"),
        "{l_direct}"
    );
    let first_pass = 4 * 32;
    assert_eq!(points, 4 * (updates(&l_direct) - first_pass));
    assert!(crushing > 0 && crushing < points, "{crushing} of {points}");
    // The mechanical columns of mill.csv (not B_passed and the breakage shares).
    let mechanics = |d: &str| -> Vec<String> {
        let text = std::fs::read_to_string(dir.join(d).join("mill.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let keep: Vec<usize> = (0..header.len())
            .filter(|&i| {
                !matches!(
                    header[i],
                    "breakage_J_per_m" | "compaction_J_per_m" | "shear_J_per_m" | "B_passed"
                )
            })
            .collect();
        assert!(keep.len() >= 18 && header.contains(&"moment_N_m_per_m"));
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
            })
            .collect()
    };
    let (a, b) = (mechanics("direct"), mechanics("recorded"));
    assert!(a.len() > 10);
    assert_eq!(a, b);
}

/// The report's warnings fire where they should: a gap so wide that the feed pressure and
/// gravity do more work than the rollers (not milled, left out of the sweep's optimum), and
/// a run stopped before the feed has passed.
#[test]
fn the_report_warns_of_runs_that_do_not_mill_or_finish() {
    let v = Vumat::builtin();
    let mut wide = coarse();
    wide.set("mesh.across", "3").unwrap();
    wide.set("mesh.along", "24").unwrap();
    wide.set("mill.gap", "2.5e-3").unwrap();
    let s = summarize(&run(&wide, &v, &mut |_| {}).unwrap()).unwrap();
    assert!(!s.milled, "{:?}", s.energy);
    assert!(
        s.warnings.iter().any(|w| w.contains("not milled")),
        "{:?}",
        s.warnings
    );
    let mut short = coarse();
    short.set("run.end_time", "0.05").unwrap();
    let s = summarize(&run(&short, &v, &mut |_| {}).unwrap()).unwrap();
    // Nothing has reached the gap line at 50 ms: per-mass figures are undefined (NaN in
    // the summary, null in summary.json), not zero.
    assert_eq!(s.mass_passed_kg_per_m, 0.0);
    assert!(
        s.warnings.iter().any(|w| w.contains("raise run.end_time")),
        "{:?}",
        s.warnings
    );
    assert!(s.specific_energy_j_per_kg.is_nan());
}

/// The breakage material with room for its six required state variables only: B and the
/// three dissipations are found by name and reported; the opening release, which it has no
/// room to keep, counts as zero.
#[test]
fn six_state_variables_are_enough_for_the_breakage_figures() {
    let mut scene = coarse();
    scene.set("mesh.across", "3").unwrap();
    scene.set("mesh.along", "24").unwrap();
    scene.set("material.nstatev", "6").unwrap();
    let r = run(&scene, &Vumat::builtin(), &mut |_| {}).unwrap();
    let s = summarize(&r).unwrap();
    let split = s.dissipation_split.expect("the split");
    assert_eq!(split.tension, 0.0);
    assert!(s.fig(|p| p.product_b) > 0.2, "{:?}", s.product_missing);
    let total = split.material();
    assert!(
        (total - r.energy.inelastic).abs() < 1e-3 * total,
        "{total} vs {}",
        r.energy.inelastic
    );
}

/// With the rollers at rest (`mill.speed = 0`) the moment work vanishes: the energy account's
/// shares are then shares of all the work put in (feed pressure and gravity), and the report
/// says so; no share is a ratio to zero. Where they turn, the shares are of the moment work.
#[test]
fn shares_fall_back_to_a_stated_reference_when_the_rollers_do_no_work() {
    let mut scene = coarse();
    scene.set("mill.speed", "0").unwrap();
    scene.set("run.end_time", "0.01").unwrap();
    let r = run(&scene, &Vumat::builtin(), &mut |_| {}).unwrap();
    assert_eq!(r.energy.roller_work, 0.0);
    let s = summarize(&r).unwrap();
    let text = report::text(&r, &s);
    assert!(text.contains("shares in % of all work put in"), "{text}");
    // Every share in the account is finite and of a sane size (the absurd ones were 1e300 %).
    let shares: Vec<f64> = text
        .lines()
        .filter(|l| l.trim_end().ends_with('%') && l.starts_with("  ") && l.contains('e'))
        .filter_map(|l| l.split_whitespace().rev().nth(1)?.parse().ok())
        .collect();
    assert!(shares.len() > 8, "{text}");
    assert!(
        shares.iter().all(|v| v.is_finite() && v.abs() <= 1000.0),
        "{shares:?}"
    );
    assert!(s.fig(|p| p.breakage_share_of_work).is_nan() || s.product.is_none());
    assert!(!text.contains("inf %"), "{text}");
    let turning = coarse();
    let (reference, of) = report::share_reference(&{
        let mut e = r.energy;
        e.roller_work = 2.0;
        e
    });
    assert_eq!(reference, Some(2.0));
    assert!(of.contains("roller moment work"));
    assert!(
        turning.pre_run_warnings().len() == 1,
        "the column's factor 1000 is warned of"
    );
}

/// A mass-scaling factor that makes the roller speed more than 1 % of the scaled wave speed is
/// warned of before the run; the default scene's 250 is not.
#[test]
fn a_mass_scaling_that_is_not_quasi_static_is_warned_of_before_the_run() {
    let default = MillScene::builtin_default();
    assert!(default.pre_run_warnings().is_empty());
    assert!((default.speed_over_wave_speed() - 6.621e-3).abs() < 1e-5);
    let mut fast = MillScene::builtin_default();
    fast.set("mass_scaling.factor", "1000").unwrap();
    let w = fast.pre_run_warnings();
    assert_eq!(w.len(), 1);
    assert!(w[0].contains("U/c = 1.32e-2"), "{w:?}");
}

/// The default scene in the ALE window on a coarse mesh (4 x 30) for 12 ms.
fn coarse_window() -> MillScene {
    let mut scene = MillScene::builtin_default();
    for (k, v) in [
        ("mill.frame", "window"),
        ("window.across", "4"),
        ("window.rows", "30"),
        ("run.end_time", "0.012"),
    ] {
        scene.set(k, v).unwrap();
    }
    scene
}

/// The ALE window (`mill.frame = "window"`) on a coarse mesh for 12 ms, the roller turning
/// and the sand flowing through: the window's mass is its first plus what came in less what
/// went out, to rounding; what left carries a B in [0, 1); the account closes with what the
/// remaps booked; the report says what the mesh is.
#[test]
fn the_window_conserves_mass_and_closes_its_account() {
    let scene = coarse_window();
    let vumat = Vumat::builtin();
    let hooks = breakage_driver::mill::run::hooks(&scene);
    let p = breakage_driver::mill::run::problem(&scene, &vumat, &hooks).unwrap();
    let first = explicit_fe::Solver::new(p).unwrap();
    let m0: f64 = (0..first.num_elements())
        .map(|e| first.element_mass(e))
        .sum();
    drop(first);
    let r = run(&scene, &vumat, &mut |_| {}).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    // The start-up's material is all the window held at the start.
    assert!(
        (r.initial_mass - m0).abs() < 1e-12 * m0,
        "{} vs {m0}",
        r.initial_mass
    );
    let a = r.ale.as_ref().expect("the window's remaps");
    assert!(a.remaps > 50 && a.courant > 0.0 && a.courant < 1.0, "{a:?}");
    // The first element result is all that left; the rest is the window now.
    let now: f64 = r.elements[1..].iter().map(|e| e.mass).sum();
    let balance = m0 + a.tally.mass_in - a.tally.mass_out;
    assert!((now - balance).abs() < 1e-12 * m0, "{now} vs {balance}");
    assert!(a.tally.mass_in > 0.0 && a.tally.mass_out > 0.0);
    assert!((r.elements[0].mass - a.tally.mass_out).abs() < 1e-15);
    let last = r.rows.last().unwrap();
    assert!((last.mass_passed - a.tally.mass_out).abs() < 1e-15);
    assert!((0.0..1.0).contains(&last.b_passed), "{}", last.b_passed);
    let s = summarize(&r).unwrap();
    account_closes(&r.energy, &s);
    assert!(r.energy.remap_kinetic.is_finite());
    assert!(report::text(&r, &s).contains("an ALE window fixed in the mill's frame"));
}

/// A window run started from another's last state (`run.start_from`) on a finer mesh: the
/// first run leaves `end_state.bin`; the second maps it (every point found in the saved
/// mesh or beside it, the mass within 5 % of the saved), turns its roller at full speed and
/// holds the nip from its first steps (the moment over its first 2 ms at least half the
/// first run's over its last 2 ms: a roller ramped from rest let go of the nip) without a
/// shock (the bulk viscosity below 1 % of the roller's work), and closes
/// its account; the report says where it started from. A column cannot start so, a state
/// that covers less than half of the window is refused, and a directory without the file
/// is named in the error.
#[test]
fn a_window_starts_from_another_runs_state() {
    let scene = coarse_window();
    let vumat = Vumat::builtin();
    let a = run(&scene, &vumat, &mut |_| {}).unwrap();
    assert!(a.failure.is_none(), "{:?}", a.failure);
    let dir = out_dir("window_start_from");
    let w = breakage_driver::mill::outputs::write_outputs(&dir, &a, false).unwrap();
    assert!(w.files.iter().any(|f| f.ends_with("end_state.bin")));
    let mean_moment = |r: &breakage_driver::mill::run::MillRun, t0: f64, t1: f64| {
        let m: Vec<f64> = r
            .rows
            .iter()
            .filter(|x| x.time >= t0 && x.time <= t1)
            .map(|x| x.moment)
            .collect();
        m.iter().sum::<f64>() / m.len() as f64
    };
    let before = mean_moment(&a, 0.010, 0.012);
    assert!(before > 100.0, "{before}");

    let mut b = scene.clone();
    b.set("window.across", "5").unwrap();
    b.set("window.rows", "36").unwrap();
    b.set("run.end_time", "0.002").unwrap();
    b.set(
        "run.start_from",
        &format!("{:?}", dir.display().to_string()),
    )
    .unwrap();
    let r = run(&b, &vumat, &mut |_| {}).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let st = r.started.as_ref().expect("started from the saved state");
    assert!(st.file.ends_with("end_state.bin"), "{st:?}");
    let m = &st.report;
    assert_eq!(m.located + m.nearest, 4 * 5 * 36, "{m:?}");
    assert!(m.nearest < m.located / 20, "{m:?}");
    assert!((m.mass / m.saved_mass - 1.0).abs() < 0.05, "{m:?}");
    let omega = b.mill.speed / b.mill.radius;
    assert!(
        (r.rows[1].omega - omega).abs() < 1e-12 * omega,
        "{}",
        r.rows[1].omega
    );
    let after = mean_moment(&r, 0.0, 0.002);
    assert!(after > 0.5 * before, "{after} against {before}");
    // No shock at the start: the contact nodes took the saved penetrations, so the mapped
    // stress is held from the first step (nodes left on the surface let it push them in:
    // the bulk viscosity then took 11 % of the roller's work over these 2 ms, against
    // 0.14 %).
    assert!(
        r.energy.viscous < 0.01 * r.energy.roller_work,
        "viscous {} of roller work {}",
        r.energy.viscous,
        r.energy.roller_work
    );
    let s = summarize(&r).unwrap();
    account_closes(&r.energy, &s);
    assert!(report::text(&r, &s).contains("started from"));
    assert!(serde_json::to_string(&s).unwrap().contains("started_from"));

    let mut column = MillScene::builtin_default();
    let e = column
        .set(
            "run.start_from",
            &format!("{:?}", dir.display().to_string()),
        )
        .unwrap_err();
    assert!(e.contains("run.start_from") && e.contains("window"), "{e}");
    // A state that covers less than half of the window is refused: 2.5 mm from 1 mm's.
    let mut far = b.clone();
    far.set("mill.gap", "2.5e-3").unwrap();
    let e = run(&far, &vumat, &mut |_| {}).expect_err("too far");
    assert!(e.contains("covers only"), "{e}");
    let mut missing = b.clone();
    missing
        .set("run.start_from", "\"/nonexistent/run\"")
        .unwrap();
    let e = run(&missing, &vumat, &mut |_| {}).expect_err("no such state");
    assert!(e.contains("end_state.bin"), "{e}");
}

/// A run whose stderr is not a terminal (a script, a scheduler's log) says from its first
/// second on where it is, in lines (simulated time, steps, the time left), and where it
/// stopped.
#[test]
fn a_run_logged_to_a_file_prints_its_progress_lines() {
    let dir = out_dir("progress_lines");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args([
            "mill",
            "--set",
            "solver.element=reduced",
            "--set",
            "mesh.across=6",
            "--set",
            "mesh.along=48",
            "--set",
            "run.end_time=0.012",
            "--no-plots",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("breakage mill: t = "))
        .collect();
    let last = lines
        .last()
        .unwrap_or_else(|| panic!("no progress line in:\n{err}"));
    assert!(
        last.contains("of at most 12.0 ms (100.0 %)")
            && last.contains(" steps, ")
            && last.ends_with("elapsed (done)"),
        "{last}"
    );
}

/// The tests that take more than a few seconds (steady states, whole studies, every thread
/// count): `cargo test-fast` skips this module, the full suite runs it.
mod slow {
    use super::*;

    #[test]
    fn mill_command_writes_report_summary_and_pictures() {
        let dir = out_dir("mill_cmd");
        let stdout = breakage_ok(
            &[
                "mill",
                "--set",
                "mesh.across=3",
                "--set",
                "mesh.along=24",
                "--out",
            ],
            &dir,
        );
        assert!(stdout.contains("specific energy"), "{stdout}");
        for f in [
            "mill.csv",
            "summary.json",
            "report.txt",
            "scene.toml",
            "field_B.svg",
            "field_p.svg",
            "moment.svg",
            "energy.svg",
            "gsd.svg",
        ] {
            let p = dir.join(f);
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 100)
                    .unwrap_or(false),
                "{} missing or empty",
                p.display()
            );
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert!(json["specific_energy_kwh_per_t"].as_f64().unwrap() > 0.0);
        // The scene as run reads back to the same scene.
        let back = MillScene::from_toml(&std::fs::read_to_string(dir.join("scene.toml")).unwrap())
            .unwrap();
        assert_eq!(back.mesh.across, 3);
        // The CSV has one header and rows with as many fields.
        let csv = std::fs::read_to_string(dir.join("mill.csv")).unwrap();
        let n = csv.lines().next().unwrap().split(',').count();
        assert!(csv.lines().count() > 50);
        assert!(csv.lines().all(|l| l.split(',').count() == n));
    }

    /// The default scene feeds continuously: on a coarse mesh it reaches steady state, holds it
    /// over run.steady_mass and stops; the rows that passed were born again on top, every
    /// element that left is accounted for, the account closes with the kinetic energy the born
    /// feed brought in, and the steady figures follow from the steady stretch. (On 3 x 24 the
    /// run need not settle: measured, its moment drifted from 951 to 854 N m/m between 16 and
    /// 52 g/m passed and no 6 g/m stretch held within 5 % by 0.3 s; 4 x 32 settles at 52 g/m.)
    #[test]
    fn the_default_scene_feeds_continuously_to_steady_state() {
        let mut scene = MillScene::builtin_default();
        scene.set("mesh.across", "4").unwrap();
        scene.set("mesh.along", "32").unwrap();
        let r = run(&scene, &Vumat::builtin(), &mut |_| {}).unwrap();
        let s = summarize(&r).unwrap();
        assert!(r.ended.contains("steady state from"), "{}", r.ended);
        let cells = scene.rows() * scene.mesh.across;
        assert!(r.births > 10, "{} births", r.births);
        assert_eq!(
            r.elements.len(),
            cells + r.births as usize * scene.mesh.across
        );
        // More mass went through than the column held at the start.
        let column: f64 = r.elements[r.elements.len() - cells..]
            .iter()
            .map(|e| e.mass)
            .sum();
        let passed: f64 = r
            .elements
            .iter()
            .filter(|e| e.crossing.is_some())
            .map(|e| e.mass)
            .sum();
        assert!((passed - s.mass_passed_kg_per_m).abs() < 1e-12 * passed);
        assert!(s.feed_mass_kg_per_m > column);
        let e = &r.energy;
        assert!(e.kinetic_in > 0.0);
        assert!(
            s.balance_error < 1e-4,
            "balance {:.2e}: {e:?}",
            s.balance_error
        );
        let st = s.steady_state.steady.expect("steady");
        let [m0, m1] = st.mass_passed_kg_per_m;
        assert!((m1 - m0 - scene.run.steady_mass).abs() < 1e-9, "{st:?}");
        assert!(s.steady_state.spread <= scene.run.steady_tolerance);
        // No stretch starts before run.steady_after times the start-up column's mass passed.
        assert!(
            m0 >= scene.run.steady_after * r.initial_mass * (1.0 - 1e-9),
            "stretch from {m0} kg/m, column {} kg/m",
            r.initial_mass
        );
        let drift = s.steady_state.drift;
        assert!(
            drift.is_finite() && drift <= 2.0 * scene.run.steady_tolerance,
            "{drift}"
        );
        let p = s.steady_product.expect("steady product");
        // The stretch's B (from the time series of B over the passed mass) against the elements
        // that crossed the gap line in it, each with the B it left with: they differ by what
        // the material passed before the stretch still broke below the gap line during it.
        let [t0, t1] = st.time_s;
        let (mut m, mut mb) = (0.0, 0.0);
        for el in &r.elements {
            if let Some((t, _)) = el.crossing {
                if t >= t0 && t < t1 {
                    m += el.mass;
                    mb += el.mass * el.b;
                }
            }
        }
        // Measured: 5.994 against 6.000 g/m (a row is 0.6 g/m), B 0.815 against 0.820.
        assert!(
            (m - (m1 - m0)).abs() < 0.1 * (m1 - m0),
            "{m} kg/m crossed in the stretch"
        );
        assert!(
            (mb / m - p.product_b).abs() < 0.01,
            "{} vs {}",
            mb / m,
            p.product_b
        );
        let ds = scene.grading().unwrap().new_surface(p.product_b, 2650.0);
        assert!((p.new_surface_per_work_m2_per_j - ds / st.specific_energy_j_per_kg).abs() < 1e-12);
        assert!(p.product_b > 0.3 && p.product_b < 1.0, "{p:?}");
        assert!(report::text(&r, &s).contains("steady product: B"));
        // The banding measure: the first element column from the gap line up 3 mm (10 rows
        // measured: 16 of the feed's height, drawn out along the flow as the channel narrows).
        let bd = s.banding;
        assert!(bd.rows >= 5 && bd.rows <= 16, "{bd:?}");
        assert!(
            bd.eps_v_oscillation <= bd.eps_v_max_step && bd.eps_v_max_step < 1.0,
            "{bd:?}"
        );
        assert!(bd.b_mean_step.is_finite(), "{bd:?}");
        // The profiles across the channel: above the gap line an element of every column spans
        // the height (two where a row is slanted), in the channel between the symmetry line and
        // the roller; in the flake below it too.
        assert_eq!(s.profiles.len(), 4);
        for p in &s.profiles {
            let n = p.x_m.len();
            assert!(
                n >= scene.mesh.across && n <= 2 * scene.mesh.across,
                "{n} samples at y = {}",
                p.height_m
            );
            let y = p.height_m;
            let r0 = scene.mill.radius;
            let surface = 0.5 * scene.mill.gap + r0 - (r0 * r0 - y * y).sqrt();
            assert!(p.x_m.windows(2).all(|w| w[0] <= w[1]), "{p:?}");
            assert!(p.x_m[0] > 0.0 && p.x_m[n - 1] < surface, "{p:?}");
            assert!(p.b.iter().all(|&b| (0.0..1.0).contains(&b)), "{p:?}");
            assert!(p.plastic_shear.iter().all(|&g| g >= 0.0), "{p:?}");
            assert!(p.eps_v.iter().all(|e| e.abs() < 1.0), "{p:?}");
        }
        // Against the last field snapshot (the end state, from the nodes and the elements' B as
        // the B picture draws them): the elements whose nodes span each height carry the
        // profile's B values, no more and no fewer.
        let last = r.snapshots.last().expect("a snapshot at the end");
        assert_eq!(last.time, r.rows.last().unwrap().time);
        for p in &s.profiles {
            let y0 = p.height_m;
            let mut expected: Vec<f64> = last
                .connectivity
                .iter()
                .enumerate()
                .filter(|(_, c)| {
                    let ys = c.map(|n| last.x[n][1]);
                    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    lo <= y0 && y0 < hi
                })
                .map(|(e, _)| last.b[e])
                .collect();
            let mut got = p.b.clone();
            expected.sort_by(f64::total_cmp);
            got.sort_by(f64::total_cmp);
            assert_eq!(got, expected, "y = {y0}");
        }
    }

    /// `breakage sensitivity` on the coarse window for one parameter, forward without the h/2
    /// check (the base and one run): the table, CSV, JSON and chart are written, each figure's
    /// entry has an elasticity and an error; the same study exported, run by its local runner
    /// and collected gives the same CSV; bad input is named before anything runs.
    #[test]
    fn the_sensitivity_study_runs_exports_and_collects() {
        let dir = out_dir("sensitivity_cmd");
        // The coarse window (`coarse_window`'s mesh, to steady state).
        const WINDOW: [&str; 7] = [
            "--set",
            "mill.frame=window",
            "--set",
            "window.across=4",
            "--set",
            "window.rows=30",
            "--no-plots",
        ];
        let args = [
            &["sensitivity", "--params", "friction", "--no-check"][..],
            &WINDOW[..],
        ]
        .concat();
        let stdout = breakage_ok(&[&args[..], &["--out"]].concat(), &dir);
        assert!(stdout.contains("moves most with: friction"), "{stdout}");
        for f in [
            "sensitivity.json",
            "sensitivity.csv",
            "sensitivity.md",
            "sensitivity.svg",
            "000/summary.json",
            "001/summary.json",
        ] {
            assert!(dir.join(f).exists(), "{f}");
        }
        let table = std::fs::read_to_string(dir.join("sensitivity.csv")).unwrap();
        assert_eq!(table.lines().count(), 9, "{table}");
        // The moment rises with the roller's friction (it grips more material), measurably.
        let moment = table
            .lines()
            .find(|l| l.contains(",moment,"))
            .unwrap()
            .split(',')
            .collect::<Vec<_>>();
        let (e, se): (f64, f64) = (moment[4].parse().unwrap(), moment[5].parse().unwrap());
        assert!(e > 0.1 && se > 0.0 && se < 0.5 * e, "{moment:?}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("sensitivity.json")).unwrap())
                .unwrap();
        assert_eq!(json["entries"].as_array().unwrap().len(), 8);
        assert_eq!(json["plan"]["cases"].as_array().unwrap().len(), 2);

        let exp = out_dir("sensitivity_export");
        breakage_ok(&[&args[..], &["--export"]].concat(), &exp);
        let out = Command::new("sh")
            .arg(exp.join("run_local.sh"))
            .env("BREAKAGE", env!("CARGO_BIN_EXE_breakage"))
            .env("JOBS", "2")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        let stdout = breakage_ok(&["sensitivity", "--collect"], &exp);
        assert!(stdout.contains("2 of 2 runs"), "{stdout}");
        let collected = std::fs::read_to_string(exp.join("sensitivity.csv")).unwrap();
        assert_eq!(collected, table);

        // A calibration of the friction alone, 0.3 with a standard error of 10 %: each figure's
        // band is |elasticity| x 0.1; with twice the error, twice the band.
        for (se, factor) in [(0.03, 0.1), (0.06, 0.2)] {
            let fit = exp.join(format!("fit_{se}.json"));
            std::fs::write(
                &fit,
                format!(
                    r#"{{"free": ["friction"], "parameters": {{"friction": {{"value": 0.3, "std_error": {se}}}}}, "correlation": [[1.0]]}}"#
                ),
            )
            .unwrap();
            let stdout = breakage_ok(
                &["sensitivity", "--fit", fit.to_str().unwrap(), "--collect"],
                &exp,
            );
            assert!(stdout.contains("The calibration's band"), "{stdout}");
            let json: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(exp.join("sensitivity.json")).unwrap(),
            )
            .unwrap();
            let band = json["calibration"]["bands"]
                .as_array()
                .unwrap()
                .iter()
                .find(|b| b[0] == "moment")
                .unwrap()[1]["Ok"]
                .as_f64()
                .unwrap();
            assert!((band - factor * e.abs()).abs() < 1e-6 * band, "{band} {e}");

            // The budget of the study's base run: each band moves with its input.
            for mesh in [0.04, 0.08] {
                let bands = exp.join("bands.toml");
                std::fs::write(
                    &bands,
                    format!(
                        "[mesh]\nsource = \"a test\"\nscene = {{ \"mill.frame\" = \"window\", \"window.across\" = 4 }}\n[mesh.figures]\nmoment = {mesh}\n\
                         [mass_scaling]\nsource = \"the same\"\nscene = {{ \"window.across\" = 4 }}\n[mass_scaling.figures]\nmoment = {}\n",
                        2.0 * mesh
                    ),
                )
                .unwrap();
                let out = exp.join(format!("budget_{se}_{mesh}"));
                let stdout = breakage_ok(
                    &[
                        "budget",
                        exp.join("000").to_str().unwrap(),
                        "--bands",
                        bands.to_str().unwrap(),
                        "--sensitivity",
                        exp.to_str().unwrap(),
                        "--out",
                    ],
                    &out,
                );
                assert!(stdout.contains("mesh: a test"), "{stdout}");
                let b: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(out.join("budget.json")).unwrap(),
                )
                .unwrap();
                let line = b["lines"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|l| l["figure"] == "moment")
                    .unwrap()
                    .clone();
                assert_eq!(line["mesh"].as_f64(), Some(mesh));
                assert_eq!(line["mass_scaling"].as_f64(), Some(2.0 * mesh));
                assert!((line["calibration"].as_f64().unwrap() - band).abs() < 1e-12);
                let sampling = line["sampling"].as_f64().unwrap();
                let combined = (5.0 * mesh * mesh + band * band + sampling * sampling).sqrt();
                assert!((line["combined"].as_f64().unwrap() - combined).abs() < 1e-12);
            }
        }
        // A run whose scene names the bands and the study gives the budget in its own report,
        // summary.json and budget.md.
        let own = out_dir("budget_own");
        let quoted = |p: &std::path::Path| format!("\"{}\"", p.display());
        let (bands, study) = (
            format!("run.bands={}", quoted(&exp.join("bands.toml"))),
            format!("run.calibration={}", quoted(&exp)),
        );
        breakage_ok(
            &[
                &["mill"][..],
                &WINDOW[..],
                &["--set", &bands, "--set", &study, "--out"],
            ]
            .concat(),
            &own,
        );
        let report = std::fs::read_to_string(own.join("report.txt")).unwrap();
        assert!(report.contains("error budget"), "{report}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(own.join("summary.json")).unwrap())
                .unwrap();
        let m = s["budget"]["lines"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["figure"] == "moment")
            .unwrap()
            .clone();
        assert_eq!(m["mesh"].as_f64(), Some(0.08), "{m}");
        assert!(m["calibration"].as_f64().unwrap() > 0.0, "{m}");
        assert!(own.join("budget.md").exists());

        // The sampling error is the run's: twice the standard error in its summary, twice the
        // budget's.
        let summary = exp.join("000").join("summary.json");
        let text = std::fs::read_to_string(&summary).unwrap();
        let budget_of = |dir: &str| -> f64 {
            let out = exp.join(dir);
            breakage_ok(
                &["budget", exp.join("000").to_str().unwrap(), "--out"],
                &out,
            );
            let b: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("budget.json")).unwrap())
                    .unwrap();
            b["lines"]
                .as_array()
                .unwrap()
                .iter()
                .find(|l| l["figure"] == "moment")
                .unwrap()["sampling"]
                .as_f64()
                .unwrap()
        };
        let once = budget_of("budget_sampling_1");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for e in v["sampling_error"].as_array_mut().unwrap() {
            let se = e["standard_error"].as_f64().unwrap();
            e["standard_error"] = serde_json::json!(2.0 * se);
        }
        std::fs::write(&summary, serde_json::to_string(&v).unwrap()).unwrap();
        let twice = budget_of("budget_sampling_2");
        assert!((twice / once - 2.0).abs() < 1e-12, "{once} {twice}");

        let no_covariance = dir.join("fit_without_covariance.json");
        std::fs::write(
            &no_covariance,
            r#"{"free": ["K"], "parameters": {"K": {"value": 3e8, "std_error": 1e6}}}"#,
        )
        .unwrap();
        let no_covariance = no_covariance.to_str().unwrap();
        for (bad, expect) in [
            (
                &["--params", "K", "--fit", no_covariance][..],
                "no correlation matrix",
            ),
            (&["--params", "friction", "--step", "0"][..], "--step 0"),
            (&["--params", "mill.nonsense"][..], "mill.nonsense"),
            (&["--params", "friction,friction"][..], "twice"),
        ] {
            let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
                .arg("sensitivity")
                .args(bad)
                .args(["--out", dir.join("bad").to_str().unwrap()])
                .output()
                .unwrap();
            assert!(!out.status.success(), "{bad:?}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains(expect), "{bad:?}: {err}");
            assert!(!dir.join("bad").exists(), "{bad:?} ran");
        }
    }
}
