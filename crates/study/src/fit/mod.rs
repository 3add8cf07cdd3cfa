//! `catchbench fit`: scene parameters inferred from what was measured on a real set-up.
//!
//! The observations are counts ("28 of 45 within 12.5 mm vertically") and spans of
//! passages. The bench simulates parameter points, every point on the same throws
//! (common random numbers: throw i has the same seed at every point, so a difference
//! between points is the parameters', not the draws'): one study over a grid of values
//! ([`fit`]), or one study per point of a Nelder–Mead search ([`nelder_mead`]). Each
//! point's simulated rates give the likelihood of the observed counts marked
//! `use = "fit"` (beta-binomial: the binomial with the simulated rate's own Monte Carlo
//! error, [`likelihood`]); the fit is the point of highest likelihood, and each
//! parameter's 95 % interval is where its profile likelihood (the best over the other
//! parameters: on the grid, or of a quadratic response surface) lies within
//! χ²₁(0.95)/2 = 1.92 of the maximum (the likelihood-ratio interval). The observations
//! marked `use = "check"` are set against the fitted point's prediction, not fitted.

mod likelihood;
pub mod search;
mod simplex;
mod surface;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::require::Metric;
use crate::stats::{GroupSummary, Grouper, Z_95, quantile_sorted, wilson_interval};
use crate::{StudyError, Sweep};
use likelihood::{Predictive, rate_log_likelihood};
pub use search::{
    EVALS_DIR, Evaluation, ParamRange, SearchSpec, SearchSummary, SurfaceSummary, default_budget,
    min_budget, nelder_mead,
};

/// χ²₁'s 95 % quantile: a profile deviance below it is inside the 95 % interval.
pub const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// Random subsamples drawn for a span's distribution.
const SPAN_SUBSAMPLES: usize = 2000;

/// `OBS.toml`: what was measured on the real set-up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observed {
    /// The observations, in the file's order.
    pub observation: Vec<Observation>,
}

/// One measured statistic, with its count.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation {
    /// A name for the report.
    pub name: String,
    /// A rate that `study --require` names (`within_y`, `within_z`, `within_both`,
    /// `over_20mm`, `catch_rate`, `catch_rate_in_reach`), or `span_y` / `span_z`: the
    /// spread (largest minus smallest) of the true passages over `n` throws.
    pub statistic: String,
    /// The estimator a rate is of.
    #[serde(default = "default_estimator")]
    pub estimator: String,
    /// How many of the `n` throws had it (a rate).
    #[serde(default)]
    pub k: Option<u64>,
    /// At most this many of the `n` had it ("fewer than 10 %": a rate known as a bound).
    #[serde(default)]
    pub k_max: Option<u64>,
    /// Throws measured.
    pub n: u64,
    /// The measured span, mm (a span).
    #[serde(default)]
    pub span_mm: Option<f64>,
    /// Fitted to, or only checked against.
    #[serde(rename = "use")]
    pub role: Role,
}

fn default_estimator() -> String {
    "paper".to_owned()
}

/// What an observation is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Its likelihood is maximised.
    Fit,
    /// Held out: set against the fitted bench's prediction.
    Check,
}

/// What an observation measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    /// A rate of the summary.
    Rate(Metric),
    /// The span of the true passages, horizontal (`false`) or vertical (`true`).
    Span {
        /// Vertical.
        vertical: bool,
    },
}

impl Statistic {
    /// The statistic a name gives, if any.
    pub fn parse(name: &str) -> Option<Statistic> {
        match name {
            "span_y" => Some(Statistic::Span { vertical: false }),
            "span_z" => Some(Statistic::Span { vertical: true }),
            _ => Metric::ALL
                .iter()
                .find(|(_, n)| *n == name)
                .map(|(m, _)| Statistic::Rate(*m)),
        }
    }

