//! Malformed scenes must give exit status 2 and a message naming the file, the line and
//! column, and the dotted field (issue 2). Each case edits one line of the paper scene
//! and checks that the error points at that very line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_catchbench")
}

fn paper_scene() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn temp_scene(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene_errors");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn check(path: &Path, extra: &[&str]) -> Output {
    Command::new(bin())
        .arg("check")
        .arg(path)
        .args(extra)
        .output()
        .unwrap()
}

/// Replaces the line starting with `prefix` (the first one after `section`) by `new`,
/// and returns the text and the 1-based number of that line.
fn edit(section: &str, prefix: &str, new: &str) -> (String, usize) {
    let text = paper_scene();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let start = lines
        .iter()
        .position(|l| l.trim() == section)
        .unwrap_or_else(|| panic!("no {section}"));
    let i = (start..lines.len())
        .find(|&i| lines[i].starts_with(prefix))
        .unwrap_or_else(|| panic!("no line {prefix} after {section}"));
    lines[i] = new.to_owned();
    (lines.join("\n") + "\n", i + 1)
}

/// Asserts status 2 and a message `path:line:col: ... field` on stderr.
fn assert_error(name: &str, section: &str, prefix: &str, new: &str, field: &str) {
    let (text, line) = edit(section, prefix, new);
    let path = temp_scene(name, &text);
    let out = check(&path, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{name}: status {:?}, stderr:\n{stderr}",
        out.status
    );
    let loc = format!("{}:{line}:", path.display());
    assert!(
        stderr.contains(&loc),
        "{name}: expected `{loc}` in:\n{stderr}"
    );
    assert!(
        stderr.contains(field),
        "{name}: expected field `{field}` in:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{name}: panicked:\n{stderr}");
}

