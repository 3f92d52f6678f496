//! Parameter studies: one scene run for several values of one key, in parallel.

use super::material::Vumat;
use super::outcome::Figures;
use super::run::Progress;
use super::scene::MillScene;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Default gap values (m).
pub const GAPS: [f64; 7] = [0.5e-3, 0.75e-3, 1.0e-3, 1.25e-3, 1.5e-3, 2.0e-3, 2.5e-3];
/// Default speed values (m/s).
pub const SPEEDS: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0];

/// The scenes of a sweep: `base` with `key` set to each of `values`, titled by the value.
pub fn scenes(base: &MillScene, key: &str, values: &[f64]) -> Result<Vec<MillScene>, String> {
    values
        .iter()
        .map(|&v| {
            let mut s = base.clone();
            s.set(key, &format!("{v:e}"))?;
            s.title = format!("{} ({key} = {v})", base.title);
            Ok(s)
        })
        .collect()
}

/// Runs `scenes` in parallel (a scene on all threads is given one each when there are
/// several), each in its own directory (`dirs[k]`), and resumes: a run whose directory
/// holds its complete summary of this scene (its `scene.toml` the same) is not run again
/// (its figures are read back), one whose directory holds a checkpoint of this scene
/// continues from it, the others start; every run writes its checkpoints (`stop` ends them
/// all with their checkpoints written) and its outputs into its directory as it ends.
/// Returns each run's figures, or why it has none, and how many runs were interrupted.
pub fn run_scenes(
    scenes: &[MillScene],
    vumat: &Vumat,
    progress: &(dyn Fn(usize, Progress) + Sync),
    dirs: &[PathBuf],
    stop: Option<&std::sync::atomic::AtomicBool>,
    plots: bool,
) -> (Vec<Result<Figures, String>>, usize) {
    assert_eq!(dirs.len(), scenes.len(), "a directory for each scene");
    let mut scenes = scenes.to_vec();
    let several = scenes.len() > 1;
    for s in &mut scenes {
        if s.solver.threads == 0 && several {
            s.solver.threads = 1;
        }
    }
    let interrupted = std::sync::atomic::AtomicUsize::new(0);
    let figures = scenes
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let dir = &dirs[k];
            let ck = dir.join(super::checkpoint::FILE);
            (|| -> Result<Figures, String> {
                let resume = if ck.exists() {
                    let (h, payload) = super::checkpoint::read(&ck)?;
                    if let Some(why) = super::run::checkpoint_mismatch(&h, s, vumat) {
                        return Err(format!("{}: {why}", ck.display()));
                    }
                    Some(payload)
                } else {
                    // Complete, and of this very scene (its scene.toml as run).
                    let same_scene = toml::to_string(s)
                        .ok()
                        .zip(std::fs::read_to_string(dir.join("scene.toml")).ok())
                        .is_some_and(|(a, b)| a == b);
                    let done = std::fs::read_to_string(dir.join("summary.json"))
                        .ok()
                        .filter(|_| same_scene)
                        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                        .filter(|v| v.get("interrupted_at_s").is_none());
                    if let Some(v) = done {
                        progress(
                            k,
                            Progress {
                                time: v["time_s"].as_f64().unwrap_or(0.0),
                                fraction: 1.0,
                                steps: v["steps"].as_u64().unwrap_or(0),
                            },
                        );
                        return Figures::from_json(&v);
                    }
                    None
                };
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                let keeping = super::run::Keeping {
                    checkpoint: Some(ck.clone()),
                    stop,
                    resume,
                    pictures: plots,
                };
                let r = super::run::run_kept(s, vumat, &mut |p| progress(k, p), &keeping)?;
                let w = super::outputs::write_outputs(dir, &r, plots)?;
                if let Some(t) = r.interrupted {
                    interrupted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    return Err(format!(
                        "interrupted at t = {t:.4} s (run the study again to continue it)"
                    ));
                }
                let _ = std::fs::remove_file(&ck);
                if let Some(e) = &r.failure {
                    return Err(e.clone());
                }
                Ok(Figures::of(&w.summary))
            })()
        })
        .collect();
    (figures, interrupted.into_inner())
}

/// One row of a sweep's table: the value and its run's figures, or why there are none.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The value of the swept key.
    pub value: f64,
    /// The figures, or why the run gave none.
    pub figures: Result<Figures, String>,
}

/// The index of the row with the most new surface per unit moment work, among the runs
/// where the rollers mill (do more work than the feed pressure and gravity): where they do
/// not, the ratio's small denominator is the feed's doing, not the mill's.
pub fn best_surface_per_work(rows: &[Row]) -> Option<usize> {
    best_index(rows.iter().map(|r| {
        r.figures
            .as_ref()
            .ok()
            .map(|f| (f.milled, f.headline.new_surface_per_work_m2_per_j))
    }))
}

