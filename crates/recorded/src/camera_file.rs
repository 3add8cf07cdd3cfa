//! Camera files: our `CAMERA.toml` (intrinsics and world pose; in pixels when the pixel
//! pitch is unknown), OpenCV's FileStorage YAML (`camera_matrix`,
//! `distortion_coefficients`, `image_width`, `image_height`, as `cv2.FileStorage` reads
//! and writes them) and ROS's `camera_info` YAML (`camera_calibration_parsers`' layout,
//! `plumb_bob`). Neither YAML holds a world pose or a pixel pitch: read as a scene's
//! `cameras.a.calibration`, those come from the scene's camera A.
//!
//! The YAML reader takes the subset both formats use (what OpenCV and ROS write): a
//! `%YAML` directive and `---`, top-level `key: scalar`, and one level of nested mappings
//! whose `data` is a flow sequence `[ ... ]` (over several lines, as OpenCV wraps it) or
//! a block sequence of `- item` lines; comments after `#`. It is not a general YAML
//! parser (anchors, multi-line scalars and deeper nesting are refused with the line).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use catchbench_camera::{Camera, Distortion, Intrinsics, Pose};
use catchbench_scene::CameraSpec;
use catchbench_vision::calib::Calibration;
use serde::{Deserialize, Serialize};

use crate::RecordedError;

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

fn camera_matrix(k: &PixelIntrinsics) -> [f64; 9] {
    let f = k.focal_length_px;
    let [cx, cy] = k.principal_point_px;
    [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0]
}

fn distortion_vector(d: &Distortion) -> [f64; 5] {
    [d.k1, d.k2, d.p1, d.p2, d.k3]
}

/// OpenCV's FileStorage YAML of `k`, with `comment` as `#` lines after the directive.
pub fn opencv_yaml(k: &PixelIntrinsics, comment: &str) -> String {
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
    let _ = writeln!(
        s,
        "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data: [ {} ]",
        reals(&distortion_vector(&k.distortion))
    );
    s
}

/// ROS's `camera_info` YAML of `k` (`plumb_bob`, identity rectification, projection
/// `[K | 0]`), with `comment` as leading `#` lines.
pub fn ros_yaml(k: &PixelIntrinsics, camera_name: &str, comment: &str) -> String {
    let mut s = String::new();
    for l in comment.lines() {
        let _ = writeln!(s, "# {l}");
    }
    let m = camera_matrix(k);
    let p = [
        m[0], m[1], m[2], 0.0, m[3], m[4], m[5], 0.0, m[6], m[7], m[8], 0.0,
    ];
    let _ = writeln!(s, "image_width: {}", k.width_px);
    let _ = writeln!(s, "image_height: {}", k.height_px);
    let _ = writeln!(s, "camera_name: {camera_name}");
    let _ = writeln!(
        s,
        "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{}]",
        reals(&m)
    );
    let _ = writeln!(s, "distortion_model: plumb_bob");
    let _ = writeln!(
        s,
        "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [{}]",
        reals(&distortion_vector(&k.distortion))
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
    s
}

/// A YAML value of the subset [`parse_yaml`] reads.
#[derive(Clone, Debug, PartialEq)]
enum Yaml {
    Scalar(String),
    Seq(Vec<String>),
    Map(HashMap<String, Yaml>),
}

/// A line with its number, indentation and text (comment and trailing blanks removed).
struct Line<'a> {
    no: usize,
    indent: usize,
    text: &'a str,
}

fn strip_comment(l: &str) -> &str {
    let mut quote = None;
    for (i, c) in l.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') if i == 0 || l[..i].ends_with([' ', '\t']) => return &l[..i],
            _ => {}
        }
    }
    l
}

fn unquote(s: &str) -> String {
    let s = s.trim();
    for q in ['"', '\''] {
        if let Some(inner) = s.strip_prefix(q).and_then(|r| r.strip_suffix(q)) {
            return inner.to_owned();
        }
    }
    s.to_owned()
}

/// Drops a YAML tag (`!!opencv-matrix`, `!!float`) in front of a value.
fn untag(v: &str) -> &str {
    let v = v.trim();
    if v.starts_with('!') {
        v.split_once(char::is_whitespace)
            .map_or("", |(_, r)| r.trim())
    } else {
        v
    }
}

