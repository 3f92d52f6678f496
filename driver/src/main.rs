//! `breakage`: the command-line driver of the breakage-mechanics material.

use breakage_driver::mill;
use breakage_driver::point::material::Umat;
use breakage_driver::point::run::RunOptions;
use breakage_driver::point::scene::{Convention, Scene};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "breakage",
    version,
    about = "Continuum breakage mechanics for comminution"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which UMAT a material-point command drives: a library given with `--umat`, or the
/// built-in material.
#[derive(clap::Args)]
struct UmatChoice {
    /// Drive this ABAQUS UMAT shared library instead of the built-in material (PROPS and
    /// NSTATV come from the scene or the calibration file).
    #[arg(long)]
    umat: Option<PathBuf>,
    /// The UMAT's symbol in that library.
    #[arg(long, default_value = "umat_")]
    symbol: String,
}

#[derive(Subcommand)]
enum Command {
    /// Run a roller-mill scene (TOML; every key in docs/reference.md) with the explicit solver, the material
    /// called through its VUMAT. With no scene, the built-in default: quartz sand through a
    /// laboratory roller mill, gap 1 mm, U = 0.25 m/s. Writes report.txt, summary.json,
    /// mill.csv and SVG pictures into the output directory.
    Mill {
        /// The scene file; omit for the built-in default.
        scene: Option<PathBuf>,
        /// Output directory [default: out/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene value, e.g. --set mill.gap=0.8e-3 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Call this ABAQUS VUMAT shared library instead of the built-in material (double
        /// precision, the scene's PROPS).
        #[arg(long)]
        vumat: Option<PathBuf>,
        /// The VUMAT's symbol in that library.
        #[arg(long, default_value = "vumat_")]
        symbol: String,
        /// Skip the pictures.
        #[arg(long)]
        no_plots: bool,
        /// Write the field history for ParaView into OUT/vtk (mill.pvd; the scene key
        /// run.vtk = true).
        #[arg(long)]
        vtk: bool,
        /// Interval of the ParaView frames (s; the scene key run.vtk_interval; implies
        /// --vtk) [default: a hundredth of run.end_time].
        #[arg(long, value_name = "SECONDS")]
        vtk_interval: Option<f64>,
        /// Print the built-in default scene and exit.
        #[arg(long)]
        print_default: bool,
        /// Continue the interrupted run in DIR from its checkpoint (DIR/checkpoint.bin): the
        /// scene is the checkpoint's own (a scene or --set given as well must be the same),
        /// and the outputs go to DIR.
        #[arg(long, value_name = "DIR")]
        restart: Option<PathBuf>,
        /// Start the ALE window from another window run's last state (DIR/end_state.bin,
        /// which every window run writes; the scene key run.start_from): a coarser mesh of
        /// the same scene, or a neighbouring gap or speed. The steady stretch may then start
        /// after run.start_after windows' mass instead of run.steady_after.
        #[arg(long, value_name = "DIR", conflicts_with = "restart")]
        start_from: Option<PathBuf>,
    },
    /// Run a mill scene for several values of one key, in parallel, and compare: the gap
    /// sweep marks the gap with the most new surface per unit work; the speed sweep runs
    /// without mass scaling (the model is rate independent: any effect is inertial).
    Sweep {
        /// The scene file; omit for the built-in default (for `--param speed`, the built-in
        /// choke-fed speed scene, a finite column).
        scene: Option<PathBuf>,
        /// The key to vary: gap, speed, or any dotted scene key (e.g. mill.friction).
        #[arg(long, default_value = "gap")]
        param: String,
        /// Comma-separated values (SI) [default: gap 0.5,0.75,1,1.25,1.5,2,2.5 mm; speed
        /// 0.05,0.1,0.25,0.5,1,2 m/s].
        #[arg(long, value_delimiter = ',')]
        values: Vec<f64>,
        /// Output directory [default: out/sweep_<key>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep the scene's mass scaling in a speed sweep.
        #[arg(long)]
        keep_mass_scaling: bool,
        #[command(flatten)]
        runs: StudyRuns,
    },
    /// How much each steady figure of a mill scene moves with each parameter: the
    /// elasticities d ln(figure) / d ln(parameter) of the specific energy, new surface per
    /// work, B, D50, D80, moment, separating force and throughput, from runs with each
    /// parameter scaled (in parallel), each with its standard error, the step checked by
    /// h/2; sensitivity.md, .csv, .json and .svg in the output directory.
    Sensitivity {
        /// The scene file; omit for the built-in default.
        scene: Option<PathBuf>,
        /// Comma-separated parameters: K, G, Ec, M, omega, theta (through the ultimate
        /// GSD's fractal dimension), friction, feed_density, gap, speed, or any numeric
        /// dotted scene key [default: K,G,Ec,M,omega,theta,friction,feed_density].
        #[arg(long, value_delimiter = ',')]
        params: Vec<String>,
        /// The relative step h: each parameter is scaled by 1 + h (and 1 + h/2).
        #[arg(long, default_value_t = breakage_driver::mill::sensitivity::DEFAULT_STEP)]
        step: f64,
        /// Forward differences against the base run, or central (1 + h against 1 - h:
        /// twice the runs, no base).
        #[arg(long, value_enum, default_value = "forward")]
        scheme: SchemeArg,
        /// Skip the runs at h/2 (the check of the step).
        #[arg(long)]
        no_check: bool,
        /// Output directory [default: out/sensitivity].
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        runs: StudyRuns,
        /// A `breakage fit` summary.json: each figure's band from the calibration's
        /// uncertainty, sqrt(g^T C g) with the study's elasticities g (every fitted
        /// parameter must be among --params).
        #[arg(long, value_name = "SUMMARY")]
        fit: Option<PathBuf>,
        /// With --fit: also run N parameter sets drawn from the fit's covariance, a run
        /// each, for each figure's sampled band beside the linearised one.
        #[arg(long, value_name = "N", requires = "fit")]
        samples: Option<usize>,
    },
    /// One error budget per steady figure of a finished mill run: its value, the mesh's and
    /// the mass scaling's bands (from a bands file, where they hold for the run's scene),
    /// the standard error of its steady mean and the calibration's band (from a
    /// sensitivity study run with --fit), combined; budget.md and budget.json in the run's
    /// directory.
    Budget {
        /// The run's output directory (its summary.json and scene.toml).
        run: PathBuf,
        /// The bands file (TOML: [mesh] and [mass_scaling], each with its source, the scene
        /// keys it holds for and each figure's band; examples/bands_default.toml is the
        /// default scene's).
        #[arg(long, value_name = "FILE")]
        bands: Option<PathBuf>,
        /// A sensitivity study's directory whose sensitivity.json holds calibration bands
        /// (`breakage sensitivity --fit`).
        #[arg(long, value_name = "DIR")]
        sensitivity: Option<PathBuf>,
        /// Also write the table into this Markdown file, between its budget markers (the
        /// README's headline).
        #[arg(long, value_name = "FILE")]
        readme: Option<PathBuf>,
        /// Output directory [default: the run's].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Identify material parameters from laboratory test curves (CSV) by weighted least
    /// squares, each test replayed through the material-point driver (any UMAT): values,
    /// standard errors, correlations, warnings, the fitted scene and PROPS, plots.
    Fit {
        /// The calibration file (TOML; every key in docs/reference.md).
        config: PathBuf,
        /// Output directory [default: out/fit_<config name>].
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        lib: UmatChoice,
    },
    /// Drive one material point through a scene (TOML; every key in docs/reference.md). With
    /// no scene, the built-in default: oedometric compression of quartz sand to 20 %.
    /// Writes point.csv, report.txt and SVG plots into the output directory.
    Point {
        /// The scene file; omit for the built-in default scene.
        scene: Option<PathBuf>,
        /// Output directory [default: out/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        lib: UmatChoice,
        /// Check DDSDDE against finite differences at every increment (the step relative to
        /// the strain and stress scales); the report names the worst entry, its increment and
        /// how many increments exceed the tolerance.
        #[arg(long)]
        check_tangent: bool,
        /// The tangent check's tolerance, relative to max |DDSDDE|.
        #[arg(long, default_value_t = breakage_driver::point::run::TANGENT_TOLERANCE)]
        tangent_tolerance: f64,
        /// Write strains and stresses compression positive (soil notation), whatever the
        /// scene says.
        #[arg(long)]
        soil: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
        /// Run the piston-die series instead of the scene's stages: oedometric compression
        /// of fresh samples of its material and feed to each peak axial stress (Pa,
        /// comma-separated) [default: 1.2e7,1.4e7,1.5e7,1.6e7,1.7e7,1.8e7], with the energy-size
        /// charts.
        #[arg(long, value_name = "PEAKS", value_delimiter = ',', num_args = 0..)]
        piston_die: Option<Vec<f64>>,
        /// Bulk density of the piston-die samples (kg/m3), for the work per unit mass.
        #[arg(long, default_value_t = 1590.0)]
        density: f64,
        /// Print the built-in default scene and exit.
        #[arg(long)]
        print_default: bool,
    },
}

fn main() {
    // Output piped into `head` and the like ends the program quietly, as other Unix tools
    // do, instead of a panic on the broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Mill {
            scene,
            out,
            set,
            vumat,
            symbol,
            no_plots,
            vtk,
            vtk_interval,
            print_default,
            restart,
            start_from,
        } => {
            if print_default {
                print!("{}", mill::scene::DEFAULT_SCENE);
                return;
            }
            let mut set = set;
            if vtk || vtk_interval.is_some() {
                set.push("run.vtk=true".into());
            }
            if let Some(dt) = vtk_interval {
                set.push(format!("run.vtk_interval={dt}"));
            }
            let set = with_start_from(set, start_from);
            run_mill(scene, out, &set, vumat, &symbol, !no_plots, restart)
        }
        Command::Sweep {
            scene,
            param,
            values,
            out,
            keep_mass_scaling,
            runs,
        } => match runs.collect {
            Some(dir) => collect_sweep(&dir),
            None => run_sweep(
                scene,
                &param,
                values,
                out,
                &with_start_from(runs.set, runs.start_from),
                keep_mass_scaling,
                !runs.no_plots,
                runs.export,
            ),
        },
        Command::Sensitivity {
            scene,
            params,
            step,
            scheme,
            no_check,
            out,
            runs,
            fit,
            samples,
        } => match runs.collect {
            Some(dir) => collect_sensitivity(&dir, fit.as_deref()),
            None => run_sensitivity(
                scene,
                params,
                step,
                scheme.into(),
                !no_check,
                out,
                &with_start_from(runs.set, runs.start_from),
                !runs.no_plots,
                runs.export,
                fit.as_deref(),
                samples,
            ),
        },
        Command::Budget {
            run,
            bands,
            sensitivity,
            readme,
            out,
        } => write_budget(
            &run,
            bands.as_deref(),
            sensitivity.as_deref(),
            readme.as_deref(),
            out,
        ),
        Command::Fit { config, out, lib } => run_fit(&config, out, lib.umat, &lib.symbol),
        Command::Point {
            scene,
            out,
            lib,
            check_tangent,
            tangent_tolerance,
            soil,
            no_plots,
            piston_die,
            density,
            print_default,
        } => {
            if print_default {
                print!("{}", breakage_driver::point::scene::DEFAULT_SCENE);
                return;
            }
            let opts = RunOptions {
                check_tangent,
                tangent_tolerance,
            };
            match piston_die {
                Some(peaks) => piston_die_series(scene, out, lib.umat, &lib.symbol, peaks, density),
                None => point(scene, out, lib.umat, &lib.symbol, opts, soil, !no_plots),
            }
        }
    };
    if let Err(e) = result {
        eprintln!("breakage: {e}");
        std::process::exit(1);
    }
}

