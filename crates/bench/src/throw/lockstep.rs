//! A batch of throws in lockstep: each stage of the loop runs for every throw of the
//! batch before the next, and every render the stage needs goes to the renderer in one
//! submission (camera B's next strip of every throw still looking for its trigger;
//! camera A's frame k of every throw and every lane; the triggered shots). A batch of
//! one is one throw. Each request's pixels depend on that request alone, and each
//! throw's stages see only that throw's frames, so a throw's record is the same in any
//! batch.

use catchbench_camera::Frame;
use catchbench_predict::Estimator;
use catchbench_render::{FrameRequest, Renderer};
use catchbench_scene::Scene;
use catchbench_vision::Tracker;

use super::launch::{PhysicsThrow, physics_throw};
use super::passage::MeasuredPassage;
use super::plan::Motion;
use super::rig::{GripperPath, Rig, ThrowRun, render_a, render_b};
use super::schedule::Schedule;
use super::shots::{CameraAShots, gripper_home};
use super::track::{Hinter, TrackedA};
use super::{ThrowOptions, ThrowOutcome, ThrowStages, check_throwable, timed};
use crate::BenchError;
use crate::calibration::camera_a_for_loop;
use crate::camera_b::UntilTrigger;
use catchbench_recorded::params::tracker_params;

/// Closed-loop throws of `scene`, one per seed, in lockstep; each record carries the
/// events that happened in its throw. The outcomes come in the order of `seeds`.
pub(super) fn run_closed_loop(
    scene: &Scene,
    seeds: &[u64],
    renderer: &mut Renderer,
    opts: ThrowOptions,
    estimators: &[Box<dyn Estimator>],
) -> Result<Vec<ThrowOutcome>, BenchError> {
    check_throwable(scene, estimators)?;
    let mut runs: Vec<ThrowRun> = seeds.iter().map(|_| ThrowRun::default()).collect();
    let physics = seeds
        .iter()
        .zip(&mut runs)
        .map(|(&seed, run)| timed(&mut run.clock.physics_s, || physics_throw(scene, seed)))
        .collect::<Result<Vec<PhysicsThrow>, BenchError>>()?;
    let schedules: Vec<Schedule> = seeds
        .iter()
        .zip(&physics)
        .map(|(&seed, p)| Schedule::new(scene, seed, p, opts))
        .collect();
    let home = scene.cameras.a.sees_gripper.then(|| gripper_home(scene));
    let shots: Vec<CameraAShots> = physics
        .iter()
        .zip(&schedules)
        .map(|(p, s)| {
            CameraAShots::new(scene, &p.flight, home)
                .seen_from(s.a_pose)
                .lit_by(s.a_lighting)
        })
        .collect();
    let a = &scene.cameras.a.intrinsics;
    let mut rig = Rig {
        scene,
        renderer,
        tracker: Tracker::new(a.width_px, a.height_px, tracker_params(scene)),
    };
    let b_frames = render_b_until_trigger(scene, &schedules, &mut rig, &mut runs)?;
    // The calibrated camera (Section IV-A), never the renderer's ground truth.
    let cal_cam = camera_a_for_loop(scene, rig.renderer.context())?;
    let hinters: Vec<Hinter> = schedules
        .iter()
        .map(|s| Hinter::new(scene, &cal_cam, s.v0_measured_m_s))
        .collect();
    let throws: Vec<ThrowStages> = (0..seeds.len())
        .map(|i| ThrowStages {
            scene,
            physics: &physics[i],
            schedule: &schedules[i],
            shots: &shots[i],
            hinter: &hinters[i],
            cal_cam: &cal_cam,
            seed: seeds[i],
            keep_frames: opts.keep_frames,
        })
        .collect();
    render_a_upfront(&throws, &mut rig, &mut runs)?;
    let chains = track_and_move(&throws, &mut rig, &mut runs, estimators)?;
    let firsts = throws
        .iter()
        .zip(&chains)
        .map(|(throw, c)| {
            c.first()
                .map(|(tracked, _)| tracked.clone())
                .ok_or_else(|| throw.no_frame("no estimator".to_owned()))
        })
        .collect::<Result<Vec<TrackedA>, BenchError>>()?;
    let passages = measure_passages(&throws, &mut rig, &mut runs, b_frames, &firsts)?;
    Ok(throws
        .iter()
        .zip(runs)
        .zip(chains)
        .zip(passages)
        .zip(firsts)
        .map(|((((throw, run), chains), passage), first)| {
            throw.outcome(run, chains, &passage, first, estimators)
        })
        .collect())
}

/// Camera B's strips of every throw as far as its trigger needs (its background, then
/// frame by frame): each round renders the next strips of all throws still looking for
/// their trigger in one submission. A throw without camera B gets none.
fn render_b_until_trigger(
    scene: &Scene,
    schedules: &[Schedule],
    rig: &mut Rig,
    runs: &mut [ThrowRun],
) -> Result<Vec<Vec<Frame>>, BenchError> {
    let mut strips: Vec<Option<UntilTrigger>> = schedules
        .iter()
        .map(|s| {
            s.b.filter(|_| !s.b_requests.is_empty())
                .map(|b| UntilTrigger::new(scene, b, &s.b_requests))
        })
        .collect();
    loop {
        let requests: Vec<Vec<FrameRequest>> = strips
            .iter()
            .map(|s| s.as_ref().map_or_else(Vec::new, |s| s.next().to_vec()))
            .collect();
        if requests.iter().all(Vec::is_empty) {
            break;
        }
        let frames = rig.render_shared(runs, requests, render_b)?;
        for ((strip, frames), run) in strips.iter_mut().zip(frames).zip(runs.iter_mut()) {
            if let Some(strip) = strip.as_mut().filter(|_| !frames.is_empty()) {
                timed(&mut run.clock.render_b_s, || strip.take(frames));
            }
        }
    }
    Ok(strips
        .into_iter()
        .map(|s| s.map_or_else(Vec::new, UntilTrigger::into_frames))
        .collect())
}

