//! What the end-to-end tests share: the repository's files, a fresh scratch folder for
//! each case, and the binary.

// Each test file is a crate of its own and uses its own part of this module.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A file or folder of the repository, by its path from the root.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The paper scene with device A, the one most tests throw.
pub fn paper_scene() -> PathBuf {
    repo("scenes/paper-device-a.toml")
}

/// `<cargo's test scratch folder>/<test>/<name>`, emptied: it does not exist afterwards
/// (for a command that must make it).
pub fn fresh_dir(test: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The same folder, emptied and made.
pub fn made_dir(test: &str, name: &str) -> PathBuf {
    let d = fresh_dir(test, name);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}

/// Runs the binary with `args`.
pub fn catchbench<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("catchbench: {e}"))
}
