//! Camera calibration from a user's images of a checkerboard (Section IV-A's procedure,
//! our own solver in `catchbench_vision::calib`), and the one corner finder and solver
//! that the bench's calibration from rendered views uses too ([`detect_view`],
//! [`solve`]).
//!
//! The world pose is anchored by the views listed in a world-views CSV (the board at a
//! measured world pose); without any, only the intrinsics and distortion are known, and
//! the written `CAMERA.toml` says so.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use catchbench_camera::{Camera, LensIntrinsics, Pose};
use catchbench_scene::Scene;
use catchbench_vision::calib::{
    self, Board, BoardPose, CalibError, Calibration, CornerParams, LensKind, RefineOptions,
    SensorGeometry, View, WorldBoard,
};
use nalgebra::Vector3;
use serde::Serialize;

use crate::RecordedError;
use crate::track::{is_image, read_grey_image};
use crate::user_csv::UserCsv;

/// Squares of the board (cols + rows odd, so that a 180 degree turn is visible: its world
/// views anchor the pose).
pub const BOARD_SQUARES: (u32, u32) = (10, 7);
/// Side of a square, m.
pub const BOARD_SQUARE_M: f64 = 0.06;

fn angle_diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d).to_degrees()
}

/// How far a calibrated camera lies from a reference camera (the ground truth for rendered
/// views, the scene's nominal camera A otherwise).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CameraDifference {
    /// Focal length, calibrated − reference, px (the mean of fx and fy).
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
    pub fn between(est: &LensIntrinsics, pose: Option<&Pose>, reference: &Camera) -> Self {
        let k = &reference.intrinsics;
        let (pp, pp_t) = (est.principal_point_px, k.principal_point());
        let r = &reference.pose;
        Self {
            focal_error_px: 0.5 * (est.fx_px + est.fy_px) - k.focal_px(),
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
/// pose too, from the `world` boards) of the lens model and parameters `fit` names: the
/// one solver call of both paths (the rendered one fits `RefineOptions::default()`).
pub fn solve(
    views: &[View],
    board: &Board,
    sensor: &SensorGeometry,
    world: &[WorldBoard],
    fit: &RefineOptions,
) -> Result<Calibration, RecordedError> {
    calib::calibrate(views, board, sensor, world, fit)
        .map_err(|e| RecordedError::Calibration(e.to_string()))
}

/// The lens models `calibrate --model` fits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FitModel {
    /// OpenCV's default: k1, k2, p1, p2, k3, fx and fy apart.
    #[default]
    OpenCv,
    /// The rational model: k1..k6, p1, p2.
    Rational,
    /// Kannala–Brandt: k1..k4.
    Fisheye,
    /// OpenCV's default model restricted to k1 and k2 (p1 = p2 = k3 = 0).
    K1k2,
}

/// OpenCV's fixing flags, as `calibrate` takes them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FitFlags {
    /// `--fix-k3`: k3 held at zero (`CALIB_FIX_K3`).
    pub fix_k3: bool,
    /// `--fix-aspect`: fx = fy (`CALIB_FIX_ASPECT_RATIO` from a ratio of 1).
    pub fix_aspect: bool,
    /// `--zero-tangent`: p1 = p2 = 0 (`CALIB_ZERO_TANGENT_DIST`).
    pub zero_tangent: bool,
}

impl FitModel {
    /// What the solver fits for this model under `flags` (OpenCV's meaning of each);
    /// a flag the model has nothing for is refused, naming it.
    pub fn options(self, flags: FitFlags) -> Result<RefineOptions, RecordedError> {
        let model = match self {
            Self::OpenCv | Self::K1k2 => LensKind::OpenCv,
            Self::Rational => LensKind::Rational,
            Self::Fisheye => LensKind::Fisheye,
        };
        if model == LensKind::Fisheye && flags.zero_tangent {
            return Err(RecordedError::Input {
                what: "--zero-tangent".to_owned(),
                reason: "the fisheye model has no tangential terms".to_owned(),
            });
        }
        let full = self != Self::K1k2;
        Ok(RefineOptions {
            model,
            fit_tangential: full && !flags.zero_tangent,
            fit_k3: full && !flags.fix_k3,
            fix_aspect: flags.fix_aspect,
            ..RefineOptions::default()
        })
    }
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
    pub fn board(&self) -> Result<Board, RecordedError> {
        Board::new(self.inner_cols + 1, self.inner_rows + 1, self.square_m).map_err(|e| {
            RecordedError::Input {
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
pub fn image_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, RecordedError> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|e| RecordedError::Input {
                what: p.display().to_string(),
                reason: e.to_string(),
            })?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && is_image(f))
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(RecordedError::Input {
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
pub fn read_world_views(path: &Path) -> Result<Vec<(String, BoardPose)>, RecordedError> {
    world_views_of(&UserCsv::read(path, &WORLD_VIEWS_COLUMNS)?)
}

fn world_views_of(table: &UserCsv) -> Result<Vec<(String, BoardPose)>, RecordedError> {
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
) -> Result<Vec<(String, BoardPose)>, RecordedError> {
    let bad = |reason: String| RecordedError::Input {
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
        let img = match read_grey_image(f) {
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
pub fn detect_corners_in(path: &Path, board: &BoardSpec) -> Result<Vec<[f64; 2]>, RecordedError> {
    let b = board.board()?;
    let img = read_grey_image(path).map_err(|reason| RecordedError::Input {
        what: path.display().to_string(),
        reason,
    })?;
    detect_view(&img.pixels, img.width, img.height, &b)
        .map(|v| v.image_points_px)
        .map_err(|e| RecordedError::Calibration(format!("{}: {e}", path.display())))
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
    fit: &RefineOptions,
) -> Result<ImageCalibration, RecordedError> {
    let b = board.board()?;
    if let Some(p) = pixel_pitch_m
        && !(p.is_finite() && p > 0.0)
    {
        return Err(RecordedError::Input {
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
        return Err(RecordedError::Input {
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
            return Err(RecordedError::Input {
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
    let cal = solve(&found.views, &b, &sensor, &world, fit)?;
    let a = scene.cameras.a.camera();
    let vs_scene = ((w, h) == (a.intrinsics.width_px, a.intrinsics.height_px))
        .then(|| CameraDifference::between(&cal.lens, cal.pose.as_ref(), &a));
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

    /// `--model` and OpenCV's flags: what each fits (the figures against OpenCV under
    /// the same flags are in tests/lens_models.rs); a flag the model lacks is refused.
    #[test]
    fn models_and_flags() {
        let opts = |m: FitModel, f: FitFlags| m.options(f).unwrap();
        let d = opts(FitModel::OpenCv, FitFlags::default());
        assert!(d.fit_tangential && d.fit_k3 && !d.fix_aspect && d.model == LensKind::OpenCv);
        let k = opts(FitModel::K1k2, FitFlags::default());
        assert!(!k.fit_tangential && !k.fit_k3);
        let f = FitFlags {
            fix_k3: true,
            fix_aspect: true,
            zero_tangent: true,
        };
        let r = opts(FitModel::Rational, f);
        assert!(!r.fit_tangential && !r.fit_k3 && r.fix_aspect && r.model == LensKind::Rational);
        let e = FitModel::Fisheye.options(f).unwrap_err().to_string();
        assert!(e.contains("--zero-tangent"), "{e}");
        // The rendered procedure's fit is k1k2 with fx = fy.
        let rendered = opts(
            FitModel::K1k2,
            FitFlags {
                fix_aspect: true,
                ..FitFlags::default()
            },
        );
        assert_eq!(rendered, RefineOptions::default());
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
}
