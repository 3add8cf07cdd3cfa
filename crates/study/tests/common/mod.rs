//! A deterministic fake throw runner for testing the engine: it draws a passage point
//! and prediction errors from ChaCha8 seeded by the throw's seed (so throw i is the same
//! throw at every sweep point and for every estimator: common random numbers), scales
//! the error by the sweep's `noise.scale` and the estimator, and catches when the
//! gripper error is within a ±10 mm gripper.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use catchbench_study::{
    FnRunner, RunOptions, StudySpec, SweepPoint, ThrowRow, ThrowRunner, ThrowWorker, parse_sweep,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Half the fake gripper's width (m).
pub const HALF_GRIPPER_M: f64 = 0.010;

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller: enough for a fake.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One fake throw for all estimators.
pub fn fake_throw(seed: u64, point: &SweepPoint, estimators: &[String]) -> Vec<ThrowRow> {
    let scale: f64 = point
        .overrides
        .iter()
        .find(|(k, _)| k == "noise.scale")
        .map_or(1.0, |(_, v)| v.parse().unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pass_y = 0.05 * gauss(&mut rng);
    let pass_z = 1.0 + 0.03 * gauss(&mut rng);
    let v0 = 4.0 + 0.1 * gauss(&mut rng);
    let detected = rng.random::<f64>() > 0.03;
    let base = [gauss(&mut rng), gauss(&mut rng)];
    let lag = [gauss(&mut rng), gauss(&mut rng)];
    estimators
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let sd = 0.008 * scale * (1.0 + 0.5 * k as f64);
            let mut row = ThrowRow {
                estimator: e.clone(),
                v0_true_m_s: v0,
                in_reach: pass_y.abs() < 0.09,
                ..ThrowRow::default()
            };
            if !detected {
                row.miss_reason = Some("not_detected".into());
                return row;
            }
            let (ey, ez) = (sd * base[0], sd * base[1]);
            row.err_y_m = Some(ey);
            row.err_z_m = Some(ez);
            row.pass_y_m = Some(pass_y);
            row.pass_z_m = Some(pass_z);
            // The paper-style measured passage: the truth plus a measurement error.
            row.pass_meas_y_m = Some(pass_y + 0.5 * sd * lag[0]);
            row.pass_meas_z_m = Some(pass_z - 0.018);
            row.err_meas_y_m = Some(ey - 0.5 * sd * lag[0]);
            row.err_meas_z_m = Some(ez + 0.018);
            row.pred_y_m = Some(pass_y + ey);
            row.pred_z_m = Some(pass_z + ez);
            row.v0_measured_m_s = Some(v0 + 0.01);
            row.frames_detected = 10 + (seed % 7) as u32;
            let gy = ey + 0.001 * lag[0];
            let gz = ez + 0.001 * lag[1];
            row.gripper_err_y_m = Some(gy);
            row.gripper_err_z_m = Some(gz);
            if !row.in_reach {
                row.miss_reason = Some("out_of_reach".into());
            } else if gy.abs() <= HALF_GRIPPER_M && gz.abs() <= HALF_GRIPPER_M {
                row.caught = true;
            } else {
                row.miss_reason = Some("prediction_error".into());
            }
            row
        })
        .collect()
}

/// A stateless fake runner; `jitter` sleeps 0–2 ms per throw (by seed) so that threads
/// finish out of order.
pub fn runner(jitter: bool) -> impl ThrowRunner {
    FnRunner(
        move |_i: u64, seed: u64, p: &SweepPoint, e: &[String]| -> Result<Vec<ThrowRow>, String> {
            if jitter {
                std::thread::sleep(Duration::from_micros(seed % 2000));
            }
            Ok(fake_throw(seed, p, e))
        },
    )
}

/// A runner with per-thread state (counts its throws) to exercise the worker API.
#[derive(Debug, Default)]
pub struct StatefulRunner {
    pub delay: Duration,
}

struct Counter {
    done: u64,
    delay: Duration,
}

impl ThrowWorker for Counter {
    fn run(
        &mut self,
        _index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<ThrowRow>, String> {
        self.done += 1;
        std::thread::sleep(self.delay);
        Ok(fake_throw(seed, point, estimators))
    }
}

impl ThrowRunner for StatefulRunner {
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String> {
        Ok(Box::new(Counter {
            done: 0,
            delay: self.delay,
        }))
    }
}

/// A study spec with a 2 × 2 sweep and two estimators.
pub fn spec(throws: u64) -> StudySpec {
    StudySpec {
        seed: 42,
        throws,
        sweeps: vec![
            parse_sweep("noise.scale=0.5:1.0:0.5").unwrap(),
            parse_sweep("camera_a.fps=87,215").unwrap(),
        ],
        estimators: vec!["paper".into(), "lsq".into()],
        scene_digest: "sha256:fake".into(),
        code_version: "test".into(),
    }
}

/// Options for tests: no progress bar, no report unless asked.
pub fn opts(threads: usize) -> RunOptions {
    RunOptions {
        threads,
        progress: false,
        report: false,
        ..RunOptions::default()
    }
}

/// A fresh, empty scratch folder under the target dir (kept after the test for
/// inspection; wiped at the start).
pub fn scratch(name: &str) -> PathBuf {
    let base = option_env!("CARGO_TARGET_TMPDIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
        .join("catchbench-study-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    base
}

pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}