    /// Every name an observation may give.
    pub fn names() -> Vec<&'static str> {
        let mut names: Vec<&str> = Metric::ALL.iter().map(|(_, n)| *n).collect();
        names.extend(["span_y", "span_z"]);
        names
    }
}

/// The problems of `OBS.toml` as `(dotted field, message)`, for the strict loader.
pub fn check_observed(o: &Observed) -> Vec<(String, String)> {
    let mut problems = Vec::new();
    if o.observation.is_empty() {
        problems.push((
            "observation".to_owned(),
            "there is no [[observation]]".to_owned(),
        ));
    }
    if !o.observation.iter().any(|x| x.role == Role::Fit) {
        problems.push((
            "observation".to_owned(),
            "no observation has use = \"fit\": there is nothing to fit".to_owned(),
        ));
    }
    for (i, x) in o.observation.iter().enumerate() {
        let mut bad = |field: &str, message: String| {
            problems.push((format!("observation.{i}.{field}"), message));
        };
        let Some(statistic) = Statistic::parse(&x.statistic) else {
            bad(
                "statistic",
                format!(
                    "unknown statistic `{}` (known: {})",
                    x.statistic,
                    Statistic::names().join(", ")
                ),
            );
            continue;
        };
        if x.n == 0 {
            bad("n", "must be at least 1 throw".to_owned());
        }
        match statistic {
            Statistic::Rate(_) => match (x.k, x.k_max) {
                (Some(k), None) if k > x.n => {
                    bad("k", format!("{k} is more than the {} throws (n)", x.n));
                }
                (None, Some(k)) if k > x.n => {
                    bad("k_max", format!("{k} is more than the {} throws (n)", x.n));
                }
                (Some(_), None) | (None, Some(_)) => {}
                _ => bad(
                    "k",
                    "a rate needs either k (the count) or k_max (a bound on it)".to_owned(),
                ),
            },
            Statistic::Span { .. } => {
                if !x.span_mm.is_some_and(|s| s.is_finite() && s > 0.0) {
                    bad("span_mm", "a span needs span_mm > 0 (mm)".to_owned());
                }
                if x.n < 2 {
                    bad("n", "a span needs at least 2 throws".to_owned());
                }
                if x.role == Role::Fit {
                    bad(
                        "use",
                        "a span can only be a check: it has no count to give a binomial \
                         likelihood (fit the rates, check the spans)"
                            .to_owned(),
                    );
                }
            }
        }
    }
    problems
}

/// The grid point of the fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// The sweep point's index.
    pub sweep_point: u32,
    /// Each parameter's value (TOML literal), in `--params` order.
    pub values: Vec<(String, String)>,
    /// Log-likelihood of the `fit` observations.
    pub log_likelihood: f64,
}

/// One parameter's fitted value and its 95 % profile interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedParam {
    /// The dotted scene field.
    pub key: String,
    /// The fitted value (TOML literal).
    pub value: String,
    /// The 95 % likelihood-ratio interval, interpolated between grid values (or of the
    /// response surface); `None` for values that are not numbers.
    pub ci95: Option<[f64; 2]>,
    /// Whether the interval runs into the end of the range searched (it may be wider).
    pub ci95_at_edge: [bool; 2],
    /// The profile's deviance at each grid value (or at 101 values across the range, of
    /// the response surface): `(value, 2 (max − profile))`.
    pub profile: Vec<(String, f64)>,
}

/// One observation against the fitted bench.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The observation.
    pub observation: Observation,
    /// Observed rate (`k / n`, or `k_max / n` as a bound) or span, mm.
    pub observed: f64,
    /// Its 95 % interval: Wilson for a rate (for `k_max`, [0, its upper bound]).
    pub observed_ci95: [f64; 2],
    /// The fitted bench's rate (its simulated throws) or the median span of `n` throws.
    pub predicted: f64,
    /// Its 95 % interval: Wilson over the simulated throws for a rate; the 2.5th and
    /// 97.5th percentiles of the span of `n` throws drawn from the simulated ones.
    pub predicted_ci95: [f64; 2],
    /// Throws simulated at the fitted point.
    pub simulated: u64,
    /// How likely a set-up like the fitted bench gives the observation or one farther
    /// off: the two-sided p-value of `k` under the predictive (beta-binomial:
    /// [`likelihood`]; one-sided for `k_max`), or the two-sided tail of the span among
    /// the subsampled spans.
    pub p_value: f64,
    /// `p_value >= 0.05`.
    pub consistent: bool,
}

