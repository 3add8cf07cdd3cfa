//! The image steps of Section IV-B, one function each, writing into caller-allocated
//! buffers so that a frame costs no allocation.
//!
//! Coordinates: a [`Rect`] is in the pixel coordinates of the image it cuts (for the
//! motion steps: frame-local, i.e. relative to `frame.roi`). Buffers are row-major with
//! the width of the image they hold.

use catchbench_camera::Frame;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{VisionError, check_len};
use crate::params::VoteMode;

/// Largest LoG kernel half-width, px: 4 σ of the largest σ (4 px) worth using on a
/// ball of 6–15 px radius.
pub const MAX_KERNEL_RADIUS_PX: usize = 16;

/// Half-width, in σ, of the truncated Gaussian kernels (the tails beyond 3 σ hold
/// 0.3 % of the weight).
const KERNEL_HALF_WIDTH_SIGMA: f64 = 3.0;

/// An edge pixel must lie within this many pixels (Chebyshev) of both a motion pixel
/// and a still pixel, i.e. on the boundary of the motion mask, px. Two pixels cover an
/// anti-aliased, slightly blurred edge whose 10 %–50 % points are up to ~1.5 px apart.
pub const EDGE_MASK_BOUNDARY_RADIUS_PX: usize = 2;

/// A motion pixel counts for the bounding box only with at least this many motion
/// pixels among its 8 neighbours, so that isolated noise pixels do not stretch it.
const BBOX_MIN_NEIGHBOURS: u32 = 2;

/// Gradients weaker than this (Sobel units, 8 × DN/px) give no direction to vote along.
const MIN_GRADIENT: f32 = 1e-3;

/// A rectangle of whole pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Rect {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Rect {
    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True if it holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The rectangle grown by `margin` on every side, clipped to `[0, w) × [0, h)`.
    pub fn grown_within(&self, margin: u32, w: u32, h: u32) -> Rect {
        let x0 = self.x0.saturating_sub(margin);
        let y0 = self.y0.saturating_sub(margin);
        let x1 = self
            .x0
            .saturating_add(self.width)
            .saturating_add(margin)
            .min(w);
        let y1 = self
            .y0
            .saturating_add(self.height)
            .saturating_add(margin)
            .min(h);
        Rect {
            x0,
            y0,
            width: x1.saturating_sub(x0),
            height: y1.saturating_sub(y0),
        }
    }
}

/// Checks a frame and its background: buffers match their ROIs, the background covers
/// the frame. Returns the background offset (columns, rows) of the frame's origin.
pub fn check_pair(frame: &Frame, background: &Frame) -> Result<(usize, usize), VisionError> {
    for (which, f) in [("frame", frame), ("background", background)] {
        if f.pixels.len() != f.roi.len() {
            return Err(VisionError::FrameSize {
                which,
                width: f.roi.width,
                height: f.roi.height,
                expected: f.roi.len(),
                actual: f.pixels.len(),
            });
        }
    }
    let (fr, br) = (frame.roi, background.roi);
    let covers = fr.x0 >= br.x0
        && fr.y0 >= br.y0
        && u64::from(fr.x0) + u64::from(fr.width) <= u64::from(br.x0) + u64::from(br.width)
        && u64::from(fr.y0) + u64::from(fr.height) <= u64::from(br.y0) + u64::from(br.height);
    if !covers {
        return Err(VisionError::BackgroundDoesNotCover {
            frame: fr,
            background: br,
        });
    }
    Ok(((fr.x0 - br.x0) as usize, (fr.y0 - br.y0) as usize))
}

/// Calls `f(frame_row, background_row, row_index)` for each row of `region`.
fn for_rows(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    mut f: impl FnMut(&[u8], &[u8], usize),
) -> Result<(), VisionError> {
    let (bx, by) = check_pair(frame, background)?;
    let fw = frame.roi.width as usize;
    let bw = background.roi.width as usize;
    let (x0, w) = (region.x0 as usize, region.width as usize);
    for r in 0..region.height as usize {
        let y = region.y0 as usize + r;
        let fs = y * fw + x0;
        let bs = (y + by) * bw + x0 + bx;
        match (
            frame.pixels.get(fs..fs + w),
            background.pixels.get(bs..bs + w),
        ) {
            (Some(a), Some(b)) => f(a, b, r),
            _ => {
                return Err(VisionError::BufferSize {
                    name: "region",
                    width: w,
                    height: region.height as usize,
                    expected: region.len(),
                    actual: frame.pixels.len(),
                });
            }
        }
    }
    Ok(())
}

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

/// Lanes of the explicitly vectorisable loops: 16 bytes, one SSE2 register.
const LANES: usize = 16;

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

/// `mask = |p − q − off| ≥ t` over the pixel pairs of two rows, in fixed-width lanes the
/// compiler vectorises; returns the number set. `off` in −255..=255, `t` in 0..=511.
fn mask_row(a: &[u8], b: &[u8], off: i16, t: u16, mask: &mut [u8]) -> u32 {
    let mut count = 0u32;
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut cm = mask.chunks_exact_mut(LANES);
    for ((x, y), m) in ca.zip(cb).zip(&mut cm) {
        let (Ok(x), Ok(y), Ok(m)) = (
            <&[u8; LANES]>::try_from(x),
            <&[u8; LANES]>::try_from(y),
            <&mut [u8; LANES]>::try_from(m),
        ) else {
            continue;
        };
        let mut n = 0u8;
        for i in 0..LANES {
            let v = (i16::from(x[i]) - i16::from(y[i]) - off).unsigned_abs();
            let on = u8::from(v >= t);
            m[i] = on;
            n += on;
        }
        count += u32::from(n);
    }
    for ((&p, &q), m) in ra.iter().zip(rb).zip(cm.into_remainder()) {
        let v = (i16::from(p) - i16::from(q) - off).unsigned_abs();
        *m = u8::from(v >= t);
        count += u32::from(*m);
    }
    count
}

