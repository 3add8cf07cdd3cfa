//! One closed-loop throw, and a batch of them in lockstep (`lockstep`).

mod lockstep;

use catchbench_camera::{Camera, Frame, Point3, Roi};
use catchbench_control::{AxisLimits, Gantry, GantryLimits, GantryPlan, GantryState, plan_move};
use catchbench_physics::{
    AirEffects, BarrierReading, BarrierSensor, DeviceAParams, DeviceBParams, Flight, GatePass,
    LightBarrier, ObjectFlightParams, ObjectParams, Release, TurbulenceModel, launch_device_a,
    launch_device_b, simulate_object_flight,
};
use catchbench_predict::{
    Estimator, Measurements, PaperEstimator, PixelObservation, PredictError, Prediction, spatial,
};
use catchbench_render::{FrameRequest, Renderer, SensorModel};
use catchbench_scene::{CameraBSpec, Device, DeviceA, DeviceB, LaunchModel};
use catchbench_scene::{GantryPolicy, Scene};
use catchbench_vision::strip::find_trigger;
use catchbench_vision::{Detection, Hint, Tracker};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use crate::BenchError;
use crate::blame::blame_fault_events;
use crate::camera_b::{
    BSeeds, b_frame_times, b_requests, detect_b, expected_passage_s, plane_line,
    widen_until_trigger,
};
use crate::faults::{FaultEvents, Lighting};
pub use crate::record::{
    EstimatorInputs, GantryRow, MissReason, ObservationRow, StageTimes, ThrowOutcome, ThrowRecord,
};
use crate::setup::{ball_samples, sensor_model};
use catchbench_recorded::params::{estimator_of, paper_estimator};
use catchbench_study::{Stream, stream};
use lockstep::{ThrowRun, render_alone};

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

/// What one throw's launch drew: the release state and this throw's c_w.
#[derive(Clone, Copy, Debug)]
struct Launch {
    release: Release,
    drag_coefficient: f64,
}

/// A zero-mean normal draw with standard deviation `sd` (0 gives exactly 0).
fn gauss<R: rand::Rng + ?Sized>(rng: &mut R, sd: f64) -> f64 {
    let n: f64 = StandardNormal.sample(rng);
    n * sd
}

/// The physics crate's description of the scene's object.
pub(crate) fn object_params(scene: &Scene) -> ObjectParams {
    let o = &scene.object;
    ObjectParams {
        kind: o.kind,
        mass_kg: o.mass_kg,
        radius_m: o.radius_m,
        length_m: o.length_m,
        shell_wall_m: o.shell_wall_m,
        drag_coefficient: scene.air.drag_coefficient,
    }
}

fn air_effects(scene: &Scene) -> AirEffects {
    let a = &scene.air;
    AirEffects {
        drag: a.drag,
        magnus: a.magnus,
        turbulence: a.turbulence.then_some(TurbulenceModel {
            coefficient_rms_ref: a.turbulence_coefficient_rms,
            reynolds_ref: a.turbulence_reynolds_ref,
            reynolds_exponent: a.turbulence_reynolds_exponent,
            correlation_s: a.turbulence_correlation_s,
            ..TurbulenceModel::default()
        }),
        spin_decay: a.spin_decay_coefficient,
    }
}

fn device_a_params(scene: &Scene, d: &DeviceA, trigger_time_s: f64) -> DeviceAParams {
    DeviceAParams {
        object: object_params(scene),
        release_point_m: scene.launcher.release_point_m,
        trigger_time_s,
        gravity_m_s2: scene.world.gravity_m_s2,
        device: *d,
    }
}

fn device_b_params(scene: &Scene, d: &DeviceB, trigger_time_s: f64) -> DeviceBParams {
    DeviceBParams {
        object: object_params(scene),
        release_point_m: scene.launcher.release_point_m,
        trigger_time_s,
        gravity_m_s2: scene.world.gravity_m_s2,
        device: *d,
    }
}

