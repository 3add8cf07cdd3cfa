//! Step 1, background subtraction: the difference image `|I − B − offset|` and the
//! binary motion mask, in passes the compiler vectorises (u8 lanes where the bounds
//! allow, else 16 or 32 bits), optionally counting the median check's pixels and each
//! row's motion pixels in the same pass.

use catchbench_camera::Frame;

use super::{LANES, Rect, check_pair, for_rows};
use crate::error::{VisionError, check_len};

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

/// [`motion_mask`] with `offset_dn` in −255..=255 that also counts, in the same pass, the
/// pixels with `I − B < offset_dn` and with `I − B ≤ offset_dn`: `offset_dn` is the
/// region's median of `I − B` ([`background_offset_dn`](super::background_offset_dn)) iff
/// the first count is below half the region's pixels (rounded up) and the second reaches
/// it. Returns `(motion pixels, below, at_or_below)`.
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
/// [`motion_mask_counting`] (true; then `offset_dn` in −255..=255), also writing each row's
/// number of motion pixels to `row_motion_px` (`region.height` entries), for
/// [`motion_bbox_in_rows`](super::motion_bbox_in_rows). Returns `(motion pixels, below,
/// at_or_below)`, the last two 0 without `median_check`.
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
