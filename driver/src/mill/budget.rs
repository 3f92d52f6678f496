//! One error budget per steady figure, from a run's own files: its value and the standard
//! error of the steady stretch's mean (the run's `summary.json`), the mesh's and the mass
//! scaling's bands (a bands file, which names the discretisation it was measured for) and
//! the calibration's band (a sensitivity study with a fit, `sensitivity.json`). The bands
//! are taken as independent and combined by the root of their sum of squares; their plain
//! sum, the bound if they were not, is given beside it.

use super::figures::Figure;
use super::sampling::MeanError;
use super::scene::MillScene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A band measured by a study: where it comes from, the discretisation it was measured for,
/// and each figure's relative band (by [`Figure::key`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    /// The study it comes from (a page and a command, a date).
    pub source: String,
    /// The scene keys, and their values, of the runs it holds for: a run whose scene has
    /// other values at these keys gets no band from it.
    #[serde(default)]
    pub scene: BTreeMap<String, toml::Value>,
    /// Each figure's relative band (a fraction).
    pub figures: BTreeMap<String, f64>,
}

/// A bands file: the mesh's and the mass scaling's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bands {
    /// The mesh's band (a refinement study).
    pub mesh: Option<Band>,
    /// The mass scaling's band (the figures against a smaller factor).
    pub mass_scaling: Option<Band>,
}

impl Bands {
    /// Reads a bands file (TOML), checked: every figure known, every band finite and >= 0.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let b: Bands = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        for (name, band) in [("mesh", &b.mesh), ("mass_scaling", &b.mass_scaling)] {
            let Some(band) = band else { continue };
            for (k, &v) in &band.figures {
                if Figure::from_key(k).is_none() {
                    return Err(format!(
                        "{}: [{name}.figures] {k}: not a steady figure (one of {})",
                        path.display(),
                        Figure::ALL.map(|f| f.key()).join(", ")
                    ));
                }
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!(
                        "{}: [{name}.figures] {k} = {v} must be a relative band >= 0",
                        path.display()
                    ));
                }
            }
        }
        Ok(b)
    }
}

/// Why a band does not hold for a scene: the first key whose value differs (`None`: it
/// holds).
pub fn mismatch(band: &Band, scene: &MillScene) -> Option<String> {
    band.scene.iter().find_map(|(key, want)| {
        let have = scene.value(key);
        let same = match (&have, want) {
            (Ok(toml::Value::Float(a)), toml::Value::Integer(b)) => *a == *b as f64,
            (Ok(toml::Value::Integer(a)), toml::Value::Float(b)) => *a as f64 == *b,
            (Ok(v), w) => v == w,
            (Err(_), _) => false,
        };
        (!same).then(|| match have {
            Ok(v) => format!("it was measured for {key} = {want}, and this run has {v}"),
            Err(e) => format!("it was measured for {key} = {want}: {e}"),
        })
    })
}

/// The dotted keys at which two scenes differ, but for the title, `solver.threads` and
/// `run.*` (how long, on how many threads and what it writes, not what it models).
pub fn differences(a: &MillScene, b: &MillScene) -> Vec<String> {
    fn flat(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) => flat(&key, t, out),
                v => {
                    out.insert(key, v.clone());
                }
            }
        }
    }
    let table = |s: &MillScene| {
        let mut m = BTreeMap::new();
        if let Ok(t) = toml::Table::try_from(s) {
            flat("", &t, &mut m);
        }
        m
    };
    let (ta, tb) = (table(a), table(b));
    let mut keys: Vec<String> = ta
        .keys()
        .chain(tb.keys())
        .filter(|k| *k != "title" && *k != "solver.threads" && !k.starts_with("run."))
        .filter(|k| ta.get(*k) != tb.get(*k))
        .cloned()
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// One figure's budget (relative bands; `None` where the input is missing).
#[derive(Debug, Clone, Serialize)]
pub struct Line {
    /// The figure.
    pub figure: Figure,
    /// Whether all four bands are there (otherwise `combined` is of those there are).
    pub complete: bool,
    /// Its steady value (SI).
    pub value: f64,
    /// The mesh's band.
    pub mesh: Option<f64>,
    /// The mass scaling's band.
    pub mass_scaling: Option<f64>,
    /// The standard error of the steady stretch's mean.
    pub sampling: Option<f64>,
    /// Whether the sampling error's batches were tested independent.
    pub sampling_independent: bool,
    /// The calibration's band.
    pub calibration: Option<f64>,
    /// The bands there are, combined as independent: the root of their sum of squares.
    pub combined: f64,
    /// Their plain sum (the bound if they were not independent).
    pub sum: f64,
}

