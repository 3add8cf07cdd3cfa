//! Camera files: our `CAMERA.toml` (intrinsics and world pose; in pixels when the pixel
//! pitch is unknown), OpenCV's FileStorage YAML (`camera_matrix`,
//! `distortion_coefficients`, `image_width`, `image_height`, as `cv2.FileStorage` reads
//! and writes them) and ROS's `camera_info` YAML (`camera_calibration_parsers`' layout,
//! `plumb_bob`). Neither YAML holds a world pose or a pixel pitch: read as a scene's
//! `cameras.a.calibration`, those come from the scene's camera A.
//!
//! The YAML is parsed by saphyr-parser, whose events make the tree read here. What is
//! OpenCV's own: its `%YAML:1.0` first line, which is not YAML (read as a comment), and
//! its matrices, tagged `!!opencv-matrix` (rows, cols, dt, data) or `!!opencv-nd-matrix`
//! (sizes, dt, data), whose shape is checked against their data. Errors name the field and,
//! where the YAML has one, the line.

use std::fmt::Write as _;
use std::path::Path;

use catchbench_camera::lens::{EQUIDISTANT, PLUMB_BOB, RATIONAL_POLYNOMIAL};
use catchbench_camera::{
    Camera, Distortion, Fisheye, Intrinsics, LensIntrinsics, LensModel, Pose, Rational,
};
use catchbench_scene::CameraSpec;
use catchbench_vision::calib::Calibration;
use serde::{Deserialize, Serialize};

use crate::RecordedError;

mod yaml_tree;

use yaml_tree::{Node, Value, field, get, load, matrix, size, without_opencv_directive};

/// How a calibrated camera is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraFormat {
    /// Our `CAMERA.toml`: intrinsics and, when known, the world pose.
    Toml,
    /// OpenCV's FileStorage YAML.
    OpenCv,
    /// ROS's `camera_info` YAML.
    Ros,
}

impl CameraFormat {
    /// The format named by `--format` (`toml`, `opencv`, `ros`), or by the extension of
    /// `out` without it (`.yml`, `.yaml`: OpenCV; anything else: TOML).
    pub fn choose(flag: Option<&str>, out: &Path) -> Result<Self, String> {
        match flag {
            Some("toml") => Ok(Self::Toml),
            Some("opencv") => Ok(Self::OpenCv),
            Some("ros") => Ok(Self::Ros),
            Some(other) => Err(format!("`{other}`: expected toml, opencv or ros")),
            None if is_yaml(out) => Ok(Self::OpenCv),
            None => Ok(Self::Toml),
        }
    }
}

/// Whether `path` ends in `.yml` or `.yaml` (any case).
pub fn is_yaml(path: &Path) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| e == "yml" || e == "yaml")
}

/// A camera's intrinsics in pixels: all that projection needs, and all a YAML file or a
/// calibration without `--pixel-pitch-um` knows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PixelIntrinsics {
    /// Width, px.
    pub width_px: u32,
    /// Height, px.
    pub height_px: u32,
    /// Focal length, px (square pixels).
    pub focal_length_px: f64,
    /// Principal point, px (OpenCV's convention: pixel centres at integers).
    pub principal_point_px: [f64; 2],
    /// Lens distortion (OpenCV's k1, k2, p1, p2, k3).
    #[serde(default)]
    pub distortion: Distortion,
}

impl PixelIntrinsics {
    /// The pixel form of `k`.
    pub fn of(k: &Intrinsics) -> Self {
        Self {
            width_px: k.width_px,
            height_px: k.height_px,
            focal_length_px: k.focal_px(),
            principal_point_px: k.principal_point(),
            distortion: k.distortion,
        }
    }

    /// In metres on a sensor of pixel pitch `pixel_pitch_m`.
    pub fn with_pitch(&self, pixel_pitch_m: f64) -> Intrinsics {
        Intrinsics {
            width_px: self.width_px,
            height_px: self.height_px,
            pixel_pitch_m,
            focal_length_m: self.focal_length_px * pixel_pitch_m,
            principal_point_px: Some(self.principal_point_px),
            distortion: self.distortion,
        }
    }
}

/// Numbers in Rust's shortest round-trip form, always with a `.` or an exponent (so
/// that YAML and OpenCV read them as reals).
fn real(x: f64) -> String {
    format!("{x:?}")
}

fn reals(v: &[f64]) -> String {
    v.iter().map(|&x| real(x)).collect::<Vec<_>>().join(", ")
}

fn camera_matrix(k: &LensIntrinsics) -> [f64; 9] {
    let [cx, cy] = k.principal_point_px;
    [k.fx_px, 0.0, cx, 0.0, k.fy_px, cy, 0.0, 0.0, 1.0]
}

