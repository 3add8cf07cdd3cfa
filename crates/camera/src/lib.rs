//! The camera model shared by the renderer (ground truth), the tracker and the
//! predictor (calibrated copies), the lens models of OpenCV ([`lens`]: its default, the
//! rational model and the fisheye, in pixels with fx and fy apart), and the grey frame
//! type that flows between them.
//!
//! # Conventions
//! - World: X is the flight direction, Y horizontal in the gantry plane, Z up (SI units).
//! - Camera frame: x right (image u), y down (image v), z forward along the optical axis.
//! - Pixel coordinates follow OpenCV: the centre of pixel (i, j) is at (u, v) = (i, j),
//!   so the sensor centre of a 752x480 sensor is at (375.5, 239.5).
//! - Orientation is the paper's three angles (Section IV-A), as
//!   `R_world_from_camera = Rz(yaw) * Ry(pitch) * Rx(roll) * R0`, where `R0` points the
//!   camera along +X with image-up along +Z. A camera facing the oncoming ball
//!   (looking along -X) has `yaw = pi`. Positive pitch tilts the optical axis down.
//!   The paper's matrix `A` is `R_camera_from_world`.
//! - The translation `l` of the paper is the camera's focal point in world coordinates.

mod frame;
pub mod lens;

pub use frame::{Frame, FrameError, Roi};
pub use lens::{Fisheye, Lens, LensError, LensIntrinsics, LensModel, Rational};

use nalgebra::{Matrix3, Rotation3, Unit};
pub use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Pixel pitch of the IDS uEye UI-1220-MM-GL sensor (paper Section V: 0.006 mm).
pub const UEYE_PIXEL_PITCH_M: f64 = 6.0e-6;
/// Sensor width of the UI-1220-MM-GL in pixels (paper Section II-A).
pub const UEYE_WIDTH_PX: u32 = 752;
/// Sensor height of the UI-1220-MM-GL in pixels (paper Section II-A).
pub const UEYE_HEIGHT_PX: u32 = 480;

/// Brown-Conrady lens distortion with OpenCV's coefficient order (k1, k2, p1, p2, k3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distortion {
    /// Radial coefficient of r^2.
    #[serde(default)]
    pub k1: f64,
    /// Radial coefficient of r^4.
    #[serde(default)]
    pub k2: f64,
    /// Radial coefficient of r^6.
    #[serde(default)]
    pub k3: f64,
    /// First tangential coefficient.
    #[serde(default)]
    pub p1: f64,
    /// Second tangential coefficient.
    #[serde(default)]
    pub p2: f64,
}

impl Distortion {
    /// True if every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        self.k1 == 0.0 && self.k2 == 0.0 && self.k3 == 0.0 && self.p1 == 0.0 && self.p2 == 0.0
    }

    /// Maps undistorted normalised coordinates to distorted ones.
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Inverts [`Distortion::distort`] by Newton iterations on the 2x2 Jacobian, from
    /// the distorted point.
    ///
    /// Converges to 1e-12 in a handful of iterations for the mild distortion of an
    /// industrial 8 mm lens; falls back to the last iterate if it does not (the
    /// predictor's use; [`Lens::unproject`] is the checked inverse, which refuses).
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_zero() {
            return (xd, yd);
        }
        let (x, y, _) = lens::newton_2d(
            |x, y| self.distort(x, y),
            |x, y| self.jacobian(x, y),
            (xd, yd),
            (xd, yd),
            UNDISTORT_MAX_ITERATIONS,
            UNDISTORT_TOLERANCE,
        );
        (x, y)
    }

    /// Jacobian of [`Distortion::distort`], rows (dxd, dyd), columns (dx, dy).
    pub fn jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let dradial_dr2 = self.k1 + r2 * (2.0 * self.k2 + 3.0 * self.k3 * r2);
        let dxd_dx = radial + x * dradial_dr2 * 2.0 * x + 2.0 * self.p1 * y + self.p2 * 6.0 * x;
        let dxd_dy = x * dradial_dr2 * 2.0 * y + 2.0 * self.p1 * x + self.p2 * 2.0 * y;
        let dyd_dx = y * dradial_dr2 * 2.0 * x + self.p1 * 2.0 * x + 2.0 * self.p2 * y;
        let dyd_dy = radial + y * dradial_dr2 * 2.0 * y + self.p1 * 6.0 * y + 2.0 * self.p2 * x;
        [[dxd_dx, dxd_dy], [dyd_dx, dyd_dy]]
    }
}

