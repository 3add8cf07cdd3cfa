//! The range experiment of Section II: N throws of one device and object through the
//! gate, no catching; the passages and eq. 1's ranges.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::PhysicsError;
use crate::device_a::{DeviceAParams, launch_device_a};
use crate::device_b::{DeviceBParams, launch_device_b};
use crate::flight::Termination;
use crate::object::ObjectParams;
use crate::object_flight::{AirEffects, ObjectFlightParams, Release, simulate_object_flight};

/// RNG stream of a throw's device draws (ChaCha8 stream number).
/// (The bench's `Stream::Launch`.)
pub const LAUNCH_STREAM: u64 = 1;
/// RNG stream of a throw's air draws (c_w scatter, turbulence).
/// (The bench's `Stream::Turbulence`.)
pub const AIR_STREAM: u64 = 2;

/// The throwing device of a range experiment (each carries its object).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Device {
    /// Torsion-spring arm.
    A(DeviceAParams),
    /// Spring ram on a guide rail.
    B(DeviceBParams),
}

impl Device {
    /// Device A with its defaults and `object` in the cup.
    pub fn a(object: ObjectParams) -> Self {
        Device::A(DeviceAParams {
            object,
            ..DeviceAParams::default()
        })
    }

    /// Device B with its defaults and `object` on the rail.
    pub fn b(object: ObjectParams) -> Self {
        Device::B(DeviceBParams {
            object,
            ..DeviceBParams::default()
        })
    }

    /// The object thrown.
    pub fn object(&self) -> ObjectParams {
        match self {
            Device::A(p) => p.object,
            Device::B(p) => p.object,
        }
    }

    /// Simulates the device and returns the release.
    pub fn launch<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Result<Release, PhysicsError> {
        match self {
            Device::A(p) => launch_device_a(p, rng),
            Device::B(p) => launch_device_b(p, rng),
        }
    }
}

/// Everything a range experiment needs besides the seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeSetup {
    /// Device and object.
    pub device: Device,
    /// Gravity (along -Z), m/s^2.
    pub gravity_m_s2: f64,
    /// Air density, kg/m^3 (real air at 20 C; the paper's 1.294 is air at about 0 C).
    pub density_kg_m3: f64,
    /// SD of the per-throw drag coefficient (absolute; Cross & Lindsey's +-0.024).
    pub drag_coefficient_sd: f64,
    /// Air effects of the flight.
    pub effects: AirEffects,
    /// X of the gate plane, m (3 m from the acceleration endpoint, Section II-A).
    pub gate_x_m: f64,
    /// Flight step, s.
    pub dt_s: f64,
    /// Flight time limit, s.
    pub max_flight_s: f64,
    /// Floor height, m.
    pub floor_z_m: f64,
}

impl RangeSetup {
    /// The defaults of the fitted noise model around `device`.
    pub fn new(device: Device) -> Self {
        Self {
            device,
            gravity_m_s2: 9.81,
            density_kg_m3: 1.204,
            drag_coefficient_sd: 0.024,
            effects: AirEffects::default(),
            gate_x_m: 3.0,
            dt_s: 1.0e-3,
            max_flight_s: 0.8,
            floor_z_m: 0.0,
        }
    }
}

/// One passage through the gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passage {
    /// Index of the throw in the seed list.
    pub throw: usize,
    /// Crossing time, s.
    pub t_pass_s: f64,
    /// Horizontal position in the gate plane, m.
    pub y_m: f64,
    /// Vertical position in the gate plane, m.
    pub z_m: f64,
    /// True launch speed along X at release, m/s.
    pub v0_true_m_s: f64,
}

/// The passages and eq. 1's ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeResult {
    /// Throws attempted.
    pub throws: usize,
    /// Throws that crossed the gate, in throw order.
    pub passages: Vec<Passage>,
    /// Mean horizontal passage position, m.
    pub mean_y_m: f64,
    /// Mean vertical passage position, m.
    pub mean_z_m: f64,
    /// |max Y - min Y| (eq. 1), m.
    pub range_y_m: f64,
    /// |max Z - min Z| (eq. 1), m.
    pub range_z_m: f64,
}

/// Eq. 1 over `passages`: (mean y, mean z, range y, range z); zeros if empty.
pub fn ranges(passages: &[Passage]) -> (f64, f64, f64, f64) {
    if passages.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let n = passages.len() as f64;
    let (mut lo_y, mut hi_y, mut lo_z, mut hi_z) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let (mut sy, mut sz) = (0.0, 0.0);
    for p in passages {
        lo_y = lo_y.min(p.y_m);
        hi_y = hi_y.max(p.y_m);
        lo_z = lo_z.min(p.z_m);
        hi_z = hi_z.max(p.z_m);
        sy += p.y_m;
        sz += p.z_m;
    }
    (sy / n, sz / n, (hi_y - lo_y).abs(), (hi_z - lo_z).abs())
}

/// One physics-only throw: the device, then the flight to the gate. Deterministic in
/// `seed` (ChaCha8, stream [`LAUNCH_STREAM`] for the device, [`AIR_STREAM`] for the
/// air). Returns the release and the passage (`None` if it did not reach the gate).
pub fn throw_through_gate(
    setup: &RangeSetup,
    seed: u64,
) -> Result<(Release, Option<crate::flight::GatePass>), PhysicsError> {
    let mut launch_rng = ChaCha8Rng::seed_from_u64(seed);
    launch_rng.set_stream(LAUNCH_STREAM);
    let mut air_rng = ChaCha8Rng::seed_from_u64(seed);
    air_rng.set_stream(AIR_STREAM);
    let release = setup.device.launch(&mut launch_rng)?;
    let object = setup.device.object();
    let n: f64 = StandardNormal.sample(&mut air_rng);
    let cw = (object.drag_coefficient + n * setup.drag_coefficient_sd).max(0.0);
    let fp = ObjectFlightParams {
        gravity_m_s2: setup.gravity_m_s2,
        dt_s: setup.dt_s,
        max_flight_s: setup.max_flight_s,
        object,
        density_kg_m3: setup.density_kg_m3,
        drag_coefficient: cw,
        effects: setup.effects,
        release,
        gate_x_m: setup.gate_x_m,
        floor_z_m: setup.floor_z_m,
        after_gate_s: 0.0,
    };
    let flight = simulate_object_flight(&fp, &mut air_rng)?;
    let gate = match flight.termination() {
        Termination::PassedGate => flight.gate(),
        _ => None,
    };
    Ok((release, gate))
}

/// N throws through the gate, one per seed (the bench derives them as SplitMix64 of
/// (scene seed, i)); returns the passages and eq. 1's ranges.
pub fn range_experiment(setup: &RangeSetup, seeds: &[u64]) -> Result<RangeResult, PhysicsError> {
    let mut passages = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        let (release, gate) = throw_through_gate(setup, seed)?;
        if let Some(g) = gate {
            passages.push(Passage {
                throw: i,
                t_pass_s: g.t_s,
                y_m: g.position_m[1],
                z_m: g.position_m[2],
                v0_true_m_s: release.velocity_m_s[0],
            });
        }
    }
    let (mean_y_m, mean_z_m, range_y_m, range_z_m) = ranges(&passages);
    Ok(RangeResult {
        throws: seeds.len(),
        passages,
        mean_y_m,
        mean_z_m,
        range_y_m,
        range_z_m,
    })
}
