//! A flat, uniformly lit target must show the sensor model's statistics:
//! mean = black + gain e and variance = gain^2 (e + read^2) + 1/12 (quantisation).
//!
//! Target: the back wall, albedo 0.5, untextured, facing the key light head-on
//! (key 0.6 + ambient 0.2, radiance 0.4), no vignetting, so every pixel has the same
//! expected signal. Bounds, over N = 128 x 128 = 16384 pixels: the mean's standard error
//! is sqrt(var / N) ~ 0.016 DN, we allow 0.1 DN (~6 sigma); the sample variance's relative
//! standard error is sqrt(2 / N) ~ 1.1 %, we allow 5 % (~4.5 sigma).

use crate::common::{ctx, request};
use catchbench_camera::{Camera, Intrinsics, Pose, Roi};
use catchbench_render::{Lighting, PlaneMaterial, Renderer, SceneGeometry, SensorModel};

/// Allowed error of the mean, DN.
const MEAN_TOLERANCE_DN: f64 = 0.1;
/// Allowed relative error of the variance.
const VARIANCE_RELATIVE_TOLERANCE: f64 = 0.05;
/// Radiance of the target: albedo 0.5 * (key 0.6 + ambient 0.2).
const TARGET_RADIANCE: f64 = 0.4;

fn flat_target() -> SceneGeometry {
    SceneGeometry {
        floor_z_m: None,
        back_wall_x_m: Some(0.0),
        wall: PlaneMaterial::uniform(0.5),
        boxes: Vec::new(),
        lighting: Lighting {
            key_direction: [1.0, 0.0, 0.0],
            key_radiance: 0.6,
            ambient_radiance: 0.2,
            background_radiance: 0.0,
        },
        ..SceneGeometry::default()
    }
}

fn wall_camera() -> Camera {
    Camera {
        intrinsics: Intrinsics::ueye(8e-3),
        pose: Pose {
            position_m: [3.0, 0.0, 1.0],
            yaw_rad: std::f64::consts::PI,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    }
}

fn stats(pixels: &[u8]) -> (f64, f64) {
    let n = pixels.len() as f64;
    let mean = pixels.iter().map(|&p| f64::from(p)).sum::<f64>() / n;
    let var = pixels
        .iter()
        .map(|&p| (f64::from(p) - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    (mean, var)
}

#[test]
fn flat_patch_matches_sensor_model() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &flat_target()).unwrap();
    let roi = Roi {
        x0: 312,
        y0: 176,
        width: 128,
        height: 128,
    };
    // Two signal levels (3200 e- and 6400 e-), and the second one again with another seed.
    let sensors = [
        SensorModel::default(),
        SensorModel {
            exposure_s: 1.0e-3,
            ..SensorModel::default()
        },
    ];
    let mut requests: Vec<_> = sensors
        .iter()
        .map(|&s| request(wall_camera(), roi, Vec::new(), s))
        .collect();
    let mut other_seed = requests[1].clone();
    other_seed.noise_seed = 2;
    requests.push(other_seed);
    let mut quiet = requests[0].clone();
    quiet.sensor.noise = false;
    requests.push(quiet);
    let frames = renderer.render(&requests).unwrap();
    for (frame, sensor) in frames.iter().zip(&sensors) {
        let (mean, var) = stats(&frame.pixels);
        let want_mean = sensor.mean_dn(TARGET_RADIANCE);
        let want_var = sensor.variance_dn2(TARGET_RADIANCE);
        eprintln!(
            "exposure {} s: mean {mean:.3} DN (model {want_mean:.3}), variance {var:.4} DN^2 \
             (model {want_var:.4})",
            sensor.exposure_s
        );
        assert!(
            (mean - want_mean).abs() < MEAN_TOLERANCE_DN,
            "mean {mean} vs {want_mean}"
        );
        assert!(
            (var / want_var - 1.0).abs() < VARIANCE_RELATIVE_TOLERANCE,
            "variance {var} vs {want_var}"
        );
    }
    // Another seed: same statistics, different pixels.
    assert_ne!(
        frames[1].pixels, frames[2].pixels,
        "the seed must change the noise"
    );
    // Noise off: only quantisation, so every pixel is the rounded mean.
    let want = sensors[0].mean_dn(TARGET_RADIANCE).round() as u8;
    assert!(
        frames[3].pixels.iter().all(|&p| p == want),
        "noise-off frame not flat at {want} DN"
    );
}
