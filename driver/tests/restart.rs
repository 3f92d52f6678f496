//! Long runs lose nothing: `breakage mill` writes checkpoints, ends cleanly on SIGTERM or
//! SIGINT (status 75, the checkpoint written), and `breakage mill --restart DIR` continues
//! the run so that every file it writes is the uninterrupted run's, bit for bit, but the
//! wall times: on 1 and 2 threads, stopped by SIGTERM, and killed by SIGKILL between
//! checkpoints. A checkpoint of another scene, another format, truncated or altered is
//! refused with its reason, and nothing is overwritten.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The exit status of an interrupted run.
const INTERRUPTED: i32 = 75;

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The scene keys of the runs: the default scene (continuous feed) on a coarse mesh for
/// 8 ms, a checkpoint every 0.5 ms of simulated time and none by the clock.
fn scene_sets() -> Vec<String> {
    [
        "run.end_time=0.008",
        "mesh.across=4",
        "mesh.along=32",
        "run.checkpoint_interval=0.0005",
        "run.checkpoint_wall=0",
    ]
    .iter()
    .flat_map(|kv| ["--set".to_string(), kv.to_string()])
    .collect()
}

/// `breakage mill` of [`scene_sets`] on `threads`, ParaView frames on, into `dir`.
fn args(threads: usize, dir: &Path) -> Vec<String> {
    let mut a = vec!["mill".to_string()];
    a.extend(scene_sets());
    a.extend(
        [
            "--set",
            &format!("solver.threads={threads}"),
            "--vtk",
            "--vtk-interval",
            "0.001",
            "--out",
        ]
        .map(String::from),
    );
    a.push(dir.display().to_string());
    a
}

