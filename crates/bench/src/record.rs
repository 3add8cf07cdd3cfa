//! What one throw produced: the record of each estimator's throw (`throw.json`, a
//! study's row), the rows of its CSVs, what the estimators were given, and the time
//! each stage took.

use catchbench_camera::Frame;
use catchbench_control::GantryState;
use catchbench_physics::State;
use catchbench_predict::PixelObservation;
use serde::Serialize;

use crate::faults::FaultEvents;

/// Why a throw was not caught.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissReason {
    /// The gripper was in place, but the prediction was off by more than the tolerance.
    PredictionError,
    /// The target was outside the workspace or could not be reached in time.
    OutOfReach,
    /// Too few detections before the deadline.
    NotDetected,
    /// A light barrier did not fire: no launch speed.
    NoSpeed,
    /// Camera A's frames were lost on the way to the PC, and the same throw without the
    /// losses is caught (`cameras.a.drop_probability`).
    FramesLost,
    /// A light barrier's edge came late, and the same throw without it is caught
    /// (`barriers.late_edge_probability`).
    LateBarrierEdge,
    /// The ball was behind the gripper in some of camera A's frames, and the same throw
    /// with the gripper out of the camera's view is caught.
    HiddenByGripper,
    /// The lighting stepped during the throw, and the same throw without the step is
    /// caught (`cameras.a.light_step_probability`).
    LightingChange,
}

impl MissReason {
    /// The snake_case name used in records.
    pub fn as_str(self) -> &'static str {
        match self {
            MissReason::PredictionError => "prediction_error",
            MissReason::OutOfReach => "out_of_reach",
            MissReason::NotDetected => "not_detected",
            MissReason::NoSpeed => "no_speed",
            MissReason::FramesLost => "frames_lost",
            MissReason::LateBarrierEdge => "late_barrier_edge",
            MissReason::HiddenByGripper => "hidden_by_gripper",
            MissReason::LightingChange => "lighting_change",
        }
    }
}

/// The record of one throw (`throw.json`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ThrowRecord {
    /// Seed of the throw.
    pub seed: u64,
    /// Scene name.
    pub scene: String,
    /// Estimator used.
    pub estimator: String,
    /// Whether the gripper caught the ball.
    pub caught: bool,
    /// Why not, if not.
    pub miss_reason: Option<MissReason>,
    /// Detail of the miss (the predictor's error message, say).
    pub miss_detail: Option<String>,
    /// True horizontal launch speed along X at release, m/s.
    pub v0_true_m_s: f64,
    /// Speed from the light barriers (eq. 2), m/s.
    pub v0_measured_m_s: Option<f64>,
    /// Barrier timer readings, s.
    pub barrier_times_s: [Option<f64>; 2],
    /// Actual release time, s.
    pub t_launch_s: f64,
    /// Time the ball's centre crossed the gripper plane, s.
    pub t_pass_s: Option<f64>,
    /// Time the (last) move command was sent, s: the deadline for the `paper` policy
    /// (sent or not), the last re-plan for `replan` (when it never moved:
    /// `gantry.replan_until_s`, else the launch), the launch for `oracle`.
    pub command_time_s: f64,
    /// Predicted crossing time, s.
    pub t_pass_pred_s: Option<f64>,
    /// True crossing position [x, y, z], m.
    pub pass_true_m: Option<[f64; 3]>,
    /// Predicted crossing position [x, y, z], m.
    pub pass_pred_m: Option<[f64; 3]>,
    /// Target sent to the gantry after clamping to its workspace [y, z], m.
    pub gantry_target_m: Option<[f64; 2]>,
    /// When the gantry arrived at its target, s.
    pub gantry_arrival_s: Option<f64>,
    /// Gripper position when the ball crossed [y, z], m.
    pub gripper_at_pass_m: Option<[f64; 2]>,
    /// Predicted minus true crossing, horizontal, m.
    pub err_y_m: Option<f64>,
    /// Predicted minus true crossing, vertical, m.
    pub err_z_m: Option<f64>,
    /// Gripper minus true crossing at the pass, [y, z], m.
    pub gripper_err_m: Option<[f64; 2]>,
    /// Frames of camera A rendered.
    pub frames_rendered: usize,
    /// Frames in which the tracker found the ball.
    pub frames_detected: usize,
    /// Whether the true crossing was reachable: inside the workspace, and a time-optimal
    /// move from home sent at the policy's first chance to move arrives before the ball
    /// (`paper`: the deadline; `replan`: the barrier speed's reading; `oracle`: the
    /// launch).
    pub in_reach: bool,
    /// Detections the predictor used (those available before the deadline; `replan`:
    /// those of its last estimate).
    pub detections_used: usize,
    /// This throw's drag coefficient.
    pub drag_coefficient_true: f64,
    /// Frames of camera B rendered (its window around the expected passage; 0 when
    /// the scene has no camera B or `cameras.b.observe_passage` is off).
    pub frames_b_rendered: usize,
    /// Frames of camera B in which its detector found the ball.
    pub frames_b_detected: usize,
    /// Exposure mid-time of the camera B frame that fired the trigger: the first whose
    /// detection has the ball's centre at or past the plane, s.
    pub t_trigger_s: Option<f64>,
    /// Exposure mid-time of camera A's triggered shot (`t_trigger_s` plus B's latency), s.
    pub t_shot_a_s: Option<f64>,
    /// The crossing time from camera B's frames (their centre rows interpolated to the
    /// plane's row), s.
    pub t_pass_meas_s: Option<f64>,
    /// The measured passage, horizontal: camera A's calibrated ray through the ball in
    /// the triggered shot met with the plane x = gate (the paper's measurement), m.
    pub pass_meas_y_m: Option<f64>,
    /// The measured passage, vertical, m.
    pub pass_meas_z_m: Option<f64>,
    /// Predicted minus measured crossing, horizontal (how the paper scored), m.
    pub err_meas_y_m: Option<f64>,
    /// Predicted minus measured crossing, vertical, m.
    pub err_meas_z_m: Option<f64>,
    /// The error as the scene's observer measured it (`[observer]`): the disc on the
    /// gantry minus the ball on the observer's picture nearest the crossing, each as
    /// clicked, [y, z], m; left out of throw.json without an observer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obs_err_m: Option<[f64; 2]>,
    /// The fault events of the throw (frames lost, late barrier edges, the lighting's
    /// step); left out of throw.json when there were none.
    #[serde(skip_serializing_if = "FaultEvents::is_none")]
    pub fault_events: FaultEvents,
}