/// A run's error budget.
#[derive(Debug, Clone, Serialize)]
pub struct Budget {
    /// The run's title.
    pub title: String,
    /// The run's directory.
    pub run: String,
    /// A line a figure the run has.
    pub lines: Vec<Line>,
    /// Where each band comes from, and why one is missing.
    pub sources: Vec<String>,
}

/// The budget of the run in `run_dir` (its `summary.json` and `scene.toml`), with the bands
/// of `bands` that hold for its scene and the calibration bands of the sensitivity study in
/// `sensitivity` (its `sensitivity.json`, written with `--fit`).
pub fn budget(
    run_dir: &Path,
    bands: Option<&Bands>,
    sensitivity: Option<&Path>,
) -> Result<Budget, String> {
    let read = |name: &str| {
        let p = run_dir.join(name);
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    };
    let summary: serde_json::Value =
        serde_json::from_str(&read("summary.json")?).map_err(|e| format!("summary.json: {e}"))?;
    let scene = MillScene::from_toml(&read("scene.toml")?)
        .map_err(|e| format!("{}: {e}", run_dir.join("scene.toml").display()))?;
    let sampling: Vec<MeanError> = match summary.get("sampling_error") {
        Some(v) => serde_json::from_value(v.clone())
            .map_err(|e| format!("summary.json: sampling_error: {e}"))?,
        None => Vec::new(),
    };
    budget_of(
        &scene,
        &sampling,
        &run_dir.display().to_string(),
        bands,
        sensitivity,
    )
}