/// The index of the largest finite value among the items marked eligible.
fn best_index(items: impl Iterator<Item = Option<(bool, f64)>>) -> Option<usize> {
    items
        .enumerate()
        .filter_map(|(k, it)| {
            it.filter(|&(ok, v)| ok && v.is_finite())
                .map(|(_, v)| (k, v))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The sweep's summary table (CSV).
pub fn table(key: &str, rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut o = format!(
        "{key},status,basis,product_B,D50_um,D80_um,reduction_ratio,specific_energy_J_per_kg,specific_energy_kWh_per_t,new_surface_m2_per_kg,new_surface_per_work_cm2_per_J,new_surface_per_total_work_cm2_per_J,milled,breakage_share_of_work,throughput_kg_per_s_per_m,throughput_classical_kg_per_s_per_m,mean_moment_N_m_per_m,speed_over_wave_speed,kinetic_over_internal,balance_error,wall_s\n"
    );
    for r in rows {
        match &r.figures {
            Ok(f) => {
                let h = &f.headline;
                let _ = writeln!(
                    o,
                    "{:e},ok,{},{:.5},{:.2},{:.2},{:.4},{:.2},{:.5},{:.5},{:.4},{:.4},{},{:.5},{:.5},{:.5},{:.5},{:.4e},{:.4e},{:.3e},{:.2}",
                    r.value,
                    if h.steady { "steady" } else { "whole_run" },
                    h.product_b,
                    h.d50_m * 1e6,
                    h.d80_m * 1e6,
                    f.feed_d80_m / h.d80_m,
                    h.specific_energy_kwh_per_t * super::figures::J_PER_KG_PER_KWH_PER_T,
                    h.specific_energy_kwh_per_t,
                    h.new_surface_m2_per_kg,
                    1e4 * h.new_surface_per_work_m2_per_j,
                    1e4 * f.new_surface_per_total_work_m2_per_j,
                    f.milled,
                    f.breakage_share_of_work,
                    f.throughput_kg_per_s_per_m,
                    f.throughput_classical_kg_per_s_per_m,
                    f.mean_moment_n_m_per_m,
                    f.speed_over_wave_speed,
                    f.kinetic_over_internal,
                    f.balance_error,
                    f.wall_s
                );
            }
            Err(e) => {
                let _ = writeln!(o, "{:e},\"failed: {}\"", r.value, e.replace('"', "'"));
            }
        }
    }
    o
}

/// What `sweep --export` writes beside the scenes, for `--collect` (`sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exported {
    /// The swept key (dotted).
    pub key: String,
    /// The values, in run order.
    pub values: Vec<f64>,
    /// Each run's name: its scene is NAME.toml, its output directory NAME.
    pub runs: Vec<String>,
    /// Whether the runs draw their own pictures.
    pub plots: bool,
}

/// Writes one complete scene per value (`000.toml`, …), `sweep.json`, a Slurm array job
/// (`slurm.sh`: `breakage mill DIR/NNN.toml --out DIR/NNN`, one task a value) and a local
/// runner (`run_local.sh`, `xargs -P`) into `dir`. Returns the files written.
pub fn export(
    dir: &Path,
    base: &MillScene,
    key: &str,
    values: &[f64],
    plots: bool,
) -> Result<Vec<PathBuf>, String> {
    let scenes = scenes(base, key, values)?;
    let (runs, mut files) = export_scenes(
        dir,
        &scenes,
        &format!("The {key} sweep"),
        &format!("breakage sweep --collect {}", dir.display()),
        plots,
    )?;
    let meta = Exported {
        key: key.to_string(),
        values: values.to_vec(),
        runs,
        plots,
    };
    let p = dir.join("sweep.json");
    crate::files::write_whole(
        &p,
        &serde_json::to_string_pretty(&meta).map_err(|e| e.to_string())?,
    )?;
    files.push(p);
    Ok(files)
}

/// Writes one complete scene per run (`000.toml`, …), a Slurm array job (`slurm.sh`:
/// `breakage mill DIR/NNN.toml --out DIR/NNN`, one task a run) and a local runner
/// (`run_local.sh`, `xargs -P`) into `dir`, for a study named `what` (a sentence's subject,
/// "The mill.gap sweep") that `collect` (a command) gathers. Returns the runs' names and
/// the files written.
pub fn export_scenes(
    dir: &Path,
    scenes: &[MillScene],
    what: &str,
    collect: &str,
    plots: bool,
) -> Result<(Vec<String>, Vec<PathBuf>), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let abs = std::fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let runs: Vec<String> = (0..scenes.len()).map(|k| format!("{k:03}")).collect();
    let mut files = Vec::new();
    let mut put = |name: &str, text: &str| -> Result<(), String> {
        let p = dir.join(name);
        crate::files::write_whole(&p, text)?;
        files.push(p);
        Ok(())
    };
    for (s, name) in scenes.iter().zip(&runs) {
        let text = toml::to_string(s).map_err(|e| e.to_string())?;
        put(
            &format!("{name}.toml"),
            &format!(
                "# {}\n# breakage mill {name}.toml --out {name}\n{text}",
                s.title
            ),
        )?;
    }
    let no_plots = if plots { "" } else { " --no-plots" };
    put(
        "slurm.sh",
        &format!(
            "#!/bin/bash\n\
             # {what} on a Slurm cluster: one array task a run.\n\
             #   sbatch slurm.sh        then, when all tasks are done,\n\
             #   {collect}\n\
             # BREAKAGE names the program (default: breakage on PATH); BREAKAGE_SWEEP_DIR\n\
             # the directory if it has moved.\n\
             # A task that reaches its time limit, or is preempted, is sent SIGTERM two\n\
             # minutes before (--signal): the run writes its checkpoint and ends with status\n\
             # 75, and the task asks to be requeued; a task that starts where a checkpoint is\n\
             # continues from it (breakage mill --restart), one that finished is skipped.\n\
             #SBATCH --job-name=breakage-sweep\n\
             #SBATCH --array=0-{last}\n\
             #SBATCH --cpus-per-task=2\n\
             #SBATCH --time=02:00:00\n\
             #SBATCH --signal=B:TERM@120\n\
             #SBATCH --requeue\n\
             #SBATCH --open-mode=append\n\
             #SBATCH --output=slurm-%A_%a.log\n\
             set -uo pipefail\n\
             DIR=\"${{BREAKAGE_SWEEP_DIR:-{abs}}}\"\n\
             N=$(printf %03d \"$SLURM_ARRAY_TASK_ID\")\n\
             B=\"${{BREAKAGE:-breakage}}\"\n\
             if [ -f \"$DIR/$N/checkpoint.bin\" ]; then\n  \
               set -- mill --restart \"$DIR/$N\"\n\
             elif [ -f \"$DIR/$N/summary.json\" ]; then\n  \
               echo \"run $N is complete\"; exit 0\n\
             else\n  \
               set -- mill \"$DIR/$N.toml\" --out \"$DIR/$N\"{no_plots} --set solver.threads=\"${{SLURM_CPUS_PER_TASK:-0}}\"\n\
             fi\n\
             \"$B\" \"$@\" >> \"$DIR/$N.log\" 2>&1 &\n\
             PID=$!\n\
             # The signal reaches this shell (B:); pass it on and wait for the run to end.\n\
             trap 'kill -TERM \"$PID\" 2>/dev/null' TERM INT\n\
             STATUS=0\n\
             while :; do\n  \
               wait \"$PID\"; STATUS=$?\n  \
               kill -0 \"$PID\" 2>/dev/null || break\n\
             done\n\
             # If the trap cut the last wait short, the run's own status is still there.\n\
             wait \"$PID\" 2>/dev/null; S=$?; [ \"$S\" -ne 127 ] && STATUS=$S\n\
             if [ \"$STATUS\" -eq 75 ]; then\n  \
               echo \"run $N interrupted: its checkpoint is written; requeueing the task\"\n  \
               scontrol requeue \"${{SLURM_ARRAY_JOB_ID:-$SLURM_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}\"\n\
             fi\n\
             exit \"$STATUS\"\n",
            last = runs.len() - 1,
            abs = abs.display(),
        ),
    )?;
    put(
        "run_local.sh",
        &format!(
            "#!/bin/sh\n\
             # {what} on this machine, JOBS runs at a time (default: one a core), each\n\
             # on one thread; then: {collect}\n\
             # With GNU parallel instead:\n\
             #   parallel breakage mill {{}}.toml --out {{}}{no_plots} ::: {list}\n\
             set -eu\n\
             cd \"$(dirname \"$0\")\"\n\
             JOBS=\"${{JOBS:-$(nproc)}}\"\n\
             printf '%s\\n' {list} |\n  \
             # Run again, it skips the runs that are complete and continues the interrupted\n\
             # ones from their checkpoints (Ctrl-C stops every run with its checkpoint).\n\
             xargs -P \"$JOBS\" -I{{}} sh -c 'if [ -f {{}}/checkpoint.bin ]; then set -- mill --restart {{}}; elif [ -f {{}}/summary.json ]; then exit 0; else set -- mill {{}}.toml --out {{}}{no_plots} --set solver.threads=1; fi; \"$0\" \"$@\" >> {{}}.log 2>&1; s=$?; [ $s -eq 0 ] || {{ echo \"run {{}} ended with status $s (75: interrupted, run again to continue): see {{}}.log\"; exit 255; }}' \"${{BREAKAGE:-breakage}}\"\n",
            list = runs.join(" "),
        ),
    )?;
    #[cfg(unix)]
    for f in ["slurm.sh", "run_local.sh"] {
        use std::os::unix::fs::PermissionsExt;
        let p = dir.join(f);
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))
            .map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok((runs, files))
}

