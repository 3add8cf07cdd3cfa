//! `fit --method nelder-mead`: the parameters searched in their box by Nelder–Mead, one
//! study per evaluated point on common random numbers (throw i has the same seed at
//! every point), then a quadratic response surface of the log-likelihood around the
//! best point for the profile intervals.
//!
//! 1. Nelder–Mead ([`simplex`]) from the start (the box's centre by default) with an
//!    initial simplex of a quarter of each range, until the simplex is 2 % of each range
//!    across, or `4 (k + 1)` proposals have not raised the best log-likelihood by
//!    0.01; then restarts from the best point with a simplex of a tenth of each range
//!    (at most [`MAX_RESTARTS`], while one improves the best). Common random numbers
//!    make the log-likelihood piecewise constant in the parameters: the large first
//!    simplex steps over its plateaus, the stall rule stops a simplex tumbling over one,
//!    and the restarts and the surface guard against a collapse onto one.
//! 2. The response surface: a stencil around the best point, `x ± h_i` on each axis and
//!    `x + h_i + h_j` for each pair (clamped inside the box), so that with the best point
//!    the full quadratic ((k + 1)(k + 2)/2 terms) is determined; `h_i` is the 95 %
//!    half-width of a preliminary surface through the evaluations so far where that is
//!    concave, clamped to [0.05, 0.25] of the range, else 0.1. The quadratic is fitted by
//!    least squares to the stencil and to every evaluation within a deviance of
//!    [`WINDOW_DEVIANCE`] of the best.
//! 3. Refinement: the surface's maximum in the box is evaluated; the fit is the
//!    evaluated point of highest likelihood, and each parameter's interval is where the
//!    surface's profile deviance stays under χ²₁(0.95).
//!
//! The budget reserves the surface's points: the search stops `(k + 1)(k + 2)/2` short of
//! it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::simplex::{self, Move, Stop};
use super::surface::{self, Quadratic};
use super::{
    CHI2_1_95, FitResult, FittedParam, GridPoint, Observation, Observed, Role, check_observed,
    compare, deviance_interval, rate_log_likelihood, read_grid,
};
use crate::StudyError;

/// Restarts after the first search, at most.
pub const MAX_RESTARTS: usize = 2;

/// Evaluations within this deviance of the best enter the response surface.
pub const WINDOW_DEVIANCE: f64 = 16.0;

/// Points of each parameter's profile in fit.json (the interval uses 201).
const PROFILE_POINTS: usize = 101;

/// Folder of the evaluations' studies in the work folder.
pub const EVALS_DIR: &str = "evals";

/// A parameter's box: the range searched.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamRange {
    /// The dotted scene field.
    pub key: String,
    /// The range's low end.
    pub lo: f64,
    /// Its high end.
    pub hi: f64,
}

impl ParamRange {
    /// Decimals of a value on the lattice of 10⁻⁴ of the range, and one more.
    fn decimals(&self) -> usize {
        let step = (self.hi - self.lo).abs() * 1e-4;
        (-step.log10()).ceil().max(0.0) as usize + 1
    }

    /// The value at box coordinate `u`, on a lattice of 10⁻⁴ of the range, as a TOML
    /// float literal, with the box coordinate of that value.
    pub fn at(&self, u: f64) -> (String, f64) {
        let u = (u.clamp(0.0, 1.0) * 1e4).round() / 1e4;
        let v = self.lo + u * (self.hi - self.lo);
        let mut s = format!("{v:.*}", self.decimals());
        if s.contains('.') {
            s = s.trim_end_matches('0').to_owned();
            if s.ends_with('.') {
                s.push('0');
            }
        }
        (s, u)
    }

    /// The box coordinate of a value.
    pub fn unit(&self, v: f64) -> f64 {
        (v - self.lo) / (self.hi - self.lo)
    }
}

/// What the search is given.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchSpec {
    /// Each parameter's box, in `--params` order.
    pub ranges: Vec<ParamRange>,
    /// Where the search starts, in box coordinates.
    pub start: Vec<f64>,
    /// Evaluations (studies) at most.
    pub budget: usize,
}

/// The fewest evaluations Nelder–Mead over `k` parameters is given: the initial
/// simplex's `k + 1` and the response surface's `(k + 1)(k + 2)/2` (its stencil and the
/// refinement).
pub fn min_budget(k: usize) -> usize {
    k + 1 + surface::terms(k)
}

