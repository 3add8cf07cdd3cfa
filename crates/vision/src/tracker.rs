//! The tracker: Section IV-B's pipeline over caller-owned work buffers.

use std::f64::consts::PI;

use catchbench_camera::{Frame, Roi};

use crate::error::VisionError;
use crate::params::{Detection, Hint, Refine, TrackerParams};
use crate::refine::{Circle, parabolic_peak, robust_circle_fit};
use crate::steps::{
    self, AccGeometry, Crossing, EDGE_MASK_BOUNDARY_RADIUS_PX, LogKernel, Rect, log_sigma_problem,
};

/// Edge pixels a clean circle of radius r gives, per px of radius. Zero crossings between
/// 4-neighbours mark about `8 r` pixel pairs (each row and each column crosses the
/// circle twice); after de-duplication (a pixel can be marked from both directions)
/// about 5.7 r pixels remain (measured on noise-free and σ = 2.5 DN discs of
/// r = 6–15 px by `examples/tracker_stats.rs`; checked by
/// `tests/tracker.rs::edge_pixel_count_matches_constant`).
pub const EDGE_PX_PER_RADIUS: f64 = 5.7;

/// Share of a full, clean circle's sampled edge points whose votes land in the box
/// around the centre (measured ≈ 1.0 with box radius 1 for r = 6–15 px, σ ≤ 2.5 DN;
/// 0.9 leaves room for noisier frames). The confidence's vote ratio is scaled by its
/// inverse, so a clean ball gives a confidence of ≈ 1.
const EXPECTED_VOTE_SHARE: f64 = 0.9;

/// A detection needs at least this share of the predicted disc area `π r²` as supported
/// motion pixels (a ball three-quarters outside the frame still passes).
const MIN_MOTION_AREA_FRACTION: f64 = 0.15;

/// The confidence's coverage term counts motion pixels inside this share of the radius,
/// leaving out the anti-aliased rim, whose pixels may fall below the threshold.
const COVERAGE_RADIUS_FRACTION: f64 = 0.8;

/// A circle fit may move the centre at most this far from the Hough maximum, px, on top
/// of the box radius; beyond it the fit followed clutter and the Hough centre is kept.
const MAX_FIT_SHIFT_PX: f64 = 2.0;

/// A circle fit's radius must lie within this share of the hint's radius.
const MAX_FIT_RADIUS_ERROR: f64 = 0.35;

/// The circle fit's band grows with the radius by this share (for a hint radius that is
/// off by some per cent).
const BAND_RADIUS_FRACTION: f64 = 0.15;

/// A zero crossing joins the circle fit only if its outward step points within ~60° of
/// the radial direction (cos 60° = 0.5): this drops the inner ring of a thick edge and
/// straight occluder edges.
const MIN_RADIAL_COS: f32 = 0.5;

/// The ball tracker of Section IV-B. Holds its work buffers, sized for the sensor, so a
/// frame costs no allocation once the buffers have grown for the largest radius seen.
pub struct Tracker {
    width: u32,
    height: u32,
    params: TrackerParams,
    kernel: Result<LogKernel, f64>,
    diff: Vec<f32>,
    mask: Vec<u8>,
    row_motion: Vec<u32>,
    log: Vec<f32>,
    tmp_a: Vec<f32>,
    tmp_b: Vec<f32>,
    edges: Vec<u8>,
    points: Vec<[u32; 2]>,
    crossings: Vec<Crossing>,
    acc: Vec<u32>,
    acc_tmp: Vec<u32>,
    acc_box: Vec<u32>,
    fit_points: Vec<[f64; 2]>,
    scratch: Vec<f64>,
}

impl std::fmt::Debug for Tracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracker")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("params", &self.params)
            .finish_non_exhaustive()
    }
}

fn ensure<T: Copy>(v: &mut Vec<T>, n: usize, fill: T) {
    if v.len() < n {
        v.resize(n, fill);
    }
}

/// The box-filtered accumulator's maximum: its cell (fractional on a plateau of ties),
/// its votes, and the accumulator it lies in.
#[derive(Clone, Copy, Debug)]
struct Peak {
    x: f64,
    y: f64,
    votes: u32,
    geom: AccGeometry,
}