/// How the parameter points are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Search {
    /// One study over the cartesian product of the parameters' values.
    Grid,
    /// Nelder–Mead in the parameters' box, one study per point ([`search`]).
    NelderMead,
}

/// What `fit.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// The method, in words.
    pub method: String,
    /// How the points were chosen.
    pub search: Search,
    /// Parameter points simulated (grid points, or evaluations).
    pub evaluations: u64,
    /// Throws simulated at each point.
    pub throws_per_point: u64,
    /// Throws simulated in all: `evaluations × throws_per_point`.
    pub throws: u64,
    /// Wall time of the `catchbench fit` run that wrote this, s (a resumed run counts
    /// only its own).
    pub wall_s: f64,
    /// The point of highest likelihood: a grid point, or an evaluation (its number in
    /// `sweep_point`).
    pub best: GridPoint,
    /// Every grid point, in sweep order (grid only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grid: Vec<GridPoint>,
    /// Every evaluation, in the order run (Nelder–Mead only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<Evaluation>,
    /// How the search went (Nelder–Mead only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nelder_mead: Option<SearchSummary>,
    /// The response surface the intervals come from (Nelder–Mead only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceSummary>,
    /// Each parameter.
    pub params: Vec<FittedParam>,
    /// Each observation against the fitted point, in the file's order.
    pub observations: Vec<Comparison>,
}

/// A study's rows, grouped for the fit.
struct GridData {
    groups: Vec<GroupSummary>,
    /// True passages (y, z) in m, per sweep point, in throw order.
    passages: BTreeMap<u32, Vec<(f64, f64)>>,
}

fn read_grid(study: &Path) -> Result<GridData, StudyError> {
    let mut reader = ThrowsReader::open(&study.join(THROWS_FILE))?;
    let mut grouper = Grouper::default();
    let mut passages: BTreeMap<u32, Vec<(f64, f64)>> = BTreeMap::new();
    let mut first: Option<String> = None;
    while let Some(line) = reader.next_line()? {
        let r = &line.row;
        grouper.add(r);
        // The passage is the throw's, the same for every estimator: take the first's.
        let first = first.get_or_insert_with(|| r.estimator.clone());
        if *first == r.estimator
            && let (Some(y), Some(z)) = (r.pass_y_m, r.pass_z_m)
        {
            passages.entry(r.sweep_point).or_default().push((y, z));
        }
    }
    Ok(GridData {
        groups: grouper
            .into_groups()
            .into_iter()
            .map(|g| g.finish())
            .collect(),
        passages,
    })
}

impl GridData {
    fn group(&self, point: u32, estimator: &str) -> Option<&GroupSummary> {
        self.groups
            .iter()
            .find(|g| g.sweep_point == point && g.estimator == estimator)
    }

    /// The simulated count and throws of a rate observation at a point.
    fn simulated(&self, point: u32, o: &Observation) -> Result<(u64, u64), StudyError> {
        let missing = || StudyError::BadFit {
            message: format!(
                "observation `{}`: the study has no throws of estimator `{}` at sweep point {point}",
                o.name, o.estimator
            ),
        };
        let g = self.group(point, &o.estimator).ok_or_else(missing)?;
        let Some(Statistic::Rate(m)) = Statistic::parse(&o.statistic) else {
            return Err(missing());
        };
        let rate = m.rate(g).ok_or_else(missing)?;
        let n = match m {
            Metric::CatchRateInReach => g.in_reach,
            _ => g.throws,
        };
        Ok((rate.count, n))
    }
}