/// `|p − q − off| ≥ t` in u8 arithmetic, 16 pixels to an SSE2 register: with the
/// saturating differences `p ⊖ q = max(p − q, 0)` and `q ⊖ p`, it is
/// `(p ⊖ q ≥ t + off) ∨ (q ⊖ p ≥ t − off)`, exact when both bounds lie in 1..=255 (any
/// `|off| < t ≤ 255 − |off|`: the tracker's 20 DN threshold with an offset under 20 DN).
/// The median check's counts `#(p − q < off)` and `#(p − q ≤ off)` are counts of
/// `s ≥ k` (k ≥ 1) for `s` one of the two differences, or their complements (see
/// [`U8Pass::new`]).
#[derive(Clone, Copy, Debug)]
struct U8Pass {
    k1: u8,
    k2: u8,
    /// The first count is taken on `q ⊖ p` (true) or on `p ⊖ q` (false), ...
    a_on_qp: bool,
    /// ... against this bound ...
    ka: u8,
    /// ... and is `w − #(s ≥ ka)` (true) or `#(s ≥ ka)` (false); the same for the second.
    a_complement: bool,
    b_on_qp: bool,
    kb: u8,
    b_complement: bool,
}

impl U8Pass {
    /// `None` when a bound falls outside 1..=255 (the wider paths then run).
    fn new(offset_dn: i32, t: i32) -> Option<Self> {
        let (k1, k2) = (t.checked_add(offset_dn)?, t.checked_sub(offset_dn)?);
        let (k1, k2) = (u8::try_from(k1).ok()?, u8::try_from(k2).ok()?);
        if k1 == 0 || k2 == 0 {
            return None;
        }
        // #(p − q < off) and #(p − q ≤ off), as counts of `s ≥ k` with k ≥ 1:
        //   off ≥ 1: w − #(p ⊖ q ≥ off),  w − #(p ⊖ q ≥ off + 1);
        //   off = 0: #(q ⊖ p ≥ 1),        w − #(p ⊖ q ≥ 1);
        //   off ≤ −1: #(q ⊖ p ≥ 1 − off), #(q ⊖ p ≥ −off).
        let ((a_on_qp, ka, a_complement), (b_on_qp, kb, b_complement)) = match offset_dn {
            1.. => ((false, offset_dn, true), (false, offset_dn + 1, true)),
            0 => ((true, 1, false), (false, 1, true)),
            _ => ((true, 1 - offset_dn, false), (true, -offset_dn, false)),
        };
        Some(Self {
            k1,
            k2,
            a_on_qp,
            ka: u8::try_from(ka).ok()?,
            a_complement,
            b_on_qp,
            kb: u8::try_from(kb).ok()?,
            b_complement,
        })
    }

    /// `(#(p − q < off), #(p − q ≤ off))` from the counts `#(s ≥ ka)`, `#(s ≥ kb)` over
    /// `w` pixels.
    fn median_counts(&self, w: u64, ca: u64, cb: u64) -> (u64, u64) {
        (
            if self.a_complement { w - ca } else { ca },
            if self.b_complement { w - cb } else { cb },
        )
    }
}

/// Pixels per block of the u8 pass: its u8 counts cannot overflow (≤ 255), and a
/// multiple of 16 and 32 bytes, so the vectorised loops leave no scalar tail within a row.
const U8_BLOCK_PX: usize = 224;

/// One row of the u8 pass ([`U8Pass`]): writes the mask of the pixel pairs of `a`, `b`
/// and returns `(motion pixels, #(s ≥ ka), #(s ≥ kb))`, the last two 0 unless `COUNT`.
fn mask_row_u8<const COUNT: bool>(
    a: &[u8],
    b: &[u8],
    k: U8Pass,
    mask: &mut [u8],
) -> (u32, u32, u32) {
    match (COUNT, k.a_on_qp, k.b_on_qp) {
        (false, _, _) => mask_row_u8_impl::<false, false, false>(a, b, k, mask),
        (true, false, false) => mask_row_u8_impl::<true, false, false>(a, b, k, mask),
        (true, true, false) => mask_row_u8_impl::<true, true, false>(a, b, k, mask),
        (true, false, true) => mask_row_u8_impl::<true, false, true>(a, b, k, mask),
        (true, true, true) => mask_row_u8_impl::<true, true, true>(a, b, k, mask),
    }
}

/// [`mask_row_u8`] with the counts' differences fixed: `q ⊖ p` if `SA` (`SB`), else
/// `p ⊖ q`.
/// A plain loop writes the mask; u8 folds over blocks of `U8_BLOCK_PX`, which cannot
/// overflow, count (all vectorised).
fn mask_row_u8_impl<const COUNT: bool, const SA: bool, const SB: bool>(
    a: &[u8],
    b: &[u8],
    k: U8Pass,
    mask: &mut [u8],
) -> (u32, u32, u32) {
    if COUNT {
        // One loop per block: the mask and the three counts.
        let (mut n, mut ca, mut cb) = (0u32, 0u32, 0u32);
        let blocks = mask
            .chunks_mut(U8_BLOCK_PX)
            .zip(a.chunks(U8_BLOCK_PX))
            .zip(b.chunks(U8_BLOCK_PX));
        for ((bm, ba), bb) in blocks {
            let (mut ln, mut la, mut lb) = (0u8, 0u8, 0u8);
            for ((m, &p), &q) in bm.iter_mut().zip(ba).zip(bb) {
                let (d1, d2) = (p.saturating_sub(q), q.saturating_sub(p));
                let on = u8::from(d1 >= k.k1) | u8::from(d2 >= k.k2);
                *m = on;
                ln = ln.wrapping_add(on);
                let (sa, sb) = (if SA { d2 } else { d1 }, if SB { d2 } else { d1 });
                la = la.wrapping_add(u8::from(sa >= k.ka));
                lb = lb.wrapping_add(u8::from(sb >= k.kb));
            }
            n += u32::from(ln);
            ca += u32::from(la);
            cb += u32::from(lb);
        }
        return (n, ca, cb);
    }
    for ((m, &p), &q) in mask.iter_mut().zip(a).zip(b) {
        let (d1, d2) = (p.saturating_sub(q), q.saturating_sub(p));
        *m = u8::from(d1 >= k.k1) | u8::from(d2 >= k.k2);
    }
    let n = mask
        .chunks(U8_BLOCK_PX)
        .map(|c| u32::from(c.iter().fold(0u8, |acc, &m| acc.wrapping_add(m))))
        .sum::<u32>();
    (n, 0, 0)
}

