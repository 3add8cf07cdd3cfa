//! The projection the calibration fits: a board pose per view, then one of
//! `catchbench_camera`'s lens models ([`LensKind`]) with OpenCV's camera matrix (fx and
//! fy apart, or tied: `fix_aspect`).

use catchbench_camera::{Distortion, Fisheye, Lens, LensModel, Rational};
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

/// The lens model a calibration fits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LensKind {
    /// OpenCV's default: k1, k2, p1, p2, k3.
    #[default]
    OpenCv,
    /// The rational model: k1..k6 with p1, p2 (the thin prism's s1..s4 stay zero).
    Rational,
    /// Kannala–Brandt: k1..k4.
    Fisheye,
}

/// Intrinsic parameters in the order the refinement uses them: fx.
pub(crate) const I_FX: usize = 0;
/// fy.
pub(crate) const I_FY: usize = 1;
/// Principal point u.
pub(crate) const I_CX: usize = 2;
/// Principal point v.
pub(crate) const I_CY: usize = 3;
/// The first distortion coefficient; the model's coefficients follow in OpenCV's order
/// (k1 k2 p1 p2 k3 [k4 k5 k6 s1 s2 s3 s4], or the fisheye's k1 k2 k3 k4).
pub(crate) const I_D: usize = 4;
/// Number of intrinsic parameters (the rational model with the thin prism's 12
/// coefficients).
pub(crate) const N_INTR: usize = I_D + 12;

/// Focal lengths (px), principal point (px) and distortion as one array.
pub(crate) type IntrVec = [f64; N_INTR];

/// The lens model of an intrinsic array.
pub(crate) fn lens_of(kind: LensKind, k: &IntrVec) -> LensModel {
    let d = &k[I_D..];
    match kind {
        LensKind::OpenCv => LensModel::OpenCv(Distortion {
            k1: d[0],
            k2: d[1],
            p1: d[2],
            p2: d[3],
            k3: d[4],
        }),
        LensKind::Rational => LensModel::Rational(Rational::from_coefficients(d)),
        LensKind::Fisheye => LensModel::Fisheye(Fisheye {
            k1: d[0],
            k2: d[1],
            k3: d[2],
            k4: d[3],
        }),
    }
}

/// The indices of a model's coefficients that OpenCV's flags govern.
pub(crate) mod coeff {
    use super::I_D;
    /// k1 (every model).
    pub const K1: usize = I_D;
    /// k2 (every model).
    pub const K2: usize = I_D + 1;
    /// p1, p2 (the pinhole models).
    pub const P: [usize; 2] = [I_D + 2, I_D + 3];
    /// k3 of the pinhole models.
    pub const K3: usize = I_D + 4;
    /// k4, k5, k6 of the rational model.
    pub const K456: [usize; 3] = [I_D + 5, I_D + 6, I_D + 7];
    /// The fisheye's k3 and k4.
    pub const FISHEYE_K3: usize = I_D + 2;
    /// The fisheye's k4.
    pub const FISHEYE_K4: usize = I_D + 3;
}

/// Projects a board-frame point (z = 0) through a board pose and the intrinsics.
///
/// Points a model cannot image (on or behind a pinhole's focal plane) project far away
/// (a large residual, never NaN), so a bad trial step of the refinement is simply
/// rejected.
pub(crate) fn project(
    kind: LensKind,
    k: &IntrVec,
    rot: &Rotation3<f64>,
    t: &Vector3<f64>,
    p_board: [f64; 2],
) -> [f64; 2] {
    /// Depth below which a point counts as behind a pinhole camera, metres.
    const MIN_DEPTH_M: f64 = 1e-9;
    /// Pixel value reported for such a point.
    const FAR_PX: f64 = 1e9;
    let pc = rot * Vector3::new(p_board[0], p_board[1], 0.0) + t;
    let distorted = match lens_of(kind, k) {
        LensModel::OpenCv(d) if pc.z >= MIN_DEPTH_M => Some(d.distort(pc.x / pc.z, pc.y / pc.z)),
        LensModel::Rational(r) if pc.z >= MIN_DEPTH_M => Some(r.distort(pc.x / pc.z, pc.y / pc.z)),
        LensModel::Fisheye(f) => f.project(&pc).ok().map(|[x, y]| (x, y)),
        _ => None,
    };
    match distorted {
        Some((xd, yd)) => [k[I_FX] * xd + k[I_CX], k[I_FY] * yd + k[I_CY]],
        None => [FAR_PX, FAR_PX],
    }
}