/// Fits the parameters of `sweeps` (the grid) to `observed` on the study in `study`.
pub fn fit(study: &Path, observed: &Observed, sweeps: &[Sweep]) -> Result<FitResult, StudyError> {
    // Observations that did not come through the strict loader are checked here, so
    // that no count above its n reaches the binomial.
    if let Some((field, message)) = check_observed(observed).into_iter().next() {
        return Err(StudyError::BadFit {
            message: format!("{field}: {message}"),
        });
    }
    let data = read_grid(study)?;
    let points = crate::sweep_points(sweeps)?;
    let fitted: Vec<&Observation> = observed
        .observation
        .iter()
        .filter(|o| o.role == Role::Fit)
        .collect();
    refuse_unmoved(&data, &points, &fitted)?;
    let mut grid = Vec::with_capacity(points.len());
    for p in &points {
        let mut ll = 0.0;
        for o in &fitted {
            let (count, n) = data.simulated(p.index, o)?;
            ll += rate_log_likelihood(o, count, n);
        }
        grid.push(GridPoint {
            sweep_point: p.index,
            values: p.overrides.clone(),
            log_likelihood: ll,
        });
    }
    let best = grid
        .iter()
        .fold(None::<&GridPoint>, |b, g| match b {
            Some(b) if b.log_likelihood >= g.log_likelihood => Some(b),
            _ => Some(g),
        })
        .cloned()
        .ok_or_else(|| StudyError::BadFit {
            message: "the grid has no point".to_owned(),
        })?;
    let params = sweeps
        .iter()
        .enumerate()
        .map(|(j, s)| profile(s, j, &grid, &best))
        .collect();
    let observations = observed
        .observation
        .iter()
        .map(|o| compare(&data, best.sweep_point, o))
        .collect::<Result<_, _>>()?;
    let throws_per_point = data.groups.iter().map(|g| g.throws).max().unwrap_or(0);
    Ok(FitResult {
        method: "beta-binomial predictive likelihood of the observed counts (the simulated \
                 rates' Monte Carlo error included), maximised on the grid, common random \
                 numbers across grid points; 95 % profile likelihood-ratio intervals \
                 (deviance ≤ 3.84), interpolated between grid values"
            .to_owned(),
        search: Search::Grid,
        evaluations: grid.len() as u64,
        throws_per_point,
        throws: grid.len() as u64 * throws_per_point,
        wall_s: 0.0,
        best,
        grid,
        path: Vec::new(),
        nelder_mead: None,
        surface: None,
        params,
        observations,
    })
}

/// A fit observation whose simulated count is the same at every grid point cannot be
/// moved by the parameters: the fit would be arbitrary, so it is refused.
fn refuse_unmoved(
    data: &GridData,
    points: &[crate::SweepPoint],
    fitted: &[&Observation],
) -> Result<(), StudyError> {
    if points.len() < 2 {
        return Err(StudyError::BadFit {
            message: "the grid has one point: give a parameter at least two values".to_owned(),
        });
    }
    for o in fitted {
        let counts = points
            .iter()
            .map(|p| data.simulated(p.index, o))
            .collect::<Result<Vec<_>, _>>()?;
        if counts.windows(2).all(|w| w[0] == w[1]) {
            return Err(StudyError::BadFit {
                message: format!(
                    "the parameters cannot move observation `{}`: {} of {} at every grid point",
                    o.name, counts[0].0, counts[0].1
                ),
            });
        }
    }
    Ok(())
}

