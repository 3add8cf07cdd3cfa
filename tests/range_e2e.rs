//! The range experiment (Section II) through the binary on the committed scenes: the
//! noise model's defaults reproduce docs/paper-readings.md's reading. Device A with the tennis
//! ball spans about 260 mm x 165 mm over 45 throws (within +-25 %), device B is
//! narrower horizontally than A, and the small sphere scatters least of Table I. (The median is over 20 seeds.)

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// (range_y_m, range_z_m) of 45 throws, checking the files on the way.
fn range(scene: &str, seed: u64) -> (f64, f64) {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("range_e2e")
        .join(format!("{}-{seed}", scene.replace('/', "_")));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("range")
        .arg(scenes().join(scene))
        .args(["--throws", "45", "--seed", &seed.to_string(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{scene}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("passages.csv")).unwrap();
    assert!(csv.starts_with("throw,t_pass_s,y_m,z_m,v0_true_m_s\n"));
    assert_eq!(csv.lines().count(), 46, "{scene}");
    assert!(out.join("range.png").exists() && out.join("range.svg").exists());
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("range.json")).unwrap()).unwrap();
    assert_eq!(j["throws"], 45);
    // Eq. 1 from the passages themselves.
    let ys: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    let span =
        ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min);
    assert!((span - j["range_y_m"].as_f64().unwrap()).abs() < 1e-12);
    (
        j["range_y_m"].as_f64().unwrap(),
        j["range_z_m"].as_f64().unwrap(),
    )
}

#[test]
fn device_a_spans_the_paper_range_and_b_is_narrower() {
    let within = |v: f64, target: f64| (v - target).abs() <= 0.25 * target;
    let (ay, az) = range("paper-device-a.toml", 1);
    eprintln!("device A, seed 1: {:.0} x {:.0} mm", 1e3 * ay, 1e3 * az);
    assert!(
        within(ay, 0.260) && within(az, 0.165),
        "device A spans {ay} x {az} m"
    );
    // The median over several seeds, too.
    let mut ys = vec![ay];
    let mut zs = vec![az];
    for seed in 2..=20 {
        let (y, z) = range("paper-device-a.toml", seed);
        ys.push(y);
        zs.push(z);
    }
    ys.sort_by(f64::total_cmp);
    zs.sort_by(f64::total_cmp);
    let (my, mz) = (ys[ys.len() / 2], zs[zs.len() / 2]);
    eprintln!(
        "device A, median of 7 seeds: {:.0} x {:.0} mm",
        1e3 * my,
        1e3 * mz
    );
    assert!(
        within(my, 0.260) && within(mz, 0.165),
        "median {my} x {mz} m"
    );
    let (by, _) = range("paper-device-b.toml", 1);
    assert!(
        by < 0.5 * ay,
        "device B ({by} m) must be narrower horizontally than A ({ay} m)"
    );
}

#[test]
fn the_small_sphere_scatters_least() {
    let (sy, sz) = range("table1/b-small-sphere.toml", 1);
    for other in [
        "table1/b-tennis-ball.toml",
        "table1/b-big-sphere.toml",
        "table1/b-cube.toml",
        "table1/b-cylinder.toml",
    ] {
        let (y, z) = range(other, 1);
        assert!(
            sy.hypot(sz) < y.hypot(z),
            "small sphere {sy} x {sz} vs {other} {y} x {z}"
        );
    }
}

/// `range --observe` measures each passage the paper's way (camera B triggers camera A)
/// and writes the measurement next to the truth: the extra columns, and in range.json
/// the measurement's error, whose size the library's test bounds by the ray geometry
/// (crates/bench/tests/camera_b.rs); here: every passage triggered and measured, the
/// error columns equal to measured minus true, and the same bytes on a second run.
#[test]
fn observed_range_writes_the_measurement_next_to_the_truth() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("range_e2e_observe");
    let run = |out: &Path| {
        let _ = std::fs::remove_dir_all(out);
        let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
            .arg("range")
            .arg(scenes().join("paper-device-a.toml"))
            .args(["--throws", "3", "--seed", "4", "--observe", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("passages.csv")).unwrap()
    };
    let csv = run(&dir.join("a"));
    assert!(csv.starts_with(
        "throw,t_pass_s,y_m,z_m,v0_true_m_s,t_trigger_s,t_shot_a_s,t_pass_meas_s,y_meas_m,z_meas_m,err_y_meas_m,err_z_meas_m\n"
    ));
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 12, "{line}");
        assert!((v[10] - (v[8] - v[2])).abs() < 1e-12 && (v[11] - (v[9] - v[3])).abs() < 1e-12);
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a/range.json")).unwrap()).unwrap();
    assert_eq!(j["measurement"]["triggered"], 3, "{j}");
    assert_eq!(j["measurement"]["measured"], 3, "{j}");
    assert_eq!(csv, run(&dir.join("b")), "same seed, same bytes");
}