/// Where an exported sweep's run stands.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It ended (its summary is there and it was not interrupted).
    Complete,
    /// It was interrupted at this simulated time (s) and its checkpoint continues it:
    /// stopped by a signal (its summary holds the run so far) or killed (no summary).
    Interrupted(f64),
    /// It started but left neither a summary nor a checkpoint (it failed, or runs now).
    Unfinished,
    /// It never started (no log, no output).
    NeverStarted,
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunStatus::Complete => write!(f, "complete"),
            RunStatus::Interrupted(t) => write!(
                f,
                "interrupted at t = {t:.4} s (its checkpoint continues it: slurm.sh or run_local.sh again)"
            ),
            RunStatus::Unfinished => write!(f, "started, not finished (failed or still running: see its log)"),
            RunStatus::NeverStarted => write!(f, "never started"),
        }
    }
}

/// Where run `name` of the exported sweep in `dir` stands.
pub fn status(dir: &Path, name: &str) -> RunStatus {
    let run = dir.join(name);
    if let Ok((h, _)) = super::checkpoint::read(&run.join(super::checkpoint::FILE)) {
        return RunStatus::Interrupted(h.time);
    }
    if let Ok(t) = std::fs::read_to_string(run.join("summary.json")) {
        return match serde_json::from_str::<serde_json::Value>(&t)
            .ok()
            .and_then(|v| v.get("interrupted_at_s").and_then(|x| x.as_f64()))
        {
            Some(t) => RunStatus::Interrupted(t),
            None => RunStatus::Complete,
        };
    }
    if run.exists() || dir.join(format!("{name}.log")).exists() {
        RunStatus::Unfinished
    } else {
        RunStatus::NeverStarted
    }
}