/// The budget when none is given: `10 (k + 1)` for the search and the surface's.
pub fn default_budget(k: usize) -> usize {
    10 * (k + 1) + surface::terms(k)
}

/// One evaluated point of the search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Its number: its study is `WORK/evals/NNNN`.
    pub evaluation: u32,
    /// What it was for: a Nelder–Mead move (`start`, `reflect`, `expand`,
    /// `contract_outside`, `contract_inside`, `shrink`), `restart` (a restart's
    /// simplex), `surface` (the response surface's stencil) or `refine` (the surface's
    /// maximum).
    pub step: String,
    /// Each parameter's value (TOML literal), in `--params` order.
    pub values: Vec<(String, String)>,
    /// Log-likelihood of the `fit` observations.
    pub log_likelihood: f64,
}

/// How the search went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchSummary {
    /// The boxes searched.
    pub ranges: Vec<ParamRange>,
    /// The start (TOML literals).
    pub start: Vec<(String, String)>,
    /// Evaluations allowed.
    pub budget: usize,
    /// Why the last Nelder–Mead search stopped: `converged`, `stalled` or `budget`.
    pub stop: String,
    /// Its simplex's size then, in box units (a fraction of each range).
    pub simplex_size: f64,
    /// Restarts run.
    pub restarts: usize,
}

/// The quadratic response surface of the log-likelihood.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceSummary {
    /// Evaluations it was fitted to.
    pub points: usize,
    /// Root mean square of its residuals at them.
    pub rms_residual: f64,
    /// The stencil's step on each axis, in box units.
    pub stencil_step: Vec<f64>,
    /// Whether it is concave (a maximum, not a saddle or a ridge's end).
    pub concave: bool,
    /// Where its maximum in the box lies: each parameter's value.
    pub max_at: Vec<(String, f64)>,
    /// Its value there.
    pub max_log_likelihood: f64,
}

/// Runs one evaluation's study: into the folder, at the parameter values (key, TOML
/// literal), resuming what the folder holds where asked.
pub type RunPoint<'a, E> = dyn FnMut(&Path, &[(String, String)]) -> Result<(), E> + 'a;

/// Told of each new evaluation, with the best log-likelihood so far.
pub type Tell<'a> = dyn FnMut(&Evaluation, f64) + 'a;

struct Evaluator<'a, 'r, E> {
    work: PathBuf,
    fitted: Vec<&'a Observation>,
    ranges: &'a [ParamRange],
    run: &'r mut RunPoint<'r, E>,
    tell: &'r mut Tell<'r>,
    /// Values → index into `evals`.
    seen: BTreeMap<Vec<String>, usize>,
    evals: Vec<Evaluation>,
    /// Box coordinates of each evaluation.
    units: Vec<Vec<f64>>,
    /// Simulated (count, throws) of each fitted observation, per evaluation.
    counts: Vec<Vec<(u64, u64)>>,
    throws_per_point: u64,
    /// Evaluations allowed now.
    limit: usize,
}

impl<E: From<StudyError>> Evaluator<'_, '_, E> {
    fn dir(&self, n: usize) -> PathBuf {
        self.work.join(EVALS_DIR).join(format!("{n:04}"))
    }

    /// The log-likelihood at box point `u` (evaluated once, then remembered); `None`
    /// when the budget is spent.
    fn point(&mut self, u: &[f64], step: &str) -> Result<Option<f64>, E> {
        let (literals, units): (Vec<String>, Vec<f64>) =
            self.ranges.iter().zip(u).map(|(r, &u)| r.at(u)).unzip();
        if let Some(&i) = self.seen.get(&literals) {
            return Ok(Some(self.evals[i].log_likelihood));
        }
        if self.evals.len() >= self.limit {
            return Ok(None);
        }
        let n = self.evals.len();
        let values: Vec<(String, String)> = self
            .ranges
            .iter()
            .zip(&literals)
            .map(|(r, v)| (r.key.clone(), v.clone()))
            .collect();
        let dir = self.dir(n);
        (self.run)(&dir, &values)?;
        let data = read_grid(&dir)?;
        let mut ll = 0.0;
        let mut counts = Vec::with_capacity(self.fitted.len());
        for o in &self.fitted {
            let (count, throws) = data.simulated(0, o)?;
            ll += rate_log_likelihood(o, count, throws);
            counts.push((count, throws));
        }
        if let Some(g) = data.groups.first() {
            self.throws_per_point = self.throws_per_point.max(g.throws);
        }
        let e = Evaluation {
            evaluation: n as u32,
            step: step.to_owned(),
            values,
            log_likelihood: ll,
        };
        let best = self
            .evals
            .iter()
            .map(|e| e.log_likelihood)
            .fold(ll, f64::max);
        (self.tell)(&e, best);
        self.seen.insert(literals, n);
        self.evals.push(e);
        self.units.push(units);
        self.counts.push(counts);
        Ok(Some(ll))
    }