/// A point scene from its file, or the built-in default; and the stem of its name.
fn load_point_scene(path: &Option<PathBuf>) -> Result<(Scene, String), String> {
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let scene = Scene::from_toml(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            let stem = p
                .file_stem()
                .map_or("point".into(), |s| s.to_string_lossy().into_owned());
            Ok((scene, stem))
        }
        None => Ok((Scene::builtin_default(), "point".to_string())),
    }
}

/// The UMAT of `--umat` (its `--symbol`), or the built-in material.
fn load_umat(path: &Option<PathBuf>, symbol: &str) -> Result<Umat, String> {
    match path {
        Some(p) => Umat::load(p, symbol),
        None => Ok(Umat::builtin()),
    }
}

/// Prints a text and the files written.
fn print_written(text: &str, files: &[PathBuf]) {
    print!("{text}");
    for f in files {
        println!("wrote {}", f.display());
    }
}

fn point(
    scene_path: Option<PathBuf>,
    out: Option<PathBuf>,
    umat: Option<PathBuf>,
    symbol: &str,
    opts: RunOptions,
    soil: bool,
    plots: bool,
) -> Result<(), String> {
    let (mut scene, stem) = load_point_scene(&scene_path)?;
    if soil {
        scene.convention = Convention::Soil;
    }
    let umat = load_umat(&umat, symbol)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(stem));
    if !(opts.tangent_tolerance.is_finite() && opts.tangent_tolerance > 0.0) {
        return Err(format!(
            "--tangent-tolerance = {} must be positive",
            opts.tangent_tolerance
        ));
    }
    let result = breakage_driver::point::run_point(&scene, &umat, &opts, &dir, plots)?;
    print!("{}", result.report);
    println!("wrote {}", result.csv.display());
    for p in &result.plots {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn run_fit(
    config: &std::path::Path,
    out: Option<PathBuf>,
    umat: Option<PathBuf>,
    symbol: &str,
) -> Result<(), String> {
    let f = breakage_driver::fit::Fit::from_file(config)?;
    let umat = load_umat(&umat, symbol)?;
    let stem = config
        .file_stem()
        .map_or("fit".into(), |s| s.to_string_lossy().into_owned());
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(format!("fit_{stem}")));
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_prefix("fit");
    let r = breakage_driver::fit::fit(&f, &umat, &|p| {
        pb.set_message(format!(
            "iteration {}, {} model evaluations, residual {:.4e}",
            p.iterations, p.evaluations, p.residual
        ));
        pb.tick();
    });
    pb.finish_and_clear();
    let r = r?;
    let (text, files) = breakage_driver::fit::write(&dir, &f, &r)?;
    print_written(&text, &files);
    Ok(())
}

