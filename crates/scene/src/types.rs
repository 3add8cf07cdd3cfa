//! The scene's typed parameters. Every field is SI, with its unit in its name.
//!
//! Each scene file under `scenes/` gives the source of every value beside it.

use catchbench_camera::{Camera, Intrinsics, Pose};
use catchbench_physics::{DeviceA, DeviceB, ObjectKind};
use serde::{Deserialize, Serialize};

/// A whole scene: one throwing set-up, its sensors, the gantry and the algorithms' settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Human-readable name of the scene.
    pub name: String,
    /// Simulation clock and gravity.
    pub world: WorldSpec,
    /// The thrown object.
    pub object: ObjectSpec,
    /// The air the object flies through.
    pub air: AirSpec,
    /// The throwing device.
    pub launcher: LauncherSpec,
    /// The two light barriers (eq. 2).
    pub barriers: BarrierSpec,
    /// The measurement plane / gantry portal.
    pub gate: GateSpec,
    /// The 2-DoF catching gantry.
    pub gantry: GantrySpec,
    /// Static scenery the cameras see.
    pub stage: StageSpec,
    /// The cameras.
    pub cameras: CamerasSpec,
    /// The ball tracker (Section IV-B).
    pub tracker: TrackerSpec,
    /// The interception predictor (Sections IV-C, IV-D).
    pub predictor: PredictorSpec,
    /// Which installation of the scene's fleet this is (`[fleet]`): the per-installation
    /// quantities are drawn for this index. 0 by default; `study --installations N` runs
    /// 0 to N - 1 (a sweep of this key).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub installation: u32,
    /// Per-installation quantities: values that are off by a fixed amount in one real
    /// cell, drawn once per installation (none: every installation is the scene as
    /// written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fleet: Option<FleetSpec>,
    /// Several balls, each throw using one of them (none: the one `[object]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub balls: Option<BallSetSpec>,
    /// A model of how the real set-up measured the passage (Section V: a second camera
    /// at 10 ms a picture, the catching points clicked by hand); none: the errors are
    /// scored against the true passage only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverSpec>,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Per-installation quantities (`[fleet]`).
///
/// Each key of `spread_sd` is a numeric field of the scene (a number or an array of
/// numbers; an optional field that is unset counts as zeros), and its value the
/// standard deviation (one per element for an array) of the normal error added to it
/// once per installation. Installation `k` of fleet seed `s` draws the errors, in the
/// keys' sorted order and each array in its order, from ChaCha8 seeded with `s` on
/// stream `k` (`crate::fleet`): the same installation in every command and study,
/// whatever the throws' seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetSpec {
    /// The fleet's seed.
    #[serde(default)]
    pub seed: u64,
    /// Field → standard deviation of its per-installation error (same unit as the field).
    #[serde(default)]
    pub spread_sd: std::collections::BTreeMap<String, Spread>,
    /// Set when the scene is written resolved: the installation whose draws its values
    /// already hold (so that a resolved scene read back is not drawn again).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolved_installation: Option<u32>,
}

/// The standard deviation of one field's per-installation error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Spread {
    /// For a number.
    Scalar(f64),
    /// For an array of numbers, element by element.
    Array(Vec<f64>),
}

impl Spread {
    /// The standard deviations, element by element.
    pub fn sds(&self) -> Vec<f64> {
        match self {
            Spread::Scalar(v) => vec![*v],
            Spread::Array(v) => v.clone(),
        }
    }
}

/// Several balls (`[balls]`): Section V threw three tennis balls, each with its own mass,
/// diameter, felt and wear, so its own drag. The estimators know only the nominal
/// `[object]` and `air.drag_coefficient`; the world flies the throw's ball.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallSetSpec {
    /// How a throw picks its ball.
    pub order: BallOrder,
    /// Each ball's mass, kg.
    pub mass_kg: Vec<f64>,
    /// Each ball's radius, m.
    pub radius_m: Vec<f64>,
    /// Each ball's mean drag coefficient c_w (the per-throw `air.drag_coefficient_sd`
    /// scatters about it).
    pub drag_coefficient: Vec<f64>,
    /// `order = "in_turn"`: the ball of a single throw (`catchbench throw`); a study sets
    /// it to throw i mod n for its throw i.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball: Option<u32>,
}

