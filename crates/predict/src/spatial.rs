//! Spatial position from one pixel and the flight distance (paper Section IV-C, eq. 5-12).
//!
//! The paper's steps, written through the standard pinhole model of `catchbench-camera`:
//! 1. Undistort the pixel (the paper's OpenCV calibration) to `B_image` in pixels.
//! 2. Eq. 5: `B_sensor = B_image * kappa - C_s`, the sensor point relative to the
//!    principal point, in metres (the paper prints `B_image / kappa` with kappa in mm per
//!    pixel; multiplying is what converts pixels to length).
//! 3. Eq. 6: the physical sensor lies `f_k` behind the focal point `L` and its image is
//!    inverted, so in the camera frame the sensor point is `(-B_sx, -B_sy, -f_k)`; in world
//!    coordinates `B_CSworld = L + A^-1 (-B_sx, -B_sy, -f_k)` with `A^-1` the camera's
//!    world-from-camera rotation. (The paper writes the shift before the rotation; with `l`
//!    the focal point in world coordinates, rotating first and then shifting is the
//!    consistent order.)
//! 4. Eq. 7-8: the line `x = o + lambda d`, `o = B_CSworld`, `d = L - B_CSworld`.
//! 5. Eq. 9-12, read as docs/paper-readings.md says: the plane `n . x = c` with `n = (1, 0, 0)` and
//!    `c = W_x + s(t)`, so `lambda = (c - a_x) / d_x`. `lambda = 1` is the focal point;
//!    points in front of the camera have `lambda > 1`.

use catchbench_camera::Camera;
use nalgebra::{Point3, Vector3};

use crate::PredictError;

/// Smallest |d_x| / |d| accepted before a ray counts as parallel to the plane x = c
/// (a ray within 1e-9 rad of the plane; any real view of the flight is far from it).
pub const PARALLEL_RAY_TOLERANCE: f64 = 1e-9;

/// The line of sight through a detection (eq. 7-8), in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOfSight {
    /// `o = B_CSworld`: the detection's point on the sensor, m.
    pub origin_m: [f64; 3],
    /// `d = L - B_CSworld`, m (length about f_k).
    pub direction_m: [f64; 3],
}

/// Eq. 5 after undistortion: the sensor coordinates `B_sensor` (m) of a pixel, relative to
/// the principal point, in the camera's x-right, y-down sensor axes.
pub fn sensor_coordinates(camera: &Camera, u_px: f64, v_px: f64) -> Result<[f64; 2], PredictError> {
    if !(u_px.is_finite() && v_px.is_finite()) {
        return Err(PredictError::NonFinite { what: "pixel" });
    }
    let intr = &camera.intrinsics;
    let f_px = intr.focal_px();
    let [cx, cy] = intr.principal_point();
    // Undistorted image coordinates B_image, pixels.
    let (xn, yn) = camera.pixel_to_normalized(u_px, v_px);
    let b_image = [f_px * xn + cx, f_px * yn + cy];
    let kappa = intr.pixel_pitch_m;
    let c_s = intr.sensor_center_m();
    let b_sensor = [b_image[0] * kappa - c_s[0], b_image[1] * kappa - c_s[1]];
    if b_sensor.iter().all(|x| x.is_finite()) {
        Ok(b_sensor)
    } else {
        Err(PredictError::NonFinite {
            what: "sensor coordinates",
        })
    }
}

/// Eq. 6-8: the line of sight through a pixel.
pub fn line_of_sight(camera: &Camera, u_px: f64, v_px: f64) -> Result<LineOfSight, PredictError> {
    let [bx, by] = sensor_coordinates(camera, u_px, v_px)?;
    let f_k = camera.intrinsics.focal_length_m;
    let l = camera.pose.center();
    let b_cs_world: Point3<f64> =
        l + camera.pose.world_from_camera() * Vector3::new(-bx, -by, -f_k);
    let d = l - b_cs_world;
    let out = LineOfSight {
        origin_m: [b_cs_world.x, b_cs_world.y, b_cs_world.z],
        direction_m: [d.x, d.y, d.z],
    };
    if out
        .origin_m
        .iter()
        .chain(&out.direction_m)
        .all(|x| x.is_finite())
    {
        Ok(out)
    } else {
        Err(PredictError::NonFinite { what: "camera" })
    }
}

/// Eq. 9-12: where the line meets the plane x = c.
pub fn intersect_plane_x(line: &LineOfSight, c_m: f64) -> Result<[f64; 3], PredictError> {
    if !c_m.is_finite() {
        return Err(PredictError::NonFinite {
            what: "plane offset c",
        });
    }
    let [ax, ay, az] = line.origin_m;
    let [dx, dy, dz] = line.direction_m;
    let norm = (dx * dx + dy * dy + dz * dz).sqrt();
    if norm.is_nan() || norm <= 0.0 || dx.abs() <= PARALLEL_RAY_TOLERANCE * norm {
        return Err(PredictError::ParallelRay {
            direction_x: if norm > 0.0 { dx / norm } else { 0.0 },
        });
    }
    let lambda = (c_m - ax) / dx;
    if lambda.is_nan() || lambda <= 1.0 {
        return Err(PredictError::BehindCamera { lambda });
    }
    Ok([c_m, ay + lambda * dy, az + lambda * dz])
}

/// Eq. 5-12: the ball's spatial position from a pixel and the plane x = c.
pub fn spatial_position(
    camera: &Camera,
    u_px: f64,
    v_px: f64,
    c_m: f64,
) -> Result<[f64; 3], PredictError> {
    intersect_plane_x(&line_of_sight(camera, u_px, v_px)?, c_m)
}
