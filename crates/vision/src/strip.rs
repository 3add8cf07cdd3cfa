//! Camera B's detector (Section II-A): the ball in a strip of rows, found from pixels
//! alone, and the trigger at the measurement plane.
//!
//! Camera B reads out a strip of rows at a high frame rate and stands in the
//! measurement plane, so the plane is one row of its image. Its detector takes the
//! strip minus B's background, places the ball's edge points along every row and
//! column at half the contrast next to them (so neither the ball's shadowed side nor
//! the motion blur shifts them), and fits a circle to them, which finds the ball's
//! centre even when the strip cuts the ball. The first frame whose centre is at or past
//! the plane's row fires the trigger ([`find_trigger`]).

use catchbench_camera::{Camera, Frame, Point3};

use crate::refine::kasa_fit;

/// Shortest run of above-threshold pixels that counts as the ball, px.
const MIN_RUN_PX: usize = 3;
/// Gaps up to this many pixels inside a run are bridged (texture, the seam), px.
const RUN_GAP_PX: usize = 2;
/// An edge is placed where |frame - background| falls to half the ball's contrast
/// next to it, sampled this far inside the run: about the motion blur (B's 0.5 ms
/// exposure at 9.4 m/s is 4.7 mm, 7.5 px at the centre's 0.63 mm/px), so that the
/// sample is on the covered plateau and the half-contrast point is the mid-exposure
/// edge. (8 px gave the smallest bias on rendered strips: 0.1-0.8 px towards the lit
/// side; 4, 6, 10 and 12 px did worse.)
const PLATEAU_INSET_PX: usize = 8;
/// Pixels averaged (median) for the plateau's contrast.
const PLATEAU_SAMPLES: usize = 3;
/// Edge points needed for a circle fit.
const MIN_POINTS: usize = 8;
/// The tolerances of the successive fits: edge points farther than these from the
/// circle fitted so far are dropped, px.
const OUTLIER_PX: [f64; 5] = [16.0, 8.0, 4.0, 2.0, 1.5];

/// The ball in one strip of camera B, full-sensor pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StripDetection {
    /// Centre column, px.
    pub u_px: f64,
    /// Centre row, px (may lie outside the strip: the circle is extrapolated).
    pub v_px: f64,
    /// Radius of the fitted circle, px.
    pub radius_px: f64,
    /// Edge points the fit used.
    pub points: usize,
}

/// Finds the ball in a strip of camera B from pixels alone: `d = |frame - background|`
/// (the same ROI); along every row and every column, the longest run of `d >
/// threshold_dn` (gaps of up to 2 px bridged) is the ball's, and each of its ends that
/// does not touch the strip's border is refined to the sub-pixel point where `d` falls
/// to half the plateau just inside it (the mid-exposure edge, whatever the ball's
/// brightness on that side and the motion blur across it). A circle is fitted to these
/// edge points (Kasa's linear least squares), again and again without the points off it.
/// The circle's centre is found even when the strip cuts the ball. `None`: no motion,
/// too few edge points, or a degenerate fit.
pub fn detect_in_strip(
    frame: &Frame,
    background: &Frame,
    threshold_dn: f64,
) -> Option<StripDetection> {
    if frame.roi != background.roi || frame.pixels.len() != background.pixels.len() {
        return None;
    }
    let (w, h) = (frame.roi.width as usize, frame.roi.height as usize);
    let d: Vec<f64> = frame
        .pixels
        .iter()
        .zip(&background.pixels)
        .map(|(&a, &b)| (f64::from(a) - f64::from(b)).abs())
        .collect();
    let (x0, y0) = (f64::from(frame.roi.x0), f64::from(frame.roi.y0));
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut line = Vec::with_capacity(w.max(h));
    for j in 0..h {
        line.clear();
        line.extend((0..w).map(|i| d[j * w + i]));
        for e in run_edges(&line, threshold_dn) {
            points.push([x0 + e, y0 + j as f64]);
        }
    }
    for i in 0..w {
        line.clear();
        line.extend((0..h).map(|j| d[j * w + i]));
        for e in run_edges(&line, threshold_dn) {
            points.push([x0 + i as f64, y0 + e]);
        }
    }
    // Where the ball's shade matches the background behind it, a run stops inside the
    // ball: those points are dropped by fitting again with a shrinking tolerance.
    for tol in OUTLIER_PX {
        let (uc, vc, r) = fit_circle(&points)?;
        points.retain(|p| ((p[0] - uc).hypot(p[1] - vc) - r).abs() <= tol);
    }
    let (uc, vc, r) = fit_circle(&points)?;
    Some(StripDetection {
        u_px: uc,
        v_px: vc,
        radius_px: r,
        points: points.len(),
    })
}