/// One row of `observations.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservationRow {
    /// Exposure mid-time, s.
    pub t_s: f64,
    /// Camera name.
    pub camera: &'static str,
    /// Detected or not.
    pub detected: bool,
    /// Detected pixel.
    pub uv_px: Option<[f64; 2]>,
    /// Tracker confidence.
    pub confidence: Option<f64>,
    /// Radius of the detected circle, px.
    pub radius_px: Option<f64>,
    /// Projection of the true centre through the true camera.
    pub uv_true_px: Option<[f64; 2]>,
    /// Position estimated from this detection (eq. 5-12), m.
    pub est_m: Option<[f64; 3]>,
    /// True centre at the exposure mid-time, m.
    pub true_m: [f64; 3],
}

/// One row of `gantry.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GantryRow {
    /// Time, s.
    pub t_s: f64,
    /// State.
    pub state: GantryState,
}

/// Everything one throw produced.
#[derive(Debug)]
pub struct ThrowOutcome {
    /// One record per estimator evaluated, in the order asked for.
    pub records: Vec<ThrowRecord>,
    /// Ground truth at every physics step.
    pub trajectory: Vec<State>,
    /// One row per camera frame.
    pub observations: Vec<ObservationRow>,
    /// The gantry's trace.
    pub gantry: Vec<GantryRow>,
    /// The rendered frames, if kept.
    pub frames: Vec<Frame>,
    /// Camera A's background frame (the scene before the throw), if frames are kept
    /// and rendered whole: what `catchbench track --background` takes.
    pub background: Option<Frame>,
    /// Where this throw's wall-clock time went (for `catchbench bench`; no record
    /// depends on it).
    pub times: StageTimes,
    /// What the estimators were given (`study --save-measurements` writes it).
    pub inputs: EstimatorInputs,
}

/// What every estimator of a throw was given: the light barriers' readings and speed,
/// camera A's detections, and when each reached the estimator. The calibrated camera and
/// the set-up geometry are the set-up's, the same for every throw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EstimatorInputs {
    /// The known launch time, s.
    pub t_launch_s: f64,
    /// The barrier speed (eq. 2), m/s; none when a barrier did not fire.
    pub v0_m_s: Option<f64>,
    /// The two barriers' timer readings, s, when both fired.
    pub barrier_times_s: Option<[f64; 2]>,
    /// Camera A's detections in time order (exposure mid-times).
    pub detections: Vec<PixelObservation>,
    /// A detection reaches the estimator this long after its exposure mid-time, s.
    pub latency_s: f64,
}

/// Wall-clock seconds one throw spent in each stage of the loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// The device, the flight and the light barriers.
    pub physics_s: f64,
    /// Rendering camera A's frames, background crops and triggered shot.
    pub render_a_s: f64,
    /// Rendering camera B's strips and finding the ball in them (the trigger).
    pub render_b_s: f64,
    /// Of the two above: mapping the readback buffers and copying frames out.
    pub readback_s: f64,
    /// The tracker on camera A's frames and shot.
    pub tracker_s: f64,
    /// The estimators: the tracker's hints and the predictions.
    pub estimators_s: f64,
    /// The gantry's plans, the verdicts and the gantry's trace.
    pub control_s: f64,
}

impl StageTimes {
    /// The throw's time in all stages (the readback is part of the renders).
    pub fn total_s(&self) -> f64 {
        self.physics_s
            + self.render_a_s
            + self.render_b_s
            + self.tracker_s
            + self.estimators_s
            + self.control_s
    }

    /// Adds `other`'s times to these.
    pub fn add(&mut self, other: &StageTimes) {
        self.physics_s += other.physics_s;
        self.render_a_s += other.render_a_s;
        self.render_b_s += other.render_b_s;
        self.readback_s += other.readback_s;
        self.tracker_s += other.tracker_s;
        self.estimators_s += other.estimators_s;
        self.control_s += other.control_s;
    }

    /// These times divided by `n` (the mean over `n` throws).
    pub fn mean_over(&self, n: usize) -> StageTimes {
        let k = 1.0 / n.max(1) as f64;
        StageTimes {
            physics_s: k * self.physics_s,
            render_a_s: k * self.render_a_s,
            render_b_s: k * self.render_b_s,
            readback_s: k * self.readback_s,
            tracker_s: k * self.tracker_s,
            estimators_s: k * self.estimators_s,
            control_s: k * self.control_s,
        }
    }
}
