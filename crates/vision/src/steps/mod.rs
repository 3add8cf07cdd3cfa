//! The image steps of Section IV-B, one function each, writing into caller-allocated
//! buffers so that a frame costs no allocation.
//!
//! Coordinates: a [`Rect`] is in the pixel coordinates of the image it cuts (for the
//! motion steps: frame-local, i.e. relative to `frame.roi`). Buffers are row-major with
//! the width of the image they hold.
//!
//! One file per stage of the tracker: `offset.rs` (the global brightness offset between
//! frame and background), `mask.rs` (step 1: the difference image and the motion mask),
//! `bbox.rs` (the motion mask's bounding box), `edges.rs` (step 2: the LoG and its zero
//! crossings), `votes.rs` (steps 3 to 6: the random subset, the Sobel gradient, the vote,
//! the box-filtered accumulator and its maximum); this file holds the rectangle and the
//! frame-and-background pair they all cut.

use catchbench_camera::Frame;

use crate::error::VisionError;

mod bbox;
mod edges;
mod mask;
mod offset;
mod votes;

pub use bbox::{motion_bbox, motion_bbox_in_rows};
pub(crate) use edges::log_sigma_problem;
pub use edges::{
    Crossing, EDGE_MASK_BOUNDARY_RADIUS_PX, LogKernel, MAX_KERNEL_RADIUS_PX, laplacian_of_gaussian,
    log_tmp_width, zero_crossings,
};
pub use mask::{abs_diff, motion, motion_mask, motion_mask_counting, motion_mask_rows};
pub use offset::{background_offset_candidate, background_offset_dn};
pub use votes::{AccGeometry, argmax, box_filter, sample_points, sobel_at, vote};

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

/// Lanes of the explicitly vectorisable loops: 16 bytes, one SSE2 register.
const LANES: usize = 16;