/// A frame's and its background's pixels over the same region.
type PixelPair<'a> = (&'a [u8], &'a [u8]);

/// The region's pixels of frame and background as two contiguous slices, when it spans
/// whole rows of both (a full-width frame against a background of the same columns):
/// the u8 pass then runs over the region in one go, not row by row (one loop tail per
/// frame instead of one per row). `None` otherwise, or for an empty region.
fn whole_rows<'a>(
    frame: &'a Frame,
    background: &'a Frame,
    region: Rect,
) -> Result<Option<PixelPair<'a>>, VisionError> {
    let (bx, by) = check_pair(frame, background)?;
    let w = region.width as usize;
    if w == 0
        || region.x0 != 0
        || bx != 0
        || w != frame.roi.width as usize
        || w != background.roi.width as usize
    {
        return Ok(None);
    }
    let n = region.len();
    let (fs, bs) = (region.y0 as usize * w, (region.y0 as usize + by) * w);
    Ok(frame
        .pixels
        .get(fs..fs + n)
        .zip(background.pixels.get(bs..bs + n)))
}

/// Writes each row's number of motion pixels of the `w`-wide mask to `rows` (u8 folds
/// over blocks, vectorised); returns their sum.
fn row_counts(mask: &[u8], w: usize, rows: &mut [u32]) -> u32 {
    let mut total = 0;
    for (m, c) in mask.chunks(w.max(1)).zip(rows.iter_mut()) {
        let n = m
            .chunks(U8_BLOCK_PX)
            .map(|b| u32::from(b.iter().fold(0u8, |acc, &v| acc.wrapping_add(v))))
            .sum();
        *c = n;
        total += n;
    }
    total
}

/// A candidate for [`background_offset_dn`]: the median of `I − B` over every 16th row
/// of `region`, clamped to ±255 DN (`None`: no pixel). [`motion_mask_counting`] tells
/// whether it is the whole region's median.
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

/// [`motion_mask`] with `offset_dn` in −255..=255 that also counts, in the same pass,
/// the pixels with `I − B < offset_dn` and with `I − B ≤ offset_dn`: `offset_dn` is the
/// region's median of `I − B` ([`background_offset_dn`]) iff the first count is below
/// half the region's pixels (rounded up) and the second reaches it. Returns
/// `(motion pixels, below, at_or_below)`.
pub fn motion_mask_counting(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    mask: &mut [u8],
) -> Result<(u32, u64, u64), VisionError> {
    mask_counting_rows(
        frame,
        background,
        region,
        offset_dn,
        threshold_dn,
        mask,
        None,
    )
}

