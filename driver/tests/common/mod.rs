//! Helpers shared by the driver's tests.

#![allow(dead_code)]

use std::path::PathBuf;

/// This build's libbreakage.so (next to the test executable).
pub fn built_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let lib = exe.parent().unwrap().join("libbreakage.so");
    assert!(lib.exists(), "no {}", lib.display());
    lib
}

/// Runs this build's `breakage` command with `args`.
pub fn cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(args)
        .output()
        .unwrap()
}

/// The C source `src` (a path from the driver crate) built by the C compiler (`$CC`, else
/// `cc`) as the shared library `lib<name>.so` in the tests' scratch directory, with warnings
/// as errors and `libs` linked. Built under a name of its own and renamed into place, so
/// that tests building the same library at once never load a half-written file.
pub fn c_library(src: &str, name: &str, libs: &[&str]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let out = dir.join(format!("lib{name}.so"));
    let tmp = dir.join(format!(
        "lib{name}.so.{}.{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(src);
    let ok = std::process::Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args([
            "-shared", "-fPIC", "-O1", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&tmp)
        .arg(&src)
        .args(libs)
        .status()
        .unwrap_or_else(|e| panic!("a C compiler is needed ({e}): apt-get install gcc"))
        .success();
    assert!(ok, "{} did not compile", src.display());
    std::fs::rename(&tmp, &out).unwrap();
    out
}
