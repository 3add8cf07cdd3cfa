//! The estimators' predictions and the gantry's plans under the scene's policy: one move
//! at the deadline (`paper`), or at the launch to the truth (`oracle`), or re-planned
//! detection by detection (`replan`).

use catchbench_control::{AxisLimits, Gantry, GantryLimits, GantryState, plan_move};
use catchbench_predict::{
    Estimator, Measurements, Memo, PixelObservation, PredictError, Prediction,
};
use catchbench_scene::{GantryPolicy, Scene};

use super::rig::GripperPath;
use super::shots::gripper_in_world;
use super::track::{TrackedA, arrived_by};
use super::{ThrowStages, timed};
use crate::record::StageTimes;

pub(super) fn gantry_limits(scene: &Scene) -> GantryLimits {
    let g = &scene.gantry;
    let axis = |c: f64, w: f64, a: f64, v: f64| AxisLimits {
        accel_max_m_s2: a,
        vel_max_m_s: v,
        min_m: c - 0.5 * w,
        max_m: c + 0.5 * w,
    };
    GantryLimits {
        y: axis(
            g.center_m[0],
            g.workspace_m[0],
            g.accel_max_y_m_s2,
            g.vel_max_y_m_s,
        ),
        z: axis(
            g.center_m[1],
            g.workspace_m[1],
            g.accel_max_z_m_s2,
            g.vel_max_z_m_s,
        ),
    }
}

/// The gantry's plans in one throw while camera A's frames are tracked: under `paper`
/// and `oracle` the first estimator's move (made once a frame needs it), under
/// `replan` a chain per estimator.
pub(super) enum Plans {
    Deadline(DeadlineMove),
    Replan(Vec<ReplanChain>),
}