/// Runs the scene's device once; `nominal` switches its scatter off.
fn run_device<R: rand::Rng + ?Sized>(
    scene: &Scene,
    trigger_time_s: f64,
    nominal: bool,
    rng: &mut R,
) -> Result<Option<Release>, BenchError> {
    let l = &scene.launcher;
    Ok(match (l.device, l.device_a, l.device_b) {
        (Device::A, Some(d), _) => {
            let d = if nominal { d.without_scatter() } else { d };
            Some(launch_device_a(
                &device_a_params(scene, &d, trigger_time_s),
                rng,
            )?)
        }
        (Device::B, _, Some(d)) => {
            let d = if nominal { d.without_scatter() } else { d };
            Some(launch_device_b(
                &device_b_params(scene, &d, trigger_time_s),
                rng,
            )?)
        }
        _ => None,
    })
}

/// Time from trigger to release of the device with its scatter off, cached per device
/// and object (the nominal run is deterministic, so the cache changes no result).
fn nominal_lead_s(scene: &Scene) -> Result<f64, BenchError> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<String, f64>>> = OnceLock::new();
    let l = &scene.launcher;
    let key = format!(
        "{:?}",
        (
            l.device,
            l.device_a,
            l.device_b,
            l.release_point_m,
            scene.object,
            scene.air.drag_coefficient,
            scene.world.gravity_m_s2
        )
    );
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(v) = cache.lock().ok().and_then(|m| m.get(&key).copied()) {
        return Ok(v);
    }
    let mut unused = stream(0, Stream::Launch);
    let lead = run_device(scene, 0.0, true, &mut unused)?.map_or(0.0, |r| r.t_s);
    if let Ok(mut m) = cache.lock() {
        m.insert(key, lead);
    }
    Ok(lead)
}

fn draw_launch(scene: &Scene, seed: u64) -> Result<Launch, BenchError> {
    let l = &scene.launcher;
    let mut rng = stream(seed, Stream::Launch);
    // Always draw every value, in a fixed order, so streams stay aligned across --ideal.
    let dc = gauss(&mut rng, scene.air.drag_coefficient_sd);
    let drag_coefficient = (scene.air.drag_coefficient + dc).max(0.0);
    let release = match l.model {
        LaunchModel::Simple => {
            let ds = gauss(&mut rng, l.speed_sd_m_s);
            let de = gauss(&mut rng, l.elevation_sd_rad);
            let da = gauss(&mut rng, l.azimuth_sd_rad);
            let dt = gauss(&mut rng, l.release_time_sd_s);
            let speed = (l.speed_m_s + ds).max(0.1);
            let (el, az) = (l.elevation_rad + de, l.azimuth_rad + da);
            Release {
                // The device releases no earlier than it is triggered.
                t_s: l.release_time_s + dt.abs(),
                position_m: l.release_point_m,
                velocity_m_s: [
                    speed * el.cos() * az.cos(),
                    speed * el.cos() * az.sin(),
                    speed * el.sin(),
                ],
                spin_rad_s: [0.0; 3],
                rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
            }
        }
        LaunchModel::Spring => {
            // The device is triggered early enough that its nominal release falls at
            // the scene's (known) release time.
            let lead = nominal_lead_s(scene)?;
            run_device(scene, l.release_time_s - lead, false, &mut rng)?.ok_or_else(|| {
                BenchError::Scene {
                    scene: scene.name.clone(),
                    reason: "launcher.model = \"spring\" needs the device's table".to_owned(),
                }
            })?
        }
    };
    Ok(Launch {
        release,
        drag_coefficient,
    })
}

fn flight_params(scene: &Scene, launch: &Launch) -> ObjectFlightParams {
    ObjectFlightParams {
        gravity_m_s2: scene.world.gravity_m_s2,
        dt_s: scene.world.physics_dt_s,
        max_flight_s: scene.world.max_flight_s,
        object: object_params(scene),
        density_kg_m3: scene.air.density_kg_m3,
        drag_coefficient: launch.drag_coefficient,
        effects: air_effects(scene),
        release: launch.release,
        gate_x_m: scene.gate.x_m,
        floor_z_m: scene.stage.floor_z_m,
        after_gate_s: 0.02,
    }
}

