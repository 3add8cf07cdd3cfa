//! Section IV-A: camera A calibrated from rendered checkerboard views, the camera the
//! tracker and the predictor then use. The views are rendered through the ground-truth
//! camera with the scene's sensor noise; the calibration sees only the pixels.
//!
//! A 10 x 7-square board of 60 mm squares (9 x 6 inner corners) is waved in 16 poses
//! in front of camera A, and held at 5 known world poses (hanging in the gate plane at
//! x = gate, centred on the gantry, and four 0.1 m in front of the portal, as the gantry
//! would hold it), which give the pose in the world frame of the set-up.
//!
//! The same corner finder and solver run on a user's images of a board
//! (`catchbench_recorded::calibration`): both paths find the corners with
//! [`detect_view`] and calibrate with [`solve`].

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::{Mutex, OnceLock};

use catchbench_camera::{Camera, Roi};
use catchbench_recorded::calibration::{
    BoardSpec, CameraDifference, WORLD_VIEWS_COLUMNS, WORLD_VIEWS_FILE, detect_view, solve,
};
use catchbench_recorded::camera_file::read_camera_file;
use catchbench_render::{BallExposure, Checkerboard, FrameRequest, GpuContext, Renderer};
use catchbench_scene::Scene;
use catchbench_vision::calib::{
    Board, BoardPose, Calibration, Extrinsics, RefineOptions, SensorGeometry, WorldBoard,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::BenchError;
use crate::calib_cache;
use crate::setup::{render_geometry, sensor_model};
use catchbench_recorded::RecordedError;

/// Views of the board waved in front of the camera.
const WAVED_VIEWS: usize = 16;
/// Seed of the waved poses (fixed: the calibration procedure is part of the set-up).
const POSE_SEED: u64 = 11;
/// How well the calibration did against the ground truth (for reports and tests only:
/// nothing downstream sees it).
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationReport {
    /// Views used (waved + world).
    pub views: usize,
    /// RMS reprojection error, px.
    pub rms_px: f64,
    /// RMS of the detected corners against their exact projection, px.
    pub corner_rms_px: f64,
    /// Focal length error, px.
    pub focal_error_px: f64,
    /// Principal point error, px.
    pub principal_point_error_px: [f64; 2],
    /// Camera position error, m.
    pub position_error_m: f64,
    /// Yaw, pitch, roll errors, degrees.
    pub angle_errors_deg: [f64; 3],
}

/// The rendered procedure's board (a user's images default to the same,
/// [`BoardSpec::default`]).
fn board() -> Result<Board, BenchError> {
    Ok(BoardSpec::default().board()?)
}

fn world_board(b: &Board, c: [f64; 3]) -> BoardPose {
    let w = f64::from(b.cols) * b.square_m;
    let h = f64::from(b.rows) * b.square_m;
    BoardPose {
        origin_m: [c[0], c[1] - 0.5 * w, c[2] + 0.5 * h],
        x_axis: [0.0, 1.0, 0.0],
        y_axis: [0.0, 0.0, -1.0],
    }
}

fn to_world(cam: &Camera, e: &Extrinsics) -> BoardPose {
    let r_wc = cam.pose.world_from_camera();
    let r_wb: Matrix3<f64> = (r_wc * e.rotation()).into_inner();
    let o = cam.pose.center() + r_wc * e.translation();
    BoardPose {
        origin_m: o.coords.into(),
        x_axis: r_wb.column(0).into_owned().into(),
        y_axis: r_wb.column(1).into_owned().into(),
    }
}

/// Waved views: tilts up to +-40 degrees, in-plane turns up to +-30 degrees, 1.7-2.6 m
/// from the camera, wherever the whole board with its border is 10 px inside the sensor.
fn waved_poses(cam: &Camera, b: &Board) -> Vec<Extrinsics> {
    let mut rng = ChaCha8Rng::seed_from_u64(POSE_SEED);
    let c = Vector3::new(
        0.5 * f64::from(b.cols) * b.square_m,
        0.5 * f64::from(b.rows) * b.square_m,
        0.0,
    );
    let u = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let mut out = Vec::new();
    for _ in 0..100_000 {
        if out.len() >= WAVED_VIEWS {
            break;
        }
        let r = Rotation3::from_euler_angles(
            u(&mut rng, -0.7, 0.7),
            u(&mut rng, -0.7, 0.7),
            u(&mut rng, -0.5, 0.5),
        );
        let z = u(&mut rng, 1.7, 2.6);
        let centre = Vector3::new(u(&mut rng, -0.35, 0.35) * z, u(&mut rng, -0.2, 0.2) * z, z);
        let t = centre - r * c;
        let s = b.square_m;
        let corners = [
            [-s, -s],
            [2.0 * c.x + s, -s],
            [-s, 2.0 * c.y + s],
            [2.0 * c.x + s, 2.0 * c.y + s],
        ];
        let inside = corners.iter().all(|o| {
            cam.project_camera_point(&(r * Vector3::new(o[0], o[1], 0.0) + t))
                .is_ok_and(|uv| cam.in_view(uv, 10.0))
        });
        if inside {
            out.push(Extrinsics::new(&r, &t));
        }
    }
    out
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| {
        BenchError::from(RecordedError::Io {
            path: path.to_owned(),
            source,
        })
    }
}

/// Writes the rendered views as `view_NN.png` and the world poses of the views at known
/// world poses as `world_views.csv`.
fn save_views(
    dir: &Path,
    frames: &[(BoardPose, catchbench_camera::Frame)],
    n_waved: usize,
) -> Result<(), BenchError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut csv = format!("{}\n", WORLD_VIEWS_COLUMNS.join(","));
    for (i, (pose, frame)) in frames.iter().enumerate() {
        let name = format!("view_{i:02}.png");
        catchbench_render::write_png_grey(frame, dir.join(&name))?;
        if i >= n_waved {
            let [o, x, y] = [pose.origin_m, pose.x_axis, pose.y_axis];
            let _ = writeln!(
                csv,
                "{name},{},{},{},{},{},{},{},{},{}",
                o[0], o[1], o[2], x[0], x[1], x[2], y[0], y[1], y[2]
            );
        }
    }
    let p = dir.join(WORLD_VIEWS_FILE);
    std::fs::write(&p, csv).map_err(io_err(&p))
}