fn spawn(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn run(args: &[String]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Waits until the run in `dir` has written `n` checkpoints after `since` (by the
/// checkpoint's modification), or has ended.
fn wait_for_checkpoints(child: &mut Child, dir: &Path, n: usize) -> bool {
    let path = dir.join("checkpoint.bin");
    let mut seen = 0;
    let mut last = None;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if let Ok(m) = std::fs::metadata(&path).and_then(|m| m.modified()) {
            if last != Some(m) {
                last = Some(m);
                seen += 1;
                if seen >= n {
                    return true;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no checkpoint in {}", dir.display());
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on the child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

/// Starts `args`, sends `sig` once the run in `watch` has written `n` checkpoints, and
/// returns its standard error after checking that it ended as interrupted (status 75).
fn interrupt(args: &[String], watch: &Path, n: usize, sig: i32) -> String {
    let mut child = spawn(args);
    assert!(
        wait_for_checkpoints(&mut child, watch, n),
        "the run ended first"
    );
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(INTERRUPTED), "{err}");
    err
}

/// `breakage mill --restart dir`, which must finish (status 0).
fn restarted(dir: &Path) {
    let (code, err) = run(&["mill".into(), "--restart".into(), dir.display().to_string()]);
    assert_eq!(code, 0, "{err}");
}

/// Every file a run wrote, by its path under `dir`, with the wall times taken out.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            let bytes = std::fs::read(&p).unwrap();
            let bytes = if name == "summary.json" || name == "report.txt" {
                String::from_utf8(bytes)
                    .unwrap()
                    .lines()
                    .filter(|l| {
                        !(l.contains("\"wall_s\"")
                            || l.contains("element_updates_per_s")
                            || l.starts_with("Run: ")
                            || l.starts_with("  time: "))
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes()
            } else {
                bytes
            };
            out.push((name, bytes));
        }
    }
    out.sort();
    out
}

fn same(a: &Path, b: &Path) {
    let (x, y) = (outputs(a), outputs(b));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "{} and {}", a.display(), b.display());
    for (f, g) in x.iter().zip(&y) {
        assert!(
            f.1 == g.1,
            "{} differs between {} and {}",
            f.0,
            a.display(),
            b.display()
        );
    }
}

/// The ALE window continues as the Lagrangian column does: interrupted after its second
/// checkpoint and restarted, it writes the uninterrupted run's files (its remaps' counts
/// and the mesh's places are in the checkpoint).
#[test]
fn an_interrupted_window_run_restarted_writes_the_uninterrupted_runs_files() {
    let window = |dir: &Path| {
        let mut a = args(2, dir);
        let out = a.split_off(a.len() - 2);
        for kv in ["mill.frame=window", "window.across=4", "window.rows=30"] {
            a.extend(["--set".to_string(), kv.to_string()]);
        }
        a.extend(out);
        a
    };
    let whole = out_dir("restart-window-whole");
    let (code, err) = run(&window(&whole));
    assert_eq!(code, 0, "{err}");
    let stopped = out_dir("restart-window-term");
    interrupt(&window(&stopped), &stopped, 2, libc::SIGTERM);
    restarted(&stopped);
    same(&whole, &stopped);
}

#[test]
fn a_second_signal_ends_the_run_at_once_and_the_last_checkpoint_stays_whole() {
    // Ctrl-C, then SIGTERM while the run is still stopping: the signal handled second ends
    // it at once, with its own status (130 for SIGINT, 143 for SIGTERM: the process's threads
    // may take the two in either order), before it writes its outputs; the checkpoint on
    // disk is the last whole one (written atomically), and the run continues from it. (Two
    // signals of one kind sent back to back may merge into one while pending, so the test
    // sends two kinds; the handler is the same for both.)
    let whole = out_dir("restart-twice-whole");
    let (code, err) = run(&args(1, &whole));
    assert_eq!(code, 0, "{err}");
    let dir = out_dir("restart-twice");
    let mut child = spawn(&args(1, &dir));
    assert!(
        wait_for_checkpoints(&mut child, &dir, 2),
        "the run ended first"
    );
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        matches!(out.status.code(), Some(130 | 143)),
        "{:?}: {err}",
        out.status
    );
    assert!(
        !dir.join("summary.json").exists(),
        "the run wrote its outputs: the second signal did not end it at once"
    );
    restarted(&dir);
    same(&whole, &dir);
}

#[test]
fn a_checkpoint_that_is_not_this_runs_is_refused_and_nothing_is_overwritten() {
    let dir = out_dir("restart-refused");
    interrupt(&args(1, &dir), &dir, 1, libc::SIGINT);
    let before = outputs(&dir);
    let path = dir.join("checkpoint.bin");
    let good = std::fs::read(&path).unwrap();
    let restart = |extra: &[&str]| {
        let mut a: Vec<String> = vec!["mill".into(), "--restart".into(), dir.display().to_string()];
        a.extend(extra.iter().map(|s| s.to_string()));
        run(&a)
    };
    // Another scene: a key changed.
    let (code, err) = restart(&["--set", "mill.gap=0.8e-3"]);
    assert_ne!(code, 0);
    assert!(err.contains("another scene"), "{err}");
    // Truncated, altered, of a newer format, not a checkpoint.
    let cases: [(Vec<u8>, &str); 4] = [
        (good[..good.len() / 2].to_vec(), "truncated"),
        (
            {
                let mut b = good.clone();
                let n = b.len();
                b[n - 100] ^= 0x10;
                b
            },
            "SHA-256",
        ),
        (
            {
                let mut b = good.clone();
                b[20..24].copy_from_slice(&99u32.to_le_bytes());
                b
            },
            "of format 99",
        ),
        (b"title = \"x\"\n".to_vec(), "not a checkpoint"),
    ];
    for (bytes, want) in cases {
        std::fs::write(&path, &bytes).unwrap();
        let (code, err) = restart(&[]);
        assert_ne!(code, 0, "{want}");
        assert!(err.contains(want), "{want}: {err}");
        assert_eq!(
            std::fs::read(&path).unwrap(),
            bytes,
            "{want}: the checkpoint was touched"
        );
    }
    std::fs::write(&path, &good).unwrap();
    assert!(outputs(&dir) == before, "a refused restart wrote files");
    // The good checkpoint, put back, continues.
    let (code, err) = restart(&[]);
    assert_eq!(code, 0, "the good checkpoint continues: {err}");
}

/// A Slurm array task of an exported sweep, emulated: SIGTERM to the batch shell (what
/// `--signal=B:TERM@120` sends before the time limit) reaches the run, which writes its
/// checkpoint; the task asks `scontrol requeue` for itself (a stand-in on PATH records it)
/// and ends with status 75; the requeued task continues from the checkpoint rather than
/// starting over, and its files are those of the run uninterrupted; a task whose run is
/// complete is skipped. `sweep --collect` says where each run stands.
#[test]
fn a_requeued_slurm_task_continues_from_its_checkpoint() {
    let dir = out_dir("restart-slurm");
    std::fs::create_dir_all(&dir).unwrap();
    let exp = dir.join("sweep");
    let sets = scene_sets();
    let mut export = vec!["sweep".to_string(), "--values".into(), "1e-3,1.2e-3".into()];
    export.extend(sets.iter().cloned());
    export.extend(["--export".into(), exp.display().to_string()]);
    let (code, err) = run(&export);
    assert_eq!(code, 0, "{err}");
    let script = std::fs::read_to_string(exp.join("slurm.sh")).unwrap();
    assert!(script.contains("#SBATCH --signal=B:TERM@120") && script.contains("#SBATCH --requeue"));
    // The stand-in scontrol.
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let requeued = dir.join("requeued.txt");
    std::fs::write(
        bin.join("scontrol"),
        format!("#!/bin/sh\necho \"$@\" >> {}\n", requeued.display()),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(bin.join("scontrol"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let task = |id: &str| {
        let mut c = Command::new("bash");
        c.arg(exp.join("slurm.sh"))
            .env("BREAKAGE", env!("CARGO_BIN_EXE_breakage"))
            .env("PATH", &path)
            .env("SLURM_ARRAY_TASK_ID", id)
            .env("SLURM_ARRAY_JOB_ID", "4242")
            .env("SLURM_CPUS_PER_TASK", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        c
    };
    // What `sweep --collect` says of the runs.
    let collect = || {
        let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
            .args(["sweep", "--collect"])
            .arg(&exp)
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // Before: both never started.
    let text = collect();
    assert!(
        text.contains("run 000 (mill.gap = 0.001): never started"),
        "{text}"
    );
    // Task 0, signalled after its second checkpoint.
    let mut child = task("0").spawn().unwrap();
    assert!(
        wait_for_checkpoints(&mut child, &exp.join("000"), 2),
        "task 0 ended first"
    );
    signal(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(INTERRUPTED), "{said}");
    assert_eq!(
        std::fs::read_to_string(&requeued).unwrap().trim(),
        "requeue 4242_0",
        "{said}"
    );
    let text = collect();
    assert!(
        text.contains("run 000 (mill.gap = 0.001): interrupted at t = "),
        "{text}"
    );
    assert!(
        text.contains("run 001 (mill.gap = 0.0012): never started"),
        "{text}"
    );
    // The requeued task continues; then it is complete and a third start skips it.
    let out = task("0").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = std::fs::read_to_string(exp.join("000.log")).unwrap();
    assert!(log.contains("interrupted at t = "), "{log}");
    assert!(!exp.join("000/checkpoint.bin").exists());
    let out = task("0").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("run 000 is complete"));
    // The same scene run whole gives the same files.
    let whole = dir.join("whole");
    let (code, err) = run(&[
        "mill".into(),
        exp.join("000.toml").display().to_string(),
        "--set".into(),
        "solver.threads=1".into(),
        "--out".into(),
        whole.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    same(&whole, &exp.join("000"));
    let text = collect();
    assert!(
        text.contains("run 000 (mill.gap = 0.001): complete"),
        "{text}"
    );
}

/// The tests that take more than a few seconds (steady states, whole studies, every thread
/// count): `cargo test-fast` skips this module, the full suite runs it.
mod slow {
    use super::*;

    #[test]
    fn an_interrupted_run_restarted_writes_the_uninterrupted_runs_files() {
        for threads in [1, 2] {
            let whole = out_dir(&format!("restart-whole-{threads}"));
            let (code, err) = run(&args(threads, &whole));
            assert_eq!(code, 0, "{err}");
            assert!(
                !whole.join("checkpoint.bin").exists(),
                "a complete run keeps no checkpoint"
            );
            assert!(whole.join("vtk/mill.pvd").exists());

            // SIGTERM after the second checkpoint: a clean stop, status 75, a checkpoint, and
            // a report of the run so far that says so.
            let stopped = out_dir(&format!("restart-term-{threads}"));
            let err = interrupt(&args(threads, &stopped), &stopped, 2, libc::SIGTERM);
            assert!(err.contains("--restart"), "{err}");
            let summary = std::fs::read_to_string(stopped.join("summary.json")).unwrap();
            assert!(summary.contains("\"interrupted_at_s\""), "{summary}");
            let report = std::fs::read_to_string(stopped.join("report.txt")).unwrap();
            assert!(report.contains("interrupted at t = "), "{report}");
            restarted(&stopped);
            same(&whole, &stopped);

            // SIGKILL between checkpoints: the last one whole, the run continued from it.
            let killed = out_dir(&format!("restart-kill-{threads}"));
            let mut child = spawn(&args(threads, &killed));
            assert!(
                wait_for_checkpoints(&mut child, &killed, 3),
                "the run ended first"
            );
            std::thread::sleep(Duration::from_millis(30));
            signal(&child, libc::SIGKILL);
            child.wait().unwrap();
            assert!(!killed.join("summary.json").exists());
            restarted(&killed);
            same(&whole, &killed);
        }
    }

    /// `breakage sweep` run here resumes too: SIGTERM ends every run with its checkpoint
    /// (status 75); the same command again continues the interrupted runs, skips the complete
    /// ones, and gives the uninterrupted sweep's table and every run's files.
    #[test]
    fn an_interrupted_sweep_run_again_continues_and_skips_what_is_complete() {
        let sweep = |dir: &Path| -> Vec<String> {
            let mut a = vec!["sweep".to_string(), "--values".into(), "1e-3,1.2e-3".into()];
            a.extend(scene_sets());
            a.extend([
                "--no-plots".into(),
                "--out".into(),
                dir.display().to_string(),
            ]);
            a
        };
        let whole = out_dir("restart-sweep-whole");
        let (code, err) = run(&sweep(&whole));
        assert_eq!(code, 0, "{err}");
        let stopped = out_dir("restart-sweep-stopped");
        let err = interrupt(
            &sweep(&stopped),
            &stopped.join("gap_1e-3"),
            2,
            libc::SIGTERM,
        );
        assert!(err.contains("interrupted"), "{err}");
        let table = std::fs::read_to_string(stopped.join("sweep.csv")).unwrap();
        assert!(table.contains("interrupted at t = "), "{table}");
        let (code, err) = run(&sweep(&stopped));
        assert_eq!(code, 0, "{err}");
        for run in ["gap_1e-3", "gap_1.2e-3"] {
            same(&whole.join(run), &stopped.join(run));
        }
        let without_wall = |d: &Path| -> Vec<String> {
            std::fs::read_to_string(d.join("sweep.csv"))
                .unwrap()
                .lines()
                .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
                .collect()
        };
        assert_eq!(without_wall(&whole), without_wall(&stopped));
        // Once more: nothing runs, the same table.
        let modified = |run: &str| {
            std::fs::metadata(stopped.join(run).join("summary.json"))
                .and_then(|m| m.modified())
                .unwrap()
        };
        let before = [modified("gap_1e-3"), modified("gap_1.2e-3")];
        let (code, err) = run(&sweep(&stopped));
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            [modified("gap_1e-3"), modified("gap_1.2e-3")],
            before,
            "a complete run was run again"
        );
        assert_eq!(without_wall(&whole), without_wall(&stopped));
        // Another scene into the same directory runs again: a complete run of another scene is
        // not taken for this one's.
        let mut other = sweep(&stopped);
        other.extend(["--set".into(), "mill.friction=0.25".into()]);
        let (code, err) = run(&other);
        assert_eq!(code, 0, "{err}");
        assert_ne!(
            modified("gap_1e-3"),
            before[0],
            "another scene's run was skipped"
        );
    }
}
