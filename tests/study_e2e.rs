//! Studies through the binary, with the real closed loop (rapier, wgpu, tracker,
//! predictor, gantry): byte-identical results for any thread count, for 4 shards run as
//! separate processes and merged, and for a run resumed after it was cut off.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{fresh_dir, paper_scene};

const THROWS: &str = "6";
fn study(out: &Path, extra: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("study")
        .arg(paper_scene())
        .args([
            "--throws",
            THROWS,
            "--seed",
            "5",
            "--estimators",
            "paper,lsq",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "study {extra:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn read(d: &Path, f: &str) -> Vec<u8> {
    std::fs::read(d.join(f)).unwrap_or_else(|e| panic!("{}: {e}", d.join(f).display()))
}

#[test]
fn threads_shards_and_resume_give_the_same_bytes() {
    let one = fresh_dir("study_e2e", "threads1");
    study(&one, &["--threads", "1"]);
    let csv = String::from_utf8(read(&one, "throws.csv")).unwrap();
    // 6 throws x 2 estimators, plus the header.
    assert_eq!(csv.lines().count(), 13, "{csv}");
    assert!(one.join("report/index.html").exists());

    let two = fresh_dir("study_e2e", "threads2");
    study(&two, &["--threads", "2"]);
    for f in ["throws.csv", "summary.json", "study.json"] {
        assert_eq!(
            read(&one, f),
            read(&two, f),
            "{f} differs between 1 and 2 threads"
        );
    }

    // Four shards as four processes, then merged.
    let shards: Vec<PathBuf> = (0..4)
        .map(|k| fresh_dir("study_e2e", &format!("shard{k}")))
        .collect();
    let handles: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let d = d.clone();
            std::thread::spawn(move || study(&d, &["--threads", "1", "--shard", &format!("{k}/4")]))
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
    let merged = fresh_dir("study_e2e", "merged");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["throws.csv", "summary.json", "study.json"] {
        assert_eq!(
            read(&one, f),
            read(&merged, f),
            "{f} differs between 1 run and 4 merged shards"
        );
    }
    // A missing shard is an error.
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("merge")
        .args(&shards[..3])
        .arg("--out")
        .arg(fresh_dir("study_e2e", "merged-missing"))
        .output()
        .unwrap();
    assert!(!o.status.success(), "merging 3 of 4 shards must fail");

    // A run cut off mid-row, resumed.
    let cut = fresh_dir("study_e2e", "resumed");
    study(&cut, &["--threads", "2"]);
    let full = read(&cut, "throws.csv");
    let text = String::from_utf8(full.clone()).unwrap();
    let keep: usize = text.lines().take(6).map(|l| l.len() + 1).sum::<usize>() + 17;
    std::fs::write(cut.join("throws.csv"), &full[..keep]).unwrap();
    study(&cut, &["--threads", "2", "--resume"]);
    assert_eq!(read(&cut, "throws.csv"), full, "resumed throws.csv differs");
    assert_eq!(read(&cut, "summary.json"), read(&one, "summary.json"));
}

#[test]
fn bad_study_flags_name_the_flag() {
    for (args, flag) in [
        (vec!["--sweep", "gantry.deadline_s"], "--sweep"),
        (vec!["--estimators", "kalman"], "--estimators"),
        (vec!["--shard", "5/4"], "shard"),
        // A swept value the scene refuses names the sweep, not a --set of its own.
        (
            vec!["--sweep", "cameras.a.fps=0,87"],
            "(--sweep) cameras.a.fps=0",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
            .arg("study")
            .arg(paper_scene())
            .args(["--throws", "2", "--out"])
            .arg(fresh_dir("study_e2e", "bad"))
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
    }
}

/// The error budget: every configuration runs the same throws (paired), and each row's
/// difference is the difference of its catches against its reference configuration.
#[test]
fn budget_pairs_every_source() {
    let out = fresh_dir("study_e2e", "budget");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("budget")
        .arg(paper_scene())
        .args(["--throws", "2", "--seed", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("budget.json")).unwrap()).unwrap();
    let rows = b["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["source"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "launch scatter",
            "drag scatter",
            "turbulence",
            "barrier timing",
            "pixel noise",
            "calibration error",
            "processing latency"
        ]
    );
    let caught = |v: &serde_json::Value| v["caught"].as_i64().unwrap();
    let (on, off) = (caught(&b["all_on"]), caught(&b["all_off"]));
    assert_eq!(b["all_off"]["delta_caught"].as_i64().unwrap(), off - on);
    for r in rows {
        assert_eq!(
            r["only_off"]["delta_caught"].as_i64().unwrap(),
            caught(&r["only_off"]) - on,
            "{r}"
        );
        assert_eq!(
            r["only_on"]["delta_caught"].as_i64().unwrap(),
            caught(&r["only_on"]) - off,
            "{r}"
        );
    }
    // Each configuration's prediction errors are those of its own throws.csv.
    let errors_of = |dir: &Path| -> (u64, f64, f64) {
        let text = String::from_utf8(read(dir, "throws.csv")).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
        let (cy, cz) = (col("err_y_m"), col("err_z_m"));
        let errs: Vec<(f64, f64)> = lines
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                Some((f[cy].parse().ok()?, f[cz].parse().ok()?))
            })
            .collect();
        assert!(!errs.is_empty(), "{}: no predicted throw", dir.display());
        let n = errs.len() as f64;
        let rms =
            |k: fn(&(f64, f64)) -> f64| (errs.iter().map(|e| k(e).powi(2)).sum::<f64>() / n).sqrt();
        (errs.len() as u64, rms(|e| e.0), rms(|e| e.1))
    };
    for (key, dir) in [("all_on", "all-on"), ("all_off", "all-off")] {
        let (n, ry, rz) = errors_of(&out.join(dir));
        let e = &b[key]["errors"];
        assert_eq!(e["predicted"].as_u64().unwrap(), n, "{key}");
        assert!(
            (e["rms_y_m"].as_f64().unwrap() - ry).abs() <= 1e-12 * ry.max(1.0),
            "{key}"
        );
        assert!(
            (e["rms_z_m"].as_f64().unwrap() - rz).abs() <= 1e-12 * rz.max(1.0),
            "{key}"
        );
    }
    // The same seeds in every configuration: "all on" is the plain study of the scene.
    let plain = fresh_dir("study_e2e", "budget-plain");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("study")
        .arg(paper_scene())
        .args(["--throws", "2", "--seed", "3", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        read(&plain, "throws.csv"),
        read(&out.join("all-on"), "throws.csv")
    );
}

/// The progress bar (throws done, throws/s, ETA) is drawn on stderr when it is a
/// terminal, and not otherwise. The terminal is a pseudo-terminal
/// from util-linux's `script` (Debian's essential bsdutils).
#[test]
fn progress_bar_only_on_a_terminal() {
    let quote = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', r"'\''"));
    let tty = fresh_dir("study_e2e", "progress_tty");
    let cmd = format!(
        // The calibration is not what this test is about: skip its 21 rendered views.
        "{} study {} --throws 2 --seed 5 --estimators paper \
         --set cameras.a.calibration=ground_truth --out {}",
        quote(Path::new(env!("CARGO_BIN_EXE_catchbench"))),
        quote(&paper_scene()),
        quote(&tty)
    );
    let o = Command::new("script")
        .args(["-q", "-e", "-c", &cmd, "/dev/null"])
        .output()
        .expect("util-linux `script` runs the study in a pseudo-terminal");
    let shown = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{shown}");
    assert!(
        shown.contains("2/2 throws") && shown.contains("throws/s") && shown.contains("ETA"),
        "no progress bar on a terminal:\n{shown}"
    );

    let piped = fresh_dir("study_e2e", "progress_piped");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("study")
        .arg(paper_scene())
        .args([
            "--throws",
            "2",
            "--seed",
            "5",
            "--estimators",
            "paper",
            "--set",
            "cameras.a.calibration=ground_truth",
            "--out",
        ])
        .arg(&piped)
        .output()
        .unwrap();
    assert!(o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Off a terminal progress comes as plain lines (tests/watch_e2e.rs), never as a bar
    // redrawn with carriage returns.
    assert!(
        !stderr.contains('\r'),
        "a progress bar on a pipe:\n{stderr}"
    );
    // The bar changes nothing else.
    assert_eq!(read(&tty, "throws.csv"), read(&piped, "throws.csv"));
}
