//! throws.csv fuzzed: a study's throws.csv mutated (values, lines, bytes,
//! invalid UTF-8, truncation) and then `--resume`d or merged as a shard must either be
//! refused with a message that names the file (and the line, for a row that does not
//! parse), or end as a complete study whose rows are the study's throws in order;
//! never a panic. The mutator is the one of tests/fuzz_inputs.rs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use catchbench_study::{RunOptions, Shard, StudyError, merge, run_study};
use common::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[path = "../../../tests/fuzz/mutate.rs"]
mod mutate;
use mutate::{Tally, cases, corpus, mutate, no_panic};

const THROWS: u64 = 6;

/// The key columns (throw, seed, sweep point, estimator) of every row.
fn keys(csv: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(csv)
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(","))
        .collect()
}

fn copy_study(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for f in ["study.json", "throws.csv"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}

/// A refusal names the folder or the file; a row that does not parse, its line.
fn assert_refusal(e: &StudyError, dir: &Path) {
    let msg = e.to_string();
    assert!(
        msg.contains(&dir.display().to_string()),
        "the message names neither {} nor its files: {msg}",
        dir.display()
    );
    if let StudyError::BadCsv { line, .. } = e {
        assert!(*line >= 1, "{msg}");
    }
}

/// Mutated inputs: the corpus, then generated mutations of `clean`.
fn inputs(clean: &str, seed: u64) -> Vec<Vec<u8>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    corpus("throws-csv")
        .into_iter()
        .map(|(_, b)| b)
        .chain((0..cases(300)).map(|_| mutate(&mut rng, clean)))
        .collect()
}

#[test]
fn resume_of_a_mutated_throws_csv_refuses_or_completes_the_study() {
    let clean_dir = scratch("fuzz_resume_clean");
    run_study(&spec(THROWS), &opts(1), &clean_dir, &runner(false)).unwrap();
    let clean = std::fs::read(clean_dir.join("throws.csv")).unwrap();
    let dir = scratch("fuzz_resume_case");
    let resume = RunOptions {
        resume: true,
        ..opts(1)
    };
    let mut t = Tally::default();
    for bytes in inputs(&String::from_utf8_lossy(&clean), 16) {
        copy_study(&clean_dir, &dir);
        std::fs::write(dir.join("throws.csv"), &bytes).unwrap();
        let r = no_panic("resume", &bytes, || {
            run_study(&spec(THROWS), &resume, &dir, &runner(false))
        });
        match r {
            Err(e) => {
                assert_refusal(&e, &dir);
                t.add(false);
            }
            Ok(_) => {
                let done = std::fs::read(dir.join("throws.csv")).unwrap();
                assert_eq!(
                    keys(&done),
                    keys(&clean),
                    "a resumed study does not hold the study's rows; input:\n{}",
                    String::from_utf8_lossy(&bytes)
                );
                t.add(true);
            }
        }
    }
    t.print("throws.csv on --resume");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}

#[test]
fn merge_with_a_mutated_shard_refuses_or_gives_the_study() {
    let root = scratch("fuzz_merge");
    let single = root.join("single");
    run_study(&spec(THROWS), &opts(1), &single, &runner(false)).unwrap();
    let clean_keys = keys(&std::fs::read(single.join("throws.csv")).unwrap());
    let shards: Vec<PathBuf> = (0..3)
        .map(|k| {
            let d = root.join(format!("shard{k}"));
            let o = RunOptions {
                shard: Shard::parse(&format!("{k}/3")).unwrap(),
                ..opts(1)
            };
            run_study(&spec(THROWS), &o, &d, &runner(false)).unwrap();
            d
        })
        .collect();
    let shard1 = std::fs::read_to_string(shards[1].join("throws.csv")).unwrap();
    let victim = root.join("victim");
    let mut t = Tally::default();
    for (n, bytes) in inputs(&shard1, 1616).into_iter().enumerate() {
        copy_study(&shards[1], &victim);
        std::fs::write(victim.join("throws.csv"), &bytes).unwrap();
        let dirs = vec![shards[0].clone(), victim.clone(), shards[2].clone()];
        let out = root.join(format!("merged{n}"));
        match no_panic("merge", &bytes, || merge(&dirs, &out, false)) {
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(&victim.display().to_string())
                        || msg.contains("shard 1/3")
                        || msg.contains(&out.display().to_string()),
                    "the message names neither the shard nor its files: {msg}"
                );
                t.add(false);
            }
            Ok(_) => {
                let merged = std::fs::read(out.join("throws.csv")).unwrap();
                assert_eq!(keys(&merged), clean_keys);
                t.add(true);
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    t.print("throws.csv on merge");
    assert!(t.rejected > 0 && t.accepted > 0, "{t:?}");
}
