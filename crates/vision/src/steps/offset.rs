//! The global brightness offset between a frame and its background: the median of the
//! signed difference over the region, from a candidate taken on a subsample of rows and
//! checked on every pixel.

use catchbench_camera::Frame;

use super::{LANES, Rect, check_pair, for_rows};
use crate::error::VisionError;

/// A global brightness change between frame and background, DN: the median of the
/// signed difference `I − B` over `region` (frame-local). The ball covers a minority of
/// the region, so the median is the background's. 0 for an empty region.
pub fn background_offset_dn(
    frame: &Frame,
    background: &Frame,
    region: Rect,
) -> Result<i32, VisionError> {
    // A candidate from every `OFFSET_SUBSAMPLE_ROWS`-th row, verified on all pixels by
    // two counts (vectorised): it is the median iff fewer than half of the differences
    // lie below it and at least half at or below it. Otherwise the full histogram.
    let n = region.len() as u64;
    if n == 0 {
        check_pair(frame, background)?;
        return Ok(0);
    }
    let half = n.div_ceil(2);
    let candidate = offset_histogram(frame, background, region, OFFSET_SUBSAMPLE_ROWS)?;
    if let Some(m) = candidate.filter(|m| (-255..=255).contains(m)) {
        let m = m as i16;
        let (mut below, mut at_or_below) = (0u64, 0u64);
        for_rows(frame, background, region, |a, b, _| {
            let (lt, le) = count_at_or_below(a, b, m);
            below += lt;
            at_or_below += le;
        })?;
        if below < half && at_or_below >= half {
            return Ok(i32::from(m));
        }
    }
    Ok(offset_histogram(frame, background, region, 1)?.unwrap_or(0))
}

/// Chunks of `LANES` bytes per block whose per-lane `u16` counts cannot overflow.
const BLOCK_CHUNKS: usize = 4096;

/// `(#(p − q < m), #(p − q ≤ m))` over the pixel pairs of two rows, in fixed-width
/// lanes the compiler vectorises.
fn count_at_or_below(a: &[u8], b: &[u8], m: i16) -> (u64, u64) {
    let (mut below, mut at_or_below) = (0u64, 0u64);
    for (ba, bb) in a
        .chunks(LANES * BLOCK_CHUNKS)
        .zip(b.chunks(LANES * BLOCK_CHUNKS))
    {
        let (mut lt, mut le) = ([0u16; LANES], [0u16; LANES]);
        let (ca, cb) = (ba.chunks_exact(LANES), bb.chunks_exact(LANES));
        let (ra, rb) = (ca.remainder(), cb.remainder());
        for (x, y) in ca.zip(cb) {
            let (Ok(x), Ok(y)) = (<&[u8; LANES]>::try_from(x), <&[u8; LANES]>::try_from(y)) else {
                continue;
            };
            for i in 0..LANES {
                let d = i16::from(x[i]) - i16::from(y[i]);
                lt[i] += u16::from(d < m);
                le[i] += u16::from(d <= m);
            }
        }
        below += lt.iter().map(|&v| u64::from(v)).sum::<u64>();
        at_or_below += le.iter().map(|&v| u64::from(v)).sum::<u64>();
        for (&p, &q) in ra.iter().zip(rb) {
            let d = i16::from(p) - i16::from(q);
            below += u64::from(d < m);
            at_or_below += u64::from(d <= m);
        }
    }
    (below, at_or_below)
}

/// A candidate for [`background_offset_dn`]: the median of `I − B` over every 16th row of
/// `region`, clamped to ±255 DN (`None`: no pixel).
/// [`motion_mask_counting`](super::motion_mask_counting) tells whether it is the whole
/// region's median.
pub fn background_offset_candidate(
    frame: &Frame,
    background: &Frame,
    region: Rect,
) -> Result<Option<i32>, VisionError> {
    Ok(
        offset_histogram(frame, background, region, OFFSET_SUBSAMPLE_ROWS)?
            .map(|m| m.clamp(-255, 255)),
    )
}

/// Rows of the region the median's candidate is taken from: every 16th (30 rows of a
/// 480-row frame: ~22 000 differences, whose median is the whole region's in all but
/// contrived frames; the check below makes the answer exact either way).
const OFFSET_SUBSAMPLE_ROWS: usize = 16;

/// The median of `I − B` over every `step`-th row of `region` (the lower median), from a
/// histogram; `None` if no pixel.
fn offset_histogram(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    step: usize,
) -> Result<Option<i32>, VisionError> {
    // Four interleaved histograms, so that consecutive pixels with the same difference
    // (most of them: the noise's few DN) do not wait on each other's increment. Bin
    // `p + 255 − q` lies in 0..=510; `& 511` keeps the index in range without a check.
    let mut hists = [[0u32; 512]; 4];
    let step = step.max(1);
    for_rows(frame, background, region, |a, b, r| {
        if r % step != 0 {
            return;
        }
        let bin = |p: u8, q: u8| (usize::from(p) + 255 - usize::from(q)) & 511;
        let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
        let (ra, rb) = (ca.remainder(), cb.remainder());
        for (x, y) in ca.zip(cb) {
            for (h, (&p, &q)) in hists.iter_mut().zip(x.iter().zip(y)) {
                h[bin(p, q)] += 1;
            }
        }
        for (&p, &q) in ra.iter().zip(rb) {
            hists[0][bin(p, q)] += 1;
        }
    })?;
    let count = |k: usize| -> u64 { hists.iter().map(|h| u64::from(h[k & 511])).sum() };
    let n: u64 = (0..511).map(count).sum();
    if n == 0 {
        return Ok(None);
    }
    let half = n.div_ceil(2);
    let mut acc = 0u64;
    for bin in 0..511 {
        acc += count(bin);
        if acc >= half {
            return Ok(Some(bin as i32 - 255));
        }
    }
    Ok(None)
}
