//! `breakage`: the command-line driver of the breakage-mechanics material.
//!
//! For now one subcommand, `point`: a built-in oedometric compression of quartz sand at a
//! single material point, through the library's ABAQUS `umat_` entry (the C ABI).

mod umat;

use clap::{Parser, Subcommand};
use umat::{Increment, MaterialPoint};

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
    /// Built-in oedometric (uniaxial-strain) compression of quartz sand at one material
    /// point, through the UMAT; prints p, q and B.
    Point {
        /// Final axial strain (compression, e.g. 0.2 for 20 %).
        #[arg(long, default_value_t = 0.2)]
        strain: f64,
        /// Number of increments.
        #[arg(long, default_value_t = 100)]
        steps: usize,
        /// Print every n-th increment.
        #[arg(long, default_value_t = 10)]
        every: usize,
    },
}

fn main() {
    let cli = Cli::parse();
    match cli.command {
        Command::Point {
            strain,
            steps,
            every,
        } => {
            if let Err(e) = oedometer(strain, steps, every.max(1)) {
                eprintln!("breakage point: {e}");
                std::process::exit(1);
            }
        }
    }
}

fn oedometer(strain: f64, steps: usize, every: usize) -> Result<(), String> {
    if !(strain.is_finite() && strain > 0.0 && strain < 0.9) {
        return Err(format!(
            "--strain {strain}: give a compressive axial strain in (0, 0.9)"
        ));
    }
    if steps == 0 {
        return Err("--steps must be at least 1".into());
    }
    let par = breakage::model::Params::quartz_sand();
    println!(
        "breakage {}: oedometric compression of quartz sand (illustrative parameters)",
        breakage::VERSION
    );
    println!(
        "K = {:.3e} Pa, G = {:.3e} Pa, Ec = {:.3e} J/m3, M = {}, omega = {} deg, theta = {}; p_cr = {:.3} MPa",
        par.k,
        par.g,
        par.ec,
        par.m,
        par.omega_deg,
        par.theta,
        par.crushing_pressure() / 1e6
    );
    let mut point = MaterialPoint::new(breakage::ffi::umat_, par.to_array().to_vec(), 3, 3, 9);
    let d = strain / steps as f64;
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>9} {:>12} {:>12} {:>5}",
        "incr", "eps_a [%]", "p [MPa]", "q [MPa]", "B [-]", "Psi [J/m3]", "D [J/m3]", "iter"
    );
    for k in 1..=steps {
        let dstran = [-d, 0.0, 0.0, 0.0, 0.0, 0.0];
        if let Increment::CutBack(f) = point.increment(&dstran, 1.0 / steps as f64) {
            return Err(format!(
                "increment {k}: the material asked for a smaller increment (PNEWDT = {f}); use more --steps"
            ));
        }
        if k % every == 0 || k == steps {
            let s = &point.stress;
            // Compression-positive invariants from the tension-positive ABAQUS stress.
            let p = -(s[0] + s[1] + s[2]) / 3.0;
            let dev = [s[0] + p, s[1] + p, s[2] + p];
            let q = (1.5
                * (dev.iter().map(|v| v * v).sum::<f64>()
                    + 2.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])))
                .sqrt();
            println!(
                "{:>6} {:>10.3} {:>10.4} {:>10.4} {:>9.5} {:>12.5e} {:>12.5e} {:>5}",
                k,
                100.0 * d * k as f64,
                p / 1e6,
                q / 1e6,
                point.statev[0],
                point.sse,
                point.spd,
                point.statev[8]
            );
        }
    }
    Ok(())
}
