//! The throw's outcome: the records with their verdicts and fault events, the log of
//! what the cameras saw (the truth beside it), the gantry's trace and the estimators'
//! inputs.

use catchbench_camera::Camera;
use catchbench_control::{Gantry, GantryState};
use catchbench_predict::Estimator;

use super::passage::MeasuredPassage;
use super::plan::Motion;
use super::rig::ThrowRun;
use super::track::TrackedA;
use super::{ThrowStages, point};
use crate::faults::FaultEvents;
use crate::record::{EstimatorInputs, GantryRow, ObservationRow, ThrowOutcome, ThrowRecord};

impl ThrowStages<'_> {
    /// An observation row of `camera` at `t_s` with only the truth filled in.
    pub(super) fn truth_row(
        &self,
        t_s: f64,
        camera: &'static str,
        true_cam: &Camera,
    ) -> ObservationRow {
        let truth = self.physics.flight.state_at(t_s);
        ObservationRow {
            t_s,
            camera,
            detected: false,
            uv_px: None,
            confidence: None,
            radius_px: None,
            uv_true_px: true_cam.project(&point(truth.position_m)).ok(),
            est_m: None,
            true_m: truth.position_m,
        }
    }

    /// The throw's outcome once its stages have run: each estimator's record with the
    /// verdict and the events that happened in the throw, what the cameras saw, the
    /// gantry's trace and the estimators' inputs.
    pub(super) fn outcome(
        &self,
        run: ThrowRun,
        chains: Vec<(TrackedA, Motion)>,
        passage: &MeasuredPassage,
        tracked: TrackedA,
        estimators: &[Box<dyn Estimator>],
    ) -> ThrowOutcome {
        let ThrowRun {
            mut clock,
            log,
            upfront,
        } = run;
        let s = self.schedule;
        let (mut records, gantry) = self.judge(&mut clock, chains, passage, estimators);
        let m = self.measurements(&tracked.detections);
        let inputs = EstimatorInputs {
            t_launch_s: m.t_launch_s,
            v0_m_s: m.v0_m_s,
            barrier_times_s: m.barrier_times_s,
            detections: tracked.detections,
            latency_s: s.latency_s,
        };
        let last_frame_s = s.a_times_s.last().copied();
        let events = FaultEvents {
            frames_lost: tracked.dropped,
            late_edges: self
                .physics
                .barriers
                .late_edges
                .iter()
                .filter(|&&l| l)
                .count(),
            light_step_s: s
                .a_lighting
                .step_time_s()
                .filter(|&t| last_frame_s.is_some_and(|last| t < last)),
            frames_hidden: 0,
        };
        for r in &mut records {
            // The gripper's events are the record's own (under `replan`, its own frames).
            r.fault_events = FaultEvents {
                frames_hidden: r.fault_events.frames_hidden,
                ..events
            };
        }
        ThrowOutcome {
            records,
            trajectory: self.physics.flight.states().to_vec(),
            observations: log.observations,
            gantry,
            frames: log.frames,
            background: upfront.background.filter(|_| self.keep_frames),
            times: clock,
            inputs,
        }
    }
}

/// The gantry trace at 1 ms from release to `t_end_s`.
pub(super) fn gantry_trace(
    gantry: Option<&Gantry>,
    home: GantryState,
    t0: f64,
    t_end_s: f64,
) -> Vec<GantryRow> {
    const TRACE_STEP_S: f64 = 1e-3;
    let n = ((t_end_s - t0) / TRACE_STEP_S).ceil().max(0.0) as usize + 1;
    (0..n.min(100_000))
        .map(|i| {
            let t = t0 + i as f64 * TRACE_STEP_S;
            GantryRow {
                t_s: t,
                state: gantry.map_or(home, |g| g.state_at(t)),
            }
        })
        .collect()
}

impl ThrowOutcome {
    /// The first estimator's record (the scene's estimator for [`run_throw`]).
    pub fn record(&self) -> Option<&ThrowRecord> {
        self.records.first()
    }
}
