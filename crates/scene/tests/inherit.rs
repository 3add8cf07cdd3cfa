//! Scene inheritance (`base = "..."`): an inheriting file is its base with its own values
//! set, in the order whole scene → base's children → the file, then the `--set` flags; an
//! error names the file and line that set the value, in whichever file of the chain.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use catchbench_scene::{Location, Scene, SceneError, load_scene, parse_override};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// A fresh directory with the paper scene copied in as `paper.toml`.
fn workdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("inherit")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(scenes().join("paper-device-a.toml"), dir.join("paper.toml")).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The paper scene with `--set` flags: the independent way to the same values.
fn paper_with(dir: &Path, flags: &[&str]) -> Scene {
    let overrides: Vec<_> = flags.iter().map(|f| parse_override(f).unwrap()).collect();
    load_scene(&dir.join("paper.toml"), &overrides).unwrap()
}

/// The one issue of a rejected scene: its location and rendered message.
fn one_issue(err: SceneError) -> (Option<String>, Location, String) {
    let message = err.to_string();
    match err {
        SceneError::Invalid { mut issues, .. } => {
            assert_eq!(issues.len(), 1, "{message}");
            let issue = issues.remove(0);
            (issue.field, issue.location, message)
        }
        other => panic!("expected an invalid scene, got {other}"),
    }
}

fn line_col(location: &Location) -> (usize, usize) {
    match location {
        Location::File { line, column, .. } | Location::Base { line, column, .. } => {
            (*line, *column)
        }
        other => panic!("no position: {other:?}"),
    }
}

#[test]
fn a_child_is_its_base_with_its_values_set() {
    let dir = workdir("child");
    let child = write(
        &dir,
        "child.toml",
        "base = \"paper.toml\"\nname = \"child\"\n\n[cameras.a]\nfps = 60.0\n\n[gantry]\npolicy = \"replan\"\n",
    );
    let expected = paper_with(
        &dir,
        &[
            "name=\"child\"",
            "cameras.a.fps=60.0",
            "gantry.policy=\"replan\"",
        ],
    );
    let got = load_scene(&child, &[]).unwrap();
    assert_eq!(got, expected);
    assert_eq!(got.to_toml().unwrap(), expected.to_toml().unwrap());
    assert_ne!(got, paper_with(&dir, &[]), "the child changed nothing");
}

#[test]
fn a_grandchild_sets_over_its_base_and_flags_over_both() {
    let dir = workdir("grandchild");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    write(
        &dir,
        "mid.toml",
        "base = \"paper.toml\"\n[cameras.a]\nfps = 60.0\n[cameras.a.sensor]\nexposure_s = 0.001\n",
    );
    // The base path is relative to the file that names it.
    let leaf = write(
        &dir.join("sub"),
        "leaf.toml",
        "base = \"../mid.toml\"\n[cameras.a]\nfps = 50.0\n",
    );
    let expected = paper_with(
        &dir,
        &["cameras.a.fps=70.0", "cameras.a.sensor.exposure_s=0.001"],
    );
    let flag = parse_override("cameras.a.fps=70.0").unwrap();
    assert_eq!(load_scene(&leaf, &[flag]).unwrap(), expected);
    let without_flag = load_scene(&leaf, &[]).unwrap();
    assert_eq!(without_flag.cameras.a.fps, 50.0);
    assert_eq!(without_flag.cameras.a.sensor.exposure_s, 0.001);
}

#[test]
fn the_table1_scenes_differ_from_their_paper_scene_only_where_they_say() {
    // Each Table I scene inherits from the paper scene of its device; loaded, it is that
    // scene with the few values the file writes.
    let cases: [(&str, &str, &[&str]); 2] = [
        (
            "table1/a-tennis-ball.toml",
            "paper-device-a.toml",
            &["name=\"table1-a-tennis-ball\""],
        ),
        (
            "table1/b-cube.toml",
            "paper-device-b.toml",
            &[
                "name=\"table1-b-cube\"",
                "world.physics_dt_s=0.002",
                // The whole part: a cube inherits no shell wall from the tennis ball.
                "object={ kind = \"cube\", radius_m = 0.0, length_m = 0.028, mass_kg = 0.016 }",
                "air.drag_coefficient=0.8",
            ],
        ),
    ];
    for (child, base, flags) in cases {
        let overrides: Vec<_> = flags.iter().map(|f| parse_override(f).unwrap()).collect();
        let expected = load_scene(&scenes().join(base), &overrides).unwrap();
        assert_eq!(
            load_scene(&scenes().join(child), &[]).unwrap(),
            expected,
            "{child}"
        );
    }
}

