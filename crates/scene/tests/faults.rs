//! The fault fields of a scene (docs/faults.md): each value out of its range is refused
//! at the line and column of the value, each value in range loads, and `--ideal`
//! switches every fault off.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use catchbench_scene::{Location, SceneError, load_scene_str};

fn paper() -> (String, PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    (std::fs::read_to_string(&path).unwrap(), path)
}

/// The paper scene with `line` written right after the `[cameras.a]` header, its line
/// number (1-based), and the load's result.
fn with_camera_a_line(line: &str) -> (usize, Result<catchbench_scene::Scene, SceneError>) {
    let (text, path) = paper();
    let header = text.find("[cameras.a]\n").unwrap() + "[cameras.a]\n".len();
    let line_no = text[..header].lines().count() + 1;
    let edited = format!("{}{line}\n{}", &text[..header], &text[header..]);
    (line_no, load_scene_str(&edited, &path, &[]))
}

#[test]
fn a_lighting_fault_out_of_range_is_refused_at_its_line() {
    for (line, field) in [
        (
            "light_step_probability = 1.5",
            "cameras.a.light_step_probability",
        ),
        ("light_step_gain = 0.0", "cameras.a.light_step_gain"),
        ("light_step_gain = 11.0", "cameras.a.light_step_gain"),
        (
            "light_step_offset_dn = -300.0",
            "cameras.a.light_step_offset_dn",
        ),
        (
            "light_flicker_amplitude = 1.2",
            "cameras.a.light_flicker_amplitude",
        ),
        ("light_flicker_hz = 0.0", "cameras.a.light_flicker_hz"),
        ("drop_probability = -0.1", "cameras.a.drop_probability"),
    ] {
        let (line_no, got) = with_camera_a_line(line);
        let err = got.expect_err(line);
        let message = err.to_string();
        let SceneError::Invalid { issues, .. } = err else {
            panic!("{line}: not an invalid scene: {message}");
        };
        assert_eq!(issues.len(), 1, "{message}");
        assert_eq!(issues[0].field.as_deref(), Some(field), "{message}");
        // The position of the value, after `key = `.
        let value_column = line.find(" = ").unwrap() + 4;
        match &issues[0].location {
            Location::File { line, column, .. } => {
                assert_eq!((*line, *column), (line_no, value_column), "{message}");
            }
            other => panic!("{message}: no position: {other:?}"),
        }
    }
}

#[test]
fn lighting_faults_in_range_load_and_ideal_switches_them_off() {
    let (_, got) = with_camera_a_line(
        "light_step_probability = 0.1\nlight_step_gain = 0.7\nlight_step_offset_dn = 20.0\nlight_flicker_amplitude = 0.3\nlight_flicker_hz = 120.0",
    );
    let mut scene = got.unwrap();
    let a = &scene.cameras.a;
    assert_eq!(a.light_step_probability, Some(0.1));
    assert_eq!(a.light_step_gain, Some(0.7));
    assert_eq!(a.light_step_offset_dn, Some(20.0));
    assert_eq!(a.light_flicker_amplitude, Some(0.3));
    assert_eq!(a.light_flicker_hz, Some(120.0));
    scene.idealize();
    let a = &scene.cameras.a;
    assert_eq!(a.light_step_probability, None);
    assert_eq!(a.light_flicker_amplitude, None);
}

/// Camera A sees the gripper unless the scene says otherwise; the default is not written
/// back (a scene's text, and so its digest, stays as it was), the choice is.
#[test]
fn the_gripper_is_in_camera_a_s_view_unless_the_scene_says_not() {
    let (_, got) = with_camera_a_line("");
    let scene = got.unwrap();
    assert!(scene.cameras.a.sees_gripper);
    assert!(!scene.to_toml().unwrap().contains("sees_gripper"));
    let (_, got) = with_camera_a_line("sees_gripper = false");
    let mut scene = got.unwrap();
    assert!(!scene.cameras.a.sees_gripper);
    assert!(scene.to_toml().unwrap().contains("sees_gripper = false"));
    // Not a noise source: `--ideal` leaves it.
    scene.idealize();
    assert!(!scene.cameras.a.sees_gripper);
    let (_, got) = with_camera_a_line("sees_gripper = 1");
    let e = got.unwrap_err().to_string();
    assert!(e.contains("sees_gripper"), "{e}");
}
