//! The verdict: each estimator's record, and whether its gantry caught the ball when it
//! crossed the plane (or the first reason it did not).

use catchbench_control::{Gantry, GantryPlan};
use catchbench_physics::GatePass;
use catchbench_predict::{Estimator, PredictError, Prediction};
use catchbench_scene::{GantryPolicy, Scene};

use super::ThrowStages;
use super::outcome::gantry_trace;
use super::passage::MeasuredPassage;
use super::plan::{Motion, gantry_limits};
use super::shots::gripper_in_world;
use super::track::TrackedA;
use crate::faults::FaultEvents;
use crate::observer::ObserverPicture;
use crate::record::{GantryRow, MissReason, StageTimes, ThrowRecord};
use catchbench_control::plan_move;

impl ThrowStages<'_> {
    /// The gantry's moves under the scene's policy, for each estimator on the same
    /// detections, and the verdict when the ball crosses the plane. The records come
    /// in the order of `estimators`; the gantry trace is the first's.
    pub(super) fn judge(
        &self,
        clock: &mut StageTimes,
        chains: Vec<(TrackedA, Motion)>,
        passage: &MeasuredPassage,
        estimators: &[Box<dyn Estimator>],
    ) -> (Vec<ThrowRecord>, Vec<GantryRow>) {
        let (scene, s) = (self.scene, self.schedule);
        // Control's time is the rest of this stage once the predictions are taken out.
        let stage_start = std::time::Instant::now();
        let estimators_before = clock.estimators_s;
        let gate = self.physics.flight.gate();
        let in_reach = gate.is_some_and(|g| self.reachable(g));
        let t_trace_end = gate.map_or(s.deadline_s + 0.2, |g| g.t_s.max(s.deadline_s) + 0.05);
        let mut records = Vec::with_capacity(estimators.len());
        let mut first_gantry: Option<Option<Gantry>> = None;
        // The observer's pictures of the throw, if the scene has an observer.
        let picture = ObserverPicture::take(scene, &self.physics.flight, self.seed);
        for (est, (tracked, motion)) in estimators.iter().zip(chains) {
            let mut record = self.record(
                est.name(),
                &motion.prediction,
                motion.gantry.as_ref(),
                gate,
                passage,
            );
            record.in_reach = in_reach;
            record.frames_rendered = tracked.frames_rendered;
            record.fault_events.frames_hidden = tracked.hidden;
            record.frames_detected = tracked.detections.len();
            record.detections_used = motion.used;
            record.command_time_s = motion.command_time_s;
            verdict(
                &mut record,
                &motion.prediction,
                gate,
                motion.gantry.as_ref(),
                s.v0_measured_m_s,
                scene,
            );
            if let Some((pic, cam)) = &picture {
                let disc_at = |t: f64| {
                    let at = motion
                        .gantry
                        .as_ref()
                        .map_or_else(|| self.home(), |g| g.state_at(t));
                    gripper_in_world(scene, at)
                };
                record.obs_err_m = pic.error_of(cam, disc_at);
            }
            if record.miss_reason == Some(MissReason::NotDetected) && tracked.dropped > 0 {
                let lost = format!("{} frames lost on the way to the PC", tracked.dropped);
                record.miss_detail = Some(match record.miss_detail.take() {
                    Some(d) => format!("{d} ({lost})"),
                    None => lost,
                });
            }
            records.push(record);
            if first_gantry.is_none() {
                first_gantry = Some(motion.gantry);
            }
        }
        let home = self.home();
        let gantry = gantry_trace(
            first_gantry.flatten().as_ref(),
            home,
            s.t_launch_s,
            t_trace_end,
        );
        clock.control_s =
            stage_start.elapsed().as_secs_f64() - (clock.estimators_s - estimators_before);
        (records, gantry)
    }

    /// Whether the true passage can be reached: inside the workspace, and a move from
    /// home at the policy's first chance to move arrives before the ball.
    fn reachable(&self, g: GatePass) -> bool {
        let Some(t0) = self.first_chance_s() else {
            return false;
        };
        let limits = gantry_limits(self.scene);
        let plan = plan_move(self.home(), g.position_m[1], g.position_m[2], t0, &limits);
        !plan.clamped_y && !plan.clamped_z && plan.arrival_time_s() <= g.t_s
    }

    /// The earliest the policy may move the gantry, s: `paper` at the deadline,
    /// `replan` when the barrier speed is read, `oracle` at the launch.
    fn first_chance_s(&self) -> Option<f64> {
        let s = self.schedule;
        match self.scene.gantry.policy {
            GantryPolicy::Paper => Some(s.deadline_s),
            GantryPolicy::Replan => self.speed_known_s(),
            GantryPolicy::Oracle => Some(s.t_launch_s),
        }
    }

    /// The record of one estimator before the verdict: the throw's truth, what was
    /// measured, the prediction and the gantry's plan.
    fn record(
        &self,
        estimator: &str,
        prediction: &Result<Prediction, PredictError>,
        gantry: Option<&Gantry>,
        gate: Option<GatePass>,
        passage: &MeasuredPassage,
    ) -> ThrowRecord {
        let (scene, s, physics) = (self.scene, self.schedule, self.physics);
        // The plan in force when the ball crosses (the last one, if it never does).
        let plan = gantry.map(|g| gate.map_or(g.plan(), |pass| g.plan_at(pass.t_s)));
        let p = prediction.as_ref().ok();
        let meas_err = measured_error(p, passage.pass_meas_m);
        ThrowRecord {
            seed: self.seed,
            scene: scene.name.clone(),
            estimator: estimator.to_owned(),
            caught: false,
            miss_reason: None,
            miss_detail: None,
            v0_true_m_s: physics.launch.release.velocity_m_s[0],
            v0_measured_m_s: s.v0_measured_m_s,
            barrier_times_s: physics.barriers.measured_times_s,
            t_launch_s: physics.launch.release.t_s,
            t_pass_s: gate.map(|g| g.t_s),
            command_time_s: s.deadline_s,
            t_pass_pred_s: p.map(|p| p.t_g_s),
            pass_true_m: gate.map(|g| g.position_m),
            pass_pred_m: p.map(|p| [scene.gate.x_m, p.y_m, p.z_m]),
            gantry_target_m: plan.map(|p| {
                let (y, z) = p.target_m();
                [y, z]
            }),
            gantry_arrival_s: plan.map(GantryPlan::arrival_time_s),
            gripper_at_pass_m: None,
            err_y_m: None,
            err_z_m: None,
            gripper_err_m: None,
            in_reach: false,
            frames_rendered: 0,
            frames_detected: 0,
            detections_used: 0,
            drag_coefficient_true: physics.launch.drag_coefficient,
            frames_b_rendered: passage.frames_b_rendered,
            frames_b_detected: passage.frames_b_detected,
            t_trigger_s: passage.t_trigger_s,
            t_shot_a_s: passage.t_shot_a_s,
            t_pass_meas_s: passage.t_pass_meas_s,
            pass_meas_y_m: passage.pass_meas_m.map(|p| p[0]),
            pass_meas_z_m: passage.pass_meas_m.map(|p| p[1]),
            err_meas_y_m: meas_err.map(|e| e[0]),
            err_meas_z_m: meas_err.map(|e| e[1]),
            obs_err_m: None,
            fault_events: FaultEvents::default(),
        }
    }
}

