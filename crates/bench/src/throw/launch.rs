//! The physics of a throw: the launch it draws (the device's release and this throw's
//! c_w), the flight and the light barriers' readings. The ground truth every later stage
//! reads only through the flight.

use catchbench_physics::{
    AirEffects, BarrierReading, BarrierSensor, DeviceAParams, DeviceBParams, Flight, LightBarrier,
    ObjectFlightParams, ObjectParams, Release, TurbulenceModel, launch_device_a, launch_device_b,
    simulate_object_flight,
};
use catchbench_scene::{Device, DeviceA, DeviceB, LaunchModel, Scene};
use catchbench_study::{Stream, stream};
use rand_distr::{Distribution, StandardNormal};

use crate::BenchError;

/// What one throw's launch drew: the object it flies (the scene's, or the throw's ball of
/// a ball set), the release state and this throw's c_w.
#[derive(Clone, Copy, Debug)]
pub(super) struct Launch {
    pub(super) object: ObjectParams,
    pub(super) release: Release,
    pub(super) drag_coefficient: f64,
}

/// A zero-mean normal draw with standard deviation `sd` (0 gives exactly 0).
fn gauss<R: rand::Rng + ?Sized>(rng: &mut R, sd: f64) -> f64 {
    let n: f64 = StandardNormal.sample(rng);
    n * sd
}

/// The physics crate's description of the scene's (nominal) object.
fn object_params(scene: &Scene) -> ObjectParams {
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

/// The object throw `seed` flies: the scene's, or its ball of the scene's `[balls]`
/// (its own mass, radius and mean c_w; the shell keeps the nominal wall).
fn thrown_object(scene: &Scene, seed: u64) -> ObjectParams {
    let nominal = object_params(scene);
    match crate::ball_set::ball_of_throw(scene, seed) {
        Some(b) => ObjectParams {
            mass_kg: b.mass_kg,
            radius_m: b.radius_m,
            drag_coefficient: b.drag_coefficient,
            ..nominal
        },
        None => nominal,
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

fn device_a_params(
    scene: &Scene,
    object: ObjectParams,
    d: &DeviceA,
    trigger_time_s: f64,
) -> DeviceAParams {
    DeviceAParams {
        object,
        release_point_m: scene.launcher.release_point_m,
        trigger_time_s,
        gravity_m_s2: scene.world.gravity_m_s2,
        device: *d,
    }
}

fn device_b_params(
    scene: &Scene,
    object: ObjectParams,
    d: &DeviceB,
    trigger_time_s: f64,
) -> DeviceBParams {
    DeviceBParams {
        object,
        release_point_m: scene.launcher.release_point_m,
        trigger_time_s,
        gravity_m_s2: scene.world.gravity_m_s2,
        device: *d,
    }
}

/// Runs the scene's device once; `nominal` switches its scatter off.
fn run_device<R: rand::Rng + ?Sized>(
    scene: &Scene,
    object: ObjectParams,
    trigger_time_s: f64,
    nominal: bool,
    rng: &mut R,
) -> Result<Option<Release>, BenchError> {
    let l = &scene.launcher;
    Ok(match (l.device, l.device_a, l.device_b) {
        (Device::A, Some(d), _) => {
            let d = if nominal { d.without_scatter() } else { d };
            Some(launch_device_a(
                &device_a_params(scene, object, &d, trigger_time_s),
                rng,
            )?)
        }
        (Device::B, _, Some(d)) => {
            let d = if nominal { d.without_scatter() } else { d };
            Some(launch_device_b(
                &device_b_params(scene, object, &d, trigger_time_s),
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
    let lead =
        run_device(scene, object_params(scene), 0.0, true, &mut unused)?.map_or(0.0, |r| r.t_s);
    if let Ok(mut m) = cache.lock() {
        m.insert(key, lead);
    }
    Ok(lead)
}

fn draw_launch(scene: &Scene, seed: u64) -> Result<Launch, BenchError> {
    let l = &scene.launcher;
    let mut rng = stream(seed, Stream::Launch);
    let object = thrown_object(scene, seed);
    // Always draw every value, in a fixed order, so streams stay aligned across --ideal.
    let dc = gauss(&mut rng, scene.air.drag_coefficient_sd);
    let drag_coefficient = (object.drag_coefficient + dc).max(0.0);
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
            // The device is triggered early enough that its nominal release (of the
            // nominal object) falls at the scene's (known) release time.
            let lead = nominal_lead_s(scene)?;
            run_device(scene, object, l.release_time_s - lead, false, &mut rng)?.ok_or_else(
                || BenchError::Scene {
                    scene: scene.name.clone(),
                    reason: "launcher.model = \"spring\" needs the device's table".to_owned(),
                },
            )?
        }
    };
    Ok(Launch {
        object,
        release,
        drag_coefficient,
    })
}

fn flight_params(scene: &Scene, launch: &Launch) -> ObjectFlightParams {
    ObjectFlightParams {
        gravity_m_s2: scene.world.gravity_m_s2,
        dt_s: scene.world.physics_dt_s,
        max_flight_s: scene.world.max_flight_s,
        object: launch.object,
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
            // Where the second barrier really stands (the predictors take `spacing_m`).
            beam(b.first_after_release_m + b.spacing_m + b.spacing_error_m.unwrap_or(0.0)),
        ],
        timer_resolution_s: b.timer_resolution_s,
        timer_jitter_sd_s: b.timer_jitter_sd_s,
        fault_probability: b.fault_probability,
        late_edge_probability: b.late_edge_probability.unwrap_or(0.0),
        late_edge_s: b.late_edge_s.unwrap_or(0.0),
    }
}

pub(crate) fn nominal_direction(scene: &Scene) -> [f64; 3] {
    let (el, az) = (scene.launcher.elevation_rad, scene.launcher.azimuth_rad);
    [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
}

/// The physical part of a throw: what the launch drew, the flight, the barrier readings.
#[derive(Debug)]
pub struct PhysicsThrow {
    pub(super) launch: Launch,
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
    // A ball of a set interrupts the beams with its own radius.
    let edge_radius_m = match scene.balls {
        Some(_) => launch.object.radius_m,
        None => scene.object.bounding_radius_m(),
    };
    let barriers = barrier_sensor(scene).read(
        &flight,
        edge_radius_m,
        &mut stream(seed, Stream::Barriers),
        &mut stream(seed, Stream::LateEdge),
    );
    Ok(PhysicsThrow {
        launch,
        flight,
        barriers,
    })
}
