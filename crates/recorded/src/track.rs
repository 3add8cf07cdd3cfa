//! `catchbench track`: the tracker (Section IV-B) on a recorded sequence of grey frames,
//! PNG or PGM, against one background frame, with the radius hint fixed or predicted from
//! the scene's nominal flight through a calibrated camera.
//!
//! Timestamps come from a `--times` CSV (`file,t_s`) or from the file names
//! ([`time_from_name`]). A frame that cannot be read, or whose size differs from the
//! background's, is reported by name and skipped; the rest of the sequence still runs.
//! The tracker sees only the pixels, the timestamps and the hint: never ground truth.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use catchbench_camera::{Camera, Frame, Point3, Roi};
use catchbench_predict::Measurements;
use catchbench_scene::Scene;
use catchbench_vision::{Detection, GreyImage, Hint, Tracker, TrackerParams};
use rand::RngExt;

use crate::RecordedError;
use crate::params::{paper_estimator, tracker_params};
use crate::user_csv::UserCsv;
use catchbench_study::{Stream, stream};

/// Where the tracker's radius hint comes from.
#[derive(Clone, Debug)]
pub enum RadiusHint {
    /// The same radius for every frame, px.
    Fixed(f64),
    /// The apparent radius of the ball on the scene's nominal flight (launch point,
    /// nominal speed and direction, the predictor's drag model; eq. 3 by RK4) at each
    /// frame's time, seen through `camera` (calibrated).
    Nominal {
        /// The scene: launch point and time, nominal launch, object radius, predictor model.
        scene: Box<Scene>,
        /// The calibrated camera that took the frames.
        camera: Camera,
    },
    /// Measured in each frame from its pixels alone: the radius of the disc whose area is
    /// the frame's moving area, the pixels where |frame - background| exceeds the
    /// tracker's motion threshold (for frames of a camera nothing is known about).
    FromMotion,
}

/// The smallest moving area, as a disc's radius, px, that [`RadiusHint::FromMotion`]
/// takes for a ball: below it the frame counts as showing none (no motion, or noise).
pub const MIN_MOVING_RADIUS_PX: f64 = 2.0;

/// The radius of the disc of the moving area of `frame` against `background` (the same
/// size): the pixels where their difference exceeds `threshold_dn`, px.
pub fn moving_radius_px(frame: &[u8], background: &[u8], threshold_dn: f64) -> f64 {
    let moving = frame
        .iter()
        .zip(background)
        .filter(|&(&a, &b)| (f64::from(a) - f64::from(b)).abs() > threshold_dn)
        .count();
    (moving as f64 / std::f64::consts::PI).sqrt()
}

/// How `catchbench track` runs.
#[derive(Clone, Debug)]
pub struct TrackOptions {
    /// The radius hint.
    pub radius: RadiusHint,
    /// The tracker's parameters (`roi_half_size_px` is overridden by `roi_half_px`);
    /// `None`: the scene's with [`RadiusHint::Nominal`], else the defaults.
    pub tracker: Option<TrackerParams>,
    /// With `Some(n)`: after a frame with a detection, the next frame is searched only in
    /// the square of half-size `n` px around the position extrapolated from the last
    /// detections; after a frame without one, the whole frame again. `None`: always the
    /// whole frame.
    pub roi_half_px: Option<u32>,
    /// Seed of the tracker's random 20 % of edge points (one draw per frame, in order).
    pub seed: u64,
}

/// One input frame: its file and its exposure time.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameFile {
    /// The file, as given.
    pub path: PathBuf,
    /// Exposure (mid-)time, s.
    pub t_s: f64,
}

/// One tracked frame: a row of `detections.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackRow {
    /// The frame's file name.
    pub frame: String,
    /// Its time, s.
    pub t_s: f64,
    /// The radius hint the tracker got, px.
    pub radius_hint_px: f64,
    /// The detection, or none ("no ball").
    pub detection: Option<Detection>,
}

/// A frame that was not tracked, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    /// The file, as given.
    pub path: PathBuf,
    /// Why (unreadable, truncated, wrong size, no radius prediction).
    pub reason: String,
}