/// The budget of a run of `scene` whose steady figures and their standard errors are
/// `sampling` (the run named `run` in the budget), with the bands of `bands` that hold for
/// the scene and the calibration bands of the sensitivity study in `sensitivity`.
pub fn budget_of(
    scene: &MillScene,
    sampling: &[MeanError],
    run: &str,
    bands: Option<&Bands>,
    sensitivity: Option<&Path>,
) -> Result<Budget, String> {
    let steady = |f: Figure| {
        sampling
            .iter()
            .find(|e| e.figure == f && e.value.is_finite())
            .copied()
    };
    if sampling.is_empty() {
        return Err(format!(
            "{run}: the run has no steady figures with their standard errors (it did not reach steady state, or an older build wrote it)"
        ));
    }
    let mut sources = Vec::new();
    let mut held = |name: &str, band: Option<&Band>| -> Option<Band> {
        match band {
            None => {
                sources.push(format!("{name}: no band given"));
                None
            }
            Some(b) => match mismatch(b, scene) {
                Some(why) => {
                    sources.push(format!(
                        "{name}: the band of {} does not hold: {why}",
                        b.source
                    ));
                    None
                }
                None => {
                    sources.push(format!("{name}: {}", b.source));
                    Some(b.clone())
                }
            },
        }
    };
    let mesh = held("mesh", bands.and_then(|b| b.mesh.as_ref()));
    let mass = held("mass scaling", bands.and_then(|b| b.mass_scaling.as_ref()));
    sources.push(
        "sampling: the standard error of the steady stretch's mean, by batch means (summary.json sampling_error)"
            .into(),
    );
    let calibration = match sensitivity {
        None => {
            sources.push("calibration: no sensitivity study given".into());
            None
        }
        Some(dir) => {
            let p = dir.join(super::parameters::PLAN_FILE);
            let v: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(&p)
                    .map_err(|e| format!("cannot read {}: {e}", p.display()))?,
            )
            .map_err(|e| format!("{}: {e}", p.display()))?;
            let c = &v["calibration"];
            if c.is_null() {
                return Err(format!(
                    "{}: the study has no calibration band: run or collect it with --fit",
                    p.display()
                ));
            }
            sources.push(format!(
                "calibration: the linearised band sqrt(g^T C g) of {} (the fit {}), elasticities from {}",
                c["calibration"]["names"]
                    .as_array()
                    .map(|n| n.iter().filter_map(|x| x.as_str()).collect::<Vec<_>>().join(", "))
                    .unwrap_or_default(),
                c["calibration"]["source"].as_str().unwrap_or("?"),
                dir.display()
            ));
            // The study's own scene: its first run's, less the keys the study varies.
            let varied: Vec<String> = v["plan"]["parameters"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| p.as_str())
                .map(|p| super::parameters::key_of(p).to_string())
                .collect();
            let first = dir.join("000").join("scene.toml");
            match std::fs::read_to_string(&first)
                .map_err(|e| e.to_string())
                .and_then(|t| MillScene::from_toml(&t))
            {
                Ok(other) => {
                    let differ: Vec<String> = differences(scene, &other)
                        .into_iter()
                        .filter(|k| !varied.contains(k))
                        .collect();
                    if !differ.is_empty() {
                        sources.push(format!(
                            "calibration: WARNING: the study's scene differs from this run's at {}: its elasticities are another scene's",
                            differ.join(", ")
                        ));
                    }
                }
                Err(e) => sources.push(format!(
                    "calibration: the study's scene ({}) could not be read to compare: {e}",
                    first.display()
                )),
            }
            let mut m = BTreeMap::new();
            for b in c["bands"].as_array().into_iter().flatten() {
                if let (Some(f), Some(v)) = (
                    b[0].as_str().and_then(Figure::from_key),
                    b[1]["Ok"].as_f64(),
                ) {
                    m.insert(f, v);
                }
            }
            Some(m)
        }
    };
    // A product size is a function of B through the GSDs: where a band gives B's but not
    // the size's, the size's follows (the larger of B up and down by the band).
    let grading = scene.grading().ok();
    let b_value = steady(Figure::ProductB).map(|e| e.value);
    let mut derived = false;
    let mut size_band = |f: Figure, rb: f64| -> Option<f64> {
        let (g, b) = (grading.as_ref()?, b_value?);
        let percent = match f {
            Figure::D50 => 50.0,
            Figure::D80 => 80.0,
            _ => return None,
        };
        let d0 = g.characteristic_size(percent, b)?;
        let moved = [b * (1.0 + rb), b * (1.0 - rb)]
            .into_iter()
            .filter_map(|x| g.characteristic_size(percent, x.clamp(0.0, 1.0)))
            .map(|d| (d / d0).ln().abs())
            .fold(0.0, f64::max);
        derived = true;
        Some(moved)
    };
    let lines = Figure::ALL
        .iter()
        .filter_map(|&f| {
            let e = steady(f)?;
            let mut of = |b: &Option<Band>| {
                let b = b.as_ref()?;
                b.figures
                    .get(f.key())
                    .copied()
                    .or_else(|| size_band(f, *b.figures.get(Figure::ProductB.key())?))
            };
            let (mesh, mass_scaling) = (of(&mesh), of(&mass));
            let sampling = Some(e.relative()).filter(|v| v.is_finite());
            let calibration = calibration.as_ref().and_then(|m| m.get(&f).copied());
            let parts: Vec<f64> = [mesh, mass_scaling, sampling, calibration]
                .into_iter()
                .flatten()
                .collect();
            let complete = [mesh, mass_scaling, sampling, calibration]
                .iter()
                .all(Option::is_some);
            Some(Line {
                figure: f,
                complete,
                value: e.value,
                mesh,
                mass_scaling,
                sampling,
                sampling_independent: e.independent,
                calibration,
                combined: parts.iter().map(|v| v * v).sum::<f64>().sqrt(),
                sum: parts.iter().sum(),
            })
        })
        .collect();
    if derived {
        sources.push(
            "D50, D80: where a band gives B's and not theirs, theirs follows from it through the scene's GSDs"
                .into(),
        );
    }
    Ok(Budget {
        title: scene.title.clone(),
        run: run.to_string(),
        lines,
        sources,
    })
}