/// Parses the YAML subset of OpenCV's and ROS's camera files. Errors give the line.
fn parse_yaml(text: &str) -> Result<HashMap<String, Yaml>, String> {
    let lines: Vec<Line> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !(l.starts_with('%') || l.trim() == "---" || l.trim() == "..."))
        .map(|(i, l)| {
            let t = strip_comment(l).trim_end();
            Line {
                no: i + 1,
                indent: t.len() - t.trim_start().len(),
                text: t.trim_start(),
            }
        })
        .filter(|l| !l.text.is_empty())
        .collect();
    let mut i = 0;
    let (top, _) = parse_map(&lines, &mut i, 0)?;
    if let Some(l) = lines.get(i) {
        return Err(format!("line {}: unexpected indentation", l.no));
    }
    Ok(top)
}

/// A block mapping at `indent`, from `lines[*i]` on.
fn parse_map(
    lines: &[Line],
    i: &mut usize,
    indent: usize,
) -> Result<(HashMap<String, Yaml>, usize), String> {
    let mut map = HashMap::new();
    let first = lines.get(*i).map_or(0, |l| l.no);
    while let Some(l) = lines.get(*i) {
        if l.indent < indent {
            break;
        }
        if l.indent > indent {
            return Err(format!("line {}: unexpected indentation", l.no));
        }
        let (key, value) = l
            .text
            .split_once(':')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or_else(|| format!("line {}: expected `key: value`, got `{}`", l.no, l.text))?;
        let key = unquote(key);
        let value = untag(value);
        *i += 1;
        let v = if let Some(rest) = value.strip_prefix('[') {
            Yaml::Seq(flow_seq(lines, i, rest, l.no)?)
        } else if !value.is_empty() {
            if value.starts_with(['&', '*', '|', '>', '{']) {
                return Err(format!(
                    "line {}: `{value}`: anchors, block scalars and flow mappings are not read",
                    l.no
                ));
            }
            Yaml::Scalar(unquote(value))
        } else {
            match lines.get(*i) {
                Some(n) if n.indent > indent && (n.text.starts_with("- ") || n.text == "-") => {
                    let mut items = Vec::new();
                    let child = n.indent;
                    while let Some(s) = lines.get(*i).filter(|s| s.indent == child) {
                        let Some(item) = s.text.strip_prefix('-') else {
                            return Err(format!("line {}: expected `- item`", s.no));
                        };
                        items.push(unquote(item));
                        *i += 1;
                    }
                    Yaml::Seq(items)
                }
                Some(n) if n.indent > indent => Yaml::Map(parse_map(lines, i, n.indent)?.0),
                _ => Yaml::Scalar(String::new()),
            }
        };
        if map.insert(key.clone(), v).is_some() {
            return Err(format!("line {}: `{key}` is given twice", l.no));
        }
    }
    Ok((map, first))
}

/// The items of a flow sequence whose text after `[` is `rest`, continued on the
/// following lines up to the closing `]`.
fn flow_seq(
    lines: &[Line],
    i: &mut usize,
    rest: &str,
    start: usize,
) -> Result<Vec<String>, String> {
    let mut body = rest.to_owned();
    while !body.contains(']') {
        let l = lines
            .get(*i)
            .ok_or_else(|| format!("line {start}: `[` is never closed"))?;
        body.push(' ');
        body += l.text;
        *i += 1;
    }
    let (inside, after) = body.split_once(']').unwrap_or((&body, ""));
    if !after.trim().is_empty() {
        return Err(format!("line {start}: text after `]`: `{}`", after.trim()));
    }
    Ok(inside
        .split(',')
        .map(unquote)
        .filter(|s| !s.is_empty())
        .collect())
}

fn field<'a>(m: &'a HashMap<String, Yaml>, key: &str) -> Result<&'a Yaml, String> {
    m.get(key).ok_or_else(|| format!("no `{key}`"))
}