/// The region R (frame-local) in which motion is looked for: the window of half-size
/// `half_size_px` around the hint's centre within the frame `roi`, or the whole frame
/// without either; `None` when it holds no pixel.
fn search_region(hint: &Hint, roi: Roi, half_size_px: Option<u32>) -> Option<Rect> {
    let region = match (hint.center_px, half_size_px) {
        (Some([u, v]), Some(hs)) => {
            let hs = f64::from(hs);
            let lo = |c: f64, o: u32| (c - hs - f64::from(o)).floor().max(0.0);
            let hi = |c: f64, o: u32, n: u32| {
                (c + hs - f64::from(o)).ceil().min(f64::from(n) - 1.0) + 1.0
            };
            let (x0, x1) = (lo(u, roi.x0), hi(u, roi.x0, roi.width));
            let (y0, y1) = (lo(v, roi.y0), hi(v, roi.y0, roi.height));
            if x1 <= x0 || y1 <= y0 {
                return None;
            }
            Rect {
                x0: x0 as u32,
                y0: y0 as u32,
                width: (x1 - x0) as u32,
                height: (y1 - y0) as u32,
            }
        }
        _ => Rect {
            x0: 0,
            y0: 0,
            width: roi.width,
            height: roi.height,
        },
    };
    (!region.is_empty()).then_some(region)
}