impl ThrowStages<'_> {
    /// The gantry policy's plans before the first frame.
    pub(super) fn plans(&self, estimators: &[Box<dyn Estimator>]) -> Plans {
        match self.scene.gantry.policy {
            GantryPolicy::Replan => Plans::Replan(
                estimators
                    .iter()
                    .map(|e| self.replan_chain(e.as_ref()))
                    .collect(),
            ),
            GantryPolicy::Paper | GantryPolicy::Oracle => Plans::Deadline(DeadlineMove::default()),
        }
    }

    /// Camera A's lanes: where the gripper is in each sequence of frames, as `plans`
    /// follow the detections. Under `paper` and `oracle` the estimators share one
    /// sequence (the gripper rests at home until the deadline, or moves from the launch
    /// for `oracle`; after that it is where the first estimator's gantry takes it, in
    /// frames no estimator uses). Under `replan` each estimator's gantry moves with its
    /// own estimates, so each has its own frames, on the same noise seeds (common random
    /// numbers: the comparison stays paired). The first sequence is the one the throw's
    /// log keeps.
    pub(super) fn lanes<'p>(
        &'p self,
        plans: &'p mut Plans,
        estimators: &'p [Box<dyn Estimator>],
    ) -> Vec<Box<GripperPath<'p>>> {
        match plans {
            Plans::Deadline(path) => {
                let Some(first) = estimators.first() else {
                    return Vec::new();
                };
                let to_truth = self.scene.gantry.policy == GantryPolicy::Oracle;
                let lane = move |t: f64, dets: &[PixelObservation], clock: &mut StageTimes| {
                    // The paper policy's gantry rests at home until the deadline.
                    let moved = to_truth || t > self.schedule.deadline_s;
                    let gantry = moved
                        .then(|| {
                            path.gantry(|| self.at_deadline(clock, first.as_ref(), dets, to_truth))
                        })
                        .flatten();
                    self.gripper_at(gantry, t)
                };
                vec![Box::new(lane)]
            }
            Plans::Replan(chains) => chains
                .iter_mut()
                .zip(estimators)
                .map(|(chain, est)| {
                    let lane = move |t: f64, dets: &[PixelObservation], clock: &mut StageTimes| {
                        self.advance(chain, clock, est.as_ref(), dets);
                        self.gripper_at(Some(&chain.gantry), t)
                    };
                    Box::new(lane) as Box<GripperPath>
                })
                .collect(),
        }
    }

    /// Each estimator's sequence of camera A and its gantry's motion, once `tracked`
    /// (one per lane) holds all the frames.
    pub(super) fn finish_plans(
        &self,
        plans: Plans,
        tracked: Vec<TrackedA>,
        clock: &mut StageTimes,
        estimators: &[Box<dyn Estimator>],
    ) -> Vec<(TrackedA, Motion)> {
        match plans {
            Plans::Deadline(_) => {
                let to_truth = self.scene.gantry.policy == GantryPolicy::Oracle;
                let Some(seen) = tracked.into_iter().next() else {
                    return Vec::new();
                };
                estimators
                    .iter()
                    .map(|est| {
                        let m = self.at_deadline(clock, est.as_ref(), &seen.detections, to_truth);
                        (seen.clone(), m)
                    })
                    .collect()
            }
            Plans::Replan(chains) => chains
                .into_iter()
                .zip(estimators)
                .zip(tracked)
                .map(|((mut chain, est), tracked)| {
                    self.advance(&mut chain, clock, est.as_ref(), &tracked.detections);
                    (tracked, chain.motion())
                })
                .collect(),
        }
    }

    /// The gripper's centre in camera A's view at `t_s` under `gantry`'s plans (at home
    /// without a gantry that moved; none when the camera does not see the gripper).
    fn gripper_at(&self, gantry: Option<&Gantry>, t_s: f64) -> Option<[f64; 3]> {
        let s = gantry.map_or_else(|| self.home(), |g| g.state_at(t_s));
        self.scene
            .cameras
            .a
            .sees_gripper
            .then(|| gripper_in_world(self.scene, s))
    }

    /// The gripper's home, at rest.
    pub(super) fn home(&self) -> GantryState {
        gantry_home(self.scene)
    }

    /// When the barrier speed is known: the second barrier's timer reading, s.
    pub(super) fn speed_known_s(&self) -> Option<f64> {
        self.schedule.v0_measured_m_s?;
        self.physics.barriers.measured_times_s[1]
    }

    /// The measurements an estimator gets: the barrier speed and readings, and the
    /// `detections`.
    pub(super) fn measurements<'d>(&self, detections: &'d [PixelObservation]) -> Measurements<'d> {
        let s = self.schedule;
        Measurements {
            t_launch_s: s.t_launch_s,
            v0_m_s: s.v0_measured_m_s,
            detections,
            barrier_times_s: match self.physics.barriers.measured_times_s {
                [Some(t1), Some(t2)] => Some([t1, t2]),
                _ => None,
            },
        }
    }

    /// `est`'s prediction from `detections` (too few: the scene's minimum refused), with
    /// what it kept of the throw's last one (`memo`, under re-planning).
    fn predict_with(
        &self,
        clock: &mut StageTimes,
        est: &dyn Estimator,
        detections: &[PixelObservation],
        memo: Option<&mut Memo>,
    ) -> Result<Prediction, PredictError> {
        let required = self.scene.predictor.min_detections;
        if detections.len() < required {
            return Err(PredictError::TooFewDetections {
                required,
                actual: detections.len(),
            });
        }
        let m = self.measurements(detections);
        timed(&mut clock.estimators_s, || match memo {
            Some(memo) => est.predict_again(self.cal_cam, &m, memo),
            None => est.predict(self.cal_cam, &m),
        })
    }

    /// The paper's policy: one prediction from the detections that arrived by the
    /// deadline, one move from home then. With `to_truth` (the oracle) the gantry moves
    /// instead at the launch to the true passage; the prediction is kept for the record.
    fn at_deadline(
        &self,
        clock: &mut StageTimes,
        est: &dyn Estimator,
        detections: &[PixelObservation],
        to_truth: bool,
    ) -> Motion {
        let s = self.schedule;
        let usable = arrived_by(detections, s.deadline_s, s.latency_s);
        let prediction = self.predict_with(clock, est, &usable, None);
        let command = if to_truth {
            self.physics
                .flight
                .gate()
                .map(|g| (g.position_m[1], g.position_m[2], s.t_launch_s))
        } else {
            prediction
                .as_ref()
                .ok()
                .map(|p| (p.y_m, p.z_m, s.deadline_s))
        };
        Motion {
            prediction,
            gantry: one_move(self.scene, s.t_launch_s, command),
            used: usable.len(),
            command_time_s: if to_truth { s.t_launch_s } else { s.deadline_s },
        }
    }

    /// The re-planning policy's gantry for `est` before any detection: at home, and for
    /// an estimator that [`Estimator::moves_on_nominal_first`], on its way, from when the
    /// barrier speed is read, to the passage it and the nominal direction give.
    fn replan_chain(&self, est: &dyn Estimator) -> ReplanChain {
        let s = self.schedule;
        let mut chain = ReplanChain {
            gantry: gantry_at_home(self.scene, s.t_launch_s),
            last_command_s: None,
            expected_pass_s: s.t_expected_s.unwrap_or(f64::INFINITY),
            prediction: Err(PredictError::TooFewDetections {
                required: self.scene.predictor.min_detections,
                actual: 0,
            }),
            used: 0,
            offered: 0,
            closed: false,
            replan_until_s: s.replan_until_s,
            t_launch_s: s.t_launch_s,
            memo: Memo::default(),
        };
        let last_allowed = s.replan_until_s.unwrap_or(f64::INFINITY);
        if est.moves_on_nominal_first()
            && let Some((t_b, t_pass)) = self.speed_known_s().zip(s.t_expected_s)
            && t_b <= last_allowed
            && let Some(p) = self.hinter.expected_m(t_pass, &[])
        {
            self.offer(&mut chain, p[1], p[2], t_b, t_pass);
        }
        chain
    }

    /// The re-planning policy, advanced to `detections`: a re-plan from the gantry's
    /// current state with each new detection that arrives while the ball is still
    /// expected ahead (up to `gantry.replan_until_s`, if set). See [`Self::offer`] for
    /// when an estimate leaves the move alone.
    fn advance(
        &self,
        chain: &mut ReplanChain,
        clock: &mut StageTimes,
        est: &dyn Estimator,
        detections: &[PixelObservation],
    ) {
        let s = self.schedule;
        let last_allowed = s.replan_until_s.unwrap_or(f64::INFINITY);
        while !chain.closed && chain.offered < detections.len() {
            let k = chain.offered;
            chain.offered += 1;
            let t_arrival = detections[k].t_s + s.latency_s;
            if t_arrival > last_allowed || t_arrival >= chain.expected_pass_s {
                chain.closed = true;
                break;
            }
            match self.predict_with(clock, est, &detections[..=k], Some(&mut chain.memo)) {
                Ok(p) => {
                    self.offer(chain, p.y_m, p.z_m, t_arrival, p.t_g_s);
                    chain.expected_pass_s = p.t_g_s;
                    chain.used = k + 1;
                    chain.prediction = Ok(p);
                }
                Err(e) if chain.prediction.is_err() => chain.prediction = Err(e),
                Err(_) => {}
            }
        }
    }

    /// Offers the target `(y_m, z_m)` at `t_s`, for a ball expected at `t_pass_s`. The
    /// first is sent; a later one is sent when its move arrives `replan_margin_s` before
    /// the expected passage, and otherwise only when the current target would miss it
    /// (farther than half the gripper's tolerance on an axis): a correction that may not
    /// be finished in time does not set off a catch that was in hand.
    fn offer(&self, chain: &mut ReplanChain, y_m: f64, z_m: f64, t_s: f64, t_pass_s: f64) {
        let gantry = &mut chain.gantry;
        if chain.last_command_s.is_some() {
            let half_tolerance_m = 0.5 * self.scene.gantry.gripper_tolerance_m;
            let (ty, tz) = gantry.plan().target_m();
            let holds =
                (y_m - ty).abs() <= half_tolerance_m && (z_m - tz).abs() <= half_tolerance_m;
            let now = gantry.state_at(t_s);
            let arrival_s = plan_move(now, y_m, z_m, t_s, gantry.limits()).arrival_time_s();
            let arrives = arrival_s <= t_pass_s - self.scene.replan_margin_s();
            if holds && !arrives {
                return;
            }
        }
        if gantry.command(y_m, z_m, t_s).is_ok() {
            chain.last_command_s = Some(t_s);
        }
    }
}