/// How a throw picks its ball (`balls.order`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BallOrder {
    /// Throw i of a study uses ball i mod n.
    InTurn,
    /// Each throw draws its ball uniformly from its own stream.
    Random,
}

/// One ball of a set, as the world flies it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Radius, m.
    pub radius_m: f64,
    /// Mean drag coefficient.
    pub drag_coefficient: f64,
}

impl BallSetSpec {
    /// The number of balls (the arrays' common length; validation checks they agree).
    pub fn len(&self) -> usize {
        self.mass_kg.len()
    }

    /// Whether the set is empty (validation refuses that).
    pub fn is_empty(&self) -> bool {
        self.mass_kg.is_empty()
    }

    /// Ball `i` (wrapping round the set).
    pub fn ball(&self, i: usize) -> Ball {
        let n = self.len().max(1);
        let at = |v: &[f64]| v.get(i % n).copied().unwrap_or(f64::NAN);
        Ball {
            mass_kg: at(&self.mass_kg),
            radius_m: at(&self.radius_m),
            drag_coefficient: at(&self.drag_coefficient),
        }
    }
}

/// Section V's measurement of the passage (`[observer]`): a second camera photographs
/// the gate plane every `frame_interval_s`; on the picture nearest the ball's crossing
/// the ball's centre and the disc on the gantry are clicked by hand, and mapped to the
/// plane through the camera's calibration against the gantry's traverse (so the disc
/// is measured in the gantry's own frame, and a ball off the plane is seen where its
/// ray meets the plane: the perspective error the paper names).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSpec {
    /// The observer camera's centre, world m.
    pub position_m: [f64; 3],
    /// Time between two pictures, s (Section V: 10 ms).
    pub frame_interval_s: f64,
    /// Focal length, m.
    pub focal_length_m: f64,
    /// Pixel pitch, m (Section V: 6 um).
    pub pixel_pitch_m: f64,
    /// Image width, px (the gantry's workspace must be in view).
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// SD of a point clicked by hand, px, each axis (the ball's centre and the disc's
    /// each get one).
    pub click_sd_px: f64,
    /// Whether a ball that hits the disc (its centre within the disc's radius,
    /// `gantry.gripper_radius_m`, plus its own of the disc's centre as it crosses the
    /// plane) stays at the plane until the next picture, which shows it where it crossed
    /// (Section V: "in most cases the tennis ball remains at the plane long enough to get
    /// a picture from this position"). Off (the default): every ball flies on, and the
    /// picture nearest the crossing shows it up to half an interval off the plane.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ball_stops_at_disc: bool,
}

/// Simulation clock and gravity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Gravitational acceleration (positive number, acting along -Z), m/s^2.
    pub gravity_m_s2: f64,
    /// Fixed physics step, s.
    pub physics_dt_s: f64,
    /// Longest flight simulated before the throw is declared lost, s.
    pub max_flight_s: f64,
}

/// The thrown object (Table I).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Which object.
    pub kind: ObjectKind,
    /// Sphere radius, or the cylinder's face radius, m (0 for the cube).
    pub radius_m: f64,
    /// Cube edge or cylinder length, m (0 for spheres).
    #[serde(default)]
    pub length_m: f64,
    /// Wall thickness of a hollow sphere, m (none: solid).
    #[serde(default)]
    pub shell_wall_m: Option<f64>,
    /// Mass, kg.
    pub mass_kg: f64,
}

impl ObjectSpec {
    /// Nominal frontal area, m^2 (the A of eq. 4): the sphere's or the cylinder's
    /// disc, the cube's face.
    pub fn frontal_area_m2(&self) -> f64 {
        match self.kind {
            ObjectKind::Cube => self.length_m * self.length_m,
            _ => std::f64::consts::PI * self.radius_m * self.radius_m,
        }
    }

    /// Radius of the smallest sphere around the object, m.
    pub fn bounding_radius_m(&self) -> f64 {
        match self.kind {
            ObjectKind::Cube => 0.5 * 3f64.sqrt() * self.length_m,
            ObjectKind::Cylinder => self.radius_m.hypot(0.5 * self.length_m),
            _ => self.radius_m,
        }
    }
}