/// [`motion_mask_counting`], also writing each row's motion pixels to `rows`.
fn mask_counting_rows(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    mask: &mut [u8],
    mut rows: Option<&mut [u32]>,
) -> Result<(u32, u64, u64), VisionError> {
    let (w, h) = (region.width as usize, region.height as usize);
    check_len("mask", mask.len(), w, h)?;
    let off = offset_dn.clamp(-255, 255) as i16;
    let t = if threshold_dn.is_nan() {
        u16::MAX
    } else {
        threshold_dn.ceil().clamp(0.0, 65535.0) as u16
    };
    let (mut count, mut below, mut at_or_below) = (0u32, 0u64, 0u64);
    if let Some(k) = U8Pass::new(i32::from(off), i32::from(t)) {
        if let Some((a, b)) = whole_rows(frame, background, region)?
            && let Some(m) = mask.get_mut(..a.len())
        {
            let (n, ca, cb) = mask_row_u8::<true>(a, b, k, m);
            let (lt, le) = k.median_counts(a.len() as u64, u64::from(ca), u64::from(cb));
            if let Some(rows) = rows {
                row_counts(m, w, rows);
            }
            return Ok((n, lt, le));
        }
        for_rows(frame, background, region, |a, b, r| {
            let row = r * w;
            let Some(m) = mask.get_mut(row..row + w) else {
                return;
            };
            let (n, ca, cb) = mask_row_u8::<true>(a, b, k, m);
            let (lt, le) = k.median_counts(w as u64, u64::from(ca), u64::from(cb));
            count += n;
            below += lt;
            at_or_below += le;
            if let Some(c) = rows.as_deref_mut().and_then(|v| v.get_mut(r)) {
                *c = n;
            }
        })?;
        return Ok((count, below, at_or_below));
    }
    for_rows(frame, background, region, |a, b, r| {
        let row = r * w;
        let Some(m) = mask.get_mut(row..row + w) else {
            return;
        };
        let (mut n, mut lt, mut le) = (0u32, 0u32, 0u32);
        // Fixed-width lanes (vectorised), then the row's remainder.
        let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
        let (ra, rb) = (ca.remainder(), cb.remainder());
        let mut cm = m.chunks_exact_mut(LANES);
        for ((x, y), mm) in ca.zip(cb).zip(&mut cm) {
            let (Ok(x), Ok(y), Ok(mm)) = (
                <&[u8; LANES]>::try_from(x),
                <&[u8; LANES]>::try_from(y),
                <&mut [u8; LANES]>::try_from(mm),
            ) else {
                continue;
            };
            let (mut cn, mut clt, mut cle) = (0u8, 0u8, 0u8);
            for i in 0..LANES {
                let d = i16::from(x[i]) - i16::from(y[i]) - off;
                let on = u8::from(d.unsigned_abs() >= t);
                mm[i] = on;
                cn += on;
                clt += u8::from(d < 0);
                cle += u8::from(d <= 0);
            }
            n += u32::from(cn);
            lt += u32::from(clt);
            le += u32::from(cle);
        }
        for ((&p, &q), m) in ra.iter().zip(rb).zip(cm.into_remainder()) {
            let d = i16::from(p) - i16::from(q) - off;
            let on = u8::from(d.unsigned_abs() >= t);
            *m = on;
            n += u32::from(on);
            lt += u32::from(d < 0);
            le += u32::from(d <= 0);
        }
        count += n;
        below += u64::from(lt);
        at_or_below += u64::from(le);
        if let Some(c) = rows.as_deref_mut().and_then(|v| v.get_mut(r)) {
            *c = n;
        }
    })?;
    Ok((count, below, at_or_below))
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

/// Step 1, background subtraction: `diff = |I − B − offset|` and
/// `mask = b(diff) = diff ≥ threshold` over `region` (frame-local), both
/// `region.width × region.height`. Returns the number of motion pixels.
///
/// The absolute value makes the ball the bright side of `diff` whether it is brighter
/// or darker than the background, so the gradient of `diff` points into it.
pub fn motion(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    diff: &mut [f32],
    mask: &mut [u8],
) -> Result<u32, VisionError> {
    let (w, h) = (region.width as usize, region.height as usize);
    check_len("diff", diff.len(), w, h)?;
    check_len("mask", mask.len(), w, h)?;
    let mut count = 0u32;
    for_rows(frame, background, region, |a, b, r| {
        let row = r * w;
        let (Some(d), Some(m)) = (diff.get_mut(row..row + w), mask.get_mut(row..row + w)) else {
            return;
        };
        for (((&p, &q), d), m) in a.iter().zip(b).zip(d).zip(m) {
            let v = (i32::from(p) - i32::from(q) - offset_dn).unsigned_abs() as f32;
            *d = v;
            let on = v >= threshold_dn;
            *m = u8::from(on);
            count += u32::from(on);
        }
    })?;
    Ok(count)
}

/// Step 1's motion mask alone: `mask = b(|I − B − offset|) = |I − B − offset| ≥
/// threshold` over `region` (frame-local), `region.width × region.height`: exactly the
/// mask [`motion`] writes, without the difference image (see [`abs_diff`]). Returns the
/// number of motion pixels.
pub fn motion_mask(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    mask: &mut [u8],
) -> Result<u32, VisionError> {
    mask_rows(
        frame,
        background,
        region,
        offset_dn,
        threshold_dn,
        mask,
        None,
    )
}

/// Step 1's mask pass for the tracker: [`motion_mask`] (`median_check` false) or
/// [`motion_mask_counting`] (true; then `offset_dn` in −255..=255), also writing each
/// row's number of motion pixels to `row_motion_px` (`region.height` entries), for
/// [`motion_bbox_in_rows`]. Returns `(motion pixels, below, at_or_below)`, the last two
/// 0 without `median_check`.
#[allow(clippy::too_many_arguments)] // the pair, region, offset, threshold, 2 outputs
pub fn motion_mask_rows(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    median_check: bool,
    mask: &mut [u8],
    row_motion_px: &mut [u32],
) -> Result<(u32, u64, u64), VisionError> {
    check_len(
        "row_motion_px",
        row_motion_px.len(),
        1,
        region.height as usize,
    )?;
    if median_check {
        mask_counting_rows(
            frame,
            background,
            region,
            offset_dn,
            threshold_dn,
            mask,
            Some(row_motion_px),
        )
    } else {
        let n = mask_rows(
            frame,
            background,
            region,
            offset_dn,
            threshold_dn,
            mask,
            Some(row_motion_px),
        )?;
        Ok((n, 0, 0))
    }
}

/// [`motion_mask`], also writing each row's motion pixels to `rows`.
fn mask_rows(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    offset_dn: i32,
    threshold_dn: f32,
    mask: &mut [u8],
    mut rows: Option<&mut [u32]>,
) -> Result<u32, VisionError> {
    let (w, h) = (region.width as usize, region.height as usize);
    check_len("mask", mask.len(), w, h)?;
    // The difference is a whole number of DN, so `v ≥ threshold` ⇔ `v ≥ ⌈threshold⌉`.
    // In 16 bits when everything fits (any tracker input does), else in 32.
    let t = if threshold_dn.is_nan() {
        i32::MAX
    } else {
        threshold_dn.ceil().clamp(-1.0, 1.0e6) as i32
    };
    let narrow = (-255..=255).contains(&offset_dn) && (0..=511).contains(&t);
    let fast = U8Pass::new(offset_dn, t);
    if let Some(k) = fast
        && let Some((a, b)) = whole_rows(frame, background, region)?
        && let Some(m) = mask.get_mut(..a.len())
    {
        return Ok(match rows {
            Some(rows) => {
                mask_row_u8::<false>(a, b, k, m);
                row_counts(m, w, rows)
            }
            None => mask_row_u8::<false>(a, b, k, m).0,
        });
    }
    let mut count = 0u32;
    for_rows(frame, background, region, |a, b, r| {
        let row = r * w;
        let Some(m) = mask.get_mut(row..row + w) else {
            return;
        };
        let n = if let Some(k) = fast {
            mask_row_u8::<false>(a, b, k, m).0
        } else if narrow {
            mask_row(a, b, offset_dn as i16, t as u16, m)
        } else {
            let mut n = 0;
            for ((&p, &q), m) in a.iter().zip(b).zip(m.iter_mut()) {
                let v = i64::from(i32::from(p) - i32::from(q)) - i64::from(offset_dn);
                *m = u8::from(v.abs() >= i64::from(t));
                n += u32::from(*m);
            }
            n
        };
        count += n;
        if let Some(c) = rows.as_deref_mut().and_then(|v| v.get_mut(r)) {
            *c = n;
        }
    })?;
    Ok(count)
}

/// Step 1's difference image on part of the region: `diff = |I − B − offset|` at the
/// pixels of `part` (in `region`'s coordinates, clipped to it), written into the
/// `region.width × region.height` buffer `diff`; the other pixels are left as they are.
/// The same values as [`motion`]'s.
pub fn abs_diff(
    frame: &Frame,
    background: &Frame,
    region: Rect,
    part: Rect,
    offset_dn: i32,
    diff: &mut [f32],
) -> Result<(), VisionError> {
    let (w, h) = (region.width as usize, region.height as usize);
    check_len("diff", diff.len(), w, h)?;
    let x0 = part.x0.min(region.width);
    let y0 = part.y0.min(region.height);
    let x1 = part.x0.saturating_add(part.width).min(region.width);
    let y1 = part.y0.saturating_add(part.height).min(region.height);
    if x1 <= x0 || y1 <= y0 {
        return Ok(());
    }
    let sub = Rect {
        x0: region.x0 + x0,
        y0: region.y0 + y0,
        width: x1 - x0,
        height: y1 - y0,
    };
    let sw = sub.width as usize;
    for_rows(frame, background, sub, |a, b, r| {
        let start = (y0 as usize + r) * w + x0 as usize;
        let Some(d) = diff.get_mut(start..start + sw) else {
            return;
        };
        for ((&p, &q), d) in a.iter().zip(b).zip(d) {
            *d = (i32::from(p) - i32::from(q) - offset_dn).unsigned_abs() as f32;
        }
    })
}

/// The bounding box of the motion mask (`w × h`), counting only motion pixels with at
/// least two motion neighbours, so isolated noise pixels do not stretch it. Also returns
/// the number of such supported pixels. `None` if there is none.
pub fn motion_bbox(mask: &[u8], w: usize, h: usize) -> Result<Option<(Rect, u32)>, VisionError> {
    check_len("mask", mask.len(), w, h)?;
    // Most rows hold no motion pixel: an OR over the row (vectorised) skips them.
    let busy = (0..h).filter(|&y| {
        mask.get(y * w..(y + 1) * w)
            .is_some_and(|row| row.iter().fold(0u8, |acc, &m| acc | m) != 0)
    });
    Ok(bbox_over_rows(mask, w, h, busy))
}

/// [`motion_bbox`] given the number of motion pixels of each row of the mask
/// (`row_motion_px`, `h` entries, as [`motion_mask_rows`] writes them): only rows with
/// motion are read, the same answer.
pub fn motion_bbox_in_rows(
    mask: &[u8],
    w: usize,
    h: usize,
    row_motion_px: &[u32],
) -> Result<Option<(Rect, u32)>, VisionError> {
    check_len("mask", mask.len(), w, h)?;
    check_len("row_motion_px", row_motion_px.len(), 1, h)?;
    let busy = (0..h).filter(|&y| row_motion_px.get(y).is_some_and(|&n| n > 0));
    Ok(bbox_over_rows(mask, w, h, busy))
}

/// The supported motion pixels' bounding box over the rows `busy` (increasing) of the
/// `w × h` mask, and their number.
fn bbox_over_rows(
    mask: &[u8],
    w: usize,
    h: usize,
    busy: impl Iterator<Item = usize>,
) -> Option<(Rect, u32)> {
    let at = |x: isize, y: isize| -> u32 {
        if x < 0 || y < 0 || x >= w as isize || y >= h as isize {
            0
        } else {
            u32::from(mask.get(y as usize * w + x as usize).copied().unwrap_or(0) != 0)
        }
    };
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    let mut n = 0u32;
    for y in busy {
        let Some(row) = mask.get(y * w..(y + 1) * w) else {
            break;
        };
        // Skip runs of still pixels 16 at a time (a vectorised test per chunk).
        for (c, chunk) in row.chunks(LANES).enumerate() {
            if chunk.iter().fold(0u8, |acc, &m| acc | m) == 0 {
                continue;
            }
            for (i, &m) in chunk.iter().enumerate() {
                if m == 0 {
                    continue;
                }
                let x = c * LANES + i;
                let (xi, yi) = (x as isize, y as isize);
                let mut nb = 0;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if dx != 0 || dy != 0 {
                            nb += at(xi + dx, yi + dy);
                        }
                    }
                }
                if nb >= BBOX_MIN_NEIGHBOURS {
                    n += 1;
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x);
                    y1 = y1.max(y);
                }
            }
        }
    }
    if n == 0 {
        return None;
    }
    Some((
        Rect {
            x0: x0 as u32,
            y0: y0 as u32,
            width: (x1 - x0 + 1) as u32,
            height: (y1 - y0 + 1) as u32,
        },
        n,
    ))
}

