//! Camera calibration (our own, where the paper used OpenCV in Section IV-A).
//!
//! - [`corners`]: the checkerboard's inner corners in a grey image, to sub-pixel accuracy.
//! - [`zhang`]: a homography per view, Zhang's closed form (square pixels, zero skew),
//!   then Levenberg–Marquardt over the focal length, principal point, distortion and
//!   every board pose on the reprojection error.
//! - [`pose`]: the camera's pose in the world from a board at a known world pose, as the
//!   paper's yaw, pitch, roll and focal point; planar PnP.
//!
//! [`calibrate`] ties them together and returns the intrinsics in one of
//! `catchbench_camera`'s lens models ([`LensKind`]: OpenCV's default, the rational
//! model, the fisheye; fx and fy apart or tied, OpenCV's coefficient order), with the
//! standard deviation of each, the camera's pose if a view shows a board at a known
//! world pose, and the reprojection errors.

mod board;
pub mod corners;
mod error;
mod lm;
mod model;
pub mod pose;
pub mod zhang;

pub use board::{Board, BoardPose};
pub use corners::{CornerParams, find_corners};
pub use error::CalibError;
pub use model::{Extrinsics, LensKind};
pub use zhang::RefineOptions;

use catchbench_camera::{Camera, Intrinsics, Lens as _, LensIntrinsics, Pose};
use serde::{Deserialize, Serialize};

/// One view of the board: its inner corners in pixels, ordered like
/// [`Board::object_points`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Corner positions (u, v), px, OpenCV convention (pixel centres at integers).
    pub image_points_px: Vec<[f64; 2]>,
}

impl View {
    /// Detects the board in a grey image ([`find_corners`]).
    pub fn detect(
        image: &[u8],
        width: usize,
        height: usize,
        board: &Board,
        params: &CornerParams,
    ) -> Result<Self, CalibError> {
        Ok(Self {
            image_points_px: find_corners(image, width, height, board, params)?,
        })
    }
}

/// The sensor the calibration is for (what images cannot tell: the pixel pitch).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorGeometry {
    /// Width, px.
    pub width_px: u32,
    /// Height, px.
    pub height_px: u32,
    /// Pixel pitch, metres.
    pub pixel_pitch_m: f64,
}

impl SensorGeometry {
    /// The sensor of given intrinsics.
    pub fn of(k: &Intrinsics) -> Self {
        Self {
            width_px: k.width_px,
            height_px: k.height_px,
            pixel_pitch_m: k.pixel_pitch_m,
        }
    }
}

/// A view whose board lies at a known world pose (e.g. hung in the gate plane, or held
/// by the gantry at known positions), fixing the camera's pose in the world. All such
/// views share the one camera pose in the refinement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldBoard {
    /// Index of the view into the views given to [`calibrate`].
    pub view: usize,
    /// Where that view's board lies in the world.
    pub pose: BoardPose,
}

/// The standard deviations of the intrinsics (from the Jacobian at the solution, as
/// OpenCV's `calibrateCameraExtended`); 0 for a parameter held fixed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsSd {
    /// fx, px.
    pub fx_px: f64,
    /// fy, px (fx's, scaled, while the aspect is fixed).
    pub fy_px: f64,
    /// The principal point, px.
    pub principal_point_px: [f64; 2],
    /// The lens model's coefficients, in its order ([`catchbench_camera::LensModel::coefficients`]).
    pub coefficients: Vec<f64>,
}

/// The result of [`calibrate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The estimated intrinsics in pixels, with the fitted lens model.
    pub lens: LensIntrinsics,
    /// The sensor's pixel pitch, metres (what the images cannot tell: given).
    pub pixel_pitch_m: f64,
    /// The standard deviation of each intrinsic.
    pub sd: IntrinsicsSd,
    /// The camera's pose in the world, if [`WorldBoard`]s were given.
    pub pose: Option<Pose>,
    /// RMS reprojection error over all corners of all views, px (Euclidean, as OpenCV's
    /// `calibrateCamera` reports it).
    pub rms_px: f64,
    /// RMS reprojection error per view, px.
    pub per_view_rms_px: Vec<f64>,
    /// The board's pose in the camera frame, per view.
    pub extrinsics: Vec<Extrinsics>,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
}

impl Calibration {
    /// The intrinsics in the renderer's and the predictor's model (OpenCV's default
    /// model, one focal length, metric); another model is refused, named.
    pub fn intrinsics(&self) -> Result<Intrinsics, CalibError> {
        Ok(self.lens.to_intrinsics(self.pixel_pitch_m)?)
    }