/// The air: drag (eq. 3-4, applied in 3-D by the world) and turbulence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirSpec {
    /// Density of the world's air, kg/m^3.
    pub density_kg_m3: f64,
    /// Mean drag coefficient c_w of the object.
    pub drag_coefficient: f64,
    /// Per-throw standard deviation of c_w.
    pub drag_coefficient_sd: f64,
    /// Quadratic drag on or off (off: a vacuum flight, for checks against closed forms).
    #[serde(default = "yes")]
    pub drag: bool,
    /// Magnus lift from the object's spin on or off.
    pub magnus: bool,
    /// Spin-decay torque coefficient (none: the spin stays constant).
    #[serde(default)]
    pub spin_decay_coefficient: Option<f64>,
    /// Turbulent side force on or off.
    pub turbulence: bool,
    /// RMS of the turbulent side-force coefficient (force / (dynamic pressure * area))
    /// at the reference Reynolds number.
    pub turbulence_coefficient_rms: f64,
    /// Reynolds number at which the RMS applies.
    pub turbulence_reynolds_ref: f64,
    /// Exponent of the RMS's growth with the Reynolds number.
    pub turbulence_reynolds_exponent: f64,
    /// Correlation time of the turbulent side force (Ornstein-Uhlenbeck), s.
    pub turbulence_correlation_s: f64,
}

/// Which of the paper's throwing devices the set-up models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Device {
    /// Device A: torsion spring arm.
    A,
    /// Device B: spring ram on a guide rail.
    B,
}

/// How the launch is simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaunchModel {
    /// The device's spring mechanism in rapier (`device_a` / `device_b` below).
    Spring,
    /// The nominal launch plus Gaussian scatter of speed, angles and release time.
    Simple,
}

/// The throwing device, as a launcher of the object at the acceleration endpoint.
///
/// `speed_m_s`, `elevation_rad` and `azimuth_rad` are the nominal launch the cell is
/// set up for (the light barriers are aligned with it, and the tracker's first search
/// window follows it). With `model = "spring"` the throw itself comes from the device
/// simulation, and the `*_sd` values are not used.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LauncherSpec {
    /// Which device of the paper this is.
    pub device: Device,
    /// How the launch is simulated.
    pub model: LaunchModel,
    /// Acceleration endpoint W, where the object is released, m (world).
    pub release_point_m: [f64; 3],
    /// Time of release on the sim clock, s (known to the predictor, Section I).
    pub release_time_s: f64,
    /// Nominal launch speed, m/s.
    pub speed_m_s: f64,
    /// Nominal elevation of the launch velocity above the XY plane, rad.
    pub elevation_rad: f64,
    /// Nominal azimuth of the launch velocity in the XY plane (the paper's xi), rad.
    pub azimuth_rad: f64,
    /// Per-throw standard deviation of the launch speed, m/s.
    pub speed_sd_m_s: f64,
    /// Per-throw standard deviation of the elevation, rad.
    pub elevation_sd_rad: f64,
    /// Per-throw standard deviation of the azimuth, rad.
    pub azimuth_sd_rad: f64,
    /// Standard deviation of the actual release time about the nominal one, s.
    pub release_time_sd_s: f64,
    /// Device A's mechanism (used when `device = "a"` and `model = "spring"`).
    #[serde(default)]
    pub device_a: Option<DeviceA>,
    /// Device B's mechanism (used when `device = "b"` and `model = "spring"`).
    #[serde(default)]
    pub device_b: Option<DeviceB>,
}

/// The two light barriers that measure v0 (eq. 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarrierSpec {
    /// Distance along X from the acceleration endpoint to the first barrier, m.
    pub first_after_release_m: f64,
    /// Distance between the two barriers, m.
    pub spacing_m: f64,
    /// Resolution of the barrier timer, s.
    pub timer_resolution_s: f64,
    /// Standard deviation of each barrier's trigger latency jitter, s.
    pub timer_jitter_sd_s: f64,
    /// Probability that a barrier fails to fire on a throw.
    pub fault_probability: f64,
    /// Fault: the probability that a barrier's edge comes late (a slow receiver, a
    /// dusty window), each barrier on its own (none: never); `late_edge_s` says how late.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_edge_probability: Option<f64>,
    /// How late a late edge comes, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_edge_s: Option<f64>,
    /// The real spacing minus `spacing_m`: the second barrier stands this much further
    /// (a per-installation quantity; the predictors take `spacing_m`), m; unset: 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_error_m: Option<f64>,
}