/// The barriers: beams along Y, `first_after_release_m` and `+ spacing_m` beyond the
/// release point in X, each at the height where the nominal (drag-free) throw passes,
/// as they would be aligned when the cell is set up.
fn barrier_sensor(scene: &Scene) -> BarrierSensor {
    let w = scene.launcher.release_point_m;
    let b = &scene.barriers;
    let l = &scene.launcher;
    let vx = l.speed_m_s * l.elevation_rad.cos();
    let vz = l.speed_m_s * l.elevation_rad.sin();
    let g = scene.world.gravity_m_s2;
    let beam = |d: f64| {
        let t = d / vx.max(1e-6);
        LightBarrier {
            point_m: [
                w[0] + d,
                w[1] + d * l.azimuth_rad.tan(),
                w[2] + vz * t - 0.5 * g * t * t,
            ],
            half_length_m: 0.5,
        }
    };
    BarrierSensor {
        barriers: [
            beam(b.first_after_release_m),
            beam(b.first_after_release_m + b.spacing_m),
        ],
        timer_resolution_s: b.timer_resolution_s,
        timer_jitter_sd_s: b.timer_jitter_sd_s,
        fault_probability: b.fault_probability,
        late_edge_probability: b.late_edge_probability.unwrap_or(0.0),
        late_edge_s: b.late_edge_s.unwrap_or(0.0),
    }
}