/// The figures of run `name` of the exported study in `dir` (its `NAME/summary.json`), or
/// why it has none: never started, interrupted, failed.
pub fn read_run(dir: &Path, name: &str) -> Result<Figures, String> {
    let p = dir.join(name).join("summary.json");
    match status(dir, name) {
        RunStatus::Complete | RunStatus::Unfinished => {}
        s => return Err(format!("run {name}: {s}")),
    }
    std::fs::read_to_string(&p)
        .map_err(|e| {
            format!(
                "no summary {} ({e}): the run did not finish, see {}.log",
                p.display(),
                dir.join(name).display()
            )
        })
        .and_then(|t| {
            serde_json::from_str::<serde_json::Value>(&t)
                .map_err(|e| format!("{}: {e}", p.display()))
        })
        .and_then(|v| Figures::from_json(&v).map_err(|e| format!("{}: {e}", p.display())))
}

/// Reads an exported sweep's runs back: `sweep.json` and each run's `summary.json`. A run
/// that is not complete (never started, interrupted, failed) is a failed row that says so.
pub fn collect(dir: &Path) -> Result<(Exported, Vec<Row>), String> {
    let meta_path = dir.join("sweep.json");
    let text = std::fs::read_to_string(&meta_path).map_err(|e| {
        format!(
            "cannot read {}: {e} (is {} a directory written by sweep --export?)",
            meta_path.display(),
            dir.display()
        )
    })?;
    let meta: Exported =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", meta_path.display()))?;
    if meta.values.len() != meta.runs.len() {
        return Err(format!(
            "{}: {} values for {} runs",
            meta_path.display(),
            meta.values.len(),
            meta.runs.len()
        ));
    }
    let rows = meta
        .values
        .iter()
        .zip(&meta.runs)
        .map(|(&value, name)| Row {
            value,
            figures: read_run(dir, name),
        })
        .collect();
    Ok((meta, rows))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_optimum_ignores_runs_the_rollers_do_not_mill() {
        let items = [
            Some((true, 1.0)),
            Some((true, 3.0)),
            Some((false, 50.0)),
            None,
            Some((true, f64::NAN)),
            Some((true, 2.0)),
        ];
        assert_eq!(super::best_index(items.into_iter()), Some(1));
        assert_eq!(
            super::best_index([Some((false, 1.0)), None].into_iter()),
            None
        );
    }
}