/// The camera of a rendered calibration (OpenCV's default model with fx = fy, which the
/// renderer and the predictor carry), if its pose is known.
fn calibrated_camera(cal: &Calibration) -> Result<Option<Camera>, BenchError> {
    cal.camera()
        .map_err(|e| BenchError::from(RecordedError::Calibration(e.to_string())))
}

/// Calibrates camera A of `scene` from rendered checkerboard views.
pub fn calibrate_camera_a(
    scene: &Scene,
    ctx: &GpuContext,
) -> Result<(Calibration, CalibrationReport), BenchError> {
    calibrate_camera_a_with(scene, ctx, None)
}

/// [`calibrate_camera_a`], also writing the rendered views to `save_views` (as
/// `view_NN.png`, with `world_views.csv` for the views at known world poses), which
/// `catchbench_recorded::calibration::calibrate_from_images` calibrates to the same
/// camera.
pub fn calibrate_camera_a_with(
    scene: &Scene,
    ctx: &GpuContext,
    save_views_to: Option<&Path>,
) -> Result<(Calibration, CalibrationReport), BenchError> {
    let cam = scene.cameras.a.camera();
    let sensor = sensor_model(&scene.cameras.a.sensor);
    let b = board()?;
    let [cy, cz] = scene.gantry.center_m;
    let x = scene.gate.x_m;
    let world_centres = [
        [x, cy, cz],
        [x + 0.1, cy - 0.25, cz + 0.05],
        [x + 0.1, cy + 0.25, cz + 0.05],
        [x + 0.1, cy - 0.2, cz + 0.2],
        [x + 0.1, cy + 0.2, cz + 0.2],
    ];
    let mut poses: Vec<BoardPose> = waved_poses(&cam, &b)
        .iter()
        .map(|e| to_world(&cam, e))
        .collect();
    let n_waved = poses.len();
    poses.extend(world_centres.iter().map(|&c| world_board(&b, c)));
    let k = cam.intrinsics;
    let mut frames = Vec::with_capacity(poses.len());
    for (i, bp) in poses.iter().enumerate() {
        let mut geometry = render_geometry(scene);
        geometry.checkerboard = Some(Checkerboard {
            origin_m: bp.origin_m,
            x_axis: bp.x_axis,
            y_axis: bp.y_axis,
            square_m: b.square_m,
            cols: b.cols,
            rows: b.rows,
        });
        let mut renderer = Renderer::new(ctx, &geometry)?;
        let frame = renderer
            .render(&[FrameRequest {
                camera_name: "a".into(),
                camera: cam,
                roi: Roi::full(k.width_px, k.height_px),
                t_mid_s: 0.0,
                ball: BallExposure::Absent,
                gripper_center_m: None,
                sensor,
                noise_seed: 1000 + i as u64,
            }])?
            .pop()
            .ok_or_else(|| {
                BenchError::from(RecordedError::Calibration(
                    "the renderer returned no frame".to_owned(),
                ))
            })?;
        frames.push((*bp, frame));
    }
    if let Some(dir) = save_views_to {
        save_views(dir, &frames, n_waved)?;
    }
    let mut views = Vec::with_capacity(frames.len());
    let (mut se, mut n_pts) = (0.0, 0usize);
    for (i, (bp, frame)) in frames.iter().enumerate() {
        let view = detect_view(&frame.pixels, k.width_px, k.height_px, &b)
            .map_err(|e| BenchError::from(RecordedError::Calibration(format!("view {i}: {e}"))))?;
        for (o, p) in b.object_points().iter().zip(&view.image_points_px) {
            if let Ok(truth) = cam.project(&bp.to_world(*o)) {
                se += (p[0] - truth[0]).powi(2) + (p[1] - truth[1]).powi(2);
                n_pts += 1;
            }
        }
        views.push(view);
    }
    let world: Vec<WorldBoard> = poses
        .iter()
        .enumerate()
        .skip(n_waved)
        .map(|(i, p)| WorldBoard { view: i, pose: *p })
        .collect();
    let cal = solve(
        &views,
        &b,
        &SensorGeometry::of(&k),
        &world,
        &RefineOptions::default(),
    )?;
    let est = calibrated_camera(&cal)?.ok_or_else(|| {
        BenchError::from(RecordedError::Calibration(
            "no world pose from the calibration".to_owned(),
        ))
    })?;
    let d = CameraDifference::between(&cal.lens, Some(&est.pose), &cam);
    let report = CalibrationReport {
        views: views.len(),
        rms_px: cal.rms_px,
        corner_rms_px: (se / n_pts.max(1) as f64).sqrt(),
        focal_error_px: d.focal_error_px,
        principal_point_error_px: d.principal_point_error_px,
        position_error_m: d.position_error_m.unwrap_or(f64::NAN),
        angle_errors_deg: d.angle_errors_deg.unwrap_or([f64::NAN; 3]),
    };
    Ok((cal, report))
}