/// The measurement plane: the gantry portal / gripper plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateSpec {
    /// X of the gripper plane, m (world).
    pub x_m: f64,
}

/// The 2-DoF gantry that carries the gripper in the gate plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GantrySpec {
    /// Centre of the workspace (and the gripper's home), [y, z], m.
    pub center_m: [f64; 2],
    /// Workspace size, [y, z], m.
    pub workspace_m: [f64; 2],
    /// Horizontal acceleration limit, m/s^2.
    pub accel_max_y_m_s2: f64,
    /// Horizontal velocity limit, m/s.
    pub vel_max_y_m_s: f64,
    /// Vertical acceleration limit, m/s^2.
    pub accel_max_z_m_s2: f64,
    /// Vertical velocity limit, m/s.
    pub vel_max_z_m_s: f64,
    /// Gripper tolerance: the object is caught within +-tolerance/2 on each axis, m.
    pub gripper_tolerance_m: f64,
    /// Radius of the gripper disc the cameras see, m.
    pub gripper_radius_m: f64,
    /// Flight time after release at which the move command is sent (the `"paper"`
    /// policy), s.
    pub deadline_s: f64,
    /// When the gantry is commanded: `"paper"` moves once, at the deadline;
    /// `"replan"` moves as soon as the estimator has an estimate and re-plans with
    /// every later one; `"oracle"` moves from the launch to the true passage.
    #[serde(default, skip_serializing_if = "GantryPolicy::is_paper")]
    pub policy: GantryPolicy,
    /// `"replan"` only: flight time after release of the last re-plan allowed, s
    /// (unset: re-plans with every frame that arrives before the passage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replan_until_s: Option<f64>,
    /// `"replan"` only: a correction to a target that would already catch the ball is
    /// sent only if it arrives this long before the expected passage, s (unset: one
    /// frame period of camera A). The passage time is itself an estimate; a
    /// correction that ends just after the ball turns a catch into a miss.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replan_margin_s: Option<f64>,
    /// The gantry's registration to the world, y: where the gripper really is minus
    /// where the gantry was commanded (a per-installation quantity), m; unset: 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub registration_offset_y_m: Option<f64>,
    /// The same, z, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub registration_offset_z_m: Option<f64>,
}

impl GantrySpec {
    /// Where the gripper really is minus where it was commanded, [y, z], m.
    pub fn registration_offset_m(&self) -> [f64; 2] {
        [
            self.registration_offset_y_m.unwrap_or(0.0),
            self.registration_offset_z_m.unwrap_or(0.0),
        ]
    }
}

/// When the gantry is commanded (`gantry.policy`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GantryPolicy {
    /// The paper's: one move from rest at the home, at the deadline (Section V).
    #[default]
    Paper,
    /// The first move as soon as the estimator has an estimate, then a re-plan from the
    /// gantry's current position and velocity with every later estimate.
    Replan,
    /// The bound no estimator can beat: one move, at the launch, to the true passage.
    Oracle,
}

impl GantryPolicy {
    /// The default, left out when a scene is written (so a scene's digest does not
    /// change by naming it).
    pub fn is_paper(&self) -> bool {
        *self == GantryPolicy::Paper
    }
}

/// Static scenery: floor, back wall, the device's housing and the portal frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// Height of the floor, m.
    pub floor_z_m: f64,
    /// X of the wall behind the thrower, m.
    pub back_wall_x_m: f64,
    /// Half extents of the throwing device's housing, m; it ends at the release point.
    pub device_half_extents_m: [f64; 3],
    /// Inner opening of the portal frame, [y, z], m.
    pub portal_opening_m: [f64; 2],
    /// Width of the portal's beams, m.
    pub portal_beam_m: f64,
    /// Albedo of the floor, 0-1.
    pub floor_albedo: f64,
    /// Albedo of the back wall, 0-1.
    pub wall_albedo: f64,
    /// Direction towards the key light (world, need not be normalised).
    pub key_light_direction: [f64; 3],
    /// Radiance the key light gives a white surface facing it (1 reaches ~200 DN).
    pub key_radiance: f64,
    /// Radiance of the ambient light on a white surface.
    pub ambient_radiance: f64,
}