/// Camera A's frames rendered before tracking (full-frame mode), every throw's in one
/// submission.
fn render_a_upfront(
    throws: &[ThrowStages],
    rig: &mut Rig,
    runs: &mut [ThrowRun],
) -> Result<(), BenchError> {
    let requests = throws.iter().map(ThrowStages::upfront_requests).collect();
    let frames = rig.render_shared(runs, requests, render_a)?;
    for ((throw, run), frames) in throws.iter().zip(runs.iter_mut()).zip(frames) {
        run.upfront = throw.upfront(frames)?;
    }
    Ok(())
}

/// Camera A tracked in every throw, for each estimator, and each estimator's gantry
/// moves ([`ThrowStages::lanes`] says which frames the estimators share).
fn track_and_move(
    throws: &[ThrowStages],
    rig: &mut Rig,
    runs: &mut [ThrowRun],
    estimators: &[Box<dyn Estimator>],
) -> Result<Vec<Vec<(TrackedA, Motion)>>, BenchError> {
    let mut plans: Vec<_> = throws.iter().map(|t| t.plans(estimators)).collect();
    let mut lanes: Vec<Vec<Box<GripperPath>>> = throws
        .iter()
        .zip(&mut plans)
        .map(|(throw, plans)| throw.lanes(plans, estimators))
        .collect();
    let tracked = track_camera_a(throws, rig, runs, &mut lanes)?;
    // The lanes borrow the plans: done with them, the plans finish.
    drop(lanes);
    Ok(throws
        .iter()
        .zip(plans)
        .zip(tracked)
        .zip(runs.iter_mut())
        .map(|(((throw, plans), tracked), run)| {
            throw.finish_plans(plans, tracked, &mut run.clock, estimators)
        })
        .collect())
}

/// Camera A's frames of every throw, in lockstep: frame k of every throw and every
/// lane is rendered in one submission, then each is tracked with only its pixels, its
/// time and the hint from the detections its lane had by then. Lane `i` of a throw has
/// its gripper where `lanes[i](t, its detections so far, clock)` says.
fn track_camera_a(
    throws: &[ThrowStages],
    rig: &mut Rig,
    runs: &mut [ThrowRun],
    lanes: &mut [Vec<Box<GripperPath>>],
) -> Result<Vec<Vec<TrackedA>>, BenchError> {
    let mut tracked: Vec<Vec<TrackedA>> = lanes
        .iter()
        .map(|l| vec![TrackedA::default(); l.len()])
        .collect();
    let frames = throws
        .iter()
        .map(|t| t.schedule.a_times_s.len())
        .max()
        .unwrap_or(0);
    for k in 0..frames {
        let mut pending: Vec<_> = throws
            .iter()
            .zip(runs.iter_mut())
            .zip(lanes.iter_mut())
            .zip(&mut tracked)
            .map(|(((throw, run), lanes), seen)| throw.frame_k(k, run, lanes, seen))
            .collect();
        let rendered = rig.render_asked(runs, &mut pending)?;
        let each = throws.iter().zip(runs.iter_mut()).zip(&mut tracked);
        for (((throw, run), seen), (frame, rendered)) in each.zip(pending.into_iter().zip(rendered))
        {
            if let Some(frame) = frame {
                throw.track_frame_k(frame, rendered, &mut rig.tracker, run, seen)?;
            }
        }
    }
    Ok(tracked)
}

/// Camera B's trigger in every throw (the few throws whose strips must be widened
/// render those alone), then camera A's triggered shots of all throws in one
/// submission: the measured passages.
fn measure_passages(
    throws: &[ThrowStages],
    rig: &mut Rig,
    runs: &mut [ThrowRun],
    b_frames: Vec<Vec<Frame>>,
    tracked: &[TrackedA],
) -> Result<Vec<MeasuredPassage>, BenchError> {
    let mut passages = Vec::with_capacity(throws.len());
    let mut shots = Vec::with_capacity(throws.len());
    for (((throw, run), b_frames), tracked) in throws
        .iter()
        .zip(runs.iter_mut())
        .zip(b_frames)
        .zip(tracked)
    {
        let (passage, t_shot_s) = throw.b_passage(rig.renderer, run, b_frames)?;
        passages.push(passage);
        shots.push(t_shot_s.map(|t| throw.shot_request(t, tracked, &mut run.clock)));
    }
    let rendered = rig.render_asked(runs, &mut shots)?;
    let each = throws.iter().zip(runs.iter_mut()).zip(&mut passages);
    for (((throw, run), passage), (shot, rendered)) in each.zip(shots.into_iter().zip(rendered)) {
        if let Some(shot) = shot {
            passage.pass_meas_m = throw.shot_taken(shot, rendered, &mut rig.tracker, run)?;
        }
    }
    Ok(passages)
}
