//! Watching a study and gating on it, through the binary:
//!
//! - off a terminal `study` prints plain progress lines (`--progress-every` shortens
//!   their interval), `--quiet` silences them, and `--json` prints exactly summary.json
//!   on stdout;
//! - `--require` judges a condition on the 95 % Wilson bound that makes it hardest to
//!   pass: a threshold just past that bound fails with exit status 4 naming it, one just
//!   short of it passes, and a malformed condition is a flag error (2) naming --require;
//! - `--keep-misses N` replays the first N missed throws: their rows are the study's,
//!   each has throw.png and throw.gif (camera A's annotated frames, one per frame the
//!   prediction saw), and the report shows them;
//! - `throw --out` writes throw.png and throw.gif, and the PNG frames only with --frames;
//! - a build without the `rerun` feature refuses `--rerun` and `--rerun-misses` by name.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{fresh_dir, paper_scene};
/// A two-throw study of paper and ekf, calibrated by the ground truth (the calibration
/// is not what these tests are about: skip its 21 rendered views).
fn study(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("study")
        .arg(paper_scene())
        .args([
            "--throws",
            "2",
            "--seed",
            "5",
            "--threads",
            "1",
            "--estimators",
            "paper,ekf",
            "--set",
            "cameras.a.calibration=ground_truth",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn group<'a>(s: &'a serde_json::Value, estimator: &str) -> &'a serde_json::Value {
    s["groups"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["estimator"] == estimator)
        .unwrap()
}

#[test]
fn progress_json_and_require() {
    let out = fresh_dir("watch_e2e", "progress");
    let o = study(
        &out,
        &[
            "--progress-every",
            "0",
            "--json",
            "--require",
            "catch_rate>=0",
        ],
    );
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "{stdout}\n{stderr}");
    // One plain line per unit written (the interval is 0 s), never a bar.
    for done in ["progress: 1/2 throws", "progress: 2/2 throws"] {
        assert!(stderr.contains(done), "no `{done}` in:\n{stderr}");
    }
    assert!(
        stderr.contains("throws/s") && stderr.contains("ETA"),
        "{stderr}"
    );
    assert!(!stderr.contains('\r'), "a bar on a pipe:\n{stderr}");
    // --json: stdout is summary.json, byte for byte.
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert_eq!(stdout, summary);
    assert!(
        stderr.contains("require: passed catch_rate>=0, paper"),
        "{stderr}"
    );

    // The Wilson bounds the conditions are judged on, from summary.json.
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let lo = group(&s, "ekf")["catch_rate_ci95"][0].as_f64().unwrap();
    let hi = group(&s, "paper")["over_20mm_rate"]["ci95"][1]
        .as_f64()
        .unwrap();
    assert!(hi > 0.0 && hi <= 1.0 && lo < 1.0);
    // Resumed (nothing left to run), quiet, with conditions just past the bounds.
    let past_lo = format!("ekf:catch_rate>={}", lo + 1e-6);
    let past_hi = format!("paper:over_20mm<={}", hi - 1e-6);
    let o = study(
        &out,
        &[
            "--resume",
            "--quiet",
            "--require",
            &past_lo,
            "--require",
            &past_hi,
        ],
    );
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("2 of 2 requirements failed"), "{stderr}");
    assert!(stderr.contains("ekf:catch_rate>=") && stderr.contains("paper:over_20mm<="));
    assert!(
        !stderr.contains("progress:"),
        "--quiet printed progress:\n{stderr}"
    );
    // ... and just short of them.
    let short_lo = format!("ekf:catch_rate>={}", (lo - 1e-6).max(0.0));
    let short_hi = format!("paper:over_20mm<={}", (hi + 1e-6).min(1.0));
    let o = study(
        &out,
        &[
            "--resume",
            "--quiet",
            "--require",
            &short_lo,
            "--require",
            &short_hi,
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The results did not change.
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        summary
    );
}

#[test]
fn bad_requirements_name_the_flag() {
    for cond in [
        "catch_rate=0.9",
        "catchrate>=0.9",
        "catch_rate>=1.5",
        "lsq:catch_rate>=0.9",
    ] {
        let o = study(&fresh_dir("watch_e2e", "bad-require"), &["--require", cond]);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cond}: {stderr}");
        assert!(stderr.contains("--require"), "{cond}: {stderr}");
    }
}

