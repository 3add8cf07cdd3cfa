//! Section IV-A: camera A calibrated from rendered checkerboard views, the camera the
//! tracker and the predictor then use. The views are rendered through the ground-truth
//! camera with the scene's sensor noise; the calibration sees only the pixels.
//!
//! A 10 x 7-square board of 60 mm squares (9 x 6 inner corners) is waved in 16 poses
//! in front of camera A, and held at 5 known world poses (hanging in the gate plane at
//! x = gate, centred on the gantry, and four 0.1 m in front of the portal, as the gantry
//! would hold it), which give the pose in the world frame of the set-up.
//!
//! The same solver also runs on a user's images of a board ([`calibrate_from_images`]):
//! both paths find the corners with [`detect_view`] and calibrate with [`solve`]. With
//! images, the world pose is anchored by the views listed in a world-views CSV (the board
//! at a measured world pose, like the rendered procedure's five); without any, only the
//! intrinsics and distortion are known, and the written `CAMERA.toml` says so.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use catchbench_camera::{Camera, Intrinsics, Pose, Roi};
use catchbench_render::{Checkerboard, FrameRequest, GpuContext, Renderer};
use catchbench_scene::Scene;
use catchbench_vision::calib::{
    self, Board, BoardPose, CalibError, Calibration, CornerParams, Extrinsics, RefineOptions,
    SensorGeometry, View, WorldBoard,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::BenchError;
use crate::calib_cache;
use crate::camera_file::{
    CameraFormat, PixelCamera, PixelIntrinsics, opencv_yaml, read_camera_file, ros_yaml,
};
use crate::setup::{render_geometry, sensor_model};
use crate::track::is_image;
use crate::user_csv::UserCsv;

/// Views of the board waved in front of the camera.
const WAVED_VIEWS: usize = 16;
/// Seed of the waved poses (fixed: the calibration procedure is part of the set-up).
const POSE_SEED: u64 = 11;
/// Squares of the board (cols + rows odd, so that a 180 degree turn is visible: its world
/// views anchor the pose).
const BOARD_SQUARES: (u32, u32) = (10, 7);
/// Side of a square, m.
const BOARD_SQUARE_M: f64 = 0.06;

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

fn board() -> Result<Board, BenchError> {
    Board::new(BOARD_SQUARES.0, BOARD_SQUARES.1, BOARD_SQUARE_M)
        .map_err(|e| BenchError::Calibration(e.to_string()))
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

fn angle_diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d).to_degrees()
}

/// How far a calibrated camera lies from a reference camera (the ground truth for rendered
/// views, the scene's nominal camera A otherwise).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CameraDifference {
    /// Focal length, calibrated − reference, px.
    pub focal_error_px: f64,
    /// Principal point, calibrated − reference, px.
    pub principal_point_error_px: [f64; 2],
    /// Distance between the camera positions, m (none: the calibrated pose is unknown).
    pub position_error_m: Option<f64>,
    /// Yaw, pitch, roll differences, degrees (none: the calibrated pose is unknown).
    pub angle_errors_deg: Option<[f64; 3]>,
}

impl CameraDifference {
    /// `est` (with its pose, if known) against `reference`.
    pub fn between(est: &Intrinsics, pose: Option<&Pose>, reference: &Camera) -> Self {
        let k = &reference.intrinsics;
        let (pp, pp_t) = (est.principal_point(), k.principal_point());
        let r = &reference.pose;
        Self {
            focal_error_px: est.focal_px() - k.focal_px(),
            principal_point_error_px: [pp[0] - pp_t[0], pp[1] - pp_t[1]],
            position_error_m: pose
                .map(|p| (Vector3::from(p.position_m) - Vector3::from(r.position_m)).norm()),
            angle_errors_deg: pose.map(|p| {
                [
                    angle_diff_deg(p.yaw_rad, r.yaw_rad),
                    angle_diff_deg(p.pitch_rad, r.pitch_rad),
                    angle_diff_deg(p.roll_rad, r.roll_rad),
                ]
            }),
        }
    }
}

/// The inner corners of a view, to sub-pixel accuracy: the one corner finder of both the
/// rendered and the images path.
pub fn detect_view(
    pixels: &[u8],
    width: u32,
    height: u32,
    board: &Board,
) -> Result<View, CalibError> {
    View::detect(
        pixels,
        width as usize,
        height as usize,
        board,
        &CornerParams::default(),
    )
}

