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
}

/// The generator of one stream of one throw.
pub fn stream(seed: u64, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(which as u64);
    rng
}

/// The seed of throw `index` of a study seeded with `study_seed` (SplitMix64 mixing).
pub fn throw_seed(study_seed: u64, index: u64) -> u64 {
    let mut z = study_seed
        .wrapping_add(index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
