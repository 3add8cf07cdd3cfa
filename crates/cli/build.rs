//! Records the build's provenance for study.json, summary.json and throw.json: the git
//! commit, whether tracked files differed from it, and the rustc version. Without git
//! (a source tarball) the commit is `unknown`; `CATCHBENCH_GIT_COMMIT` set at build
//! time overrides it (and the dirty flag then reads false).
//!
//! The script reruns when HEAD, the index or the branch moves, or when the code, the
//! scenes or the assets change, so the dirty flag follows the tree those hold.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let root = manifest.join("../..");
    for p in [
        "crates",
        "tests",
        "scenes",
        "assets",
        "Cargo.toml",
        "Cargo.lock",
    ] {
        println!("cargo:rerun-if-changed={}", root.join(p).display());
    }
    println!("cargo:rerun-if-env-changed=CATCHBENCH_GIT_COMMIT");
    let (commit, dirty) = match std::env::var("CATCHBENCH_GIT_COMMIT") {
        Ok(c) if !c.trim().is_empty() => (c.trim().to_owned(), false),
        _ => from_git(&root),
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_owned());
    let rustc_version = Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".to_owned());
    println!("cargo:rustc-env=CATCHBENCH_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=CATCHBENCH_GIT_DIRTY={dirty}");
    println!("cargo:rustc-env=CATCHBENCH_RUSTC_VERSION={rustc_version}");
}

/// The commit and dirty flag from git, or (`unknown`, false) without git.
fn from_git(root: &Path) -> (String, bool) {
    let Some(commit) = git(root, &["rev-parse", "HEAD"]) else {
        return ("unknown".to_owned(), false);
    };
    // HEAD, the index and the branch's ref (a worktree has its own HEAD and index).
    for (args, file) in [
        (&["rev-parse", "--git-path", "HEAD"][..], ""),
        (&["rev-parse", "--git-path", "index"][..], ""),
        (&["rev-parse", "--git-common-dir"][..], "packed-refs"),
    ] {
        if let Some(p) = git(root, args) {
            let p = if file.is_empty() {
                root.join(p)
            } else {
                root.join(p).join(file)
            };
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    if let Some(branch) = git(root, &["symbolic-ref", "-q", "HEAD"])
        && let Some(p) = git(root, &["rev-parse", "--git-path", &branch])
    {
        println!("cargo:rerun-if-changed={}", root.join(p).display());
    }
    let dirty = git(root, &["status", "--porcelain", "--untracked-files=no"])
        .is_some_and(|s| !s.is_empty());
    (commit, dirty)
}
