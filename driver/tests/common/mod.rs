//! Helpers shared by the driver's tests.

use std::path::PathBuf;

/// This build's libbreakage.so (next to the test executable).
pub fn built_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let lib = exe.parent().unwrap().join("libbreakage.so");
    assert!(lib.exists(), "no {}", lib.display());
    lib
}
