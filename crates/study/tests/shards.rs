//! Sharding is how a study goes onto a cluster: 4 shards merged must give the single
//! run's bytes (throws.csv, summary.json, study.json), whether the shards ran in this
//! process or as separate processes; a missing or duplicated shard is an error.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::path::PathBuf;
use std::process::Command;

use catchbench_study::{RunOptions, Shard, StudyError, merge, run_study};
use common::*;

const THROWS: u64 = 23; // not a multiple of 4: the shards differ in length

fn single(name: &str) -> PathBuf {
    let dir = scratch(name);
    run_study(&spec(THROWS), &opts(2), &dir, &runner(false)).unwrap();
    dir
}

fn assert_same(a: &std::path::Path, b: &std::path::Path) {
    for f in ["throws.csv", "summary.json", "study.json"] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f} differs");
    }
}

#[test]
fn four_shards_in_process_merge_to_the_single_run() {
    let one = single("shards_single_a");
    let mut dirs = Vec::new();
    for k in [2, 0, 3, 1] {
        let dir = scratch(&format!("shards_inproc_{k}"));
        let o = RunOptions {
            shard: Shard::parse(&format!("{k}/4")).unwrap(),
            ..opts(2)
        };
        run_study(&spec(THROWS), &o, &dir, &runner(true)).unwrap();
        dirs.push(dir);
    }
    // The missed throws each shard kept (`study --keep-misses`) go with the merge.
    for (k, dir) in dirs.iter().enumerate() {
        let kept = dir
            .join("misses")
            .join(format!("throw_00000{k}_p0"))
            .join("frames");
        std::fs::create_dir_all(&kept).unwrap();
        std::fs::write(kept.join("a_0000.png"), format!("shard {k}")).unwrap();
    }
    let out = scratch("shards_inproc_merged").join("merged");
    merge(&dirs, &out, false).unwrap();
    assert_same(&one, &out);
    for (k, _) in dirs.iter().enumerate() {
        let kept = out.join(format!("misses/throw_00000{k}_p0/frames/a_0000.png"));
        assert_eq!(
            read(&kept),
            format!("shard {k}").into_bytes(),
            "{}",
            kept.display()
        );
    }

    // Missing shard.
    let out2 = scratch("shards_missing").join("m");
    let err = merge(&dirs[..3], &out2, false).unwrap_err();
    assert!(
        matches!(err, StudyError::ShardMismatch { .. }) && err.to_string().contains("1/4 missing"),
        "{err}"
    );
    // Duplicated shard.
    let mut dup = dirs.clone();
    dup[3] = dirs[0].clone();
    let err = merge(&dup, &out2, false).unwrap_err();
    assert!(err.to_string().contains("given twice"), "{err}");
    // An unfinished shard.
    let csv = dirs[0].join("throws.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(&csv, cut[..cut.len() - 8].join("\n") + "\n").unwrap();
    let err = merge(&dirs, &out2, false).unwrap_err();
    assert!(err.to_string().contains("incomplete"), "{err}");
    // A shard of another study.
    let other = scratch("shards_other");
    let mut s = spec(THROWS);
    s.seed = 7;
    let o = RunOptions {
        shard: Shard::parse("1/4").unwrap(),
        ..opts(1)
    };
    run_study(&s, &o, &other, &runner(false)).unwrap();
    let mut foreign = dirs.clone();
    foreign[3] = other;
    let err = merge(&foreign, &out2, false).unwrap_err();
    assert!(err.to_string().contains("seed"), "{err}");
}

/// Not a test on its own: the body of a shard process, run by
/// `four_shard_processes_merge_to_the_single_run` through this test binary.
#[test]
fn shard_child() {
    let (Ok(shard), Ok(dir)) = (std::env::var("STUDY_SHARD"), std::env::var("STUDY_DIR")) else {
        return;
    };
    let o = RunOptions {
        shard: Shard::parse(&shard).unwrap(),
        ..opts(1)
    };
    run_study(
        &spec(THROWS),
        &o,
        std::path::Path::new(&dir),
        &runner(false),
    )
    .unwrap();
}

#[test]
fn four_shard_processes_merge_to_the_single_run() {
    let one = single("shards_single_b");
    let exe = std::env::current_exe().unwrap();
    let mut children = Vec::new();
    let mut dirs = Vec::new();
    for k in 0..4 {
        let dir = scratch(&format!("shards_proc_{k}"));
        let child = Command::new(&exe)
            .args(["--exact", "shard_child", "--test-threads=1"])
            .env("STUDY_SHARD", format!("{k}/4"))
            .env("STUDY_DIR", &dir)
            .spawn()
            .unwrap();
        children.push(child);
        dirs.push(dir);
    }
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    for d in &dirs {
        assert!(
            d.join("throws.csv").exists(),
            "{} was not written",
            d.display()
        );
    }
    let out = scratch("shards_proc_merged").join("merged");
    merge(&dirs, &out, true).unwrap();
    assert_same(&one, &out);
    assert!(out.join("report/index.html").exists());
}