fn uint(m: &HashMap<String, Yaml>, key: &str) -> Result<u32, String> {
    match field(m, key)? {
        Yaml::Scalar(s) => s
            .parse::<u32>()
            .ok()
            .or_else(|| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.fract() == 0.0 && *v >= 1.0 && *v < 1e9)
                    .map(|v| v as u32)
            })
            .filter(|v| *v >= 1)
            .ok_or_else(|| format!("`{key}` is `{s}`, not a size in pixels")),
        _ => Err(format!("`{key}` is not a number")),
    }
}

/// A matrix node's `data` (checked against its `rows` and `cols` when given).
fn matrix(m: &HashMap<String, Yaml>, key: &str) -> Result<Vec<f64>, String> {
    let Yaml::Map(node) = field(m, key)? else {
        return Err(format!("`{key}` is not a matrix (rows, cols, data)"));
    };
    let Yaml::Seq(items) = field(node, "data").map_err(|e| format!("`{key}`: {e}"))? else {
        return Err(format!("`{key}.data` is not a sequence"));
    };
    let data = items
        .iter()
        .map(|s| s.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| format!("`{key}.data` holds a value that is not a finite number"))?;
    if let (Ok(r), Ok(c)) = (uint(node, "rows"), uint(node, "cols"))
        && (r as usize) * (c as usize) != data.len()
    {
        return Err(format!(
            "`{key}` is {r} x {c} but its data holds {} values",
            data.len()
        ));
    }
    Ok(data)
}

/// Relative difference of fx and fy accepted (and averaged): our model has square pixels.
const MAX_ASPECT_DIFFERENCE: f64 = 0.01;

