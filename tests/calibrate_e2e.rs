//! `catchbench calibrate --images` on the rendered procedure's own views: the rendered
//! path writes its 21 checkerboard views (`--save-views`) and the images path calibrates
//! from those PNG files, plus one image that shows no board. The PNGs hold the very
//! pixels the rendered path saw (8-bit, lossless), both paths share the corner finder and
//! the solver, so the cameras must agree to rounding: 1e-9 px in focal length and
//! principal point, 1e-9 m in position, 1e-9 rad in angles. The image without a board is
//! named on stderr and skipped. Without `--world-views` only the intrinsics are written,
//! marked as having no pose. (`--pixel-pitch-um 6`, camera A's pitch, makes the files
//! metric like the rendered path's; the photographs' path, in pixels, is tested below.)
//!
//! Needs a wgpu adapter (lavapipe will do): without one the test fails, it does not skip.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

mod common;
use common::catchbench;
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
        "--pixel-pitch-um".as_ref(),
        "6".as_ref(),
        // The rendered procedure's model: OpenCV's restricted to k1, k2 with fx = fy.
        "--model".as_ref(),
        "k1k2".as_ref(),
        "--fix-aspect".as_ref(),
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
        "--pixel-pitch-um".as_ref(),
        "6".as_ref(),
        "--model".as_ref(),
        "k1k2".as_ref(),
        "--fix-aspect".as_ref(),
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

