//! Everything decided before the first frame of a throw (`Schedule`): camera A's frame
//! times and noise seeds, what happens to its frames on their way (`FrameErrors`), its
//! pose and light, and camera B's window around the expected passage.

use catchbench_render::FrameRequest;
use catchbench_scene::{CameraBSpec, GantryPolicy, Scene};
use catchbench_study::{Stream, stream};
use catchbench_vision::Detection;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use super::{PhysicsThrow, ThrowOptions};
use crate::camera_b::{BSeeds, b_frame_times, b_requests, expected_passage_s};
use crate::faults::Lighting;

/// Frame exposure mid-times of camera A, from release until `t_end_s`.
pub fn frame_times(scene: &Scene, t_end_s: f64) -> Vec<f64> {
    let cam = &scene.cameras.a;
    let t0 = scene.launcher.release_time_s + cam.first_frame_after_release_s;
    let period = 1.0 / cam.fps;
    (0..)
        .map(|k| t0 + k as f64 * period)
        .take_while(|t| *t <= t_end_s)
        .take(10_000)
        .collect()
}

/// The noise seeds of camera A's background frame and of its first `frames` frames of
/// throw `seed`, in time order: the draws of the throw's sensor stream, the background's
/// first.
pub(crate) fn camera_a_seeds(seed: u64, frames: usize) -> (u64, Vec<u64>) {
    let mut sensor_rng = stream(seed, Stream::Sensor);
    let background: u64 = sensor_rng.random();
    (
        background,
        (0..frames).map(|_| sensor_rng.random()).collect(),
    )
}

/// Everything decided before the first frame of a throw, from the scene, the seed and
/// the barrier speed: camera A's frame times and noise seeds, what happens to its frames
/// on their way (lost frames, timestamp errors), its pose (bumped or not) and its light
/// (a step, a flicker), whether only the tracker's windows are rendered, and camera B's
/// window around the passage expected from the barrier speed (never the truth), on B's
/// own seeds.
pub(super) struct Schedule<'s> {
    /// Release (the device's trigger), s.
    pub(super) t_launch_s: f64,
    /// The deadline: when the `paper` policy commands the gantry, s.
    pub(super) deadline_s: f64,
    /// The last re-plan the `replan` policy may send, s (none: up to the passage).
    pub(super) replan_until_s: Option<f64>,
    /// Camera A's latency: a frame's detection arrives this much after its exposure's
    /// mid-time, s.
    pub(super) latency_s: f64,
    /// The light barriers' speed.
    pub(super) v0_measured_m_s: Option<f64>,
    /// Camera A's exposure mid-times.
    pub(super) a_times_s: Vec<f64>,
    /// Camera A's background frame's noise seed (the first draw of the sensor stream).
    pub(super) a_background_seed: u64,
    /// Camera A's frames' noise seeds, in time order.
    pub(super) a_frame_seeds: Vec<u64>,
    /// Camera A's tracker: one seed per frame (its random subset of edge points).
    pub(super) a_tracker_seeds: Vec<u64>,
    /// What happens to camera A's frames on their way to the estimators: lost frames,
    /// timestamp errors, the centre error of real images.
    pub(super) a_errors: FrameErrors,
    /// Camera A's pose for this throw's frames (bumped after its calibration, if so).
    pub(super) a_pose: catchbench_camera::Pose,
    /// The light camera A's scene gets during this throw (a step, a flicker).
    pub(super) a_lighting: Lighting,
    /// Half the tracker's window, px, when only the windows are rendered.
    pub(super) window_half_px: Option<u32>,
    /// Camera B, when it observes the passage.
    pub(super) b: Option<&'s CameraBSpec>,
    /// B's and camera A's triggered shot's seeds.
    pub(super) b_seeds: BSeeds,
    /// The passage time expected from the barrier speed, s.
    pub(super) t_expected_s: Option<f64>,
    /// B's background and its window's frames (empty without B or an expected time).
    pub(super) b_requests: Vec<FrameRequest>,
}

impl<'s> Schedule<'s> {
    pub(super) fn new(
        scene: &'s Scene,
        seed: u64,
        physics: &PhysicsThrow,
        opts: ThrowOptions,
    ) -> Self {
        let t_launch_s = scene.launcher.release_time_s;
        let deadline_s = t_launch_s + scene.gantry.deadline_s;
        let replan_until_s = scene.gantry.replan_until_s.map(|t| t_launch_s + t);
        let latency_s = scene.camera_a_latency_s();
        let flight = &physics.flight;
        // Frames no stage uses are not rendered (unless asked for until the pass):
        // those whose detection would arrive after the policy's last command.
        let last_use_s = match scene.gantry.policy {
            GantryPolicy::Paper | GantryPolicy::Oracle => Some(deadline_s),
            GantryPolicy::Replan => replan_until_s,
        };
        let t_end = match (opts.frames_until_pass, last_use_s, flight.gate()) {
            (false, Some(t), _) => t - latency_s,
            (_, _, Some(g)) => g.t_s,
            _ => flight.states().last().map_or(deadline_s, |s| s.t_s),
        };
        let a_times_s = frame_times(scene, t_end);
        let (a_background_seed, a_frame_seeds) = camera_a_seeds(seed, a_times_s.len());
        let mut tracker_rng = stream(seed, Stream::Tracker);
        let a_tracker_seeds = a_times_s.iter().map(|_| tracker_rng.random()).collect();
        let a_errors = FrameErrors::draw(scene, seed, a_times_s.len());
        let a_pose = bumped_pose(&scene.cameras.a, seed);
        let a_lighting = Lighting::draw(scene, seed);
        let v0_measured_m_s = physics.barriers.speed_m_s(scene.barriers.spacing_m);
        let b = scene.cameras.b.as_ref().filter(|b| b.observe_passage);
        let b_seeds = BSeeds::new(seed);
        let t_expected_s = expected_passage_s(scene, v0_measured_m_s);
        let b_requests = match (b, t_expected_s) {
            (Some(b), Some(t)) => {
                b_requests(b, flight, &b_frame_times(scene, b, t), &b_seeds, t_launch_s)
            }
            _ => Vec::new(),
        };
        Self {
            t_launch_s,
            deadline_s,
            replan_until_s,
            latency_s,
            v0_measured_m_s,
            a_times_s,
            a_background_seed,
            a_frame_seeds,
            a_tracker_seeds,
            a_errors,
            a_pose,
            a_lighting,
            window_half_px: scene.tracker.roi_half_size_px.filter(|_| opts.render_roi),
            b,
            b_seeds,
            t_expected_s,
            b_requests,
        }
    }
}