/// The gantry's home (the workspace centre), at rest.
fn gantry_home(scene: &Scene) -> GantryState {
    let c = scene.gantry.center_m;
    GantryState::at_rest(c[0], c[1])
}

/// The gantry under the scene's limits, at rest at home from `t_launch_s`.
fn gantry_at_home(scene: &Scene, t_launch_s: f64) -> Gantry {
    let home = gantry_home(scene);
    Gantry::new(gantry_limits(scene), home.y_m, home.z_m, t_launch_s)
}

/// The gantry after one move from home (at rest there from `t_launch_s`) to `(y, z)`,
/// commanded at `t`; none when there is no command or it is refused.
pub(crate) fn one_move(
    scene: &Scene,
    t_launch_s: f64,
    command: Option<(f64, f64, f64)>,
) -> Option<Gantry> {
    let mut gantry = gantry_at_home(scene, t_launch_s);
    let (y, z, t) = command?;
    gantry.command(y, z, t).ok()?;
    Some(gantry)
}

/// How the gantry moved for one estimator: the prediction the record shows, the plant
/// with every plan it was given (none when it never moved), the detections of that
/// prediction, and when the last command was sent.
pub(super) struct Motion {
    pub(super) prediction: Result<Prediction, PredictError>,
    pub(super) gantry: Option<Gantry>,
    pub(super) used: usize,
    pub(super) command_time_s: f64,
}