/// The intrinsics in an OpenCV FileStorage or ROS `camera_info` YAML.
pub fn parse_camera_yaml(text: &str) -> Result<PixelIntrinsics, String> {
    let m = parse_yaml(text)?;
    let (w, h) = (uint(&m, "image_width")?, uint(&m, "image_height")?);
    let k = matrix(&m, "camera_matrix")?;
    let [fx, skew, cx, z0, fy, cy, z1, z2, one] = k.as_slice() else {
        return Err(format!(
            "`camera_matrix` holds {} values, not 3 x 3",
            k.len()
        ));
    };
    if (*z0, *z1, *z2, *one) != (0.0, 0.0, 0.0, 1.0) {
        return Err("`camera_matrix` is not of the form [fx s cx; 0 fy cy; 0 0 1]".to_owned());
    }
    if !(*fx > 0.0 && *fy > 0.0) {
        return Err(format!("`camera_matrix`: fx = {fx}, fy = {fy} must be > 0"));
    }
    if skew.abs() > 1e-9 * fx {
        return Err(format!(
            "`camera_matrix` has skew {skew}: the camera model has none"
        ));
    }
    if (fx - fy).abs() > MAX_ASPECT_DIFFERENCE * fx.min(*fy) {
        return Err(format!(
            "`camera_matrix`: fx = {fx} and fy = {fy} differ by more than {} %: the camera \
             model has square pixels",
            100.0 * MAX_ASPECT_DIFFERENCE
        ));
    }
    if let Some(Yaml::Scalar(model)) = m.get("distortion_model")
        && model != "plumb_bob"
        && model != "rational_polynomial"
    {
        return Err(format!(
            "`distortion_model` is `{model}`: only plumb_bob (k1, k2, p1, p2, k3) is read"
        ));
    }
    let d = matrix(&m, "distortion_coefficients")?;
    if !(d.len() == 4 || d.len() >= 5) || d.iter().skip(5).any(|&v| v != 0.0) {
        return Err(format!(
            "`distortion_coefficients` holds {} values: the camera model has k1, k2, p1, p2 \
             and k3 (4 or 5 values; more only if the rest are zero)",
            d.len()
        ));
    }
    let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
    Ok(PixelIntrinsics {
        width_px: w,
        height_px: h,
        focal_length_px: 0.5 * (fx + fy),
        principal_point_px: [*cx, *cy],
        distortion: Distortion {
            k1: at(0),
            k2: at(1),
            p1: at(2),
            p2: at(3),
            k3: at(4),
        },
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
        Camera {
            intrinsics: k.with_pitch(pitch),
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
    //! The YAML subset against hand-written files in both layouts; the files OpenCV
    //! itself writes are read in `tests/calibration_photos.rs`.
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn k() -> PixelIntrinsics {
        PixelIntrinsics {
            width_px: 640,
            height_px: 480,
            focal_length_px: 537.669_090_563_140_1,
            principal_point_px: [340.262_536_769_794_9, 236.672_475_474_411_07],
            distortion: Distortion {
                k1: -0.276_407_007_077_047,
                k2: 0.049_450_720_894_318_92,
                p1: 0.002_218_390_228_738_652,
                p2: -0.000_566_643_686_859_208_5,
                k3: 1e-20,
            },
        }
    }

    #[test]
    fn both_layouts_round_trip_exactly() {
        assert_eq!(parse_camera_yaml(&opencv_yaml(&k(), "a\nb")).unwrap(), k());
        assert_eq!(
            parse_camera_yaml(&ros_yaml(&k(), "cam_a", "c")).unwrap(),
            k()
        );
    }

    #[test]
    fn block_sequences_wrapped_flow_and_comments() {
        let text = "%YAML 1.2\n---\nimage_width: 4 # px\nimage_height: \"3\"\n\
                    camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   \
                    data: [ 2., 0., 1.5,\n       0., 2.01, 1., 0., 0., 1. ]\n\
                    distortion_coefficients:\n  data:\n    - 0.1\n    - 0\n    - 0\n    - 0\n";
        let k = parse_camera_yaml(text).unwrap();
        assert_eq!((k.width_px, k.height_px), (4, 3));
        // fx and fy within 1 % are averaged.
        assert!((k.focal_length_px - 2.005).abs() < 1e-12, "{k:?}");
        assert_eq!(k.principal_point_px, [1.5, 1.0]);
        assert_eq!(k.distortion.k1, 0.1);
        assert_eq!(k.distortion.k3, 0.0);
    }

    #[test]
    fn what_the_model_cannot_hold_is_refused() {
        let base = opencv_yaml(&k(), "");
        let e = parse_camera_yaml(&base.replace("0.0, 340", "3.0, 340")).unwrap_err();
        assert!(e.contains("skew"), "{e}");
        let fy = format!("{:?}, 236", k().focal_length_px);
        let e = parse_camera_yaml(&base.replace(&fy, "600.0, 236")).unwrap_err();
        assert!(e.contains("square pixels"), "{e}");
        let e = parse_camera_yaml(&base.replace("rows: 5", "rows: 4")).unwrap_err();
        assert!(e.contains("4 x 1"), "{e}");
        let e = parse_camera_yaml(&ros_yaml(&k(), "x", "").replace("plumb_bob", "equidistant"))
            .unwrap_err();
        assert!(e.contains("equidistant"), "{e}");
        let e = parse_camera_yaml("image_width: 640\nimage_height: 480\n").unwrap_err();
        assert!(e.contains("camera_matrix"), "{e}");
        let e = parse_camera_yaml("image_width: 640\n  x: 1\n").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let e = parse_camera_yaml("a: [1, 2\n").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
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
        let mut px = PixelIntrinsics::of(&a.intrinsics);
        px.focal_length_px += 3.25;
        px.distortion.k1 = -0.2;
        let dir =
            std::env::temp_dir().join(format!("catchbench-camera-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, text) in [
            ("cam.yml", opencv_yaml(&px, "test")),
            ("cam.yaml", ros_yaml(&px, "camera_a", "test")),
        ] {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            let cam = read_camera_file(&p, a).unwrap();
            assert_eq!(cam.pose, a.pose, "{name}");
            assert_eq!(cam.intrinsics.pixel_pitch_m, a.intrinsics.pixel_pitch_m);
            let got = PixelIntrinsics::of(&cam.intrinsics);
            // f px -> f m = f px * pitch -> f px again: equal to rounding.
            assert!(
                (got.focal_length_px - px.focal_length_px).abs() < 1e-9,
                "{name}"
            );
            let exact = PixelIntrinsics {
                focal_length_px: px.focal_length_px,
                ..got
            };
            assert_eq!(exact, px, "{name}");
        }
        px.width_px = 640;
        let p = dir.join("small.yml");
        std::fs::write(&p, opencv_yaml(&px, "")).unwrap();
        let e = read_camera_file(&p, a).unwrap_err().to_string();
        assert!(e.contains("small.yml") && e.contains("640x480"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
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
