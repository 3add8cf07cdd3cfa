//! Report figures on a [`Canvas`]: axes with ticks and titles, scatter, histogram, a
//! curve with a band, and grouped bars with error bars, each with a legend.

use super::canvas::{Anchor, Canvas, Rgb, text_width};

/// Figure size in canvas units (the PNG is twice this).
pub(crate) const FIG_W: f64 = 800.0;
/// Figure height in canvas units.
pub(crate) const FIG_H: f64 = 520.0;
const MARGIN_L: f64 = 84.0;
const MARGIN_R: f64 = 24.0;
const MARGIN_T: f64 = 48.0;
const MARGIN_B: f64 = 64.0;
const TICK_FONT: f64 = 13.0;
const LABEL_FONT: f64 = 15.0;
const TITLE_FONT: f64 = 17.0;

/// The data-to-canvas mapping of one plot area.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Axes {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Axes {
    pub fn new(x: (f64, f64), y: (f64, f64)) -> Axes {
        Axes {
            left: MARGIN_L,
            top: MARGIN_T,
            right: FIG_W - MARGIN_R,
            bottom: FIG_H - MARGIN_B,
            x,
            y,
        }
    }

    pub fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left)
    }

    pub fn py(&self, y: f64) -> f64 {
        self.bottom - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top)
    }

    pub fn p(&self, x: f64, y: f64) -> (f64, f64) {
        (self.px(x), self.py(y))
    }
}

/// About `target` round tick values (1, 2, 5 × 10ⁿ steps) covering [lo, hi], and the step.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    ((first..=last).map(|k| k as f64 * step).collect(), step)
}

/// A padded range around data, snapped outwards to tick steps.
pub(crate) fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-1.0, 1.0)
    };
    let (_, step) = nice_ticks(lo, hi, 6);
    ((lo / step).floor() * step, (hi / step).ceil() * step)
}

/// A tick label with as many decimals as the step needs.
pub(crate) fn tick_label(v: f64, step: f64) -> String {
    let d = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.d$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_owned()
    } else {
        s
    }
}

/// Draws the frame, grid, ticks, tick labels, axis titles and the figure title.
/// `x_labels` replaces the numeric x ticks with categories at x = 0, 1, 2, ...
pub(crate) fn frame(
    c: &mut Canvas,
    a: &Axes,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    x_labels: Option<&[String]>,
    y_percent: bool,
) {
    let (yt, ys) = nice_ticks(a.y.0, a.y.1, 6);
    for v in &yt {
        let y = a.py(*v);
        c.line((a.left, y), (a.right, y), Rgb::GREY, 0.6);
        c.line((a.left - 5.0, y), (a.left, y), Rgb::BLACK, 1.0);
        let label = if y_percent {
            format!("{}", (v * 100.0).round())
        } else {
            tick_label(*v, ys)
        };
        c.text((a.left - 8.0, y + 4.5), &label, TICK_FONT, Anchor::End);
    }
    match x_labels {
        Some(labels) => {
            for (i, l) in labels.iter().enumerate() {
                let x = a.px(i as f64);
                c.line((x, a.bottom), (x, a.bottom + 5.0), Rgb::BLACK, 1.0);
                c.text((x, a.bottom + 20.0), l, TICK_FONT, Anchor::Middle);
            }
        }
        None => {
            let (xt, xs) = nice_ticks(a.x.0, a.x.1, 8);
            for v in &xt {
                let x = a.px(*v);
                c.line((x, a.top), (x, a.bottom), Rgb::GREY, 0.6);
                c.line((x, a.bottom), (x, a.bottom + 5.0), Rgb::BLACK, 1.0);
                c.text(
                    (x, a.bottom + 20.0),
                    &tick_label(*v, xs),
                    TICK_FONT,
                    Anchor::Middle,
                );
            }
        }
    }
    c.rect(
        (a.left, a.top, a.right - a.left, a.bottom - a.top),
        None,
        Some(Rgb::BLACK),
    );
    c.text(
        ((a.left + a.right) / 2.0, FIG_H - 18.0),
        xlabel,
        LABEL_FONT,
        Anchor::Middle,
    );
    c.vtext((28.0, (a.top + a.bottom) / 2.0), ylabel, LABEL_FONT);
    c.text(
        ((a.left + a.right) / 2.0, 30.0),
        title,
        TITLE_FONT,
        Anchor::Middle,
    );
}

/// How a legend entry is drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mark {
    Circle(Rgb),
    Cross(Rgb),
    Line(Rgb),
    Dashed(Rgb),
    Box(Rgb, f64),
}