fn piston_die_series(
    scene_path: Option<PathBuf>,
    out: Option<PathBuf>,
    umat: Option<PathBuf>,
    symbol: &str,
    peaks: Vec<f64>,
    density: f64,
) -> Result<(), String> {
    let (scene, _) = load_point_scene(&scene_path)?;
    let umat = load_umat(&umat, symbol)?;
    let peaks = if peaks.is_empty() {
        breakage_driver::point::piston::PEAKS.to_vec()
    } else {
        peaks
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("piston_die"));
    let tests = breakage_driver::point::piston::series(&scene, &umat, &peaks, density, 400)?;
    let (files, text) = breakage_driver::point::piston::write(&dir, &scene, &tests)?;
    print_written(&text, &files);
    Ok(())
}

fn load_mill_scene(
    path: &Option<PathBuf>,
    builtin: &str,
    default_stem: &str,
    set: &[String],
) -> Result<(mill::scene::MillScene, String), String> {
    let (mut scene, stem) = match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let scene = mill::scene::MillScene::from_toml(&text)
                .map_err(|e| format!("{}: {e}", p.display()))?;
            let stem = p
                .file_stem()
                .map_or("mill".into(), |s| s.to_string_lossy().into_owned());
            (scene, stem)
        }
        None => (
            mill::scene::MillScene::from_toml(builtin).map_err(|e| format!("built-in: {e}"))?,
            default_stem.to_string(),
        ),
    };
    let pairs = set
        .iter()
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .ok_or_else(|| format!("--set {kv}: expected KEY=VALUE"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    scene.set_all(&pairs)?;
    Ok((scene, stem))
}

fn load_vumat(vumat: Option<PathBuf>, symbol: &str) -> Result<mill::material::Vumat, String> {
    match &vumat {
        Some(p) => mill::material::Vumat::load(p, symbol),
        None => Ok(mill::material::Vumat::builtin()),
    }
}

/// The exit status of a run that was interrupted (SIGINT, SIGTERM) and wrote its
/// checkpoint: 75, EX_TEMPFAIL of sysexits.h ("try again later"): `--restart` continues it.
const EXIT_INTERRUPTED: i32 = 75;

/// `set` with `--start-from DIR` as the scene key run.start_from, the path made absolute so
/// that the scene as run (scene.toml, an exported sweep's files) names it from anywhere.
fn with_start_from(mut set: Vec<String>, start_from: Option<PathBuf>) -> Vec<String> {
    if let Some(dir) = start_from {
        let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
        let quoted = toml::Value::String(dir.display().to_string()).to_string();
        set.push(format!("run.start_from={quoted}"));
    }
    set
}

/// The flag the first SIGINT or SIGTERM sets; a second one ends the process at once (status
/// 130 or 143, as a shell reports a process killed by the signal).
fn stop_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>, String> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for (sig, status) in [(SIGINT, 130), (SIGTERM, 143)] {
        // The conditional shutdown first: it acts only once the flag is already set.
        signal_hook::flag::register_conditional_shutdown(sig, status, flag.clone())
            .and_then(|_| signal_hook::flag::register(sig, flag.clone()))
            .map_err(|e| format!("cannot install the signal handlers: {e}"))?;
    }
    Ok(flag)
}

