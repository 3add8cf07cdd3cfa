//! Scenes through the binary: `catchbench check` accepts every shipped scene, and a bad
//! scene file, a missing one, a bad `--set` or an unknown flag gives exit status 2 and a
//! message naming it. The cases that edit one line of the paper scene and check that
//! the error points at that very line run on `load_scene_str`, without the binary, in
//! crates/scene/tests/errors.rs.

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

// Camera B: the same strictness as camera A, plus its ROI and its geometry.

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

/// A bad value in a scene file: exit status 2, naming the file, the line and the field.
#[test]
fn a_bad_value_in_the_file_exits_2_at_its_line() {
    let text = paper_scene();
    let line = text
        .lines()
        .position(|l| l.starts_with("mass_kg = "))
        .expect("the object's mass")
        + 1;
    let bad = text.lines().nth(line - 1).unwrap().replace("= ", "= -");
    let edited: Vec<&str> = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line { bad.as_str() } else { l })
        .collect();
    let path = temp_scene("negative-mass", &(edited.join("\n") + "\n"));
    let out = check(&path, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let loc = format!("{}:{line}:", path.display());
    assert!(stderr.contains(&loc), "expected `{loc}` in:\n{stderr}");
    assert!(stderr.contains("object.mass_kg"), "{stderr}");
}
