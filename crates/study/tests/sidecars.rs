//! Sidecar files (one JSON line per unit beside throws.csv): the same bytes for any
//! thread count, each line keyed by its unit; a resume after a kill at any point of
//! either file completes both as the uninterrupted run; shards merge to the single run.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::path::{Path, PathBuf};

use catchbench_study::{
    MergeOptions, RunOptions, Shard, StudyError, SweepPoint, ThrowRunner, ThrowWorker, UnitOutput,
    merge_with, run_study, throw_seed,
};
use common::*;

const THROWS: u64 = 9;
const SIDECARS: [&str; 2] = ["side/a.jsonl", "b.jsonl"];

/// The fake runner with two sidecar objects per unit, from the unit's rows.
struct SideRunner;
struct SideWorker;

impl ThrowWorker for SideWorker {
    fn run(
        &mut self,
        _index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<catchbench_study::ThrowRow>, String> {
        std::thread::sleep(std::time::Duration::from_micros(seed % 1500));
        Ok(fake_throw(seed, point, estimators))
    }

    fn run_unit(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<UnitOutput, String> {
        let rows = self.run(index, seed, point, estimators)?;
        let a = format!(
            "{{\"v0\":{},\"pass_y\":{}}}",
            rows[0].v0_true_m_s,
            rows[0].pass_y_m.unwrap_or(f64::NAN).max(-1.0)
        );
        let b = format!("{{\"caught\":[{},{}]}}", rows[0].caught, rows[1].caught);
        Ok(UnitOutput {
            rows,
            sidecars: vec![a, b],
        })
    }
}

impl ThrowRunner for SideRunner {
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String> {
        Ok(Box::new(SideWorker))
    }
}

fn side_opts(threads: usize) -> RunOptions {
    RunOptions {
        sidecars: SIDECARS.iter().map(|s| (*s).to_owned()).collect(),
        ..opts(threads)
    }
}

fn full(name: &str) -> PathBuf {
    let dir = scratch(name);
    run_study(&spec(THROWS), &side_opts(1), &dir, &SideRunner).unwrap();
    dir
}

fn lines(p: &Path) -> Vec<String> {
    String::from_utf8(read(p))
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn sidecar_lines_are_keyed_by_unit_and_do_not_depend_on_threads() {
    let one = full("side_one");
    let three = scratch("side_three");
    run_study(&spec(THROWS), &side_opts(3), &three, &SideRunner).unwrap();
    let points = 4; // the spec's 2 x 2 sweep
    for name in SIDECARS {
        assert_eq!(read(&one.join(name)), read(&three.join(name)), "{name}");
        let l = lines(&one.join(name));
        assert_eq!(l.len() as u64, THROWS * points, "{name}");
        for (u, text) in l.iter().enumerate() {
            let (i, p) = (u as u64 / points, u as u64 % points);
            let v: serde_json::Value = serde_json::from_str(text).unwrap();
            assert_eq!(v["throw"], i, "{text}");
            assert_eq!(v["seed"], throw_seed(42, i), "{text}");
            assert_eq!(v["sweep_point"], p, "{text}");
        }
    }
    // The fields are the worker's, after the key.
    let first: serde_json::Value = serde_json::from_str(&lines(&one.join("b.jsonl"))[0]).unwrap();
    assert!(first["caught"].is_array());
}

/// Copies the full run into `name` with throws.csv cut at `csv_bytes` and sidecar a at
/// `a_bytes` (b left whole).
fn killed(full: &Path, name: &str, csv_bytes: usize, a_bytes: usize) -> PathBuf {
    let dir = scratch(name);
    std::fs::copy(full.join("study.json"), dir.join("study.json")).unwrap();
    std::fs::write(
        dir.join("throws.csv"),
        &read(&full.join("throws.csv"))[..csv_bytes],
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("side")).unwrap();
    let a = read(&full.join(SIDECARS[0]));
    std::fs::write(dir.join(SIDECARS[0]), &a[..a_bytes]).unwrap();
    std::fs::copy(full.join(SIDECARS[1]), dir.join(SIDECARS[1])).unwrap();
    dir
}

fn end_of_line(text: &[u8], n: usize) -> usize {
    text.iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(n - 1)
        .map_or(0, |(k, _)| k + 1)
}

#[test]
fn resume_after_a_kill_in_either_file_completes_both() {
    let full = full("side_full");
    let csv = read(&full.join("throws.csv"));
    let a = read(&full.join(SIDECARS[0]));
    // Units are 2 rows of throws.csv (after the header) and 1 line of a sidecar.
    let cases = [
        (
            "sidecar_behind",
            end_of_line(&csv, 1 + 2 * 20),
            end_of_line(&a, 11),
        ),
        (
            "sidecar_torn",
            end_of_line(&csv, 1 + 2 * 20),
            end_of_line(&a, 15) + 9,
        ),
        (
            "csv_behind",
            end_of_line(&csv, 1 + 2 * 7 + 1),
            end_of_line(&a, 30),
        ),
        ("sidecar_empty", end_of_line(&csv, 1 + 2 * 5), 0),
        ("both_whole", csv.len(), a.len()),
    ];
    let resume = RunOptions {
        resume: true,
        ..side_opts(2)
    };
    for (name, cut_csv, cut_a) in cases {
        let dir = killed(&full, &format!("side_{name}"), cut_csv, cut_a);
        run_study(&spec(THROWS), &resume, &dir, &SideRunner).unwrap();
        assert!(read(&dir.join("throws.csv")) == csv, "{name}: throws.csv");
        for s in SIDECARS {
            assert!(
                read(&dir.join(s)) == read(&full.join(s)),
                "{name}: {s} differs"
            );
        }
    }
}

#[test]
fn a_missing_sidecar_on_resume_is_refused_by_name() {
    let full = full("side_missing_full");
    let dir = killed(
        &full,
        "side_missing",
        end_of_line(&read(&full.join("throws.csv")), 9),
        0,
    );
    std::fs::remove_file(dir.join(SIDECARS[1])).unwrap();
    let resume = RunOptions {
        resume: true,
        ..side_opts(1)
    };
    let err = run_study(&spec(THROWS), &resume, &dir, &SideRunner).unwrap_err();
    assert!(
        matches!(err, StudyError::ResumeMismatch { .. })
            && err.to_string().contains("b.jsonl")
            && err.to_string().contains("begun without it"),
        "{err}"
    );
}

#[test]
fn a_foreign_line_in_a_sidecar_is_refused_on_resume() {
    let full = full("side_foreign_full");
    let dir = killed(
        &full,
        "side_foreign",
        read(&full.join("throws.csv")).len(),
        0,
    );
    let mut a = lines(&full.join(SIDECARS[0]));
    a.swap(2, 3);
    std::fs::write(dir.join(SIDECARS[0]), a.join("\n") + "\n").unwrap();
    let resume = RunOptions {
        resume: true,
        ..side_opts(1)
    };
    let err = run_study(&spec(THROWS), &resume, &dir, &SideRunner).unwrap_err();
    assert!(err.to_string().contains("line 3"), "{err}");
}

#[test]
fn shards_merge_their_sidecars_into_the_single_run() {
    let single = full("side_single");
    let root = scratch("side_shards");
    let dirs: Vec<PathBuf> = (0..3)
        .map(|k| {
            let d = root.join(format!("s{k}"));
            let o = RunOptions {
                shard: Shard { index: k, count: 3 },
                ..side_opts(2)
            };
            run_study(&spec(THROWS), &o, &d, &SideRunner).unwrap();
            d
        })
        .collect();
    let out = root.join("merged");
    let m = MergeOptions {
        sidecars: SIDECARS.iter().map(|s| (*s).to_owned()).collect(),
        ..MergeOptions::default()
    };
    merge_with(&dirs, &out, m).unwrap();
    for s in SIDECARS {
        assert!(read(&out.join(s)) == read(&single.join(s)), "{s}");
    }
    // A shard cut short is named.
    let a = read(&dirs[1].join(SIDECARS[0]));
    std::fs::write(dirs[1].join(SIDECARS[0]), &a[..end_of_line(&a, 2)]).unwrap();
    let m = MergeOptions {
        sidecars: SIDECARS.iter().map(|s| (*s).to_owned()).collect(),
        ..MergeOptions::default()
    };
    let err = merge_with(&dirs, &root.join("merged2"), m).unwrap_err();
    assert!(err.to_string().contains("s1"), "{err}");
}