/// The scene, the pictures flag and the payload of the checkpoint in `dir`, checked
/// against the scene and flags given with `--restart`.
fn restart_from(
    dir: &std::path::Path,
    scene: &Option<PathBuf>,
    set: &[String],
    vumat: &mill::material::Vumat,
    plots: bool,
) -> Result<(mill::scene::MillScene, bool, Vec<u8>), String> {
    let path = dir.join(mill::checkpoint::FILE);
    let (header, payload) = mill::checkpoint::read(&path)?;
    let kept = mill::scene::MillScene::from_toml(&header.scene)
        .map_err(|e| format!("{}: its scene: {e}", path.display()))?;
    let pictures = header.pictures;
    if scene.is_some() || !set.is_empty() {
        let (mut given, _) = load_mill_scene(scene, mill::scene::DEFAULT_SCENE, "mill", set)?;
        if !plots {
            given.run.snapshots.clear();
        }
        if let Some(why) = mill::run::checkpoint_mismatch(&header, &given, vumat) {
            return Err(format!("cannot restart from {}: {why}", path.display()));
        }
    }
    if let Some(why) = mill::run::checkpoint_mismatch(&header, &kept, vumat) {
        return Err(format!("cannot restart from {}: {why}", path.display()));
    }
    Ok((kept, pictures, payload))
}