/// Newton iterations allowed when undoing lens distortion.
const UNDISTORT_MAX_ITERATIONS: usize = 20;
/// Residual in normalised image units (about 1e-9 px at f = 1333 px) at which undistortion stops.
const UNDISTORT_TOLERANCE: f64 = 1e-12;

/// Intrinsic parameters of a camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Sensor width in pixels.
    pub width_px: u32,
    /// Sensor height in pixels.
    pub height_px: u32,
    /// Pixel pitch (the paper's kappa, eq. 5), in metres.
    pub pixel_pitch_m: f64,
    /// Focal length f_k (eq. 6), in metres.
    pub focal_length_m: f64,
    /// Principal point in pixels; `None` means the sensor centre.
    #[serde(default)]
    pub principal_point_px: Option<[f64; 2]>,
    /// Lens distortion.
    #[serde(default)]
    pub distortion: Distortion,
}

impl Intrinsics {
    /// The UI-1220-MM-GL with a lens of the given focal length and no distortion.
    pub fn ueye(focal_length_m: f64) -> Self {
        Self {
            width_px: UEYE_WIDTH_PX,
            height_px: UEYE_HEIGHT_PX,
            pixel_pitch_m: UEYE_PIXEL_PITCH_M,
            focal_length_m,
            principal_point_px: None,
            distortion: Distortion::default(),
        }
    }

    /// Focal length in pixels (f_k / kappa).
    pub fn focal_px(&self) -> f64 {
        self.focal_length_m / self.pixel_pitch_m
    }

    /// The principal point in pixels, resolving `None` to the sensor centre.
    pub fn principal_point(&self) -> [f64; 2] {
        self.principal_point_px.unwrap_or([
            (f64::from(self.width_px) - 1.0) / 2.0,
            (f64::from(self.height_px) - 1.0) / 2.0,
        ])
    }

    /// The sensor centre C_s of eq. 5, in metres from the corner pixel's centre.
    pub fn sensor_center_m(&self) -> [f64; 2] {
        let [cx, cy] = self.principal_point();
        [cx * self.pixel_pitch_m, cy * self.pixel_pitch_m]
    }
}

/// Camera pose: the paper's six parameters (alpha, beta, gamma) and l (Section IV-A).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Focal point `l` (and the paper's `L`, eq. 8) in world coordinates, metres.
    pub position_m: [f64; 3],
    /// alpha: rotation about world Z, radians.
    pub yaw_rad: f64,
    /// beta: tilt of the optical axis, positive down, radians.
    pub pitch_rad: f64,
    /// gamma: rotation about the optical axis, radians.
    pub roll_rad: f64,
}

impl Pose {
    /// Rotation taking camera-frame vectors to world-frame vectors.
    pub fn world_from_camera(&self) -> Rotation3<f64> {
        // Columns: the camera's x (right), y (down), z (forward) axes in a world frame
        // where the camera looks along +X with image-up along +Z.
        let r0 = Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        );
        let r0 = Rotation3::from_matrix_unchecked(r0);
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_rad)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch_rad)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.roll_rad)
            * r0
    }

    /// The focal point as a nalgebra point.
    pub fn center(&self) -> Point3<f64> {
        Point3::from(self.position_m)
    }
}

/// A ray from the camera's focal point, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// The focal point.
    pub origin: Point3<f64>,
    /// Unit direction into the scene.
    pub dir: Unit<Vector3<f64>>,
}

/// Errors of the camera model.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CameraError {
    /// The point lies on or behind the camera's focal plane.
    #[error("point at camera depth {depth_m} m is not in front of the camera")]
    BehindCamera {
        /// Depth along the optical axis, metres.
        depth_m: f64,
    },
}

/// A calibrated (or ground-truth) camera: intrinsics and pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Intrinsic parameters.
    pub intrinsics: Intrinsics,
    /// Extrinsic pose.
    pub pose: Pose,
}

impl Camera {
    /// Transforms a world point into the camera frame.
    pub fn world_to_camera(&self, p_w: &Point3<f64>) -> Vector3<f64> {
        self.pose.world_from_camera().inverse() * (p_w - self.pose.center())
    }

