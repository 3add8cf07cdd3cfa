//! The camera's pose in the world: PnP on a board at a known world pose, and the
//! conversion between rotation matrices and the paper's yaw, pitch and roll.

use catchbench_camera::{Intrinsics, Pose};
use nalgebra::{DVector, Matrix3, Rotation3, Vector3};

use super::CalibError;
use super::board::{Board, BoardPose};
use super::lm::{self, LmSettings, Problem};
use super::model::{self, Extrinsics, IntrVec};
use super::zhang;

/// `R0` of `catchbench_camera::Pose`: camera axes (x right, y down, z forward) in a
/// world frame where the camera looks along +X with image-up along +Z.
fn r0() -> Matrix3<f64> {
    Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    )
}

/// Yaw, pitch and roll (radians) of a world-from-camera rotation, inverting
/// `R = Rz(yaw) Ry(pitch) Rx(roll) R0`. Yaw and roll come out in (−π, π], pitch in
/// [−π/2, π/2].
pub fn yaw_pitch_roll(world_from_camera: &Rotation3<f64>) -> (f64, f64, f64) {
    let m = world_from_camera.matrix() * r0().transpose();
    let pitch = (-m[(2, 0)]).atan2((m[(0, 0)].powi(2) + m[(1, 0)].powi(2)).sqrt());
    let yaw = m[(1, 0)].atan2(m[(0, 0)]);
    let roll = m[(2, 1)].atan2(m[(2, 2)]);
    (yaw, pitch, roll)
}

/// The world pose of a camera that sees a board at `board_in_world` with the board pose
/// `board_in_camera` (camera-from-board).
pub fn camera_pose(
    board_in_world: &BoardPose,
    board_in_camera: &Extrinsics,
) -> Result<Pose, CalibError> {
    let r_wb = board_in_world.world_from_board()?;
    let r_cb = board_in_camera.rotation();
    let r_wc = r_wb * r_cb.inverse();
    let centre = Vector3::from(board_in_world.origin_m) - r_wc * board_in_camera.translation();
    let (yaw_rad, pitch_rad, roll_rad) = yaw_pitch_roll(&r_wc);
    Ok(Pose {
        position_m: centre.into(),
        yaw_rad,
        pitch_rad,
        roll_rad,
    })
}

/// The intrinsic array of a camera's intrinsics.
pub(crate) fn intr_vec(k: &Intrinsics) -> IntrVec {
    let [cx, cy] = k.principal_point();
    let d = k.distortion;
    let mut v = zhang::pinhole(k.focal_px(), cx, cy);
    v[model::I_D..model::I_D + 5].copy_from_slice(&[d.k1, d.k2, d.p1, d.p2, d.k3]);
    v
}

/// One board pose with fixed intrinsics.
struct Pnp<'a> {
    k: IntrVec,
    object: &'a [[f64; 2]],
    image: &'a [[f64; 2]],
}

impl Problem for Pnp<'_> {
    fn residual_count(&self) -> usize {
        2 * self.object.len()
    }
    fn residuals(&self, p: &DVector<f64>, out: &mut DVector<f64>) {
        let rot = Rotation3::new(Vector3::new(p[0], p[1], p[2]));
        let t = Vector3::new(p[3], p[4], p[5]);
        for ((o, m), r) in self
            .object
            .iter()
            .zip(self.image)
            .zip(out.as_mut_slice().chunks_exact_mut(2))
        {
            let q = model::project(model::LensKind::OpenCv, &self.k, &rot, &t, *o);
            r[0] = q[0] - m[0];
            r[1] = q[1] - m[1];
        }
    }
}

/// Planar PnP: the board's pose in the camera frame from its detected corners
/// (row-major, as [`super::corners::find_corners`] returns them) and known intrinsics.
///
/// The corners are undistorted to normalised coordinates, a homography to the board
/// plane is decomposed (`K = I`), and Levenberg–Marquardt refines the six parameters on
/// the pixel reprojection error.
pub fn solve_pnp(
    intrinsics: &Intrinsics,
    board: &Board,
    image_points: &[[f64; 2]],
) -> Result<Extrinsics, CalibError> {
    board.validate()?;
    let object = board.object_points();
    if image_points.len() != object.len() {
        return Err(CalibError::CornerCount {
            view: 0,
            expected: object.len(),
            actual: image_points.len(),
        });
    }
    if let Some(point) = image_points
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(CalibError::NonFinitePoint { view: 0, point });
    }
    let f = intrinsics.focal_px();
    let [cx, cy] = intrinsics.principal_point();
    let d = intrinsics.distortion;
    let normalised: Vec<[f64; 2]> = image_points
        .iter()
        .map(|p| {
            let (x, y) = d.undistort((p[0] - cx) / f, (p[1] - cy) / f);
            [x, y]
        })
        .collect();
    let h = zhang::homography(&object, &normalised)?;
    let init = zhang::extrinsics_from_homography(&h, 1.0, 0.0, 0.0)?;
    let mut p = DVector::from_iterator(6, init.rvec.into_iter().chain(init.t_m));
    let problem = Pnp {
        k: intr_vec(intrinsics),
        object: &object,
        image: image_points,
    };
    lm::minimize(&problem, &mut p, &LmSettings::default());
    Ok(Extrinsics::new(
        &Rotation3::new(Vector3::new(p[0], p[1], p[2])),
        &Vector3::new(p[3], p[4], p[5]),
    ))
}