/// The sub-pixel ends (0, 1 or 2) of the longest run of `p > threshold` that are
/// inside the line and have a plateau to refer to.
fn run_edges(p: &[f64], threshold: f64) -> Vec<f64> {
    let mut best: Option<(usize, usize)> = None;
    let mut run: Option<(usize, usize)> = None;
    for (i, &x) in p.iter().enumerate() {
        if x <= threshold {
            continue;
        }
        run = match run {
            Some((a, b)) if i <= b + 1 + RUN_GAP_PX => Some((a, i)),
            Some(r) => {
                best = longer(best, r);
                Some((i, i))
            }
            None => Some((i, i)),
        };
    }
    if let Some(r) = run {
        best = longer(best, r);
    }
    let Some((a, b)) = best else {
        return Vec::new();
    };
    let inset = PLATEAU_INSET_PX + PLATEAU_SAMPLES;
    if b + 1 - a < MIN_RUN_PX.max(2 * inset) {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(2);
    // Each end: the first crossing of half the plateau, walking in from outside (a
    // darker band inside the ball, its seam, does not stop the walk).
    if a > 0 {
        let half = 0.5 * median(&p[a + PLATEAU_INSET_PX..a + inset]);
        let mut k = a;
        while k < a + PLATEAU_INSET_PX && p[k] <= half {
            k += 1;
        }
        // p[k - 1] <= half < p[k]
        if p[k] > p[k - 1] {
            out.push((k - 1) as f64 + (half - p[k - 1]) / (p[k] - p[k - 1]));
        }
    }
    if b + 1 < p.len() {
        let half = 0.5 * median(&p[b + 1 - inset..b + 1 - PLATEAU_INSET_PX]);
        let mut k = b;
        while k > b - PLATEAU_INSET_PX && p[k] <= half {
            k -= 1;
        }
        // p[k] > half >= p[k + 1]
        if p[k] > p[k + 1] {
            out.push(k as f64 + (p[k] - half) / (p[k] - p[k + 1]));
        }
    }
    out
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(0.0)
}

fn longer(best: Option<(usize, usize)>, r: (usize, usize)) -> Option<(usize, usize)> {
    match best {
        Some(b) if b.1 - b.0 >= r.1 - r.0 => Some(b),
        _ => Some(r),
    }
}

/// Kasa's circle fit ([`kasa_fit`]) of at least [`MIN_POINTS`] edge points; (centre u,
/// centre v, radius).
fn fit_circle(points: &[[f64; 2]]) -> Option<(f64, f64, f64)> {
    if points.len() < MIN_POINTS {
        return None;
    }
    kasa_fit(points)
        .filter(|c| c.x.is_finite() && c.y.is_finite() && c.r.is_finite())
        .map(|c| (c.x, c.y, c.r))
}
/// Where the measurement plane is in B's image, as B was aligned when the cell was set
/// up (B's own calibration error is not modelled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneLine {
    /// The row of the gate plane, px (B stands in the plane: a row of its image).
    pub v_plane_px: f64,
    /// +1 if the row coordinate grows along the flight (+X), -1 if it shrinks.
    pub direction: f64,
}

impl PlaneLine {
    /// From B's camera and a point `p` of the plane `x = p.x` (the flight runs along +X).
    pub fn of(camera: &Camera, p: Point3<f64>) -> Option<Self> {
        let q = Point3::new(p.x + 0.01, p.y, p.z);
        let [_, v0] = camera.project(&p).ok()?;
        let [_, v1] = camera.project(&q).ok()?;
        (v1 != v0).then(|| Self {
            v_plane_px: v0,
            direction: (v1 - v0).signum(),
        })
    }

    /// Signed distance of a row past the plane along the flight, px.
    pub fn past_px(&self, v_px: f64) -> f64 {
        self.direction * (v_px - self.v_plane_px)
    }
}

/// One frame of camera B and what its detector found.
#[derive(Clone, Debug)]
pub struct BFrame {
    /// Exposure mid-time, s.
    pub t_s: f64,
    /// The detection, if any.
    pub detection: Option<StripDetection>,
}

/// What B's frames say about the passage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trigger {
    /// Index (in the frames given) of the first frame with the centre at or past the plane.
    pub index: usize,
    /// That frame's exposure mid-time, s.
    pub t_frame_s: f64,
    /// The crossing time interpolated between that frame and the one before (or
    /// extrapolated from the two after it), s.
    pub t_cross_s: Option<f64>,
}