/// Parameter `j`'s profile: at each of its values, the best log-likelihood over the
/// other parameters; the interval where the deviance stays under [`CHI2_1_95`].
fn profile(s: &Sweep, j: usize, grid: &[GridPoint], best: &GridPoint) -> FittedParam {
    let profile: Vec<(String, f64)> = s
        .values
        .iter()
        .map(|v| {
            let ll = grid
                .iter()
                .filter(|g| g.values.get(j).is_some_and(|(_, gv)| gv == v))
                .map(|g| g.log_likelihood)
                .fold(f64::NEG_INFINITY, f64::max);
            (v.clone(), 2.0 * (best.log_likelihood - ll))
        })
        .collect();
    let numeric: Option<Vec<(f64, f64)>> = profile
        .iter()
        .map(|(v, d)| v.parse::<f64>().ok().map(|x| (x, *d)))
        .collect();
    let (ci95, at_edge) = match numeric {
        Some(curve) => {
            let (lo, hi, edge) = deviance_interval(&curve);
            (Some([lo, hi]), edge)
        }
        None => (None, [false, false]),
    };
    FittedParam {
        key: s.key.clone(),
        value: best
            .values
            .get(j)
            .map(|(_, v)| v.clone())
            .unwrap_or_default(),
        ci95,
        ci95_at_edge: at_edge,
        profile,
    }
}

/// Where a deviance curve (value, deviance), in grid order, stays under [`CHI2_1_95`]
/// around its minimum, with the crossings interpolated linearly; and whether each end
/// is the grid's (the interval may be wider).
fn deviance_interval(curve: &[(f64, f64)]) -> (f64, f64, [bool; 2]) {
    let Some(i_min) = (0..curve.len()).min_by(|&a, &b| curve[a].1.total_cmp(&curve[b].1)) else {
        return (f64::NAN, f64::NAN, [true, true]);
    };
    let cross = |inside: (f64, f64), outside: (f64, f64)| {
        let t = (CHI2_1_95 - inside.1) / (outside.1 - inside.1);
        inside.0 + t * (outside.0 - inside.0)
    };
    let mut lo = (curve[i_min].0, true);
    for i in (0..i_min).rev() {
        if curve[i].1 > CHI2_1_95 {
            lo = (cross(curve[i + 1], curve[i]), false);
            break;
        }
        lo = (curve[i].0, true);
    }
    let mut hi = (curve[i_min].0, true);
    for i in i_min + 1..curve.len() {
        if curve[i].1 > CHI2_1_95 {
            hi = (cross(curve[i - 1], curve[i]), false);
            break;
        }
        hi = (curve[i].0, true);
    }
    let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
    (a.0, b.0, [a.1, b.1])
}

/// One observation against the fitted point.
fn compare(data: &GridData, point: u32, o: &Observation) -> Result<Comparison, StudyError> {
    match Statistic::parse(&o.statistic) {
        Some(Statistic::Span { vertical }) => {
            let passages = data.passages.get(&point).map_or(&[][..], Vec::as_slice);
            Ok(compare_span(o, passages, vertical))
        }
        _ => {
            let (count, n) = data.simulated(point, o)?;
            Ok(compare_rate(o, count, n))
        }
    }
}

fn compare_rate(o: &Observation, count: u64, sim_n: u64) -> Comparison {
    let predicted = if sim_n == 0 {
        0.0
    } else {
        count as f64 / sim_n as f64
    };
    let (plo, phi) = wilson_interval(count, sim_n, Z_95);
    let pred = Predictive::new(o.n, count, sim_n);
    let (observed, observed_ci95, p_value) = match (o.k, o.k_max) {
        (Some(k), _) => {
            let (lo, hi) = wilson_interval(k, o.n, Z_95);
            (k as f64 / o.n as f64, [lo, hi], pred.two_sided_p(k))
        }
        (None, Some(k)) => {
            let (_, hi) = wilson_interval(k, o.n, Z_95);
            (k as f64 / o.n as f64, [0.0, hi], pred.cdf(k))
        }
        (None, None) => (f64::NAN, [f64::NAN; 2], f64::NAN),
    };
    Comparison {
        observation: o.clone(),
        observed,
        observed_ci95,
        predicted,
        predicted_ci95: [plo, phi],
        simulated: sim_n,
        p_value,
        consistent: p_value >= 0.05,
    }
}

