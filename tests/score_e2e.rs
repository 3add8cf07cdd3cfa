//! `study --save-measurements` and `catchbench score` through the binary, on the real
//! loop: the saved measurements are exactly what the estimators saw (the built-in
//! estimators, re-run on them here, give throws.csv's predictions bit for bit), shards
//! merge them into the single run's bytes, and predictions scored from elsewhere are
//! judged exactly as the loop judged the same predictions.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use catchbench_bench::{
    MEASUREMENTS_FILE, SETUP_FILE, SavedMeasurements, SavedSetup, SavedTruth, TRUTH_FILE,
    scene_file,
};
use catchbench_predict::{Measurements, PixelObservation};
use catchbench_recorded::params::estimator_of;
use catchbench_scene::{EstimatorKind, load_scene};

mod common;
use common::{fresh_dir, paper_scene};
fn catchbench(args: &[&str], paths: &[&Path]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_catchbench"));
    c.args(args);
    for p in paths {
        c.arg(p);
    }
    c.output().unwrap()
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

const STUDY: [&str; 9] = [
    "--throws",
    "4",
    "--seed",
    "3",
    "--estimators",
    "paper,ekf",
    "--save-measurements",
    "--quiet",
    "--out",
];

fn study(out: &Path, extra: &[&str]) {
    let mut args = vec!["study"];
    args.extend(extra);
    args.extend(STUDY);
    let s = paper_scene();
    ok(&catchbench(&args, &[out, &s]), "study");
}

fn text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// throws.csv's rows as maps from column to cell.
fn rows(d: &Path) -> Vec<HashMap<String, String>> {
    let t = text(&d.join("throws.csv"));
    let mut lines = t.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn jsonl<T: serde::de::DeserializeOwned>(p: &Path) -> Vec<T> {
    text(p)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn saved_measurements_are_what_the_estimators_saw_and_score_judges_as_the_loop() {
    let one = fresh_dir("score_e2e", "single");
    study(&one, &["--threads", "2"]);
    let csv = rows(&one);
    builtin_estimators_give_the_studys_predictions(&one, &csv);
    let pred_path = predictions_from_elsewhere_are_scored_like_the_loops(&one, &csv);
    a_throw_without_a_prediction_is_named(&one, &pred_path);
    shards_merge_into_the_single_runs_files(&one);
    resuming_without_save_measurements_is_refused(&one);
}

/// The built-in estimators on the saved measurements of the study in `one`: throws.csv's
/// (`csv`) predictions exactly.
fn builtin_estimators_give_the_studys_predictions(one: &Path, csv: &[HashMap<String, String>]) {
    let measured: Vec<SavedMeasurements> = jsonl(&one.join(MEASUREMENTS_FILE));
    let truth: Vec<SavedTruth> = jsonl(&one.join(TRUTH_FILE));
    let setup: Vec<SavedSetup> = serde_json::from_str(&text(&one.join(SETUP_FILE))).unwrap();
    assert_eq!((measured.len(), truth.len(), setup.len()), (4, 4, 1));
    let saved_scene = load_scene(&one.join(scene_file(0)), &[]).unwrap();
    let cam = setup[0].camera_a;
    for (k, m) in measured.iter().enumerate() {
        assert_eq!((m.throw, m.sweep_point), (k as u64, 0));
        assert_eq!((truth[k].throw, truth[k].sweep_point), (k as u64, 0));
        let arrived: Vec<PixelObservation> = m
            .detections
            .iter()
            .filter(|d| d.t_arrival_s <= setup[0].deadline_s)
            .map(|d| PixelObservation {
                t_s: d.t_s,
                u_px: d.u_px,
                v_px: d.v_px,
            })
            .collect();
        assert!(arrived.len() >= setup[0].min_detections, "throw {k}");
        let given = Measurements {
            t_launch_s: m.t_launch_s,
            v0_m_s: m.v0_m_s,
            detections: &arrived,
            barrier_times_s: m.barrier_times_s,
        };
        for (e, kind) in [("paper", EstimatorKind::Paper), ("ekf", EstimatorKind::Ekf)] {
            let row = csv
                .iter()
                .find(|r| r["throw"] == k.to_string() && r["estimator"] == e)
                .unwrap();
            let p = estimator_of(&saved_scene, kind)
                .predict(&cam, &given)
                .unwrap();
            assert_eq!(
                (p.y_m.to_string(), p.z_m.to_string()),
                (row["pred_y_m"].clone(), row["pred_z_m"].clone()),
                "throw {k} {e}"
            );
            let pass_y: f64 = row["pass_y_m"].parse().unwrap();
            assert_eq!(truth[k].pass_m.unwrap()[1], pass_y, "throw {k}");
        }
    }
}

/// Predictions from elsewhere: the paper estimator's, under another name, and those
/// moved 3 cm aside (beyond any gripper's tolerance), scored on the study in `one`.
/// Returns the predictions' file.
fn predictions_from_elsewhere_are_scored_like_the_loops(
    one: &Path,
    csv: &[HashMap<String, String>],
) -> PathBuf {
    let mut pred = String::from("# made elsewhere\nestimator,throw,y_m,z_m\n");
    for r in csv.iter().filter(|r| r["estimator"] == "paper") {
        let y: f64 = r["pred_y_m"].parse().unwrap();
        pred += &format!("mine,{},{},{}\n", r["throw"], r["pred_y_m"], r["pred_z_m"]);
        pred += &format!("aside,{},{},{}\n", r["throw"], y + 0.03, r["pred_z_m"]);
    }
    let pred_path = one.join("pred.csv");
    std::fs::write(&pred_path, &pred).unwrap();
    let scored = fresh_dir("score_e2e", "scored");
    ok(
        &catchbench(&["score"], &[one, &pred_path, Path::new("--out"), &scored]),
        "score",
    );
    let out = rows(&scored);
    assert_eq!(out.len(), 4 * 4);
    for k in 0..4 {
        let of = |e: &str| {
            out.iter()
                .find(|r| r["throw"] == k.to_string() && r["estimator"] == e)
                .unwrap()
                .clone()
        };
        let (paper, mut mine, aside) = (of("paper"), of("mine"), of("aside"));
        mine.insert("estimator".into(), "paper".into());
        assert_eq!(mine, paper, "throw {k}: scored like the loop's own");
        assert_eq!(aside["caught"], "false", "throw {k}");
    }
    assert!(scored.join("report/index.html").exists());
    let summary = text(&scored.join("summary.json"));
    assert!(summary.contains("\"estimator\": \"aside\""), "{summary}");
    pred_path
}

/// A throw without a prediction is named, and nothing is written.
fn a_throw_without_a_prediction_is_named(one: &Path, pred_path: &Path) {
    std::fs::write(pred_path, "throw,estimator,y_m,z_m\n0,mine,0.1,1.0\n").unwrap();
    let bad = fresh_dir("score_e2e", "scored_bad");
    let o = catchbench(&["score"], &[one, pred_path, Path::new("--out"), &bad]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("pred.csv") && err.contains("throw 1"), "{err}");
    assert!(!bad.join("throws.csv").exists());
}

/// Two shards merged: the single run's (`one`) measurement files, byte for byte.
fn shards_merge_into_the_single_runs_files(one: &Path) {
    let root = fresh_dir("score_e2e", "shards");
    let shards: Vec<PathBuf> = (0..2).map(|k| root.join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        study(s, &["--shard", &format!("{k}/2"), "--threads", "1"]);
    }
    let merged = root.join("merged");
    let mut args: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
    args.extend([Path::new("--out"), &merged]);
    ok(&catchbench(&["merge"], &args), "merge");
    for f in [
        MEASUREMENTS_FILE,
        TRUTH_FILE,
        SETUP_FILE,
        &scene_file(0),
        "throws.csv",
    ] {
        assert_eq!(text(&merged.join(f)), text(&one.join(f)), "{f}");
    }
}

/// Resuming a study that saves its measurements (`one`) without the flag is refused.
fn resuming_without_save_measurements_is_refused(one: &Path) {
    let o = catchbench(
        &[
            "study",
            "--throws",
            "4",
            "--seed",
            "3",
            "--estimators",
            "paper,ekf",
            "--resume",
            "--out",
        ],
        &[one, &paper_scene()],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--save-measurements"), "{err}");
}

/// Camera A's faults, as the estimators see them: with `timestamp_jitter_sd_s` the saved
/// detections carry the PC's stamps, off the exposure times by about that SD; with
/// `drop_probability` fewer frames are detected, about that share fewer.
#[test]
fn camera_a_faults_are_what_the_estimators_see() {
    let saved = |name: &str, set: &str| -> Vec<SavedMeasurements> {
        let d = fresh_dir("score_e2e", name);
        study(&d, &["--threads", "2", "--set", set]);
        jsonl(&d.join(MEASUREMENTS_FILE))
    };
    let clean = saved("faults-clean", "cameras.a.timestamp_jitter_sd_s=0");
    let jittered = saved("faults-jitter", "cameras.a.timestamp_jitter_sd_s=0.001");
    let dropped = saved("faults-drop", "cameras.a.drop_probability=0.3");
    let mut diffs = Vec::new();
    for (c, j) in clean.iter().zip(&jittered) {
        assert_eq!(c.throw, j.throw);
        // The frames are exposed at the same times (1 / 87 s apart): pair each stamp
        // with the nearest clean exposure time.
        for d in &j.detections {
            let nearest = c
                .detections
                .iter()
                .map(|e| d.t_s - e.t_s)
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .unwrap();
            diffs.push(nearest);
        }
    }
    assert!(diffs.len() >= 20, "{} detections", diffs.len());
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((0.0006..0.0016).contains(&rms), "stamp error RMS {rms} s");
    let count = |v: &[SavedMeasurements]| v.iter().map(|m| m.detections.len()).sum::<usize>();
    let kept = count(&dropped) as f64 / count(&clean) as f64;
    assert!(
        (0.5..0.9).contains(&kept),
        "{kept} of the detections kept at 30 % lost"
    );
    // A late barrier edge: the saved barrier times are the clean ones, or 1 ms later
    // (the timer's tick aside), never anything else.
    let late = {
        let d = fresh_dir("score_e2e", "faults-late");
        study(
            &d,
            &[
                "--set",
                "barriers.late_edge_probability=0.5",
                "--set",
                "barriers.late_edge_s=0.001",
            ],
        );
        jsonl::<SavedMeasurements>(&d.join(MEASUREMENTS_FILE))
    };
    let mut shifted = 0;
    for (c, l) in clean.iter().zip(&late) {
        let (Some(tc), Some(tl)) = (c.barrier_times_s, l.barrier_times_s) else {
            panic!("a barrier did not fire");
        };
        for (a, b) in tc.iter().zip(&tl) {
            let d = b - a;
            assert!(
                d.abs() < 2e-6 || (d - 0.001).abs() < 2e-6,
                "shifted by {d} s"
            );
            shifted += usize::from(d > 1e-4);
        }
    }
    assert!(
        (1..8).contains(&shifted),
        "{shifted} of 8 edges late at p = 0.5"
    );
}