/// The cameras of the set-up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CamerasSpec {
    /// Camera A: frontal, full frame, tracks the flight.
    pub a: CameraSpec,
    /// Camera B: lateral, a few rows at 215 fps, watches the measurement plane and
    /// triggers camera A at the passage (Section II-A). Optional, so that scene files
    /// written before camera B existed still load; the shipped scenes all have it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<CameraBSpec>,
}

/// A sensor region of interest, px (OpenCV: pixel (x, y) is column x, row y).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoiSpec {
    /// Left column.
    pub x_px: u32,
    /// Top row.
    pub y_px: u32,
    /// Width, px.
    pub width_px: u32,
    /// Height (rows read out), px.
    pub height_px: u32,
}

impl RoiSpec {
    /// The camera crate's ROI.
    pub fn roi(&self) -> catchbench_camera::Roi {
        catchbench_camera::Roi {
            x0: self.x_px,
            y0: self.y_px,
            width: self.width_px,
            height: self.height_px,
        }
    }
}

/// Camera B: lateral to the gate, reading out only `roi`, free-running at `fps`.
///
/// B's frame clock runs from `first_frame_after_release_s`; the bench renders only
/// its frames within `window_s` of the passage expected from the barrier speed (B sees
/// nothing but the static strip outside it). The first frame whose detection has the
/// ball's centre at or past the measurement plane fires the trigger; camera A shoots
/// `trigger_latency_s` after that frame's exposure mid-time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraBSpec {
    /// Render B's frames in the loop and the range experiment, trigger camera A and
    /// measure the passage (false: B is described but not used).
    pub observe_passage: bool,
    /// Frame rate, frames per second.
    pub fps: f64,
    /// Exposure mid-time of B's first frame after release, s (the phase of its clock).
    pub first_frame_after_release_s: f64,
    /// Half-width of the window of B frames rendered around the expected passage, s.
    pub window_s: f64,
    /// From the mid-time of the triggering B frame to camera A's exposure mid-time, s
    /// (B's processing, the trigger line and A's exposure start).
    pub trigger_latency_s: f64,
    /// The rows read out.
    pub roi: RoiSpec,
    /// Intrinsic parameters.
    pub intrinsics: Intrinsics,
    /// Pose (the paper's alpha, beta, gamma and l).
    pub pose: Pose,
    /// Sensor response and noise.
    pub sensor: SensorSpec,
    /// Threshold of B's detector on |frame - background|, DN.
    pub motion_threshold_dn: f64,
}

impl CameraBSpec {
    /// The ground-truth camera model.
    pub fn camera(&self) -> Camera {
        Camera {
            intrinsics: self.intrinsics,
            pose: self.pose,
        }
    }
}

