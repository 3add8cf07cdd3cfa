//! Report figures on a [`Canvas`]: axes with ticks and titles, scatter, histogram, a
//! curve with a band, and grouped bars with error bars, each with a legend.

use super::canvas::{Anchor, BoxF, Canvas, Rgb, overlaps, text_width};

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
    // Placed relative to the plot area, so that a figure may hold several panels.
    c.text(
        ((a.left + a.right) / 2.0, a.bottom + MARGIN_B - 18.0),
        xlabel,
        LABEL_FONT,
        Anchor::Middle,
    );
    c.vtext(
        (a.left - MARGIN_L + 28.0, (a.top + a.bottom) / 2.0),
        ylabel,
        LABEL_FONT,
    );
    c.text(
        ((a.left + a.right) / 2.0, a.top - MARGIN_T + 30.0),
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

/// Height of one legend row, canvas units.
const LEGEND_ROW: f64 = 20.0;
/// Gap kept between the legend and the data or the frame, canvas units.
const LEGEND_GAP: f64 = 6.0;
/// Step of the search for a free place, canvas units.
const LEGEND_STEP: f64 = 8.0;

fn entry_width(text: &str) -> f64 {
    text_width(text, TICK_FONT) + 44.0
}

/// The legend's size with its entries in `cols` columns (filled row by row), each as
/// wide as the widest entry.
fn legend_size(entries: &[(Mark, String)], cols: usize) -> (f64, f64) {
    let cols = cols.clamp(1, entries.len().max(1));
    let col_w = entries
        .iter()
        .map(|(_, t)| entry_width(t))
        .fold(0.0, f64::max);
    let rows = entries.len().div_ceil(cols);
    (col_w * cols as f64, LEGEND_ROW * rows as f64 + 8.0)
}

/// Where a `w` × `h` legend can sit inside the plot area without covering any of
/// `data`: the four corners first, then along the top and bottom edges, then anywhere
/// on a grid, in that order; `None` if nowhere.
fn free_place(a: &Axes, data: &[BoxF], w: f64, h: f64) -> Option<(f64, f64)> {
    let (x_lo, x_hi) = (a.left + LEGEND_GAP, a.right - LEGEND_GAP - w);
    let (y_lo, y_hi) = (a.top + LEGEND_GAP, a.bottom - LEGEND_GAP - h);
    if x_hi < x_lo || y_hi < y_lo {
        return None;
    }
    let steps = |lo: f64, hi: f64| -> Vec<f64> {
        let n = ((hi - lo) / LEGEND_STEP).floor() as usize;
        (0..=n)
            .map(|k| hi - k as f64 * LEGEND_STEP)
            .chain(std::iter::once(lo))
            .collect()
    };
    let mut candidates = vec![(x_hi, y_lo), (x_lo, y_lo), (x_hi, y_hi), (x_lo, y_hi)];
    for x in steps(x_lo, x_hi) {
        candidates.push((x, y_lo));
        candidates.push((x, y_hi));
    }
    for y in steps(y_lo, y_hi) {
        for x in steps(x_lo, x_hi) {
            candidates.push((x, y));
        }
    }
    let g = LEGEND_GAP;
    candidates.into_iter().find(|&(x, y)| {
        let b = (x - g, y - g, x + w + g, y + h + g);
        !data.iter().any(|d| overlaps(b, *d))
    })
}

/// Draws the legend where it covers no data (the canvas's `data_boxes`): inside the plot
/// area if there is room (a column of entries, else one row), otherwise below the
/// figure in as many columns as fit its width, the figure growing to hold it.
pub(crate) fn legend(c: &mut Canvas, a: &Axes, entries: &[(Mark, String)]) {
    if entries.is_empty() {
        return;
    }
    let inside = [1, entries.len()].into_iter().find_map(|cols| {
        let (w, h) = legend_size(entries, cols);
        free_place(a, &c.data_boxes, w, h).map(|at| (at, cols))
    });
    let (at, cols) = inside.unwrap_or_else(|| {
        let cols = (1..=entries.len())
            .rev()
            .find(|&k| legend_size(entries, k).0 <= c.w - 8.0)
            .unwrap_or(1);
        let (w, h) = legend_size(entries, cols);
        let at = (((c.w - w) / 2.0).max(4.0), c.h);
        c.h += h + 8.0;
        (at, cols)
    });
    draw_legend(c, at, entries, cols);
}

fn draw_legend(c: &mut Canvas, (x0, y0): (f64, f64), entries: &[(Mark, String)], cols: usize) {
    let (w, h) = legend_size(entries, cols);
    let cols = cols.clamp(1, entries.len());
    let col_w = w / cols as f64;
    c.rect(
        (x0, y0, w, h),
        Some((Rgb::WHITE, 0.9)),
        Some(Rgb::DARK_GREY),
    );
    c.legend_boxes.push((x0, y0, x0 + w, y0 + h));
    for (i, (m, t)) in entries.iter().enumerate() {
        let ex = x0 + col_w * (i % cols) as f64;
        let y = y0 + 4.0 + LEGEND_ROW * ((i / cols) as f64 + 0.5);
        let mx = ex + 16.0;
        match *m {
            Mark::Circle(col) => c.circle((mx, y), 4.0, col, 1.5),
            Mark::Cross(col) => c.cross((mx, y), 4.0, col, 1.5),
            Mark::Line(col) => c.line((mx - 10.0, y), (mx + 10.0, y), col, 2.0),
            Mark::Dashed(col) => c.dashed((mx - 10.0, y), (mx + 10.0, y), col, 1.5),
            Mark::Box(col, alpha) => {
                c.rect((mx - 9.0, y - 6.0, 18.0, 12.0), Some((col, alpha)), None)
            }
        }
        c.text((ex + 34.0, y + 4.5), t, TICK_FONT, Anchor::Start);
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
    // Room at the top for the legend (which goes wherever it covers no point).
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
        let p = a.p(x, y);
        c.cross(p, 3.5, Rgb::BLUE, 1.2);
        c.data_at(p, p, 4.5);
    }
    for &(x, y) in pred_mm {
        let p = a.p(x, y);
        c.circle(p, 4.0, Rgb::RED, 1.2);
        c.data_at(p, p, 5.0);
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
    legend(&mut c, &a, &entries);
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
        c.data_at((x0, y), (x1, a.bottom), 0.5);
    }
    for s in [-band_mm, band_mm] {
        let (p, q) = (a.p(s, a.y.0), a.p(s, a.y.1));
        c.dashed(p, q, Rgb::RED, 1.5);
        c.data_at(p, q, 1.0);
    }
    legend(
        &mut c,
        &a,
        &[
            (Mark::Box(Rgb::BLUE, 0.75), format!("throws ({n})")),
            (Mark::Dashed(Rgb::RED), format!("+/-{band_mm} mm")),
        ],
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
    band_curves(title, xlabel, (0.0, x_hi), curves, marks)
}

/// Catch rate against a swept value (its range from the points, with a margin of a
/// tenth each side), one curve per series with its Wilson band.
pub(crate) fn sweep_curves(
    title: &str,
    xlabel: &str,
    curves: &[BandCurve],
    marks: &[(f64, String)],
) -> Canvas {
    let xs = curves.iter().flat_map(|c| c.points.iter().map(|p| p.0));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let margin = 0.1 * (hi - lo);
    band_curves(title, xlabel, (lo - margin, hi + margin), curves, marks)
}

fn band_curves(
    title: &str,
    xlabel: &str,
    x_range: (f64, f64),
    curves: &[BandCurve],
    marks: &[(f64, String)],
) -> Canvas {
    let a = Axes::new(x_range, (0.0, 1.0));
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
        // The band between neighbouring points, which holds the curve too.
        for w in curve.points.windows(2) {
            let lo = w[0].2.min(w[1].2).min(w[0].1.min(w[1].1));
            let hi = w[0].3.max(w[1].3).max(w[0].1.max(w[1].1));
            c.data_at(a.p(w[0].0, lo), a.p(w[1].0, hi), 1.0);
        }
        entries.push((Mark::Line(col), curve.name.clone()));
        entries.push((Mark::Box(col, 0.2), "95% CI (Wilson)".to_owned()));
    }
    for (x, label) in marks {
        let (p, q) = (a.p(*x, 0.0), a.p(*x, 1.0));
        c.dashed(p, q, Rgb::DARK_GREY, 1.2);
        c.data_at(p, q, 1.0);
        entries.push((Mark::Dashed(Rgb::DARK_GREY), label.clone()));
    }
    legend(&mut c, &a, &entries);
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
    let scale = BarScale {
        label: "rate (%)",
        top: 1.15,
        percent: true,
        interval: "95% CI (Wilson)",
    };
    grouped_bars_on(title, xlabel, categories, series, &scale)
}

/// The value axis of a bar chart.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BarScale<'a> {
    pub label: &'a str,
    /// The axis' top (its bottom is 0).
    pub top: f64,
    /// Values are rates, labelled in %.
    pub percent: bool,
    /// What the error bars are, for the legend.
    pub interval: &'a str,
}

