//! Camera A tracked frame by frame: the tracker's hints from the detections that had
//! arrived (`Hinter`), each lane's frame k (`FrameK`), its detection and its row in the
//! throw's log.

use catchbench_camera::{Camera, Frame};
use catchbench_predict::{Measurements, PaperEstimator, PixelObservation, spatial};
use catchbench_render::FrameRequest;
use catchbench_scene::Scene;
use catchbench_vision::{Detection, Hint, Tracker};

use super::rig::{self, GripperPath, ThrowRun};
use super::shots::LaneShot;
use super::{ThrowStages, nominal_direction, point, timed};
use crate::BenchError;
use crate::record::ObservationRow;
use catchbench_recorded::params::paper_estimator;

/// The tracker's hints (Section IV-B): where the paper's predictor expects the ball at
/// a time from the detections that had arrived by then, and how large it looks there.
pub(super) struct Hinter<'a> {
    model: PaperEstimator,
    camera: &'a Camera,
    t_launch_s: f64,
    latency_s: f64,
    /// The barrier speed, else the nominal speed.
    v0_m_s: Option<f64>,
    nominal_dir: [f64; 3],
    radius_m: f64,
}

impl<'a> Hinter<'a> {
    pub(super) fn new(scene: &Scene, camera: &'a Camera, v0_measured_m_s: Option<f64>) -> Self {
        let l = &scene.launcher;
        Self {
            model: paper_estimator(scene),
            camera,
            t_launch_s: l.release_time_s,
            latency_s: scene.camera_a_latency_s(),
            v0_m_s: v0_measured_m_s.or(Some(
                l.speed_m_s * l.elevation_rad.cos() * l.azimuth_rad.cos(),
            )),
            nominal_dir: nominal_direction(scene),
            radius_m: scene.object.radius_m,
        }
    }

    /// The hint at `t_s` from the `detections` that had arrived by then.
    pub(super) fn at(&self, t_s: f64, detections: &[PixelObservation]) -> Option<Hint> {
        let known = arrived_by(detections, t_s, self.latency_s);
        let c = point(self.expected_m(t_s, &known)?);
        Some(Hint {
            radius_px: self.camera.apparent_radius_px(&c, self.radius_m).ok()?,
            center_px: Some(self.camera.project(&c).ok()?),
        })
    }
}

impl Hinter<'_> {
    /// Where the paper's predictor expects the ball at `t_s` from `known` detections
    /// (none: along the nominal direction at the barrier speed), m.
    pub(super) fn expected_m(&self, t_s: f64, known: &[PixelObservation]) -> Option<[f64; 3]> {
        let m = Measurements {
            t_launch_s: self.t_launch_s,
            v0_m_s: self.v0_m_s,
            detections: known,
            barrier_times_s: None,
        };
        self.model
            .expected_position(self.camera, &m, t_s, self.nominal_dir)
            .ok()
    }
}

/// The detections that had arrived by `t_s`: each arrives `latency_s` after its
/// exposure's mid-time (camera A's processing latency).
pub(super) fn arrived_by(
    detections: &[PixelObservation],
    t_s: f64,
    latency_s: f64,
) -> Vec<PixelObservation> {
    detections
        .iter()
        .copied()
        .filter(|d| d.t_s + latency_s <= t_s)
        .collect()
}

/// Camera A's tracking: its detections in time order, and how many frames it had.
#[derive(Clone, Debug, Default)]
pub(super) struct TrackedA {
    pub(super) detections: Vec<PixelObservation>,
    pub(super) frames_rendered: usize,
    /// Frames lost on the way to the PC (`cameras.a.drop_probability`).
    pub(super) dropped: usize,
    /// Frames in which the ball's centre was behind the gripper (the true camera's view).
    pub(super) hidden: usize,
}

/// Camera A's frame k of one throw, for each of its lanes: the hints and grippers, the
/// frames already at hand and the requests for the others.
pub(super) struct FrameK {
    k: usize,
    pub(super) t_s: f64,
    tracker_seed: u64,
    hints: Vec<Option<Hint>>,
    pub(super) grippers: Vec<Option<[f64; 3]>>,
    /// By lane, in full-frame mode: the frame rendered up front, where its gripper is
    /// the one drawn there (else rendered now).
    pub(super) ready: Vec<Option<Frame>>,
    /// By lane, in window mode: how its frame is had (`LaneShot`).
    pub(super) lane_shots: Vec<LaneShot>,
    requests: Vec<FrameRequest>,
}

impl rig::AsksFrames for FrameK {
    fn take_requests(&mut self) -> Vec<FrameRequest> {
        std::mem::take(&mut self.requests)
    }
}