/// `calibrate --images` on OpenCV's sample photographs (`assets/opencv-left/`, 640 x 480,
/// not camera A's size), with a corrupt JPEG and an image of another size among them:
/// both are named with the reason, the rest calibrates, and the camera is written in
/// pixels as OpenCV YAML (read back by our reader, which the golden OpenCV-written file
/// also passes in `crates/recorded/tests/calibration_photos.rs`), as ROS camera_info, and
/// as CAMERA.toml in pixels. A board no image shows names every image; an 8 x 6-corner
/// board (symmetric under a 180 degree turn) is refused for world views only.
#[test]
fn photographs_of_another_camera_write_opencv_ros_and_pixel_files() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibrate_e2e_photos");
    let _ = std::fs::remove_dir_all(&dir);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let photos = Photos {
        dir: photos_with_two_bad_files(&dir, &root),
        scene: root.join("scenes/paper-device-a.toml"),
    };
    let yml = dir.join("cam.yml");
    let k = opencv_yaml_names_the_bad_files_and_calibrates_the_rest(&photos, &yml);
    ros_and_pixel_files_hold_the_same_camera(&photos, &dir, &k);
    // No image shows a 7 x 5 board: each one is named.
    let o = photos.calibrate(&[
        "--board".as_ref(),
        "7x5".as_ref(),
        "--out".as_ref(),
        yml.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    for i in 1..=9 {
        assert!(stderr.contains(&format!("left{i:02}.jpg")), "{stderr}");
    }
    a_turn_symmetric_board_cannot_anchor_the_world_pose(&photos, &dir, &yml);
}

/// OpenCV's nine sample photographs, a corrupt JPEG and an image of another size, in
/// `dir/photos/`.
fn photos_with_two_bad_files(dir: &Path, root: &Path) -> std::path::PathBuf {
    let photos = dir.join("photos");
    std::fs::create_dir_all(&photos).unwrap();
    for i in 1..=9 {
        let name = format!("left{i:02}.jpg");
        std::fs::copy(
            root.join("assets/opencv-left").join(&name),
            photos.join(&name),
        )
        .unwrap();
    }
    std::fs::write(photos.join("broken.jpg"), b"\xff\xd8\xff not a jpeg").unwrap();
    catchbench_vision::save_grey(photos.join("small.pgm"), &[128u8; 64 * 48], 64, 48).unwrap();
    photos
}

/// The photographs' folder and the scene `calibrate --images` runs with.
struct Photos {
    dir: std::path::PathBuf,
    scene: std::path::PathBuf,
}

impl Photos {
    /// `catchbench calibrate SCENE --images DIR` with the `extra` flags.
    fn calibrate(&self, extra: &[&std::ffi::OsStr]) -> std::process::Output {
        let mut a: Vec<&std::ffi::OsStr> = vec![
            "calibrate".as_ref(),
            self.scene.as_os_str(),
            "--images".as_ref(),
            self.dir.as_os_str(),
        ];
        a.extend_from_slice(extra);
        catchbench(&a)
    }
}

/// The 9 x 6 board's calibration as OpenCV YAML in `yml`: the two bad files named with
/// the reason, the camera near OpenCV's. Returns the camera read back.
fn opencv_yaml_names_the_bad_files_and_calibrates_the_rest(
    photos: &Photos,
    yml: &Path,
) -> catchbench_camera::LensIntrinsics {
    let o = photos.calibrate(&[
        "--board".as_ref(),
        "9x6".as_ref(),
        "--square-mm".as_ref(),
        "25".as_ref(),
        "--out".as_ref(),
        yml.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    eprintln!("photos: {stdout}");
    assert!(stdout.starts_with("9 of 11 images"), "{stdout}");
    let skipped = |name: &str, why: &str| {
        stderr
            .lines()
            .any(|l| l.contains("skipped") && l.contains(name) && l.contains(why))
    };
    assert!(skipped("broken.jpg", "unreadable"), "{stderr}");
    assert!(skipped("small.pgm", "64x48 px"), "{stderr}");
    let k =
        catchbench_recorded::camera_file::parse_camera_yaml(&std::fs::read_to_string(yml).unwrap())
            .unwrap();
    assert_eq!((k.width_px, k.height_px), (640, 480));
    // OpenCV gives 537.9 px for these photographs (the precise comparison is in
    // crates/recorded/tests/calibration_photos.rs).
    assert!((k.fx_px - 537.9).abs() < 5.4, "{k:?}");
    // OpenCV's default model, fx and fy apart, and each image's RMS printed.
    assert!(
        stdout.contains("lens model plumb_bob") && stdout.contains(" ± "),
        "{stdout}"
    );
    assert!(stdout.contains("left09.jpg: RMS "), "{stdout}");
    k
}

/// The same calibration as ROS camera_info and as CAMERA.toml in pixels (in `dir`):
/// the camera `k` again.
fn ros_and_pixel_files_hold_the_same_camera(
    photos: &Photos,
    dir: &Path,
    k: &catchbench_camera::LensIntrinsics,
) {
    let ros = dir.join("cam.yaml");
    let toml_px = dir.join("cam.toml");
    let run = |out: &Path, extra: &[&str]| {
        let mut a: Vec<&std::ffi::OsStr> = vec![
            "--board".as_ref(),
            "9x6".as_ref(),
            "--square-mm".as_ref(),
            "25".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        a.extend(extra.iter().map(std::ffi::OsStr::new));
        photos.calibrate(&a)
    };
    let o = run(&ros, &["--format", "ros"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ros_text = std::fs::read_to_string(&ros).unwrap();
    assert!(
        ros_text.contains("distortion_model: plumb_bob") && ros_text.contains("projection_matrix:"),
        "{ros_text}"
    );
    assert_eq!(
        &catchbench_recorded::camera_file::parse_camera_yaml(&ros_text).unwrap(),
        k
    );
    // CAMERA.toml holds one focal length: refused with fx and fy apart, naming --out.
    let o = run(&toml_px, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--out") && stderr.contains("--fix-aspect"),
        "{stderr}"
    );
    let o = run(&toml_px, &["--fix-aspect"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = camera(&toml_px);
    let f = num(&t, &["intrinsics", "focal_length_px"]);
    assert!((f - k.fx_px).abs() < 0.005 * k.fx_px, "{f} vs {k:?}");
    assert!(!t.contains_key("pose"));
    // The rational fit of these nine views turns back before the image's corners: it
    // is reported, and written only with --accept-non-monotonic.
    let rational = dir.join("rational.yml");
    let o = run(&rational, &["--model", "rational"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("not monotonic") && stderr.contains("--accept-non-monotonic"),
        "{stderr}"
    );
    assert!(!rational.exists());
    let o = run(
        &rational,
        &["--model", "rational", "--accept-non-monotonic"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = catchbench_recorded::camera_file::parse_camera_yaml(
        &std::fs::read_to_string(&rational).unwrap(),
    )
    .unwrap();
    assert_eq!(r.model.coefficients().len(), 8);
    assert!(!r.monotonic_in_image());
    // An unknown model is clap's error, naming the flag and the models.
    let o = run(&ros, &["--model", "pinhole"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--model") && stderr.contains("fisheye"),
        "{stderr}"
    );
}

/// An 8 x 6-corner board (symmetric under a 180 degree turn) cannot anchor the world
/// pose; the world-views CSV is named.
fn a_turn_symmetric_board_cannot_anchor_the_world_pose(photos: &Photos, dir: &Path, yml: &Path) {
    let csv = dir.join("world.csv");
    std::fs::write(
        &csv,
        format!(
            "{}\nleft01.jpg,3,-0.3,1.2,0,1,0,0,0,-1\n",
            catchbench_recorded::calibration::WORLD_VIEWS_COLUMNS.join(",")
        ),
    )
    .unwrap();
    let o = photos.calibrate(&[
        "--board".as_ref(),
        "8x6".as_ref(),
        "--world-views".as_ref(),
        csv.as_os_str(),
        "--out".as_ref(),
        yml.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("world.csv") && stderr.contains("180"),
        "{stderr}"
    );
}
