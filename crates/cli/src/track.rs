//! `catchbench track`: the tracker on recorded frames (PNG or PGM) against a background
//! frame; writes detections.csv.

use std::path::PathBuf;

use clap::Args;

use crate::common::{Failure, SceneArgs, bad_flag, load};

/// `catchbench track`'s flags.
#[derive(Args, Debug)]
pub(crate) struct TrackArgs {
    /// Frames, tracked in the order given. Each frame's time comes from --times, else
    /// from its file name, which must end, before the extension, in a decimal number
    /// and a unit (s, ms or us), standing alone or after a `t`:
    /// `frame_0012_t0.1379s.png`, `a_0012_123.4ms.pgm`, `shot-t=87us.png`.
    #[arg(required = true, value_name = "FRAMES")]
    frames: Vec<PathBuf>,
    /// The background: a frame of the same camera without the ball (PNG or PGM).
    #[arg(long, value_name = "BG")]
    background: PathBuf,
    /// The ball's radius in the frames, px (a fixed hint for every frame). Without it
    /// and without --camera, each frame's hint is measured from its pixels: the radius
    /// of the disc of its moving area (|frame - background| above the tracker's motion
    /// threshold); a frame with less than a 2 px disc of motion shows no ball.
    #[arg(long, conflicts_with = "camera")]
    radius_px: Option<f64>,
    /// The calibrated camera (a CAMERA.toml with its world pose, or OpenCV/ROS YAML with
    /// the pose of the scene's camera A): with --scene, each
    /// frame's radius hint is the ball's apparent radius at its position on the scene's
    /// nominal flight at the frame's time.
    #[arg(long, value_name = "CAMERA.toml", requires = "scene")]
    camera: Option<PathBuf>,
    /// The scene of the recording (launch point and release time, nominal launch, ball
    /// radius, the predictor's drag model, the tracker's settings). Frame times are on
    /// its clock: the release is at launcher.release_time_s.
    #[arg(long, requires = "camera")]
    scene: Option<PathBuf>,
    /// Override a field of --scene: --set dotted.path=value (repeatable).
    #[arg(long = "set", value_name = "K=V", requires = "scene")]
    set: Vec<String>,
    /// CSV of the frames' times: a header `file,t_s`, then one line per frame (the
    /// file as given, or its name; seconds). Wins over the times in the file names.
    #[arg(long, value_name = "TIMES.csv")]
    times: Option<PathBuf>,
    /// Directory for detections.csv.
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// Search window: after a frame with a detection, look only within N px (half-size
    /// of a square) of the position extrapolated from the last detections; after one
    /// without, the whole frame. Default: always the whole frame.
    #[arg(long, value_name = "N")]
    roi_px: Option<u32>,
    /// Seed of the tracker's random 20 % of edge points (same seed, same bytes).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Runs `catchbench track`.
pub(crate) fn run(args: TrackArgs) -> Result<(), Failure> {
    let TrackArgs {
        frames,
        background,
        radius_px,
        camera,
        scene,
        set,
        times,
        out,
        roi_px,
        seed,
    } = args;
    track(
        &frames,
        &background,
        radius_px,
        camera.zip(scene),
        &set,
        times.as_deref(),
        &out,
        roi_px,
        seed,
    )
}

/// `track`: the tracker on recorded frames; writes DIR/detections.csv.
#[allow(clippy::too_many_arguments)]
fn track(
    frames: &[PathBuf],
    background: &std::path::Path,
    radius_px: Option<f64>,
    camera_scene: Option<(PathBuf, PathBuf)>,
    set: &[String],
    times: Option<&std::path::Path>,
    out: &std::path::Path,
    roi_px: Option<u32>,
    seed: u64,
) -> Result<(), Failure> {
    use catchbench_recorded::track::{RadiusHint, TrackOptions};
    if roi_px == Some(0) {
        return Err(bad_flag("--roi-px", "must be at least 1 px"));
    }
    let radius = match (radius_px, camera_scene) {
        (Some(r), _) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(bad_flag("--radius-px", format!("{r}: must be > 0 px")));
            }
            RadiusHint::Fixed(r)
        }
        (None, Some((camera, scene))) => {
            let s = load(&SceneArgs {
                scene,
                ideal: false,
                set: set.to_vec(),
            })?;
            let cam = catchbench_recorded::camera_file::read_camera_file(&camera, &s.cameras.a)?;
            RadiusHint::Nominal {
                scene: Box::new(s),
                camera: cam,
            }
        }
        (None, None) => RadiusHint::FromMotion,
    };
    let times = times
        .map(catchbench_recorded::track::read_times_csv)
        .transpose()?;
    let (files, not_frames) =
        catchbench_recorded::track::frame_files(frames, times.as_ref(), background)?;
    let opts = TrackOptions {
        radius,
        tracker: None,
        roi_half_px: roi_px,
        seed,
    };
    let outcome = catchbench_recorded::track::track_frames(&files, background, &opts)?;
    for s in not_frames.iter().chain(&outcome.skipped) {
        eprintln!("warning: skipped: {}", s.reason);
    }
    if outcome.rows.is_empty() {
        return Err(Failure {
            status: 2,
            error: anyhow::anyhow!(
                "no frame could be tracked: all {} frames were skipped",
                files.len()
            ),
        });
    }
    let path = catchbench_recorded::track::write_detections(out, &outcome.rows)?;
    let detected = outcome
        .rows
        .iter()
        .filter(|r| r.detection.is_some())
        .count();
    let bits = outcome
        .source_bits
        .iter()
        .map(|b| match b {
            8 => "8-bit".to_owned(),
            b => format!("{b}-bit (scaled to 8 bits for the tracker)"),
        })
        .collect::<Vec<_>>()
        .join(" and ");
    eprintln!(
        "{} frames tracked ({detected} with the ball), {} skipped; frames read as {bits}; \
         tracker {:.3} ms per frame",
        outcome.rows.len(),
        outcome.skipped.len() + not_frames.len(),
        1e3 * outcome.detect_s / outcome.rows.len() as f64
    );
    println!("{}", path.display());
    Ok(())
}
