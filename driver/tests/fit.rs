//! Calibration (`breakage fit`) on synthetic data made by the material itself with noise:
//! the parameters come back within their reported standard errors, unidentifiable cases are
//! flagged, a foreign UMAT's PROPS are fitted, and bad data is refused with its place.

mod common;

use breakage_driver::fit::{fit, parse_csv, Fit, Kind, TestData};
use breakage_driver::point::material::Umat;
use breakage_driver::point::scene::Scene;
use common::c_library;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Gaussian noise from a seeded xorshift (Box-Muller).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

fn grid(n: usize, end: f64) -> Vec<f64> {
    (1..=n).map(|k| end * k as f64 / n as f64).collect()
}

/// Writes each test's CSV as the material with PROPS `props` gives it, with Gaussian noise
/// of `noise` times each column's largest value; returns the `[[test]]` tables.
fn synthesize(
    scene: &Scene,
    umat: &Umat,
    props: &[f64],
    tests: &[(Kind, Vec<f64>)],
    noise: f64,
    seed: u64,
    d: &Path,
) -> String {
    let mut rng = Noise(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let template = Fit::new(
        "synthetic".into(),
        scene.clone(),
        vec![],
        tests
            .iter()
            .map(|(kind, x)| TestData {
                name: String::new(),
                kind: *kind,
                x: x.clone(),
                y: kind.columns()[1..]
                    .iter()
                    .map(|c| (c.to_string(), vec![0.0; x.len()]))
                    .collect(),
                weight: 1.0,
                increments: 4,
                gsd_sizes: Vec::new(),
            })
            .collect(),
    )
    .unwrap();
    let sim = template.simulate(umat, props).unwrap();
    let mut config = String::new();
    for (k, ((kind, x), cols)) in tests.iter().zip(&sim).enumerate() {
        let names = kind.columns();
        let mut csv = format!(
            "# synthetic: the model with PROPS {props:?}, noise {noise}, seed {seed}\n{}\n",
            names.join(",")
        );
        let scales: Vec<f64> = cols
            .iter()
            .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
            .collect();
        for i in 0..x.len() {
            let _ = write!(csv, "{:e}", x[i]);
            for (c, col) in cols.iter().enumerate() {
                let _ = write!(csv, ",{:e}", col[i] + noise * scales[c] * rng.gauss());
            }
            csv.push('\n');
        }
        let file = format!("test{k}.csv");
        std::fs::write(d.join(&file), csv).unwrap();
        let (kname, extra) = match kind {
            Kind::Isotropic => ("isotropic", String::new()),
            Kind::Oedometric => ("oedometric", String::new()),
            Kind::DrainedTriaxial(pc) => ("drained_triaxial", format!("cell_pressure = {pc:e}\n")),
        };
        let _ = write!(
            config,
            "[[test]]\nfile = \"{file}\"\nkind = \"{kname}\"\n{extra}\n"
        );
    }
    config
}

const MATERIAL: &str =
    "[material]\nK = 3.0e8\nG = 2.0e8\nEc = 3.0e5\nM = 1.3\nomega = 70.0\ntheta = 0.871\n";

#[test]
fn synthetic_data_gives_the_parameters_back_within_their_standard_errors() {
    let umat = Umat::builtin();
    let scene = Scene::from_toml(&format!(
        "{MATERIAL}[[stage]]\npreset = \"isotropic\"\nvolumetric_strain = 0.01\nincrements = 1\n"
    ))
    .unwrap();
    let truth = scene.props.clone();
    let tests = vec![
        (Kind::Oedometric, grid(30, 0.2)),
        (Kind::DrainedTriaxial(2.0e6), grid(30, 0.15)),
    ];
    let params = "[[parameter]]\nname = \"K\"\nstart = 2.0e8\nlower = 1e7\nupper = 1e10\n\
                  [[parameter]]\nname = \"G\"\nstart = 3.0e8\nlower = 1e7\nupper = 1e10\n\
                  [[parameter]]\nname = \"Ec\"\nstart = 2.0e5\nlower = 1e3\nupper = 1e8\n\
                  [[parameter]]\nname = \"M\"\nstart = 1.1\nlower = 0.5\nupper = 2.5\n";
    let mut worst: f64 = 0.0;
    for seed in 1..=4 {
        let d = dir(&format!("fit_synthetic_{seed}"));
        let tests_toml = synthesize(&scene, &umat, &truth, &tests, 0.005, seed, &d);
        let config = format!("title = \"synthetic {seed}\"\n{MATERIAL}{params}{tests_toml}");
        let f = Fit::from_toml(&config, &d).unwrap();
        let r = fit(&f, &umat, &|_| {}).unwrap();
        assert!(r.warnings.is_empty(), "seed {seed}: {:?}", r.warnings);
        for (k, p) in f.free.iter().enumerate() {
            let t = truth[p.index];
            let z = (r.values[k] - t) / r.std_errors[k];
            worst = worst.max(z.abs());
            // Within three standard errors, and the errors small: the data identify them.
            assert!(
                z.abs() < 3.0,
                "seed {seed}: {} = {} vs {t}, std error {}",
                p.name,
                r.values[k],
                r.std_errors[k]
            );
            assert!(
                r.std_errors[k] < 0.05 * t,
                "seed {seed}: {} std error {}",
                p.name,
                r.std_errors[k]
            );
        }
        // The scaled residuals are the noise's size.
        assert!(r.rms > 0.002 && r.rms < 0.01, "rms {}", r.rms);
        if seed == 1 {
            let (text, files) = breakage_driver::fit::write(&d.join("out"), &f, &r).unwrap();
            assert!(
                text.contains("correlation matrix")
                    && text.contains("*USER MATERIAL, CONSTANTS=6, UNSYMM"),
                "{text}"
            );
            assert!(
                files.iter().any(|p| p.ends_with("fit_test1_q_Pa.svg")),
                "{files:?}"
            );
            // The fitted scene runs as a point scene.
            Scene::from_toml(&std::fs::read_to_string(d.join("out/fitted.toml")).unwrap()).unwrap();
        }
    }
    eprintln!("worst |fit - truth| / std error over 4 seeds and 4 parameters: {worst:.2}");
}

/// Fits the `[[parameter]]` tables `params` of the built-in sand to a synthetic isotropic
/// test (noise 0.3 %, `seed`) in directory `name`.
fn fit_isotropic(name: &str, params: &str, seed: u64) -> breakage_driver::fit::Fitted {
    let umat = Umat::builtin();
    let scene = Scene::from_toml(&format!(
        "{MATERIAL}[[stage]]\npreset = \"isotropic\"\nvolumetric_strain = 0.01\nincrements = 1\n"
    ))
    .unwrap();
    let d = dir(name);
    let test = [(Kind::Isotropic, grid(25, 0.15))];
    let tests_toml = synthesize(&scene, &umat, &scene.props, &test, 0.003, seed, &d);
    let f = Fit::from_toml(&format!("{MATERIAL}{params}{tests_toml}"), &d).unwrap();
    fit(&f, &umat, &|_| {}).unwrap()
}

#[test]
fn what_the_data_cannot_identify_is_flagged() {
    // Isotropic compression says nothing of M (no shear).
    let r = fit_isotropic(
        "fit_isotropic_only",
        "[[parameter]]\nname = \"K\"\nlower = 1e7\nupper = 1e10\nstart = 2.5e8\n\
         [[parameter]]\nname = \"M\"\nlower = 0.5\nupper = 2.5\nstart = 1.1\n",
        7,
    );
    let flagged = |p: &str| r.warnings.iter().any(|w| w.starts_with(p));
    assert!(flagged("M:") && !flagged("K:"), "{:?}", r.warnings);
    // K alone is well identified even so.
    assert!(
        (r.values[0] - 3.0e8).abs() < 0.05 * 3.0e8,
        "{}",
        r.values[0]
    );
    // With Ec and theta both free, an isotropic test shows them only through the crushing
    // pressure p_cr = sqrt(2 K Ec / theta) and the plateau's shape.
    let r = fit_isotropic(
        "fit_isotropic_ec_theta",
        "[[parameter]]\nname = \"Ec\"\nlower = 1e3\nupper = 1e8\nstart = 2.0e5\n\
         [[parameter]]\nname = \"theta\"\nlower = 0.5\nupper = 0.99\nstart = 0.8\n",
        9,
    );
    // Measured: +0.978.
    assert!(r.correlation[0][1] > 0.95, "{:?}", r.correlation);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.starts_with("Ec and theta are correlated")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn a_foreign_umats_props_are_fitted() {
    // The driver tests' linear-elastic C UMAT (PROPS: E, nu).
    let lib = c_library("tests/c/linear_umat.c", "fit_linear_umat", &["-lm"]);
    let umat = Umat::load(&lib, "umat_").unwrap();
    let material = "[material]\nprops = [5.0e7, 0.3]\nnstatv = 1\nname = \"LINEAR\"\n";
    let scene = Scene::from_toml(&format!(
        "{material}[[stage]]\npreset = \"isotropic\"\nvolumetric_strain = 0.01\nincrements = 1\n"
    ))
    .unwrap();
    let d = dir("fit_foreign");
    let tests = vec![
        (Kind::Oedometric, grid(20, 0.02)),
        (Kind::DrainedTriaxial(1e5), grid(20, 0.02)),
    ];
    let tests_toml = synthesize(&scene, &umat, &[5.0e7, 0.3], &tests, 0.002, 3, &d);
    let config = format!(
        "{material}[[parameter]]\nindex = 1\nstart = 2.0e7\nlower = 1e5\nupper = 1e10\n\
         [[parameter]]\nindex = 2\nstart = 0.2\nlower = 0.0\nupper = 0.49\n{tests_toml}"
    );
    let f = Fit::from_toml(&config, &d).unwrap();
    assert_eq!(f.free[0].name, "PROPS(1)");
    // A breakage parameter's name means nothing for this material's PROPS.
    let by_name = config.replacen("index = 1", "name = \"K\"", 1);
    let e = Fit::from_toml(&by_name, &d).unwrap_err();
    assert!(e.contains("not the breakage model's"), "{e}");
    let r = fit(&f, &umat, &|_| {}).unwrap();
    for (k, t) in [5.0e7, 0.3].iter().enumerate() {
        assert!(
            ((r.values[k] - t) / r.std_errors[k]).abs() < 3.0,
            "{:?} {:?}",
            r.values,
            r.std_errors
        );
    }
}

#[test]
fn bad_data_is_refused_with_file_line_and_column() {
    let cases: [(&str, &str); 8] = [
        (
            "axial_strain,axial_stress_Pa\n0.01,1e6\n0.02,NaN\n",
            "3: column 2 (axial_stress_Pa): NaN is not finite",
        ),
        (
            "axial_strain,axial_stress_Pa\n0.01,1e6\n0.02,abc\n",
            "3: column 2 (axial_stress_Pa): \"abc\" is not a number",
        ),
        (
            "axial_strain,axial_stress_Pa\n0.02,1e6\n0.01,2e6\n",
            "3: column 1 (axial_strain): 0.01 after 0.02",
        ),
        (
            "axial_strain,stress\n0.01,1e6\n0.02,2e6\n",
            "1: no column \"axial_stress_Pa\"",
        ),
        (
            "axial_strain,axial_stress_Pa\n1,1e6\n2,2e6\n",
            "3: column 1 (axial_strain): 2 is not a strain as a fraction",
        ),
        (
            "axial_strain,axial_stress_Pa\n0.01,1.5\n0.02,2.5\n",
            "1: column 2 (axial_stress_Pa): the largest value is 2.5: stresses are in Pa",
        ),
        (
            "axial_strain,axial_stress_Pa\n0.01,0\n0.02,0\n",
            "1: column 2 (axial_stress_Pa) is zero throughout",
        ),
        (
            "axial_strain,axial_stress_Pa\n0.01\n0.02,2e6\n",
            "2: column 2 (axial_stress_Pa) is missing",
        ),
    ];
    for (csv, want) in cases {
        let e = parse_csv(csv, Kind::Oedometric).unwrap_err();
        assert!(e.starts_with(want), "{e}\nwanted: {want}");
    }
    // Through a calibration file, the file is named.
    let d = dir("fit_bad");
    std::fs::write(d.join("t.csv"), cases[0].0).unwrap();
    let config = format!("{MATERIAL}[[parameter]]\nname = \"K\"\nlower = 1e7\nupper = 1e10\n[[test]]\nfile = \"t.csv\"\nkind = \"oedometric\"\n");
    let e = Fit::from_toml(&config, &d).unwrap_err();
    assert!(e.contains("t.csv:3: column 2"), "{e}");
    // An unknown kind, a start outside the bounds, a name that is no parameter.
    for (bad, want) in [
        ("kind = \"shear\"", "kind = \"shear\""),
        ("kind = \"drained_triaxial\"", "needs cell_pressure"),
    ] {
        let c = config.replace("kind = \"oedometric\"", bad);
        let e = Fit::from_toml(&c, &d).unwrap_err();
        assert!(e.contains(want), "{e}");
    }
    let c = config.replace("lower = 1e7", "lower = 1e9");
    assert!(Fit::from_toml(&c, &d)
        .unwrap_err()
        .contains("must lie strictly between"));
    let c = config.replace("name = \"K\"", "name = \"E\"");
    assert!(Fit::from_toml(&c, &d)
        .unwrap_err()
        .contains("not a breakage parameter"));
}

#[test]
fn the_example_calibration_runs_through_the_command() {
    let out = dir("fit_example");
    let cfg =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/fit/quartz_sand_synthetic.toml");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_breakage"))
        .arg("fit")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(!text.contains("WARNING"), "{text}");
    // Its data were made with K = 3e8, G = 2e8, Ec = 3e5, M = 1.3: each within three
    // standard errors of the fitted value.
    for (name, truth) in [("K", 3.0e8), ("G", 2.0e8), ("Ec", 3.0e5), ("M", 1.3)] {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("{text}"));
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|s| s.parse().unwrap())
            .collect();
        assert!(((v[0] - truth) / v[1]).abs() < 3.0, "{line}");
    }
    for f in [
        "fit.txt",
        "props.inp",
        "fitted.toml",
        "fit_oedometric_axial_stress_Pa.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // `props.inp` read as ABAQUS reads a `*USER MATERIAL` block: the fitted PROPS, bit for bit
    // those of `fitted.toml`, with UNSYMM (the tangent is not symmetric) and `*DEPVAR`.
    let inp = read_user_material(&std::fs::read_to_string(out.join("props.inp")).unwrap());
    let fitted =
        Scene::from_toml(&std::fs::read_to_string(out.join("fitted.toml")).unwrap()).unwrap();
    assert_eq!(inp.props, fitted.props, "{inp:?}");
    assert!(inp.unsymm, "{inp:?}");
    assert_eq!(inp.depvar, Some(fitted.nstatv), "{inp:?}");
}

