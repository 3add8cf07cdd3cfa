//! `--resume` after a kill: whatever was cut (a whole row, half a row, some of a unit's
//! estimator rows), the resumed run's throws.csv equals the uninterrupted run's; a
//! resume with other parameters, or over foreign rows, is refused.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use catchbench_study::{RunOptions, StudyError, run_study};
use common::*;

const THROWS: u64 = 15;

fn full(name: &str) -> PathBuf {
    let dir = scratch(&format!("{name}_full"));
    run_study(&spec(THROWS), &opts(1), &dir, &runner(false)).unwrap();
    dir
}

fn resume_opts(threads: usize) -> RunOptions {
    RunOptions {
        resume: true,
        ..opts(threads)
    }
}

/// Copies the full run's folder into `name`, cutting throws.csv to its first `bytes`.
fn killed_copy(full: &Path, name: &str, bytes: usize) -> PathBuf {
    let dir = scratch(name);
    std::fs::copy(full.join("study.json"), dir.join("study.json")).unwrap();
    let csv = read(&full.join("throws.csv"));
    std::fs::write(dir.join("throws.csv"), &csv[..bytes]).unwrap();
    dir
}

/// Byte offset of the end of line `n` (1-based, header = line 1).
fn end_of_line(text: &[u8], n: usize) -> usize {
    text.iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(n - 1)
        .unwrap()
        .0
        + 1
}

#[test]
fn resume_after_cuts_anywhere_equals_the_uninterrupted_run() {
    let full = full("cuts");
    let want = read(&full.join("throws.csv"));
    // 2 estimators: 1 + 2k lines end a unit; 1 + 2k + 1 lines end half a unit.
    let cases = [
        ("header_only", end_of_line(&want, 1)),
        ("half_header", 10),
        ("unit_boundary", end_of_line(&want, 1 + 2 * 13)),
        ("half_unit", end_of_line(&want, 1 + 2 * 13 + 1)),
        ("torn_row", end_of_line(&want, 1 + 2 * 20) + 17),
        ("torn_row_half_unit", end_of_line(&want, 1 + 2 * 20 + 1) + 5),
        ("complete", want.len()),
    ];
    for (name, cut) in cases {
        let dir = killed_copy(&full, &format!("resume_{name}"), cut);
        let out = run_study(&spec(THROWS), &resume_opts(2), &dir, &runner(true)).unwrap();
        assert!(
            read(&dir.join("throws.csv")) == want,
            "{name}: resumed throws.csv differs"
        );
        assert!(
            read(&dir.join("summary.json")) == read(&full.join("summary.json")),
            "{name}: summary differs"
        );
        assert_eq!(out.units_resumed + out.units_run, THROWS * 4, "{name}");
    }
}

#[test]
fn resume_without_anything_starts_fresh() {
    let full = full("fresh");
    let dir = scratch("resume_nothing");
    run_study(&spec(THROWS), &resume_opts(1), &dir, &runner(false)).unwrap();
    assert_eq!(
        read(&dir.join("throws.csv")),
        read(&full.join("throws.csv"))
    );
}

#[test]
fn resume_with_other_parameters_is_refused() {
    let full = full("other");
    let want = read(&full.join("throws.csv"));
    let cut = end_of_line(&want, 9);
    let mut other = spec(THROWS);
    other.seed += 1;
    let dir = killed_copy(&full, "resume_other_seed", cut);
    let err = run_study(&other, &resume_opts(1), &dir, &runner(false)).unwrap_err();
    assert!(
        matches!(err, StudyError::ResumeMismatch { .. }) && err.to_string().contains("seed"),
        "{err}"
    );
    let mut other = spec(THROWS);
    other.estimators.reverse();
    let dir = killed_copy(&full, "resume_other_estimators", cut);
    let err = run_study(&other, &resume_opts(1), &dir, &runner(false)).unwrap_err();
    assert!(err.to_string().contains("estimators"), "{err}");
    let dir = killed_copy(&full, "resume_other_shard", cut);
    let o = RunOptions {
        shard: catchbench_study::Shard::parse("0/2").unwrap(),
        ..resume_opts(1)
    };
    let err = run_study(&spec(THROWS), &o, &dir, &runner(false)).unwrap_err();
    assert!(err.to_string().contains("shard"), "{err}");

    // Rows that are not the expected prefix (a line swapped): refused, file untouched.
    let dir = killed_copy(&full, "resume_foreign_rows", cut);
    let text = std::fs::read_to_string(dir.join("throws.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(3, 5);
    let bad = lines.join("\n") + "\n";
    std::fs::write(dir.join("throws.csv"), &bad).unwrap();
    let err = run_study(&spec(THROWS), &resume_opts(1), &dir, &runner(false)).unwrap_err();
    assert!(err.to_string().contains("expected throw"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("throws.csv")).unwrap(),
        bad
    );
}

/// The body of a study process that `sigkill_then_resume` kills.
#[test]
fn slow_child() {
    let Ok(dir) = std::env::var("STUDY_DIR") else {
        return;
    };
    let r = StatefulRunner {
        delay: Duration::from_millis(4),
    };
    run_study(&spec(THROWS * 4), &opts(2), Path::new(&dir), &r).unwrap();
}

/// A real SIGKILL at a few moments during a run, then resume.
#[test]
fn sigkill_then_resume() {
    let want_dir = scratch("sigkill_full");
    run_study(&spec(THROWS * 4), &opts(1), &want_dir, &runner(false)).unwrap();
    let want = read(&want_dir.join("throws.csv"));
    let exe = std::env::current_exe().unwrap();
    for (k, after_ms) in [40u64, 150, 400].into_iter().enumerate() {
        let dir = scratch(&format!("sigkill_{k}"));
        let mut child = Command::new(&exe)
            .args(["--exact", "slow_child", "--test-threads=1"])
            .env("STUDY_DIR", &dir)
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(after_ms));
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        let out = run_study(&spec(THROWS * 4), &resume_opts(2), &dir, &runner(true)).unwrap();
        if k < 2 {
            // The child needs ~0.5 s: the early kills did cut it short.
            assert!(
                out.units_run > 0,
                "killed after {after_ms} ms: nothing left to do"
            );
        }
        assert!(
            read(&dir.join("throws.csv")) == want,
            "killed after {after_ms} ms: resumed throws.csv differs"
        );
    }
}
