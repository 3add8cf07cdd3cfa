//! `catchbench fit`'s figures: each observation beside the fitted bench's prediction,
//! the fitted ones first and the held-out checks after them, marked; for a Nelder–Mead
//! fit also the evaluated points coloured by log-likelihood (each pair of parameters)
//! and the parameters' profiles.

use std::path::Path;

use super::canvas::{Canvas, PALETTE, Rgb};
use super::plot::{
    Axes, BarScale, BarSeries, FIG_H, FIG_W, Mark, frame, grouped_bars, grouped_bars_on, legend,
    nice_range,
};
use crate::StudyError;
use crate::fit::{CHI2_1_95, Comparison, FitResult, ParamRange, Role, Statistic};

/// The category label of an observation: its statistic (short enough to sit under its
/// bars; the names are in fit.json), marked "fit" or "check".
fn label(c: &Comparison) -> String {
    let role = match c.observation.role {
        Role::Fit => "fit",
        Role::Check => "check",
    };
    format!("{role}: {}", c.observation.statistic)
}

/// Fitted observations first, then the checks.
fn ordered(result: &FitResult, span: bool) -> Vec<&Comparison> {
    let is_span = |c: &Comparison| {
        matches!(
            Statistic::parse(&c.observation.statistic),
            Some(Statistic::Span { .. })
        )
    };
    let mut v: Vec<&Comparison> = result
        .observations
        .iter()
        .filter(|c| is_span(c) == span)
        .collect();
    v.sort_by_key(|c| c.observation.role == Role::Check);
    v
}

fn series(cs: &[&Comparison]) -> [BarSeries; 2] {
    [
        BarSeries {
            name: "measured".to_owned(),
            values: cs
                .iter()
                .map(|c| (c.observed, c.observed_ci95[0], c.observed_ci95[1]))
                .collect(),
        },
        BarSeries {
            name: "fitted bench".to_owned(),
            values: cs
                .iter()
                .map(|c| (c.predicted, c.predicted_ci95[0], c.predicted_ci95[1]))
                .collect(),
        },
    ]
}

/// Writes `fit-rates.svg/png` and, when there are spans, `fit-spans.svg/png` into `dir`.
pub fn write_fit_figures(result: &FitResult, dir: &Path) -> Result<(), StudyError> {
    let rates = ordered(result, false);
    if !rates.is_empty() {
        let cats: Vec<String> = rates.iter().map(|c| label(c)).collect();
        grouped_bars(
            "Observed rates against the fitted bench",
            "observation",
            &cats,
            &series(&rates),
        )
        .save(dir, "fit-rates")?;
    }
    let spans = ordered(result, true);
    if !spans.is_empty() {
        let cats: Vec<String> = spans.iter().map(|c| label(c)).collect();
        let top = spans
            .iter()
            .map(|c| c.observed.max(c.predicted_ci95[1]))
            .fold(0.0, f64::max)
            * 1.25;
        let scale = BarScale {
            label: "span of the passages (mm)",
            top: if top > 0.0 { top } else { 1.0 },
            percent: false,
            interval: "fitted: 95% of spans of n throws",
        };
        grouped_bars_on(
            "Observed passage spans against the fitted bench",
            "observation",
            &cats,
            &series(&spans),
            &scale,
        )
        .save(dir, "fit-spans")?;
    }
    if let Some(search) = &result.nelder_mead {
        let k = search.ranges.len();
        for i in 0..k {
            for j in i + 1..k {
                evaluated_points(result, &search.ranges, (i, j))
                    .save(dir, &format!("fit-surface-{}-{}", i + 1, j + 1))?;
            }
        }
        profiles(result, &search.ranges).save(dir, "fit-profiles")?;
    }
    Ok(())
}

/// Deviance classes of the evaluated points: upper bound, colour, label.
const DEVIANCE_CLASSES: [(f64, Rgb, &str); 5] = [
    (1.0, Rgb(49, 54, 149), "deviance < 1"),
    (CHI2_1_95, Rgb(69, 117, 180), "< 3.84 (95 %, one parameter)"),
    (9.0, Rgb(116, 173, 209), "< 9"),
    (16.0, Rgb(171, 217, 233), "< 16"),
    (f64::INFINITY, Rgb(200, 200, 200), ">= 16"),
];