#[allow(clippy::too_many_arguments)]
fn run_mill(
    scene: Option<PathBuf>,
    out: Option<PathBuf>,
    set: &[String],
    vumat: Option<PathBuf>,
    symbol: &str,
    plots: bool,
    restart: Option<PathBuf>,
) -> Result<(), String> {
    let vumat = load_vumat(vumat, symbol)?;
    let (scene, dir, plots, resume) = match &restart {
        Some(dir) => {
            if out.as_ref().is_some_and(|o| o != dir) {
                return Err(format!(
                    "--restart {} writes into its own directory; --out {} differs",
                    dir.display(),
                    out.as_ref().unwrap().display()
                ));
            }
            let (scene, pictures, payload) = restart_from(dir, &scene, set, &vumat, plots)?;
            (scene, dir.clone(), pictures, Some(payload))
        }
        None => {
            let (mut scene, stem) =
                load_mill_scene(&scene, mill::scene::DEFAULT_SCENE, "mill", set)?;
            if !plots {
                // No field pictures: no snapshots kept during the run.
                scene.run.snapshots.clear();
            }
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(stem));
            (scene, dir, plots, None)
        }
    };
    for w in scene.pre_run_warnings() {
        eprintln!("WARNING (before the run): {w}");
    }
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let stop = stop_flag()?;
    let checkpoint = dir.join(mill::checkpoint::FILE);
    if resume.is_none() {
        // A fresh run in a directory of an interrupted one starts over: its checkpoint is
        // not this run's.
        let _ = std::fs::remove_file(&checkpoint);
    }
    let keeping = mill::run::Keeping {
        checkpoint: Some(checkpoint.clone()),
        stop: Some(&stop),
        resume,
        pictures: plots,
    };
    let pb = breakage_driver::progress::RunProgress::new("breakage mill", scene.run.end_time, None);
    let r = mill::run::run_kept(
        &scene,
        &vumat,
        &mut |p| {
            pb.update(breakage_driver::progress::At {
                fraction: p.fraction,
                time: p.time,
                steps: p.steps,
            })
        },
        &keeping,
    );
    pb.finish();
    let r = r?;
    let w = mill::outputs::write_outputs(&dir, &r, plots)?;
    print!("{}", w.report);
    for f in &w.files {
        println!("wrote {}", f.display());
    }
    if let Some(t) = r.interrupted {
        eprintln!(
            "breakage mill: interrupted at t = {:.4} s; the outputs hold the run so far and {} continues it: breakage mill --restart {}",
            t,
            checkpoint.display(),
            dir.display()
        );
        std::process::exit(EXIT_INTERRUPTED);
    }
    // A run that ended needs no checkpoint any more.
    let _ = std::fs::remove_file(&checkpoint);
    match &r.failure {
        Some(e) => Err(format!(
            "{e}\n(what the run had until then is in {})",
            dir.display()
        )),
        None => Ok(()),
    }
}