impl ThrowStages<'_> {
    /// Whether the ball's centre at `t_s` is behind the gripper at `gripper` as the true
    /// camera A sees it: the line of sight to it crosses the gripper's disc (in the plane
    /// of its centre) between the camera and the ball.
    fn ball_behind(&self, gripper: Option<[f64; 3]>, t_s: f64) -> bool {
        let Some(g) = gripper else {
            return false;
        };
        let eye = self.shots.camera.pose.position_m;
        let ball = self.physics.flight.state_at(t_s).position_m;
        let dx = ball[0] - eye[0];
        let s = (g[0] - eye[0]) / dx;
        if !(dx.abs() > 1e-9 && s > 0.0 && s < 1.0) {
            return false;
        }
        let y = eye[1] + s * (ball[1] - eye[1]);
        let z = eye[2] + s * (ball[2] - eye[2]);
        (y - g[1]).hypot(z - g[2]) <= self.scene.gantry.gripper_radius_m
    }

    /// Camera A's frame `k` for each lane, its hint from the detections that lane had by
    /// then and its gripper where the lane says. None past this throw's last frame, or
    /// when the frame is lost on the way to the PC (the tracker never sees it: logged
    /// and counted).
    pub(super) fn frame_k(
        &self,
        k: usize,
        run: &mut ThrowRun,
        lanes: &mut [Box<GripperPath>],
        tracked: &mut [TrackedA],
    ) -> Option<FrameK> {
        let s = self.schedule;
        let t_s = *s.a_times_s.get(k)?;
        let frame_seed = *s.a_frame_seeds.get(k)?;
        let tracker_seed = *s.a_tracker_seeds.get(k)?;
        if s.a_errors.is_dropped(k) {
            run.log.observations.push(self.a_row(t_s, None));
            for lane in tracked {
                lane.dropped += 1;
            }
            return None;
        }
        let mut hints = Vec::with_capacity(lanes.len());
        let mut grippers = Vec::with_capacity(lanes.len());
        for (lane, seen) in lanes.iter_mut().zip(tracked.iter()) {
            hints.push(timed(&mut run.clock.estimators_s, || {
                self.hinter.at(t_s, &seen.detections)
            }));
            grippers.push(lane(t_s, &seen.detections, &mut run.clock));
        }
        let (ready, requests, lane_shots) =
            self.camera_a_requests(&mut run.upfront, k, t_s, frame_seed, &hints, &grippers);
        Some(FrameK {
            k,
            t_s,
            tracker_seed,
            hints,
            grippers,
            ready,
            lane_shots,
            requests,
        })
    }

    /// Tracks frame k of each lane (`rendered`: the frames of `frame`'s requests) with
    /// only its pixels, its time and its hint.
    pub(super) fn track_frame_k(
        &self,
        mut frame: FrameK,
        rendered: Vec<Frame>,
        tracker: &mut Tracker,
        run: &mut ThrowRun,
        tracked: &mut [TrackedA],
    ) -> Result<(), BenchError> {
        let s = self.schedule;
        let (k, t) = (frame.k, frame.t_s);
        let shots = self.camera_a_shots(&mut frame, rendered)?;
        for (i, ((pixels, crop), seen)) in shots.into_iter().zip(tracked).enumerate() {
            let Some(bg) = crop.as_ref().or(run.upfront.background.as_ref()) else {
                return Err(self.no_frame("no background frame".to_owned()));
            };
            seen.frames_rendered += 1;
            seen.hidden += usize::from(self.ball_behind(frame.grippers[i], t));
            let detection = match &frame.hints[i] {
                Some(h) => timed(&mut run.clock.tracker_s, || {
                    tracker.detect(&pixels, bg, h, frame.tracker_seed)
                })?,
                None => None,
            };
            let detection = s.a_errors.with_centre_error(k, detection);
            if let Some(d) = detection {
                seen.detections.push(PixelObservation {
                    t_s: s.a_errors.stamped(k, t),
                    u_px: d.u_px,
                    v_px: d.v_px,
                });
            }
            if i == 0 {
                run.log.observations.push(self.a_row(t, detection.as_ref()));
                if self.keep_frames {
                    run.log.frames.push(pixels);
                }
            }
        }
        Ok(())
    }

    /// Camera A's observation row at `t_s`: the detection, its spatial position on the
    /// plane the barrier speed gives (eq. 5-12), and the truth beside them.
    fn a_row(&self, t_s: f64, detection: Option<&Detection>) -> ObservationRow {
        let mut row = self.truth_row(t_s, "a", &self.shots.camera);
        row.detected = detection.is_some();
        if let Some(d) = detection {
            row.uv_px = Some([d.u_px, d.v_px]);
            row.confidence = Some(d.confidence);
            row.radius_px = Some(d.radius_px);
            if let Some(v0) = self.schedule.v0_measured_m_s {
                // Eq. 5-12: the ray through the detection meets the plane x = W_x + s(t).
                let flight_model = self.hinter.model.params.flight();
                let c = self.scene.launcher.release_point_m[0]
                    + flight_model
                        .distance_at(v0, t_s - self.schedule.t_launch_s)
                        .0;
                row.est_m = spatial::spatial_position(self.cal_cam, d.u_px, d.v_px, c).ok();
            }
        }
        row
    }
}