/// Zhang's method and the joint Levenberg–Marquardt refinement over `views` (the world
/// pose too, from the `world` boards): the one solver call of both paths.
pub fn solve(
    views: &[View],
    board: &Board,
    sensor: &SensorGeometry,
    world: &[WorldBoard],
) -> Result<Calibration, BenchError> {
    calib::calibrate(views, board, sensor, world, &RefineOptions::default())
        .map_err(|e| BenchError::Calibration(e.to_string()))
}

/// Columns of a world-views CSV (by header name, any order; others ignored): a view's
/// file, then the [`BoardPose`] of its board in the world (origin = the outer corner of
/// the black square (0, 0), m; the board's x and y axes as unit vectors).
pub const WORLD_VIEWS_COLUMNS: [&str; 10] = [
    "file",
    "origin_x_m",
    "origin_y_m",
    "origin_z_m",
    "x_axis_x",
    "x_axis_y",
    "x_axis_z",
    "y_axis_x",
    "y_axis_y",
    "y_axis_z",
];

/// File written next to the saved views by `--save-views`.
pub const WORLD_VIEWS_FILE: &str = "world_views.csv";

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_owned(),
        source,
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

/// Calibrates camera A of `scene` from rendered checkerboard views.
pub fn calibrate_camera_a(
    scene: &Scene,
    ctx: &GpuContext,
) -> Result<(Calibration, CalibrationReport), BenchError> {
    calibrate_camera_a_with(scene, ctx, None)
}

/// [`calibrate_camera_a`], also writing the rendered views to `save_views` (as
/// `view_NN.png`, with `world_views.csv` for the views at known world poses), which
/// [`calibrate_from_images`] calibrates to the same camera.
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
                ball_samples: Vec::new(),
                gripper_center_m: None,
                sensor,
                noise_seed: 1000 + i as u64,
            }])?
            .pop()
            .ok_or_else(|| BenchError::Calibration("the renderer returned no frame".to_owned()))?;
        frames.push((*bp, frame));
    }
    if let Some(dir) = save_views_to {
        save_views(dir, &frames, n_waved)?;
    }
    let mut views = Vec::with_capacity(frames.len());
    let (mut se, mut n_pts) = (0.0, 0usize);
    for (i, (bp, frame)) in frames.iter().enumerate() {
        let view = detect_view(&frame.pixels, k.width_px, k.height_px, &b)
            .map_err(|e| BenchError::Calibration(format!("view {i}: {e}")))?;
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
    let cal = solve(&views, &b, &SensorGeometry::of(&k), &world)?;
    let est = cal
        .camera()
        .ok_or_else(|| BenchError::Calibration("no world pose from the calibration".to_owned()))?;
    let d = CameraDifference::between(&est.intrinsics, Some(&est.pose), &cam);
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

/// The board of a user's images: its inner corners and square (by default the rendered
/// procedure's board: 9 x 6 inner corners, i.e. 10 x 7 squares, of 60 mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardSpec {
    /// Inner corners along the board's x axis (squares − 1; OpenCV's pattern width).
    pub inner_cols: u32,
    /// Inner corners along the board's y axis (squares − 1).
    pub inner_rows: u32,
    /// Side of a square, m.
    pub square_m: f64,
}

impl Default for BoardSpec {
    fn default() -> Self {
        Self {
            inner_cols: BOARD_SQUARES.0 - 1,
            inner_rows: BOARD_SQUARES.1 - 1,
            square_m: BOARD_SQUARE_M,
        }
    }
}

impl BoardSpec {
    /// Parses `COLSxROWS` inner corners (e.g. `9x6`).
    pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
        let (c, r) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("`{s}`: expected COLSxROWS inner corners, e.g. 9x6"))?;
        let n = |t: &str| {
            t.trim()
                .parse::<u32>()
                .ok()
                .filter(|n| (2..=1000).contains(n))
                .ok_or_else(|| format!("`{s}`: `{t}` is not a corner count in 2..=1000"))
        };
        Ok((n(c)?, n(r)?))
    }

    /// The board. Any size is taken: a board whose 180° turn looks the same (both
    /// counts even, or both odd) calibrates the intrinsics as well as any; only as a
    /// world-pose anchor is it refused ([`calibrate_from_images`]).
    pub fn board(&self) -> Result<Board, BenchError> {
        Board::new(self.inner_cols + 1, self.inner_rows + 1, self.square_m).map_err(|e| {
            BenchError::Input {
                what: "--board/--square-mm".to_owned(),
                reason: e.to_string(),
            }
        })
    }
}