    /// The evaluation of highest log-likelihood (the first of equals).
    fn best(&self) -> usize {
        (0..self.evals.len()).fold(0, |b, i| {
            if self.evals[i].log_likelihood > self.evals[b].log_likelihood {
                i
            } else {
                b
            }
        })
    }

    /// One Nelder–Mead search from `start`; its first simplex's vertices are `label`.
    fn search(
        &mut self,
        start: &[f64],
        o: &simplex::Options,
        label: &str,
    ) -> Result<simplex::Outcome, E> {
        let mut objective = |u: &[f64], m: Move| -> Result<Option<f64>, E> {
            let step = if m == Move::Start { label } else { m.name() };
            Ok(self.point(u, step)?.map(|ll| -ll))
        };
        simplex::minimise(&mut objective, start, o)
    }

    /// Evaluations within [`WINDOW_DEVIANCE`] of the best, and those in `always`.
    fn surface_points(&self, always: &[usize]) -> Vec<(Vec<f64>, f64)> {
        let top = self.evals[self.best()].log_likelihood;
        (0..self.evals.len())
            .filter(|i| {
                always.contains(i) || 2.0 * (top - self.evals[*i].log_likelihood) <= WINDOW_DEVIANCE
            })
            .map(|i| (self.units[i].clone(), self.evals[i].log_likelihood))
            .collect()
    }
}

/// The stencil's step on each axis: the 95 % half-width of a preliminary surface where
/// that is concave, clamped to [0.05, 0.25], else 0.1.
fn stencil_step(points: &[(Vec<f64>, f64)], centre: &[f64]) -> Vec<f64> {
    let k = centre.len();
    Quadratic::fit(points, centre, &vec![0.1; k])
        .and_then(|q| q.covariance())
        .map(|cov| {
            (0..k)
                .map(|i| (CHI2_1_95 * cov[i][i]).sqrt().clamp(0.05, 0.25))
                .collect()
        })
        .unwrap_or_else(|| vec![0.1; k])
}

/// The stencil around `x`: two points on each axis and one for each pair, inside the box.
fn stencil(x: &[f64], h: &[f64]) -> Vec<Vec<f64>> {
    let k = x.len();
    // The sign towards the box's inside along each axis.
    let sign: Vec<f64> = (0..k)
        .map(|i| if x[i] + h[i] <= 1.0 { 1.0 } else { -1.0 })
        .collect();
    let mut points = Vec::new();
    for i in 0..k {
        let offsets = if x[i] + h[i] > 1.0 {
            [-h[i], -2.0 * h[i]]
        } else if x[i] - h[i] < 0.0 {
            [h[i], 2.0 * h[i]]
        } else {
            [h[i], -h[i]]
        };
        for d in offsets {
            let mut p = x.to_vec();
            p[i] = (x[i] + d).clamp(0.0, 1.0);
            points.push(p);
        }
    }
    for i in 0..k {
        for j in i + 1..k {
            let mut p = x.to_vec();
            p[i] = (x[i] + sign[i] * h[i]).clamp(0.0, 1.0);
            p[j] = (x[j] + sign[j] * h[j]).clamp(0.0, 1.0);
            points.push(p);
        }
    }
    points
}

