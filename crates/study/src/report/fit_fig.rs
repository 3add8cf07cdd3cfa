//! `catchbench fit`'s figures: each observation beside the fitted bench's prediction,
//! the fitted ones first and the held-out checks after them, marked.

use std::path::Path;

use super::plot::{BarScale, BarSeries, grouped_bars, grouped_bars_on};
use crate::StudyError;
use crate::fit::{Comparison, FitResult, Role, Statistic};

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
    Ok(())
}