/// Camera A's true pose in throw `seed`: the scene's, bumped after the calibration by the
/// known offset (`bump_deg`, `bump_mm`) and a per-throw draw (`bump_sd_deg`, `_mm`).
fn bumped_pose(cam: &catchbench_scene::CameraSpec, seed: u64) -> catchbench_camera::Pose {
    let mut pose = cam.pose;
    let [dyaw, dpitch, droll] = cam.bump_deg.unwrap_or([0.0; 3]);
    let mut shift_mm = cam.bump_mm.unwrap_or([0.0; 3]);
    let mut angles_deg = [dyaw, dpitch, droll];
    let sd_deg = cam.bump_sd_deg.filter(|&v| v > 0.0);
    let sd_mm = cam.bump_sd_mm.filter(|&v| v > 0.0);
    if sd_deg.is_some() || sd_mm.is_some() {
        let mut rng = stream(seed, Stream::CameraBump);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        // Always six draws, in a fixed order, whichever SD is set.
        let draws: [f64; 6] = std::array::from_fn(|_| normal());
        for i in 0..3 {
            angles_deg[i] += sd_deg.unwrap_or(0.0) * draws[i];
            shift_mm[i] += sd_mm.unwrap_or(0.0) * draws[3 + i];
        }
    }
    pose.yaw_rad += angles_deg[0].to_radians();
    pose.pitch_rad += angles_deg[1].to_radians();
    pose.roll_rad += angles_deg[2].to_radians();
    for (p, d) in pose.position_m.iter_mut().zip(shift_mm) {
        *p += d * 1e-3;
    }
    pose
}

/// What happens to camera A's frames between the sensor and the estimators, drawn for
/// every frame of a throw, each from its own stream, and only where the scene sets it
/// (an empty list: it never happens).
#[derive(Debug, Default)]
pub(super) struct FrameErrors {
    /// Whether frame k is lost before it reaches the PC (`cameras.a.drop_probability`).
    dropped: Vec<bool>,
    /// The PC's timestamp error of frame k, s (`cameras.a.timestamp_jitter_sd_s`).
    stamp_error_s: Vec<f64>,
    /// The error a real image adds to detection k's centre, px [u, v]
    /// (`tracker.centre_noise_px`): one per frame, then the triggered shot's.
    centre_error_px: Vec<[f64; 2]>,
}

/// `n` draws of `draw(value, rng)` from stream `which` of throw `seed` when `value` is
/// set and positive; none otherwise.
fn per_frame<T>(
    value: Option<f64>,
    seed: u64,
    which: Stream,
    n: usize,
    mut draw: impl FnMut(f64, &mut rand_chacha::ChaCha8Rng) -> T,
) -> Vec<T> {
    match value.filter(|&v| v > 0.0) {
        Some(v) => {
            let mut rng = stream(seed, which);
            (0..n).map(|_| draw(v, &mut rng)).collect()
        }
        None => Vec::new(),
    }
}

impl FrameErrors {
    fn draw(scene: &Scene, seed: u64, frames: usize) -> Self {
        let a = &scene.cameras.a;
        let normal = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        Self {
            dropped: per_frame(
                a.drop_probability,
                seed,
                Stream::FrameDrop,
                frames,
                |p, r| r.random::<f64>() < p,
            ),
            stamp_error_s: per_frame(
                a.timestamp_jitter_sd_s,
                seed,
                Stream::TimestampJitter,
                frames,
                |sd, r| sd * normal(r),
            ),
            centre_error_px: per_frame(
                scene.tracker.centre_noise_px,
                seed,
                Stream::CentreNoise,
                frames + 1,
                |sd, r| [sd * normal(r), sd * normal(r)],
            ),
        }
    }

    pub(super) fn is_dropped(&self, k: usize) -> bool {
        self.dropped.get(k).copied().unwrap_or(false)
    }

    /// The time the PC stamps on frame k, exposed at `t_s`.
    pub(super) fn stamped(&self, k: usize, t_s: f64) -> f64 {
        t_s + self.stamp_error_s.get(k).copied().unwrap_or(0.0)
    }

    /// Detection `k` (camera A's frame k; the triggered shot after the last frame) with
    /// the centre error a real image adds.
    pub(super) fn with_centre_error(&self, k: usize, d: Option<Detection>) -> Option<Detection> {
        let d = d?;
        let Some(e) = self.centre_error_px.get(k) else {
            return Some(d);
        };
        Some(Detection {
            u_px: d.u_px + e[0],
            v_px: d.v_px + e[1],
            ..d
        })
    }
}
