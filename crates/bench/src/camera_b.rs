//! Camera B (Section II-A): the lateral camera that reads out a strip of rows at 215 fps,
//! watches the measurement plane, and triggers camera A at the passage.
//!
//! B stands in the gate plane, so the plane is one row of its image (its sensor is
//! rolled a quarter turn: the strip's rows run vertically in the world, its few rows
//! span the flight direction). Its detector sees only pixels
//! ([`catchbench_vision::strip`]). The first frame whose centre is at or past the plane's
//! row fires the trigger; camera A shoots `trigger_latency_s` after that frame's exposure mid-time,
//! and camera A's calibrated ray through the ball in that shot, met with the plane
//! x = gate, is the measured passage (the paper's range experiment, and Section V's
//! analysis camera).

use catchbench_camera::{Camera, Frame, Point3};
use catchbench_physics::Flight;
use catchbench_render::{BallExposure, FrameRequest, Renderer};
use catchbench_scene::{CameraBSpec, Scene};
use catchbench_vision::strip::{BFrame, PlaneLine, detect_in_strip, find_trigger};

use crate::setup::ball_exposure;
use crate::setup::sensor_model;
use catchbench_study::{Stream, stream, throw_seed};

/// B's frame clock: exposure mid-times within `window_s` of `t_expected_s`, with their
/// index on B's free-running clock (which keys each frame's noise).
pub fn b_frame_times(scene: &Scene, b: &CameraBSpec, t_expected_s: f64) -> Vec<(u64, f64)> {
    b_times_between(
        scene,
        b,
        t_expected_s - b.window_s,
        t_expected_s + b.window_s,
    )
}

/// Camera B's frames of one throw (its background, then its window's frames in time
/// order, as [`b_requests`] makes them) rendered only as far as the trigger needs: frame
/// by frame until a frame past the plane follows another frame. The trigger and the
/// crossing time from this prefix are those of the whole window (each frame's detection
/// depends on that frame and the background alone, and the trigger is the first frame
/// past the plane, with the frame before it); when the prefix has no such frame, the
/// whole window is rendered, as [`widen_until_trigger`] expects.
///
/// It renders nothing itself: [`Self::next`] says what to render, [`Self::take`] gets
/// it, so that the throws of a batch render their next strips in one submission.
#[derive(Debug)]
pub struct UntilTrigger<'r> {
    b: &'r CameraBSpec,
    line: Option<PlaneLine>,
    requests: &'r [FrameRequest],
    started: bool,
    frames: Vec<Frame>,
    obs: Vec<BFrame>,
}

impl<'r> UntilTrigger<'r> {
    /// Nothing rendered yet of `requests`, camera B's in `scene`.
    pub fn new(scene: &Scene, b: &'r CameraBSpec, requests: &'r [FrameRequest]) -> Self {
        Self {
            b,
            line: plane_line(&b.camera(), scene),
            requests,
            started: false,
            frames: Vec::new(),
            obs: Vec::new(),
        }
    }

    /// The requests to render next: the background and the first frame, then one frame
    /// at a time; none once the trigger is held or the window is rendered.
    pub fn next(&self) -> &'r [FrameRequest] {
        let n = self.frames.len();
        if !self.started {
            return self.requests.get(..2).unwrap_or(self.requests);
        }
        let triggered = || {
            self.line
                .as_ref()
                .is_some_and(|l| find_trigger(&self.obs, l).is_some_and(|t| t.index > 0))
        };
        if n < 2 || n >= self.requests.len() || triggered() {
            return &[];
        }
        &self.requests[n..=n]
    }

    /// The frames of the last [`Self::next`], rendered.
    pub fn take(&mut self, frames: Vec<Frame>) {
        if !self.started {
            self.started = true;
            self.obs = detect_b(self.b, &frames);
            self.frames = frames;
            return;
        }
        if let (Some(bg), Some(f)) = (self.frames.first(), frames.first()) {
            self.obs.push(BFrame {
                t_s: f.t_mid_s,
                detection: detect_in_strip(f, bg, self.b.motion_threshold_dn),
            });
        }
        self.frames.extend(frames);
    }

    /// The frames rendered: the background first, then in time order.
    pub fn into_frames(self) -> Vec<Frame> {
        self.frames
    }
}