/// The camera the tracker and predictor use, per the scene's `cameras.a.calibration`:
/// calibrated from checkerboards (once per set-up: kept in memory for the process and on
/// disk across processes, [`crate::calib_cache`]), the ground truth, or read from a
/// camera file ([`read_camera_file`]: `CAMERA.toml`, OpenCV or ROS YAML).
pub fn camera_a_for_loop(scene: &Scene, ctx: &GpuContext) -> Result<Camera, BenchError> {
    match scene.cameras.a.calibration.as_str() {
        "ground_truth" => Ok(scene.cameras.a.camera()),
        "checkerboard" => {
            static CACHE: OnceLock<Mutex<HashMap<String, Camera>>> = OnceLock::new();
            let a = &scene.cameras.a;
            // The calibration depends on the camera, its sensor and the scenery only.
            let key = format!(
                "{:?}",
                (
                    a.intrinsics,
                    a.pose,
                    a.sensor,
                    scene.stage,
                    scene.gate,
                    scene.gantry.center_m
                )
            );
            let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
            if let Some(c) = cache.lock().ok().and_then(|m| m.get(&key).copied()) {
                return Ok(c);
            }
            let cam = match calib_cache::load(&key) {
                Some(cam) => cam,
                None => {
                    let (cal, _) = calibrate_camera_a(scene, ctx)?;
                    let cam = calibrated_camera(&cal)?.ok_or_else(|| {
                        BenchError::from(RecordedError::Calibration(
                            "no world pose from the calibration".to_owned(),
                        ))
                    })?;
                    calib_cache::store(&key, &cam);
                    cam
                }
            };
            if let Ok(mut m) = cache.lock() {
                m.insert(key, cam);
            }
            Ok(cam)
        }
        path => Ok(read_camera_file(Path::new(path), &scene.cameras.a)?),
    }
}