/// The first frame whose detection has the ball's centre at or past the plane, and the
/// crossing time from the centre rows of the frames around it.
pub fn find_trigger(frames: &[BFrame], line: &PlaneLine) -> Option<Trigger> {
    let index = frames
        .iter()
        .position(|f| f.detection.is_some_and(|d| line.past_px(d.v_px) >= 0.0))?;
    let at = |k: usize| {
        frames
            .get(k)
            .and_then(|f| f.detection.map(|d| (f.t_s, line.past_px(d.v_px))))
    };
    let t_frame_s = frames.get(index).map(|f| f.t_s)?;
    let pair = match index.checked_sub(1).and_then(at) {
        Some(before) => at(index).map(|after| (before, after)),
        None => at(index).zip(at(index + 1)),
    };
    let t_cross_s = pair.and_then(|((t0, d0), (t1, d1))| {
        let slope = (d1 - d0) / (t1 - t0);
        (slope.is_finite() && slope > 0.0).then(|| t0 - d0 / slope)
    });
    Some(Trigger {
        index,
        t_frame_s,
        t_cross_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use catchbench_camera::Roi;

    /// A disc of radius `r` at (u, v) (full-sensor px), 100 DN on 20 DN, in a strip.
    fn strip(roi: Roi, u: f64, v: f64, r: f64) -> (Frame, Frame) {
        let mut px = vec![20u8; roi.len()];
        for j in 0..roi.height {
            for i in 0..roi.width {
                let (x, y) = (f64::from(roi.x0 + i), f64::from(roi.y0 + j));
                if (x - u).hypot(y - v) <= r {
                    px[(j * roi.width + i) as usize] = 100;
                }
            }
        }
        let bg = vec![20u8; roi.len()];
        (
            Frame::new("b", 0.0, roi, px).unwrap(),
            Frame::new("b", 0.0, roi, bg).unwrap(),
        )
    }

    /// A whole disc in the strip: centre and radius to the pixel grid's rounding
    /// (a binary disc's half-contrast edge is off the circle by up to half a pixel,
    /// alternating; averaged over the edge, the centre is within 0.3 px, the radius
    /// within 0.5 px).
    #[test]
    fn whole_disc() {
        let roi = Roi {
            x0: 0,
            y0: 176,
            width: 752,
            height: 128,
        };
        let (f, b) = strip(roi, 300.3, 240.6, 40.0);
        let d = detect_in_strip(&f, &b, 20.0).unwrap();
        assert!((d.u_px - 300.3).abs() < 0.3, "{d:?}");
        assert!((d.v_px - 240.6).abs() < 0.3, "{d:?}");
        assert!((d.radius_px - 40.0).abs() < 0.5, "{d:?}");
    }

    /// A disc cut by the strip's edge (its centre 20 px outside the strip) is still
    /// found where it is: the circle through the chords extrapolates the centre.
    #[test]
    fn disc_cut_by_the_strip() {
        let roi = Roi {
            x0: 0,
            y0: 176,
            width: 752,
            height: 128,
        };
        let (f, b) = strip(roi, 400.0, 176.0 - 20.0, 50.0);
        let d = detect_in_strip(&f, &b, 20.0).unwrap();
        assert!((d.v_px - 156.0).abs() < 0.6, "{d:?}");
        assert!((d.radius_px - 50.0).abs() < 0.6, "{d:?}");
    }

    /// No motion, no detection.
    #[test]
    fn empty_strip() {
        let roi = Roi {
            x0: 0,
            y0: 0,
            width: 64,
            height: 16,
        };
        let (_, b) = strip(roi, 0.0, 0.0, 0.0);
        assert_eq!(detect_in_strip(&b, &b, 20.0), None);
    }

    /// The trigger is the first frame past the plane; the crossing interpolates the
    /// centre rows linearly: rows 230 and 250 at t = 0 and 5 ms around the plane's row
    /// 240 give 2.5 ms.
    #[test]
    fn trigger_and_crossing() {
        let line = PlaneLine {
            v_plane_px: 240.0,
            direction: 1.0,
        };
        let det = |v: f64| {
            Some(StripDetection {
                u_px: 0.0,
                v_px: v,
                radius_px: 10.0,
                points: 10,
            })
        };
        let frames = [
            BFrame {
                t_s: -0.005,
                detection: None,
            },
            BFrame {
                t_s: 0.0,
                detection: det(230.0),
            },
            BFrame {
                t_s: 0.005,
                detection: det(250.0),
            },
        ];
        let t = find_trigger(&frames, &line).unwrap();
        assert_eq!(t.index, 2);
        assert_eq!(t.t_frame_s, 0.005);
        assert!((t.t_cross_s.unwrap() - 0.0025).abs() < 1e-12);
    }
}