/// What `track_frames` returns.
#[derive(Clone, Debug, Default)]
pub struct TrackOutcome {
    /// One row per tracked frame, in input order.
    pub rows: Vec<TrackRow>,
    /// The frames left out.
    pub skipped: Vec<Skipped>,
    /// Wall-clock time spent in `Tracker::detect` over all rows, s (for display only).
    pub detect_s: f64,
    /// Bits per sample of the files read (background and tracked frames): 8, or 16 for
    /// Mono12/Mono16 frames, which the tracker sees scaled to 8 bits.
    pub source_bits: BTreeSet<u8>,
}

/// Time units accepted at the end of a file name's stem, longest first.
const UNITS: [(&str, f64); 3] = [("ms", 1e-3), ("us", 1e-6), ("s", 1.0)];

/// The exposure time in a frame's file name, s: the file stem (the name without its last
/// extension) must end in a decimal number and a unit, `s`, `ms` or `us`, the number
/// standing at the start of the stem, after a character that is not a letter or digit
/// (`_`, `-`, `=`, ...), or after such a character and a `t`. For example
/// `frame_0012_t0.1379s.png` (0.1379 s), `a_0012_123.4ms.pgm` (0.1234 s),
/// `cam-t=87us.png` (87 µs). `None` if the name does not end that way.
pub fn time_from_name(name: &str) -> Option<f64> {
    let file = Path::new(name).file_name()?.to_str()?;
    let stem = match file.rfind('.') {
        Some(i) if i > 0 => file.get(..i)?,
        _ => file,
    };
    let (rest, scale) = UNITS
        .iter()
        .find_map(|(u, scale)| stem.strip_suffix(u).map(|r| (r, *scale)))?;
    let start = rest
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_ascii_digit() || *c == '.')
        .last()
        .map(|(i, _)| i)?;
    let number = rest.get(start..)?;
    let before = rest.get(..start)?;
    let standalone = |s: &str| s.chars().last().is_none_or(|c| !c.is_alphanumeric());
    let ok_prefix = standalone(before)
        || before
            .strip_suffix('t')
            .or_else(|| before.strip_suffix('T'))
            .is_some_and(standalone);
    let digits_ok = number.split('.').count() <= 2
        && number
            .split('.')
            .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    if !(ok_prefix && digits_ok) {
        return None;
    }
    let t = number.parse::<f64>().ok()? * scale;
    t.is_finite().then_some(t)
}

fn input(what: &Path, reason: impl Into<String>) -> RecordedError {
    RecordedError::Input {
        what: what.display().to_string(),
        reason: reason.into(),
    }
}

/// The columns a `--times` CSV must have (by header name, in any order).
pub const TIMES_COLUMNS: [&str; 2] = ["file", "t_s"];

/// Reads a `--times` CSV ([`crate::user_csv`]: columns `file` and `t_s` by header, others
/// ignored; the file as given on the command line, or its file name; a time in seconds).
pub fn read_times_csv(path: &Path) -> Result<HashMap<String, f64>, RecordedError> {
    times_of(&UserCsv::read(path, &TIMES_COLUMNS)?)
}

/// The text of a `--times` CSV ([`read_times_csv`]); `path` names it in errors.
pub fn parse_times_csv(path: &Path, text: &str) -> Result<HashMap<String, f64>, RecordedError> {
    times_of(&UserCsv::parse(path, text.as_bytes(), &TIMES_COLUMNS)?)
}

fn times_of(table: &UserCsv) -> Result<HashMap<String, f64>, RecordedError> {
    let mut out = HashMap::new();
    for row in table.rows() {
        let file = row.text("file")?;
        let t = row.number("t_s")?;
        if out.insert(file.to_owned(), t).is_some() {
            return Err(row.error(format!("`{file}` is listed twice")));
        }
    }
    Ok(out)
}

