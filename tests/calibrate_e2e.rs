//! `catchbench calibrate --images` on the rendered procedure's own views: the rendered
//! path writes its 21 checkerboard views (`--save-views`) and the images path calibrates
//! from those PNG files, plus one image that shows no board. The PNGs hold the very
//! pixels the rendered path saw (8-bit, lossless), both paths share the corner finder and
//! the solver, so the cameras must agree to rounding: 1e-9 px in focal length and
//! principal point, 1e-9 m in position, 1e-9 rad in angles. The image without a board is
//! named on stderr and skipped. Without `--world-views` only the intrinsics are written,
//! marked as having no pose.
//!
//! Needs a wgpu adapter (lavapipe will do): without one the test fails, it does not skip.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

fn catchbench(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .args(args)
        .output()
        .unwrap()
}

fn camera(path: &Path) -> toml::Table {
    std::fs::read_to_string(path).unwrap().parse().unwrap()
}

fn num(t: &toml::Table, path: &[&str]) -> f64 {
    let mut v = t.get(path[0]).unwrap();
    for k in &path[1..] {
        v = v.get(k).unwrap_or_else(|| panic!("no {path:?}"));
    }
    v.as_float().unwrap()
}

#[test]
fn images_path_equals_the_rendered_path_and_skips_a_non_board() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibrate_e2e");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let views = dir.join("views");
    let rendered = dir.join("rendered.toml");
    let o = catchbench(&[
        "calibrate".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        rendered.as_os_str(),
        "--save-views".as_ref(),
        views.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    eprintln!("rendered: {}", String::from_utf8_lossy(&o.stdout));
    // An image of camera A's size that shows no board: a smooth gradient.
    let (w, h) = (752u32, 480u32);
    let grad: Vec<u8> = (0..w * h).map(|i| ((i % w) * 255 / w) as u8).collect();
    let not_board = views.join("zz_not_a_board.pgm");
    catchbench_vision::save_grey(&not_board, &grad, w, h).unwrap();

    let from_images = dir.join("images.toml");
    let world = views.join("world_views.csv");
    let o = catchbench(&[
        "calibrate".as_ref(),
        scene.as_os_str(),
        "--images".as_ref(),
        views.as_os_str(),
        "--world-views".as_ref(),
        world.as_os_str(),
        "--out".as_ref(),
        from_images.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    eprintln!("images: {}", String::from_utf8_lossy(&o.stdout));
    assert!(
        stderr
            .lines()
            .any(|l| l.contains("skipped") && l.contains("zz_not_a_board.pgm")),
        "{stderr}"
    );
    let (a, b) = (camera(&rendered), camera(&from_images));
    for (k, tol) in [
        (&["intrinsics", "focal_length_m"][..], 1e-9 * 6e-6),
        (&["intrinsics", "distortion", "k1"][..], 1e-9),
        (&["intrinsics", "distortion", "k2"][..], 1e-9),
        (&["pose", "yaw_rad"][..], 1e-9),
        (&["pose", "pitch_rad"][..], 1e-9),
        (&["pose", "roll_rad"][..], 1e-9),
    ] {
        let (x, y) = (num(&a, k), num(&b, k));
        assert!((x - y).abs() <= tol, "{k:?}: rendered {x}, images {y}");
    }
    for i in 0..3 {
        let p = |t: &toml::Table| t["pose"]["position_m"][i].as_float().unwrap();
        assert!(
            (p(&a) - p(&b)).abs() <= 1e-9,
            "position {i}: {} vs {}",
            p(&a),
            p(&b)
        );
    }
    for i in 0..2 {
        let p = |t: &toml::Table| t["intrinsics"]["principal_point_px"][i].as_float().unwrap();
        assert!((p(&a) - p(&b)).abs() <= 1e-9, "principal point {i}");
    }

    // Without world views: intrinsics only, marked.
    let intr = dir.join("intrinsics.toml");
    let o = catchbench(&[
        "calibrate".as_ref(),
        scene.as_os_str(),
        "--images".as_ref(),
        views.as_os_str(),
        "--out".as_ref(),
        intr.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = camera(&intr);
    assert!(
        t.contains_key("intrinsics") && !t.contains_key("pose"),
        "{t}"
    );
    assert!(
        std::fs::read_to_string(&intr)
            .unwrap()
            .contains("pose: unknown")
    );
    // Close to the anchored calibration's focal length (same views, no shared pose).
    let (fa, fi) = (
        num(&a, &["intrinsics", "focal_length_m"]),
        num(&t, &["intrinsics", "focal_length_m"]),
    );
    assert!((fa - fi).abs() / fa < 2e-3, "focal {fa} vs {fi}");
}