/// Fits the parameters in `spec`'s boxes to `observed` by Nelder–Mead and a response
/// surface, running each evaluation's study with `run` into `work/evals/NNNN`.
pub fn nelder_mead<E: From<StudyError>>(
    work: &Path,
    observed: &Observed,
    spec: &SearchSpec,
    run: &mut RunPoint<'_, E>,
    tell: &mut Tell<'_>,
) -> Result<FitResult, E> {
    if let Some((field, message)) = check_observed(observed).into_iter().next() {
        return Err(bad(format!("{field}: {message}")).into());
    }
    let k = spec.ranges.len();
    if k == 0 || spec.start.len() != k {
        return Err(bad("no parameter to search, or a start without one".to_owned()).into());
    }
    if spec.budget < min_budget(k) {
        return Err(bad(format!(
            "a budget of {} evaluations is below the {} that Nelder–Mead over {k} parameters \
             needs (the simplex's {} and the response surface's {})",
            spec.budget,
            min_budget(k),
            k + 1,
            surface::terms(k)
        ))
        .into());
    }
    let mut ev = Evaluator {
        work: work.to_owned(),
        fitted: observed
            .observation
            .iter()
            .filter(|o| o.role == Role::Fit)
            .collect(),
        ranges: &spec.ranges,
        run,
        tell,
        seen: BTreeMap::new(),
        evals: Vec::new(),
        units: Vec::new(),
        counts: Vec::new(),
        throws_per_point: 0,
        limit: spec.budget - surface::terms(k),
    };
    let (summary, surface_summary, q, top) = search_and_surface(&mut ev, spec)?;
    refuse_unmoved(&ev)?;
    let best = ev.best();
    let params = spec
        .ranges
        .iter()
        .enumerate()
        .map(|(j, r)| surface_param(r, j, &q, &top, &ev.evals[best]))
        .collect();
    let data = read_grid(&ev.dir(best))?;
    let observations = observed
        .observation
        .iter()
        .map(|o| compare(&data, 0, o))
        .collect::<Result<_, _>>()?;
    let e = &ev.evals[best];
    Ok(FitResult {
        method: "beta-binomial predictive likelihood of the observed counts (the simulated \
                 rates' Monte Carlo error included), maximised by Nelder–Mead in the \
                 parameters' box with restarts, one study per point on common random \
                 numbers; 95 % profile likelihood-ratio intervals (deviance ≤ 3.84) of a \
                 quadratic response surface fitted to the evaluations around the best"
            .to_owned(),
        search: super::Search::NelderMead,
        evaluations: ev.evals.len() as u64,
        throws_per_point: ev.throws_per_point,
        throws: ev.evals.len() as u64 * ev.throws_per_point,
        wall_s: 0.0,
        best: GridPoint {
            sweep_point: e.evaluation,
            values: e.values.clone(),
            log_likelihood: e.log_likelihood,
        },
        grid: Vec::new(),
        path: ev.evals,
        nelder_mead: Some(summary),
        surface: Some(surface_summary),
        params,
        observations,
    })
}

type Searched = (SearchSummary, SurfaceSummary, Quadratic, Vec<f64>);

/// The Nelder–Mead searches, the stencil, the surface and its refinement.
fn search_and_surface<E: From<StudyError>>(
    ev: &mut Evaluator<'_, '_, E>,
    spec: &SearchSpec,
) -> Result<Searched, E> {
    let k = spec.ranges.len();
    let options = simplex::Options {
        step: 0.25,
        x_tol: 0.02,
        f_tol: 0.01,
        stall: 4 * (k + 1),
    };
    let mut out = ev.search(&spec.start, &options, "start")?;
    let mut restarts = 0;
    while out.stop != Stop::Budget && restarts < MAX_RESTARTS {
        restarts += 1;
        let before = ev.evals[ev.best()].log_likelihood;
        let from = ev.units[ev.best()].clone();
        let restart = simplex::Options {
            step: 0.1,
            ..options
        };
        out = ev.search(&from, &restart, "restart")?;
        if ev.evals[ev.best()].log_likelihood <= before + options.f_tol {
            break;
        }
    }
    let summary = SearchSummary {
        ranges: spec.ranges.clone(),
        start: spec
            .ranges
            .iter()
            .zip(&spec.start)
            .map(|(r, &u)| (r.key.clone(), r.at(u).0))
            .collect(),
        budget: spec.budget,
        stop: out.stop.name().to_owned(),
        simplex_size: out.size,
        restarts,
    };
    // The surface: the stencil about the best point, then its maximum.
    ev.limit = spec.budget;
    let centre = ev.units[ev.best()].clone();
    let h = stencil_step(&ev.surface_points(&[]), &centre);
    let mut always = vec![ev.best()];
    for p in stencil(&centre, &h) {
        ev.point(&p, "surface")?;
        if let Some(i) = ev.seen.get(&literals(ev.ranges, &p)) {
            always.push(*i);
        }
    }
    let fit = |ev: &Evaluator<'_, '_, E>, always: &[usize]| {
        Quadratic::fit(&ev.surface_points(always), &centre, &h).ok_or_else(|| {
            bad("the evaluations around the best point do not determine a quadratic surface".into())
        })
    };
    let q = fit(ev, &always)?;
    let top = q.maximise(&centre, None);
    ev.point(&top, "refine")?;
    if let Some(i) = ev.seen.get(&literals(ev.ranges, &top)) {
        always.push(*i);
    }
    let q = fit(ev, &always)?;
    let top = q.maximise(&top, None);
    let pts = ev.surface_points(&always);
    let rms = (pts
        .iter()
        .map(|(u, y)| (q.value(u) - y).powi(2))
        .sum::<f64>()
        / pts.len() as f64)
        .sqrt();
    let surface_summary = SurfaceSummary {
        points: pts.len(),
        rms_residual: rms,
        stencil_step: h,
        concave: q.covariance().is_some(),
        max_at: spec
            .ranges
            .iter()
            .zip(&top)
            .map(|(r, u)| (r.key.clone(), r.lo + u * (r.hi - r.lo)))
            .collect(),
        max_log_likelihood: q.value(&top),
    };
    Ok((summary, surface_summary, q, top))
}

