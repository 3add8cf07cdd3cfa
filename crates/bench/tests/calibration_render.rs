//! Calibration of the paper scene's camera A from rendered checkerboard frames.
//!
//! `calibrate_camera_a` renders a 10 x 7-square board of 60 mm squares (9 x 6 inner
//! corners), with the sensor's noise on, in 16 views waved in front of camera A and at
//! five known world poses (in the gate plane, and four 0.1 m in front of the portal), finds
//! the corners in the pixels only, and calibrates. The result must reach the calibration's
//! targets against the scene's ground truth: RMS reprojection error <= 0.2 px, camera
//! position within 2 mm, yaw, pitch and roll within 0.05 degrees. The renderer
//! anti-aliases the board with 2 x 2 rays per pixel; the report also gives the
//! detector's corner error against the exact projection.
//!
//! Needs a wgpu adapter (lavapipe will do): without one the test fails, it does not skip.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::calibrate_camera_a;
use catchbench_render::{BackendChoice, GpuContext};

#[test]
fn calibrates_camera_a_from_rendered_checkerboards() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = catchbench_scene::load_scene(&root.join("scenes/paper-device-a.toml"), &[])
        .expect("paper scene");
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().expect("backend choice"))
        .expect("a wgpu adapter (lavapipe will do) is required; this test does not skip");
    let (cal, r) = calibrate_camera_a(&scene, &ctx).expect("calibration");
    eprintln!("calibration_render ({}): {r:#?}", ctx.describe());
    let est = cal.camera().unwrap();
    eprintln!("  calibrated camera: {est:?}");
    assert!(r.views >= 20);
    assert!(r.rms_px <= 0.2, "RMS reprojection {} px", r.rms_px);
    assert!(
        r.position_error_m <= 2e-3,
        "position error {} m",
        r.position_error_m
    );
    assert!(
        r.angle_errors_deg.iter().all(|a| *a <= 0.05),
        "angles {:?} deg",
        r.angle_errors_deg
    );
}