fn gantry_limits(scene: &Scene) -> GantryLimits {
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

pub(crate) fn nominal_direction(scene: &Scene) -> [f64; 3] {
    let (el, az) = (scene.launcher.elevation_rad, scene.launcher.azimuth_rad);
    [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
}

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

fn point(p: [f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2])
}

/// The physical part of a throw: what the launch drew, the flight, the barrier readings.
#[derive(Debug)]
pub struct PhysicsThrow {
    launch: Launch,
    /// The simulated flight (ground truth).
    pub flight: Flight,
    /// The light barriers' readings.
    pub barriers: BarrierReading,
}

impl PhysicsThrow {
    /// The error floor of any estimator: an oracle that knows this throw's true state
    /// (position, velocity, spin, attitude) at `t_s`, its true c_w and the air, and
    /// only not the turbulence still to come, flies it on without turbulence to the
    /// gate. Returns the oracle's passage minus the true one, (y, z) in metres, or
    /// `None` when either flight misses the gate.
    pub fn oracle_gate_error(
        &self,
        scene: &Scene,
        t_s: f64,
    ) -> Result<Option<[f64; 2]>, BenchError> {
        let Some(truth) = self.flight.gate() else {
            return Ok(None);
        };
        let s = self.flight.state_at(t_s);
        let mut p = flight_params(scene, &self.launch);
        p.effects.turbulence = None;
        p.release = Release {
            t_s: s.t_s,
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            spin_rad_s: s.angvel_rad_s,
            rotation_xyzw: s.rotation_xyzw,
        };
        // Nothing random is left; the stream is only the function's argument.
        let flown = simulate_object_flight(&p, &mut stream(0, Stream::Turbulence))?;
        Ok(flown.gate().map(|g| {
            [
                g.position_m[1] - truth.position_m[1],
                g.position_m[2] - truth.position_m[2],
            ]
        }))
    }
}

/// Runs only the physics of throw `seed`: launch, flight and light barriers.
pub fn physics_throw(scene: &Scene, seed: u64) -> Result<PhysicsThrow, BenchError> {
    let launch = draw_launch(scene, seed)?;
    let flight = simulate_object_flight(
        &flight_params(scene, &launch),
        &mut stream(seed, Stream::Turbulence),
    )?;
    let barriers = barrier_sensor(scene).read(
        &flight,
        scene.object.bounding_radius_m(),
        &mut stream(seed, Stream::Barriers),
        &mut stream(seed, Stream::LateEdge),
    );
    Ok(PhysicsThrow {
        launch,
        flight,
        barriers,
    })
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

/// The tracker's search window around a hint, clipped to the sensor: exactly the
/// pixels `Tracker::detect` reads when given this hint.
fn tracker_window(center: [f64; 2], half_px: u32, width: u32, height: u32) -> Option<Roi> {
    let hs = f64::from(half_px);
    // One pixel more on each side than the tracker's own rounding, to be safe.
    let x0 = (center[0] - hs).floor() - 1.0;
    let y0 = (center[1] - hs).floor() - 1.0;
    let x1 = (center[0] + hs).ceil() + 2.0;
    let y1 = (center[1] + hs).ceil() + 2.0;
    let x0 = x0.max(0.0);
    let y0 = y0.max(0.0);
    let x1 = x1.min(f64::from(width));
    let y1 = y1.min(f64::from(height));
    if !(x1 > x0 && y1 > y0) {
        return None;
    }
    Some(Roi {
        x0: x0 as u32,
        y0: y0 as u32,
        width: (x1 - x0) as u32,
        height: (y1 - y0) as u32,
    })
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

/// Where the gripper waits until the command: its home at the gantry's centre. Frames
/// are rendered before the plan exists, so frames after the deadline (for the record
/// only) show it there too.
pub(crate) fn gripper_home(scene: &Scene) -> [f64; 3] {
    [
        scene.gate.x_m,
        scene.gantry.center_m[0],
        scene.gantry.center_m[1],
    ]
}

/// Camera A's render requests for one throw: the true camera and sensor, the ball over
/// each exposure, and the gripper where it waits (or none). One place for what a frame
/// of camera A shows; the loop, the range experiment and the snapshot ask it.
pub(crate) struct CameraAShots<'a> {
    camera: Camera,
    sensor: SensorModel,
    blur_samples: u32,
    flight: &'a Flight,
    gripper_center_m: Option<[f64; 3]>,
    lighting: Lighting,
}

impl<'a> CameraAShots<'a> {
    /// Camera A of `scene` watching `flight`, the gripper at `gripper_center_m`.
    pub(crate) fn new(
        scene: &Scene,
        flight: &'a Flight,
        gripper_center_m: Option<[f64; 3]>,
    ) -> Self {
        let a = &scene.cameras.a;
        Self {
            camera: a.camera(),
            sensor: sensor_model(&a.sensor),
            blur_samples: a.sensor.blur_samples,
            flight,
            gripper_center_m,
            lighting: Lighting::default(),
        }
    }

    /// The same shots under a throw's lighting (a step, a flicker).
    pub(crate) fn lit_by(mut self, lighting: Lighting) -> Self {
        self.lighting = lighting;
        self
    }

    /// The same shots from another pose of the camera (a camera bumped after its
    /// calibration).
    pub(crate) fn seen_from(mut self, pose: catchbench_camera::Pose) -> Self {
        self.camera.pose = pose;
        self
    }

    /// The sensor's size, px.
    pub(crate) fn size_px(&self) -> (u32, u32) {
        let i = &self.camera.intrinsics;
        (i.width_px, i.height_px)
    }

    /// The whole sensor.
    pub(crate) fn full(&self) -> Roi {
        let (w, h) = self.size_px();
        Roi::full(w, h)
    }

    /// The frame at exposure mid-time `t_s` (the static scene only, without
    /// `with_ball`), its noise keyed by `noise_seed`, its pixels within `roi`.
    pub(crate) fn request(
        &self,
        t_s: f64,
        with_ball: bool,
        noise_seed: u64,
        roi: Roi,
    ) -> FrameRequest {
        self.request_with_gripper(t_s, with_ball, noise_seed, roi, self.gripper_center_m)
    }

    /// [`Self::request`] with the gripper at `gripper_center_m` in this frame (where the
    /// gantry has moved it).
    pub(crate) fn request_with_gripper(
        &self,
        t_s: f64,
        with_ball: bool,
        noise_seed: u64,
        roi: Roi,
        gripper_center_m: Option<[f64; 3]>,
    ) -> FrameRequest {
        FrameRequest {
            camera_name: "a".to_owned(),
            camera: self.camera,
            roi,
            t_mid_s: t_s,
            ball_samples: if with_ball {
                ball_samples(self.flight, t_s, self.sensor.exposure_s, self.blur_samples)
            } else {
                Vec::new()
            },
            gripper_center_m,
            sensor: self.lighting.expose(self.sensor, t_s),
            noise_seed,
        }
    }

    /// The same shot without the gripper (camera A's triggered shot, as B's frames).
    pub(crate) fn without_gripper(&self) -> Self {
        Self {
            gripper_center_m: None,
            ..*self
        }
    }
}

/// Everything decided before the first frame of a throw, from the scene, the seed and
/// the barrier speed: camera A's frame times and noise seeds, what happens to its frames
/// on their way (lost frames, timestamp errors), its pose (bumped or not) and its light
/// (a step, a flicker), whether only the tracker's windows are rendered, and camera B's
/// window around the passage expected from the barrier speed (never the truth), on B's
/// own seeds.
struct Schedule<'s> {
    /// Release (the device's trigger), s.
    t_launch_s: f64,
    /// The deadline: when the `paper` policy commands the gantry, s.
    deadline_s: f64,
    /// The last re-plan the `replan` policy may send, s (none: up to the passage).
    replan_until_s: Option<f64>,
    /// Camera A's latency: a frame's detection arrives this much after its exposure's
    /// mid-time, s.
    latency_s: f64,
    /// The light barriers' speed.
    v0_measured_m_s: Option<f64>,
    /// Camera A's exposure mid-times.
    a_times_s: Vec<f64>,
    /// Camera A's background frame's noise seed (the first draw of the sensor stream).
    a_background_seed: u64,
    /// Camera A's frames' noise seeds, in time order.
    a_frame_seeds: Vec<u64>,
    /// Camera A's tracker: one seed per frame (its random subset of edge points).
    a_tracker_seeds: Vec<u64>,
    /// What happens to camera A's frames on their way to the estimators: lost frames,
    /// timestamp errors, the centre error of real images.
    a_errors: FrameErrors,
    /// Camera A's pose for this throw's frames (bumped after its calibration, if so).
    a_pose: catchbench_camera::Pose,
    /// The light camera A's scene gets during this throw (a step, a flicker).
    a_lighting: Lighting,
    /// Half the tracker's window, px, when only the windows are rendered.
    window_half_px: Option<u32>,
    /// Camera B, when it observes the passage.
    b: Option<&'s CameraBSpec>,
    /// B's and camera A's triggered shot's seeds.
    b_seeds: BSeeds,
    /// The passage time expected from the barrier speed, s.
    t_expected_s: Option<f64>,
    /// B's background and its window's frames (empty without B or an expected time).
    b_requests: Vec<FrameRequest>,
}

impl<'s> Schedule<'s> {
    fn new(scene: &'s Scene, seed: u64, physics: &PhysicsThrow, opts: ThrowOptions) -> Self {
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
struct FrameErrors {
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

    fn is_dropped(&self, k: usize) -> bool {
        self.dropped.get(k).copied().unwrap_or(false)
    }

    /// The time the PC stamps on frame k, exposed at `t_s`.
    fn stamped(&self, k: usize, t_s: f64) -> f64 {
        t_s + self.stamp_error_s.get(k).copied().unwrap_or(0.0)
    }

    /// Detection `k` (camera A's frame k; the triggered shot after the last frame) with
    /// the centre error a real image adds.
    fn with_centre_error(&self, k: usize, d: Option<Detection>) -> Option<Detection> {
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

/// Camera A's frames rendered before tracking starts (full-frame mode only: window mode
/// crops a background per frame and renders each frame as it is tracked).
#[derive(Default)]
struct Upfront {
    /// Camera A's background.
    background: Option<Frame>,
    /// Camera A's frames in time order (taken as they are tracked).
    a_frames: Vec<Option<Frame>>,
}

/// The tracker's hints (Section IV-B): where the paper's predictor expects the ball at
/// a time from the detections that had arrived by then, and how large it looks there.
struct Hinter<'a> {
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
    fn new(scene: &Scene, camera: &'a Camera, v0_measured_m_s: Option<f64>) -> Self {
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
    fn at(&self, t_s: f64, detections: &[PixelObservation]) -> Option<Hint> {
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
    fn expected_m(&self, t_s: f64, known: &[PixelObservation]) -> Option<[f64; 3]> {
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
fn arrived_by(detections: &[PixelObservation], t_s: f64, latency_s: f64) -> Vec<PixelObservation> {
    detections
        .iter()
        .copied()
        .filter(|d| d.t_s + latency_s <= t_s)
        .collect()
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

/// The throw's record of what the cameras saw (ground truth beside it), and its frames
/// when they are kept.
#[derive(Default)]
struct ThrowLog {
    observations: Vec<ObservationRow>,
    frames: Vec<Frame>,
}

/// Camera A's tracking: its detections in time order, and how many frames it had.
#[derive(Clone, Debug, Default)]
struct TrackedA {
    detections: Vec<PixelObservation>,
    frames_rendered: usize,
    /// Frames lost on the way to the PC (`cameras.a.drop_probability`).
    dropped: usize,
    /// Frames in which the ball's centre was behind the gripper (the true camera's view).
    hidden: usize,
}

/// The gantry's plans in one throw while camera A's frames are tracked: under `paper`
/// and `oracle` the first estimator's move (made once a frame needs it), under
/// `replan` a chain per estimator.
enum Plans {
    Deadline(DeadlineMove),
    Replan(Vec<ReplanChain>),
}

/// Camera A's frame k of one throw, for each of its lanes: the hints and grippers, the
/// frames already at hand and the requests for the others.
struct FrameK {
    k: usize,
    t_s: f64,
    tracker_seed: u64,
    hints: Vec<Option<Hint>>,
    grippers: Vec<Option<[f64; 3]>>,
    /// By lane, in full-frame mode: the frame rendered up front, where its gripper is
    /// the one drawn there (else rendered now).
    ready: Vec<Option<Frame>>,
    requests: Vec<FrameRequest>,
}

/// Camera A's shot triggered by camera B, asked of the renderer: the shot and its
/// background.
struct PendingShot {
    t_s: f64,
    hint: Option<Hint>,
    requests: Vec<FrameRequest>,
}

impl lockstep::AsksFrames for FrameK {
    fn take_requests(&mut self) -> Vec<FrameRequest> {
        std::mem::take(&mut self.requests)
    }
}

impl lockstep::AsksFrames for PendingShot {
    fn take_requests(&mut self) -> Vec<FrameRequest> {
        std::mem::take(&mut self.requests)
    }
}

impl ThrowStages<'_> {
    /// The gantry policy's plans before the first frame.
    fn plans(&self, estimators: &[Box<dyn Estimator>]) -> Plans {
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
    fn lanes<'p>(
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
    fn finish_plans(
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
            .then_some([self.scene.gate.x_m, s.y_m, s.z_m])
    }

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

    /// Camera A's frames rendered before tracking: in full-frame mode its background
    /// and, under `paper`, its frames (the gripper rests at home through the frames the
    /// policy uses; under `replan` it leaves with the first estimate, differently for
    /// each estimator, and under `oracle` at the launch: their frames are rendered as
    /// they are tracked). None in window mode.
    fn upfront_requests(&self) -> Vec<FrameRequest> {
        let (s, shots) = (self.schedule, self.shots);
        if s.window_half_px.is_some() {
            return Vec::new();
        }
        let full = shots.full();
        let mut requests = vec![shots.request(s.t_launch_s, false, s.a_background_seed, full)];
        if self.scene.gantry.policy == GantryPolicy::Paper {
            requests.extend(
                s.a_times_s
                    .iter()
                    .zip(&s.a_frame_seeds)
                    .map(|(&t, &seed)| shots.request(t, true, seed, full)),
            );
        }
        requests
    }

    /// The frames of [`Self::upfront_requests`], rendered.
    fn upfront(&self, frames: Vec<Frame>) -> Result<Upfront, BenchError> {
        if self.schedule.window_half_px.is_some() {
            return Ok(Upfront::default());
        }
        let mut frames = frames.into_iter();
        let background = frames
            .next()
            .ok_or_else(|| self.no_frame("the renderer returned no background frame".to_owned()))?;
        Ok(Upfront {
            background: Some(background),
            a_frames: frames.map(Some).collect(),
        })
    }

    /// Camera A's frame `k` for each lane, its hint from the detections that lane had by
    /// then and its gripper where the lane says. None past this throw's last frame, or
    /// when the frame is lost on the way to the PC (the tracker never sees it: logged
    /// and counted).
    fn frame_k(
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
        let (ready, requests) =
            self.camera_a_requests(&mut run.upfront, k, t_s, frame_seed, &hints, &grippers);
        Some(FrameK {
            k,
            t_s,
            tracker_seed,
            hints,
            grippers,
            ready,
            requests,
        })
    }

    /// What frame `k` at `t_s` needs rendered for each lane, the gripper where that lane
    /// has it: in full-frame mode the frame (unless the one rendered up front shows the
    /// same gripper); in window mode the background crop and the frame's, exactly the
    /// pixels a full frame's crop has (the sensor noise is keyed by sensor pixel), far
    /// fewer to render. The background is the set-up's before the throw, with the
    /// gripper at home.
    fn camera_a_requests(
        &self,
        upfront: &mut Upfront,
        k: usize,
        t_s: f64,
        frame_seed: u64,
        hints: &[Option<Hint>],
        grippers: &[Option<[f64; 3]>],
    ) -> (Vec<Option<Frame>>, Vec<FrameRequest>) {
        let shots = self.shots;
        let Some(half) = self.schedule.window_half_px else {
            let upfront_frame = upfront.a_frames.get_mut(k).and_then(Option::take);
            let mut requests = Vec::new();
            let ready = grippers
                .iter()
                .map(|&g| {
                    let ready = upfront_frame
                        .as_ref()
                        .filter(|_| shots.gripper_center_m == g)
                        .cloned();
                    if ready.is_none() {
                        requests.push(shots.request_with_gripper(
                            t_s,
                            true,
                            frame_seed,
                            shots.full(),
                            g,
                        ));
                    }
                    ready
                })
                .collect();
            return (ready, requests);
        };
        let requests = hints
            .iter()
            .zip(grippers)
            .flat_map(|(hint, &g)| {
                let roi = self.window(half, hint.as_ref());
                [
                    shots.request(
                        self.schedule.t_launch_s,
                        false,
                        self.schedule.a_background_seed,
                        roi,
                    ),
                    shots.request_with_gripper(t_s, true, frame_seed, roi, g),
                ]
            })
            .collect();
        (Vec::new(), requests)
    }

    /// Each lane's frame of `frame` and, in window mode, its background crop, from
    /// `rendered` (the frames of its requests).
    fn camera_a_shots(
        &self,
        frame: &mut FrameK,
        rendered: Vec<Frame>,
    ) -> Result<Vec<(Frame, Option<Frame>)>, BenchError> {
        let t_s = frame.t_s;
        let no_frame = || self.no_frame(format!("the renderer returned no frame for t = {t_s} s"));
        let mut rendered = rendered.into_iter();
        if self.schedule.window_half_px.is_none() {
            return std::mem::take(&mut frame.ready)
                .into_iter()
                .map(|f| {
                    f.or_else(|| rendered.next())
                        .map(|f| (f, None))
                        .ok_or_else(no_frame)
                })
                .collect();
        }
        let mut out = Vec::with_capacity(frame.grippers.len());
        while let (Some(bg), Some(f)) = (rendered.next(), rendered.next()) {
            out.push((f, Some(bg)));
        }
        if out.len() != frame.grippers.len() {
            return Err(no_frame());
        }
        Ok(out)
    }

    /// Tracks frame k of each lane (`rendered`: the frames of `frame`'s requests) with
    /// only its pixels, its time and its hint.
    fn track_frame_k(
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

    /// The tracker's window around the hint, else the whole sensor.
    fn window(&self, half_px: u32, hint: Option<&Hint>) -> Roi {
        let (width, height) = self.shots.size_px();
        hint.and_then(|h| h.center_px)
            .and_then(|c| tracker_window(c, half_px, width, height))
            .unwrap_or_else(|| self.shots.full())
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

    /// An observation row of `camera` at `t_s` with only the truth filled in.
    fn truth_row(&self, t_s: f64, camera: &'static str, true_cam: &Camera) -> ObservationRow {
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

    fn no_frame(&self, reason: String) -> BenchError {
        BenchError::Scene {
            scene: self.scene.name.clone(),
            reason,
        }
    }

    /// Camera B's part of the measured passage (Section II-A, V): its frames, widened
    /// until they hold the trigger when they do not (this throw's own renders, rarely
    /// needed), its detections and the trigger; and when camera A's triggered shot is
    /// taken, if B triggered.
    fn b_passage(
        &self,
        renderer: &mut Renderer,
        run: &mut ThrowRun,
        b_frames: Vec<Frame>,
    ) -> Result<(MeasuredPassage, Option<f64>), BenchError> {
        let s = self.schedule;
        let b_frames = match (s.b, s.t_expected_s) {
            (Some(b), Some(t)) if !b_frames.is_empty() => {
                render_alone(renderer, &mut run.clock, lockstep::render_b, |r| {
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
    fn shot_request(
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
    fn shot_taken(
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

    /// The throw's outcome once its stages have run: each estimator's record with the
    /// verdict and the events that happened in the throw, what the cameras saw, the
    /// gantry's trace and the estimators' inputs.
    fn outcome(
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

    /// The gantry's moves under the scene's policy, for each estimator on the same
    /// detections, and the verdict when the ball crosses the plane. The records come
    /// in the order of `estimators`; the gantry trace is the first's.
    fn judge(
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

    /// The gripper's home, at rest.
    fn home(&self) -> GantryState {
        gantry_home(self.scene)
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

    /// When the barrier speed is known: the second barrier's timer reading, s.
    fn speed_known_s(&self) -> Option<f64> {
        self.schedule.v0_measured_m_s?;
        self.physics.barriers.measured_times_s[1]
    }

    /// The measurements an estimator gets: the barrier speed and readings, and the
    /// `detections`.
    fn measurements<'d>(&self, detections: &'d [PixelObservation]) -> Measurements<'d> {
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

    /// `est`'s prediction from `detections` (too few: the scene's minimum refused).
    fn predict_with(
        &self,
        clock: &mut StageTimes,
        est: &dyn Estimator,
        detections: &[PixelObservation],
    ) -> Result<Prediction, PredictError> {
        let required = self.scene.predictor.min_detections;
        if detections.len() < required {
            return Err(PredictError::TooFewDetections {
                required,
                actual: detections.len(),
            });
        }
        let m = self.measurements(detections);
        timed(&mut clock.estimators_s, || est.predict(self.cal_cam, &m))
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
        let prediction = self.predict_with(clock, est, &usable);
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
            match self.predict_with(clock, est, &detections[..=k]) {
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

/// Predicted minus measured passage [y, z] (how the paper scored), when both exist.
pub(crate) fn measured_error(
    p: Option<&Prediction>,
    pass_meas_m: Option<[f64; 2]>,
) -> Option<[f64; 2]> {
    p.zip(pass_meas_m).map(|(p, [y, z])| [p.y_m - y, p.z_m - z])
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
struct Motion {
    prediction: Result<Prediction, PredictError>,
    gantry: Option<Gantry>,
    used: usize,
    command_time_s: f64,
}

/// Where the gripper is in camera A's frame at a time, given the detections tracked so
/// far (the gantry's plans follow them) and the stage clock.
type GripperPath<'p> =
    dyn FnMut(f64, &[PixelObservation], &mut StageTimes) -> Option<[f64; 3]> + 'p;

/// One estimator's gantry under the re-planning policy, advanced detection by
/// detection as camera A's frames are tracked.
struct ReplanChain {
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
struct DeadlineMove {
    gantry: Option<Option<Gantry>>,
}

impl DeadlineMove {
    /// The gantry after the move (none: it did not move), `motion` computing it the first
    /// time.
    fn gantry(&mut self, motion: impl FnOnce() -> Motion) -> Option<&Gantry> {
        self.gantry.get_or_insert_with(|| motion().gantry).as_ref()
    }
}

/// What camera B and camera A's triggered shot measured of one passage.
#[derive(Clone, Copy, Debug, Default)]
struct MeasuredPassage {
    frames_b_rendered: usize,
    frames_b_detected: usize,
    t_trigger_s: Option<f64>,
    t_shot_a_s: Option<f64>,
    t_pass_meas_s: Option<f64>,
    /// [y, z], m.
    pass_meas_m: Option<[f64; 2]>,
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
            let s = plan.state_at(g.t_s);
            let dy = s.y_m - g.position_m[1];
            let dz = s.z_m - g.position_m[2];
            record.gripper_at_pass_m = Some([s.y_m, s.z_m]);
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

/// The gantry trace at 1 ms from release to `t_end_s`.
fn gantry_trace(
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
