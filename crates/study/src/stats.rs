//! Statistics of a study: Wilson intervals, error moments and percentiles, the catch
//! rate against gripper tolerance, and `summary.json`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::ThrowRow;

/// z of a two-sided 95 % normal interval.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The paper's "within 12.5 mm" band (Section V: 29/45 horizontally, 28/45 vertically), m.
pub const WITHIN_M: f64 = 0.0125;

/// The paper's "off by more than 20 mm" threshold, m.
pub const OVER_M: f64 = 0.020;

/// Gripper tolerances of the catch-rate curve: 0 to 60 mm in 0.5 mm steps (m).
pub fn tolerance_grid_m() -> Vec<f64> {
    (0..=120).map(|i| f64::from(i) * 0.0005).collect()
}

/// The Wilson score interval for `successes` of `n` Bernoulli trials at normal quantile
/// `z` (1.96 for 95 %), clamped to [0, 1]. With `n == 0` it is the uninformative [0, 1].
pub fn wilson_interval(successes: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = successes.min(n) as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // At 0 or n successes the bound is exactly 0 or 1; rounding would leave it a hair
    // inside, excluding the observed rate.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes >= n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The `q`-quantile (0 ≤ q ≤ 1) of sorted data by linear interpolation between the
/// closest ranks (numpy's default, Hyndman & Fan type 7). `None` for no data.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Mean, sample standard deviation and percentiles of one error axis (m).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Throws with this error defined.
    pub n: u64,
    /// Mean (m).
    pub mean_m: Option<f64>,
    /// Sample standard deviation, n − 1 in the denominator (m); needs n ≥ 2.
    pub sd_m: Option<f64>,
    /// 5th percentile (m).
    pub p5_m: Option<f64>,
    /// Median (m).
    pub p50_m: Option<f64>,
    /// 95th percentile (m).
    pub p95_m: Option<f64>,
}

impl ErrorStats {
    /// The statistics of `values` (sorted in place).
    pub fn of(values: &mut [f64]) -> ErrorStats {
        values.sort_by(f64::total_cmp);
        let n = values.len();
        if n == 0 {
            return ErrorStats::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = (n >= 2).then(|| {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        });
        ErrorStats {
            n: n as u64,
            mean_m: Some(mean),
            sd_m: sd,
            p5_m: quantile_sorted(values, 0.05),
            p50_m: quantile_sorted(values, 0.50),
            p95_m: quantile_sorted(values, 0.95),
        }
    }
}

/// A count, its rate over the group's throws, and the rate's 95 % Wilson interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// How many throws.
    pub count: u64,
    /// `count / throws`.
    pub rate: f64,
    /// 95 % Wilson interval of the rate, `[lo, hi]`.
    pub ci95: [f64; 2],
}

impl Rate {
    fn of(count: u64, n: u64) -> Rate {
        let (lo, hi) = wilson_interval(count, n, Z_95);
        Rate {
            count,
            rate: if n == 0 { 0.0 } else { count as f64 / n as f64 },
            ci95: [lo, hi],
        }
    }
}