/// One camera: optics, pose, timing and sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Frame rate, frames per second.
    pub fps: f64,
    /// Exposure mid-time of the first frame after release, s.
    pub first_frame_after_release_s: f64,
    /// Intrinsic parameters.
    pub intrinsics: Intrinsics,
    /// Pose (the paper's alpha, beta, gamma and l).
    pub pose: Pose,
    /// Sensor response and noise.
    pub sensor: SensorSpec,
    /// The camera the tracker and predictor use: `"checkerboard"` calibrates it from
    /// rendered checkerboard views (Section IV-A), `"ground_truth"` hands them the true
    /// camera (a perfect calibration), anything else is the path of a camera file
    /// (relative to the working directory): a `CAMERA.toml` written by `catchbench
    /// calibrate`, or OpenCV's or ROS's YAML (`.yml`/`.yaml`), whose intrinsics are taken
    /// with this camera's pose and pixel pitch.
    #[serde(default = "default_calibration")]
    pub calibration: String,
    /// The rows read out of each frame: `"full"` (the whole sensor) or `"window"` (only
    /// the tracker's search window, the camera's area of interest). With the exposure
    /// and `predictor.processing_latency_s` it sets when a frame's detection reaches
    /// the predictor ([`CameraSpec::detection_latency_s`]).
    #[serde(default, skip_serializing_if = "Readout::is_full")]
    pub readout: Readout,
    /// Whether the gripper is in the camera's view (true: every frame shows it where the
    /// gantry has it then, and it can hide the ball; false: a view it never enters).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub sees_gripper: bool,
    /// Fault: the probability that a frame never reaches the PC (a USB transfer lost, the
    /// driver's buffer overrun), each frame on its own (none: no frame is lost). A lost
    /// frame is a missing measurement: the tracker never sees it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drop_probability: Option<f64>,
    /// Fault: SD of the error of the PC's timestamp of a frame against its exposure
    /// mid-time, s (the PC's clock read on arrival, not the camera's; none: exact). The
    /// estimators take the detection at the stamped time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timestamp_jitter_sd_s: Option<f64>,
    /// Fault: the camera bumped after its calibration, by a known offset of its pose:
    /// [yaw, pitch, roll] in degrees (none: not bumped). The frames are taken from the
    /// bumped pose; the tracker and the estimators keep the calibrated camera.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_deg: Option<[f64; 3]>,
    /// The bump's shift of the camera's position, [x, y, z] in mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_mm: Option<[f64; 3]>,
    /// Fault: a bump drawn anew for every throw (a camera on a stand that the throws
    /// shake), SD of each angle of `bump_deg`, degrees, added to the known offset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_sd_deg: Option<f64>,
    /// SD of each coordinate of a throw's drawn shift, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_sd_mm: Option<f64>,
    /// Fault: the probability that the lighting changes during a throw (a lamp switched
    /// or dimmed, a door opened, someone passing behind the gate), each throw on its own
    /// (none: never). The change is a step at a time drawn uniformly between release
    /// and the nominal passage; the background frame, taken before the throw, keeps
    /// the old lighting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_step_probability: Option<f64>,
    /// The step's factor on the scene's light from then on (none: 1, unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_step_gain: Option<f64>,
    /// The step's change of every pixel's level from then on, DN (stray light; none: 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_step_offset_dn: Option<f64>,
    /// Fault: a lamp's flicker on mains power, the relative amplitude of the light's
    /// modulation (none: steady light), at `light_flicker_hz`, its phase drawn per throw.
    /// Each frame gets the light averaged over its exposure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_flicker_amplitude: Option<f64>,
    /// The flicker's frequency, Hz (none: 100, twice the 50 Hz mains).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_flicker_hz: Option<f64>,
}

/// Which rows of a frame camera A reads out (`cameras.a.readout`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Readout {
    /// All rows of the sensor.
    #[default]
    Full,
    /// Only the rows of the tracker's search window (`tracker.roi_half_size_px`).
    Window,
}

impl Readout {
    /// The default, left out when a scene is written (so a scene's digest does not
    /// change by naming it).
    pub fn is_full(&self) -> bool {
        *self == Readout::Full
    }
}

fn yes() -> bool {
    true
}

fn is_yes(b: &bool) -> bool {
    *b
}

fn default_calibration() -> String {
    "checkerboard".to_owned()
}

impl CameraSpec {
    /// The ground-truth camera model.
    pub fn camera(&self) -> Camera {
        Camera {
            intrinsics: self.intrinsics,
            pose: self.pose,
        }
    }

    /// The time one row takes to read out, s: the sensor reads its rows at the rate
    /// that gives its full-frame rate (1 / (fps x rows); the UI-1220's 24 us at 87 fps
    /// and 480 rows).
    pub fn row_time_s(&self) -> f64 {
        1.0 / (self.fps * f64::from(self.intrinsics.height_px))
    }

    /// The rows read out of each frame: the whole sensor, or the tracker's window of
    /// `2 window_half_px` rows (none without a window: then the whole sensor).
    pub fn rows_read(&self, window_half_px: Option<u32>) -> u32 {
        let all = self.intrinsics.height_px;
        match (self.readout, window_half_px) {
            (Readout::Window, Some(half)) => (2 * half).min(all),
            _ => all,
        }
    }

    /// From a frame's exposure mid-time until its detection reaches the predictor, s:
    /// the rest of the exposure (global shutter: the readout starts when it ends), the
    /// rows read at the row time, then `processing_s` of transfer and tracking.
    pub fn detection_latency_s(&self, window_half_px: Option<u32>, processing_s: f64) -> f64 {
        0.5 * self.sensor.exposure_s
            + f64::from(self.rows_read(window_half_px)) * self.row_time_s()
            + processing_s
    }
}