/// A calibration from a user's images.
#[derive(Clone, Debug)]
pub struct ImageCalibration {
    /// The calibration (`pose` is `None` without views at known world poses). Without a
    /// pixel pitch, `intrinsics.pixel_pitch_m` is 1 (lengths on the sensor in pixels).
    pub calibration: Calibration,
    /// The pixel pitch given (`--pixel-pitch-um`), m; `None`: unknown.
    pub pixel_pitch_m: Option<f64>,
    /// The images' size, px (that of the first readable image).
    pub image_size_px: (u32, u32),
    /// Bits per sample of the images used (8, or 16 scaled to 8 bits).
    pub source_bits: BTreeSet<u8>,
    /// The images used, in view order (aligned with `calibration.per_view_rms_px`).
    pub used: Vec<PathBuf>,
    /// The images left out, and why (each reason names the image).
    pub skipped: Vec<(PathBuf, String)>,
    /// The used images whose board lay at a known world pose.
    pub world_views: Vec<PathBuf>,
    /// Against the scene's camera A (the ground truth when the images were rendered from
    /// this scene, e.g. by `catchbench calibrate --save-views`); `None` when the images
    /// are not camera A's size.
    pub vs_scene: Option<CameraDifference>,
}

/// The images named by `inputs`: files as given; a directory stands for its `.png`,
/// `.pgm` and `.jpg` files, sorted by name.
pub fn image_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, BenchError> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|e| BenchError::Input {
                what: p.display().to_string(),
                reason: e.to_string(),
            })?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_image(f))
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(BenchError::Input {
                    what: p.display().to_string(),
                    reason: "the directory holds no .png, .pgm or .jpg image".to_owned(),
                });
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Reads a world-views CSV ([`WORLD_VIEWS_COLUMNS`], through [`UserCsv`]): file name →
/// board pose. Errors give the file and line.
pub fn read_world_views(path: &Path) -> Result<Vec<(String, BoardPose)>, BenchError> {
    world_views_of(&UserCsv::read(path, &WORLD_VIEWS_COLUMNS)?)
}

fn world_views_of(table: &UserCsv) -> Result<Vec<(String, BoardPose)>, BenchError> {
    let mut out: Vec<(String, BoardPose)> = Vec::new();
    for row in table.rows() {
        let file = row.text("file")?;
        let mut v = [0.0; 9];
        for (x, c) in v.iter_mut().zip(WORLD_VIEWS_COLUMNS.iter().skip(1)) {
            *x = row.number(c)?;
        }
        let pose = BoardPose {
            origin_m: [v[0], v[1], v[2]],
            x_axis: [v[3], v[4], v[5]],
            y_axis: [v[6], v[7], v[8]],
        };
        pose.world_from_board()
            .map_err(|e| row.error(format!("`{file}`: {e}")))?;
        if out.iter().any(|(f, _)| f == file) {
            return Err(row.error(format!("`{file}` is listed twice")));
        }
        out.push((file.to_owned(), pose));
    }
    Ok(out)
}

/// The world-views list, checked against the images: each listed file must be one.
fn world_list(
    path: &Path,
    files: &[PathBuf],
    board: &Board,
) -> Result<Vec<(String, BoardPose)>, BenchError> {
    let bad = |reason: String| BenchError::Input {
        what: path.display().to_string(),
        reason,
    };
    if board.turn_symmetric() {
        return Err(bad(format!(
            "a board of {}x{} inner corners looks the same turned by 180 degrees, so its \
             views cannot anchor the world pose: use one with one count even and the other \
             odd for the world views (any board calibrates the intrinsics)",
            board.cols - 1,
            board.rows - 1
        )));
    }
    let list = read_world_views(path)?;
    if let Some((missing, _)) = list
        .iter()
        .find(|(n, _)| !files.iter().any(|f| image_names(f).contains(n)))
    {
        return Err(bad(format!("`{missing}` is not among the images")));
    }
    Ok(list)
}

/// The names a world-views CSV may give an image by: its path as given, its file name.
fn image_names(f: &Path) -> [String; 2] {
    [
        f.display().to_string(),
        f.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    ]
}

/// Pixel pitch the solver works with when the real one is unknown: lengths on the sensor
/// in pixels (projection depends on focal length / pitch only).
const PIXEL_UNIT_PITCH_M: f64 = 1.0;