#[allow(clippy::too_many_arguments)]
fn run_sweep(
    scene: Option<PathBuf>,
    param: &str,
    values: Vec<f64>,
    out: Option<PathBuf>,
    set: &[String],
    keep_mass_scaling: bool,
    plots: bool,
    export: Option<PathBuf>,
) -> Result<(), String> {
    let key = match param {
        "gap" => "mill.gap",
        "speed" => "mill.speed",
        k => k,
    };
    let is_speed = key == "mill.speed";
    let builtin = if is_speed {
        mill::scene::SPEED_SCENE
    } else {
        mill::scene::DEFAULT_SCENE
    };
    let (mut base, _) = load_mill_scene(&scene, builtin, "mill", set)?;
    if !plots {
        base.run.snapshots.clear();
    }
    if is_speed && !keep_mass_scaling {
        base.set("mass_scaling.factor", "1.0")?;
        base.set("mass_scaling.target_dt", "0.0")?;
    }
    let values = if !values.is_empty() {
        values
    } else if key == "mill.gap" {
        mill::sweep::GAPS.to_vec()
    } else if is_speed {
        mill::sweep::SPEEDS.to_vec()
    } else {
        return Err(format!("--values is needed for --param {param}"));
    };
    let short = key.rsplit('.').next().unwrap_or(key);
    if let Some(dir) = export {
        let files = mill::sweep::export(&dir, &base, key, &values, plots)?;
        print_exported(&format!("{key} sweep"), values.len(), &dir, "sweep", files);
        return Ok(());
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(format!("sweep_{short}")));
    let scenes = mill::sweep::scenes(&base, key, &values)?;
    let prefixes: Vec<String> = values.iter().map(|v| format!("{short} = {v:<8}")).collect();
    let dirs: Vec<PathBuf> = values
        .iter()
        .map(|v| dir.join(format!("{short}_{v:e}")))
        .collect();
    let (figures, interrupted) =
        run_study(&format!("{key} sweep"), &scenes, &prefixes, &dirs, plots)?;
    let rows: Vec<_> = values
        .iter()
        .zip(figures)
        .map(|(&value, figures)| mill::sweep::Row { value, figures })
        .collect();
    report_sweep(&dir, key, &rows)?;
    if is_speed && !keep_mass_scaling {
        println!("note: mass scaling was turned off for this sweep");
    }
    exit_if_interrupted("sweep", interrupted);
    Ok(())
}

/// Says what a study's `--export` wrote and how to run and gather it.
fn print_exported(
    what: &str,
    runs: usize,
    dir: &std::path::Path,
    command: &str,
    files: Vec<PathBuf>,
) {
    println!(
        "{what} of {runs} runs exported; run them with {} or {}, then gather them with: \
         breakage {command} --collect {}",
        dir.join("slurm.sh").display(),
        dir.join("run_local.sh").display(),
        dir.display()
    );
    for f in files {
        println!("wrote {}", f.display());
    }
}