/// The span of `n` throws (mm) drawn without replacement from the simulated passages,
/// [`SPAN_SUBSAMPLES`] times with a fixed generator, against the observed span.
fn compare_span(o: &Observation, passages: &[(f64, f64)], vertical: bool) -> Comparison {
    let values: Vec<f64> = passages
        .iter()
        .map(|&(y, z)| if vertical { z } else { y } * 1e3)
        .collect();
    let n = usize::try_from(o.n).unwrap_or(usize::MAX);
    let observed = o.span_mm.unwrap_or(f64::NAN);
    let mut spans = subsampled_spans(&values, n);
    spans.sort_by(f64::total_cmp);
    let q = |p| quantile_sorted(&spans, p).unwrap_or(f64::NAN);
    let below = spans.iter().filter(|&&s| s < observed).count() as f64;
    let above = spans.iter().filter(|&&s| s > observed).count() as f64;
    let m = spans.len().max(1) as f64;
    let p_value = (2.0 * below.min(above) / m + (m - below - above) / m).min(1.0);
    Comparison {
        observation: o.clone(),
        observed,
        observed_ci95: [observed, observed],
        predicted: q(0.5),
        predicted_ci95: [q(0.025), q(0.975)],
        simulated: values.len() as u64,
        p_value: if spans.is_empty() { f64::NAN } else { p_value },
        consistent: !spans.is_empty() && p_value >= 0.05,
    }
}

/// Spans (max − min) of `n` values drawn without replacement, [`SPAN_SUBSAMPLES`] times;
/// none when there are not more than `n` values.
fn subsampled_spans(values: &[f64], n: usize) -> Vec<f64> {
    if values.len() <= n || n < 2 {
        return Vec::new();
    }
    // A small fixed generator (SplitMix64): the same spans on every run.
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut pool = values.to_vec();
    (0..SPAN_SUBSAMPLES)
        .map(|_| {
            // A partial Fisher-Yates shuffle picks the first n.
            for i in 0..n {
                let j = i + (next() % (pool.len() - i) as u64) as usize;
                pool.swap(i, j);
            }
            let picked = &pool[..n];
            let max = picked.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = picked.iter().copied().fold(f64::INFINITY, f64::min);
            max - min
        })
        .collect()
}

/// The fitted scene: `base =` the original (relative to the fitted file's folder), the
/// values given to the fit with `--set` (`given`, `(dotted key, TOML literal)`), and
/// each fitted value with its interval as a comment.
pub fn fitted_scene_toml(
    result: &FitResult,
    base: &Path,
    out: &Path,
    observed_path: &Path,
    given: &[(String, String)],
) -> String {
    let (how, holds) = match result.search {
        Search::Grid => ("maximised on a grid", "the grid"),
        Search::NelderMead => ("maximised by Nelder–Mead", "the search's path"),
    };
    let mut text = format!(
        "# Fitted by `catchbench fit` to {}: the likelihood of its counts,\n\
         # {how}, with 95 % profile likelihood intervals (docs/fit.md).\n\
         # fit.json holds {holds}, the profiles and each observation against this scene.\n\n\
         base = \"{}\"\n",
        observed_path.display(),
        relative_path(base, out.parent().unwrap_or(Path::new("."))).display()
    );
    // (table, key) -> (value, comment); a fitted value wins over a given one.
    let mut tables: BTreeMap<&str, BTreeMap<&str, (String, String)>> = BTreeMap::new();
    let mut entries = Vec::new();
    for (k, v) in given {
        entries.push(put(k, v.clone(), "given to the fit (--set)".to_owned()));
    }
    for p in &result.params {
        entries.push(put(
            &p.key,
            p.value.clone(),
            format!("fitted: {}", interval_text(p)),
        ));
    }
    for (table, key, value, comment) in entries {
        tables
            .entry(table)
            .or_default()
            .insert(key, (value, comment));
    }
    for (table, keys) in tables {
        if !table.is_empty() {
            text.push_str(&format!("\n[{table}]\n"));
        }
        for (key, (value, comment)) in keys {
            text.push_str(&format!("{key} = {value}   # {comment}\n"));
        }
    }
    text
}