/// Grouped bars from 0 on `scale`, with error bars.
pub(crate) fn grouped_bars_on(
    title: &str,
    xlabel: &str,
    categories: &[String],
    series: &[BarSeries],
    scale: &BarScale<'_>,
) -> Canvas {
    let a = Axes::new((-0.6, categories.len() as f64 - 0.4), (0.0, scale.top));
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(
        &mut c,
        &a,
        title,
        xlabel,
        scale.label,
        Some(categories),
        scale.percent,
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
            c.data_at((x0, y), (x1, a.bottom), 0.0);
            let xm = (x0 + x1) / 2.0;
            c.data_at((xm - 4.0, a.py(lo)), (xm + 4.0, a.py(hi)), 0.6);
            c.line((xm, a.py(lo)), (xm, a.py(hi)), Rgb::BLACK, 1.2);
            c.line((xm - 4.0, a.py(lo)), (xm + 4.0, a.py(lo)), Rgb::BLACK, 1.2);
            c.line((xm - 4.0, a.py(hi)), (xm + 4.0, a.py(hi)), Rgb::BLACK, 1.2);
        }
        entries.push((Mark::Box(col, 0.85), ser.name.clone()));
    }
    entries.push((Mark::Line(Rgb::BLACK), scale.interval.to_owned()));
    legend(&mut c, &a, &entries);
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

    /// The legend lies on the canvas and covers none of the data the figure drew (and
    /// the figure did register its data, so that this check can fail).
    fn assert_legend_clear(c: &Canvas, what: &str) {
        assert_eq!(c.legend_boxes.len(), 1, "{what}");
        let l = c.legend_boxes[0];
        assert!(!c.data_boxes.is_empty(), "{what}: no data registered");
        for d in &c.data_boxes {
            assert!(!overlaps(l, *d), "{what}: legend {l:?} covers data {d:?}");
        }
        assert!(
            l.0 >= 0.0 && l.1 >= 0.0 && l.2 <= c.w && l.3 <= c.h,
            "{what}: {l:?}"
        );
    }

    /// The README's 1,000-throw study: (caught, y within, z within, both within, over
    /// 20 mm) per estimator with their Wilson intervals. The old legend, in the top right
    /// corner, covered ekf's bar of "both within" (96.7 %).
    #[test]
    fn estimators_legend_hides_no_bar() {
        let cats: Vec<String> = super::super::ESTIMATOR_CATEGORIES
            .iter()
            .map(|s| (*s).to_owned())
            .collect();
        let bar = |name: &str, v: [(f64, f64, f64); 5]| BarSeries {
            name: name.to_owned(),
            values: v.to_vec(),
        };
        let series = [
            bar(
                "paper",
                [
                    (0.676, 0.646, 0.704),
                    (0.904, 0.884, 0.921),
                    (0.917, 0.898, 0.933),
                    (0.826, 0.798, 0.85),
                    (0.013, 0.008, 0.022),
                ],
            ),
            bar(
                "lsq",
                [
                    (0.729, 0.7, 0.756),
                    (0.912, 0.893, 0.928),
                    (0.945, 0.929, 0.958),
                    (0.911, 0.89, 0.929),
                    (0.017, 0.011, 0.027),
                ],
            ),
            bar(
                "ekf",
                [
                    (0.786, 0.759, 0.81),
                    (0.985, 0.975, 0.991),
                    (0.974, 0.962, 0.982),
                    (0.967, 0.953, 0.977),
                    (0.0, 0.0, 0.004),
                ],
            ),
        ];
        let c = grouped_bars("Estimators side by side", "share", &cats, &series);
        assert_legend_clear(&c, "estimators");
        // Where the legend used to be drawn: it covers data, so the check above can fail.
        let a = Axes::new((-0.6, 4.6), (0.0, 1.15));
        let (w, _) = legend_size(&[(Mark::Line(Rgb::BLACK), "95% CI (Wilson)".to_owned())], 1);
        let old = (
            a.right - w - 10.0,
            a.top + 10.0,
            a.right - 10.0,
            a.top + 98.0,
        );
        assert!(c.data_boxes.iter().any(|d| overlaps(old, *d)));
    }

    #[test]
    fn scatter_histogram_and_curve_legends_hide_no_data() {
        // Bars to the top everywhere and a legend too wide for one row: no room inside,
        // so the legend goes below the figure, which grows.
        let cats: Vec<String> = (0..5).map(|k| format!("c{k}")).collect();
        let series: Vec<BarSeries> = (0..6)
            .map(|k| BarSeries {
                name: format!("a long estimator name {k}"),
                values: vec![(1.0, 0.97, 1.0); 5],
            })
            .collect();
        let c = grouped_bars("full", "share", &cats, &series);
        assert_legend_clear(&c, "full bars");
        assert!(c.h > FIG_H, "the legend went below the figure");
        // An ordinary cloud: the legend stays inside.
        let cloud: Vec<(f64, f64)> = (0..200)
            .map(|k| {
                let t = f64::from(k) * 0.7;
                (20.0 * t.cos() * (t * 0.1).sin(), 15.0 * t.sin())
            })
            .collect();
        let c = passage_scatter("cloud", &cloud, &cloud);
        assert_legend_clear(&c, "cloud scatter");
        assert_eq!(c.h, FIG_H);

        let errors: Vec<f64> = (0..500)
            .map(|k| 8.0 * (f64::from(k) * 0.37).sin())
            .collect();
        assert_legend_clear(&histogram("h", "mm", &errors, 12.5), "histogram");

        let points: Vec<(f64, f64, f64, f64)> = (0..=120)
            .map(|i| {
                let x = f64::from(i) * 0.5;
                let r = (x / 30.0).min(1.0);
                (x, r, (r - 0.05).max(0.0), (r + 0.05).min(1.0))
            })
            .collect();
        let c = rate_curve(
            "t",
            "mm",
            &[BandCurve {
                name: "catch rate".to_owned(),
                points,
            }],
            &[(28.5, "95% catches at 28.5 mm".to_owned())],
        );
        assert_legend_clear(&c, "tolerance curve");
    }
}