/// The summary of one sweep point × estimator.
///
/// Every rate is over all `throws` of the group: a throw without a prediction counts as
/// neither within 12.5 mm nor over 20 mm, and a throw without a gripper error as a miss
/// at every tolerance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    /// The sweep point.
    pub sweep_point: u32,
    /// Its swept values, key → TOML literal.
    pub swept: BTreeMap<String, String>,
    /// The estimator.
    pub estimator: String,
    /// Throws in this group.
    pub throws: u64,
    /// Throws caught.
    pub caught: u64,
    /// `caught / throws`.
    pub catch_rate: f64,
    /// 95 % Wilson interval of the catch rate.
    pub catch_rate_ci95: [f64; 2],
    /// Throws with both prediction errors defined.
    pub with_error: u64,
    /// Throws with |err_y| ≤ 12.5 mm.
    pub within_12_5mm_y: u64,
    /// Throws with |err_z| ≤ 12.5 mm.
    pub within_12_5mm_z: u64,
    /// Throws with both |err_y| and |err_z| ≤ 12.5 mm.
    pub within_12_5mm_both: u64,
    /// Throws with |err_y| > 20 mm or |err_z| > 20 mm.
    pub over_20mm: u64,
    /// `within_12_5mm_y` as a rate.
    pub within_12_5mm_y_rate: Rate,
    /// `within_12_5mm_z` as a rate.
    pub within_12_5mm_z_rate: Rate,
    /// `within_12_5mm_both` as a rate.
    pub within_12_5mm_both_rate: Rate,
    /// `over_20mm` as a rate.
    pub over_20mm_rate: Rate,
    /// Horizontal prediction error (predicted minus true), m.
    pub err_y_m: ErrorStats,
    /// Vertical prediction error (predicted minus true), m.
    pub err_z_m: ErrorStats,
    /// Misses by reason.
    pub miss_reasons: BTreeMap<String, u64>,
    /// Throws whose true passage was within the gantry's reach.
    pub in_reach: u64,
    /// Catch rate among in-reach throws (`None` when there are none).
    pub catch_rate_in_reach: Option<Rate>,
    /// Smallest gripper tolerance (full width, m) that catches ≥ 95 % of the throws.
    pub tolerance_for_95pct_m: Option<f64>,
    /// Smallest gripper tolerance (full width, m) that catches ≥ 99 % of the throws.
    pub tolerance_for_99pct_m: Option<f64>,
    /// Set when the errors above are the observer's (`obs_err_*`, the scene's
    /// `[observer]`: scored against the observed position, as Section V's were), with the
    /// true errors' rates beside them; absent: the errors above are the true ones
    /// (predicted minus true passage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored_against: Option<ScoredAgainst>,
}

/// The true errors of a group scored against the observer's ([`GroupSummary`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredAgainst {
    /// Throws whose error the observer measured.
    pub observed_throws: u64,
    /// |true err_y| ≤ 12.5 mm, over the group's throws.
    pub true_within_12_5mm_y_rate: Rate,
    /// |true err_z| ≤ 12.5 mm.
    pub true_within_12_5mm_z_rate: Rate,
    /// Either true error over 20 mm.
    pub true_over_20mm_rate: Rate,
    /// The true horizontal error (predicted minus true passage), m.
    pub true_err_y_m: ErrorStats,
    /// The true vertical error, m.
    pub true_err_z_m: ErrorStats,
}

/// The error a throw is scored by: the observer's (`obs_err_*`) where the scene has one,
/// else the true error (predicted minus true passage), (y, z) in m.
pub fn scored_error_m(r: &ThrowRow) -> (Option<f64>, Option<f64>) {
    if r.obs_err_y_m.is_some() || r.obs_err_z_m.is_some() {
        (r.obs_err_y_m, r.obs_err_z_m)
    } else {
        (r.err_y_m, r.err_z_m)
    }
}

/// The within-12.5 mm and over-20 mm counts of one error, throw by throw.
#[derive(Clone, Debug, Default)]
pub(crate) struct ErrorAcc {
    pub with_error: u64,
    pub within_y: u64,
    pub within_z: u64,
    pub within_both: u64,
    pub over: u64,
    pub err_y: Vec<f64>,
    pub err_z: Vec<f64>,
}

impl ErrorAcc {
    fn add(&mut self, y: Option<f64>, z: Option<f64>) {
        if let Some(y) = y {
            self.err_y.push(y);
            self.within_y += u64::from(y.abs() <= WITHIN_M);
        }
        if let Some(z) = z {
            self.err_z.push(z);
            self.within_z += u64::from(z.abs() <= WITHIN_M);
        }
        let over_y = y.is_some_and(|y| y.abs() > OVER_M);
        let over_z = z.is_some_and(|z| z.abs() > OVER_M);
        self.over += u64::from(over_y || over_z);
        if let (Some(y), Some(z)) = (y, z) {
            self.with_error += 1;
            self.within_both += u64::from(y.abs() <= WITHIN_M && z.abs() <= WITHIN_M);
        }
    }
}

