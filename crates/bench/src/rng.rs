//! Deterministic random streams: every source of randomness of a throw draws from its
//! own ChaCha8 stream, keyed by (seed, source), so that switching one source off or
//! changing how much another draws leaves the others unchanged (common random numbers).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The sources of randomness of one throw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Launch speed, angles, release time and this throw's c_w.
    Launch = 1,
    /// The turbulent side force.
    Turbulence = 2,
    /// Light-barrier jitter and faults.
    Barriers = 3,
    /// Camera sensor noise seeds.
    Sensor = 4,
    /// The tracker's random 20 % of edge points.
    Tracker = 5,
    /// Camera B's sensor noise seeds, and those of camera A's triggered shot.
    SensorB = 6,
    /// The error added to camera A's detected centres (`tracker.centre_noise_px`).
    CentreNoise = 7,
    /// Which of camera A's frames are lost on the way to the PC (`drop_probability`).
    FrameDrop = 8,
    /// The error of the PC's timestamps of camera A's frames (`timestamp_jitter_sd_s`).
    TimestampJitter = 9,
    /// Which light-barrier edges come late (`barriers.late_edge_probability`).
    LateEdge = 10,
    /// Camera A's pose bumped after calibration, drawn per throw (`bump_sd_deg`, `_mm`).
    CameraBump = 11,
    /// Camera A's lighting: whether and when it steps, the flicker's phase
    /// (`light_step_probability`, `light_flicker_amplitude`).
    Lighting = 12,
}

/// The generator of one stream of one throw.
pub fn stream(seed: u64, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(which as u64);
    rng
}

/// The seed of throw `index` of a study (one rule, the study's).
pub use catchbench_study::throw_seed;
