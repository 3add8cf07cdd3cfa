//! A tiny vector canvas that writes itself as SVG and rasterises itself to PNG: lines,
//! polylines, circles, crosses, rectangles, filled polygons and text. Enough for report
//! figures without a plotting dependency tree.

use std::fmt::Write as _;
use std::path::Path;

use super::font::{DESCENDERS, GLYPH_H, GLYPH_W, glyph};
use crate::StudyError;

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    pub const GREY: Rgb = Rgb(200, 200, 200);
    pub const DARK_GREY: Rgb = Rgb(90, 90, 90);
    pub const RED: Rgb = Rgb(214, 39, 40);
    pub const BLUE: Rgb = Rgb(31, 119, 180);
    pub const WHITE: Rgb = Rgb(255, 255, 255);

    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// A qualitative palette for series (estimators).
pub(crate) const PALETTE: [Rgb; 6] = [
    Rgb(31, 119, 180),
    Rgb(214, 39, 40),
    Rgb(44, 160, 44),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
];

/// Horizontal anchoring of text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Debug)]
enum Shape {
    Line {
        a: (f64, f64),
        b: (f64, f64),
        color: Rgb,
        width: f64,
        dashed: bool,
    },
    Circle {
        c: (f64, f64),
        r: f64,
        color: Rgb,
        width: f64,
    },
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<(Rgb, f64)>,
        stroke: Option<Rgb>,
    },
    Polygon {
        pts: Vec<(f64, f64)>,
        fill: Rgb,
        alpha: f64,
    },
    Text {
        at: (f64, f64),
        text: String,
        size: f64,
        anchor: Anchor,
        vertical: bool,
        color: Rgb,
    },
}

/// A figure in canvas units (SVG user units = PNG pixels at scale 1).
#[derive(Clone, Debug)]
pub(crate) struct Canvas {
    pub w: f64,
    pub h: f64,
    shapes: Vec<Shape>,
    /// Where data is drawn (marks, bars, error bars, bands, reference lines), as
    /// (x0, y0, x1, y1): what a legend must not cover.
    pub data_boxes: Vec<BoxF>,
    /// Where the legends were placed.
    pub legend_boxes: Vec<BoxF>,
}

/// An axis-aligned box in canvas units: (x0, y0, x1, y1) with x0 ≤ x1, y0 ≤ y1.
pub(crate) type BoxF = (f64, f64, f64, f64);

/// Whether two boxes overlap (touching edges do not).
pub(crate) fn overlaps(a: BoxF, b: BoxF) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Text width estimate in canvas units, shared by layout, SVG and raster.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    // Generous for proportional SVG fonts (≈ 0.55 em) and the PNG's 5×7 font.
    text.chars().count() as f64 * size * 0.7
}

/// `s` escaped for XML and HTML text and attribute values.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(v: f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

impl Canvas {
    pub fn new(w: f64, h: f64) -> Canvas {
        Canvas {
            w,
            h,
            shapes: Vec::new(),
            data_boxes: Vec::new(),
            legend_boxes: Vec::new(),
        }
    }