fn literals(ranges: &[ParamRange], u: &[f64]) -> Vec<String> {
    ranges.iter().zip(u).map(|(r, &u)| r.at(u).0).collect()
}

fn bad(message: String) -> StudyError {
    StudyError::BadFit { message }
}

/// A fit observation whose simulated count is the same at every evaluation cannot be
/// moved by the parameters: refused, as on the grid.
fn refuse_unmoved<E: From<StudyError>>(ev: &Evaluator<'_, '_, E>) -> Result<(), StudyError> {
    for (m, o) in ev.fitted.iter().enumerate() {
        let first = ev.counts[0][m];
        if ev.counts.iter().all(|c| c[m] == first) {
            return Err(bad(format!(
                "the parameters cannot move observation `{}`: {} of {} at every evaluated point",
                o.name, first.0, first.1
            )));
        }
    }
    Ok(())
}

/// Parameter `j`'s value (the best evaluation's) and its interval from the surface's
/// profile on 201 values across its range.
fn surface_param(
    r: &ParamRange,
    j: usize,
    q: &Quadratic,
    top: &[f64],
    best: &Evaluation,
) -> FittedParam {
    let ts: Vec<f64> = (0..=200).map(|i| f64::from(i) / 200.0).collect();
    let prof = surface::profile(q, top, j, &ts);
    let q_max = prof.iter().copied().fold(q.value(top), f64::max);
    let curve: Vec<(f64, f64)> = ts
        .iter()
        .zip(&prof)
        .map(|(t, p)| (r.lo + t * (r.hi - r.lo), 2.0 * (q_max - p)))
        .collect();
    let (lo, hi, edge) = deviance_interval(&curve);
    let every = (ts.len() - 1) / (PROFILE_POINTS - 1);
    FittedParam {
        key: r.key.clone(),
        value: best.values[j].1.clone(),
        ci95: Some([lo, hi]),
        ci95_at_edge: edge,
        profile: (0..PROFILE_POINTS)
            .map(|i| {
                let (t, d) = (ts[i * every], curve[i * every].1);
                (r.at(t).0, d)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_sit_on_a_lattice_of_the_range() {
        let r = ParamRange {
            key: "a".into(),
            lo: 0.15,
            hi: 0.35,
        };
        assert_eq!(r.at(0.5), ("0.25".to_owned(), 0.5));
        assert_eq!(r.at(0.0).0, "0.15");
        assert_eq!(r.at(1.0).0, "0.35");
        assert_eq!(r.at(0.123_456).0, "0.1747");
        assert_eq!(r.at(2.0).0, "0.35");
        let wide = ParamRange {
            key: "b".into(),
            lo: 0.0,
            hi: 20_000.0,
        };
        assert_eq!(wide.at(0.5).0, "10000.0");
        assert_eq!(wide.at(0.000_1).0, "2.0");
    }

    #[test]
    fn the_stencil_determines_a_quadratic_inside_the_box() {
        for (x, k) in [(0.5, 2), (0.95, 3), (0.0, 5)] {
            let centre = vec![x; k];
            let h = vec![0.1; k];
            let pts = stencil(&centre, &h);
            assert_eq!(pts.len() + 1, surface::terms(k));
            assert!(pts.iter().flatten().all(|u| (0.0..=1.0).contains(u)));
            let mut all: Vec<(Vec<f64>, f64)> = pts.into_iter().map(|p| (p, 0.0)).collect();
            all.push((centre.clone(), 1.0));
            assert!(Quadratic::fit(&all, &centre, &h).is_some(), "{x} {k}");
        }
        assert_eq!(min_budget(2), 9);
        assert_eq!(min_budget(5), 27);
    }
}