/// One estimator's gantry under the re-planning policy, advanced detection by
/// detection as camera A's frames are tracked.
pub(super) struct ReplanChain {
    gantry: Gantry,
    /// When the last command was sent (none yet: the gantry has not moved).
    last_command_s: Option<f64>,
    /// When the latest estimate expects the passage, s.
    expected_pass_s: f64,
    prediction: Result<Prediction, PredictError>,
    /// Detections of the latest estimate.
    used: usize,
    /// Detections offered so far.
    offered: usize,
    /// No later detection may re-plan (past `replan_until_s` or the expected passage).
    closed: bool,
    replan_until_s: Option<f64>,
    t_launch_s: f64,
    /// What the estimator kept of its last prediction of the throw.
    memo: Memo,
}

impl ReplanChain {
    /// How the gantry moved.
    fn motion(self) -> Motion {
        let last = self.last_command_s;
        Motion {
            prediction: self.prediction,
            gantry: last.map(|_| self.gantry),
            used: self.used,
            command_time_s: last.or(self.replan_until_s).unwrap_or(self.t_launch_s),
        }
    }
}

/// The `paper` or `oracle` policy's move of the first estimator, made once it is needed
/// (for frames after the deadline, or from the launch for `oracle`).
#[derive(Default)]
pub(super) struct DeadlineMove {
    gantry: Option<Option<Gantry>>,
}

impl DeadlineMove {
    /// The gantry after the move (none: it did not move), `motion` computing it the first
    /// time.
    fn gantry(&mut self, motion: impl FnOnce() -> Motion) -> Option<&Gantry> {
        self.gantry.get_or_insert_with(|| motion().gantry).as_ref()
    }
}