/// The frame's file name (what `detections.csv` and the `--times` CSV call it).
fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Each frame with its time: from `times` (keyed by the path as given, or by the file
/// name), else from the file name. A frame with neither is an error naming it. The
/// `background` among the frames (as a glob like `frames/a_*.png` gives it) is left
/// out, listed in the second vector.
pub fn frame_files(
    paths: &[PathBuf],
    times: Option<&HashMap<String, f64>>,
    background: &Path,
) -> Result<(Vec<FrameFile>, Vec<Skipped>), RecordedError> {
    let mut frames = Vec::with_capacity(paths.len());
    let mut skipped = Vec::new();
    for p in paths {
        if same_file(p, background) {
            skipped.push(Skipped {
                path: p.clone(),
                reason: format!("{}: is the --background", p.display()),
            });
            continue;
        }
        let listed = times.and_then(|m| {
            m.get(&p.display().to_string())
                .or_else(|| m.get(&file_name(p)))
                .copied()
        });
        let t = listed
            .or_else(|| time_from_name(&file_name(p)))
            .ok_or_else(|| {
                input(
                    p,
                    if times.is_some() {
                        "no time: not in --times, and the file name carries none \
                         (e.g. `frame_0012_t0.1379s.png`, `a_0012_123.4ms.pgm`)"
                    } else {
                        "no time in the file name (expected it to end in a number and a \
                         unit, e.g. `frame_0012_t0.1379s.png`, `a_0012_123.4ms.pgm`), \
                         and no --times CSV"
                    },
                )
            })?;
        frames.push(FrameFile {
            path: p.clone(),
            t_s: t,
        });
    }
    Ok((frames, skipped))
}

/// An error and its causes, as one line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let c_s = c.to_string();
        if !s.contains(&c_s) {
            s = format!("{s}: {c_s}");
        }
        cause = c.source();
    }
    s
}

/// The image extensions [`read_grey_image`] reads (lower case).
pub const IMAGE_EXTENSIONS: [&str; 4] = ["png", "pgm", "jpg", "jpeg"];

/// Whether `path` has one of [`IMAGE_EXTENSIONS`] (any case).
pub fn is_image(path: &Path) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.as_str()))
}

/// Reads a grey frame or photograph, chosen by the extension: binary PGM (8- or 16-bit),
/// PNG (8- or 16-bit; colour converted to luma) or JPEG. 16-bit samples are scaled to
/// the 8 bits the tracker and the corner finder take ([`GreyImage::source_bits`] keeps
/// the file's depth). The error names the file and says what is wrong.
pub fn read_grey_image(path: &Path) -> Result<GreyImage, String> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("pgm") => catchbench_vision::load_grey_image(path).map_err(|e| chain(&e)),
        Some("png" | "jpg" | "jpeg") => decode_with_image(path),
        _ => Err(format!("{}: not a .png, .pgm or .jpg file", path.display())),
    }
}

/// PNG or JPEG through the `image` crate, 16-bit samples scaled to 8 bits.
fn decode_with_image(path: &Path) -> Result<GreyImage, String> {
    let img = image::ImageReader::open(path)
        .map_err(|e| format!("{}: {}", path.display(), chain(&e)))?
        .with_guessed_format()
        .map_err(|e| format!("{}: {}", path.display(), chain(&e)))?
        .decode()
        .map_err(|e| format!("{}: {}", path.display(), chain(&e)))?;
    let sixteen = img.color().bytes_per_pixel() / img.color().channel_count().max(1) == 2;
    let (width, height) = (img.width(), img.height());
    let pixels = if sixteen {
        img.to_luma16()
            .into_raw()
            .into_iter()
            .map(|v| catchbench_vision::pgm::scale_to_8_bits(u32::from(v), 65535))
            .collect()
    } else {
        img.to_luma8().into_raw()
    };
    Ok(GreyImage {
        pixels,
        width,
        height,
        source_bits: if sixteen { 16 } else { 8 },
        maxval: if sixteen { 65535 } else { 255 },
    })
}

/// [`read_grey_image`] as `(pixels, width, height)`.
pub fn read_grey(path: &Path) -> Result<(Vec<u8>, u32, u32), String> {
    read_grey_image(path).map(|g| (g.pixels, g.width, g.height))
}

/// The nominal radius hint at `t_s`: the ball's apparent radius through `camera` at its
/// position on the scene's nominal flight (the paper estimator's, without detections).
fn nominal_radius(scene: &Scene, camera: &Camera, t_s: f64) -> Result<f64, String> {
    let l = &scene.launcher;
    let (el, az) = (l.elevation_rad, l.azimuth_rad);
    let dir = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
    let m = Measurements {
        t_launch_s: l.release_time_s,
        // The nominal speed along X, as the closed loop's hint before the barriers.
        v0_m_s: Some(l.speed_m_s * dir[0]),
        detections: &[],
        barrier_times_s: None,
    };
    let p = paper_estimator(scene)
        .expected_position(camera, &m, t_s, dir)
        .map_err(|e| format!("no nominal position at t = {t_s} s: {e}"))?;
    camera
        .apparent_radius_px(&Point3::new(p[0], p[1], p[2]), scene.object.radius_m)
        .map_err(|e| format!("no apparent radius at t = {t_s} s: {e}"))
}