/// The views of a user's images: one per image showing the whole board, the rest listed
/// with the reason.
struct ImageViews {
    size: Option<(u32, u32)>,
    views: Vec<View>,
    used: Vec<PathBuf>,
    skipped: Vec<(PathBuf, String)>,
    source_bits: BTreeSet<u8>,
}

fn detect_views(files: &[PathBuf], b: &Board) -> ImageViews {
    let mut out = ImageViews {
        size: None,
        views: Vec::new(),
        used: Vec::new(),
        skipped: Vec::new(),
        source_bits: BTreeSet::new(),
    };
    for f in files {
        let img = match crate::track::read_grey_image(f) {
            Ok(x) => x,
            Err(e) => {
                out.skipped.push((f.clone(), format!("unreadable: {e}")));
                continue;
            }
        };
        let (w, h) = (img.width, img.height);
        let (w0, h0) = *out.size.get_or_insert((w, h));
        if (w, h) != (w0, h0) {
            out.skipped.push((
                f.clone(),
                format!(
                    "{}: {w}x{h} px, but the first image is {w0}x{h0} px",
                    f.display()
                ),
            ));
            continue;
        }
        match detect_view(&img.pixels, w, h, b) {
            Ok(v) => {
                out.views.push(v);
                out.used.push(f.clone());
                out.source_bits.insert(img.source_bits);
            }
            Err(e) => out
                .skipped
                .push((f.clone(), format!("{}: {e}", f.display()))),
        }
    }
    out
}

/// The inner corners of `board` in the image at `path`, as the images path finds them
/// (its reader and corner finder), ordered like the board's object points.
pub fn detect_corners_in(path: &Path, board: &BoardSpec) -> Result<Vec<[f64; 2]>, BenchError> {
    let b = board.board()?;
    let img = crate::track::read_grey_image(path).map_err(|reason| BenchError::Input {
        what: path.display().to_string(),
        reason,
    })?;
    detect_view(&img.pixels, img.width, img.height, &b)
        .map(|v| v.image_points_px)
        .map_err(|e| BenchError::Calibration(format!("{}: {e}", path.display())))
}

/// Calibrates a camera from a user's images of `board` (PNG, JPEG or PGM, 8- or 16-bit,
/// all of one size, taken from the images). An image without the whole board (none
/// found, or cut by the image's edge), unreadable or of another size than the first is
/// left out and listed in [`ImageCalibration::skipped`]. The views named in the
/// `world_views` CSV anchor the world pose; without them the pose stays unknown. The
/// pixel pitch is known only when given; without it the camera is in pixels.
pub fn calibrate_from_images(
    scene: &Scene,
    inputs: &[PathBuf],
    board: &BoardSpec,
    world_views: Option<&Path>,
    pixel_pitch_m: Option<f64>,
) -> Result<ImageCalibration, BenchError> {
    let b = board.board()?;
    if let Some(p) = pixel_pitch_m
        && !(p.is_finite() && p > 0.0)
    {
        return Err(BenchError::Input {
            what: "--pixel-pitch-um".to_owned(),
            reason: format!("{} um: must be > 0", p * 1e6),
        });
    }
    let files = image_files(inputs)?;
    let list = match world_views {
        Some(p) => Some((p, world_list(p, &files, &b)?)),
        None => None,
    };
    let found = detect_views(&files, &b);
    let Some((w, h)) = found.size.filter(|_| found.views.len() >= calib::MIN_VIEWS) else {
        let mut reason = format!(
            "{} of {} images show the whole board; the calibration needs at least {}",
            found.views.len(),
            files.len(),
            calib::MIN_VIEWS
        );
        for (_, why) in &found.skipped {
            reason += "\n  skipped: ";
            reason += why;
        }
        return Err(BenchError::Input {
            what: "--images".to_owned(),
            reason,
        });
    };
    let mut world = Vec::new();
    let mut world_files = Vec::new();
    if let Some((p, list)) = &list {
        for (i, f) in found.used.iter().enumerate() {
            let names = image_names(f);
            if let Some((_, pose)) = list.iter().find(|(n, _)| names.contains(n)) {
                world.push(WorldBoard {
                    view: i,
                    pose: *pose,
                });
                world_files.push(f.clone());
            }
        }
        if !list.is_empty() && world.is_empty() {
            return Err(BenchError::Input {
                what: p.display().to_string(),
                reason: "none of its views could be used (see the skipped images)".to_owned(),
            });
        }
    }
    let sensor = SensorGeometry {
        width_px: w,
        height_px: h,
        pixel_pitch_m: pixel_pitch_m.unwrap_or(PIXEL_UNIT_PITCH_M),
    };
    let cal = solve(&found.views, &b, &sensor, &world)?;
    let a = scene.cameras.a.camera();
    let vs_scene = ((w, h) == (a.intrinsics.width_px, a.intrinsics.height_px))
        .then(|| CameraDifference::between(&cal.intrinsics, cal.pose.as_ref(), &a));
    Ok(ImageCalibration {
        calibration: cal,
        pixel_pitch_m,
        image_size_px: (w, h),
        source_bits: found.source_bits,
        used: found.used,
        skipped: found.skipped,
        world_views: world_files,
        vs_scene,
    })
}