/// The LoG's sigma `sigma_px` out of the kernel's range (0.5-5 px).
pub(crate) fn log_sigma_problem(sigma_px: f64) -> VisionError {
    VisionError::InvalidParam {
        name: "log_sigma_px",
        value: sigma_px,
        expected: "0.5 ..= 5.0 px",
    }
}

/// Separable Laplacian-of-Gaussian kernels: `LoG = G''(x) G(y) + G(x) G''(y)`.
#[derive(Clone, Debug, PartialEq)]
pub struct LogKernel {
    radius: usize,
    smooth: [f32; 2 * MAX_KERNEL_RADIUS_PX + 1],
    second: [f32; 2 * MAX_KERNEL_RADIUS_PX + 1],
}

impl LogKernel {
    /// Kernels for Gaussian σ `sigma_px` (0.5–5 px), truncated at 3 σ. `G` sums to 1,
    /// `G''` to 0 with second moment 2, so a quadratic `a x²` gives exactly `2a`.
    pub fn new(sigma_px: f64) -> Result<Self, VisionError> {
        if !(0.5..=5.0).contains(&sigma_px) {
            return Err(log_sigma_problem(sigma_px));
        }
        let radius =
            ((KERNEL_HALF_WIDTH_SIGMA * sigma_px).ceil() as usize).clamp(1, MAX_KERNEL_RADIUS_PX);
        let mut smooth = [0f32; 2 * MAX_KERNEL_RADIUS_PX + 1];
        let mut second = [0f32; 2 * MAX_KERNEL_RADIUS_PX + 1];
        let s2 = sigma_px * sigma_px;
        let n = 2 * radius + 1;
        let mut g = [0f64; 2 * MAX_KERNEL_RADIUS_PX + 1];
        let mut g2 = [0f64; 2 * MAX_KERNEL_RADIUS_PX + 1];
        for (k, (gk, g2k)) in g.iter_mut().zip(g2.iter_mut()).take(n).enumerate() {
            let x = k as f64 - radius as f64;
            let e = (-x * x / (2.0 * s2)).exp();
            *gk = e;
            *g2k = (x * x / s2 - 1.0) / s2 * e;
        }
        let sum: f64 = g.iter().take(n).sum();
        g.iter_mut().take(n).for_each(|v| *v /= sum);
        let mean2 = g2.iter().take(n).sum::<f64>() / n as f64;
        g2.iter_mut().take(n).for_each(|v| *v -= mean2);
        let moment: f64 = g2
            .iter()
            .take(n)
            .enumerate()
            .map(|(k, v)| {
                let x = k as f64 - radius as f64;
                x * x * v
            })
            .sum();
        for k in 0..n {
            if let (Some(s), Some(d), Some(gk), Some(g2k)) =
                (smooth.get_mut(k), second.get_mut(k), g.get(k), g2.get(k))
            {
                *s = *gk as f32;
                *d = (2.0 * g2k / moment) as f32;
            }
        }
        Ok(Self {
            radius,
            smooth,
            second,
        })
    }

