//! `study --installations N`: N installations of the scene's fleet, each the same scene
//! with its per-installation quantities drawn, throwing the same seeds. throws.csv gains
//! the `installation` column, summary.json the spread across installations, and study
//! throw i of installation k is `catchbench throw --set installation=k` with throw i's
//! seed. Bad counts and a scene without a fleet are refused by flag.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{catchbench, fresh_dir, made_dir, repo};

/// The Section V scene with a fleet: camera A's pose and the gantry's registration
/// drawn per installation.
fn fleet_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("fleet.toml");
    let base = repo("scenes/paper-device-a-section-v.toml");
    std::fs::write(
        &p,
        format!(
            "base = \"{}\"\n[fleet]\nseed = 5\n[fleet.spread_sd]\n\
             \"cameras.a.bump_deg\" = [0.05, 0.05, 0.0]\n\
             \"gantry.registration_offset_y_m\" = 0.003\n",
            base.display()
        ),
    )
    .unwrap();
    p
}

const FAST: [&str; 6] = [
    "--set",
    "cameras.b.observe_passage=false",
    "--set",
    "cameras.a.calibration=\"ground_truth\"",
    "--estimators",
    "paper",
];

#[test]
fn installations_are_swept_and_summarised_and_replayable() {
    let dir = made_dir("installations_e2e", "fleet");
    let scene = fleet_scene(&dir);
    let out = fresh_dir("installations_e2e", "study");
    let s = scene.to_str().unwrap();
    let o = out.to_str().unwrap();
    let mut args = vec![
        "study",
        s,
        "--throws",
        "3",
        "--seed",
        "2",
        "--installations",
        "3",
        "--out",
        o,
        "--quiet",
    ];
    args.extend(FAST);
    let run = catchbench(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("throws.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"installation"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 9, "3 throws x 3 installations");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // The same seed in every installation (common random numbers), different cells.
    for throw in ["0", "1", "2"] {
        let of: Vec<&Vec<&str>> = rows.iter().filter(|r| r[col("throw")] == throw).collect();
        assert_eq!(of.len(), 3);
        assert!(of.iter().all(|r| r[col("seed")] == of[0][col("seed")]));
        assert_ne!(of[0][col("obs_err_y_m")], of[1][col("obs_err_y_m")]);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let fleet = &summary["fleet"][0];
    assert_eq!(fleet["installations"], 3);
    assert_eq!(fleet["estimator"], "paper");
    assert_eq!(fleet["throws_per_installation"], 3);
    assert!(fleet["catch_rate"]["median"].is_number());
    assert_eq!(summary["groups"][0]["scored_against"]["observed_throws"], 3);

    // Study throw 1 of installation 2, thrown alone.
    let r = rows
        .iter()
        .find(|r| r[col("throw")] == "1" && r[col("installation")] == "2")
        .unwrap();
    let one = fresh_dir("installations_e2e", "one");
    let mut args = vec![
        "throw",
        s,
        "--seed",
        r[col("seed")],
        "--set",
        "installation=2",
        "--set",
        "balls.ball=1",
        "--out",
        one.to_str().unwrap(),
    ];
    args.extend(&FAST[..4]);
    let run = catchbench(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("throw.json")).unwrap()).unwrap();
    // throw.json holds the first estimator's record at its top level.
    let obs_y: f64 = r[col("obs_err_y_m")].parse().unwrap();
    assert_eq!(rec["obs_err_m"][0].as_f64(), Some(obs_y));
    let err_y: f64 = r[col("err_y_m")].parse().unwrap();
    assert_eq!(rec["err_y_m"].as_f64(), Some(err_y));
}

#[test]
fn bad_installation_counts_are_refused_by_flag() {
    let dir = made_dir("installations_e2e", "bad");
    let scene = fleet_scene(&dir);
    let out = fresh_dir("installations_e2e", "bad-out");
    let zero = catchbench(&[
        "study",
        scene.to_str().unwrap(),
        "--throws",
        "1",
        "--installations",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(zero.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&zero.stderr).contains("--installations"));
    let paper = repo("scenes/paper-device-a.toml");
    let none = catchbench(&[
        "study",
        paper.to_str().unwrap(),
        "--throws",
        "1",
        "--installations",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(none.status.code(), Some(2));
    let e = String::from_utf8_lossy(&none.stderr);
    assert!(
        e.contains("--installations") && e.contains("[fleet]"),
        "{e}"
    );
}