    /// The calibrated camera, if its world pose is known (in the renderer's model,
    /// [`Calibration::intrinsics`]).
    pub fn camera(&self) -> Result<Option<Camera>, CalibError> {
        let Some(pose) = self.pose else {
            return Ok(None);
        };
        Ok(Some(Camera {
            intrinsics: self.intrinsics()?,
            pose,
        }))
    }
}

/// Views Zhang's method needs when it fits the principal point too.
pub const MIN_VIEWS: usize = 3;

/// Calibrates a camera from views of one board: Zhang's closed form, then a joint
/// Levenberg–Marquardt refinement; with boards at known world poses (`world`), also the
/// camera's world pose, refined jointly with everything else.
pub fn calibrate(
    views: &[View],
    board: &Board,
    sensor: &SensorGeometry,
    world: &[WorldBoard],
    options: &RefineOptions,
) -> Result<Calibration, CalibError> {
    let object = checked_object_points(views, board, sensor, world)?;
    let (intrinsics0, extr0) = match options.model {
        LensKind::Fisheye => fisheye_start(views, &object, sensor)?,
        LensKind::OpenCv | LensKind::Rational => closed_form(views, &object, sensor)?,
    };
    let observed: Vec<Vec<[f64; 2]>> = views.iter().map(|v| v.image_points_px.clone()).collect();
    let mut known = Vec::with_capacity(world.len());
    for w in world {
        known.push(zhang::KnownBoard {
            view: w.view,
            world_from_board: w.pose.world_from_board()?,
            origin_m: nalgebra::Vector3::from(w.pose.origin_m),
        });
    }
    let camera0 = initial_camera(&known, world, &extr0, views.len())?;
    let refined = zhang::refine(
        &object,
        &observed,
        intrinsics0,
        &extr0,
        &known,
        camera0,
        options,
    );
    let k = refined.intrinsics;
    if !(k.iter().all(|v| v.is_finite()) && k[model::I_FX] > 0.0 && k[model::I_FY] > 0.0) {
        return Err(CalibError::Degenerate {
            what: "refinement diverged",
        });
    }
    let (per_view_rms_px, rms_px) =
        zhang::reprojection_rms(options.model, &object, &observed, &k, &refined.extrinsics);
    let lens = lens_of(options.model, &k, sensor);
    let sd = &refined.intrinsics_sd;
    let n_coeff = lens.model.coefficients().len();
    Ok(Calibration {
        lens,
        pixel_pitch_m: sensor.pixel_pitch_m,
        sd: IntrinsicsSd {
            fx_px: sd[model::I_FX],
            fy_px: sd[model::I_FY],
            principal_point_px: [sd[model::I_CX], sd[model::I_CY]],
            coefficients: sd[model::I_D..model::I_D + n_coeff].to_vec(),
        },
        pose: refined.camera.map(|c| world_pose(&c)),
        rms_px,
        per_view_rms_px,
        extrinsics: refined.extrinsics,
        iterations: refined.iterations,
    })
}