/// `summary.json`: one entry per sweep point × estimator, sweep point major, estimators
/// in the order the study lists them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The groups.
    pub groups: Vec<GroupSummary>,
    /// With an `installation` sweep (`study --installations N`): for each estimator and
    /// each point of the other sweeps, the spread of the groups' figures across the
    /// installations (the cell a user builds is one draw; the fleet is the distribution).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fleet: Vec<FleetSummary>,
}

/// The sweep key of the installations (`study --installations N` sweeps it over 0..N).
pub const INSTALLATION_KEY: &str = "installation";

impl Summary {
    /// The summary of these groups, with the fleet's spread where they sweep
    /// [`INSTALLATION_KEY`].
    pub fn of_groups(groups: Vec<GroupSummary>) -> Summary {
        let fleet = fleet_summaries(&groups);
        Summary { groups, fleet }
    }
}

/// The median, the 5th and 95th percentiles (type 7, as `quantile_sorted`), the least
/// and the most of one figure over a fleet's installations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FleetSpread {
    /// Installations with the figure defined.
    pub n: u64,
    /// Median.
    pub median: Option<f64>,
    /// 5th percentile.
    pub p5: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Least.
    pub min: Option<f64>,
    /// Most.
    pub max: Option<f64>,
}

impl FleetSpread {
    fn of(values: impl IntoIterator<Item = f64>) -> FleetSpread {
        let mut v: Vec<f64> = values.into_iter().collect();
        v.sort_by(f64::total_cmp);
        FleetSpread {
            n: v.len() as u64,
            median: quantile_sorted(&v, 0.5),
            p5: quantile_sorted(&v, 0.05),
            p95: quantile_sorted(&v, 0.95),
            min: v.first().copied(),
            max: v.last().copied(),
        }
    }
}

/// One estimator's figures across the installations of one point of the other sweeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FleetSummary {
    /// The other sweeps' values, key → TOML literal.
    pub swept: BTreeMap<String, String>,
    /// The estimator.
    pub estimator: String,
    /// Installations.
    pub installations: u64,
    /// Throws of each installation (the same seeds in every one: common random numbers,
    /// so the spread is the installations', not the throws' sampling).
    pub throws_per_installation: u64,
    /// The catch rate.
    pub catch_rate: FleetSpread,
    /// |error| ≤ 12.5 mm horizontally (the scored error, [`scored_error_m`]).
    pub within_12_5mm_y_rate: FleetSpread,
    /// |error| ≤ 12.5 mm vertically.
    pub within_12_5mm_z_rate: FleetSpread,
    /// Either error over 20 mm.
    pub over_20mm_rate: FleetSpread,
    /// Each installation's smallest tolerance (full width, m) for a 95 % catch rate.
    pub tolerance_for_95pct_m: FleetSpread,
    /// The gripper width (full, m) with which 95 % of the installations catch 95 % of
    /// their throws: the ⌈0.95 N⌉-th smallest of the installations' tolerances (none
    /// when fewer installations reach 95 % at any width).
    pub tolerance_for_95pct_of_installations_m: Option<f64>,
}

/// A fleet's groups: the other sweeps' values and the estimator.
type FleetKey = (Vec<(String, String)>, String);

fn fleet_summaries(groups: &[GroupSummary]) -> Vec<FleetSummary> {
    let mut by: BTreeMap<FleetKey, Vec<&GroupSummary>> = BTreeMap::new();
    for g in groups {
        if !g.swept.contains_key(INSTALLATION_KEY) {
            continue;
        }
        let others: Vec<(String, String)> = g
            .swept
            .iter()
            .filter(|(k, _)| k.as_str() != INSTALLATION_KEY)
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        by.entry((others, g.estimator.clone())).or_default().push(g);
    }
    // In the order the groups came (sweep point major, the study's estimator order).
    let mut out: Vec<(usize, FleetSummary)> = by
        .into_iter()
        .map(|((others, estimator), gs)| {
            let first = groups
                .iter()
                .position(|g| std::ptr::eq(g, gs[0]))
                .unwrap_or(0);
            let mut tol: Vec<f64> = gs.iter().filter_map(|g| g.tolerance_for_95pct_m).collect();
            tol.sort_by(f64::total_cmp);
            let n = gs.len() as u64;
            let summary = FleetSummary {
                swept: others.into_iter().collect(),
                estimator,
                installations: n,
                throws_per_installation: gs.iter().map(|g| g.throws).max().unwrap_or(0),
                catch_rate: FleetSpread::of(gs.iter().map(|g| g.catch_rate)),
                within_12_5mm_y_rate: FleetSpread::of(
                    gs.iter().map(|g| g.within_12_5mm_y_rate.rate),
                ),
                within_12_5mm_z_rate: FleetSpread::of(
                    gs.iter().map(|g| g.within_12_5mm_z_rate.rate),
                ),
                over_20mm_rate: FleetSpread::of(gs.iter().map(|g| g.over_20mm_rate.rate)),
                tolerance_for_95pct_m: FleetSpread::of(tol.iter().copied()),
                tolerance_for_95pct_of_installations_m: tolerance_for(&tol, n, 95),
            };
            (first, summary)
        })
        .collect();
    out.sort_by_key(|(first, _)| *first);
    out.into_iter().map(|(_, s)| s).collect()
}