/// Sensor response and noise of a camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Exposure time (global shutter), s.
    pub exposure_s: f64,
    /// Full-well capacity, electrons.
    pub full_well_e: f64,
    /// Read noise, electrons RMS.
    pub read_noise_e: f64,
    /// Conversion gain, digital numbers per electron.
    pub gain_dn_per_e: f64,
    /// Black level, DN.
    pub black_level_dn: f64,
    /// Electrons per unit scene radiance per second of exposure.
    pub radiance_scale_e_per_s: f64,
    /// Strength of cos^4 vignetting, 0 (none) to 1 (full).
    pub vignetting: f64,
    /// Shot and read noise on or off (8-bit quantisation always stays).
    pub noise: bool,
    /// How the ball's motion blur over the exposure is computed (default: sampled).
    #[serde(default)]
    pub blur: BlurSpec,
    /// Motion-blur samples across the exposure (`blur = "sampled"` only).
    pub blur_samples: u32,
}

/// How the renderer integrates the moving ball over a frame's exposure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlurSpec {
    /// In closed form: the ball swept at its mid-exposure velocity and spin, each
    /// sub-ray's time under it solved exactly, the shading integrated along the path.
    Swept,
    /// The mean over `blur_samples` poses at evenly spaced times.
    #[default]
    Sampled,
}

/// Vote direction of the Hough transform (Section IV-B, Fig. 5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoteSpec {
    /// One vote per edge point, towards the centre (the text of IV-B).
    OneSided,
    /// Two votes per edge point, at +-r (Fig. 5).
    TwoSided,
}

/// Sub-pixel refinement of the accumulator's maximum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RefineSpec {
    /// The paper: the integer maximum.
    None,
    /// A quadratic fit around the maximum.
    Parabolic,
    /// A least-squares circle fit to the edge points near the Hough circle.
    CircleFit,
}

/// The tracker's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerSpec {
    /// Threshold of b(.) on |I_t - B|, DN.
    pub motion_threshold_dn: f64,
    /// Share of edge points that vote (IV-B: 20 %).
    pub sample_fraction: f64,
    /// One- or two-sided votes.
    pub vote: VoteSpec,
    /// Sub-pixel refinement.
    pub refine: RefineSpec,
    /// Half size of the search window around the predicted position, px (none: whole frame).
    #[serde(default)]
    pub roi_half_size_px: Option<u32>,
    /// Confidence below which a frame is reported as "no ball".
    pub min_confidence: f64,
    /// SD of a Gaussian error added to each detected centre, per axis, px (none: no
    /// error added). What the rendered frames lack and real images have: a real ball's
    /// fuzzy felt edge, its shading and seam, and the lighting's highlights move the
    /// fitted circle off the ball's centre, differently from frame to frame. The bench's
    /// frames have a crisp edge, so its tracker is more precise than a real one (0.13 px
    /// RMS, docs/tracker-vs-hough.md); a fit to measured throws (`catchbench fit`) sets
    /// this. Drawn from its own random stream.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_noise_px: Option<f64>,
}

/// Which estimator turns observations into the interception point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorKind {
    /// The paper's monocular estimator (eq. 3-13).
    Paper,
    /// A least-squares fit of all rays and the barrier speed to the 3-D drag model,
    /// with a constant lift and side acceleration and c_w fitted under priors.
    Lsq,
    /// An extended Kalman filter over position, velocity and a vertical acceleration
    /// bias, updated at every frame.
    Ekf,
}

/// The predictor's model and timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictorSpec {
    /// Estimator to use.
    pub estimator: EstimatorKind,
    /// The predictor's air density, kg/m^3 (the paper's 1.294, not the world's).
    pub air_density_kg_m3: f64,
    /// The predictor's drag coefficient c_w.
    pub drag_coefficient: f64,
    /// RK4 step of eq. 3 and eq. 13, s.
    pub rk4_step_s: f64,
    /// From the end of camera A's readout until its detection reaches the predictor
    /// (what transfer and tracking add after the last row), s. The whole latency adds
    /// half the exposure and the readout (`CameraSpec::detection_latency_s`).
    pub processing_latency_s: f64,
    /// Detections needed for a prediction.
    pub min_detections: usize,
}