    /// Half-width of the kernels, px.
    pub fn radius(&self) -> usize {
        self.radius
    }

    /// The `2 · radius + 1` taps of `G` and of `G''`.
    pub fn taps(&self) -> (&[f32], &[f32]) {
        let n = 2 * self.radius + 1;
        (
            self.smooth.get(..n).unwrap_or(&[]),
            self.second.get(..n).unwrap_or(&[]),
        )
    }
}

/// Width of the temporary buffers [`laplacian_of_gaussian`] needs for `region`.
pub fn log_tmp_width(region: Rect, src_w: usize, kernel: &LogKernel) -> usize {
    let k = kernel.radius();
    let ex0 = (region.x0 as usize).saturating_sub(k);
    let ex1 = (region.x0 as usize + region.width as usize + k).min(src_w);
    ex1.saturating_sub(ex0)
}

/// Step 2a, the smoothed Laplace operator: `dst = LoG * src` over `region` of the
/// `src_w × src_h` image `src`, with the border replicated. `dst` is
/// `region.width × region.height`; `tmp_a`, `tmp_b` hold
/// [`log_tmp_width`]` × region.height` each.
#[allow(clippy::too_many_arguments)] // image, its size, region, kernel, 3 buffers
pub fn laplacian_of_gaussian(
    src: &[f32],
    src_w: usize,
    src_h: usize,
    region: Rect,
    kernel: &LogKernel,
    tmp_a: &mut [f32],
    tmp_b: &mut [f32],
    dst: &mut [f32],
) -> Result<(), VisionError> {
    check_len("src", src.len(), src_w, src_h)?;
    let (rw, rh) = (region.width as usize, region.height as usize);
    if region.x0 as usize + rw > src_w || region.y0 as usize + rh > src_h {
        return Err(VisionError::BufferSize {
            name: "region",
            width: src_w,
            height: src_h,
            expected: (region.x0 as usize + rw) * (region.y0 as usize + rh),
            actual: src.len(),
        });
    }
    check_len("dst", dst.len(), rw, rh)?;
    let k = kernel.radius();
    let ex0 = (region.x0 as usize).saturating_sub(k);
    let ew = log_tmp_width(region, src_w, kernel);
    check_len("tmp_a", tmp_a.len(), ew, rh)?;
    check_len("tmp_b", tmp_b.len(), ew, rh)?;
    if rw == 0 || rh == 0 {
        return Ok(());
    }
    let (g, g2) = kernel.taps();
    // Vertical pass over the extended columns: tmp_a = G(y) * src, tmp_b = G''(y) * src.
    for r in 0..rh {
        let y = region.y0 as usize + r;
        let (Some(ta), Some(tb)) = (
            tmp_a.get_mut(r * ew..(r + 1) * ew),
            tmp_b.get_mut(r * ew..(r + 1) * ew),
        ) else {
            continue;
        };
        ta.fill(0.0);
        tb.fill(0.0);
        for (j, (&wg, &wg2)) in g.iter().zip(g2).enumerate() {
            let sy = (y + j).saturating_sub(k).min(src_h - 1);
            let Some(row) = src.get(sy * src_w + ex0..sy * src_w + ex0 + ew) else {
                continue;
            };
            for ((a, b), &v) in ta.iter_mut().zip(tb.iter_mut()).zip(row) {
                *a += wg * v;
                *b += wg2 * v;
            }
        }
    }
    // Horizontal pass: dst = G''(x) * tmp_a + G(x) * tmp_b.
    let off = region.x0 as usize - ex0;
    for r in 0..rh {
        let (Some(ta), Some(tb), Some(d)) = (
            tmp_a.get(r * ew..(r + 1) * ew),
            tmp_b.get(r * ew..(r + 1) * ew),
            dst.get_mut(r * rw..(r + 1) * rw),
        ) else {
            continue;
        };
        // Interior columns (the whole kernel inside the extended row): tap by tap over
        // the row, vectorised; each output still sums its taps in the same order from
        // 0.0, so the values are those of the per-column sum below, bit for bit.
        let lo = k.saturating_sub(off).min(rw);
        let hi = ew.saturating_sub(k).saturating_sub(off).max(lo).min(rw);
        if let Some(inner) = d.get_mut(lo..hi) {
            inner.fill(0.0);
            let n = inner.len();
            for (i, (&wg, &wg2)) in g.iter().zip(g2).enumerate() {
                // Never below 0 when `inner` is not empty (lo >= k - off); an empty
                // interior (a region narrower than the kernel) has nothing to sum.
                let Some(s0) = (lo + off + i).checked_sub(k) else {
                    continue;
                };
                let (Some(a), Some(b)) = (ta.get(s0..s0 + n), tb.get(s0..s0 + n)) else {
                    continue;
                };
                for ((o, &a), &b) in inner.iter_mut().zip(a).zip(b) {
                    *o += wg2 * a + wg * b;
                }
            }
        }
        for (c, out) in d.iter_mut().enumerate() {
            if (lo..hi).contains(&c) {
                continue;
            }
            let x = c + off;
            let mut s = 0.0f32;
            for (i, (&wg, &wg2)) in g.iter().zip(g2).enumerate() {
                let sx = (x + i).saturating_sub(k).min(ew - 1);
                if let (Some(&a), Some(&b)) = (ta.get(sx), tb.get(sx)) {
                    s += wg2 * a + wg * b;
                }
            }
            *out = s;
        }
    }
    Ok(())
}

