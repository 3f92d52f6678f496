//! The material-point driver (`breakage run`, any UMAT): a scene of stages (oedometric,
//! isotropic, triaxial, raw strain paths), the UMAT it calls, its run, CSV output and
//! pictures, and the piston-die series built on it; [`run_point`] runs a scene and writes
//! its files.

pub mod material;
pub mod output;
pub mod piston;
pub mod plots;
pub mod run;
pub mod scene;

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

/// `summary.json` of a point run: the title, the counts, and the last row of `point.csv`
/// keyed by its column names (the same numbers, as the CSV prints them).
fn point_summary(
    scene: &scene::Scene,
    csv: &str,
    rows: usize,
    stats: &run::RunStats,
    seconds: f64,
) -> String {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let last = lines.next_back().unwrap_or("");
    let end: serde_json::Map<String, serde_json::Value> = header
        .iter()
        .zip(last.split(','))
        .map(|(k, v)| {
            let v = v
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map_or(serde_json::Value::Null, |v| serde_json::json!(v));
            (k.trim().to_string(), v)
        })
        .collect();
    let summary = serde_json::json!({
        "title": scene.title,
        "rows": rows,
        "increments": stats.increments,
        "cuts": stats.cuts,
        "pnewdt_cuts": stats.pnewdt_cuts,
        "end": end,
        "wall_s": seconds,
    });
    serde_json::to_string_pretty(&summary).unwrap_or_default()
}

/// Runs `scene` through `umat` and writes `point.csv`, `report.txt`, `summary.json` and the
/// plots into `dir`. Nothing is written unless the whole run succeeds; the CSV is written to a
/// temporary name and renamed.
pub fn run_point(
    scene: &scene::Scene,
    umat: &material::Umat,
    opts: &run::RunOptions,
    dir: &Path,
    plots: bool,
) -> Result<PointOutput, String> {
    let t0 = std::time::Instant::now();
    let (rows, stats) = run::run(scene, umat, opts, |_, _| {})?;
    let seconds = t0.elapsed().as_secs_f64();
    let report = output::report(scene, &rows, &stats, umat, seconds);
    let layout = umat.breakage_layout(scene);
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let csv = dir.join("point.csv");
    let tmp = dir.join("point.csv.partial");
    let table = output::csv(scene, &rows, layout);
    std::fs::write(&tmp, &table).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &csv).map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
    std::fs::write(dir.join("report.txt"), &report)
        .map_err(|e| format!("cannot write the report: {e}"))?;
    std::fs::write(
        dir.join("summary.json"),
        point_summary(scene, &table, rows.len(), &stats, seconds),
    )
    .map_err(|e| format!("cannot write summary.json: {e}"))?;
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
