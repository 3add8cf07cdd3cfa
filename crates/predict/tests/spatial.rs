//! Eq. 5-12 (pixel -> sensor -> world line -> plane x = c) must agree with the camera
//! model's own `pixel_to_ray` intersected with the plane, to 1e-9 m, with distortion,
//! an off-centre principal point and a rotated camera.

mod common;

use catchbench_camera::{Camera, Intrinsics, Pose};
use catchbench_predict::PredictError;
use catchbench_predict::spatial::{line_of_sight, sensor_coordinates, spatial_position};

#[test]
fn matches_pixel_to_ray_and_plane() {
    let cam = common::camera();
    for &(u, v) in &[(5.0, 5.0), (375.5, 239.5), (700.0, 60.0), (120.0, 470.0)] {
        for c in [0.0, 0.5, 1.7, 3.0, 5.9] {
            let p = spatial_position(&cam, u, v, c).unwrap();
            let ray = cam.pixel_to_ray(u, v);
            let d = ray.dir.into_inner();
            let mu = (c - ray.origin.x) / d.x;
            let q = ray.origin + d * mu;
            let dist = p.iter().zip(q.iter()).map(|(a, b)| (a - b).abs());
            assert!(dist.fold(0.0, f64::max) < 1e-9, "{p:?} vs {q:?}");
            // And it projects back onto the pixel.
            let uv = cam.project(&q).unwrap();
            assert!((uv[0] - u).abs() < 1e-6 && (uv[1] - v).abs() < 1e-6);
        }
    }
}

/// Eq. 5: at the principal point B_sensor is zero; one pixel right is one pitch.
/// Eq. 6-8: the sensor point sits f_k behind the focal point, d has length f_k there.
#[test]
fn sensor_coordinates_and_line() {
    let cam = Camera {
        intrinsics: Intrinsics::ueye(8e-3),
        pose: Pose {
            position_m: [6.0, 0.0, 1.0],
            yaw_rad: std::f64::consts::PI,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    };
    let b = sensor_coordinates(&cam, 375.5, 239.5).unwrap();
    assert!(b[0].abs() < 1e-15 && b[1].abs() < 1e-15);
    let b = sensor_coordinates(&cam, 376.5, 239.5).unwrap();
    assert!((b[0] - 6e-6).abs() < 1e-15);
    let line = line_of_sight(&cam, 375.5, 239.5).unwrap();
    // Facing -X: the sensor is at x = 6 + f_k, and d = (-f_k, 0, 0).
    assert!((line.origin_m[0] - 6.008).abs() < 1e-12);
    assert!((line.direction_m[0] + 8e-3).abs() < 1e-12);
}

#[test]
fn behind_parallel_and_nan_are_errors() {
    let cam = common::camera();
    // The plane x = 7 lies behind the camera at x = 6.5.
    assert!(matches!(
        spatial_position(&cam, 375.0, 240.0, 7.0),
        Err(PredictError::BehindCamera { .. })
    ));
    // A camera looking along +Y at its principal point: the ray is parallel to x = c.
    let side = Camera {
        intrinsics: Intrinsics::ueye(8e-3),
        pose: Pose {
            position_m: [1.5, -3.0, 1.0],
            yaw_rad: std::f64::consts::FRAC_PI_2,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    };
    assert!(matches!(
        spatial_position(&side, 375.5, 239.5, 1.0),
        Err(PredictError::ParallelRay { .. })
    ));
    assert!(matches!(
        spatial_position(&cam, f64::NAN, 240.0, 1.0),
        Err(PredictError::NonFinite { .. })
    ));
    assert!(matches!(
        spatial_position(&cam, 300.0, 240.0, f64::INFINITY),
        Err(PredictError::NonFinite { .. })
    ));
}
