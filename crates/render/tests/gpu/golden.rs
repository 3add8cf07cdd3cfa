//! The paper-like scene (camera A frontal at x = 6 m, launcher, portal frame around the
//! gate at x = 3 m, gripper disc, a spinning ball in flight at (1.5, 0, 1.15)) with noise
//! on and a fixed seed must match the committed `tests/golden/paper_scene.png`.
//!
//! Tolerances: on one machine the render is byte-identical (see `determinism`), but
//! software rasterisers and GPUs may evaluate f32 transcendentals (atan2, log, sqrt in
//! the noise) an ulp apart, which can flip a rounding here and there, and a moved noise
//! sample can move a pixel by a few DN. So: mean |difference| <= 1 DN and at most
//! 0.5 % of pixels differing by more than 8 DN (~3.5 sigma of the noise at mid grey).
//! (Measured: 0.000 DN and 0 % between lavapipe's Vulkan and llvmpipe's GL backends.)
//! On mismatch `paper_scene-actual.png` and `paper_scene-difference.png` are written next
//! to the golden. `UPDATE_GOLDEN=1` regenerates it. A missing golden is a failure.

use crate::common::{camera_a, ctx};
use catchbench_camera::{Frame, Roi};
use catchbench_render::{
    BallExposure, BallSample, FrameRequest, Renderer, SceneGeometry, SensorModel, read_png_grey,
    write_png_grey,
};
use std::path::PathBuf;

/// Mean absolute difference allowed, DN.
const MAX_MEAN_ABS_DN: f64 = 1.0;
/// Difference above which a pixel counts as "differing", DN.
const BIG_DIFF_DN: u8 = 8;
/// Fraction of pixels allowed to differ by more than `BIG_DIFF_DN`.
const MAX_BIG_DIFF_FRACTION: f64 = 0.005;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// The scene's request: 8 samples over the 0.5 ms exposure of a ball flying at
/// (6, 0, 1.5) m/s and spinning at 50 rev/s about Y.
pub fn paper_request() -> FrameRequest {
    let cam = camera_a(0.06);
    let exposure_s = 0.5e-3;
    let n = 8;
    let samples = (0..n)
        .map(|k| {
            let dt = (f64::from(k) + 0.5) / f64::from(n) * exposure_s - exposure_s / 2.0;
            let angle = 2.0 * std::f64::consts::PI * 50.0 * dt + 0.7;
            BallSample {
                center_m: [1.5 + 6.0 * dt, 0.0, 1.15 + 1.5 * dt],
                rotation_xyzw: [0.0, (angle / 2.0).sin(), 0.0, (angle / 2.0).cos()],
                radius_m: catchbench_render::TENNIS_BALL_RADIUS_M,
            }
        })
        .collect();
    FrameRequest {
        camera_name: "a".to_owned(),
        camera: cam,
        roi: Roi::full(cam.intrinsics.width_px, cam.intrinsics.height_px),
        t_mid_s: 0.25,
        ball: BallExposure::Sampled(samples),
        gripper_center_m: Some([3.0, 0.0, 1.0]),
        sensor: SensorModel {
            exposure_s,
            ..SensorModel::default()
        },
        noise_seed: 0x5eed_0001,
    }
}

fn compare(actual: &Frame, name: &str) {
    let dir = golden_dir();
    let path = dir.join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v == "1") {
        write_png_grey(actual, &path).unwrap();
        eprintln!("updated {}", path.display());
        return;
    }
    let (golden, w, h) = read_png_grey(&path).unwrap_or_else(|e| {
        panic!("golden image missing or unreadable ({e}); run with UPDATE_GOLDEN=1 to create it")
    });
    assert_eq!((w, h), (actual.roi.width, actual.roi.height), "golden size");
    let diff: Vec<u8> = golden
        .iter()
        .zip(&actual.pixels)
        .map(|(&g, &a)| g.abs_diff(a))
        .collect();
    let mean = diff.iter().map(|&d| f64::from(d)).sum::<f64>() / diff.len() as f64;
    let big = diff.iter().filter(|&&d| d > BIG_DIFF_DN).count() as f64 / diff.len() as f64;
    eprintln!(
        "{name}: mean |diff| {mean:.4} DN, {:.4} % pixels > {BIG_DIFF_DN} DN",
        big * 100.0
    );
    if mean > MAX_MEAN_ABS_DN || big > MAX_BIG_DIFF_FRACTION {
        write_png_grey(actual, dir.join(format!("{name}-actual.png"))).unwrap();
        // Scaled so that 8 DN shows as mid grey.
        let vis = Frame {
            pixels: diff.iter().map(|&d| d.saturating_mul(16)).collect(),
            ..actual.clone()
        };
        write_png_grey(&vis, dir.join(format!("{name}-difference.png"))).unwrap();
        panic!(
            "{name} differs from its golden: mean |diff| {mean:.3} DN (max {MAX_MEAN_ABS_DN}), \
             {:.3} % pixels > {BIG_DIFF_DN} DN (max {:.1} %); wrote -actual.png and \
             -difference.png in {}",
            big * 100.0,
            MAX_BIG_DIFF_FRACTION * 100.0,
            dir.display()
        );
    }
}

#[test]
fn paper_scene_matches_golden() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    let start = std::time::Instant::now();
    let frames = renderer.render(&[paper_request()]).unwrap();
    eprintln!(
        "paper scene 752x480 on {}: {:.3} s (first render, includes warm-up)",
        ctx.describe(),
        start.elapsed().as_secs_f64()
    );
    compare(&frames[0], "paper_scene");
}
