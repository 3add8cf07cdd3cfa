//! The paper's tracker (Section IV-B) on grey frames.
//!
//! [`Tracker::detect`] runs the pipeline of Section IV-B on a frame and its background:
//! 1. background subtraction `|I − B|` (after removing a global brightness offset, if
//!    enabled) and the binary motion mask `b(·)` ([`steps::motion`]);
//! 2. a Laplacian of Gaussian of the difference image, binarised by its zero crossings
//!    on the boundary of the motion mask ([`steps::laplacian_of_gaussian`],
//!    [`steps::zero_crossings`]);
//! 3. a seeded random 20 % of the edge points ([`steps::sample_points`]);
//! 4. the Sobel gradient of the difference image at each ([`steps::sobel_at`]);
//! 5. a vote at the predicted radius along the gradient, one- or two-sided
//!    ([`steps::vote`]);
//! 6. the box-filtered accumulator's maximum ([`steps::box_filter`], [`steps::argmax`]);
//!
//! then optional sub-pixel refinement ([`Refine`]) and a confidence.
//!
//! Only pixels, timestamps and the predictor's [`Hint`] go in; the tracker never sees
//! ground truth. Coordinates are full-sensor pixels with OpenCV's convention (the centre
//! of pixel (i, j) is (u, v) = (i, j)), also for ROI frames.

pub mod calib;
mod error;
mod params;
pub mod pgm;
pub mod refine;
pub mod steps;
pub mod strip;
pub mod synthetic;
mod tracker;

pub use error::VisionError;
pub use params::{Detection, Hint, Refine, TrackerParams, VoteMode};
pub use pgm::{GreyImage, encode_pgm, load_grey, load_grey_image, save_grey};
pub use tracker::{EDGE_PX_PER_RADIUS, Tracker};