/// A `*USER MATERIAL` block as ABAQUS's input reader takes it.
#[derive(Debug)]
struct UserMaterial {
    props: Vec<f64>,
    unsymm: bool,
    depvar: Option<usize>,
}

/// Reads the keyword lines `*USER MATERIAL` and `*DEPVAR` of an input deck by ABAQUS's rules:
/// `**` starts a comment line, a keyword line starts with `*`, keywords and parameters are
/// comma separated and neither case nor blanks count, a parameter's value follows `=`; the
/// data lines follow their keyword, comma separated, at most eight values a line for
/// `*USER MATERIAL`, as many lines as CONSTANTS asks; a real may carry a Fortran `D`
/// exponent. Panics on anything ABAQUS would refuse.
fn read_user_material(deck: &str) -> UserMaterial {
    let mut lines = deck
        .lines()
        .filter(|l| !l.starts_with("**") && !l.trim().is_empty());
    let (mut props, mut unsymm, mut depvar, mut constants) = (Vec::new(), false, None, None);
    while let Some(line) = lines.next() {
        assert!(
            line.starts_with('*'),
            "a data line without its keyword: {line:?}"
        );
        let words: Vec<String> = line[1..]
            .split(',')
            .map(|w| w.split_whitespace().collect::<String>().to_uppercase())
            .collect();
        match words[0].as_str() {
            "USERMATERIAL" => {
                for p in &words[1..] {
                    match p.split_once('=') {
                        Some(("CONSTANTS", n)) => constants = Some(n.parse::<usize>().unwrap()),
                        Some(("TYPE", t)) => assert_eq!(t, "MECHANICAL", "{line}"),
                        None if p == "UNSYMM" => unsymm = true,
                        _ => panic!("*USER MATERIAL: parameter not recognised: {p}"),
                    }
                }
                let n = constants.expect("*USER MATERIAL needs CONSTANTS");
                while props.len() < n {
                    let data = lines.next().expect("fewer constants than CONSTANTS");
                    let values: Vec<&str> = data.split(',').map(str::trim).collect();
                    assert!(values.len() <= 8, "over eight values on a line: {data}");
                    props.extend(values.iter().map(|v| {
                        v.replace(['d', 'D'], "e")
                            .parse::<f64>()
                            .unwrap_or_else(|e| panic!("{v:?}: {e}"))
                    }));
                }
                assert_eq!(props.len(), n, "more constants than CONSTANTS");
            }
            "DEPVAR" => {
                let data = lines.next().expect("*DEPVAR without its data line");
                depvar = Some(data.split(',').next().unwrap().trim().parse().unwrap());
            }
            k => panic!("an unexpected keyword in props.inp: {k}"),
        }
    }
    UserMaterial {
        props,
        unsymm,
        depvar,
    }
}