/// OpenCV's FileStorage YAML of `k`, with `comment` as `#` lines after the directive.
/// The pinhole models' coefficient count names them, as OpenCV's own files do (5: its
/// default, 8: rational, 12: with the thin prism); the fisheye's 4 would read as k1, k2,
/// p1, p2, so it is marked `distortion_model: equidistant`.
pub fn opencv_yaml(k: &LensIntrinsics, comment: &str) -> String {
    let mut s = String::from("%YAML:1.0\n");
    for l in comment.lines() {
        let _ = writeln!(s, "# {l}");
    }
    s += "---\n";
    let _ = writeln!(s, "image_width: {}", k.width_px);
    let _ = writeln!(s, "image_height: {}", k.height_px);
    let _ = writeln!(
        s,
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]",
        reals(&camera_matrix(k))
    );
    if let LensModel::Fisheye(_) = k.model {
        let _ = writeln!(s, "{DISTORTION_MODEL}: {EQUIDISTANT}");
    }
    let d = k.model.coefficients();
    let _ = writeln!(
        s,
        "distortion_coefficients: !!opencv-matrix\n   rows: {}\n   cols: 1\n   dt: d\n   data: [ {} ]",
        d.len(),
        reals(&d)
    );
    s
}

/// ROS's `camera_info` YAML of `k` (`plumb_bob`, `rational_polynomial` or
/// `equidistant`, identity rectification, projection `[K | 0]`), with `comment` as
/// leading `#` lines. The thin prism has no ROS name: refused.
pub fn ros_yaml(k: &LensIntrinsics, camera_name: &str, comment: &str) -> Result<String, String> {
    let model = k.model.ros_name().ok_or_else(|| {
        "ROS's camera_info has no distortion_model for the thin prism (s1..s4): write \
         OpenCV YAML (--format opencv)"
            .to_owned()
    })?;
    let mut s = String::new();
    for l in comment.lines() {
        let _ = writeln!(s, "# {l}");
    }
    let m = camera_matrix(k);
    let p = [
        m[0], m[1], m[2], 0.0, m[3], m[4], m[5], 0.0, m[6], m[7], m[8], 0.0,
    ];
    let d = k.model.coefficients();
    let _ = writeln!(s, "image_width: {}", k.width_px);
    let _ = writeln!(s, "image_height: {}", k.height_px);
    let _ = writeln!(s, "camera_name: {camera_name}");
    let _ = writeln!(
        s,
        "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{}]",
        reals(&m)
    );
    let _ = writeln!(s, "{DISTORTION_MODEL}: {model}");
    let _ = writeln!(
        s,
        "distortion_coefficients:\n  rows: 1\n  cols: {}\n  data: [{}]",
        d.len(),
        reals(&d)
    );
    let _ = writeln!(
        s,
        "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [{}]",
        reals(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    );
    let _ = writeln!(
        s,
        "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [{}]",
        reals(&p)
    );
    Ok(s)
}

/// The field that names the lens model (ROS's; optional in OpenCV's files).
const DISTORTION_MODEL: &str = "distortion_model";

/// The numbers of an OpenCV or ROS camera YAML as the file gives them.
#[derive(Clone, Debug, PartialEq)]
struct CameraYaml {
    /// `image_width` and `image_height`, px, when given (OpenCV's aruco sample gives
    /// neither).
    image_size_px: Option<(u32, u32)>,
    /// `camera_matrix`, row by row: [fx s cx; 0 fy cy; 0 0 1].
    camera_matrix: [f64; 9],
    /// `distortion_model` and its line, when given (ROS's files always give it).
    distortion_model: Option<(String, usize)>,
    /// `distortion_coefficients` in OpenCV's order, and the line of the field.
    distortion: Vec<f64>,
    /// The line of `distortion_coefficients`.
    distortion_line: usize,
}

/// Reads the fields of an OpenCV FileStorage or ROS `camera_info` YAML; what the camera
/// model can hold is [`parse_camera_yaml`]'s to check.
fn read_camera_yaml(text: &str) -> Result<CameraYaml, String> {
    let text = without_opencv_directive(text);
    let root = load(&text)?;
    let Value::Map(m) = &root.value else {
        return Err(format!(
            "line {}: not a mapping of fields (image_width, camera_matrix, ...)",
            root.line
        ));
    };
    let image_size_px = match (get(m, "image_width"), get(m, "image_height")) {
        (None, None) => None,
        _ => {
            let px = |key| field(m, key).and_then(|n| size(n, key));
            Some((px("image_width")?, px("image_height")?))
        }
    };
    let distortion_model = match get(m, DISTORTION_MODEL) {
        None => None,
        Some(Node {
            value: Value::Scalar(name),
            line,
            ..
        }) => Some((name.to_string(), *line)),
        Some(n) => {
            return Err(format!(
                "line {}: `{DISTORTION_MODEL}` is not a name",
                n.line
            ));
        }
    };
    let k = matrix(m, "camera_matrix")?;
    let camera_matrix = <[f64; 9]>::try_from(k.as_slice())
        .map_err(|_| format!("`camera_matrix` holds {} values, not 3 x 3", k.len()))?;
    Ok(CameraYaml {
        image_size_px,
        camera_matrix,
        distortion_model,
        distortion: matrix(m, "distortion_coefficients")?,
        distortion_line: field(m, "distortion_coefficients")?.line,
    })
}

/// The lens model of `distortion_model` (or, without it, of the coefficient count, as
/// OpenCV's `calibrateCamera` writes them: 4 or 5, 8, 12, 14 with a zero tilt).
fn lens_model(file: &CameraYaml) -> Result<LensModel, String> {
    let d = &file.distortion;
    let n = d.len();
    let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
    let opencv = || {
        LensModel::OpenCv(Distortion {
            k1: at(0),
            k2: at(1),
            p1: at(2),
            p2: at(3),
            k3: at(4),
        })
    };
    let mismatch = |name: &str, line: usize, wants: &str| {
        format!(
            "line {}: `distortion_coefficients` holds {n} values, but `{DISTORTION_MODEL}` \
             (line {line}) is `{name}`, which has {wants}",
            file.distortion_line
        )
    };
    match &file.distortion_model {
        Some((name, line)) => match name.as_str() {
            PLUMB_BOB if n == 5 => Ok(opencv()),
            PLUMB_BOB => Err(mismatch(name, *line, "5 (k1, k2, p1, p2, k3)")),
            RATIONAL_POLYNOMIAL if n == 8 => {
                Ok(LensModel::Rational(Rational::from_coefficients(d)))
            }
            RATIONAL_POLYNOMIAL => Err(mismatch(name, *line, "8 (k1, k2, p1, p2, k3, k4, k5, k6)")),
            EQUIDISTANT if n == 4 => Ok(LensModel::Fisheye(Fisheye {
                k1: at(0),
                k2: at(1),
                k3: at(2),
                k4: at(3),
            })),
            EQUIDISTANT => Err(mismatch(name, *line, "4 (k1, k2, k3, k4)")),
            other => Err(format!(
                "line {line}: `{DISTORTION_MODEL}` is `{other}`: the models read are \
                 {PLUMB_BOB}, {RATIONAL_POLYNOMIAL} and {EQUIDISTANT}"
            )),
        },
        None => match n {
            4 | 5 => Ok(opencv()),
            8 | 12 => Ok(LensModel::Rational(Rational::from_coefficients(d))),
            14 if at(12) == 0.0 && at(13) == 0.0 => {
                Ok(LensModel::Rational(Rational::from_coefficients(&d[..12])))
            }
            _ => Err(format!(
                "line {}: `distortion_coefficients` holds {n} values: OpenCV's models have \
                 4 or 5 (k1, k2, p1, p2[, k3]), 8 (rational), 12 (with the thin prism) or 14 \
                 (with a tilt, which must be zero); a fisheye file gives \
                 `{DISTORTION_MODEL}: {EQUIDISTANT}` and 4",
                file.distortion_line
            )),
        },
    }
}

/// The intrinsics in an OpenCV FileStorage or ROS `camera_info` YAML, with any lens
/// model. Errors name the field, and the line where the YAML has one.
pub fn parse_camera_yaml(text: &str) -> Result<LensIntrinsics, String> {
    let file = read_camera_yaml(text)?;
    let Some((w, h)) = file.image_size_px else {
        return Err(
            "no `image_width` and `image_height`: the camera matrix is of an image \
                    size the file does not give (add both fields)"
                .to_owned(),
        );
    };
    let [fx, skew, cx, z0, fy, cy, z1, z2, one] = file.camera_matrix;
    if (z0, z1, z2, one) != (0.0, 0.0, 0.0, 1.0) {
        return Err("`camera_matrix` is not of the form [fx s cx; 0 fy cy; 0 0 1]".to_owned());
    }
    if !(fx > 0.0 && fy > 0.0) {
        return Err(format!("`camera_matrix`: fx = {fx}, fy = {fy} must be > 0"));
    }
    if skew.abs() > 1e-9 * fx {
        return Err(format!(
            "`camera_matrix` has skew {skew}: the camera model has none"
        ));
    }
    let (wf, hf) = (f64::from(w), f64::from(h));
    if !((-0.5..=wf - 0.5).contains(&cx) && (-0.5..=hf - 0.5).contains(&cy)) {
        return Err(format!(
            "`camera_matrix`: the principal point ({cx}, {cy}) px lies outside the {w}x{h} px \
             image of `image_width` and `image_height`"
        ));
    }
    Ok(LensIntrinsics {
        width_px: w,
        height_px: h,
        fx_px: fx,
        fy_px: fy,
        principal_point_px: [cx, cy],
        model: lens_model(&file)?,
    })
}

/// The `CAMERA.toml` layout without a pixel pitch: intrinsics in pixels, and the pose
/// when known.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PixelCamera {
    pub intrinsics: PixelIntrinsics,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<Pose>,
}