#[test]
fn a_child_that_names_the_kind_replaces_the_object_and_one_that_does_not_merges() {
    let dir = workdir("object");
    let cube = write(
        &dir,
        "cube.toml",
        "base = \"paper.toml\"\n[object]\nkind = \"cube\"\nradius_m = 0.0\nlength_m = 0.028\nmass_kg = 0.016\n",
    );
    let heavier = write(
        &dir,
        "heavier.toml",
        "base = \"paper.toml\"\n[object]\nmass_kg = 0.060\n",
    );
    let paper = paper_with(&dir, &[]);
    assert!(paper.object.shell_wall_m.is_some());
    let cube = load_scene(&cube, &[]).unwrap();
    assert_eq!(cube.object.shell_wall_m, None);
    assert_eq!(cube.object.mass_kg, 0.016);
    let heavier = load_scene(&heavier, &[]).unwrap();
    assert_eq!(heavier.object.shell_wall_m, paper.object.shell_wall_m);
    assert_eq!(heavier, paper_with(&dir, &["object.mass_kg=0.060"]));
}

#[test]
fn a_bad_value_in_the_child_points_at_the_childs_line() {
    let dir = workdir("bad-child");
    let child = write(
        &dir,
        "child.toml",
        "base = \"paper.toml\"\n\n[cameras.a]\nfps = 0.0\n",
    );
    let err = load_scene(&child, &[]).unwrap_err();
    let (field, location, message) = one_issue(err);
    assert_eq!(field.as_deref(), Some("cameras.a.fps"), "{message}");
    assert!(matches!(location, Location::File { .. }), "{message}");
    assert_eq!(line_col(&location), (4, 7), "{message}");
    assert!(
        message.starts_with(&format!("{}:4:7:", child.display())),
        "{message}"
    );
}

#[test]
fn an_unknown_key_in_the_child_is_named_at_its_line() {
    let dir = workdir("unknown");
    let child = write(
        &dir,
        "child.toml",
        "base = \"paper.toml\"\n[cameras.a]\nfsp = 60.0\n",
    );
    let (field, location, message) = one_issue(load_scene(&child, &[]).unwrap_err());
    assert_eq!(field.as_deref(), Some("cameras.a.fsp"), "{message}");
    assert_eq!(line_col(&location), (3, 7), "{message}");
    assert!(message.contains("unknown field `fsp`"), "{message}");
}

#[test]
fn a_bad_value_inherited_from_the_base_points_at_the_base() {
    let dir = workdir("bad-base");
    let text = std::fs::read_to_string(dir.join("paper.toml")).unwrap();
    let (i, _) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("mass_kg"))
        .unwrap();
    let broken: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(j, l)| {
            if j == i {
                "mass_kg = -1.0".to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect();
    let base = write(&dir, "paper.toml", &(broken.join("\n") + "\n"));
    let child = write(
        &dir,
        "child.toml",
        "base = \"paper.toml\"\nname = \"child\"\n",
    );
    let (field, location, message) = one_issue(load_scene(&child, &[]).unwrap_err());
    assert_eq!(field.as_deref(), Some("object.mass_kg"), "{message}");
    match &location {
        Location::Base { path, line, .. } => {
            assert_eq!(path, &base);
            assert_eq!(*line, i + 1);
        }
        other => panic!("not in the base: {other:?}: {message}"),
    }
    assert!(
        message.starts_with(&format!("{}:{}:", base.display(), i + 1)),
        "{message}"
    );
}

#[test]
fn a_missing_base_a_loop_and_a_base_that_is_not_a_string_are_errors_at_base() {
    let dir = workdir("bad-links");
    let missing = write(
        &dir,
        "missing.toml",
        "name = \"x\"\nbase = \"nowhere.toml\"\n",
    );
    let (field, location, message) = one_issue(load_scene(&missing, &[]).unwrap_err());
    assert_eq!(field.as_deref(), Some("base"));
    assert_eq!(line_col(&location), (2, 8), "{message}");
    assert!(
        message.contains("nowhere.toml") && message.contains("cannot read"),
        "{message}"
    );

    let a = write(&dir, "a.toml", "base = \"b.toml\"\n");
    write(&dir, "b.toml", "base = \"a.toml\"\n");
    let (field, _, message) = one_issue(load_scene(&a, &[]).unwrap_err());
    assert_eq!(field.as_deref(), Some("base"));
    assert!(message.contains("loop"), "{message}");

    let number = write(&dir, "number.toml", "base = 3\n");
    let (field, location, message) = one_issue(load_scene(&number, &[]).unwrap_err());
    assert_eq!(field.as_deref(), Some("base"));
    assert_eq!(line_col(&location), (1, 8), "{message}");
    assert!(message.contains("must be a string"), "{message}");
}

#[test]
fn a_syntax_error_in_a_base_names_the_base() {
    let dir = workdir("syntax-base");
    let base = write(
        &dir,
        "broken.toml",
        "base = \"paper.toml\"\n[cameras.a\nfps = 1\n",
    );
    let child = write(&dir, "child.toml", "base = \"broken.toml\"\n");
    let (_, location, message) = one_issue(load_scene(&child, &[]).unwrap_err());
    match &location {
        Location::Base { path, line, .. } => {
            assert_eq!(path, &base);
            assert_eq!(*line, 2, "{message}");
        }
        other => panic!("not in the base: {other:?}: {message}"),
    }
}