#[test]
fn props_inp_splits_its_lines_and_marks_only_the_breakage_tangent_unsymmetric() {
    // Ten PROPS (a non-local material) take two data lines, eight and two.
    let nonlocal = Scene::from_toml(
        "[material]\nprops = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871, 0.0, 8.4e-4, 1.0, 1.0]\n\
         nstatv = 10\n[[stage]]\npreset = \"oedometric\"\naxial_strain = 0.1\nincrements = 10\n",
    )
    .unwrap();
    let text = breakage_driver::fit::user_material(&nonlocal, &nonlocal.props);
    let inp = read_user_material(&text);
    assert_eq!(inp.props, nonlocal.props, "{text}");
    assert!(inp.unsymm && inp.depvar == Some(10), "{text}");
    let data = text
        .lines()
        .skip_while(|l| !l.starts_with("*USER MATERIAL"))
        .skip(1)
        .take_while(|l| !l.starts_with("*DEPVAR"))
        .filter(|l| !l.starts_with("**"));
    assert_eq!(
        data.map(|l| l.split(',').count()).collect::<Vec<_>>(),
        [8, 2],
        "{text}"
    );
    // A foreign UMAT's PROPS: no claim about its tangent, no *DEPVAR.
    let foreign = Scene::from_toml(
        "[material]\nprops = [2.0e11, 0.3, 2.5e8]\nnstatv = 4\n\
         [[stage]]\npreset = \"oedometric\"\naxial_strain = 0.01\nincrements = 10\n",
    )
    .unwrap();
    let inp = read_user_material(&breakage_driver::fit::user_material(
        &foreign,
        &foreign.props,
    ));
    assert!(
        !inp.unsymm && inp.depvar.is_none() && inp.props == foreign.props,
        "{inp:?}"
    );
}

