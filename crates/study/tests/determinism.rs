//! Determinism as a feature: the same study gives byte-identical throws.csv and
//! summary.json for any thread count, and memory (the reorder buffer) stays bounded no
//! matter how many throws.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::time::Duration;

use catchbench_study::{RunOptions, run_study, throw_seed};
use common::*;

#[test]
fn threads_1_2_4_give_identical_bytes() {
    let spec = spec(40);
    let mut outputs = Vec::new();
    for t in [1, 2, 4] {
        let dir = scratch(&format!("threads_{t}"));
        let out = run_study(&spec, &opts(t), &dir, &runner(true)).unwrap();
        assert_eq!(out.units_run, 40 * 4);
        assert!(out.max_reorder_buffer <= out.reorder_window);
        outputs.push((
            read(&dir.join("throws.csv")),
            read(&dir.join("summary.json")),
        ));
    }
    assert_eq!(outputs[0], outputs[1], "threads 1 vs 2");
    assert_eq!(outputs[0], outputs[2], "threads 1 vs 4");

    // 40 throws × 4 sweep points × 2 estimators, plus the header.
    let text = String::from_utf8(outputs[0].0.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 40 * 4 * 2);
    assert!(lines[0].ends_with(
        ",in_reach,pass_meas_y_m,pass_meas_z_m,err_meas_y_m,err_meas_z_m,obs_err_y_m,obs_err_z_m,noise.scale,camera_a.fps"
    ));
    // Order: throw, then sweep point, then estimator; seeds from throw_seed.
    let second: Vec<&str> = lines[2].split(',').collect();
    assert_eq!(second[0], "0");
    assert_eq!(second[1], throw_seed(42, 0).to_string());
    assert_eq!(second[2], "0");
    assert_eq!(second[3], "lsq");
    let ninth: Vec<&str> = lines[9].split(',').collect();
    assert_eq!((ninth[0], ninth[2], ninth[3]), ("1", "0", "paper"));
}

#[test]
fn stateful_workers_give_the_same_bytes() {
    let spec = spec(12);
    let a = scratch("stateful_1");
    let b = scratch("stateful_3");
    run_study(&spec, &opts(1), &a, &runner(false)).unwrap();
    let r = StatefulRunner {
        delay: Duration::from_micros(300),
    };
    run_study(&spec, &opts(3), &b, &r).unwrap();
    assert_eq!(read(&a.join("throws.csv")), read(&b.join("throws.csv")));
}