/// The gripper tolerance (full width, m) a throw needs to be caught: the gripper error
/// must lie within ±tol/2 on both axes. `None` without a gripper error.
pub fn required_tolerance_m(row: &ThrowRow) -> Option<f64> {
    match (row.gripper_err_y_m, row.gripper_err_z_m) {
        (Some(y), Some(z)) => Some(2.0 * y.abs().max(z.abs())),
        _ => None,
    }
}

/// The catch rate at gripper tolerance `tol_m` given the sorted required tolerances of
/// a group of `throws` throws: `(rate, wilson_lo, wilson_hi)`.
pub fn catch_rate_at(sorted_required_m: &[f64], throws: u64, tol_m: f64) -> (f64, f64, f64) {
    let k = sorted_required_m.partition_point(|&r| r <= tol_m) as u64;
    let (lo, hi) = wilson_interval(k, throws, Z_95);
    let rate = if throws == 0 {
        0.0
    } else {
        k as f64 / throws as f64
    };
    (rate, lo, hi)
}

/// The smallest tolerance that catches at least `percent` % of `throws` throws, given the
/// sorted required tolerances; `None` when even the largest does not.
pub fn tolerance_for(sorted_required_m: &[f64], throws: u64, percent: u64) -> Option<f64> {
    if throws == 0 {
        return None;
    }
    // Integer ceiling, so that 95 % of 20 is exactly 19 throws.
    let k = (percent * throws).div_ceil(100).max(1);
    sorted_required_m.get(usize::try_from(k - 1).ok()?).copied()
}

/// Running totals of one group, filled row by row.
#[derive(Clone, Debug, Default)]
pub(crate) struct GroupAcc {
    pub sweep_point: u32,
    pub swept: Vec<(String, String)>,
    pub estimator: String,
    pub throws: u64,
    pub caught: u64,
    /// The scored error's counts ([`scored_error_m`]).
    pub scored: ErrorAcc,
    /// Throws whose error is the observer's.
    pub observed: u64,
    /// The true error of the observed throws.
    pub true_error: ErrorAcc,
    pub miss: BTreeMap<String, u64>,
    pub in_reach: u64,
    pub caught_in_reach: u64,
    /// Required gripper tolerances (m) of the throws that have a gripper error.
    pub required: Vec<f64>,
}

impl GroupAcc {
    pub fn add(&mut self, r: &ThrowRow) {
        self.throws += 1;
        self.caught += u64::from(r.caught);
        if let Some(m) = &r.miss_reason {
            *self.miss.entry(m.clone()).or_insert(0) += 1;
        }
        let (y, z) = scored_error_m(r);
        if y.is_some() || z.is_some() {
            self.scored.add(y, z);
        }
        if r.obs_err_y_m.is_some() || r.obs_err_z_m.is_some() {
            self.observed += 1;
            self.true_error.add(r.err_y_m, r.err_z_m);
        }
        if r.in_reach {
            self.in_reach += 1;
            self.caught_in_reach += u64::from(r.caught);
        }
        if let Some(t) = required_tolerance_m(r) {
            self.required.push(t);
        }
    }