/// The centre hint for the next frame at `t_s`: the last detection, moved on at the pixel
/// velocity of the last two when the frame before it was also detected.
fn extrapolate(last: &[(f64, [f64; 2])], t_s: f64) -> Option<[f64; 2]> {
    match last {
        [.., (t0, p0), (t1, p1)] if t1 > t0 => {
            let k = (t_s - t1) / (t1 - t0);
            Some([p1[0] + k * (p1[0] - p0[0]), p1[1] + k * (p1[1] - p0[1])])
        }
        [.., (_, p)] => Some(*p),
        [] => None,
    }
}

/// Whether two paths name the same file (as given, or after resolving links).
fn same_file(a: &Path, b: &Path) -> bool {
    a == b
        || matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(x), Ok(y)) if x == y
        )
}

/// Tracks `frames` against `background`. The background must be readable (else an error
/// naming it); a frame that is not is recorded in [`TrackOutcome::skipped`].
pub fn track_frames(
    frames: &[FrameFile],
    background: &Path,
    opts: &TrackOptions,
) -> Result<TrackOutcome, RecordedError> {
    let (bg, bg_bits) = read_background(background, opts)?;
    let mut params = opts.tracker.unwrap_or_else(|| match &opts.radius {
        RadiusHint::Nominal { scene, .. } => tracker_params(scene),
        RadiusHint::Fixed(_) | RadiusHint::FromMotion => TrackerParams::default(),
    });
    params.roi_half_size_px = opts.roi_half_px;
    let mut sequence = Sequence {
        tracker: Tracker::new(bg.roi.width, bg.roi.height, params),
        params,
        bg,
        background,
        opts,
        recent: Vec::new(),
    };
    let mut rng = stream(opts.seed, Stream::Tracker);
    let mut out = TrackOutcome::default();
    out.source_bits.insert(bg_bits);
    for f in frames {
        // Drawn for every frame, tracked or not, so a skipped frame changes no other.
        let seed: u64 = rng.random();
        match sequence.track(f, seed, &mut out.detect_s) {
            Ok((row, bits)) => {
                out.source_bits.insert(bits);
                out.rows.push(row);
            }
            Err(reason) => out.skipped.push(Skipped {
                path: f.path.clone(),
                reason,
            }),
        }
    }
    Ok(out)
}

/// The background frame and its bits per sample, checked against the radius hint: a
/// fixed radius is a length, a nominal one's camera has the background's size.
fn read_background(background: &Path, opts: &TrackOptions) -> Result<(Frame, u8), RecordedError> {
    let bg_image = read_grey_image(background).map_err(|reason| RecordedError::Input {
        what: "--background".to_owned(),
        reason,
    })?;
    let (width, height) = (bg_image.width, bg_image.height);
    if let RadiusHint::Fixed(r) = opts.radius
        && !(r.is_finite() && r > 0.0)
    {
        return Err(RecordedError::Input {
            what: "--radius-px".to_owned(),
            reason: format!("{r}: must be a radius > 0 px"),
        });
    }
    if let RadiusHint::Nominal { camera, .. } = &opts.radius {
        let k = &camera.intrinsics;
        if (k.width_px, k.height_px) != (width, height) {
            return Err(RecordedError::Input {
                what: "--background".to_owned(),
                reason: format!(
                    "{}: {width}x{height} px, but the camera is {}x{} px",
                    background.display(),
                    k.width_px,
                    k.height_px
                ),
            });
        }
    }
    let bg = Frame {
        camera: "background".to_owned(),
        t_mid_s: 0.0,
        roi: Roi::full(width, height),
        pixels: bg_image.pixels,
    };
    Ok((bg, bg_image.source_bits))
}

/// A recorded sequence being tracked frame by frame against one background.
struct Sequence<'a> {
    tracker: Tracker,
    params: TrackerParams,
    bg: Frame,
    /// The background's file, for messages.
    background: &'a Path,
    opts: &'a TrackOptions,
    /// Detections of the frames just before, while unbroken (for the ROI hint).
    recent: Vec<(f64, [f64; 2])>,
}

