//! `breakage`: the command-line driver of the breakage-mechanics material.

use breakage_driver::run::RunOptions;
use breakage_driver::scene::{Convention, Scene};
use breakage_driver::umat::Umat;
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

#[derive(Subcommand)]
enum Command {
    /// Drive one material point through a scene (TOML; see the README for the schema). With
    /// no scene, the built-in default: oedometric compression of quartz sand to 20 %.
    /// Writes point.csv, report.txt and SVG plots into the output directory.
    Point {
        /// The scene file; omit for the built-in default scene.
        scene: Option<PathBuf>,
        /// Output directory [default: out/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Drive this ABAQUS UMAT shared library instead of the built-in material (PROPS and
        /// NSTATV come from the scene).
        #[arg(long)]
        umat: Option<PathBuf>,
        /// The UMAT's symbol in that library.
        #[arg(long, default_value = "umat_")]
        symbol: String,
        /// Check DDSDDE against central differences at every increment.
        #[arg(long)]
        check_tangent: bool,
        /// Write strains and stresses compression positive (soil notation), whatever the
        /// scene says.
        #[arg(long)]
        soil: bool,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
        /// Print the built-in default scene and exit.
        #[arg(long)]
        print_default: bool,
    },
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Point {
            scene,
            out,
            umat,
            symbol,
            check_tangent,
            soil,
            no_plots,
            print_default,
        } => {
            if print_default {
                print!("{}", breakage_driver::scene::DEFAULT_SCENE);
                return;
            }
            point(scene, out, umat, &symbol, check_tangent, soil, !no_plots)
        }
    };
    if let Err(e) = result {
        eprintln!("breakage: {e}");
        std::process::exit(1);
    }
}

fn point(
    scene_path: Option<PathBuf>,
    out: Option<PathBuf>,
    umat: Option<PathBuf>,
    symbol: &str,
    check_tangent: bool,
    soil: bool,
    plots: bool,
) -> Result<(), String> {
    let (mut scene, stem) = match &scene_path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let scene = Scene::from_toml(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            (
                scene,
                p.file_stem()
                    .map_or("point".into(), |s| s.to_string_lossy().into_owned()),
            )
        }
        None => (Scene::builtin_default(), "point".to_string()),
    };
    if soil {
        scene.convention = Convention::Soil;
    }
    let umat = match &umat {
        Some(path) => Umat::load(path, symbol)?,
        None => Umat::builtin(),
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(stem));
    let opts = RunOptions { check_tangent };
    let result = breakage_driver::run_point(&scene, &umat, &opts, &dir, plots)?;
    print!("{}", result.report);
    println!("wrote {}", result.csv.display());
    for p in &result.plots {
        println!("wrote {}", p.display());
    }
    Ok(())
}