/// Predicted minus measured passage [y, z] (how the paper scored), when both exist.
pub(crate) fn measured_error(
    p: Option<&Prediction>,
    pass_meas_m: Option<[f64; 2]>,
) -> Option<[f64; 2]> {
    p.zip(pass_meas_m).map(|(p, [y, z])| [p.y_m - y, p.z_m - z])
}

/// Caught when the gripper, under the plan in force when the ball's centre crosses the
/// plane, has arrived and is within +-tolerance/2 on both axes; otherwise the first
/// reason that applies. A gantry that never moved misses for the reason it did not.
pub(crate) fn verdict(
    record: &mut ThrowRecord,
    prediction: &Result<Prediction, PredictError>,
    gate: Option<GatePass>,
    gantry: Option<&Gantry>,
    v0_measured: Option<f64>,
    scene: &Scene,
) {
    let tol = 0.5 * scene.gantry.gripper_tolerance_m;
    if let (Ok(p), Some(g)) = (prediction, gate) {
        record.err_y_m = Some(p.y_m - g.position_m[1]);
        record.err_z_m = Some(p.z_m - g.position_m[2]);
    }
    let outcome = match (gantry, gate) {
        (Some(_), None) => Err((
            MissReason::OutOfReach,
            Some("the ball never crossed the gripper plane".to_owned()),
        )),
        (Some(gantry), Some(g)) => {
            let plan = gantry.plan_at(g.t_s);
            let [_, y, z] = gripper_in_world(scene, plan.state_at(g.t_s));
            let dy = y - g.position_m[1];
            let dz = z - g.position_m[2];
            record.gripper_at_pass_m = Some([y, z]);
            record.gripper_err_m = Some([dy, dz]);
            let arrived = plan.arrival_time_s() <= g.t_s;
            if arrived && dy.abs() <= tol && dz.abs() <= tol {
                Ok(())
            } else if !arrived || plan.clamped_y || plan.clamped_z {
                Err((MissReason::OutOfReach, None))
            } else {
                Err((MissReason::PredictionError, None))
            }
        }
        (None, _) => Err(why_not_moved(prediction, v0_measured)),
    };
    match outcome {
        Ok(()) => record.caught = true,
        Err((reason, detail)) => {
            record.miss_reason = Some(reason);
            record.miss_detail = detail;
        }
    }
}

/// Why a gantry was never commanded: no barrier speed, too few detections, or the
/// estimator's error.
fn why_not_moved(
    prediction: &Result<Prediction, PredictError>,
    v0_measured: Option<f64>,
) -> (MissReason, Option<String>) {
    match prediction {
        _ if v0_measured.is_none() => (MissReason::NoSpeed, None),
        Err(PredictError::NoSpeed) => (MissReason::NoSpeed, None),
        Err(e @ PredictError::TooFewDetections { .. }) => {
            (MissReason::NotDetected, Some(e.to_string()))
        }
        Err(e) => (MissReason::PredictionError, Some(e.to_string())),
        Ok(_) => (MissReason::PredictionError, None),
    }
}
