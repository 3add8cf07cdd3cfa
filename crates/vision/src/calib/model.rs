//! The projection the calibration fits: `catchbench_camera`'s pinhole + Brown–Conrady
//! model with square pixels, a board pose per view.

use catchbench_camera::Distortion;
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// The pose of a board in a camera's frame: `p_camera = R(rvec) p_board + t`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extrinsics {
    /// Rotation camera-from-board as an axis-angle vector (radians), like OpenCV's rvec.
    pub rvec: [f64; 3],
    /// Board origin in the camera frame, metres.
    pub t_m: [f64; 3],
}

impl Extrinsics {
    /// From a rotation and a translation.
    pub fn new(rotation: &Rotation3<f64>, t: &Vector3<f64>) -> Self {
        Self {
            rvec: rotation.scaled_axis().into(),
            t_m: (*t).into(),
        }
    }

    /// Rotation camera-from-board.
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::new(Vector3::from(self.rvec))
    }

    /// Translation, metres.
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::from(self.t_m)
    }
}

/// Intrinsic parameters in the order the refinement uses them.
pub(crate) const I_F: usize = 0;
/// Principal point u.
pub(crate) const I_CX: usize = 1;
/// Principal point v.
pub(crate) const I_CY: usize = 2;
/// k1.
pub(crate) const I_K1: usize = 3;
/// k2.
pub(crate) const I_K2: usize = 4;
/// p1.
pub(crate) const I_P1: usize = 5;
/// p2.
pub(crate) const I_P2: usize = 6;
/// k3.
pub(crate) const I_K3: usize = 7;
/// Number of intrinsic parameters.
pub(crate) const N_INTR: usize = 8;

/// Focal length (px), principal point (px) and distortion as one array.
pub(crate) type IntrVec = [f64; N_INTR];

/// The distortion of an intrinsic array.
pub(crate) fn distortion_of(k: &IntrVec) -> Distortion {
    Distortion {
        k1: k[I_K1],
        k2: k[I_K2],
        k3: k[I_K3],
        p1: k[I_P1],
        p2: k[I_P2],
    }
}

/// Projects a board-frame point (z = 0) through a board pose and the intrinsics.
///
/// Points on or behind the focal plane project far away (a large residual, never NaN),
/// so a bad trial step of the refinement is simply rejected.
pub(crate) fn project(
    k: &IntrVec,
    rot: &Rotation3<f64>,
    t: &Vector3<f64>,
    p_board: [f64; 2],
) -> [f64; 2] {
    /// Depth below which a point counts as behind the camera, metres.
    const MIN_DEPTH_M: f64 = 1e-9;
    /// Pixel value reported for such a point.
    const FAR_PX: f64 = 1e9;
    let pc = rot * Vector3::new(p_board[0], p_board[1], 0.0) + t;
    if pc.z < MIN_DEPTH_M {
        return [FAR_PX, FAR_PX];
    }
    let (xd, yd) = distortion_of(k).distort(pc.x / pc.z, pc.y / pc.z);
    [k[I_F] * xd + k[I_CX], k[I_F] * yd + k[I_CY]]
}
