//! Building and running the C host programs of `tests/c/` against this build's library.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The directory holding the `libbreakage.so` built with this test binary: `deps/` next
/// to it. (The copy cargo uplifts to target/<profile>/ is only refreshed by `cargo build`,
/// so it may be stale while tests run.)
pub fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().to_path_buf();
    assert!(
        dir.join("libbreakage.so").exists(),
        "no libbreakage.so in {}",
        dir.display()
    );
    dir
}

/// Compiles `tests/c/<name>.c` (strict warnings, as errors) against `include/breakage.h`
/// and this build's library; returns the executable.
pub fn compile(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let lib = lib_dir();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
        ])
        .arg("-I")
        .arg(root.join("include"))
        .arg(root.join(format!("tests/c/{name}.c")))
        .arg("-o")
        .arg(&out)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lbreakage", "-lm"])
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cc}: {e}"));
    assert!(status.success(), "tests/c/{name}.c did not compile");
    out
}

/// Runs a host on the library of this build. LD_LIBRARY_PATH is pinned: cargo's own value
/// lists target/<profile>/ first, whose uplifted copy may be stale or another variant, and
/// it would take precedence over the host's RUNPATH.
pub fn run(exe: &Path, mode: &str) -> Output {
    Command::new(exe)
        .arg(mode)
        .env("LD_LIBRARY_PATH", lib_dir())
        .output()
        .unwrap()
}