/// Widenings of B's window when its frames do not hold the trigger (or hold it in
/// their first frame, so that it may be late): the expected passage is off by more
/// than the window (the predictor's model of an object it fits badly, say). Each adds
/// `WIDENING_FRAMES` frames, or twice the window if that is more, on either side.
const MAX_WIDENINGS: u32 = 4;
/// Frames each widening adds on either side, at least.
const WIDENING_FRAMES: f64 = 4.0;

/// B's frames (background first, then in time order) widened until they hold the
/// trigger with a frame before it, rendering only the frames added.
pub fn widen_until_trigger(
    renderer: &mut Renderer,
    scene: &Scene,
    b: &CameraBSpec,
    flight: &Flight,
    seeds: &BSeeds,
    t_expected_s: f64,
    mut frames: Vec<Frame>,
) -> Result<Vec<Frame>, catchbench_render::RenderError> {
    let Some(line) = plane_line(&b.camera(), scene) else {
        return Ok(frames);
    };
    let t_clock0 = scene.launcher.release_time_s + b.first_frame_after_release_s;
    for e in 1..=MAX_WIDENINGS {
        let obs = detect_b(b, &frames);
        let first_t = obs.first().map(|o| o.t_s);
        match find_trigger(&obs, &line) {
            Some(t) if t.index > 0 => return Ok(frames),
            // The trigger in the clock's very first frame: nothing earlier exists.
            Some(_) if first_t.is_some_and(|t| t - t_clock0 < 0.5 / b.fps) => {
                return Ok(frames);
            }
            _ => {}
        }
        let period = 1.0 / b.fps;
        let step = (2.0 * b.window_s).max(WIDENING_FRAMES * period);
        let (inner, outer) = (
            b.window_s + f64::from(e - 1) * step,
            b.window_s + f64::from(e) * step,
        );
        // Only frames outside those rendered, so that none is rendered twice.
        let mut times = b_times_between(scene, b, t_expected_s - outer, t_expected_s - inner);
        times.retain(|(_, t)| obs.first().is_none_or(|o| *t < o.t_s - 0.5 * period));
        let mut later = b_times_between(scene, b, t_expected_s + inner, t_expected_s + outer);
        later.retain(|(_, t)| obs.last().is_none_or(|o| *t > o.t_s + 0.5 * period));
        times.extend(later);
        if times.is_empty() {
            continue;
        }
        // b_requests puts a background first: drop it (the one we have is the same).
        let reqs = b_requests(b, flight, &times, seeds, 0.0);
        let new = renderer.render(reqs.get(1..).unwrap_or(&[]))?;
        frames.extend(new);
        if let Some((_, rest)) = frames.split_first_mut() {
            rest.sort_by(|x, y| x.t_mid_s.total_cmp(&y.t_mid_s));
        }
    }
    Ok(frames)
}

/// B's frames with mid-times in [lo, hi], with their index on B's clock.
fn b_times_between(scene: &Scene, b: &CameraBSpec, lo_s: f64, hi_s: f64) -> Vec<(u64, f64)> {
    let t0 = scene.launcher.release_time_s + b.first_frame_after_release_s;
    let period = 1.0 / b.fps;
    let first = ((lo_s - t0) / period).ceil().max(0.0);
    let last = ((hi_s - t0) / period).floor();
    if !(first.is_finite() && last.is_finite()) || last < first {
        return Vec::new();
    }
    // At most 10 000 frames (a window of 46 s at 215 fps).
    let (first, last) = (first as u64, (last as u64).min(first as u64 + 10_000));
    (first..=last)
        .map(|k| (k, t0 + k as f64 * period))
        .collect()
}

