//! The measured passage (Section II-A, V): camera B's trigger, and camera A's shot it
//! triggers, met with the gate plane.

use catchbench_camera::Frame;
use catchbench_predict::spatial;
use catchbench_render::{FrameRequest, Renderer};
use catchbench_vision::strip::find_trigger;
use catchbench_vision::{Hint, Tracker};

use super::rig::{self, ThrowRun, render_alone};
use super::track::TrackedA;
use super::{ThrowStages, timed};
use crate::BenchError;
use crate::camera_b::{detect_b, plane_line, widen_until_trigger};
use crate::record::StageTimes;

/// Camera A's shot triggered by camera B, asked of the renderer: the shot and its
/// background.
pub(super) struct PendingShot {
    t_s: f64,
    hint: Option<Hint>,
    requests: Vec<FrameRequest>,
}

impl rig::AsksFrames for PendingShot {
    fn take_requests(&mut self) -> Vec<FrameRequest> {
        std::mem::take(&mut self.requests)
    }
}

impl ThrowStages<'_> {
    /// Camera B's part of the measured passage (Section II-A, V): its frames, widened
    /// until they hold the trigger when they do not (this throw's own renders, rarely
    /// needed), its detections and the trigger; and when camera A's triggered shot is
    /// taken, if B triggered.
    pub(super) fn b_passage(
        &self,
        renderer: &mut Renderer,
        run: &mut ThrowRun,
        b_frames: Vec<Frame>,
    ) -> Result<(MeasuredPassage, Option<f64>), BenchError> {
        let s = self.schedule;
        let b_frames = match (s.b, s.t_expected_s) {
            (Some(b), Some(t)) if !b_frames.is_empty() => {
                render_alone(renderer, &mut run.clock, rig::render_b, |r| {
                    let flight = &self.physics.flight;
                    widen_until_trigger(r, self.scene, b, flight, &s.b_seeds, t, b_frames)
                })?
            }
            _ => b_frames,
        };
        let mut passage = MeasuredPassage {
            frames_b_rendered: b_frames.len().saturating_sub(1),
            ..MeasuredPassage::default()
        };
        let Some(b) = s.b else {
            return Ok((passage, None));
        };
        let b_obs = timed(&mut run.clock.render_b_s, || detect_b(b, &b_frames));
        passage.frames_b_detected = b_obs.iter().filter(|o| o.detection.is_some()).count();
        let b_true = b.camera();
        for (f, o) in b_frames.iter().skip(1).zip(&b_obs) {
            let mut row = self.truth_row(o.t_s, "b", &b_true);
            row.detected = o.detection.is_some();
            row.uv_px = o.detection.map(|d| [d.u_px, d.v_px]);
            row.radius_px = o.detection.map(|d| d.radius_px);
            run.log.observations.push(row);
            if self.keep_frames {
                run.log.frames.push(f.clone());
            }
        }
        let trigger = plane_line(&b_true, self.scene).and_then(|l| find_trigger(&b_obs, &l));
        let Some(tr) = trigger else {
            return Ok((passage, None));
        };
        let t_shot = tr.t_frame_s + b.trigger_latency_s;
        passage.t_trigger_s = Some(tr.t_frame_s);
        passage.t_pass_meas_s = tr.t_cross_s;
        passage.t_shot_a_s = Some(t_shot);
        Ok((passage, Some(t_shot)))
    }

    /// Camera A's shot at `t_shot_s` and its background (without the gripper, as B's
    /// frames; crops around the hint in window mode), to be rendered.
    pub(super) fn shot_request(
        &self,
        t_shot_s: f64,
        tracked: &TrackedA,
        clock: &mut StageTimes,
    ) -> PendingShot {
        let s = self.schedule;
        let hint = timed(&mut clock.estimators_s, || {
            self.hinter.at(t_shot_s, &tracked.detections)
        });
        let roi = match (s.window_half_px, hint.as_ref().and_then(|h| h.center_px)) {
            (Some(half), Some(_)) => self.window(half, hint.as_ref()),
            _ => self.shots.full(),
        };
        let shots = self.shots.without_gripper();
        PendingShot {
            t_s: t_shot_s,
            hint,
            requests: vec![
                shots.request(t_shot_s, true, s.b_seeds.shot(), roi),
                shots.request(s.t_launch_s, false, s.a_background_seed, roi),
            ],
        }
    }

    /// The triggered shot tracked (`rendered`: its frames), and its ray met with the gate
    /// plane: the measured passage [y, z], m.
    pub(super) fn shot_taken(
        &self,
        shot: PendingShot,
        rendered: Vec<Frame>,
        tracker: &mut Tracker,
        run: &mut ThrowRun,
    ) -> Result<Option<[f64; 2]>, BenchError> {
        let s = self.schedule;
        let mut rendered = rendered.into_iter();
        let (Some(frame), Some(bg), Some(h)) =
            (rendered.next(), rendered.next(), shot.hint.as_ref())
        else {
            return Ok(None);
        };
        let d = timed(&mut run.clock.tracker_s, || {
            tracker.detect(&frame, &bg, h, s.b_seeds.shot_tracker())
        })?;
        let d = s.a_errors.with_centre_error(s.a_times_s.len(), d);
        let measured = d.and_then(|d| {
            spatial::spatial_position(self.cal_cam, d.u_px, d.v_px, self.scene.gate.x_m).ok()
        });
        let mut row = self.truth_row(shot.t_s, "a_shot", &self.shots.camera);
        row.detected = d.is_some();
        row.uv_px = d.map(|d| [d.u_px, d.v_px]);
        row.confidence = d.map(|d| d.confidence);
        row.radius_px = d.map(|d| d.radius_px);
        row.est_m = measured;
        run.log.observations.push(row);
        if self.keep_frames {
            run.log.frames.push(Frame {
                camera: "a_shot".to_owned(),
                ..frame
            });
        }
        Ok(measured.map(|p| [p[1], p[2]]))
    }
}

/// What camera B and camera A's triggered shot measured of one passage.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct MeasuredPassage {
    pub(super) frames_b_rendered: usize,
    pub(super) frames_b_detected: usize,
    pub(super) t_trigger_s: Option<f64>,
    pub(super) t_shot_a_s: Option<f64>,
    pub(super) t_pass_meas_s: Option<f64>,
    /// [y, z], m.
    pub(super) pass_meas_m: Option<[f64; 2]>,
}
