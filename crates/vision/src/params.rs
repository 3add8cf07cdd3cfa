//! Tracker parameters, the predictor's hint and the detection.

use crate::error::VisionError;
use crate::steps::LogKernel;

/// Where each edge point votes (notes: "one-sided vs two-sided vote").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum VoteMode {
    /// Section IV-B's text: one vote per edge point, at the predicted radius along the
    /// gradient of `|I − B|`, which points into the ball whether it is brighter or
    /// darker than the background.
    #[default]
    OneSided,
    /// Fig. 5's caption: two votes per edge point, at `±r` along the gradient, so the
    /// sign of the difference image does not matter.
    TwoSided,
}

/// Sub-pixel refinement of the accumulator's maximum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Refine {
    /// The paper: the whole-pixel maximum of the box-filtered accumulator.
    None,
    /// A parabola through the maximum and its two neighbours, in u and in v.
    Parabolic,
    /// A least-squares circle (Kåsa, then Gauss-Newton on the geometric distance, with
    /// outlier trimming) through the sub-pixel LoG zero crossings in a band around the
    /// Hough circle. Falls back to `Parabolic` when too few points support it.
    #[default]
    CircleFit,
}

/// All tunables of the tracker. Plain `Copy` + `Default`; the defaults are the best
/// setting measured by `examples/tracker_stats.rs` and the tests (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// Threshold of `b(·)` on `|I − B|`, DN. Default 20: 4.7 σ of the difference of two
    /// frames with σ = 3 DN sensor noise each (σ_diff = 4.2 DN), so about one noise pixel
    /// in 10⁶ passes, while a tennis ball against the hall differs by ≳ 40 DN.
    pub motion_threshold_dn: f64,
    /// σ of the Gaussian of the Laplacian-of-Gaussian edge filter, px. Default 1.5: wide
    /// enough to average σ ≈ 3 DN noise, narrow against the smallest ball (r ≈ 6 px).
    pub log_sigma_px: f64,
    /// Binarisation of the LoG image: a zero crossing between two 4-neighbours is an
    /// edge if the LoG response changes by at least this much across it, DN/px²
    /// (the LoG kernels are normalised so a quadratic `a x²` gives `2a`). Default 2:
    /// at σ = 1.5 px the LoG of σ_diff = 4.2 DN white noise has a std of 0.51 DN/px²
    /// (≈ 0.7 between neighbours), so 2 is ≈ 3 σ; a step edge of contrast C changes the
    /// LoG by ≈ 0.12 C per px across its crossing (7 DN/px² at C = 60 DN).
    pub edge_threshold_dn: f64,
    /// Share of the edge points that vote (Section IV-B: 20 %).
    pub sample_fraction: f64,
    /// One or two votes per edge point.
    pub vote: VoteMode,
    /// Half-width of the box filter on the accumulator, px (window `2b + 1`).
    pub box_radius_px: u32,
    /// Sub-pixel refinement.
    pub refine: Refine,
    /// Detections below this confidence are answered `Ok(None)`.
    pub min_confidence: f64,
    /// With a hint centre, process only the square of this half-size around it, px.
    /// `None`: always use the motion mask's bounding box over the whole frame.
    pub roi_half_size_px: Option<u32>,
    /// Estimate a global brightness change as the median of `I − B` over the processed
    /// region and remove it before thresholding.
    pub compensate_background_offset: bool,
    /// Half-width of the band around the Hough circle from which `Refine::CircleFit`
    /// takes edge points, px, added to 15 % of the radius (for a radius hint that is off).
    pub circle_fit_band_px: f64,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            motion_threshold_dn: 20.0,
            log_sigma_px: 1.5,
            edge_threshold_dn: 2.0,
            sample_fraction: 0.2,
            vote: VoteMode::OneSided,
            box_radius_px: 1,
            refine: Refine::CircleFit,
            min_confidence: 0.25,
            roi_half_size_px: Some(64),
            compensate_background_offset: true,
            circle_fit_band_px: 2.0,
        }
    }
}

impl TrackerParams {
    /// The paper's pipeline as printed: no refinement, no offset compensation.
    pub fn paper() -> Self {
        Self {
            refine: Refine::None,
            compensate_background_offset: false,
            ..Self::default()
        }
    }

    /// What the tracker ([`crate::Tracker::detect`]) refuses of these parameters, each a
    /// [`VisionError::InvalidParam`] naming its field; none when it can track.
    pub fn problems(&self) -> Vec<VisionError> {
        let sigma = LogKernel::new(self.log_sigma_px).err();
        self.range_problems().chain(sigma).collect()
    }

    /// The problems of every field but the LoG's sigma (the tracker builds its kernel
    /// once, and that refuses the sigma).
    pub(crate) fn range_problems(&self) -> impl Iterator<Item = VisionError> {
        let p = self;
        let checks: [(&'static str, f64, bool, &'static str); 6] = [
            (
                "motion_threshold_dn",
                p.motion_threshold_dn,
                (1.0..=255.0).contains(&p.motion_threshold_dn),
                "1 ..= 255 DN",
            ),
            (
                "edge_threshold_dn",
                p.edge_threshold_dn,
                p.edge_threshold_dn.is_finite() && p.edge_threshold_dn >= 0.0,
                ">= 0",
            ),
            (
                "sample_fraction",
                p.sample_fraction,
                p.sample_fraction > 0.0 && p.sample_fraction <= 1.0,
                "(0, 1]",
            ),
            (
                "min_confidence",
                p.min_confidence,
                (0.0..=1.0).contains(&p.min_confidence),
                "[0, 1]",
            ),
            (
                "box_radius_px",
                f64::from(p.box_radius_px),
                p.box_radius_px <= 16,
                "0 ..= 16 px",
            ),
            (
                "circle_fit_band_px",
                p.circle_fit_band_px,
                p.circle_fit_band_px > 0.0 && p.circle_fit_band_px <= 50.0,
                "(0, 50] px",
            ),
        ];
        checks
            .into_iter()
            .filter(|&(_, _, ok, _)| !ok)
            .map(|(name, value, _, expected)| VisionError::InvalidParam {
                name,
                value,
                expected,
            })
    }
}

/// What the predictor tells the tracker about the coming frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hint {
    /// The ball's predicted radius in the image, px (32.5 mm projected at the predicted
    /// distance).
    pub radius_px: f64,
    /// The predicted centre on the full sensor, px (OpenCV convention), if known.
    pub center_px: Option<[f64; 2]>,
}

/// A found ball.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Centre column on the full sensor, px (OpenCV: pixel i's centre is u = i).
    pub u_px: f64,
    /// Centre row on the full sensor, px.
    pub v_px: f64,
    /// Radius, px: the circle fit's, else the hint's.
    pub radius_px: f64,
    /// In [0, 1]: the peak's votes against those a full, clean circle would give, times
    /// the share of the disc that the motion mask covers.
    pub confidence: f64,
    /// Votes in the box-filtered accumulator's maximum.
    pub votes: u32,
    /// Edge points found (before sampling).
    pub edge_points: u32,
}