/// The evaluated points of parameters `i` and `j` (the others projected away), each
/// coloured by its deviance from the best, the path between them in grey, the best
/// point crossed.
fn evaluated_points(result: &FitResult, ranges: &[ParamRange], (i, j): (usize, usize)) -> Canvas {
    let value =
        |e: &crate::fit::Evaluation, m: usize| e.values[m].1.parse::<f64>().unwrap_or(f64::NAN);
    let a = Axes::new(
        nice_range(ranges[i].lo, ranges[i].hi),
        nice_range(ranges[j].lo, ranges[j].hi),
    );
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(
        &mut c,
        &a,
        &format!("Evaluated points ({})", result.path.len()),
        &ranges[i].key,
        &ranges[j].key,
        None,
        false,
    );
    let at: Vec<(f64, f64)> = result
        .path
        .iter()
        .map(|e| a.p(value(e, i), value(e, j)))
        .collect();
    c.polyline(&at, Rgb::GREY, 0.8);
    let top = result.best.log_likelihood;
    let mut used = [false; DEVIANCE_CLASSES.len()];
    for (e, &p) in result.path.iter().zip(&at) {
        let d = 2.0 * (top - e.log_likelihood);
        let class = DEVIANCE_CLASSES
            .iter()
            .position(|(hi, _, _)| d < *hi)
            .unwrap_or(DEVIANCE_CLASSES.len() - 1);
        used[class] = true;
        let col = DEVIANCE_CLASSES[class].1;
        c.rect(
            (p.0 - 4.0, p.1 - 4.0, 8.0, 8.0),
            Some((col, 1.0)),
            Some(Rgb::DARK_GREY),
        );
        c.data_at(p, p, 5.0);
    }
    let b = a.p(value_of(result, i), value_of(result, j));
    c.cross(b, 7.0, Rgb::RED, 2.0);
    c.data_at(b, b, 8.0);
    let mut entries: Vec<(Mark, String)> = DEVIANCE_CLASSES
        .iter()
        .zip(used)
        .filter(|(_, u)| *u)
        .map(|((_, col, label), _)| (Mark::Box(*col, 1.0), (*label).to_owned()))
        .collect();
    entries.push((Mark::Cross(Rgb::RED), "fitted (best evaluated)".to_owned()));
    legend(&mut c, &a, &entries);
    c
}

/// The fitted value of parameter `m` as a number.
fn value_of(result: &FitResult, m: usize) -> f64 {
    result.best.values[m].1.parse().unwrap_or(f64::NAN)
}

/// Each parameter's profile deviance (of the response surface) against its place in the
/// range searched, with the 95 % line.
fn profiles(result: &FitResult, ranges: &[ParamRange]) -> Canvas {
    let top = result
        .params
        .iter()
        .flat_map(|p| p.profile.iter().map(|(_, d)| *d))
        .fold(2.0 * CHI2_1_95, f64::max)
        .min(8.0 * CHI2_1_95);
    let a = Axes::new((0.0, 1.0), nice_range(0.0, top));
    let mut c = Canvas::new(FIG_W, FIG_H);
    frame(
        &mut c,
        &a,
        "Profile deviance of the response surface",
        "place in the range searched (0 = LO, 1 = HI)",
        "deviance 2 (max - profile)",
        None,
        false,
    );
    let mut entries = Vec::new();
    for (m, (p, r)) in result.params.iter().zip(ranges).enumerate() {
        let col = PALETTE[m % PALETTE.len()];
        let line: Vec<(f64, f64)> = p
            .profile
            .iter()
            .filter_map(|(v, d)| Some((r.unit(v.parse().ok()?), d.min(a.y.1))))
            .map(|(u, d)| a.p(u, d))
            .collect();
        c.polyline(&line, col, 2.0);
        for w in line.windows(2) {
            c.data_at(w[0], w[1], 1.0);
        }
        entries.push((Mark::Line(col), p.key.clone()));
    }
    let (l, rgt) = (a.p(0.0, CHI2_1_95), a.p(1.0, CHI2_1_95));
    c.dashed(l, rgt, Rgb::DARK_GREY, 1.2);
    c.data_at(l, rgt, 1.0);
    entries.push((
        Mark::Dashed(Rgb::DARK_GREY),
        "3.84: the 95 % interval".to_owned(),
    ));
    legend(&mut c, &a, &entries);
    c
}
