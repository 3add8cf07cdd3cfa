//! Per-throw seeds, and the random streams of one throw: every source of randomness of
//! a throw draws from its own ChaCha8 stream, keyed by (seed, source), so that switching
//! one source off or changing how much another draws leaves the others unchanged
//! (common random numbers).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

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
    /// Which ball of the scene's `[balls]` a throw uses (`order = "random"`).
    Ball = 13,
    /// The observer's picture times and its hand-clicked points (`[observer]`).
    Observer = 14,
}

/// The generator of one stream of one throw.
pub fn stream(seed: u64, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(which as u64);
    rng
}

/// The seed of throw `index` of a study seeded with `study_seed`: SplitMix64 mixing of
/// `study_seed + (index + 1) * φ·2⁶⁴`. The one rule: the bench (the range experiment,
/// camera B's frame seeds, its range-fit test) uses this function, so a study's throw i
/// and `catchbench throw --seed throw_seed(S, i)` are the same throw.
///
/// Every sweep point and every estimator of throw i gets this same seed (common random
/// numbers: the comparisons between them are paired).
pub fn throw_seed(study_seed: u64, index: u64) -> u64 {
    const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut z = study_seed.wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64's published first outputs for state 0 (seed 0, throws 0, 1, 2): the
    /// mixing must be the reference one, or studies and single throws disagree.
    #[test]
    fn matches_reference_splitmix64() {
        assert_eq!(throw_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(throw_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(throw_seed(0, 2), 0x06C4_5D18_8009_454F);
    }
}
