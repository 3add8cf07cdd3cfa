//! Steps 3 to 6, from edge points to the ball's centre: the random subset of the edge
//! points, the Sobel gradient at each, the vote along it into the accumulator, the box
//! filter and the accumulator's maximum.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{VisionError, check_len};
use crate::params::VoteMode;

/// Gradients weaker than this (Sobel units, 8 × DN/px) give no direction to vote along.
const MIN_GRADIENT: f32 = 1e-3;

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
