//! Frames with the tracker's answer drawn on them (like the paper's Fig. 4): a green
//! circle at the detection with its radius, a red cross at the true centre's
//! projection, and a 4x inset of the ball in the top-right corner.

use std::path::Path;

use catchbench_camera::Frame;

use crate::BenchError;
use catchbench_recorded::RecordedError;

/// Inset magnification.
const ZOOM: u32 = 4;
/// Half size of the region magnified in the inset, px.
const INSET_HALF_PX: i64 = 24;

type Rgb = [u8; 3];
const GREEN: Rgb = [40, 230, 60];
const RED: Rgb = [235, 40, 40];
const WHITE: Rgb = [255, 255, 255];

struct Canvas {
    w: u32,
    h: u32,
    px: Vec<u8>,
}

impl Canvas {
    fn from_grey(f: &Frame) -> Self {
        let px = f.pixels.iter().flat_map(|&g| [g, g, g]).collect();
        Self {
            w: f.roi.width,
            h: f.roi.height,
            px,
        }
    }
    fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && x < i64::from(self.w) && y < i64::from(self.h) {
            let i = (y as usize * self.w as usize + x as usize) * 3;
            if let Some(p) = self.px.get_mut(i..i + 3) {
                p.copy_from_slice(&c);
            }
        }
    }
    fn get(&self, x: i64, y: i64) -> Rgb {
        if x >= 0 && y >= 0 && x < i64::from(self.w) && y < i64::from(self.h) {
            let i = (y as usize * self.w as usize + x as usize) * 3;
            if let Some(p) = self.px.get(i..i + 3) {
                return [p[0], p[1], p[2]];
            }
        }
        [0, 0, 0]
    }
    fn circle(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let n = ((2.0 * std::f64::consts::PI * r) * 2.0).ceil().max(16.0) as usize;
        for k in 0..n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            self.put(
                (cx + r * a.cos()).round() as i64,
                (cy + r * a.sin()).round() as i64,
                c,
            );
        }
    }
    fn cross(&mut self, cx: f64, cy: f64, half: i64, c: Rgb) {
        let (x, y) = (cx.round() as i64, cy.round() as i64);
        for d in -half..=half {
            self.put(x + d, y, c);
            self.put(x, y + d, c);
        }
    }
}

/// Writes `frame` as an RGB PNG with the detection (centre, radius) and the truth.
pub fn write_annotated_png(
    frame: &Frame,
    detection: Option<([f64; 2], f64)>,
    truth_px: Option<[f64; 2]>,
    path: &Path,
) -> Result<(), BenchError> {
    let c = annotated(frame, detection, truth_px);
    image::save_buffer_with_format(
        path,
        &c.px,
        c.w,
        c.h,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| {
        BenchError::from(RecordedError::Io {
            path: path.to_owned(),
            source: std::io::Error::other(e.to_string()),
        })
    })
}

/// `frame` as RGB8 (width, height, pixels) with the detection and the truth drawn, as
/// [`write_annotated_png`] writes it.
pub(crate) fn annotated_rgb(
    frame: &Frame,
    detection: Option<([f64; 2], f64)>,
    truth_px: Option<[f64; 2]>,
) -> (u32, u32, Vec<u8>) {
    let c = annotated(frame, detection, truth_px);
    (c.w, c.h, c.px)
}

fn annotated(
    frame: &Frame,
    detection: Option<([f64; 2], f64)>,
    truth_px: Option<[f64; 2]>,
) -> Canvas {
    let (ox, oy) = (f64::from(frame.roi.x0), f64::from(frame.roi.y0));
    let mut c = Canvas::from_grey(frame);
    let base = Canvas::from_grey(frame);
    // The inset: the region around the detection (or the truth), magnified, framed.
    if let Some([u, v]) = detection.map(|d| d.0).or(truth_px) {
        let (u, v) = (u - ox, v - oy);
        let side = (2 * INSET_HALF_PX + 1) * i64::from(ZOOM);
        let x_off = i64::from(c.w) - side - 4;
        let y_off = 4;
        let z = f64::from(ZOOM);
        for sy in 0..side {
            for sx in 0..side {
                let src_x = u.round() as i64 - INSET_HALF_PX + sx / i64::from(ZOOM);
                let src_y = v.round() as i64 - INSET_HALF_PX + sy / i64::from(ZOOM);
                c.put(x_off + sx, y_off + sy, base.get(src_x, src_y));
            }
        }
        for d in -1..=side {
            for (x, y) in [
                (x_off + d, y_off - 1),
                (x_off + d, y_off + side),
                (x_off - 1, y_off + d),
                (x_off + side, y_off + d),
            ] {
                c.put(x, y, WHITE);
            }
        }
        // The same marks, magnified, in the inset.
        let to_inset = |p: [f64; 2]| {
            let x0 = u.round() - INSET_HALF_PX as f64;
            let y0 = v.round() - INSET_HALF_PX as f64;
            (
                x_off as f64 + (p[0] - ox - x0 + 0.5) * z,
                y_off as f64 + (p[1] - oy - y0 + 0.5) * z,
            )
        };
        if let Some((p, r)) = detection {
            let (x, y) = to_inset(p);
            c.circle(x, y, r * z, GREEN);
        }
        if let Some(t) = truth_px {
            let (x, y) = to_inset(t);
            c.cross(x, y, 6, RED);
        }
    }
    if let Some((p, r)) = detection {
        c.circle(p[0] - ox, p[1] - oy, r + 3.0, GREEN);
    }
    if let Some(t) = truth_px {
        c.cross(t[0] - ox, t[1] - oy, 2, RED);
    }
    c
}