/// The budget's table (Markdown): a row a figure, its value in the units of the trade and
/// each band in per cent (B's also absolute).
pub fn table(b: &Budget) -> String {
    let mut o = String::from(
        "| figure (steady state) | value | mesh | mass scaling | sampling | calibration | combined (sum) |\n|---|---|---|---|---|---|---|\n",
    );
    let pct = |v: Option<f64>| {
        v.map_or("-".to_string(), |v| {
            if v < 0.001 {
                format!("{:.2} %", 100.0 * v)
            } else {
                format!("{:.1} %", 100.0 * v)
            }
        })
    };
    for l in &b.lines {
        let f = l.figure;
        let v = f.shown(l.value);
        let digits = if v.abs() >= 10.0 {
            1
        } else if v.abs() >= 1.0 {
            3
        } else {
            4
        };
        let _ = writeln!(
            o,
            "| {} | {v:.digits$}{} | {} | {} | {}{} | {} | {} ({}){} |",
            f.label(),
            if f.unit() == "-" {
                String::new()
            } else {
                format!(" {}", f.unit())
            },
            pct(l.mesh),
            pct(l.mass_scaling),
            pct(l.sampling),
            if l.sampling_independent { "" } else { " *" },
            pct(l.calibration),
            pct(Some(l.combined)),
            pct(Some(l.sum)),
            if l.complete { "" } else { " +" }
        );
    }
    o
}

/// The whole `budget.md`: title, table, sources, how they combine.
pub fn markdown(b: &Budget) -> String {
    let mut o = format!(
        "# Error budget: {}\n\nFrom the run in `{}` (`breakage budget`). Each band is relative, \
         a fraction of the value shown in per cent; the combined band takes them as \
         independent (the root of the sum of squares), the sum in brackets as if they were \
         not. * the sampling error's batches were correlated (their lag-1 test failed): it may \
         be too small. + a band is missing: the combination is of those there are.\n\n",
        b.title, b.run
    );
    o.push_str(&table(b));
    o.push_str("\nSources:\n\n");
    for s in &b.sources {
        let _ = writeln!(o, "- {s}");
    }
    o
}

/// The README's generated block: between these two lines.
pub const README_BEGIN: &str =
    "<!-- budget: generated by breakage budget --readme; do not edit -->";
/// See [`README_BEGIN`].
pub const README_END: &str = "<!-- budget: end -->";

/// `text` with the block between [`README_BEGIN`] and [`README_END`] replaced by `table`;
/// an error if the markers are missing.
pub fn replace_block(text: &str, table: &str) -> Result<String, String> {
    let a = text
        .find(README_BEGIN)
        .ok_or_else(|| format!("no line {README_BEGIN:?} to put the table after"))?;
    let after = a + README_BEGIN.len();
    let b = text[after..]
        .find(README_END)
        .map(|b| after + b)
        .ok_or_else(|| format!("no line {README_END:?} after the table"))?;
    Ok(format!("{}\n{}{}", &text[..after], table, &text[b..]))
}