#[test]
fn a_gsd_measured_after_a_test_is_fitted_through_b() {
    let umat = Umat::builtin();
    let gsd = "[gsd]\nsieve_sizes = [0.6e-3, 1.18e-3]\npassing = [0.0, 1.0]\nd_min = 1.0e-6\nd_max = 1.18e-3\nfractal_dimension = 3.0\n";
    let material =
        format!("[material]\nK = 3.0e8\nG = 2.0e8\nEc = 3.0e5\nM = 1.3\nomega = 70.0\n{gsd}");
    let scene = Scene::from_toml(&format!(
        "{material}[[stage]]\npreset = \"oedometric\"\naxial_strain = 0.15\nincrements = 150\n"
    ))
    .unwrap();
    // The GSD after the oedometric test to 15 %, from the model's own B there.
    let (rows, _) =
        breakage_driver::point::run::run(&scene, &umat, &Default::default(), |_, _| {}).unwrap();
    let b = rows.last().unwrap().statev[0];
    let g = &scene.gsd.as_ref().unwrap().grading;
    let d = dir("fit_gsd");
    let tests_toml = synthesize(
        &scene,
        &umat,
        &scene.props,
        &[(Kind::Oedometric, grid(30, 0.15))],
        0.005,
        5,
        &d,
    );
    let mut csv = String::from("size_m,passing\n");
    for k in 0..12 {
        let s = 2e-6 * (1.15e-3f64 / 2e-6).powf(k as f64 / 11.0);
        csv += &format!("{s:e},{:e}\n", g.passing(s, b));
    }
    std::fs::write(d.join("gsd_after.csv"), csv).unwrap();
    let tests_toml = tests_toml.replace(
        "kind = \"oedometric\"",
        "kind = \"oedometric\"\ngsd_file = \"gsd_after.csv\"",
    );
    let config = format!(
        "{material}[[parameter]]\nname = \"K\"\nlower = 1e7\nupper = 1e10\nstart = 2.0e8\n\
         [[parameter]]\nname = \"Ec\"\nlower = 1e3\nupper = 1e8\nstart = 5.0e5\n{tests_toml}"
    );
    let f = Fit::from_toml(&config, &d).unwrap();
    assert_eq!(f.tests[0].y.last().unwrap().0, "gsd_passing");
    let r = fit(&f, &umat, &|_| {}).unwrap();
    assert_eq!(r.points, 30 + 12);
    for (k, t) in [3.0e8, 3.0e5].iter().enumerate() {
        assert!(
            ((r.values[k] - t) / r.std_errors[k]).abs() < 3.0,
            "{:?} {:?}",
            r.values,
            r.std_errors
        );
    }
    // The model's GSD at the optimum is the measured one.
    let (model, data) = (r.model[0].last().unwrap(), &f.tests[0].y.last().unwrap().1);
    assert!(
        model.iter().zip(data).all(|(m, d)| (m - d).abs() < 0.01),
        "{model:?} {data:?}"
    );
    let (_, files) = breakage_driver::fit::write(&d.join("out"), &f, &r).unwrap();
    assert!(
        files.iter().any(|p| p.ends_with("fit_test0_gsd.svg")),
        "{files:?}"
    );
    // Bad GSDs.
    for (csv, want) in [
        (
            "size_m,passing\n1e-4,0.5\n2e-4,0.4\n",
            "3: column 2 (passing): 0.4 after 0.5",
        ),
        (
            "size_m,passing\n100,0.5\n",
            "2: column 1 (size_m): 100 is not a size in m",
        ),
        (
            "size_m,passing\n1e-4,50\n",
            "2: column 2 (passing): 50 is not a fraction",
        ),
        ("size,passing\n1e-4,0.5\n", "1: no column \"size_m\""),
    ] {
        let e = breakage_driver::fit::parse_gsd_csv(csv).unwrap_err();
        assert!(e.starts_with(want), "{e}");
    }
    // A GSD without the [gsd] section is refused.
    let e = Fit::from_toml(&config.replace(gsd, "theta = 0.871\n"), &d).unwrap_err();
    assert!(e.contains("gsd_file needs the [gsd] section"), "{e}");
}