/// A dotted key's table and last key, with the value and its comment.
fn put(dotted: &str, value: String, comment: String) -> (&str, &str, String, String) {
    let (table, key) = dotted.rsplit_once('.').unwrap_or(("", dotted));
    (table, key, value, comment)
}

/// A parameter's interval in words: "95 % profile interval [lo, hi]", each end marked
/// where it is the end of the range searched (the interval may reach beyond it).
pub fn interval_text(p: &FittedParam) -> String {
    match p.ci95 {
        Some([lo, hi]) => format!(
            "95 % profile interval [{lo:.4}{}, {hi:.4}{}]",
            if p.ci95_at_edge[0] {
                " (end of the range searched)"
            } else {
                ""
            },
            if p.ci95_at_edge[1] {
                " (end of the range searched)"
            } else {
                ""
            }
        ),
        None => "no interval (not a number)".to_owned(),
    }
}

/// `target` relative to the folder `from` (both made absolute where they exist).
fn relative_path(target: &Path, from: &Path) -> PathBuf {
    let abs = |p: &Path| {
        p.canonicalize().unwrap_or_else(|_| {
            std::env::current_dir()
                .map(|d| d.join(p))
                .unwrap_or_else(|_| p.to_owned())
        })
    };
    let (t, f) = (abs(target), abs(from));
    let common = t
        .components()
        .zip(f.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel = PathBuf::new();
    for _ in f.components().skip(common) {
        rel.push("..");
    }
    for c in t.components().skip(common) {
        rel.push(c);
    }
    rel
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_quadratic_deviance_gives_its_analytic_interval() {
        // D(x) = (x - 0.3)^2 / 0.01: the interval is 0.3 ± 0.1 sqrt(3.84); on a fine
        // grid the interpolation is close to it.
        let curve: Vec<(f64, f64)> = (0..=100)
            .map(|i| {
                let x = f64::from(i) * 0.01;
                (x, (x - 0.3).powi(2) / 0.01)
            })
            .collect();
        let (lo, hi, edge) = deviance_interval(&curve);
        let half = 0.1 * CHI2_1_95.sqrt();
        assert!((lo - (0.3 - half)).abs() < 2e-3, "{lo}");
        assert!((hi - (0.3 + half)).abs() < 2e-3, "{hi}");
        assert_eq!(edge, [false, false]);
        // Cut at 0.35: the interval runs into the grid's end.
        let (_, hi, edge) = deviance_interval(&curve[..36]);
        assert!((hi - 0.35).abs() < 1e-12);
        assert_eq!(edge, [false, true]);
    }

    #[test]
    fn spans_of_subsamples_bracket_the_population_span() {
        let values: Vec<f64> = (0..200).map(f64::from).collect();
        let spans = subsampled_spans(&values, 45);
        assert_eq!(spans.len(), SPAN_SUBSAMPLES);
        assert!(spans.iter().all(|&s| s <= 199.0 && s > 100.0));
        // The expected span of 45 of the 200 integers: (n - 1)/(n + 1) × 201 ≈ 192.3.
        let mean = spans.iter().sum::<f64>() / spans.len() as f64;
        assert!((mean - 44.0 / 46.0 * 201.0).abs() < 1.0, "{mean}");
        assert!(subsampled_spans(&values[..45], 45).is_empty());
    }

    #[test]
    fn relative_paths_climb_to_the_common_folder() {
        assert_eq!(
            relative_path(Path::new("/a/b/scene.toml"), Path::new("/a/c/d")),
            PathBuf::from("../../b/scene.toml")
        );
        assert_eq!(
            relative_path(Path::new("/a/scene.toml"), Path::new("/a")),
            PathBuf::from("scene.toml")
        );
    }
}