/// The noise seeds of camera B's frames and of camera A's triggered shot, keyed by
/// (throw seed, B's frame index), so that they do not depend on which frames of B's
/// clock are rendered and leave camera A's sensor stream untouched.
#[derive(Clone, Copy, Debug)]
pub struct BSeeds {
    base: u64,
}

impl BSeeds {
    /// The seeds of throw `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            base: rand::RngExt::random(&mut stream(seed, Stream::SensorB)),
        }
    }
    /// B's frame `k` on its clock.
    pub fn frame(&self, k: u64) -> u64 {
        throw_seed(self.base, k)
    }
    /// B's background frame.
    pub fn background(&self) -> u64 {
        throw_seed(self.base, u64::MAX)
    }
    /// Camera A's triggered shot (sensor noise).
    pub fn shot(&self) -> u64 {
        throw_seed(self.base, u64::MAX - 1)
    }
    /// Camera A's triggered shot (the tracker's random edge subset).
    pub fn shot_tracker(&self) -> u64 {
        throw_seed(self.base, u64::MAX - 2)
    }
}

/// The render requests of B's background (no ball, at `t_background_s`) followed by
/// B's frames at `times` (each with the ball over its exposure). They show the gate
/// without the gripper, as the range experiment's gate is (in the loop the gripper
/// would be on its way to the catch, which frames rendered before the plan cannot show).
pub fn b_requests(
    b: &CameraBSpec,
    flight: &Flight,
    times: &[(u64, f64)],
    seeds: &BSeeds,
    t_background_s: f64,
) -> Vec<FrameRequest> {
    let camera = b.camera();
    let roi = b.roi.roi();
    let sensor = sensor_model(&b.sensor);
    let gripper = None;
    let mut out = Vec::with_capacity(times.len() + 1);
    out.push(FrameRequest {
        camera_name: "b".to_owned(),
        camera,
        roi,
        t_mid_s: t_background_s,
        ball: BallExposure::Absent,
        gripper_center_m: gripper,
        sensor,
        noise_seed: seeds.background(),
    });
    out.extend(times.iter().map(|&(k, t)| FrameRequest {
        camera_name: "b".to_owned(),
        camera,
        roi,
        t_mid_s: t,
        ball: ball_exposure(flight, t, &b.sensor),
        gripper_center_m: gripper,
        sensor,
        noise_seed: seeds.frame(k),
    }));
    out
}

/// Runs B's detector on each frame (after the background, first in `frames`).
pub fn detect_b(b: &CameraBSpec, frames: &[Frame]) -> Vec<BFrame> {
    let Some((bg, rest)) = frames.split_first() else {
        return Vec::new();
    };
    rest.iter()
        .map(|f| BFrame {
            t_s: f.t_mid_s,
            detection: detect_in_strip(f, bg, b.motion_threshold_dn),
        })
        .collect()
}

/// The passage time expected from the barrier speed (or the nominal speed) through the
/// predictor's flight model (eq. 3): where B's frames are rendered. Never the truth.
pub fn expected_passage_s(scene: &Scene, v0_measured_m_s: Option<f64>) -> Option<f64> {
    let l = &scene.launcher;
    let v0 = v0_measured_m_s.unwrap_or(l.speed_m_s * l.elevation_rad.cos() * l.azimuth_rad.cos());
    let model = catchbench_recorded::params::paper_estimator(scene)
        .params
        .flight();
    model
        .time_to_distance(v0, scene.gate.x_m - l.release_point_m[0])
        .map(|dt| l.release_time_s + dt)
}

/// Where the gate plane is in B's image, from B's camera and the scene's gate and
/// gantry centre.
pub fn plane_line(camera: &Camera, scene: &Scene) -> Option<PlaneLine> {
    let [y, z] = scene.gantry.center_m;
    PlaneLine::of(camera, Point3::new(scene.gate.x_m, y, z))
}