/// The text of a calibrated camera in `format`, with `header` as comment lines. YAML
/// holds the intrinsics in pixels only (no pose, no pixel pitch); a `CAMERA.toml` holds
/// the pose when known and is in pixels when the pixel pitch is unknown.
pub fn camera_file_text(
    cal: &Calibration,
    pixel_pitch_known: bool,
    format: CameraFormat,
    header: &str,
) -> Result<String, BenchError> {
    let px = PixelIntrinsics::of(&cal.intrinsics);
    match format {
        CameraFormat::OpenCv => Ok(opencv_yaml(&px, header)),
        CameraFormat::Ros => Ok(ros_yaml(&px, "camera_a", header)),
        CameraFormat::Toml if pixel_pitch_known => camera_toml(cal, header),
        CameraFormat::Toml => {
            let mut text: String = header.lines().map(|l| format!("# {l}\n")).collect();
            text += "# pixel pitch unknown (no --pixel-pitch-um): the intrinsics are in pixels; \
                     the scene's camera A gives the pitch\n";
            if cal.pose.is_none() {
                text += NO_POSE_NOTE;
                text += "\n";
            }
            text += &toml::to_string_pretty(&PixelCamera {
                intrinsics: px,
                pose: cal.pose,
            })
            .map_err(|e| BenchError::Calibration(format!("cannot write TOML: {e}")))?;
            Ok(text)
        }
    }
}

/// Why a camera file without a world pose cannot serve the loop or `track`.
pub(crate) const NO_POSE_REASON: &str = "the camera's world pose is unknown (calibrated without \
     a view of the board at a known world pose): recalibrate with `catchbench calibrate SCENE \
     --images ... --world-views CSV`, or write it as OpenCV/ROS YAML, whose pose the scene gives";

/// Marks a `CAMERA.toml` that holds intrinsics only.
const NO_POSE_NOTE: &str = "# pose: unknown (no view of the board at a known world pose)";

/// The text of a `CAMERA.toml`: `header` as comment lines, then the camera; without a
/// world pose, the intrinsics only, marked as such ([`read_camera_toml`] refuses it).
pub fn camera_toml(cal: &Calibration, header: &str) -> Result<String, BenchError> {
    let mut text: String = header.lines().map(|l| format!("# {l}\n")).collect();
    let ser = |e: toml::ser::Error| BenchError::Calibration(format!("cannot write TOML: {e}"));
    match cal.camera() {
        Some(cam) => text += &toml::to_string_pretty(&cam).map_err(ser)?,
        None => {
            #[derive(Serialize)]
            struct IntrinsicsOnly<'a> {
                intrinsics: &'a Intrinsics,
            }
            text += NO_POSE_NOTE;
            text += "\n";
            text += &toml::to_string_pretty(&IntrinsicsOnly {
                intrinsics: &cal.intrinsics,
            })
            .map_err(ser)?;
        }
    }
    Ok(text)
}