/// A legend box in the top-right (or top-left) corner of the plot area.
pub(crate) fn legend(c: &mut Canvas, a: &Axes, entries: &[(Mark, String)], left: bool) {
    if entries.is_empty() {
        return;
    }
    let row = 20.0;
    let w = entries
        .iter()
        .map(|(_, t)| text_width(t, TICK_FONT))
        .fold(0.0, f64::max)
        + 44.0;
    let h = row * entries.len() as f64 + 8.0;
    let x0 = if left {
        a.left + 10.0
    } else {
        a.right - w - 10.0
    };
    let y0 = a.top + 10.0;
    c.rect(
        (x0, y0, w, h),
        Some((Rgb::WHITE, 0.9)),
        Some(Rgb::DARK_GREY),
    );
    for (i, (m, t)) in entries.iter().enumerate() {
        let y = y0 + 4.0 + row * (i as f64 + 0.5);
        let mx = x0 + 16.0;
        match *m {
            Mark::Circle(col) => c.circle((mx, y), 4.0, col, 1.5),
            Mark::Cross(col) => c.cross((mx, y), 4.0, col, 1.5),
            Mark::Line(col) => c.line((mx - 10.0, y), (mx + 10.0, y), col, 2.0),
            Mark::Dashed(col) => c.dashed((mx - 10.0, y), (mx + 10.0, y), col, 1.5),
            Mark::Box(col, alpha) => {
                c.rect((mx - 9.0, y - 6.0, 18.0, 12.0), Some((col, alpha)), None)
            }
        }
        c.text((x0 + 34.0, y + 4.5), t, TICK_FONT, Anchor::Start);
    }
}

/// Fig. 7a: predicted (red circles) and actual (blue crosses) passage positions, mm.
pub(crate) fn passage_scatter(
    title: &str,
    pred_mm: &[(f64, f64)],
    true_mm: &[(f64, f64)],
) -> Canvas {
    let all = pred_mm.iter().chain(true_mm);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // Room at the top for the legend.
    let span = (y1 - y0).max(1.0);
    let a = Axes::new(nice_range(x0, x1), nice_range(y0, y1 + 0.25 * span));
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(
        &mut c,
        &a,
        title,
        "horizontal position y (mm)",
        "vertical position z (mm)",
        None,
        false,
    );
    for &(x, y) in true_mm {
        c.cross(a.p(x, y), 3.5, Rgb::BLUE, 1.2);
    }
    for &(x, y) in pred_mm {
        c.circle(a.p(x, y), 4.0, Rgb::RED, 1.2);
    }
    let mut entries = Vec::new();
    if !pred_mm.is_empty() {
        entries.push((
            Mark::Circle(Rgb::RED),
            format!("predicted ({})", pred_mm.len()),
        ));
    }
    entries.push((
        Mark::Cross(Rgb::BLUE),
        format!("actual ({})", true_mm.len()),
    ));
    legend(&mut c, &a, &entries, false);
    c
}

