//! One closed-loop throw, and a batch of them in lockstep (`lockstep`). The stages, one
//! file each, in the order the set-up runs them: the physics (`launch`: the device's
//! release, the flight, the light barriers); everything decided before the first frame
//! (`schedule`); camera A's render requests (`shots`) and its frames tracked with the
//! predictor's hints (`track`); the estimators' predictions and the gantry's plans under
//! the scene's policy (`plan`); camera B's trigger and camera A's triggered shot, the
//! measured passage (`passage`); the verdict (`verdict`); and the throw's outcome, its
//! log and the gantry's trace (`outcome`).

mod launch;
mod lockstep;
mod outcome;
mod passage;
mod plan;
mod rig;
mod schedule;
mod shots;
mod track;
mod verdict;

use catchbench_camera::{Camera, Point3};
use catchbench_predict::Estimator;
use catchbench_render::Renderer;
use catchbench_scene::Scene;

use crate::BenchError;
use crate::blame::blame_fault_events;
pub use crate::record::{
    EstimatorInputs, GantryRow, MissReason, ObservationRow, StageTimes, ThrowOutcome, ThrowRecord,
};
use catchbench_recorded::params::estimator_of;

pub(crate) use launch::nominal_direction;
pub use launch::{PhysicsThrow, physics_throw};
pub(crate) use plan::one_move;
use schedule::Schedule;
pub(crate) use schedule::camera_a_seeds;
pub use schedule::frame_times;
pub(crate) use shots::{CameraAShots, gripper_home};
use track::Hinter;
pub(crate) use verdict::{measured_error, verdict};

/// Options of one throw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrowOptions {
    /// Keep the rendered frames in the outcome (for `--frames`).
    pub keep_frames: bool,
    /// Render frames until the ball crosses the plane (true), or only until the deadline.
    pub frames_until_pass: bool,
    /// Render only the tracker's search window of each frame (and of the background)
    /// instead of full frames. The tracker reads exactly these pixels and the sensor
    /// noise is keyed by sensor pixel, so the detections are the same; it is much faster.
    pub render_roi: bool,
}

impl ThrowOptions {
    /// How a study runs its throws: only the tracker's windows, frames until the policy's
    /// last use of them, none kept.
    pub const STUDY: Self = Self {
        keep_frames: false,
        frames_until_pass: false,
        render_roi: true,
    };
}

impl Default for ThrowOptions {
    fn default() -> Self {
        Self {
            keep_frames: false,
            frames_until_pass: true,
            render_roi: false,
        }
    }
}

/// Runs `f`, adding its wall-clock time to `acc`.
fn timed<T>(acc: &mut f64, f: impl FnOnce() -> T) -> T {
    let t0 = std::time::Instant::now();
    let out = f();
    *acc += t0.elapsed().as_secs_f64();
    out
}

fn point(p: [f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2])
}

/// Runs one closed-loop throw of `scene` with `seed` and the scene's estimator.
pub fn run_throw(
    scene: &Scene,
    seed: u64,
    renderer: &mut Renderer,
    opts: ThrowOptions,
) -> Result<ThrowOutcome, BenchError> {
    let est = estimator_of(scene, scene.predictor.estimator);
    run_throw_estimators(scene, seed, renderer, opts, &[est])
}

/// Runs one closed-loop throw and evaluates several estimators on the very same
/// detections (paired: same physics, frames and tracking). The outcome's records come
/// in the order of `estimators`; its gantry trace is the first estimator's.
///
/// The stages, in the order the real set-up runs them: the physics (launch, flight,
/// light barriers: the only ground truth, kept for the records); the schedule of both
/// cameras' frames and their noise seeds; camera A's frames tracked one by one with the
/// predictor's hints; camera B's trigger and camera A's triggered shot (the measured
/// passage); and, at the deadline, each estimator's prediction, the gantry's move and
/// the verdict.
///
/// A miss in a throw where a fault event happened (frames lost, a late barrier edge, a
/// step of the lighting) is blamed on the first event without which the same throw is
/// caught: that throw is run again for the missing estimator (`faults`).
pub fn run_throw_estimators(
    scene: &Scene,
    seed: u64,
    renderer: &mut Renderer,
    opts: ThrowOptions,
    estimators: &[Box<dyn Estimator>],
) -> Result<ThrowOutcome, BenchError> {
    run_throw_batch(scene, &[seed], renderer, opts, estimators)?
        .pop()
        .ok_or_else(|| BenchError::Scene {
            scene: scene.name.clone(),
            reason: "the throw gave no outcome".to_owned(),
        })
}

/// [`run_throw_estimators`] for a batch of throws, one per seed, in lockstep: each
/// stage runs for every throw of the batch before the next, and every render it needs
/// goes to the renderer in one submission (`lockstep`). The outcomes come in the order
/// of `seeds`, each the same as its throw run alone. A throw whose miss is blamed on a
/// fault event is run again alone.
pub fn run_throw_batch(
    scene: &Scene,
    seeds: &[u64],
    renderer: &mut Renderer,
    opts: ThrowOptions,
    estimators: &[Box<dyn Estimator>],
) -> Result<Vec<ThrowOutcome>, BenchError> {
    let mut outcomes = lockstep::run_closed_loop(scene, seeds, renderer, opts, estimators)?;
    let rerun_opts = ThrowOptions {
        keep_frames: false,
        ..opts
    };
    for (outcome, &seed) in outcomes.iter_mut().zip(seeds) {
        blame_fault_events(scene, &mut outcome.records, |without, i| {
            let one = std::slice::from_ref(&estimators[i]);
            let again = lockstep::run_closed_loop(without, &[seed], renderer, rerun_opts, one)?;
            let caught = again
                .first()
                .and_then(ThrowOutcome::record)
                .is_some_and(|r| r.caught);
            Ok::<bool, BenchError>(caught)
        })?;
    }
    Ok(outcomes)
}

/// Refuses what the loop cannot run: no estimator, or an object the renderer and the
/// tracker do not handle.
fn check_throwable(scene: &Scene, estimators: &[Box<dyn Estimator>]) -> Result<(), BenchError> {
    let reason = if estimators.is_empty() {
        "no estimator to evaluate".to_owned()
    } else if !scene.object.kind.is_sphere() {
        format!(
            "the renderer and the tracker handle spheres only, not a {:?}; `catchbench range` simulates its flights",
            scene.object.kind
        )
    } else {
        return Ok(());
    };
    Err(BenchError::Scene {
        scene: scene.name.clone(),
        reason,
    })
}

/// What a throw's stages read: the scene, the throw's physics (ground truth, for the
/// records only), its schedule, camera A's shots, the hints and the calibrated camera.
struct ThrowStages<'a> {
    scene: &'a Scene,
    physics: &'a PhysicsThrow,
    schedule: &'a Schedule<'a>,
    shots: &'a CameraAShots<'a>,
    hinter: &'a Hinter<'a>,
    cal_cam: &'a Camera,
    seed: u64,
    keep_frames: bool,
}

impl ThrowStages<'_> {
    fn no_frame(&self, reason: String) -> BenchError {
        BenchError::Scene {
            scene: self.scene.name.clone(),
            reason,
        }
    }
}