#[test]
fn the_paper_scenes_are_valid() {
    for s in ["paper-device-a.toml", "paper-device-b.toml"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(s);
        let out = check(&p, &[]);
        assert!(
            out.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The resolved values are printed back, and parse again as the same scene.
        let printed = String::from_utf8(out.stdout).unwrap();
        assert!(printed.contains("deadline_s = 0.16"), "{printed}");
    }
}

/// Every scene the repository ships (the Table I ones and the fitted one inherit from a
/// paper scene) loads, validates and flies its dry run.
#[test]
fn every_shipped_scene_is_valid() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut scenes = Vec::new();
    let mut dirs = vec![root.clone()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() && p.file_name().is_some_and(|n| n != "observed") {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                scenes.push(p);
            }
        }
    }
    assert!(scenes.len() >= 9, "{scenes:?}");
    for p in &scenes {
        let out = check(p, &[]);
        assert!(
            out.status.success(),
            "{}: {}",
            p.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn syntax_error() {
    assert_error("syntax", "[object]", "mass_kg", "mass_kg 0.056", "object");
}

#[test]
fn unknown_top_level_key() {
    assert_error(
        "unknown_top",
        "[world]",
        "max_flight_s",
        "max_flight_time = 0.6",
        "world.max_flight_time",
    );
}

#[test]
fn unknown_nested_key() {
    assert_error(
        "unknown_nested",
        "[cameras.a.intrinsics]",
        "focal_length_m",
        "focal_lenght_m = 0.008",
        "focal_lenght_m",
    );
}

#[test]
fn wrong_type() {
    assert_error(
        "wrong_type",
        "[cameras.a]",
        "fps",
        "fps = \"fast\"",
        "cameras.a.fps",
    );
}

#[test]
fn negative_mass() {
    assert_error(
        "negative_mass",
        "[object]",
        "mass_kg",
        "mass_kg = -0.056",
        "object.mass_kg",
    );
}

#[test]
fn zero_fps() {
    assert_error(
        "zero_fps",
        "[cameras.a]",
        "fps",
        "fps = 0.0",
        "cameras.a.fps",
    );
}

#[test]
fn camera_behind_the_gate() {
    assert_error(
        "camera_behind",
        "[cameras.a.pose]",
        "position_m",
        "position_m = [2.0, 0.0, 1.4]",
        "cameras.a.pose.position_m",
    );
}

#[test]
fn camera_facing_away() {
    assert_error(
        "facing_away",
        "[cameras.a.pose]",
        "yaw_rad",
        "yaw_rad = 0.0",
        "cameras.a.pose",
    );
}

#[test]
fn tolerance_larger_than_workspace() {
    assert_error(
        "tolerance",
        "[gantry]",
        "gripper_tolerance_m",
        "gripper_tolerance_m = 0.5",
        "gantry.gripper_tolerance_m",
    );
}

#[test]
fn deadline_after_max_flight() {
    assert_error(
        "deadline",
        "[gantry]",
        "deadline_s",
        "deadline_s = 0.9",
        "gantry.deadline_s",
    );
}

#[test]
fn unknown_gantry_policy() {
    assert_error(
        "policy",
        "[gantry]",
        "deadline_s",
        "policy = \"early\"",
        "gantry.policy",
    );
}

/// The nominal throw reaches the gate 3.0 m / (10.07 m/s cos 0.16) = 0.302 s after
/// release even without air, so a deadline of 0.35 s lies after every passage.
#[test]
fn deadline_after_the_passage() {
    assert_error(
        "deadline-after-passage",
        "[gantry]",
        "deadline_s",
        "deadline_s = 0.35",
        "gantry.deadline_s",
    );
}

#[test]
fn last_replan_after_the_passage() {
    assert_error(
        "replan-after-passage",
        "[gantry]",
        "deadline_s",
        "replan_until_s = 0.31\ndeadline_s = 0.160",
        "gantry.replan_until_s",
    );
}

/// `readout = "window"` reads out only the tracker's search window: without one it is
/// an error at the readout's line.
#[test]
fn window_readout_without_a_tracker_window() {
    let (text, _) = edit("[tracker]", "roi_half_size_px", "# no search window");
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == "[cameras.a]")
        .unwrap();
    let readout = (at..lines.len())
        .find(|&i| lines[i].starts_with("readout"))
        .unwrap();
    lines[readout] = "readout = \"window\"".to_owned();
    let path = temp_scene("window-readout", &(lines.join("\n") + "\n"));
    let out = check(&path, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let loc = format!("{}:{}:", path.display(), readout + 1);
    assert!(stderr.contains(&loc), "expected `{loc}` in:\n{stderr}");
    assert!(stderr.contains("cameras.a.readout"), "{stderr}");
    // With the window it is a valid scene.
    let ok = check(
        Path::new(&format!(
            "{}/../../scenes/paper-device-a.toml",
            env!("CARGO_MANIFEST_DIR")
        )),
        &["--set", "cameras.a.readout=\"window\""],
    );
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn probability_above_one() {
    assert_error(
        "probability",
        "[barriers]",
        "fault_probability",
        "fault_probability = 1.5",
        "barriers.fault_probability",
    );
}

#[test]
fn unknown_enum_variant() {
    assert_error(
        "variant",
        "[tracker]",
        "vote",
        "vote = \"three_sided\"",
        "tracker.vote",
    );
}

#[test]
fn zero_physics_step() {
    assert_error(
        "dt",
        "[world]",
        "physics_dt_s",
        "physics_dt_s = 0.0",
        "world.physics_dt_s",
    );
}

#[test]
fn integer_where_a_count_is_negative() {
    assert_error(
        "negative_count",
        "[cameras.a.intrinsics]",
        "width_px",
        "width_px = -752",
        "cameras.a.intrinsics.width_px",
    );
}

#[test]
fn missing_field_names_it() {
    let (text, _) = edit("[object]", "mass_kg", "");
    let path = temp_scene("missing", &text);
    let out = check(&path, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("mass_kg") && stderr.contains(&path.display().to_string()),
        "{stderr}"
    );
}

#[test]
fn missing_file_is_reported() {
    let out = check(Path::new("/nonexistent/scene.toml"), &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("/nonexistent/scene.toml"), "{stderr}");
}

#[test]
fn bad_override_value_names_the_flag() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let out = check(&p, &["--set", "cameras.a.fps=0"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--set cameras.a.fps=0") && stderr.contains("cameras.a.fps"),
        "{stderr}"
    );
}

#[test]
fn unknown_override_path_names_the_flag() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let out = check(&p, &["--set", "gantry.speed=3"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--set gantry.speed=3"), "{stderr}");
}

#[test]
fn malformed_override_names_the_flag() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let out = check(&p, &["--set", "gantry.deadline_s"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--set gantry.deadline_s"), "{stderr}");
}

#[test]
fn override_applies() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let out = check(
        &p,
        &[
            "--set",
            "gantry.deadline_s=0.15",
            "--set",
            "tracker.vote=two_sided",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(
        printed.contains("deadline_s = 0.15") && printed.contains("vote = \"two_sided\""),
        "{printed}"
    );
}

#[test]
fn unknown_cli_flag_names_the_flag() {
    let out = Command::new(bin())
        .args(["check", "x.toml", "--bogus"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--bogus"), "{stderr}");
}

// Camera B (issue 4): the same strictness as camera A, plus its ROI and its geometry.

#[test]
fn camera_b_zero_fps() {
    assert_error(
        "b_zero_fps",
        "[cameras.b]",
        "fps",
        "fps = 0.0",
        "cameras.b.fps",
    );
}

#[test]
fn camera_b_unknown_key() {
    assert_error(
        "b_unknown_key",
        "[cameras.b]",
        "fps",
        "fps_hz = 215.0",
        "cameras.b.fps_hz",
    );
}

#[test]
fn camera_b_wrong_type() {
    assert_error(
        "b_wrong_type",
        "[cameras.b]",
        "observe_passage",
        "observe_passage = \"yes\"",
        "cameras.b.observe_passage",
    );
}

#[test]
fn camera_b_roi_leaves_the_sensor() {
    assert_error(
        "b_roi_rows",
        "[cameras.b]",
        "roi",
        "roi = { x_px = 0, y_px = 400, width_px = 752, height_px = 128 }",
        "cameras.b.roi.height_px",
    );
    assert_error(
        "b_roi_columns",
        "[cameras.b]",
        "roi",
        "roi = { x_px = 10, y_px = 176, width_px = 752, height_px = 128 }",
        "cameras.b.roi.width_px",
    );
}

#[test]
fn camera_b_roi_misses_the_plane() {
    assert_error(
        "b_roi_misses",
        "[cameras.b]",
        "roi",
        "roi = { x_px = 0, y_px = 0, width_px = 752, height_px = 64 }",
        "cameras.b.roi",
    );
}

#[test]
fn camera_b_empty_roi() {
    assert_error(
        "b_roi_empty",
        "[cameras.b]",
        "roi",
        "roi = { x_px = 0, y_px = 176, width_px = 752, height_px = 0 }",
        "cameras.b.roi.height_px",
    );
}

#[test]
fn camera_b_off_the_gate_plane() {
    assert_error(
        "b_off_plane",
        "[cameras.b.pose]",
        "position_m",
        "position_m = [3.2, -0.37, 1.0]",
        "cameras.b.pose.position_m",
    );
}

#[test]
fn camera_b_facing_away() {
    assert_error(
        "b_facing_away",
        "[cameras.b.pose]",
        "yaw_rad",
        "yaw_rad = -1.5707963267948966",
        "cameras.b.pose.yaw_rad",
    );
}

#[test]
fn camera_b_exposure_longer_than_its_frame() {
    // 5 ms is shorter than camera A's 11.5 ms frame, longer than B's 4.65 ms.
    assert_error(
        "b_exposure",
        "[cameras.b.sensor]",
        "exposure_s",
        "exposure_s = 0.005",
        "cameras.b.sensor.exposure_s",
    );
}

/// Scene files written before camera B existed still load: `[cameras.b]` is optional.
#[test]
fn a_scene_without_camera_b_loads() {
    let text = paper_scene();
    let start = text
        .find("\n# Camera B (P II-A)")
        .expect("the paper scene has camera B");
    let end = text.find("\n[tracker]").unwrap();
    let path = temp_scene(
        "no_camera_b",
        &format!("{}{}", &text[..start], &text[end..]),
    );
    let out = check(&path, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !String::from_utf8(out.stdout)
            .unwrap()
            .contains("[cameras.b]")
    );
}