    /// Projects a camera-frame point to pixel coordinates, with distortion.
    pub fn project_camera_point(&self, p_c: &Vector3<f64>) -> Result<[f64; 2], CameraError> {
        if p_c.z <= 0.0 {
            return Err(CameraError::BehindCamera { depth_m: p_c.z });
        }
        let (xd, yd) = self
            .intrinsics
            .distortion
            .distort(p_c.x / p_c.z, p_c.y / p_c.z);
        let f = self.intrinsics.focal_px();
        let [cx, cy] = self.intrinsics.principal_point();
        Ok([f * xd + cx, f * yd + cy])
    }

    /// Projects a world point to pixel coordinates, with distortion.
    pub fn project(&self, p_w: &Point3<f64>) -> Result<[f64; 2], CameraError> {
        self.project_camera_point(&self.world_to_camera(p_w))
    }

    /// Normalised, undistorted image coordinates (x/z, y/z) of a pixel.
    pub fn pixel_to_normalized(&self, u_px: f64, v_px: f64) -> (f64, f64) {
        let f = self.intrinsics.focal_px();
        let [cx, cy] = self.intrinsics.principal_point();
        self.intrinsics
            .distortion
            .undistort((u_px - cx) / f, (v_px - cy) / f)
    }

    /// The world ray through a pixel (lens distortion removed).
    pub fn pixel_to_ray(&self, u_px: f64, v_px: f64) -> Ray {
        let (x, y) = self.pixel_to_normalized(u_px, v_px);
        let dir_w = self.pose.world_from_camera() * Vector3::new(x, y, 1.0);
        Ray {
            origin: self.pose.center(),
            dir: Unit::new_normalize(dir_w),
        }
    }

    /// Depth of a world point along the optical axis, metres.
    pub fn depth(&self, p_w: &Point3<f64>) -> f64 {
        self.world_to_camera(p_w).z
    }

    /// Apparent radius in pixels of a sphere of radius `radius_m` centred at `center_w`.
    ///
    /// The sphere's silhouette on the (undistorted) image plane is an ellipse, elongated
    /// away from the principal point; this is its minor semi-axis, exactly
    /// `f * R / sqrt(Z^2 - R^2)` with `Z` the centre's depth along the optical axis (the
    /// conic section of the tangent cone). On the axis it is the circle's radius.
    pub fn apparent_radius_px(
        &self,
        center_w: &Point3<f64>,
        radius_m: f64,
    ) -> Result<f64, CameraError> {
        let p_c = self.world_to_camera(center_w);
        if p_c.z <= radius_m {
            return Err(CameraError::BehindCamera { depth_m: p_c.z });
        }
        Ok(self.intrinsics.focal_px() * radius_m / (p_c.z * p_c.z - radius_m * radius_m).sqrt())
    }

