//! The breakage driver: the roller-mill explicit finite-element solver (`mill`, any VUMAT)
//! and a single-material-point driver for any ABAQUS UMAT (the built-in breakage material
//! by default), both driven by TOML scenes.

pub mod band;
pub mod convergence;
pub mod energy_size;
pub mod fit;
pub mod library;
pub mod mill;
pub mod output;
pub mod piston;
pub mod plots;
pub mod run;
pub mod scene;
pub mod umat;

use std::path::{Path, PathBuf};

/// What a finished point run wrote.
pub struct PointOutput {
    /// The CSV table.
    pub csv: PathBuf,
    /// The report (also printed).
    pub report: String,
    /// The plots.
    pub plots: Vec<PathBuf>,
    /// The rows.
    pub rows: Vec<run::Row>,
    /// The counts.
    pub stats: run::RunStats,
}

/// Runs `scene` through `umat` and writes `point.csv`, `report.txt` and the plots into
/// `dir`. Nothing is written unless the whole run succeeds; the CSV is written to a
/// temporary name and renamed.
pub fn run_point(
    scene: &scene::Scene,
    umat: &umat::Umat,
    opts: &run::RunOptions,
    dir: &Path,
    plots: bool,
) -> Result<PointOutput, String> {
    let t0 = std::time::Instant::now();
    let (rows, stats) = run::run(scene, umat, opts, |_, _| {})?;
    let seconds = t0.elapsed().as_secs_f64();
    let report = output::report(scene, &rows, &stats, umat, seconds);
    let layout = output::breakage_layout(scene, umat);
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let csv = dir.join("point.csv");
    let tmp = dir.join("point.csv.partial");
    std::fs::write(&tmp, output::csv(scene, &rows, layout))
        .map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &csv).map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
    std::fs::write(dir.join("report.txt"), &report)
        .map_err(|e| format!("cannot write the report: {e}"))?;
    let plots = if plots {
        plots::write_all(dir, scene, &rows, layout)?
    } else {
        Vec::new()
    };
    Ok(PointOutput {
        csv,
        report,
        plots,
        rows,
        stats,
    })
}