fn bad(path: &Path, reason: impl Into<String>) -> RecordedError {
    RecordedError::Input {
        what: path.display().to_string(),
        reason: reason.into(),
    }
}

/// Reads a camera file for camera A of a scene: a `CAMERA.toml` with its world pose
/// (metric, or in pixels with the scene's pixel pitch), or an OpenCV / ROS YAML
/// (`.yml`, `.yaml`), whose intrinsics are taken with the scene's camera A pose and
/// pixel pitch. The file's image size must be camera A's.
pub fn read_camera_file(path: &Path, spec: &CameraSpec) -> Result<Camera, RecordedError> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(path, e.to_string()))?;
    let pitch = spec.intrinsics.pixel_pitch_m;
    let cam = if is_yaml(path) {
        let k = parse_camera_yaml(&text).map_err(|e| bad(path, e))?;
        let intrinsics = k.to_intrinsics(pitch).map_err(|e| {
            let field = match k.model {
                LensModel::OpenCv(_) => "camera_matrix",
                _ => DISTORTION_MODEL,
            };
            bad(path, format!("`{field}`: {e}"))
        })?;
        Camera {
            intrinsics,
            pose: spec.pose,
        }
    } else if let Ok(pc) = toml::from_str::<PixelCamera>(&text) {
        let pose = pc.pose.ok_or_else(|| bad(path, NO_POSE_REASON))?;
        Camera {
            intrinsics: pc.intrinsics.with_pitch(pitch),
            pose,
        }
    } else {
        read_camera_toml(path)?
    };
    let (k, a) = (&cam.intrinsics, &spec.intrinsics);
    if (k.width_px, k.height_px) != (a.width_px, a.height_px) {
        return Err(bad(
            path,
            format!(
                "a {}x{} px camera, but the scene's camera A is {}x{} px",
                k.width_px, k.height_px, a.width_px, a.height_px
            ),
        ));
    }
    Ok(cam)
}