/// Runs a study's scenes in parallel (`mill::sweep::run_scenes`), each in its directory with
/// a progress bar (`prefixes`), stopped with their checkpoints by the first SIGINT or
/// SIGTERM; prints the wall time. Returns each run's figures and how many were interrupted.
fn run_study(
    what: &str,
    scenes: &[mill::scene::MillScene],
    prefixes: &[String],
    dirs: &[PathBuf],
    plots: bool,
) -> Result<(Vec<Result<mill::outcome::Figures, String>>, usize), String> {
    for d in dirs.iter().filter_map(|d| d.parent()) {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    let vumat = mill::material::Vumat::builtin();
    let multi = indicatif::MultiProgress::new();
    let bars: Vec<_> = prefixes
        .iter()
        .zip(scenes)
        .map(|(p, s)| breakage_driver::progress::RunProgress::new(p, s.run.end_time, Some(&multi)))
        .collect();
    let t0 = std::time::Instant::now();
    let stop = stop_flag()?;
    let (runs, interrupted) = mill::sweep::run_scenes(
        scenes,
        &vumat,
        &|k, p| {
            bars[k].update(breakage_driver::progress::At {
                fraction: p.fraction,
                time: p.time,
                steps: p.steps,
            })
        },
        dirs,
        Some(&stop),
        plots,
    );
    for b in &bars {
        b.finish();
    }
    println!(
        "{what} of {} runs in {:.1} s wall ({} threads)",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok((runs, interrupted))
}

/// Ends the process with the interrupted status if some of a study's runs were.
fn exit_if_interrupted(command: &str, interrupted: usize) {
    if interrupted > 0 {
        eprintln!(
            "breakage {command}: {interrupted} run(s) interrupted with their checkpoints; the same command again continues them and skips the complete ones"
        );
        std::process::exit(EXIT_INTERRUPTED);
    }
}

/// What a study of several runs (a sweep, a sensitivity study) takes beside its own flags.
#[derive(clap::Args)]
struct StudyRuns {
    /// Override a scene value for every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Skip the per-run pictures (the study's own are always drawn).
    #[arg(long)]
    no_plots: bool,
    /// Run nothing: write one complete scene per run (DIR/000.toml, …), a Slurm array job
    /// (DIR/slurm.sh) and a local runner (DIR/run_local.sh, xargs -P) into DIR.
    #[arg(long, value_name = "DIR", conflicts_with = "collect")]
    export: Option<PathBuf>,
    /// Run nothing: gather the summaries of an exported study's runs (DIR/NNN/) into its
    /// tables and pictures.
    #[arg(long, value_name = "DIR")]
    collect: Option<PathBuf>,
    /// Start every run's ALE window from the last state of the window run in DIR
    /// (DIR/end_state.bin; the scene key run.start_from), e.g. the base scene's own run:
    /// the start-up then runs once, not once a run.
    #[arg(long, value_name = "DIR")]
    start_from: Option<PathBuf>,
}

/// The seed of a sensitivity study's calibration samples (a study is reproducible).
const SAMPLE_SEED: u64 = 1;

/// The differences of a sensitivity study, as the command line spells them.
#[derive(Clone, Copy, clap::ValueEnum)]
enum SchemeArg {
    Forward,
    Central,
}

impl From<SchemeArg> for mill::sensitivity::Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::Forward => mill::sensitivity::Scheme::Forward,
            SchemeArg::Central => mill::sensitivity::Scheme::Central,
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_sensitivity(
    scene: Option<PathBuf>,
    params: Vec<String>,
    step: f64,
    scheme: mill::sensitivity::Scheme,
    check: bool,
    out: Option<PathBuf>,
    set: &[String],
    plots: bool,
    export: Option<PathBuf>,
    fit: Option<&std::path::Path>,
    samples: Option<usize>,
) -> Result<(), String> {
    use mill::sensitivity as sens;
    // The calibration is read first: a bad file stops the study before it runs.
    let calibration = fit
        .map(breakage_driver::calibration::Calibration::read)
        .transpose()?;
    let (mut base, _) = load_mill_scene(&scene, mill::scene::DEFAULT_SCENE, "mill", set)?;
    if !plots {
        base.run.snapshots.clear();
    }
    let params = if params.is_empty() {
        mill::parameters::DEFAULT_PARAMETERS
            .map(String::from)
            .to_vec()
    } else {
        params
    };
    let (mut plan, mut scenes) = sens::plan(&base, &params, step, scheme, check, plots)?;
    if let (Some(n), Some(cal)) = (samples, &calibration) {
        sens::add_samples(&mut plan, &mut scenes, &base, cal, n, SAMPLE_SEED)?;
    }
    if let Some(dir) = export {
        let files = sens::export(&dir, &plan, &scenes)?;
        print_exported(
            "sensitivity study",
            scenes.len(),
            &dir,
            "sensitivity",
            files,
        );
        return Ok(());
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("sensitivity"));
    let prefixes: Vec<String> = plan
        .cases
        .iter()
        .map(|c| match (c.parameter, c.sample) {
            (Some(k), _) => format!("{:<12} x {:<6}", plan.parameters[k], c.factor),
            (None, Some(i)) => format!("{:<21}", format!("sample {}", i + 1)),
            (None, None) => format!("{:<21}", "base"),
        })
        .collect();
    let dirs: Vec<PathBuf> = plan.cases.iter().map(|c| dir.join(&c.name)).collect();
    let (runs, interrupted) = run_study("sensitivity study", &scenes, &prefixes, &dirs, plots)?;
    report_sensitivity(&dir, &plan, &runs, calibration.as_ref())?;
    exit_if_interrupted("sensitivity", interrupted);
    Ok(())
}

/// `sensitivity --collect DIR`: the tables of an exported study's runs.
fn collect_sensitivity(dir: &std::path::Path, fit: Option<&std::path::Path>) -> Result<(), String> {
    let calibration = fit
        .map(breakage_driver::calibration::Calibration::read)
        .transpose()?;
    let (plan, runs) = mill::sensitivity::collect(dir)?;
    let done = runs.iter().filter(|r| r.is_ok()).count();
    println!(
        "sensitivity study collected from {}: {done} of {} runs complete",
        dir.display(),
        runs.len()
    );
    report_sensitivity(dir, &plan, &runs, calibration.as_ref())
}

fn report_sensitivity(
    dir: &std::path::Path,
    plan: &mill::sensitivity::Plan,
    runs: &[Result<mill::outcome::Figures, String>],
    calibration: Option<&breakage_driver::calibration::Calibration>,
) -> Result<(), String> {
    let r = mill::sensitivity::write_report(dir, plan, runs, calibration)?;
    println!("{}", r.table);
    for f in r.files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn write_budget(
    run: &std::path::Path,
    bands: Option<&std::path::Path>,
    sensitivity: Option<&std::path::Path>,
    readme: Option<&std::path::Path>,
    out: Option<PathBuf>,
) -> Result<(), String> {
    use mill::budget;
    let bands = bands.map(budget::Bands::read).transpose()?;
    let b = budget::budget(run, bands.as_ref(), sensitivity)?;
    let dir = out.unwrap_or_else(|| run.to_path_buf());
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let files = budget::write(&dir, &b)?;
    print!("{}", budget::markdown(&b));
    if let Some(p) = readme {
        let text =
            std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        let new = budget::replace_block(&text, &budget::table(&b))
            .map_err(|e| format!("{}: {e}", p.display()))?;
        breakage_driver::files::write_whole(p, &new)?;
        println!("wrote the table into {}", p.display());
    }
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// `sweep --collect DIR`: the table and pictures of an exported sweep's runs.
fn collect_sweep(dir: &std::path::Path) -> Result<(), String> {
    let (meta, rows) = mill::sweep::collect(dir)?;
    let done = rows.iter().filter(|r| r.figures.is_ok()).count();
    println!(
        "{} sweep collected from {}: {done} of {} runs complete",
        meta.key,
        dir.display(),
        rows.len()
    );
    for (name, value) in meta.runs.iter().zip(&meta.values) {
        println!(
            "  run {name} ({} = {value}): {}",
            meta.key,
            mill::sweep::status(dir, name)
        );
    }
    report_sweep(dir, &meta.key, &rows)
}

/// Writes a sweep's sweep.csv and pictures into `dir` and prints its table.
fn report_sweep(dir: &std::path::Path, key: &str, rows: &[mill::sweep::Row]) -> Result<(), String> {
    let short = key.rsplit('.').next().unwrap_or(key);
    let is_speed = key == "mill.speed";
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let table = mill::sweep::table(key, rows);
    std::fs::write(dir.join("sweep.csv"), &table)
        .map_err(|e| format!("cannot write sweep.csv: {e}"))?;
    let best = mill::sweep::best_surface_per_work(rows);
    let ok: Vec<_> = rows
        .iter()
        .filter_map(|r| r.figures.as_ref().ok().map(|f| (r.value, f.clone())))
        .collect();
    // Gaps are read in mm.
    let x_scale = if key == "mill.gap" { 1e3 } else { 1.0 };
    let xs: Vec<f64> = ok.iter().map(|(v, _)| x_scale * *v).collect();
    let figs: Vec<_> = ok.iter().map(|(_, f)| f.clone()).collect();
    let best_ok = best.and_then(|b| ok.iter().position(|(v, _)| *v == rows[b].value));
    let label = if key == "mill.gap" {
        "gap [mm]".to_string()
    } else if is_speed {
        "peripheral speed U [m/s]".to_string()
    } else {
        key.to_string()
    };
    let files = mill::plots::write_sweep(dir, &label, &xs, &figs, best_ok)?;
    println!(
        "{:>10} {:>8} {:>8} {:>9} {:>10} {:>11} {:>12} {:>14} {:>10} {:>9} {:>7}",
        short,
        "basis",
        "B",
        "D50 [um]",
        "E [kWh/t]",
        "dS [m2/kg]",
        "dS/W [cm2/J]",
        "dS/Wall [cm2/J]",
        "U/c",
        "balance",
        "milled"
    );
    for r in rows {
        match &r.figures {
            Ok(f) => println!(
                "{:>10.4e} {:>8} {:>8.4} {:>9.1} {:>10.4} {:>11.3} {:>12.2} {:>14.2} {:>10.3e} {:>9.2e} {:>7}",
                r.value,
                if f.headline.steady { "steady" } else { "run" },
                f.headline.product_b,
                f.headline.d50_m * 1e6,
                f.headline.specific_energy_kwh_per_t,
                f.headline.new_surface_m2_per_kg,
                1e4 * f.headline.new_surface_per_work_m2_per_j,
                1e4 * f.new_surface_per_total_work_m2_per_j,
                f.speed_over_wave_speed,
                f.balance_error,
                if f.milled { "yes" } else { "no" }
            ),
            Err(e) => println!("{:>10.4e} failed: {e}", r.value),
        }
    }
    if let Some(b) = best {
        println!(
            "most new surface per unit moment work (among runs the rollers mill) at {short} = {} ({:.4} cm2/J)",
            rows[b].value,
            1e4 * rows[b]
                .figures
                .as_ref()
                .map(|f| f.headline.new_surface_per_work_m2_per_j)
                .unwrap_or(f64::NAN)
        );
    }
    if is_speed {
        println!(
            "note: the breakage model is rate independent; any speed effect here is inertial \
             (U/c is the measure; below about 0.01 a trend is numerical)"
        );
    }
    println!("wrote {}", dir.join("sweep.csv").display());
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
