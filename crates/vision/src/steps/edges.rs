//! Step 2, the edges: the separable Laplacian-of-Gaussian kernels, the LoG of the
//! difference image, and its zero crossings on the boundary of the motion mask.

use super::Rect;
use crate::error::{VisionError, check_len};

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
