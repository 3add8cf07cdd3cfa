//! Provenance: study.json and summary.json record the format, the code and
//! the device; `--resume` and `merge` refuse rows of another commit or adapter, saying
//! which, unless `allow_mixed`, which study.json then records.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use catchbench_study::{
    FORMAT_VERSION, MergeOptions, Provenance, RunOptions, Shard, StudyError, StudyManifest,
    merge_with, run_study,
};
use common::*;

const THROWS: u64 = 5;

fn here() -> Provenance {
    Provenance {
        git_commit: "1111111111111111111111111111111111111111".into(),
        git_dirty: false,
        rustc: "rustc 1.88.0".into(),
        adapter: "llvmpipe (LLVM 15.0.6, 256 bits)".into(),
        backend: "Gl".into(),
        driver: "llvmpipe Mesa 22.3.6".into(),
    }
}

fn other_adapter() -> Provenance {
    Provenance {
        adapter: "NVIDIA H100".into(),
        backend: "Vulkan".into(),
        driver: "NVIDIA 550.54".into(),
        ..here()
    }
}

fn other_commit() -> Provenance {
    Provenance {
        git_commit: "2222222222222222222222222222222222222222".into(),
        git_dirty: true,
        ..here()
    }
}

fn with(p: Provenance, allow_mixed: bool) -> RunOptions {
    RunOptions {
        provenance: p,
        allow_mixed,
        ..opts(1)
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn study_and_summary_record_format_and_provenance() {
    let dir = scratch("prov_record");
    run_study(&spec(THROWS), &with(here(), false), &dir, &runner(false)).unwrap();
    for f in ["study.json", "summary.json"] {
        let j = json(&dir.join(f));
        assert_eq!(j["format"], FORMAT_VERSION, "{f}");
        let p: Provenance = serde_json::from_value(j["provenance"].clone()).unwrap();
        assert_eq!(p, here(), "{f}");
        assert!(j.get("mixed").is_none(), "{f}: nothing was mixed");
    }
}

#[test]
fn resume_refuses_another_adapter_unless_allowed_and_records_it() {
    let dir = scratch("prov_resume");
    run_study(&spec(THROWS), &with(here(), false), &dir, &runner(false)).unwrap();
    let before = read(&dir.join("throws.csv"));
    let resume = |p: Provenance, allow: bool| {
        let o = RunOptions {
            resume: true,
            ..with(p, allow)
        };
        run_study(&spec(THROWS), &o, &dir, &runner(false))
    };
    // The same code and device: resumes.
    resume(here(), false).unwrap();
    let err = resume(other_adapter(), false).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, StudyError::ResumeMismatch { .. })
            && msg.contains("adapter llvmpipe (LLVM 15.0.6, 256 bits) (Gl, llvmpipe Mesa 22.3.6) vs NVIDIA H100 (Vulkan, NVIDIA 550.54)")
            && msg.contains("--allow-mixed"),
        "{msg}"
    );
    let err = resume(other_commit(), false).unwrap_err().to_string();
    assert!(
        err.contains("commit 1111111111111111111111111111111111111111 vs 2222222222222222222222222222222222222222 (dirty)"),
        "{err}"
    );
    assert_eq!(
        read(&dir.join("throws.csv")),
        before,
        "a refusal changes nothing"
    );
    resume(other_adapter(), true).unwrap();
    let m = StudyManifest::read(&dir).unwrap();
    assert_eq!(m.provenance, here());
    assert_eq!(m.mixed, vec![other_adapter()]);
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["mixed"][0]["adapter"], "NVIDIA H100");
    assert_eq!(read(&dir.join("throws.csv")), before);
}

#[test]
fn merge_refuses_shards_of_another_commit_unless_allowed_and_records_it() {
    let root = scratch("prov_merge");
    let single = root.join("single");
    run_study(&spec(THROWS), &with(here(), false), &single, &runner(false)).unwrap();
    let dirs: Vec<_> = (0..2)
        .map(|k| {
            let d = root.join(format!("shard{k}"));
            let p = if k == 0 { here() } else { other_commit() };
            let o = RunOptions {
                shard: Shard::parse(&format!("{k}/2")).unwrap(),
                ..with(p, false)
            };
            run_study(&spec(THROWS), &o, &d, &runner(false)).unwrap();
            d
        })
        .collect();
    let strict = MergeOptions::default();
    let err = merge_with(&dirs, &root.join("m1"), strict.clone()).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, StudyError::ShardMismatch { .. })
            && msg.contains(&dirs[1].display().to_string())
            && msg.contains("commit 1111111111111111111111111111111111111111 vs 2222222222222222222222222222222222222222 (dirty)"),
        "{msg}"
    );
    assert!(!root.join("m1/throws.csv").exists());
    let mixed = MergeOptions {
        allow_mixed: true,
        ..strict
    };
    merge_with(&dirs, &root.join("m2"), mixed).unwrap();
    assert_eq!(
        read(&root.join("m2/throws.csv")),
        read(&single.join("throws.csv"))
    );
    let m = StudyManifest::read(&root.join("m2")).unwrap();
    assert_eq!((m.provenance, m.mixed), (here(), vec![other_commit()]));
}
