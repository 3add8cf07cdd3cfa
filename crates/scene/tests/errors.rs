//! Malformed scenes are refused with a message naming the file, the line and column of
//! the value, and the dotted field. Each case edits one line of the paper scene and
//! checks, on `load_scene_str` (no binary, no GPU, no rapier run), that the error points
//! at that very line. The end-to-end cases through `catchbench check` (exit status 2,
//! the flags, the shipped scenes) are in the top-level tests/scene_errors.rs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use catchbench_scene::{load_scene_str, parse_override};

fn paper_scene() -> (String, PathBuf) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (text, p)
}

/// Replaces the line starting with `prefix` (the first one after `section`) by `new`,
/// and returns the text and the 1-based number of that line.
fn edit(text: &str, section: &str, prefix: &str, new: &str) -> (String, usize) {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let start = lines
        .iter()
        .position(|l| l.split('#').next().unwrap_or("").trim() == section)
        .unwrap_or_else(|| panic!("no {section}"));
    let i = (start..lines.len())
        .find(|&i| lines[i].starts_with(prefix))
        .unwrap_or_else(|| panic!("no line {prefix} after {section}"));
    lines[i] = new.to_owned();
    (
        lines.join(
            "
",
        ) + "
",
        i + 1,
    )
}

/// Asserts that the edited scene is refused with `path:line:` and `field` in the message.
fn assert_error(name: &str, section: &str, prefix: &str, new: &str, field: &str) {
    let (text, path) = paper_scene();
    let (text, line) = edit(&text, section, prefix, new);
    let err = match load_scene_str(&text, &path, &[]) {
        Ok(_) => panic!("{name}: the edited scene was accepted"),
        Err(e) => e.to_string(),
    };
    let loc = format!("{}:{line}:", path.display());
    assert!(err.contains(&loc), "{name}: expected `{loc}` in:\n{err}");
    assert!(
        err.contains(field),
        "{name}: expected field `{field}` in:\n{err}"
    );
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

/// A required field left out is named, with the file.
#[test]
fn missing_field_names_it() {
    let (text, path) = paper_scene();
    let (text, _) = edit(&text, "[object]", "mass_kg", "");
    let err = load_scene_str(&text, &path, &[])
        .expect_err("no mass")
        .to_string();
    assert!(
        err.contains("mass_kg") && err.contains(&path.display().to_string()),
        "{err}"
    );
}

/// `readout = "window"` reads out only the tracker's search window: without one it is
/// an error at the readout's line; with the window it is a valid scene.
#[test]
fn window_readout_without_a_tracker_window() {
    let (paper, path) = paper_scene();
    let (text, _) = edit(
        &paper,
        "[tracker]",
        "roi_half_size_px",
        "# no search window",
    );
    let (text, line) = edit(&text, "[cameras.a]", "readout", "readout = \"window\"");
    let err = load_scene_str(&text, &path, &[])
        .expect_err("a window readout without a window")
        .to_string();
    let loc = format!("{}:{line}:", path.display());
    assert!(err.contains(&loc), "expected `{loc}` in:\n{err}");
    assert!(err.contains("cameras.a.readout"), "{err}");
    let window = parse_override("cameras.a.readout=\"window\"").unwrap();
    assert!(load_scene_str(&paper, &path, &[window]).is_ok());
}

/// What a stage refuses, the validator refuses at the line that set it (the stage's own
/// check, asked by the validator): values each in the scene's range, which the physics'
/// swing, the physics' push or the estimators refuse.
#[test]
fn a_hard_stop_without_overtravel_is_refused_at_its_line() {
    // The swing's joint needs room beyond the release angle (a positive overtravel).
    assert_error(
        "overtravel",
        "[launcher.device_a]",
        "stop_overtravel_rad",
        "stop_overtravel_rad = 0.0",
        "launcher.device_a.stop_overtravel_rad",
    );
}

#[test]
fn a_stroke_longer_than_the_spring_compression_is_refused_at_its_line() {
    // Compression 0.5 mm, stroke 1 mm: the spring would pull the ram back at its stop.
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-b.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let (text, _) = edit(
        &text,
        "[launcher.device_b]",
        "spring_compression_m",
        "spring_compression_m = 0.0005",
    );
    let (text, line) = edit(&text, "[launcher.device_b]", "stroke_m", "stroke_m = 0.001");
    let err = load_scene_str(&text, &p, &[])
        .expect_err("a stroke beyond the compression")
        .to_string();
    let loc = format!("{}:{line}:", p.display());
    assert!(err.contains(&loc), "expected `{loc}` in:\n{err}");
    assert!(err.contains("launcher.device_b.stroke_m"), "{err}");
    assert!(err.contains("stroke <= compression"), "{err}");
}

#[test]
fn a_first_barrier_within_the_balls_radius_is_refused_at_its_line() {
    // 30 mm: the 32.5 mm ball's centre is still behind the launch point when its front
    // breaks the first beam, and the lsq and ekf estimators refuse that set-up.
    assert_error(
        "first_barrier",
        "[barriers]",
        "first_after_release_m",
        "first_after_release_m = 0.03",
        "barriers.first_after_release_m",
    );
}

/// One message per field: a value outside the scene's range that a stage refuses too is
/// named once, with the scene's range.
#[test]
fn a_value_both_the_scene_and_a_stage_refuse_is_named_once() {
    let (text, path) = paper_scene();
    let (text, _) = edit(
        &text,
        "[launcher.device_a]",
        "arm_mass_kg",
        "arm_mass_kg = 0.0",
    );
    let err = load_scene_str(&text, &path, &[])
        .expect_err("a massless arm")
        .to_string();
    assert_eq!(
        err.matches("launcher.device_a.arm_mass_kg").count(),
        1,
        "{err}"
    );
    assert!(err.contains("must lie in [0.001, 100] kg"), "{err}");
}