/// The text of a calibrated camera in `format`, with `header` as comment lines. YAML
/// holds the intrinsics in pixels only (no pose, no pixel pitch); a `CAMERA.toml` holds
/// the pose when known and is in pixels when the pixel pitch is unknown.
pub fn camera_file_text(
    cal: &Calibration,
    pixel_pitch_known: bool,
    format: CameraFormat,
    header: &str,
) -> Result<String, RecordedError> {
    let lens = &cal.lens;
    match format {
        CameraFormat::OpenCv => Ok(opencv_yaml(lens, header)),
        CameraFormat::Ros => ros_yaml(lens, "camera_a", header).map_err(|e| RecordedError::Input {
            what: "--format".to_owned(),
            reason: e,
        }),
        CameraFormat::Toml if pixel_pitch_known => camera_toml(cal, header),
        CameraFormat::Toml => {
            let px = PixelIntrinsics::of(&toml_intrinsics(cal)?);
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
            .map_err(|e| RecordedError::Calibration(format!("cannot write TOML: {e}")))?;
            Ok(text)
        }
    }
}

/// Why a camera file without a world pose cannot serve the loop or `track`.
pub const NO_POSE_REASON: &str = "the camera's world pose is unknown (calibrated without \
     a view of the board at a known world pose): recalibrate with `catchbench calibrate SCENE \
     --images ... --world-views CSV`, or write it as OpenCV/ROS YAML, whose pose the scene gives";

/// Marks a `CAMERA.toml` that holds intrinsics only.
const NO_POSE_NOTE: &str = "# pose: unknown (no view of the board at a known world pose)";

/// The text of a `CAMERA.toml`: `header` as comment lines, then the camera; without a
/// world pose, the intrinsics only, marked as such ([`read_camera_toml`] refuses it).
pub fn camera_toml(cal: &Calibration, header: &str) -> Result<String, RecordedError> {
    let mut text: String = header.lines().map(|l| format!("# {l}\n")).collect();
    let ser = |e: toml::ser::Error| RecordedError::Calibration(format!("cannot write TOML: {e}"));
    let intrinsics = toml_intrinsics(cal)?;
    match cal.pose {
        Some(pose) => text += &toml::to_string_pretty(&Camera { intrinsics, pose }).map_err(ser)?,
        None => {
            #[derive(Serialize)]
            struct IntrinsicsOnly<'a> {
                intrinsics: &'a Intrinsics,
            }
            text += NO_POSE_NOTE;
            text += "\n";
            text += &toml::to_string_pretty(&IntrinsicsOnly {
                intrinsics: &intrinsics,
            })
            .map_err(ser)?;
        }
    }
    Ok(text)
}