    /// True if pixel coordinates lie on the sensor (with `margin_px` inside its border).
    pub fn in_view(&self, uv: [f64; 2], margin_px: f64) -> bool {
        let w = f64::from(self.intrinsics.width_px);
        let h = f64::from(self.intrinsics.height_px);
        uv[0] >= margin_px - 0.5
            && uv[1] >= margin_px - 0.5
            && uv[0] <= w - 0.5 - margin_px
            && uv[1] <= h - 0.5 - margin_px
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frontal() -> Camera {
        Camera {
            intrinsics: Intrinsics::ueye(8e-3),
            pose: Pose {
                position_m: [6.0, 0.0, 1.0],
                yaw_rad: std::f64::consts::PI,
                pitch_rad: 0.0,
                roll_rad: 0.0,
            },
        }
    }

    /// A frontal camera looking along -X sees +Y to the right and +Z up.
    #[test]
    fn frontal_camera_axes() {
        let cam = frontal();
        let c = cam.intrinsics.principal_point();
        let on_axis = cam.project(&Point3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((on_axis[0] - c[0]).abs() < 1e-9 && (on_axis[1] - c[1]).abs() < 1e-9);
        let right = cam.project(&Point3::new(0.0, 0.1, 1.0)).unwrap();
        assert!(right[0] > c[0] + 1.0, "+Y must appear right: {right:?}");
        let up = cam.project(&Point3::new(0.0, 0.0, 1.1)).unwrap();
        assert!(up[1] < c[1] - 1.0, "+Z must appear up: {up:?}");
        // 0.1 m at 6 m with f = 8 mm / 6 um = 1333.3 px: 22.22 px.
        assert!((right[0] - c[0] - (8e-3 / 6e-6) * 0.1 / 6.0).abs() < 1e-6);
    }

    /// Positive pitch tilts the optical axis down.
    #[test]
    fn pitch_down_is_positive() {
        let mut cam = frontal();
        cam.pose.pitch_rad = 0.1;
        let axis = cam.pose.world_from_camera() * Vector3::z();
        assert!(axis.z < 0.0 && axis.x < 0.0, "{axis:?}");
    }

    /// Undistortion inverts distortion to 1e-10 across the sensor.
    #[test]
    fn undistort_inverts_distort() {
        let d = Distortion {
            k1: -0.12,
            k2: 0.08,
            k3: -0.01,
            p1: 1e-3,
            p2: -5e-4,
        };
        for &(x, y) in &[(0.0, 0.0), (0.28, 0.18), (-0.28, 0.18), (0.1, -0.05)] {
            let (xd, yd) = d.distort(x, y);
            let (xu, yu) = d.undistort(xd, yd);
            assert!((xu - x).abs() < 1e-10 && (yu - y).abs() < 1e-10, "{x},{y}");
        }
    }

    /// `Distortion::undistort`, now on the shared Newton iteration, gives the very bits
    /// of its former loop (kept here verbatim as the oracle), converged or not: the
    /// predictor's rays are unchanged.
    #[test]
    fn undistort_is_bit_identical_to_its_former_loop() {
        fn former(d: &Distortion, xd: f64, yd: f64) -> (f64, f64) {
            if d.is_zero() {
                return (xd, yd);
            }
            let (mut x, mut y) = (xd, yd);
            for _ in 0..UNDISTORT_MAX_ITERATIONS {
                let (fx, fy) = d.distort(x, y);
                let (ex, ey) = (fx - xd, fy - yd);
                if ex.abs() < UNDISTORT_TOLERANCE && ey.abs() < UNDISTORT_TOLERANCE {
                    break;
                }
                let [[a, b], [c, dd]] = d.jacobian(x, y);
                let det = a * dd - b * c;
                if det.abs() < 1e-12 {
                    break;
                }
                x -= (dd * ex - b * ey) / det;
                y -= (-c * ex + a * ey) / det;
            }
            (x, y)
        }
        let lenses = [
            Distortion {
                k1: -0.12,
                k2: 0.08,
                k3: -0.01,
                p1: 1e-3,
                p2: -5e-4,
            },
            Distortion {
                k1: -0.6,
                k2: 0.3,
                k3: -0.2,
                p1: 4e-3,
                p2: 2e-3,
            },
            Distortion::default(),
        ];
        for d in &lenses {
            for i in -20..=20 {
                for j in -20..=20 {
                    let (xd, yd) = (f64::from(i) * 0.05, f64::from(j) * 0.04);
                    let (a, b) = d.undistort(xd, yd);
                    let (c, e) = former(d, xd, yd);
                    assert!(
                        a.to_bits() == c.to_bits() && b.to_bits() == e.to_bits(),
                        "{d:?} at ({xd}, {yd})"
                    );
                }
            }
        }
    }

    /// pixel_to_ray and project are inverse: a point on the ray projects to the pixel.
    #[test]
    fn ray_round_trip_with_distortion() {
        let mut cam = frontal();
        cam.pose.pitch_rad = 0.05;
        cam.pose.roll_rad = 0.01;
        cam.intrinsics.distortion.k1 = -0.1;
        cam.intrinsics.distortion.p2 = 3e-4;
        for &(u, v) in &[(10.0, 10.0), (375.5, 239.5), (700.0, 450.0)] {
            let ray = cam.pixel_to_ray(u, v);
            let p = ray.origin + ray.dir.into_inner() * 4.0;
            let uv = cam.project(&p).unwrap();
            assert!((uv[0] - u).abs() < 1e-8 && (uv[1] - v).abs() < 1e-8);
        }
    }

    #[test]
    fn behind_camera_is_an_error() {
        let cam = frontal();
        assert!(matches!(
            cam.project(&Point3::new(7.0, 0.0, 1.0)),
            Err(CameraError::BehindCamera { .. })
        ));
    }
}
