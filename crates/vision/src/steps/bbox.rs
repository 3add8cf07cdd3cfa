//! The motion mask's bounding box, counting only motion pixels with motion neighbours.

use super::{LANES, Rect};
use crate::error::{VisionError, check_len};

/// A motion pixel counts for the bounding box only with at least this many motion
/// pixels among its 8 neighbours, so that isolated noise pixels do not stretch it.
const BBOX_MIN_NEIGHBOURS: u32 = 2;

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
/// (`row_motion_px`, `h` entries, as [`motion_mask_rows`](super::motion_mask_rows) writes
/// them): only rows with motion are read, the same answer.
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