impl Sequence<'_> {
    /// Tracks the next frame `f` with the tracker's `seed`, adding the tracker's time to
    /// `detect_s`: its row and its file's bits per sample, or why it is skipped.
    fn track(
        &mut self,
        f: &FrameFile,
        seed: u64,
        detect_s: &mut f64,
    ) -> Result<(TrackRow, u8), String> {
        let (width, height) = (self.bg.roi.width, self.bg.roi.height);
        let GreyImage {
            pixels,
            width: w,
            height: h,
            source_bits: bits,
            ..
        } = read_grey_image(&f.path)?;
        if (w, h) != (width, height) {
            return Err(format!(
                "{}: {w}x{h} px, but the background {} is {width}x{height} px",
                f.path.display(),
                self.background.display()
            ));
        }
        let radius_px = self.radius_hint(f, &pixels)?;
        let row = |detection| TrackRow {
            frame: file_name(&f.path),
            t_s: f.t_s,
            radius_hint_px: radius_px,
            detection,
        };
        if matches!(self.opts.radius, RadiusHint::FromMotion) && radius_px < MIN_MOVING_RADIUS_PX {
            // Nothing moved (or only noise): there is no ball to look for.
            self.recent.clear();
            return Ok((row(None), bits));
        }
        let hint = Hint {
            radius_px,
            center_px: self
                .opts
                .roi_half_px
                .and_then(|_| extrapolate(&self.recent, f.t_s)),
        };
        let frame = Frame {
            camera: file_name(&f.path),
            t_mid_s: f.t_s,
            roi: Roi::full(width, height),
            pixels,
        };
        let started = Instant::now();
        let detection = self.tracker.detect(&frame, &self.bg, &hint, seed);
        *detect_s += started.elapsed().as_secs_f64();
        let detection =
            detection.map_err(|e| format!("{}: the tracker refused it: {e}", f.path.display()))?;
        match &detection {
            Some(d) => {
                self.recent.push((f.t_s, [d.u_px, d.v_px]));
                if self.recent.len() > 2 {
                    self.recent.remove(0);
                }
            }
            None => self.recent.clear(),
        }
        Ok((row(detection), bits))
    }

    /// The radius hint for frame `f` (whose pixels are `pixels`), px.
    fn radius_hint(&self, f: &FrameFile, pixels: &[u8]) -> Result<f64, String> {
        Ok(match &self.opts.radius {
            RadiusHint::Fixed(r) => *r,
            RadiusHint::Nominal { scene, camera } => nominal_radius(scene, camera, f.t_s)
                .map_err(|e| format!("{}: {e}", f.path.display()))?,
            RadiusHint::FromMotion => {
                moving_radius_px(pixels, &self.bg.pixels, self.params.motion_threshold_dn)
            }
        })
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The text of `detections.csv`: `frame,t_s,detected,u_px,v_px,confidence`, one row per
/// tracked frame; `detected` is 1 or 0, and the last three are empty without a detection.
/// Numbers in Rust's shortest round-trip form.
pub fn detections_csv(rows: &[TrackRow]) -> String {
    let mut csv = String::from("frame,t_s,detected,u_px,v_px,confidence\n");
    for r in rows {
        let _ = match &r.detection {
            Some(d) => writeln!(
                csv,
                "{},{},1,{},{},{}",
                csv_field(&r.frame),
                r.t_s,
                d.u_px,
                d.v_px,
                d.confidence
            ),
            None => writeln!(csv, "{},{},0,,,", csv_field(&r.frame), r.t_s),
        };
    }
    csv
}

/// Writes `dir/detections.csv` (creating `dir`); returns its path.
pub fn write_detections(dir: &Path, rows: &[TrackRow]) -> Result<PathBuf, RecordedError> {
    std::fs::create_dir_all(dir).map_err(|source| RecordedError::Io {
        path: dir.to_owned(),
        source,
    })?;
    let p = dir.join("detections.csv");
    std::fs::write(&p, detections_csv(rows)).map_err(|source| RecordedError::Io {
        path: p.clone(),
        source,
    })?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    //! The file-name time parser and the CSVs, against hand-worked cases.
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn times_in_file_names() {
        let cases = [
            ("frame_0012_t0.1379s.png", Some(0.1379)),
            ("a_0012_123.4ms.pgm", Some(0.1234)),
            ("dir/sub/a_0012_123.4ms.pgm", Some(0.1234)),
            ("cam-t=87us.png", Some(87e-6)),
            ("0.25s.png", Some(0.25)),
            ("shot_T2s.pgm", Some(2.0)),
            ("frame_12ms", Some(0.012)),
            // No unit, no number, or a number glued to a word: no time.
            ("frame_0012.png", None),
            ("frames.png", None),
            ("frame12s.png", None),
            ("cut0.1s.png", None),
            ("a_1.2.3s.png", None),
            ("a_.5s.png", None),
            ("a_5.s.png", None),
            ("a_0.1379s.png.bak", None),
        ];
        for (name, want) in cases {
            let got = time_from_name(name);
            match (got, want) {
                (Some(g), Some(w)) => assert!((g - w).abs() <= 1e-15 * w, "{name}: {g} vs {w}"),
                (None, None) => {}
                _ => panic!("{name}: got {got:?}, want {want:?}"),
            }
        }
    }

    #[test]
    fn times_csv_is_parsed_and_checked() {
        let p = Path::new("times.csv");
        let m = parse_times_csv(
            p,
            "# rec 3\nt_s,file,x\n0.125,a.png,9\n\n0.25,\"b,1.png\"\n",
        )
        .unwrap();
        assert_eq!(m.get("a.png"), Some(&0.125));
        assert_eq!(m.get("b,1.png"), Some(&0.25));
        assert_eq!(m.len(), 2);
        assert!(
            parse_times_csv(p, "name,time\na,1\n")
                .unwrap_err()
                .to_string()
                .contains("times.csv:1")
        );
        assert!(
            parse_times_csv(p, "file,t_s\na,x\n")
                .unwrap_err()
                .to_string()
                .contains("times.csv:2")
        );
        assert!(
            parse_times_csv(p, "file,t_s\na,1\na,2\n")
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        assert!(parse_times_csv(p, "").is_err());
    }

    #[test]
    fn csv_times_win_over_names_and_a_missing_time_names_the_file() {
        let mut m = HashMap::new();
        m.insert("f_0.5s.png".to_owned(), 0.75);
        let paths = vec![PathBuf::from("x/f_0.5s.png"), PathBuf::from("x/g_20ms.png")];
        let (f, _) = frame_files(&paths, Some(&m), Path::new("x/bg.png")).unwrap();
        assert_eq!(f[0].t_s, 0.75);
        assert!((f[1].t_s - 0.02).abs() < 1e-15);
        let e =
            frame_files(&[PathBuf::from("x/a_0000.png")], None, Path::new("bg.png")).unwrap_err();
        assert!(e.to_string().contains("x/a_0000.png"), "{e}");
        // The background among the frames (a glob over the frames' folder) is left out.
        let (f, s) = frame_files(
            &[
                PathBuf::from("x/a_background.png"),
                PathBuf::from("x/g_20ms.png"),
            ],
            None,
            Path::new("x/a_background.png"),
        )
        .unwrap();
        assert_eq!(f.len(), 1);
        assert!(s[0].reason.contains("--background"), "{s:?}");
    }

    #[test]
    fn detections_csv_rows() {
        let d = Detection {
            u_px: 100.25,
            v_px: 7.5,
            radius_px: 9.0,
            confidence: 0.875,
            votes: 10,
            edge_points: 50,
        };
        let rows = [
            TrackRow {
                frame: "a_0.1s.png".to_owned(),
                t_s: 0.1,
                radius_hint_px: 9.0,
                detection: Some(d),
            },
            TrackRow {
                frame: "b,c.png".to_owned(),
                t_s: 0.2,
                radius_hint_px: 9.0,
                detection: None,
            },
        ];
        assert_eq!(
            detections_csv(&rows),
            "frame,t_s,detected,u_px,v_px,confidence\n\
             a_0.1s.png,0.1,1,100.25,7.5,0.875\n\
             \"b,c.png\",0.2,0,,,\n"
        );
    }

    #[test]
    fn centre_hint_extrapolates_the_last_two_detections() {
        assert_eq!(extrapolate(&[], 1.0), None);
        assert_eq!(extrapolate(&[(0.0, [10.0, 20.0])], 1.0), Some([10.0, 20.0]));
        assert_eq!(
            extrapolate(&[(0.0, [10.0, 20.0]), (0.5, [12.0, 19.0])], 1.0),
            Some([14.0, 18.0])
        );
    }
}