/// The calibration's band on the point driver, where runs are cheap: the example
/// calibration fitted, its summary.json read back as a `Calibration`, and the band of two
/// point figures (the oedometric test's last axial stress and the triaxial test's last q)
/// linearised from central-difference elasticities against sampled over 400 parameter sets
/// drawn from the fit's covariance: they agree within 10 %. Doubling the standard errors
/// doubles both.
#[test]
fn the_linearised_and_sampled_calibration_bands_agree_on_the_point_driver() {
    use breakage_driver::calibration::Calibration;
    let umat = Umat::builtin();
    let f = Fit::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/fit/quartz_sand_synthetic.toml"),
    )
    .unwrap();
    let r = fit(&f, &umat, &|_| {}).unwrap();
    let d = dir("calibration_band");
    breakage_driver::fit::write(&d, &f, &r).unwrap();
    let cal = Calibration::read(&d.join("summary.json")).unwrap();
    assert_eq!(cal.names, ["K", "G", "Ec", "M"]);
    assert_eq!(cal.values, r.values);
    // The two figures at a parameter set (the free parameters' values).
    let figures = |values: &[f64]| -> [f64; 2] {
        let sim = f.simulate(&umat, &f.props(values)).unwrap();
        [*sim[0][0].last().unwrap(), *sim[1][0].last().unwrap()]
    };
    let base = figures(&cal.values);
    // Central differences of ln(figure) against ln(parameter), h = 1e-3.
    let elasticities: Vec<[f64; 2]> = (0..cal.names.len())
        .map(|k| {
            let at = |s: f64| {
                let mut v = cal.values.clone();
                v[k] *= 1.0 + s;
                figures(&v)
            };
            let (up, down) = (at(1e-3), at(-1e-3));
            let dx = (1.001f64 / 0.999).ln();
            [0, 1].map(|i| (up[i] / down[i]).ln() / dx)
        })
        .collect();
    let draws = cal.draw(400, 17).unwrap();
    let sampled: Vec<[f64; 2]> = draws.iter().map(|v| figures(v)).collect();
    // Figure i's linearised band with calibration c.
    let band = |c: &Calibration, i: usize| {
        c.band(|p| {
            c.names
                .iter()
                .position(|n| n == p)
                .map(|k| elasticities[k][i])
        })
        .unwrap()
    };
    for i in 0..2 {
        let lin = band(&cal, i);
        let logs: Vec<f64> = sampled.iter().map(|s| (s[i] / base[i]).ln()).collect();
        let m = logs.iter().sum::<f64>() / logs.len() as f64;
        let sd =
            (logs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (logs.len() - 1) as f64).sqrt();
        assert!(lin > 1e-4, "figure {i}: band {lin}");
        assert!(
            (lin / sd - 1.0).abs() < 0.1,
            "figure {i}: linearised {lin} against sampled {sd}"
        );
        // Twice the standard errors: twice the band.
        let mut wide = cal.clone();
        wide.std_errors.iter_mut().for_each(|s| *s *= 2.0);
        assert!((band(&wide, i) / lin - 2.0).abs() < 1e-12);
    }
}