/// A sub-pixel zero crossing of the LoG image between two 4-neighbours.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Crossing {
    /// Column, px, in the mask's coordinates.
    pub x: f32,
    /// Row, px.
    pub y: f32,
    /// Unit step (±1, 0) or (0, ±1) from the negative to the positive LoG side: out of
    /// the bright side of `diff`, i.e. out of the ball.
    pub dir: [f32; 2],
}

/// True if pixel (x, y) of the `w × h` mask has both a motion and a still pixel within
/// `EDGE_MASK_BOUNDARY_RADIUS_PX`.
fn near_mask_boundary(mask: &[u8], w: usize, h: usize, x: usize, y: usize) -> bool {
    let r = EDGE_MASK_BOUNDARY_RADIUS_PX;
    let (x0, x1) = (x.saturating_sub(r), (x + r).min(w.saturating_sub(1)));
    let (y0, y1) = (y.saturating_sub(r), (y + r).min(h.saturating_sub(1)));
    let (mut on, mut off) = (false, false);
    for yy in y0..=y1 {
        if let Some(row) = mask.get(yy * w + x0..=yy * w + x1) {
            for &m in row {
                if m != 0 {
                    on = true;
                } else {
                    off = true;
                }
            }
        }
        if on && off {
            return true;
        }
    }
    false
}

/// Step 2b, binarisation of the LoG image by zero crossings: between two 4-neighbours
/// of opposite LoG sign whose LoG differs by at least `threshold`, the neighbour with
/// the smaller |LoG| is an edge pixel, if it lies on the boundary of the motion mask.
///
/// `log` is `region.width × region.height`, taken at `region` of the `mask_w × mask_h`
/// mask. Writes the binary edge image to `edges` (same size as `log`), appends each edge
/// pixel once to `points` and each accepted sub-pixel crossing to `crossings` (both in
/// mask coordinates). Returns the number of edge pixels.
#[allow(clippy::too_many_arguments)]
pub fn zero_crossings(
    log: &[f32],
    region: Rect,
    threshold: f32,
    mask: &[u8],
    mask_w: usize,
    mask_h: usize,
    edges: &mut [u8],
    points: &mut Vec<[u32; 2]>,
    crossings: &mut Vec<Crossing>,
) -> Result<u32, VisionError> {
    let (w, h) = (region.width as usize, region.height as usize);
    check_len("log", log.len(), w, h)?;
    check_len("edges", edges.len(), w, h)?;
    check_len("mask", mask.len(), mask_w, mask_h)?;
    points.clear();
    crossings.clear();
    edges.iter_mut().take(w * h).for_each(|e| *e = 0);
    let (ox, oy) = (region.x0 as usize, region.y0 as usize);
    let mut n = 0u32;
    for y in 0..h {
        for x in 0..w {
            let Some(&a) = log.get(y * w + x) else {
                continue;
            };
            for (dx, dy) in [(1usize, 0usize), (0, 1)] {
                let (qx, qy) = (x + dx, y + dy);
                if qx >= w || qy >= h {
                    continue;
                }
                let Some(&b) = log.get(qy * w + qx) else {
                    continue;
                };
                if (a < 0.0) == (b < 0.0) || (a - b).abs() < threshold {
                    continue;
                }
                let (ex, ey) = if a.abs() <= b.abs() { (x, y) } else { (qx, qy) };
                if ex + ox >= mask_w
                    || ey + oy >= mask_h
                    || !near_mask_boundary(mask, mask_w, mask_h, ex + ox, ey + oy)
                {
                    continue;
                }
                let t = a / (a - b);
                let sign = if a < 0.0 { 1.0 } else { -1.0 };
                crossings.push(Crossing {
                    x: (x + ox) as f32 + t * dx as f32,
                    y: (y + oy) as f32 + t * dy as f32,
                    dir: [sign * dx as f32, sign * dy as f32],
                });
                if let Some(e) = edges.get_mut(ey * w + ex)
                    && *e == 0
                {
                    *e = 1;
                    points.push([(ex + ox) as u32, (ey + oy) as u32]);
                    n += 1;
                }
            }
        }
    }
    Ok(n)
}

/// Step 3, the random subset `P_R`: moves `ceil(fraction · n)` points, drawn without
/// replacement by a ChaCha8 stream seeded with `seed`, to the front of `points` and
/// returns how many. Deterministic for a given seed and input order.
pub fn sample_points(points: &mut [[u32; 2]], fraction: f64, seed: u64) -> usize {
    let n = points.len();
    let k = ((fraction.clamp(0.0, 1.0) * n as f64).ceil() as usize).min(n);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for i in 0..k {
        let j = rng.random_range(i..n);
        points.swap(i, j);
    }
    k
}

/// Step 4, the 3 × 3 Sobel gradient `[∂/∂x, ∂/∂y]` of the `w × h` image `img` at (x, y),
/// border replicated. Units: 8 × DN/px.
pub fn sobel_at(img: &[f32], w: usize, h: usize, x: usize, y: usize) -> [f32; 2] {
    if w == 0 || h == 0 {
        return [0.0, 0.0];
    }
    let px = |dx: isize, dy: isize| -> f32 {
        let xx = (x as isize + dx).clamp(0, w as isize - 1) as usize;
        let yy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
        img.get(yy * w + xx).copied().unwrap_or(0.0)
    };
    let gx = (px(1, -1) + 2.0 * px(1, 0) + px(1, 1)) - (px(-1, -1) + 2.0 * px(-1, 0) + px(-1, 1));
    let gy = (px(-1, 1) + 2.0 * px(0, 1) + px(1, 1)) - (px(-1, -1) + 2.0 * px(0, -1) + px(1, -1));
    [gx, gy]
}

