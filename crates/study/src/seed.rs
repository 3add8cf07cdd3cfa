//! Per-throw seeds.

/// The seed of throw `index` of a study seeded with `study_seed`: SplitMix64 mixing of
/// `study_seed + (index + 1) * φ·2⁶⁴`. The one rule: `catchbench-bench` (the range
/// experiment, camera B's frame seeds) and the physics crate's range-fit test use this
/// function, so a study's throw i and `catchbench throw --seed throw_seed(S, i)` are the
/// same throw.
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