/// 20,000 throws (40,000 units with a 2-point sweep) through 2 threads: the reorder
/// buffer never holds more than its window, however far the run goes.
#[test]
fn reorder_buffer_stays_bounded_over_20000_throws() {
    let mut spec = spec(20_000);
    spec.sweeps.truncate(1);
    spec.estimators.truncate(1);
    let dir = scratch("memory_flat");
    let o = RunOptions {
        reorder_window: Some(8),
        min_sync_interval: Duration::from_millis(100),
        ..opts(2)
    };
    let out = run_study(&spec, &o, &dir, &runner(false)).unwrap();
    assert_eq!(out.units_run, 40_000);
    assert_eq!(out.reorder_window, 8);
    assert!(
        out.max_reorder_buffer <= 8,
        "reorder buffer reached {}",
        out.max_reorder_buffer
    );
    let text = std::fs::read_to_string(dir.join("throws.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 40_000);
}

#[test]
fn runner_errors_stop_the_study_and_name_the_throw() {
    let spec = spec(10);
    let dir = scratch("runner_error");
    let r = catchbench_study::FnRunner(
        |i: u64, seed: u64, p: &catchbench_study::SweepPoint, e: &[String]| {
            if i == 6 && p.index == 1 {
                Err("renderer lost".to_owned())
            } else {
                Ok(fake_throw(seed, p, e))
            }
        },
    );
    let err = run_study(&spec, &opts(2), &dir, &r).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("throw 6") && msg.contains("sweep point 1"),
        "{msg}"
    );
    assert!(msg.contains("renderer lost"), "{msg}");

    // Wrong rows (an estimator missing) are an error too.
    let dir = scratch("runner_contract");
    let r = catchbench_study::FnRunner(
        |_i: u64, seed: u64, p: &catchbench_study::SweepPoint, e: &[String]| {
            Ok(fake_throw(seed, p, &e[..1]))
        },
    );
    let err = run_study(&spec, &opts(1), &dir, &r).unwrap_err();
    assert!(err.to_string().contains("one per estimator"), "{err}");
}

#[test]
fn existing_output_without_resume_is_refused() {
    let spec = spec(3);
    let dir = scratch("exists");
    run_study(&spec, &opts(1), &dir, &runner(false)).unwrap();
    let err = run_study(&spec, &opts(1), &dir, &runner(false)).unwrap_err();
    assert!(err.to_string().contains("--resume"), "{err}");
}

/// The fake throws of `units`, each unit's output.
fn fake_outputs(
    units: &[catchbench_study::Unit<'_>],
    estimators: &[String],
) -> Vec<Result<catchbench_study::UnitOutput, String>> {
    units
        .iter()
        .map(|u| {
            Ok(catchbench_study::UnitOutput {
                rows: fake_throw(u.seed, u.point, estimators),
                sidecars: Vec::new(),
            })
        })
        .collect()
}

/// A worker that runs whole batches and notes each batch's units, to see what the
/// engine hands it; with `drop_last`, it leaves out each batch's last unit.
struct BatchRunner {
    batches: std::sync::Mutex<Vec<Vec<(u64, u32)>>>,
    drop_last: bool,
}

struct BatchWorker<'a>(&'a BatchRunner);

impl catchbench_study::ThrowWorker for BatchWorker<'_> {
    fn run(
        &mut self,
        _index: u64,
        seed: u64,
        point: &catchbench_study::SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<catchbench_study::ThrowRow>, String> {
        Ok(fake_throw(seed, point, estimators))
    }

    fn run_batch(
        &mut self,
        units: &[catchbench_study::Unit<'_>],
        estimators: &[String],
    ) -> Vec<Result<catchbench_study::UnitOutput, String>> {
        let noted = units.iter().map(|u| (u.index, u.point.index)).collect();
        self.0.batches.lock().unwrap().push(noted);
        let kept = units.len().saturating_sub(usize::from(self.0.drop_last));
        fake_outputs(&units[..kept], estimators)
    }
}

impl catchbench_study::ThrowRunner for BatchRunner {
    fn worker(&self) -> Result<Box<dyn catchbench_study::ThrowWorker + '_>, String> {
        Ok(Box::new(BatchWorker(self)))
    }
}

#[test]
fn batches_of_any_size_give_identical_bytes() {
    let spec = spec(13);
    let reference = scratch("batch_reference");
    run_study(&spec, &opts(1), &reference, &runner(false)).unwrap();
    let expected = read(&reference.join("throws.csv"));
    for (threads, batch) in [(1, 1), (1, 5), (3, 7), (2, 64)] {
        let dir = scratch(&format!("batch_{threads}_{batch}"));
        let r = BatchRunner {
            batches: std::sync::Mutex::new(Vec::new()),
            drop_last: false,
        };
        let o = RunOptions {
            batch,
            ..opts(threads)
        };
        let out = run_study(&spec, &o, &dir, &r).unwrap();
        assert_eq!(out.units_run, 13 * 4);
        assert_eq!(out.reorder_window, 4 * threads * batch);
        assert_eq!(
            read(&dir.join("throws.csv")),
            expected,
            "{threads} threads, batch {batch}"
        );
        let batches = r.batches.into_inner().unwrap();
        // Every unit once, in batches of at most `batch` consecutive units (throw-major,
        // sweep point 0..4), and the first batch full.
        assert_eq!(batches.iter().map(Vec::len).sum::<usize>(), 13 * 4);
        assert!(batches.iter().all(|b| b.len() <= batch));
        assert_eq!(batches.iter().map(Vec::len).max(), Some(batch.min(13 * 4)));
        for b in &batches {
            let units: Vec<u64> = b.iter().map(|&(i, p)| i * 4 + u64::from(p)).collect();
            assert!(units.windows(2).all(|w| w[1] == w[0] + 1), "{units:?}");
        }
    }
}

#[test]
fn a_batch_with_too_few_outputs_is_an_error_naming_the_throw() {
    let short = BatchRunner {
        batches: std::sync::Mutex::new(Vec::new()),
        drop_last: true,
    };
    let dir = scratch("batch_short");
    let o = RunOptions {
        batch: 3,
        ..opts(1)
    };
    let err = run_study(&spec(4), &o, &dir, &short)
        .unwrap_err()
        .to_string();
    // Units 0..3 are one batch: throw 0 at points 0, 1, 2; point 2's is missing.
    assert!(
        err.contains("throw 0") && err.contains("sweep point 2"),
        "{err}"
    );
    assert!(err.contains("too few"), "{err}");
}

#[test]
fn a_panicking_runner_is_an_error_naming_the_throw_in_any_batch() {
    let r = catchbench_study::FnRunner(
        |i: u64, seed: u64, p: &catchbench_study::SweepPoint, e: &[String]| {
            assert!(i != 2, "no throw 2");
            Ok(fake_throw(seed, p, e))
        },
    );
    for batch in [1, 3] {
        let dir = scratch(&format!("batch_panic_{batch}"));
        let o = RunOptions { batch, ..opts(1) };
        let err = run_study(&spec(4), &o, &dir, &r).unwrap_err().to_string();
        assert!(err.contains("the runner panicked"), "batch {batch}: {err}");
        assert!(err.contains("throw 2"), "batch {batch}: {err}");
    }
}