/// Fig. 7b/7c: a histogram of errors (mm) with the ±12.5 mm band marked.
pub(crate) fn histogram(title: &str, xlabel: &str, values_mm: &[f64], band_mm: f64) -> Canvas {
    let n = values_mm.len();
    let (lo, hi) = values_mm
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    let (lo, hi) = (lo.min(-band_mm), hi.max(band_mm));
    let bins_wanted = ((n as f64).sqrt().round() as usize).clamp(8, 40);
    let (_, step) = nice_ticks(lo, hi, bins_wanted);
    let start = (lo / step).floor() * step;
    let nb = (((hi - start) / step).floor() as usize + 1).max(1);
    let mut counts = vec![0u64; nb];
    for v in values_mm {
        let b = (((v - start) / step).floor().max(0.0) as usize).min(nb - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let a = Axes::new(
        (start, start + nb as f64 * step),
        (0.0, (top * 1.25).ceil()),
    );
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(&mut c, &a, title, xlabel, "throws", None, false);
    for (b, &k) in counts.iter().enumerate() {
        if k == 0 {
            continue;
        }
        let x0 = a.px(start + b as f64 * step);
        let x1 = a.px(start + (b + 1) as f64 * step);
        let y = a.py(k as f64);
        c.rect(
            (x0, y, x1 - x0, a.bottom - y),
            Some((Rgb::BLUE, 0.75)),
            Some(Rgb::WHITE),
        );
    }
    for s in [-band_mm, band_mm] {
        c.dashed(a.p(s, a.y.0), a.p(s, a.y.1), Rgb::RED, 1.5);
    }
    legend(
        &mut c,
        &a,
        &[
            (Mark::Box(Rgb::BLUE, 0.75), format!("throws ({n})")),
            (Mark::Dashed(Rgb::RED), format!("+/-{band_mm} mm")),
        ],
        false,
    );
    c
}

/// One curve of rate against x with its confidence band.
#[derive(Clone, Debug)]
pub(crate) struct BandCurve {
    pub name: String,
    /// (x, rate, lo, hi)
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// Catch rate against gripper tolerance with the Wilson band; `marks` are vertical
/// dashed lines (x, label).
pub(crate) fn rate_curve(
    title: &str,
    xlabel: &str,
    curves: &[BandCurve],
    marks: &[(f64, String)],
) -> Canvas {
    let x_hi = curves
        .iter()
        .flat_map(|c| c.points.last().map(|p| p.0))
        .fold(1.0, f64::max);
    let a = Axes::new((0.0, x_hi), (0.0, 1.0));
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(&mut c, &a, title, xlabel, "catch rate (%)", None, true);
    let mut entries = Vec::new();
    for (i, curve) in curves.iter().enumerate() {
        let col = super::canvas::PALETTE[i % super::canvas::PALETTE.len()];
        let mut band: Vec<(f64, f64)> = curve.points.iter().map(|p| a.p(p.0, p.3)).collect();
        band.extend(curve.points.iter().rev().map(|p| a.p(p.0, p.2)));
        c.polygon(band, col, 0.2);
        let line: Vec<(f64, f64)> = curve.points.iter().map(|p| a.p(p.0, p.1)).collect();
        c.polyline(&line, col, 2.0);
        entries.push((Mark::Line(col), curve.name.clone()));
        entries.push((Mark::Box(col, 0.2), "95% CI (Wilson)".to_owned()));
    }
    for (x, label) in marks {
        c.dashed(a.p(*x, 0.0), a.p(*x, 1.0), Rgb::DARK_GREY, 1.2);
        entries.push((Mark::Dashed(Rgb::DARK_GREY), label.clone()));
    }
    // The curve rises to the right: keep the legend out of its way at the bottom right.
    let mut lower = a;
    lower.top = a.bottom - 20.0 * entries.len() as f64 - 28.0;
    legend(&mut c, &lower, &entries, false);
    c
}

/// One series of a grouped bar chart: per category (rate, lo, hi).
#[derive(Clone, Debug)]
pub(crate) struct BarSeries {
    pub name: String,
    pub values: Vec<(f64, f64, f64)>,
}

/// Grouped bars (0–100 %) with Wilson error bars.
pub(crate) fn grouped_bars(
    title: &str,
    xlabel: &str,
    categories: &[String],
    series: &[BarSeries],
) -> Canvas {
    let a = Axes::new((-0.6, categories.len() as f64 - 0.4), (0.0, 1.15));
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(
        &mut c,
        &a,
        title,
        xlabel,
        "rate (%)",
        Some(categories),
        true,
    );
    let ns = series.len().max(1) as f64;
    let group_w = 0.8;
    let bar_w = group_w / ns;
    let mut entries = Vec::new();
    for (s, ser) in series.iter().enumerate() {
        let col = super::canvas::PALETTE[s % super::canvas::PALETTE.len()];
        for (k, &(v, lo, hi)) in ser.values.iter().enumerate() {
            let xl = k as f64 - group_w / 2.0 + s as f64 * bar_w;
            let (x0, x1) = (a.px(xl + 0.05 * bar_w), a.px(xl + 0.95 * bar_w));
            let y = a.py(v);
            c.rect((x0, y, x1 - x0, a.bottom - y), Some((col, 0.85)), None);
            let xm = (x0 + x1) / 2.0;
            c.line((xm, a.py(lo)), (xm, a.py(hi)), Rgb::BLACK, 1.2);
            c.line((xm - 4.0, a.py(lo)), (xm + 4.0, a.py(lo)), Rgb::BLACK, 1.2);
            c.line((xm - 4.0, a.py(hi)), (xm + 4.0, a.py(hi)), Rgb::BLACK, 1.2);
        }
        entries.push((Mark::Box(col, 0.85), ser.name.clone()));
    }
    entries.push((Mark::Line(Rgb::BLACK), "95% CI (Wilson)".to_owned()));
    legend(&mut c, &a, &entries, false);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let (t, s) = nice_ticks(0.0, 60.0, 6);
        assert_eq!(s, 10.0);
        assert_eq!(t, vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(-0.0, 1.0), "0");
    }
}