/// Writes `budget.md` and `budget.json` into `dir`.
pub fn write(dir: &Path, b: &Budget) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for (name, body) in [
        ("budget.md", markdown(b)),
        (
            "budget.json",
            serde_json::to_string_pretty(b).map_err(|e| e.to_string())?,
        ),
    ] {
        let p = dir.join(name);
        crate::files::write_whole(&p, &body)?;
        files.push(p);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn band(scene: &str) -> Band {
        toml::from_str(&format!(
            "source = \"s\"\nscene = {{ {scene} }}\n[figures]\nmoment = 0.01\n"
        ))
        .unwrap()
    }

    /// A band holds where the scene has its values (an integer key read as a float too).
    #[test]
    fn a_band_holds_only_for_the_discretisation_it_was_measured_on() {
        let s = MillScene::builtin_default();
        assert_eq!(
            mismatch(
                &band(r#""mesh.across" = 9, "solver.element" = "full-plain""#),
                &s
            ),
            None
        );
        assert_eq!(mismatch(&band(r#""mass_scaling.factor" = 250"#), &s), None);
        let m = mismatch(&band(r#""mesh.across" = 12"#), &s).unwrap();
        assert!(m.contains("mesh.across = 12, and this run has 9"), "{m}");
        let m = mismatch(&band(r#""mesh.nonsense" = 1"#), &s).unwrap();
        assert!(m.contains("mesh.nonsense"), "{m}");
    }

    #[test]
    fn a_bands_file_names_what_is_wrong() {
        let d = std::env::temp_dir().join(format!("breakage-bands-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        for (text, expect) in [
            (
                "[mesh]\nsource = \"s\"\n[mesh.figures]\nenergy = 0.01\n",
                "energy: not a steady figure",
            ),
            (
                "[mesh]\nsource = \"s\"\n[mesh.figures]\nmoment = -0.01\n",
                "moment = -0.01",
            ),
            ("[meshes]\n", "unknown field"),
        ] {
            let p = d.join("bands.toml");
            std::fs::write(&p, text).unwrap();
            let e = Bands::read(&p).unwrap_err();
            assert!(e.contains(expect), "{text:?}: {e}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// The README's block is replaced between its markers, the rest kept; without the
    /// markers nothing is written.
    #[test]
    fn the_readme_block_is_replaced_between_its_markers() {
        let text = format!("head\n{README_BEGIN}\nold table\n{README_END}\ntail\n");
        let new = replace_block(&text, "| new |\n").unwrap();
        assert_eq!(
            new,
            format!("head\n{README_BEGIN}\n| new |\n{README_END}\ntail\n")
        );
        assert_eq!(replace_block(&new, "| new |\n").unwrap(), new);
        assert!(replace_block("no markers", "x")
            .unwrap_err()
            .contains("budget"));
    }

    /// The default scene's bands file reads, and both its bands hold for the default scene
    /// and not for its window.
    #[test]
    fn the_default_scenes_bands_hold_for_it() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/bands_default.toml");
        let b = Bands::read(&p).unwrap();
        let mut s = MillScene::builtin_default();
        for band in [b.mesh.as_ref().unwrap(), b.mass_scaling.as_ref().unwrap()] {
            assert_eq!(mismatch(band, &s), None, "{}", band.source);
            assert!(band.figures.len() >= 6);
        }
        s.set("mill.frame", "window").unwrap();
        assert!(mismatch(b.mesh.as_ref().unwrap(), &s).is_some());
    }

    /// A band that gives B's and not D50's gives D50's through the GSDs; the combination is
    /// the root of the squares; a missing calibration leaves the line incomplete.
    #[test]
    fn a_size_band_follows_from_bs_through_the_gsds() {
        let d = std::env::temp_dir().join(format!("breakage-budget-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let scene = MillScene::builtin_default();
        std::fs::write(d.join("scene.toml"), toml::to_string(&scene).unwrap()).unwrap();
        let g = scene.grading().unwrap();
        let d50 = g.characteristic_size(50.0, 0.8).unwrap();
        let err = |f: &str, v: f64, se: f64| {
            serde_json::json!({"figure": f, "value": v, "standard_error": se, "batches": 16,
                "lag1": 0.0, "independent": true})
        };
        let summary = serde_json::json!({
            "headline": {"steady": true}, "milled": true,
            "sampling_error": [err("product_b", 0.8, 0.0008), err("d50", d50, 0.0)]
        });
        std::fs::write(d.join("summary.json"), summary.to_string()).unwrap();
        let bands: Bands =
            toml::from_str("[mesh]\nsource = \"s\"\n[mesh.figures]\nproduct_b = 0.01\n").unwrap();
        let b = budget(&d, Some(&bands), None).unwrap();
        let line = |f: Figure| b.lines.iter().find(|l| l.figure == f).unwrap();
        let expected = [0.808, 0.792]
            .map(|x| (g.characteristic_size(50.0, x).unwrap() / d50).ln().abs())
            .into_iter()
            .fold(0.0, f64::max);
        let l = line(Figure::D50);
        assert!(
            (l.mesh.unwrap() - expected).abs() < 1e-12,
            "{:?} {expected}",
            l.mesh
        );
        assert!(expected > 0.02, "{expected}");
        let lb = line(Figure::ProductB);
        assert!((lb.combined - (1e-4f64 + 1e-6).sqrt()).abs() < 1e-12);
        assert!(!lb.complete);
        assert!(b.sources.iter().any(|s| s.starts_with("D50, D80")));
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Scenes differ at the keys that model something, not at the title or run keys.
    #[test]
    fn the_differences_of_two_scenes_leave_out_how_they_run() {
        let a = MillScene::builtin_default();
        let mut b = a.clone();
        b.title = "other".into();
        b.set("run.end_time", "0.1").unwrap();
        b.set("solver.threads", "1").unwrap();
        assert!(differences(&a, &b).is_empty());
        b.set("mill.gap", "8e-4").unwrap();
        assert_eq!(differences(&a, &b), ["mill.gap"]);
    }
}