impl Tracker {
    /// A tracker for a `width × height` sensor. Invalid parameters are reported by
    /// [`Tracker::detect`].
    pub fn new(width: u32, height: u32, params: TrackerParams) -> Self {
        let n = width as usize * height as usize;
        let kernel = LogKernel::new(params.log_sigma_px).map_err(|_| params.log_sigma_px);
        Self {
            width,
            height,
            params,
            kernel,
            diff: vec![0.0; n],
            mask: vec![0; n],
            row_motion: vec![0; height as usize],
            log: vec![0.0; n],
            tmp_a: vec![0.0; n],
            tmp_b: vec![0.0; n],
            edges: vec![0; n],
            points: Vec::with_capacity(4096),
            crossings: Vec::with_capacity(8192),
            acc: Vec::new(),
            acc_tmp: Vec::new(),
            acc_box: Vec::new(),
            fit_points: Vec::with_capacity(4096),
            scratch: Vec::with_capacity(4096),
        }
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    fn check_params(&self) -> Result<&LogKernel, VisionError> {
        if let Some(e) = self.params.range_problems().next() {
            return Err(e);
        }
        self.kernel
            .as_ref()
            .map_err(|&value| log_sigma_problem(value))
    }

    /// Finds the ball in `frame`, given the `background` (a full-sensor frame, or at
    /// least one covering `frame.roi`), the predictor's hint and a seed for the random
    /// edge subset. Coordinates are full-sensor. `Ok(None)`: no motion, or no peak
    /// reaching `min_confidence`.
    pub fn detect(
        &mut self,
        frame: &Frame,
        background: &Frame,
        hint: &Hint,
        seed: u64,
    ) -> Result<Option<Detection>, VisionError> {
        let kernel = self.check_params()?.clone();
        self.check_inputs(frame, background, hint)?;
        let r = hint.radius_px;
        let Some(region) = search_region(hint, frame.roi, self.params.roi_half_size_px) else {
            return Ok(None);
        };
        let (rw, rh) = (region.width as usize, region.height as usize);

        // Step 1: motion.
        let Some((offset, bbox)) = self.moving_box(frame, background, region, r)? else {
            return Ok(None);
        };
        // The mask over the whole region, the difference image only where the later
        // steps read it: the work rectangle grown by the LoG kernel's reach (the LoG)
        // and by one pixel (the Sobel at edge points, which lie inside it). The same
        // values as `steps::motion` writes, without a full-frame f32 pass.
        let margin = (kernel.radius() + EDGE_MASK_BOUNDARY_RADIUS_PX + 2) as u32;
        let work = bbox.grown_within(margin, region.width, region.height);
        let reach = work.grown_within(kernel.radius().max(1) as u32, region.width, region.height);
        steps::abs_diff(frame, background, region, reach, offset, &mut self.diff)?;

        // Step 2: LoG and its zero crossings.
        let n_edges = self.edge_points(&kernel, work, rw, rh)?;
        if n_edges == 0 {
            return Ok(None);
        }

        // Steps 3–6: sample, Sobel, vote, box filter and maximum.
        let Some(peak) = self.vote_peak(work, rw, rh, r, seed)? else {
            return Ok(None);
        };

        // Refinement and confidence.
        let ball = self.refined(&peak, work, r);
        let confidence = self.confidence(peak.votes, ball, r, rw, rh);
        if confidence < self.params.min_confidence {
            return Ok(None);
        }
        let roi = frame.roi;
        Ok(Some(Detection {
            u_px: ball.x + f64::from(roi.x0) + f64::from(region.x0),
            v_px: ball.y + f64::from(roi.y0) + f64::from(region.y0),
            radius_px: ball.r,
            confidence,
            votes: peak.votes,
            edge_points: n_edges,
        }))
    }

    /// The frame lies on the sensor and its background covers it; the hint's radius is a
    /// length up to half the sensor and its centre, if any, is finite.
    fn check_inputs(
        &self,
        frame: &Frame,
        background: &Frame,
        hint: &Hint,
    ) -> Result<(), VisionError> {
        let roi = frame.roi;
        if u64::from(roi.x0) + u64::from(roi.width) > u64::from(self.width)
            || u64::from(roi.y0) + u64::from(roi.height) > u64::from(self.height)
        {
            return Err(VisionError::FrameOutsideSensor {
                x0: roi.x0,
                y0: roi.y0,
                width: roi.width,
                height: roi.height,
                sensor_width: self.width,
                sensor_height: self.height,
            });
        }
        steps::check_pair(frame, background)?;
        let max_r = f64::from(self.width.min(self.height)) / 2.0;
        let r = hint.radius_px;
        if !(r.is_finite() && r > 0.0 && r <= max_r) {
            return Err(VisionError::InvalidRadius {
                radius_px: r,
                max_px: max_r,
            });
        }
        if let Some([u, v]) = hint.center_px
            && !(u.is_finite() && v.is_finite())
        {
            return Err(VisionError::InvalidCenter { u_px: u, v_px: v });
        }
        Ok(())
    }

    /// Step 1: the motion mask over `region` and the bounding box of its supported
    /// pixels, with the brightness offset the mask was made with; `None` when fewer
    /// pixels moved than a ball of radius `r` px needs.
    fn moving_box(
        &mut self,
        frame: &Frame,
        background: &Frame,
        region: Rect,
        r: f64,
    ) -> Result<Option<(i32, Rect)>, VisionError> {
        let (rw, rh) = (region.width as usize, region.height as usize);
        let offset = self.mask_with_offset(frame, background, region)?;
        let rows = self.row_motion.get(..rh).unwrap_or(&[]);
        let Some((bbox, supported)) = steps::motion_bbox_in_rows(&self.mask, rw, rh, rows)? else {
            return Ok(None);
        };
        if f64::from(supported) < MIN_MOTION_AREA_FRACTION * PI * r * r {
            return Ok(None);
        }
        Ok(Some((offset, bbox)))
    }

    /// The motion mask over `region` into `mask`, each row's motion pixels into
    /// `row_motion`; returns the brightness offset removed (0 without compensation).
    fn mask_with_offset(
        &mut self,
        frame: &Frame,
        background: &Frame,
        region: Rect,
    ) -> Result<i32, VisionError> {
        let p = self.params;
        let rh = region.height as usize;
        let thr = p.motion_threshold_dn as f32;
        let mut offset = 0;
        // With the brightness offset: its candidate from a subsample, checked to be the
        // region's exact median in the mask's own pass (else the exact median and the
        // mask again), so the frame is read once instead of twice.
        let candidate = if p.compensate_background_offset {
            steps::background_offset_candidate(frame, background, region)?
        } else {
            None
        };
        ensure(&mut self.row_motion, rh, 0);
        let rows = self.row_motion.get_mut(..rh).unwrap_or(&mut []);
        // The mask with the candidate offset stands when the candidate proved to be the
        // exact median; otherwise (or without a candidate) the mask is made with the
        // exact offset (0 without compensation).
        let exact = match candidate {
            Some(m) => {
                let (_, below, at_or_below) = steps::motion_mask_rows(
                    frame,
                    background,
                    region,
                    m,
                    thr,
                    true,
                    &mut self.mask,
                    rows,
                )?;
                let half = (region.len() as u64).div_ceil(2);
                offset = m;
                if below < half && at_or_below >= half {
                    None
                } else {
                    Some(steps::background_offset_dn(frame, background, region)?)
                }
            }
            None => Some(offset),
        };
        if let Some(o) = exact {
            offset = o;
            steps::motion_mask_rows(
                frame,
                background,
                region,
                offset,
                thr,
                false,
                &mut self.mask,
                rows,
            )?;
        }
        Ok(offset)
    }

    /// Step 2: the LoG of the difference image over `work` (in the `rw × rh` region) and
    /// its zero crossings on the motion mask's boundary, into `points` and `crossings`;
    /// returns the number of edge pixels.
    fn edge_points(
        &mut self,
        kernel: &LogKernel,
        work: Rect,
        rw: usize,
        rh: usize,
    ) -> Result<u32, VisionError> {
        let tw = steps::log_tmp_width(work, rw, kernel);
        ensure(&mut self.tmp_a, tw * work.height as usize, 0.0);
        ensure(&mut self.tmp_b, tw * work.height as usize, 0.0);
        steps::laplacian_of_gaussian(
            &self.diff,
            rw,
            rh,
            work,
            kernel,
            &mut self.tmp_a,
            &mut self.tmp_b,
            &mut self.log,
        )?;
        steps::zero_crossings(
            &self.log,
            work,
            self.params.edge_threshold_dn as f32,
            &self.mask,
            rw,
            rh,
            &mut self.edges,
            &mut self.points,
            &mut self.crossings,
        )
    }

    /// Steps 3–6: a seeded random share of the edge points votes at radius `r` px along
    /// the Sobel gradient into an accumulator around `work`, which is box-filtered; its
    /// maximum, `None` without a vote.
    fn vote_peak(
        &mut self,
        work: Rect,
        rw: usize,
        rh: usize,
        r: f64,
        seed: u64,
    ) -> Result<Option<Peak>, VisionError> {
        let p = self.params;
        let k = steps::sample_points(&mut self.points, p.sample_fraction, seed);
        let pad = r.ceil() as usize + p.box_radius_px as usize + 2;
        let geom = AccGeometry {
            width: work.width as usize + 2 * pad,
            height: work.height as usize + 2 * pad,
            pad,
            origin: [work.x0 as usize, work.y0 as usize],
        };
        let cells = geom.width * geom.height;
        ensure(&mut self.acc, cells, 0);
        ensure(&mut self.acc_tmp, cells, 0);
        ensure(&mut self.acc_box, cells, 0);
        let sampled = self.points.get(..k).unwrap_or(&[]);
        steps::vote(sampled, &self.diff, rw, rh, r, p.vote, &mut self.acc, geom)?;

        // Step 6: box filter and maximum.
        steps::box_filter(
            &self.acc,
            geom.width,
            geom.height,
            p.box_radius_px as usize,
            &mut self.acc_tmp,
            &mut self.acc_box,
        )?;
        let tie_radius = 2 * p.box_radius_px as usize + 1;
        Ok(
            steps::argmax(&self.acc_box, geom.width, geom.height, tie_radius)
                .map(|(x, y, votes)| Peak { x, y, votes, geom }),
        )
    }

    /// The ball's circle (region coordinates) from the accumulator's maximum, refined as
    /// the parameters ask; the hint's radius `r` px unless a circle fit measured it.
    fn refined(&mut self, peak: &Peak, work: Rect, r: f64) -> Circle {
        let p = self.params;
        let Peak {
            x: axf,
            y: ayf,
            geom,
            ..
        } = *peak;
        let pad = geom.pad;
        let (ax, ay) = (axf.round() as usize, ayf.round() as usize);
        let to_region = |x: f64, y: f64| {
            (
                x + f64::from(work.x0) - pad as f64,
                y + f64::from(work.y0) - pad as f64,
            )
        };
        let (hx, hy) = to_region(axf, ayf);
        let para = || {
            // On a plateau the tie centre is kept; else a parabola through the maximum.
            if axf.fract() != 0.0 || ayf.fract() != 0.0 {
                return (hx, hy);
            }
            let [dx, dy] = parabolic_peak(&self.acc_box, geom.width, geom.height, ax, ay);
            (hx + dx, hy + dy)
        };
        let (x, y, r) = match p.refine {
            Refine::None => (hx, hy, r),
            Refine::Parabolic => {
                let (x, y) = para();
                (x, y, r)
            }
            Refine::CircleFit => {
                let (px, py) = para();
                let start = Circle { x: px, y: py, r };
                match self.fit_circle(start, r) {
                    Some(c)
                        if (c.x - px).hypot(c.y - py)
                            <= f64::from(p.box_radius_px) + MAX_FIT_SHIFT_PX
                            && (c.r - r).abs() <= MAX_FIT_RADIUS_ERROR * r =>
                    {
                        (c.x, c.y, c.r)
                    }
                    _ => (px, py, r),
                }
            }
        };
        Circle { x, y, r }
    }

    /// The detection's confidence: the peak's `votes` against those a clean ball of the
    /// hint's radius `r` px gives, times the share of `ball`'s disc (within the `rw × rh`
    /// region) covered by motion pixels.
    fn confidence(&self, votes: u32, ball: Circle, r: f64, rw: usize, rh: usize) -> f64 {
        let p = &self.params;
        let expected = p.sample_fraction * EDGE_PX_PER_RADIUS * r * EXPECTED_VOTE_SHARE;
        let vote_ratio = (f64::from(votes) / expected.max(1.0)).min(1.0);
        let coverage = self.coverage(ball.x, ball.y, COVERAGE_RADIUS_FRACTION * ball.r, rw, rh);
        (vote_ratio * coverage).clamp(0.0, 1.0)
    }

    /// Two passes of the robust circle fit through the zero crossings in the band
    /// around `start` (region coordinates), the second around the first's circle.
    fn fit_circle(&mut self, start: Circle, r_hint: f64) -> Option<Circle> {
        let band = self.params.circle_fit_band_px + BAND_RADIUS_FRACTION * r_hint;
        let mut c = start;
        for pass in 0..2 {
            let band = if pass == 0 { band } else { band.min(2.0) };
            self.fit_points.clear();
            for x in &self.crossings {
                let (dx, dy) = (f64::from(x.x) - c.x, f64::from(x.y) - c.y);
                let rho = dx.hypot(dy);
                if rho < 1e-9 || (rho - c.r).abs() > band {
                    continue;
                }
                let cos = (f64::from(x.dir[0]) * dx + f64::from(x.dir[1]) * dy) / rho;
                if (cos as f32) < MIN_RADIAL_COS {
                    continue;
                }
                self.fit_points.push([f64::from(x.x), f64::from(x.y)]);
            }
            c = robust_circle_fit(&mut self.fit_points, &mut self.scratch)?;
        }
        Some(c)
    }

    /// Share of the pixels within `radius` of (cx, cy) (region coordinates) that are
    /// motion pixels; pixels outside the region count as still.
    fn coverage(&self, cx: f64, cy: f64, radius: f64, rw: usize, rh: usize) -> f64 {
        let (mut inside, mut on) = (0u32, 0u32);
        let r2 = radius * radius;
        let (y0, y1) = ((cy - radius).ceil() as i64, (cy + radius).floor() as i64);
        let (x0, x1) = ((cx - radius).ceil() as i64, (cx + radius).floor() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy > r2 {
                    continue;
                }
                inside += 1;
                if x >= 0 && y >= 0 && (x as usize) < rw && (y as usize) < rh {
                    let m = self
                        .mask
                        .get(y as usize * rw + x as usize)
                        .copied()
                        .unwrap_or(0);
                    on += u32::from(m != 0);
                }
            }
        }
        if inside == 0 {
            0.0
        } else {
            f64::from(on) / f64::from(inside)
        }
    }
}