/// The fisheye's start (as `cv::fisheye::calibrate`'s): the equidistant lens with f =
/// max(width, height) / π at the sensor's centre, and each view's board pose from the
/// homography of its corners' rays that lie well in front of the camera (Zhang's
/// closed form assumes a pinhole, which a fisheye's wide views are not).
fn fisheye_start(
    views: &[View],
    object: &[[f64; 2]],
    sensor: &SensorGeometry,
) -> Result<(model::IntrVec, Vec<Extrinsics>), CalibError> {
    /// Rays farther off the axis than this (cos of ~80°) are left out of the start.
    const MIN_COS: f64 = 0.17;
    let (w, h) = (f64::from(sensor.width_px), f64::from(sensor.height_px));
    let f0 = w.max(h) / std::f64::consts::PI;
    let k0 = zhang::pinhole(f0, (w - 1.0) / 2.0, (h - 1.0) / 2.0);
    let lens = model::lens_of(LensKind::Fisheye, &k0);
    let extr0 = views
        .iter()
        .map(|v| {
            let (mut src, mut dst) = (Vec::new(), Vec::new());
            for (o, p) in object.iter().zip(&v.image_points_px) {
                let xd = (p[0] - k0[model::I_CX]) / f0;
                let yd = (p[1] - k0[model::I_CY]) / f0;
                if let Ok(d) = lens.unproject(xd, yd)
                    && d.z > MIN_COS
                {
                    src.push(*o);
                    dst.push([d.x / d.z, d.y / d.z]);
                }
            }
            let hm = zhang::homography(&src, &dst)?;
            zhang::extrinsics_from_homography(&hm, 1.0, 0.0, 0.0)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((k0, extr0))
}

/// Checks what [`calibrate`] is given (the board, the sensor, enough views, world boards
/// that name a view and can fix the pose, every view's corners complete and finite) and
/// returns the board's corners in its own plane.
fn checked_object_points(
    views: &[View],
    board: &Board,
    sensor: &SensorGeometry,
    world: &[WorldBoard],
) -> Result<Vec<[f64; 2]>, CalibError> {
    board.validate()?;
    if sensor.width_px < 2
        || sensor.height_px < 2
        || !(sensor.pixel_pitch_m.is_finite() && sensor.pixel_pitch_m > 0.0)
    {
        return Err(CalibError::InvalidSensor {
            width_px: sensor.width_px,
            height_px: sensor.height_px,
            pixel_pitch_m: sensor.pixel_pitch_m,
        });
    }
    if views.len() < MIN_VIEWS {
        return Err(CalibError::TooFewViews {
            what: "calibration",
            required: MIN_VIEWS,
            actual: views.len(),
        });
    }
    if !world.is_empty() && board.turn_symmetric() {
        return Err(CalibError::AmbiguousWorldBoard {
            cols: board.cols,
            rows: board.rows,
        });
    }
    for w in world {
        if w.view >= views.len() {
            return Err(CalibError::WorldViewOutOfRange {
                index: w.view,
                views: views.len(),
            });
        }
        w.pose.world_from_board()?;
    }
    let object = board.object_points();
    for (v, view) in views.iter().enumerate() {
        if view.image_points_px.len() != object.len() {
            return Err(CalibError::CornerCount {
                view: v,
                expected: object.len(),
                actual: view.image_points_px.len(),
            });
        }
        if let Some(point) = view
            .image_points_px
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()))
        {
            return Err(CalibError::NonFinitePoint { view: v, point });
        }
    }
    Ok(object)
}

/// Zhang's closed form: the pinhole intrinsics (no distortion) and each view's board
/// pose, from one homography per view.
fn closed_form(
    views: &[View],
    object: &[[f64; 2]],
    sensor: &SensorGeometry,
) -> Result<(model::IntrVec, Vec<Extrinsics>), CalibError> {
    let w = f64::from(sensor.width_px);
    let h = f64::from(sensor.height_px);
    let centre = [(w - 1.0) / 2.0, (h - 1.0) / 2.0];
    let homographies = views
        .iter()
        .map(|v| zhang::homography(object, &v.image_points_px))
        .collect::<Result<Vec<_>, _>>()?;
    let (f0, cx0, cy0) =
        zhang::closed_form_intrinsics(&homographies, centre, 0.5 * (w + h), [w, h])?;
    let extr0 = homographies
        .iter()
        .map(|hm| zhang::extrinsics_from_homography(hm, f0, cx0, cy0))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((zhang::pinhole(f0, cx0, cy0), extr0))
}

/// The camera's initial world pose from the first known board's closed-form pose (none
/// without a known board).
fn initial_camera(
    known: &[zhang::KnownBoard],
    world: &[WorldBoard],
    extr0: &[Extrinsics],
    views: usize,
) -> Result<Option<zhang::CameraInWorld>, CalibError> {
    let (Some(k), Some(w)) = (known.first(), world.first()) else {
        return Ok(None);
    };
    let e = extr0.get(k.view).ok_or(CalibError::WorldViewOutOfRange {
        index: k.view,
        views,
    })?;
    let p = pose::camera_pose(&w.pose, e)?;
    let r_wc = p.world_from_camera();
    Ok(Some(zhang::CameraInWorld {
        camera_from_world: r_wc.inverse(),
        center_m: nalgebra::Vector3::from(p.position_m),
    }))
}

/// The refined intrinsic array `k` as `catchbench_camera`'s lens intrinsics, on `sensor`.
fn lens_of(kind: LensKind, k: &model::IntrVec, sensor: &SensorGeometry) -> LensIntrinsics {
    LensIntrinsics {
        width_px: sensor.width_px,
        height_px: sensor.height_px,
        fx_px: k[model::I_FX],
        fy_px: k[model::I_FY],
        principal_point_px: [k[model::I_CX], k[model::I_CY]],
        model: model::lens_of(kind, k),
    }
}

/// The refined camera's world pose as the paper's yaw, pitch, roll and focal point.
fn world_pose(c: &zhang::CameraInWorld) -> Pose {
    let r_wc = c.camera_from_world.inverse();
    let (yaw_rad, pitch_rad, roll_rad) = pose::yaw_pitch_roll(&r_wc);
    Pose {
        position_m: c.center_m.into(),
        yaw_rad,
        pitch_rad,
        roll_rad,
    }
}