/// A build without the cargo feature `rerun` refuses its flags by name before any throw
/// (with it, tools/check-rerun reads a recording back with Rerun's own reader).
#[test]
#[cfg(not(feature = "rerun"))]
fn rerun_flags_without_the_feature_name_it() {
    let rrd = fresh_dir("watch_e2e", "no-rerun").join("t.rrd");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("throw")
        .arg(paper_scene())
        .arg("--rerun")
        .arg(&rrd)
        .output()
        .unwrap();
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--rerun") && stderr.contains("--features rerun"),
        "{stderr}"
    );
    assert!(!rrd.exists());
    let o = study(
        &fresh_dir("watch_e2e", "no-rerun-misses"),
        &["--keep-misses", "1", "--rerun-misses", "x"],
    );
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--rerun-misses"), "{stderr}");
}

/// The number of frames in a GIF, and whether any shows a green (annotation) pixel.
fn gif_frames(path: &Path) -> (usize, (u32, u32), bool) {
    use image::AnimationDecoder as _;
    let f = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(f)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    let size = frames[0].buffer().dimensions();
    let green = frames.iter().any(|fr| {
        fr.buffer().pixels().any(|p| {
            i32::from(p[1]) > i32::from(p[0]) + 80 && i32::from(p[1]) > i32::from(p[2]) + 80
        })
    });
    (frames.len(), size, green)
}

fn camera_a_rows(observations_csv: &Path) -> usize {
    std::fs::read_to_string(observations_csv)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("a"))
        .count()
}

#[test]
fn kept_misses_are_replayed_drawn_and_shown() {
    let out = fresh_dir("watch_e2e", "misses");
    // A gripper 0.1 mm wide catches nothing: every throw is a miss.
    let o = study(
        &out,
        &[
            "--set",
            "gantry.gripper_tolerance_m=0.0001",
            "--keep-misses",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let misses: Vec<String> = std::fs::read_dir(out.join("misses"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(misses, ["throw_000000_p0"]);
    let m = out.join("misses/throw_000000_p0");
    // The replay is throw 0 of the study: its record is throws.csv's first row.
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.join("throw.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("throws.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| first[head.iter().position(|h| *h == name).unwrap()];
    assert_eq!(rec["estimator"], "paper");
    assert_eq!(col("caught"), "false");
    // (serde_json's float parsing may be off by an ulp: compare as numbers.)
    let err_y: f64 = col("err_y_m").parse().unwrap();
    assert!((rec["err_y_m"].as_f64().unwrap() - err_y).abs() <= 1e-15 * err_y.abs().max(1e-3));
    // One GIF frame per camera A frame of the replay, annotated.
    let (n, size, green) = gif_frames(&m.join("throw.gif"));
    assert_eq!(n, camera_a_rows(&m.join("observations.csv")));
    assert_eq!(size, (376, 240), "half of camera A's 752 x 480");
    assert!(green, "no detection drawn in any frame");
    let png = image::open(m.join("throw.png")).unwrap();
    assert_eq!(png.width(), 2760);
    assert!(
        !m.join("frames").exists(),
        "frames written without being asked"
    );
    let index = std::fs::read_to_string(out.join("report/index.html")).unwrap();
    assert!(index.contains("Missed throws"), "no gallery");
    assert!(index.contains("../misses/throw_000000_p0/throw.png"));
    assert!(index.contains("Throw 0 (seed"));
}

#[test]
fn throw_out_writes_its_views() {
    let out = fresh_dir("watch_e2e", "throw");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("throw")
        .arg(paper_scene())
        .args([
            "--seed",
            "3",
            "--set",
            "cameras.a.calibration=ground_truth",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (n, _, green) = gif_frames(&out.join("throw.gif"));
    assert_eq!(n, camera_a_rows(&out.join("observations.csv")));
    assert!(green);
    assert!(image::open(out.join("throw.png")).is_ok());
    assert!(out.join("throw.svg").exists());
    assert!(!out.join("frames").exists(), "frames without --frames");
}