/// The intrinsics a `CAMERA.toml` holds (the renderer's model: OpenCV's default with
/// one focal length): a calibration of another model, or with fx and fy apart, is
/// refused (written as is, it would be another camera), naming `--out`.
fn toml_intrinsics(cal: &Calibration) -> Result<Intrinsics, RecordedError> {
    let refuse = |why: String| RecordedError::Input {
        what: "--out".to_owned(),
        reason: format!(
            "{why}: a CAMERA.toml holds OpenCV's default model with fx = fy; write OpenCV \
             or ROS YAML (--format opencv, ros), or calibrate with --model opencv or k1k2 \
             and --fix-aspect"
        ),
    };
    let k = &cal.lens;
    if k.fx_px != k.fy_px {
        return Err(refuse(format!(
            "fx = {} px and fy = {} px",
            k.fx_px, k.fy_px
        )));
    }
    cal.intrinsics().map_err(|e| refuse(e.to_string()))
}

/// Reads a `CAMERA.toml` (intrinsics and world pose). One written without a world pose
/// is refused with an error saying so: the loop and `track` need the pose.
pub fn read_camera_toml(path: &Path) -> Result<Camera, RecordedError> {
    let bad = |reason: String| RecordedError::Input {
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

#[cfg(test)]
mod tests {
    //! The reader against hand-written files in both layouts and against OpenCV's own
    //! files in `tests/camera-files/` (see its README); the files OpenCV wrote for the
    //! sample photographs are read in `tests/calibration_photos.rs`.
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn k() -> LensIntrinsics {
        LensIntrinsics {
            width_px: 640,
            height_px: 480,
            fx_px: 537.669_090_563_140_1,
            fy_px: 537.669_090_563_140_1,
            principal_point_px: [340.262_536_769_794_9, 236.672_475_474_411_07],
            model: LensModel::OpenCv(Distortion {
                k1: -0.276_407_007_077_047,
                k2: 0.049_450_720_894_318_92,
                p1: 0.002_218_390_228_738_652,
                p2: -0.000_566_643_686_859_208_5,
                k3: 1e-20,
            }),
        }
    }

    /// One camera per lens model, fx and fy apart.
    fn every_model() -> Vec<LensIntrinsics> {
        let base = LensIntrinsics {
            fy_px: 540.125_5,
            ..k()
        };
        let c = [
            0.35, -0.12, 8e-4, -3e-4, 0.02, 0.62, -0.08, 0.03, 2e-3, -1e-3, 1.5e-3, 5e-4,
        ];
        vec![
            k(),
            base,
            LensIntrinsics {
                model: LensModel::Rational(Rational::from_coefficients(&c[..8])),
                ..base
            },
            LensIntrinsics {
                model: LensModel::Rational(Rational::from_coefficients(&c)),
                ..base
            },
            LensIntrinsics {
                model: LensModel::Fisheye(Fisheye {
                    k1: -0.013,
                    k2: 0.0021,
                    k3: -0.0004,
                    k4: 3e-5,
                }),
                ..base
            },
        ]
    }

    /// Every model, in both layouts, reads back to the bit (ROS has no thin prism: the
    /// writer refuses it).
    #[test]
    fn both_layouts_round_trip_every_model_exactly() {
        for k in every_model() {
            assert_eq!(parse_camera_yaml(&opencv_yaml(&k, "a\nb")).unwrap(), k);
            match ros_yaml(&k, "cam_a", "c") {
                Ok(text) => assert_eq!(parse_camera_yaml(&text).unwrap(), k, "{text}"),
                Err(e) => {
                    assert_eq!(k.model_name(), "thin_prism");
                    assert!(
                        e.contains("thin prism") && e.contains("--format opencv"),
                        "{e}"
                    );
                }
            }
        }
        let fish = opencv_yaml(&every_model()[4], "");
        assert!(fish.contains("distortion_model: equidistant\n"), "{fish}");
    }

    #[test]
    fn block_sequences_wrapped_flow_and_comments() {
        let text = "%YAML 1.2\n---\nimage_width: 4 # px\nimage_height: \"3\"\n\
                    camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   \
                    data: [ 2., 0., 1.5,\n       0., 2.01, 1., 0., 0., 1. ]\n\
                    distortion_coefficients:\n  data:\n    - 0.1\n    - 0\n    - 0\n    - 0\n";
        let k = parse_camera_yaml(text).unwrap();
        assert_eq!((k.width_px, k.height_px), (4, 3));
        assert_eq!((k.fx_px, k.fy_px), (2.0, 2.01));
        assert_eq!(k.principal_point_px, [1.5, 1.0]);
        assert_eq!(
            k.model,
            LensModel::OpenCv(Distortion {
                k1: 0.1,
                ..Distortion::default()
            })
        );
    }

    #[test]
    fn what_the_model_cannot_hold_is_refused() {
        let base = opencv_yaml(&k(), "");
        let e = parse_camera_yaml(&base.replace("0.0, 340", "3.0, 340")).unwrap_err();
        assert!(e.contains("skew"), "{e}");
        let e = parse_camera_yaml(&base.replace("rows: 5", "rows: 4")).unwrap_err();
        assert!(e.contains("4 x 1"), "{e}");
        // An image smaller than the principal point.
        let small = base.replace("image_width: 640", "image_width: 320");
        let e = parse_camera_yaml(&small).unwrap_err();
        assert!(
            e.contains("`camera_matrix`") && e.contains("outside the 320x480 px image"),
            "{e}"
        );
        let e = parse_camera_yaml("image_width: 640\nimage_height: 480\n").unwrap_err();
        assert!(e.contains("camera_matrix"), "{e}");
        let e = parse_camera_yaml("image_width: 640\n  x: 1\n").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let e = parse_camera_yaml("a: [1, 2\n").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
    }

    /// Coefficients that do not match `distortion_model` (a fisheye with five, a
    /// plumb_bob with four in ROS's layout, an unknown model, a count no OpenCV model
    /// has) are refused, naming the field and its line.
    #[test]
    fn coefficients_that_do_not_match_the_model_are_refused() {
        let ros = ros_yaml(&k(), "x", "").unwrap();
        let e = parse_camera_yaml(&ros.replace("plumb_bob", "equidistant")).unwrap_err();
        assert!(
            e.contains("line 10: `distortion_coefficients` holds 5 values")
                && e.contains("(line 8) is `equidistant`, which has 4 (k1, k2, k3, k4)"),
            "{e}"
        );
        let four = ros.replace("cols: 5", "cols: 4").replace(", 1e-20]", "]");
        let e = parse_camera_yaml(&four).unwrap_err();
        assert!(
            e.contains("holds 4 values") && e.contains("`plumb_bob`"),
            "{e}"
        );
        let e = parse_camera_yaml(&ros.replace("plumb_bob", "rational_polynomial")).unwrap_err();
        assert!(e.contains("which has 8"), "{e}");
        let e = parse_camera_yaml(&ros.replace("plumb_bob", "fov")).unwrap_err();
        assert!(e.contains("line 8") && e.contains("`fov`"), "{e}");
        let six = opencv_yaml(&k(), "")
            .replace("rows: 5", "rows: 6")
            .replace(", 1e-20 ]", ", 1e-20, 0.0 ]");
        let e = parse_camera_yaml(&six).unwrap_err();
        assert!(e.contains("line 10") && e.contains("holds 6 values"), "{e}");
        let fish = opencv_yaml(&every_model()[4], "");
        let five = fish
            .replace("rows: 4", "rows: 5")
            .replace(", 3e-5 ]", ", 3e-5, 0.0 ]");
        let e = parse_camera_yaml(&five).unwrap_err();
        assert!(
            e.contains("holds 5 values") && e.contains("`equidistant`"),
            "{e}"
        );
    }

    /// A scene's `cameras.a.calibration` naming OpenCV or ROS YAML: the file's
    /// intrinsics, with the pose and pixel pitch of the scene's camera A; a file of
    /// another image size is refused, naming it.
    #[test]
    fn yaml_as_the_scenes_camera_takes_the_pose_from_the_scene() {
        let scene = catchbench_scene::load_scene(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml"),
            &[],
        )
        .unwrap();
        let a = &scene.cameras.a;
        let mut px = LensIntrinsics::of(&a.intrinsics);
        px.fx_px += 3.25;
        px.fy_px = px.fx_px;
        px.model = LensModel::OpenCv(Distortion {
            k1: -0.2,
            ..a.intrinsics.distortion
        });
        let dir =
            std::env::temp_dir().join(format!("catchbench-camera-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, text) in [
            ("cam.yml", opencv_yaml(&px, "test")),
            ("cam.yaml", ros_yaml(&px, "camera_a", "test").unwrap()),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            let cam = read_camera_file(&p, a).unwrap();
            assert_eq!(cam.pose, a.pose, "{name}");
            assert_eq!(cam.intrinsics.pixel_pitch_m, a.intrinsics.pixel_pitch_m);
            let got = LensIntrinsics::of(&cam.intrinsics);
            // f px -> f m = f px * pitch -> f px again: equal to rounding.
            assert!((got.fx_px - px.fx_px).abs() < 1e-9, "{name}");
            let exact = LensIntrinsics {
                fx_px: px.fx_px,
                fy_px: px.fy_px,
                ..got
            };
            assert_eq!(exact, px, "{name}");
        }
        // What the renderer and the predictor cannot use yet is refused, naming the file
        // and the field: another model, fx and fy apart.
        for (name, lens, field) in [
            (
                "fish.yml",
                LensIntrinsics {
                    model: LensModel::Fisheye(Fisheye::default()),
                    ..px
                },
                "`distortion_model`",
            ),
            (
                "aspect.yml",
                LensIntrinsics {
                    fy_px: px.fx_px * 1.02,
                    ..px
                },
                "`camera_matrix`",
            ),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, opencv_yaml(&lens, "")).unwrap();
            let e = read_camera_file(&p, a).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains(field), "{e}");
        }
        px.width_px = 640;
        let p = dir.join("small.yml");
        std::fs::write(&p, opencv_yaml(&px, "")).unwrap();
        let e = read_camera_file(&p, a).unwrap_err().to_string();
        assert!(e.contains("small.yml") && e.contains("640x480"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn camera_file(name: &str) -> (std::path::PathBuf, String) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/camera-files")
            .join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        (path, text)
    }

    /// OpenCV's `samples/data/left_intrinsics.yml`, what its calibration sample writes:
    /// `%YAML:1.0`, and fields the reader passes over (`nframes`, a 13 x 1 `dt: f` matrix,
    /// the 13 x 6 extrinsics).
    #[test]
    #[allow(clippy::excessive_precision)] // the digits as the file writes them
    fn opencv_sample_left_intrinsics_reads_to_its_numbers() {
        let text = camera_file("left_intrinsics.yml").1;
        let (fx, cx, cy) = (
            5.3591573396163199e+02,
            3.4228315473308373e+02,
            2.3557082909788173e+02,
        );
        let d = [
            -2.6637260909660682e-01,
            -3.8588898922304653e-02,
            1.7831947042852964e-03,
            -2.8122100441115472e-04,
            2.3839153080878486e-01,
        ];
        assert_eq!(
            read_camera_yaml(&text).unwrap(),
            CameraYaml {
                image_size_px: Some((640, 480)),
                camera_matrix: [fx, 0.0, cx, 0.0, fx, cy, 0.0, 0.0, 1.0],
                distortion_model: None,
                distortion: d.to_vec(),
                distortion_line: 17,
            }
        );
        let k = parse_camera_yaml(&text).unwrap();
        assert_eq!((k.width_px, k.height_px), (640, 480));
        assert_eq!((k.fx_px, k.fy_px), (fx, fx));
        assert_eq!(k.principal_point_px, [cx, cy]);
        assert_eq!(k.model.coefficients(), d);
    }

    /// OpenCV's aruco `tutorial_camera_params.yml`: `%YAML:1.0` with no `---` after it, a
    /// `0` written as an integer, and no image size, which the camera model needs: its
    /// numbers read, and as a camera it is refused, naming the file and the fields.
    #[test]
    fn opencv_aruco_sample_without_an_image_size_is_refused_by_name() {
        let (path, text) = camera_file("tutorial_camera_params.yml");
        assert_eq!(
            read_camera_yaml(&text).unwrap(),
            CameraYaml {
                image_size_px: None,
                camera_matrix: [628.158, 0.0, 324.099, 0.0, 628.156, 260.908, 0.0, 0.0, 1.0],
                distortion_model: None,
                distortion: vec![0.0995485, -0.206384, 0.00754589, 0.00336531, 0.0],
                distortion_line: 9,
            }
        );
        let e = parse_camera_yaml(&text).unwrap_err();
        assert!(e.contains("`image_width` and `image_height`"), "{e}");
        let scene = catchbench_scene::load_scene(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml"),
            &[],
        )
        .unwrap();
        let e = read_camera_file(&path, &scene.cameras.a)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("tutorial_camera_params.yml") && e.contains("`image_width`"),
            "{e}"
        );
    }

    /// `opencv5_camera.yml` is what OpenCV 5.1.0's `cv2.FileStorage` writes (`%YAML 1.2`,
    /// reals such as `1000.`, a 1-D array as `!!opencv-nd-matrix` with `sizes`), made in a
    /// venv with `pip install opencv-python-headless==5.1.0.95 numpy` by
    ///
    /// ```python
    /// import cv2, numpy as np
    /// fs = cv2.FileStorage("opencv5_camera.yml", cv2.FILE_STORAGE_WRITE)
    /// fs.write("calibration_time", "Sat 01 Aug 2026 12:00:00 CEST")
    /// fs.write("image_width", 1280)
    /// fs.write("image_height", 720)
    /// fs.write("camera_matrix", np.array([[1000.0, 0.0, 639.5], [0.0, 1000.0, 359.5], [0.0, 0.0, 1.0]]))
    /// fs.write("distortion_coefficients", np.array([-0.25, 0.125, 0.001, -0.0005, 0.0]))
    /// fs.write("avg_reprojection_error", 0.25)
    /// fs.write("per_view_reprojection_errors", np.array([0.25, 0.5], dtype=np.float32))
    /// fs.release()
    /// ```
    #[test]
    fn a_file_opencv_5_writes_reads_to_its_numbers() {
        let text = camera_file("opencv5_camera.yml").1;
        let d = [-0.25, 0.125, 0.001, -0.0005, 0.0];
        assert_eq!(
            read_camera_yaml(&text).unwrap(),
            CameraYaml {
                image_size_px: Some((1280, 720)),
                camera_matrix: [1000.0, 0.0, 639.5, 0.0, 1000.0, 359.5, 0.0, 0.0, 1.0],
                distortion_model: None,
                distortion: d.to_vec(),
                distortion_line: 11,
            }
        );
        let k = parse_camera_yaml(&text).unwrap();
        assert_eq!((k.width_px, k.height_px), (1280, 720));
        assert_eq!((k.fx_px, k.fy_px), (1000.0, 1000.0));
        assert_eq!(k.principal_point_px, [639.5, 359.5]);
        assert_eq!(k.model.coefficients(), d);
        // The shape OpenCV gives is checked against the data.
        let e = parse_camera_yaml(&text.replace("sizes: [ 5 ]", "sizes: [ 4 ]")).unwrap_err();
        assert!(
            e.contains("line 11")
                && e.contains("`distortion_coefficients` is 4 but its data holds 5"),
            "{e}"
        );
    }

    /// What YAML allows but a camera file has no use for is refused with the line: a key
    /// given twice, an alias, a tag other than OpenCV's matrices, nesting without end.
    #[test]
    fn yaml_a_camera_file_does_not_use_is_refused_with_the_line() {
        let text = opencv_yaml(&k(), "");
        let twice = text.replace("image_height: 480", "image_width: 480");
        let e = parse_camera_yaml(&twice).unwrap_err();
        assert!(
            e.contains("line 4") && e.contains("`image_width` is given twice"),
            "{e}"
        );
        let alias = text.replace("image_width: 640", "image_width: &w 640\nw: *w");
        let e = parse_camera_yaml(&alias).unwrap_err();
        assert!(e.contains("line 4") && e.contains("alias"), "{e}");
        let sparse = text.replace(
            "!!opencv-matrix\n   rows: 5",
            "!!opencv-sparse-matrix\n   rows: 5",
        );
        let e = parse_camera_yaml(&sparse).unwrap_err();
        assert!(e.contains("`opencv-sparse-matrix`"), "{e}");
        // Deep nesting: the parser's own limit on flow collections, ours on the rest.
        let e = parse_camera_yaml(&format!("a: {}", "[".repeat(100_000))).unwrap_err();
        assert!(e.contains("line 1") && e.contains("recursion limit"), "{e}");
        let block: String = (0..1000)
            .map(|i| format!("{}k:\n", " ".repeat(i)))
            .collect();
        let e = parse_camera_yaml(&block).unwrap_err();
        assert!(e.contains("line 18: nested deeper than 16 levels"), "{e}");
        let e = parse_camera_yaml("").unwrap_err();
        assert!(e.contains("no YAML"), "{e}");
    }

    #[test]
    fn format_by_flag_or_extension() {
        let c = |f: Option<&str>, p: &str| CameraFormat::choose(f, Path::new(p));
        assert_eq!(c(None, "cam.yml"), Ok(CameraFormat::OpenCv));
        assert_eq!(c(None, "cam.YAML"), Ok(CameraFormat::OpenCv));
        assert_eq!(c(Some("ros"), "cam.yaml"), Ok(CameraFormat::Ros));
        assert_eq!(c(None, "cam.toml"), Ok(CameraFormat::Toml));
        assert!(c(Some("json"), "cam.toml").is_err());
    }

    fn calibration(pose: Option<Pose>) -> Calibration {
        let k = Intrinsics::ueye(0.008);
        Calibration {
            lens: LensIntrinsics::of(&k),
            pixel_pitch_m: k.pixel_pitch_m,
            sd: catchbench_vision::calib::IntrinsicsSd {
                fx_px: 0.1,
                fy_px: 0.1,
                principal_point_px: [0.1, 0.1],
                coefficients: vec![0.0; 5],
            },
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
        let k = Intrinsics::ueye(0.008);
        assert_eq!(
            cam.intrinsics,
            Intrinsics {
                principal_point_px: Some(k.principal_point()),
                ..k
            }
        );
        // A model CAMERA.toml cannot hold is refused, naming --out.
        let mut fish = calibration(Some(pose));
        fish.lens.model = LensModel::Fisheye(Fisheye::default());
        let e = camera_toml(&fish, "").unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("equidistant"), "{e}");
        fish.lens.model = LensModel::default();
        fish.lens.fy_px += 0.5;
        let e = camera_toml(&fish, "").unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("fy = "), "{e}");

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