/// Reads a `CAMERA.toml` (intrinsics and world pose). One written without a world pose
/// is refused with an error saying so: the loop and `track` need the pose.
pub fn read_camera_toml(path: &Path) -> Result<Camera, BenchError> {
    let bad = |reason: String| BenchError::Input {
        what: path.display().to_string(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
    if let Ok(t) = std::str::from_utf8(&bytes).map(str::parse::<toml::Table>)
        && let Ok(t) = t
        && t.contains_key("intrinsics")
        && !t.contains_key("pose")
    {
        return Err(bad(NO_POSE_REASON.to_owned()));
    }
    // Syntax, types and ranges, with the line, column and field.
    Ok(catchbench_scene::load_camera(&bytes, path)?)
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
                    let cam = cal.camera().ok_or_else(|| {
                        BenchError::Calibration("no world pose from the calibration".to_owned())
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
        path => read_camera_file(Path::new(path), &scene.cameras.a),
    }
}

#[cfg(test)]
mod tests {
    //! The images path's small parsers and the CAMERA.toml round trip, without a GPU.
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn board_sizes() {
        assert_eq!(BoardSpec::parse_size("9x6"), Ok((9, 6)));
        assert_eq!(BoardSpec::parse_size("7X4"), Ok((7, 4)));
        assert!(BoardSpec::parse_size("9").is_err());
        assert!(BoardSpec::parse_size("9x1").is_err());
        assert!(BoardSpec::parse_size("ax6").is_err());
        let b = BoardSpec::default().board().unwrap();
        assert_eq!((b.cols, b.rows, b.square_m), (10, 7, 0.06));
        // 8 x 6 inner corners = 9 x 7 squares: a 180 degree turn looks the same. Taken
        // (it calibrates the intrinsics), but refused as a world-pose anchor.
        let sym = BoardSpec {
            inner_cols: 8,
            inner_rows: 6,
            square_m: 0.03,
        }
        .board()
        .unwrap();
        assert!(sym.turn_symmetric() && !b.turn_symmetric());
        let e = world_list(Path::new("w.csv"), &[], &sym)
            .unwrap_err()
            .to_string();
        assert!(e.contains("w.csv") && e.contains("180"), "{e}");
    }

    #[test]
    fn world_views_csv() {
        let parse = |text: &str| {
            world_views_of(&UserCsv::parse(
                Path::new("w.csv"),
                text.as_bytes(),
                &WORLD_VIEWS_COLUMNS,
            )?)
        };
        let header = WORLD_VIEWS_COLUMNS.join(",");
        let text = format!(
            "{header}\nview_16.png,3,-0.3,1.2,0,1,0,0,0,-1\n# note\n\nb.pgm,1,2,3,0,1,0,0,0,-1\n"
        );
        let v = parse(&text).unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].0, "view_16.png");
        assert_eq!(v[0].1.origin_m, [3.0, -0.3, 1.2]);
        assert_eq!(v[0].1.y_axis, [0.0, 0.0, -1.0]);
        // Any column order, extra columns, quoted names.
        let reordered = "y_axis_z,note,y_axis_y,y_axis_x,x_axis_z,x_axis_y,x_axis_x,origin_z_m,\
                         origin_y_m,origin_x_m,file\n-1,\"held, by hand\",0,0,0,1,0,1.2,-0.3,3,\
                         \"view 16, left.png\"\n";
        let r = parse(reordered).unwrap();
        assert_eq!(r[0].0, "view 16, left.png");
        assert_eq!(r[0].1, v[0].1);
        let e = parse("file,x\n").unwrap_err().to_string();
        assert!(e.contains("w.csv:1"), "{e}");
        let e = parse(&format!("{header}\na.png,1,2,3\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("w.csv:2"), "{e}");
        // Axes that are not orthonormal are refused.
        let e = parse(&format!("{header}\na.png,1,2,3,0,1,0,0,1,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("w.csv:2") && e.contains("orthogonal"), "{e}");
    }

    fn calibration(pose: Option<Pose>) -> Calibration {
        Calibration {
            intrinsics: Intrinsics::ueye(0.008),
            pose,
            rms_px: 0.1,
            per_view_rms_px: vec![0.1],
            extrinsics: Vec::new(),
            iterations: 3,
        }
    }

    #[test]
    fn camera_toml_round_trip_and_refusal_without_a_pose() {
        let dir = std::env::temp_dir().join(format!("catchbench-camtoml-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pose = Pose {
            position_m: [3.5, 0.1, 1.3],
            yaw_rad: 3.1,
            pitch_rad: 0.05,
            roll_rad: -0.01,
        };
        let with = dir.join("with.toml");
        std::fs::write(
            &with,
            camera_toml(&calibration(Some(pose)), "a\nb").unwrap(),
        )
        .unwrap();
        let cam = read_camera_toml(&with).unwrap();
        assert_eq!(cam.pose, pose);
        assert_eq!(cam.intrinsics, Intrinsics::ueye(0.008));

        let without = dir.join("without.toml");
        let text = camera_toml(&calibration(None), "c").unwrap();
        assert!(
            text.starts_with("# c\n") && text.contains(NO_POSE_NOTE),
            "{text}"
        );
        std::fs::write(&without, text).unwrap();
        let e = read_camera_toml(&without).unwrap_err().to_string();
        assert!(
            e.contains("without.toml") && e.contains("world pose is unknown"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
