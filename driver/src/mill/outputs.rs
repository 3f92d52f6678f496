//! The files a finished mill run writes into its directory: mill.csv, summary.json,
//! report.txt, scene.toml, and where asked for or made, the budget, the pictures, the end
//! state and the VTK series.

use super::{budget, checkpoint, plots, report, run, summary, vtk};
use std::path::{Path, PathBuf};

/// What `write_outputs` wrote.
pub struct Written {
    /// The summary.
    pub summary: summary::Summary,
    /// The text report (also in `report.txt`).
    pub report: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

/// Writes `mill.csv` (time series), `summary.json`, `report.txt`, the scene as run
/// (`scene.toml`), a window's last state (`end_state.bin`, for `run.start_from`), if asked
/// the pictures, and the ParaView frames (`vtk/mill.pvd` and its
/// files) where the run kept any, into `dir`.
pub fn write_outputs(dir: &Path, r: &run::MillRun, pictures: bool) -> Result<Written, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let summary = summary::summarize(r)?;
    let text = report::text(r, &summary);
    let mut files = Vec::new();
    for (name, body) in [
        ("mill.csv", report::csv(r)),
        (
            "summary.json",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
        ),
        ("report.txt", text.clone()),
        (
            "scene.toml",
            toml::to_string(&r.scene).map_err(|e| e.to_string())?,
        ),
    ] {
        let p = dir.join(name);
        crate::files::write_whole(&p, &body)?;
        files.push(p);
    }
    if let Some(b) = &summary.budget {
        let b = budget::Budget {
            run: dir.display().to_string(),
            ..b.clone()
        };
        files.extend(budget::write(dir, &b)?);
    }
    if pictures {
        files.extend(plots::write_run(dir, r, &summary)?);
    }
    if let Some((header, bytes)) = &r.end_state {
        let p = dir.join(run::END_STATE);
        checkpoint::write(&p, header, bytes)?;
        files.push(p);
    }
    if !r.frames.is_empty() {
        files.extend(vtk::write_series(&dir.join("vtk"), &r.scene, &r.frames)?);
    }
    Ok(Written {
        summary,
        report: text,
        files,
    })
}
