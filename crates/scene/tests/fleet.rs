//! The per-installation quantities (`[fleet]`), the ball set (`[balls]`) and the observer
//! (`[observer]`): an installation's draws follow the stated seed rule and are the same
//! whenever the scene is loaded, a resolved scene read back is not drawn again, an array
//! element can be set on its own, and each bad value is refused with its file, line and
//! field before any throw.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use catchbench_scene::{Scene, load_scene_str, parse_override};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

fn paper() -> (String, PathBuf) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    (std::fs::read_to_string(&p).unwrap(), p)
}

const FLEET: &str = r#"
[fleet]
seed = 11
[fleet.spread_sd]
"gantry.registration_offset_y_m" = 0.004
"cameras.a.bump_deg" = [0.05, 0.03, 0.0]
"#;

fn with(extra: &str, sets: &[&str]) -> Result<Scene, String> {
    let (text, path) = paper();
    let overrides: Vec<_> = sets.iter().map(|s| parse_override(s).unwrap()).collect();
    load_scene_str(&format!("{text}{extra}"), &path, &overrides).map_err(|e| e.to_string())
}

#[test]
fn an_installation_draws_by_the_seed_rule() {
    // The rule: ChaCha8 seeded with the fleet's seed on stream k, standard normals in the
    // keys' sorted order ("cameras.a.bump_deg" before "gantry..."), each array in order.
    for k in [0u32, 3] {
        let s = with(FLEET, &[&format!("installation={k}")]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        rng.set_stream(u64::from(k));
        let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
        let bump = [0.05 * n(), 0.03 * n(), 0.0 * n()];
        let reg = 0.004 * n();
        assert_eq!(s.cameras.a.bump_deg, Some(bump), "installation {k}");
        assert_eq!(s.gantry.registration_offset_y_m, Some(reg));
        assert_eq!(s.fleet.as_ref().unwrap().resolved_installation, Some(k));
    }
    let a = with(FLEET, &["installation=1"]).unwrap();
    let b = with(FLEET, &["installation=2"]).unwrap();
    assert_ne!(
        a.gantry.registration_offset_y_m,
        b.gantry.registration_offset_y_m
    );
    assert_eq!(
        a,
        with(FLEET, &["installation=1"]).unwrap(),
        "the same cell every time"
    );
}

#[test]
fn a_spread_adds_to_the_value_the_scene_gives() {
    let base = with(FLEET, &[]).unwrap();
    let shifted = with(FLEET, &["gantry.registration_offset_y_m=0.01"]).unwrap();
    let d = shifted.gantry.registration_offset_y_m.unwrap()
        - base.gantry.registration_offset_y_m.unwrap();
    assert!((d - 0.01).abs() < 1e-15, "{d}");
}

#[test]
fn a_resolved_scene_read_back_is_not_drawn_again() {
    let (_, path) = paper();
    let s = with(FLEET, &["installation=4"]).unwrap();
    let again = load_scene_str(&s.to_toml().unwrap(), &path, &[]).unwrap();
    assert_eq!(s, again);
    let other = load_scene_str(
        &s.to_toml().unwrap(),
        &path,
        &[parse_override("installation=5").unwrap()],
    );
    let e = other.unwrap_err().to_string();
    assert!(
        e.contains("installation 4") && e.contains("installation"),
        "{e}"
    );
}

#[test]
fn one_element_of_an_array_is_set_alone() {
    let s = with(
        "",
        &[
            "cameras.a.bump_deg=[0.0, 0.0, 0.0]",
            "cameras.a.bump_deg.1=0.25",
        ],
    )
    .unwrap();
    assert_eq!(s.cameras.a.bump_deg, Some([0.0, 0.25, 0.0]));
    let e = with(
        "",
        &[
            "cameras.a.bump_deg=[0.0, 0.0, 0.0]",
            "cameras.a.bump_deg.3=1",
        ],
    )
    .unwrap_err();
    assert!(e.contains("3 elements"), "{e}");
}

const BALLS: &str = r#"
[balls]
order = "random"
mass_kg = [0.0565, 0.0578, 0.0571]
radius_m = [0.0330, 0.0334, 0.0328]
drag_coefficient = [0.53, 0.55, 0.58]
"#;

const OBSERVER: &str = r#"
[observer]
position_m = [4.5, 0.0, 1.0]
frame_interval_s = 0.010
focal_length_m = 0.008
pixel_pitch_m = 6.0e-6
width_px = 752
height_px = 480
click_sd_px = 1.0
"#;

#[test]
fn a_ball_set_and_an_observer_load() {
    let s = with(&format!("{BALLS}{OBSERVER}"), &[]).unwrap();
    let b = s.balls.clone().unwrap();
    assert_eq!(b.len(), 3);
    assert_eq!(b.ball(4).drag_coefficient, 0.55);
    assert!(catchbench_scene::observer_camera(&s).is_some());
}

/// The line of `needle` in the scene text with `extra` appended.
fn line_of(extra: &str, needle: &str) -> usize {
    let (text, _) = paper();
    let all = format!("{text}{extra}");
    let lines: Vec<&str> = all.lines().collect();
    lines.iter().rposition(|l| l.starts_with(needle)).unwrap() + 1
}

fn refused(extra: &str, field: &str, needle: &str) {
    let (_, path) = paper();
    let e = with(extra, &[]).expect_err("accepted");
    let loc = format!("{}:{}:", path.display(), line_of(extra, needle));
    assert!(e.contains(field), "expected `{field}` in:\n{e}");
    assert!(e.contains(&loc), "expected `{loc}` in:\n{e}");
}

#[test]
fn bad_balls_and_observers_are_located() {
    refused(
        &BALLS.replace("0.0565,", "0.0,"),
        "balls.mass_kg",
        "mass_kg = [0.0",
    );
    refused(
        &BALLS.replace("0.0334, ", ""),
        "balls.radius_m",
        "radius_m = [",
    );
    refused(
        &OBSERVER.replace("0.010", "0.0"),
        "observer.frame_interval_s",
        "frame_interval_s",
    );
    refused(
        &OBSERVER.replace("[4.5, 0.0, 1.0]", "[3.0, 0.0, 1.0]"),
        "observer.position_m",
        "position_m = [3.0",
    );
    refused(&OBSERVER.replace("0.008", "0.1"), "observer", "[observer]");
    // A spread that reaches a non-positive drag within 5 SD.
    let spread = format!(
        "{BALLS}\n[fleet]\n[fleet.spread_sd]\n\"balls.drag_coefficient\" = [0.2, 0.01, 0.01]\n"
    );
    let e = with(&spread, &[]).expect_err("accepted");
    assert!(
        e.contains("balls.drag_coefficient") && e.contains("non-positive"),
        "{e}"
    );
    let bad_sd = FLEET.replace("0.004", "-0.004");
    let e = with(&bad_sd, &[]).expect_err("accepted");
    assert!(e.contains("standard deviation"), "{e}");
}

#[test]
fn an_inheriting_scene_declares_a_fleet() {
    let dir = std::env::temp_dir().join(format!("catchbench-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (_, base) = paper();
    let child = dir.join("child.toml");
    std::fs::write(&child, format!("base = \"{}\"\n{FLEET}", base.display())).unwrap();
    let s =
        catchbench_scene::load_scene(&child, &[parse_override("installation=3").unwrap()]).unwrap();
    let direct = with(FLEET, &["installation=3"]).unwrap();
    assert_eq!(
        s.gantry.registration_offset_y_m,
        direct.gantry.registration_offset_y_m
    );
    assert_eq!(s.cameras.a.bump_deg, direct.cameras.a.bump_deg);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_section_v_scene_inherits_its_balls_and_observer_whole() {
    let p =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a-section-v.toml");
    let s = catchbench_scene::load_scene(&p, &[]).unwrap();
    assert_eq!(s.balls.as_ref().map(|b| b.len()), Some(3));
    assert_eq!(s.observer.map(|o| o.frame_interval_s), Some(0.010));
}