/// An accumulator over a window of the image, padded by `pad` cells on every side so
/// that centres of balls partly outside the window can be voted for. Cell (i, j) is
/// image pixel `(origin[0] + i − pad, origin[1] + j − pad)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AccGeometry {
    /// Width in cells.
    pub width: usize,
    /// Height in cells.
    pub height: usize,
    /// Padding, cells.
    pub pad: usize,
    /// Image pixel of cell (pad, pad).
    pub origin: [usize; 2],
}

/// Step 5, the vote: each point of `points` (coordinates in the `w × h` image `diff`)
/// votes at `radius_px` along the Sobel gradient of `diff` (towards the bright side,
/// i.e. the ball's centre), and with `TwoSided` also at `−radius_px`. Votes go to the
/// nearest cell of `acc`, which is cleared first. Returns the votes cast.
#[allow(clippy::too_many_arguments)] // kornia-style: inputs, then the output buffer
pub fn vote(
    points: &[[u32; 2]],
    diff: &[f32],
    w: usize,
    h: usize,
    radius_px: f64,
    mode: VoteMode,
    acc: &mut [u32],
    geom: AccGeometry,
) -> Result<u32, VisionError> {
    check_len("diff", diff.len(), w, h)?;
    check_len("acc", acc.len(), geom.width, geom.height)?;
    acc.iter_mut()
        .take(geom.width * geom.height)
        .for_each(|a| *a = 0);
    let mut cast = 0;
    let sides: &[f64] = match mode {
        VoteMode::OneSided => &[1.0],
        VoteMode::TwoSided => &[1.0, -1.0],
    };
    for &[x, y] in points {
        let [gx, gy] = sobel_at(diff, w, h, x as usize, y as usize);
        let norm = gx.hypot(gy);
        if norm < MIN_GRADIENT {
            continue;
        }
        let (ux, uy) = (f64::from(gx / norm), f64::from(gy / norm));
        for &s in sides {
            let cx = f64::from(x) + s * radius_px * ux + geom.pad as f64 - geom.origin[0] as f64;
            let cy = f64::from(y) + s * radius_px * uy + geom.pad as f64 - geom.origin[1] as f64;
            let (ix, iy) = (cx.round(), cy.round());
            if ix < 0.0 || iy < 0.0 || ix >= geom.width as f64 || iy >= geom.height as f64 {
                continue;
            }
            if let Some(a) = acc.get_mut(iy as usize * geom.width + ix as usize) {
                *a += 1;
                cast += 1;
            }
        }
    }
    Ok(cast)
}

/// Step 6a, the box filter: `dst` = sum of `src` over the `(2r + 1)²` window (zero
/// outside), both `w × h`; `tmp` holds `w × h`.
pub fn box_filter(
    src: &[u32],
    w: usize,
    h: usize,
    radius: usize,
    tmp: &mut [u32],
    dst: &mut [u32],
) -> Result<(), VisionError> {
    check_len("src", src.len(), w, h)?;
    check_len("tmp", tmp.len(), w, h)?;
    check_len("dst", dst.len(), w, h)?;
    if w == 0 || h == 0 {
        return Ok(());
    }
    // Running sums (exact in integers): along each row, then down the columns, a whole
    // row at a time (vectorised).
    for (s, t) in src.chunks_exact(w).zip(tmp.chunks_exact_mut(w)).take(h) {
        let mut acc: u32 = s.iter().take(radius + 1).sum();
        for (x, out) in t.iter_mut().enumerate() {
            *out = acc;
            if let Some(&v) = s.get(x + radius + 1) {
                acc += v;
            }
            if x >= radius
                && let Some(&v) = s.get(x - radius)
            {
                acc -= v;
            }
        }
    }
    let (first, rest) = dst.split_at_mut(w);
    first.fill(0);
    for t in tmp.chunks_exact(w).take((radius + 1).min(h)) {
        first.iter_mut().zip(t).for_each(|(d, &v)| *d += v);
    }
    let mut prev: &[u32] = first;
    for (i, d) in rest.chunks_exact_mut(w).take(h - 1).enumerate() {
        let y = i + 1;
        // Rows past `h` are not the image's, even where the buffer is longer.
        let add = (y + radius < h)
            .then(|| tmp.get((y + radius) * w..(y + radius + 1) * w))
            .flatten();
        let sub = y
            .checked_sub(radius + 1)
            .and_then(|ys| tmp.get(ys * w..(ys + 1) * w));
        d.copy_from_slice(prev);
        if let Some(add) = add {
            d.iter_mut().zip(add).for_each(|(d, &v)| *d += v);
        }
        if let Some(sub) = sub {
            d.iter_mut().zip(sub).for_each(|(d, &v)| *d -= v);
        }
        prev = d;
    }
    Ok(())
}

/// Step 6b: the maximum of the `w × h` image `acc` as (x, y, value), `None` if it is all
/// zero. A plateau of equal maxima (common with few votes and a box filter) is answered
/// by the mean position of the tied cells within `tie_radius` cells of the first one
/// (scan order), so that ties do not bias the centre towards the top left.
pub fn argmax(acc: &[u32], w: usize, h: usize, tie_radius: usize) -> Option<(f64, f64, u32)> {
    // The largest value (vectorised), then its first cell in scan order.
    let cells = acc.get(..w * h).unwrap_or(acc);
    let v = cells.iter().copied().max().filter(|&v| v > 0)?;
    let i = cells.iter().position(|&c| c == v)?;
    if w == 0 {
        return None;
    }
    let (bx, by) = (i % w, i / w);
    let (mut sx, mut sy, mut n) = (0usize, 0usize, 0usize);
    for y in by..(by + tie_radius + 1).min(h) {
        for x in bx.saturating_sub(tie_radius)..(bx + tie_radius + 1).min(w) {
            if acc.get(y * w + x) == Some(&v) {
                sx += x;
                sy += y;
                n += 1;
            }
        }
    }
    let n = n.max(1) as f64;
    Some((sx as f64 / n, sy as f64 / n, v))
}