    /// Records that data covers the box spanned by two corners `a` and `b`, grown by
    /// `pad` (half a line width, a mark's radius).
    pub fn data_at(&mut self, a: (f64, f64), b: (f64, f64), pad: f64) {
        self.data_boxes.push((
            a.0.min(b.0) - pad,
            a.1.min(b.1) - pad,
            a.0.max(b.0) + pad,
            a.1.max(b.1) + pad,
        ));
    }

    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), color: Rgb, width: f64) {
        self.shapes.push(Shape::Line {
            a,
            b,
            color,
            width,
            dashed: false,
        });
    }

    pub fn dashed(&mut self, a: (f64, f64), b: (f64, f64), color: Rgb, width: f64) {
        self.shapes.push(Shape::Line {
            a,
            b,
            color,
            width,
            dashed: true,
        });
    }

    pub fn polyline(&mut self, pts: &[(f64, f64)], color: Rgb, width: f64) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], color, width);
        }
    }

    pub fn circle(&mut self, c: (f64, f64), r: f64, color: Rgb, width: f64) {
        self.shapes.push(Shape::Circle { c, r, color, width });
    }

    pub fn cross(&mut self, c: (f64, f64), r: f64, color: Rgb, width: f64) {
        self.line((c.0 - r, c.1 - r), (c.0 + r, c.1 + r), color, width);
        self.line((c.0 - r, c.1 + r), (c.0 + r, c.1 - r), color, width);
    }

    pub fn rect(
        &mut self,
        (x, y, w, h): (f64, f64, f64, f64),
        fill: Option<(Rgb, f64)>,
        stroke: Option<Rgb>,
    ) {
        self.shapes.push(Shape::Rect {
            x,
            y,
            w,
            h,
            fill,
            stroke,
        });
    }

    pub fn polygon(&mut self, pts: Vec<(f64, f64)>, fill: Rgb, alpha: f64) {
        self.shapes.push(Shape::Polygon { pts, fill, alpha });
    }

    /// Text whose baseline sits at `at.1` (for vertical text: rotated −90°, reading
    /// upwards, centred on `at`).
    pub fn text(&mut self, at: (f64, f64), text: &str, size: f64, anchor: Anchor) {
        self.shapes.push(Shape::Text {
            at,
            text: text.to_owned(),
            size,
            anchor,
            vertical: false,
            color: Rgb::BLACK,
        });
    }

    pub fn vtext(&mut self, at: (f64, f64), text: &str, size: f64) {
        self.shapes.push(Shape::Text {
            at,
            text: text.to_owned(),
            size,
            anchor: Anchor::Middle,
            vertical: true,
            color: Rgb::BLACK,
        });
    }

    /// The figure as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Arial, sans-serif">"#,
            w = num(self.w),
            h = num(self.h)
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        for sh in &self.shapes {
            match sh {
                Shape::Line {
                    a,
                    b,
                    color,
                    width,
                    dashed,
                } => {
                    let dash = if *dashed {
                        r#" stroke-dasharray="6 4""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        s,
                        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}"{dash}/>"#,
                        num(a.0),
                        num(a.1),
                        num(b.0),
                        num(b.1),
                        color.hex(),
                        num(*width)
                    );
                }
                Shape::Circle { c, r, color, width } => {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="{}" fill="none" stroke="{}" stroke-width="{}"/>"#,
                        num(c.0),
                        num(c.1),
                        num(*r),
                        color.hex(),
                        num(*width)
                    );
                }
                Shape::Rect {
                    x,
                    y,
                    w,
                    h,
                    fill,
                    stroke,
                } => {
                    let fill = fill.map_or_else(
                        || r#"fill="none""#.to_owned(),
                        |(c, a)| format!(r#"fill="{}" fill-opacity="{}""#, c.hex(), num(a)),
                    );
                    let stroke =
                        stroke.map_or_else(String::new, |c| format!(r#" stroke="{}""#, c.hex()));
                    let _ = writeln!(
                        s,
                        r#"<rect x="{}" y="{}" width="{}" height="{}" {fill}{stroke}/>"#,
                        num(*x),
                        num(*y),
                        num(*w),
                        num(*h)
                    );
                }
                Shape::Polygon { pts, fill, alpha } => {
                    let p: Vec<String> = pts
                        .iter()
                        .map(|(x, y)| format!("{},{}", num(*x), num(*y)))
                        .collect();
                    let _ = writeln!(
                        s,
                        r#"<polygon points="{}" fill="{}" fill-opacity="{}" stroke="none"/>"#,
                        p.join(" "),
                        fill.hex(),
                        num(*alpha)
                    );
                }
                Shape::Text {
                    at,
                    text,
                    size,
                    anchor,
                    vertical,
                    color,
                } => {
                    let anchor = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let rot = if *vertical {
                        format!(r#" transform="rotate(-90 {} {})""#, num(at.0), num(at.1))
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        s,
                        r#"<text x="{}" y="{}" font-size="{}" text-anchor="{anchor}" fill="{}"{rot}>{}</text>"#,
                        num(at.0),
                        num(at.1),
                        num(*size),
                        color.hex(),
                        esc(text)
                    );
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// Rasterises the figure at `scale` pixels per canvas unit.
    pub fn rasterize(&self, scale: f64) -> Raster {
        let mut r = Raster::new(
            (self.w * scale).ceil() as u32,
            (self.h * scale).ceil() as u32,
        );
        for sh in &self.shapes {
            match sh {
                Shape::Line {
                    a,
                    b,
                    color,
                    width,
                    dashed,
                } => {
                    let a = (a.0 * scale, a.1 * scale);
                    let b = (b.0 * scale, b.1 * scale);
                    if *dashed {
                        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                        let (on, off) = (6.0 * scale, 4.0 * scale);
                        let mut t = 0.0;
                        while t < len {
                            let t1 = (t + on).min(len);
                            let p =
                                |u: f64| (a.0 + (b.0 - a.0) * u / len, a.1 + (b.1 - a.1) * u / len);
                            r.segment(p(t), p(t1), width * scale, *color, 1.0);
                            t += on + off;
                        }
                    } else {
                        r.segment(a, b, width * scale, *color, 1.0);
                    }
                }
                Shape::Circle {
                    c,
                    r: rad,
                    color,
                    width,
                } => {
                    r.ring(
                        (c.0 * scale, c.1 * scale),
                        rad * scale,
                        width * scale,
                        *color,
                    );
                }
                Shape::Rect {
                    x,
                    y,
                    w,
                    h,
                    fill,
                    stroke,
                } => {
                    let (x0, y0, x1, y1) = (x * scale, y * scale, (x + w) * scale, (y + h) * scale);
                    if let Some((c, a)) = fill {
                        r.polygon(&[(x0, y0), (x1, y0), (x1, y1), (x0, y1)], *c, *a);
                    }
                    if let Some(c) = stroke {
                        let pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
                        for w in pts.windows(2) {
                            r.segment(w[0], w[1], scale, *c, 1.0);
                        }
                    }
                }
                Shape::Polygon { pts, fill, alpha } => {
                    let p: Vec<(f64, f64)> =
                        pts.iter().map(|(x, y)| (x * scale, y * scale)).collect();
                    r.polygon(&p, *fill, *alpha);
                }
                Shape::Text {
                    at,
                    text,
                    size,
                    anchor,
                    vertical,
                    color,
                } => r.text(
                    (at.0 * scale, at.1 * scale),
                    text,
                    size * scale,
                    *anchor,
                    *vertical,
                    *color,
                ),
            }
        }
        r
    }

    /// Writes `<stem>.svg` and `<stem>.png` (at 2 pixels per unit) into `dir`.
    pub fn save(&self, dir: &Path, stem: &str) -> Result<(), StudyError> {
        let svg = dir.join(format!("{stem}.svg"));
        std::fs::write(&svg, self.to_svg()).map_err(crate::error::io_err(&svg))?;
        let png = dir.join(format!("{stem}.png"));
        self.rasterize(2.0).save_png(&png)
    }
}

/// An RGB pixel buffer with coverage-based anti-aliased drawing.
#[derive(Clone, Debug)]
pub(crate) struct Raster {
    pub w: u32,
    pub h: u32,
    pub px: Vec<[f32; 3]>,
}

impl Raster {
    fn new(w: u32, h: u32) -> Raster {
        Raster {
            w,
            h,
            px: vec![[1.0; 3]; (w as usize) * (h as usize)],
        }
    }

    fn blend(&mut self, x: i64, y: i64, c: Rgb, a: f64) {
        if a <= 0.0 || x < 0 || y < 0 || x >= i64::from(self.w) || y >= i64::from(self.h) {
            return;
        }
        let a = a.min(1.0) as f32;
        let p = &mut self.px[(y as usize) * (self.w as usize) + x as usize];
        for (ch, v) in p.iter_mut().zip([c.0, c.1, c.2]) {
            *ch = *ch * (1.0 - a) + f32::from(v) / 255.0 * a;
        }
    }

    fn bbox(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> (i64, i64, i64, i64) {
        (
            (x0.floor() as i64).max(0),
            (y0.floor() as i64).max(0),
            (x1.ceil() as i64).min(i64::from(self.w) - 1),
            (y1.ceil() as i64).min(i64::from(self.h) - 1),
        )
    }

    fn segment(&mut self, a: (f64, f64), b: (f64, f64), width: f64, c: Rgb, alpha: f64) {
        let hw = width.max(1.0) / 2.0;
        let (x0, y0, x1, y1) = self.bbox(
            a.0.min(b.0) - hw - 1.0,
            a.1.min(b.1) - hw - 1.0,
            a.0.max(b.0) + hw + 1.0,
            a.1.max(b.1) + hw + 1.0,
        );
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = ((px - a.0 - t * dx).powi(2) + (py - a.1 - t * dy).powi(2)).sqrt();
                self.blend(x, y, c, alpha * (hw + 0.5 - d).clamp(0.0, 1.0));
            }
        }
    }

    fn ring(&mut self, c: (f64, f64), r: f64, width: f64, color: Rgb) {
        let hw = width.max(1.0) / 2.0;
        let (x0, y0, x1, y1) = self.bbox(
            c.0 - r - hw - 1.0,
            c.1 - r - hw - 1.0,
            c.0 + r + hw + 1.0,
            c.1 + r + hw + 1.0,
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - c.0).powi(2) + (y as f64 + 0.5 - c.1).powi(2)).sqrt();
                self.blend(x, y, color, (hw + 0.5 - (d - r).abs()).clamp(0.0, 1.0));
            }
        }
    }

    /// Fills a polygon (even-odd rule, pixel centres).
    fn polygon(&mut self, pts: &[(f64, f64)], c: Rgb, alpha: f64) {
        if pts.len() < 3 {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(x, y) in pts {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        let (_, by0, _, by1) = self.bbox(x0, y0, x1, y1);
        let mut xs = Vec::new();
        for y in by0..=by1 {
            let py = y as f64 + 0.5;
            xs.clear();
            for i in 0..pts.len() {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                if (a.1 <= py) != (b.1 <= py) {
                    xs.push(a.0 + (py - a.1) / (b.1 - a.1) * (b.0 - a.0));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks(2) {
                if let [xa, xb] = pair {
                    let start = (xa - 0.5).ceil() as i64;
                    let end = (xb - 0.5).floor() as i64;
                    for x in start..=end {
                        self.blend(x, y, c, alpha);
                    }
                }
            }
        }
    }

    fn text(
        &mut self,
        at: (f64, f64),
        text: &str,
        size: f64,
        anchor: Anchor,
        vertical: bool,
        c: Rgb,
    ) {
        // A 5×7 glyph in a 6-pixel advance, so that the width matches `text_width`; the
        // font pixel is rounded to whole pixels so the strokes stay crisp.
        let s = (size * 0.6 / 6.0).round().max(1.0);
        let advance = 6.0 * s;
        let width = text.chars().count() as f64 * advance - s;
        let start = match anchor {
            Anchor::Start => 0.0,
            Anchor::Middle => -width / 2.0,
            Anchor::End => -width,
        };
        let gh = f64::from(GLYPH_H) * s;
        for (k, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            let drop = if DESCENDERS.contains(ch) { 2.0 } else { 0.0 };
            for (ry, bits) in rows.iter().enumerate() {
                for rx in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - rx)) == 0 {
                        continue;
                    }
                    // Offsets along the text (u) and down from its top (v), in pixels.
                    let u = (start + k as f64 * advance + f64::from(rx) * s).round();
                    let v = ((ry as f64 + drop) * s - gh).round();
                    for dy in 0..s as i64 {
                        for dx in 0..s as i64 {
                            let (uu, vv) = (u + dx as f64, v + dy as f64);
                            let (x, y) = if vertical {
                                (at.0 + vv, at.1 - uu)
                            } else {
                                (at.0 + uu, at.1 + vv)
                            };
                            self.blend(x.round() as i64, y.round() as i64, c, 1.0);
                        }
                    }
                }
            }
        }
    }

    /// The buffer as 8-bit RGB.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.px
            .iter()
            .flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect()
    }

    pub fn save_png(&self, path: &Path) -> Result<(), StudyError> {
        image::save_buffer_with_format(
            path,
            &self.to_rgb8(),
            self.w,
            self.h,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|source| StudyError::Png {
            path: path.to_owned(),
            source,
        })
    }
}