    pub fn finish(mut self) -> GroupSummary {
        let n = self.throws;
        let catch = Rate::of(self.caught, n);
        self.required.sort_by(f64::total_cmp);
        GroupSummary {
            sweep_point: self.sweep_point,
            swept: self.swept.iter().cloned().collect(),
            estimator: self.estimator.clone(),
            throws: n,
            caught: self.caught,
            catch_rate: catch.rate,
            catch_rate_ci95: catch.ci95,
            with_error: self.scored.with_error,
            within_12_5mm_y: self.scored.within_y,
            within_12_5mm_z: self.scored.within_z,
            within_12_5mm_both: self.scored.within_both,
            over_20mm: self.scored.over,
            within_12_5mm_y_rate: Rate::of(self.scored.within_y, n),
            within_12_5mm_z_rate: Rate::of(self.scored.within_z, n),
            within_12_5mm_both_rate: Rate::of(self.scored.within_both, n),
            over_20mm_rate: Rate::of(self.scored.over, n),
            err_y_m: ErrorStats::of(&mut self.scored.err_y),
            err_z_m: ErrorStats::of(&mut self.scored.err_z),
            scored_against: (self.observed > 0).then(|| ScoredAgainst {
                observed_throws: self.observed,
                true_within_12_5mm_y_rate: Rate::of(self.true_error.within_y, n),
                true_within_12_5mm_z_rate: Rate::of(self.true_error.within_z, n),
                true_over_20mm_rate: Rate::of(self.true_error.over, n),
                true_err_y_m: ErrorStats::of(&mut self.true_error.err_y),
                true_err_z_m: ErrorStats::of(&mut self.true_error.err_z),
            }),
            miss_reasons: self.miss.clone(),
            in_reach: self.in_reach,
            catch_rate_in_reach: (self.in_reach > 0)
                .then(|| Rate::of(self.caught_in_reach, self.in_reach)),
            tolerance_for_95pct_m: tolerance_for(&self.required, n, 95),
            tolerance_for_99pct_m: tolerance_for(&self.required, n, 99),
        }
    }
}

/// Groups rows by (sweep point, estimator) as they stream past.
#[derive(Debug, Default)]
pub(crate) struct Grouper {
    estimators: Vec<String>,
    groups: BTreeMap<(u32, usize), GroupAcc>,
}

impl Grouper {
    pub fn add(&mut self, r: &ThrowRow) {
        let e = match self.estimators.iter().position(|e| *e == r.estimator) {
            Some(e) => e,
            None => {
                self.estimators.push(r.estimator.clone());
                self.estimators.len() - 1
            }
        };
        self.groups
            .entry((r.sweep_point, e))
            .or_insert_with(|| GroupAcc {
                sweep_point: r.sweep_point,
                swept: r.swept.clone(),
                estimator: r.estimator.clone(),
                ..GroupAcc::default()
            })
            .add(r);
    }

    /// The accumulated groups, sweep point major, estimators in first-seen order.
    pub fn into_groups(self) -> Vec<GroupAcc> {
        self.groups.into_values().collect()
    }
}

/// The summary of a set of rows (any order within a group).
pub fn summarize<'a>(rows: impl IntoIterator<Item = &'a ThrowRow>) -> Summary {
    let mut g = Grouper::default();
    for r in rows {
        g.add(r);
    }
    Summary::of_groups(g.into_groups().into_iter().map(GroupAcc::finish).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.5), Some(2.5));
        assert_eq!(quantile_sorted(&v, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&v, 1.0), Some(4.0));
        // numpy.percentile([1,2,3,4], 5) = 1.15
        assert!((quantile_sorted(&v, 0.05).unwrap() - 1.15).abs() < 1e-12);
        assert_eq!(quantile_sorted(&[], 0.5), None);
    }

    #[test]
    fn tolerance_for_uses_integer_ceiling() {
        let req: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(tolerance_for(&req, 20, 95), Some(19.0));
        assert_eq!(tolerance_for(&req, 20, 99), Some(20.0));
        // Two throws without a gripper error: 99 % of 22 needs 22 catches, impossible.
        assert_eq!(tolerance_for(&req, 22, 99), None);
    }
}
