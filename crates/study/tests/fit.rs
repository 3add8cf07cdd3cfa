//! `fit::nelder_mead` on a fake study runner whose rates are known functions of the
//! parameters: the horizontal and vertical errors are normal with SDs `noise.y_mm` and
//! `noise.z_mm`, so that the rate within 12.5 mm is 2 Φ(12.5 / sd) − 1, and a throw is
//! caught with probability `noise.catch`. Observed counts made at known parameters are
//! fitted back: the fit finds them, its intervals cover them, a killed and resumed fit
//! gives the same result, and a budget too small for the dimension is refused before
//! any study runs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use catchbench_study::fit::{
    Observation, Observed, ParamRange, Role, SearchSpec, min_budget, nelder_mead,
};
use catchbench_study::{
    FnRunner, StudyError, StudySpec, Sweep, SweepPoint, ThrowRow, run_study, sweep_points,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Φ by the Abramowitz–Stegun 7.1.26 erf (error below 1.5e-7).
fn phi(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The fake's rate within 12.5 mm at an SD in mm.
fn within(sd_mm: f64) -> f64 {
    2.0 * phi(12.5 / sd_mm) - 1.0
}

fn value(p: &SweepPoint, key: &str, default: f64) -> f64 {
    p.overrides
        .iter()
        .find(|(k, _)| k == key)
        .map_or(default, |(_, v)| v.parse().unwrap())
}

/// One fake throw: its draws are the seed's, whatever the point (common random numbers).
fn throw(seed: u64, p: &SweepPoint, estimators: &[String]) -> Vec<ThrowRow> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = || {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let (gy, gz) = (gauss(), gauss());
    let u: f64 = rng.random();
    let (sy, sz) = (value(p, "noise.y_mm", 10.0), value(p, "noise.z_mm", 10.0));
    let catch = value(p, "noise.catch", 0.5);
    estimators
        .iter()
        .map(|e| ThrowRow {
            estimator: e.clone(),
            err_y_m: Some(sy * 1e-3 * gy),
            err_z_m: Some(sz * 1e-3 * gz),
            pass_y_m: Some(0.0),
            pass_z_m: Some(1.0),
            in_reach: true,
            caught: u < catch,
            ..ThrowRow::default()
        })
        .collect()
}

/// Runs (or resumes) the fake study at `values` in `dir` with `throws` throws.
fn run_point(dir: &Path, values: &[(String, String)], throws: u64) -> Result<(), StudyError> {
    let sweeps: Vec<Sweep> = values
        .iter()
        .map(|(k, v)| Sweep {
            key: k.clone(),
            values: vec![v.clone()],
        })
        .collect();
    sweep_points(&sweeps)?;
    let spec = StudySpec {
        seed: 7,
        throws,
        sweeps,
        estimators: vec!["paper".into()],
        scene_digest: "sha256:fake".into(),
        code_version: "test".into(),
    };
    // Synced once at the end: the fake's throws take microseconds, an fsync milliseconds.
    let opts = catchbench_study::RunOptions {
        resume: dir.exists(),
        batch: 64,
        min_sync_interval: std::time::Duration::from_secs(3600),
        ..common::opts(2)
    };
    run_study(
        &spec,
        &opts,
        dir,
        &FnRunner(|_i, seed, p: &SweepPoint, e: &[String]| Ok(throw(seed, p, e))),
    )?;
    Ok(())
}

fn observation(name: &str, statistic: &str, rate: f64, n: u64) -> Observation {
    Observation {
        name: name.into(),
        statistic: statistic.into(),
        estimator: "paper".into(),
        k: Some((rate * n as f64).round() as u64),
        k_max: None,
        n,
        span_mm: None,
        role: Role::Fit,
    }
}

fn range(key: &str, lo: f64, hi: f64) -> ParamRange {
    ParamRange {
        key: key.into(),
        lo,
        hi,
    }
}

#[test]
fn nelder_mead_finds_known_parameters_in_3_dimensions_and_its_intervals_cover_them() {
    let (y, z, c) = (14.0, 9.0, 0.7);
    let n = 600;
    let observed = Observed {
        observation: vec![
            observation("y", "within_y", within(y), n),
            observation("z", "within_z", within(z), n),
            observation("caught", "catch_rate", c, n),
        ],
    };
    let spec = SearchSpec {
        ranges: vec![
            range("noise.y_mm", 5.0, 30.0),
            range("noise.z_mm", 5.0, 30.0),
            range("noise.catch", 0.2, 0.95),
        ],
        start: vec![0.5; 3],
        budget: catchbench_study::fit::default_budget(3),
    };
    let work = common::scratch("fit_nm_3d");
    let mut run = |dir: &Path, v: &[(String, String)]| run_point(dir, v, 800);
    let r = nelder_mead(&work, &observed, &spec, &mut run, &mut |_, _| {}).unwrap();
    assert!(r.evaluations as usize <= spec.budget, "{}", r.evaluations);
    assert_eq!(r.path.len() as u64, r.evaluations);
    assert_eq!(r.throws, r.evaluations * 800);
    // The best point is the path's maximum, and every evaluation has its study.
    let top = r
        .path
        .iter()
        .map(|e| e.log_likelihood)
        .fold(f64::MIN, f64::max);
    assert_eq!(r.best.log_likelihood, top);
    for e in &r.path {
        assert!(
            work.join(format!("evals/{:04}/throws.csv", e.evaluation))
                .exists()
        );
    }
    // The fitted values are near the truth (the simulated rates' own error at 800
    // throws is about ±1.7 points, which is ±0.6 mm of SD or ±0.02 of the catch rate),
    // and each interval covers the truth.
    let tolerance = [1.5, 1.0, 0.04];
    // The delta method's 95 % width: 2 × 1.96 SE(rate) / |d rate / d parameter|, with
    // the rate's variance widened by the simulation's, (1 + (n − 1) / (M + 2)).
    let slope = |sd: f64| {
        let x = 12.5 / sd;
        2.0 * (-x * x / 2.0).exp() / (std::f64::consts::TAU).sqrt() * x / sd
    };
    let width = |rate: f64, slope: f64| {
        let var = rate * (1.0 - rate) / n as f64 * (1.0 + (n as f64 - 1.0) / 802.0);
        2.0 * 1.96 * var.sqrt() / slope
    };
    let widths = [
        width(within(y), slope(y)),
        width(within(z), slope(z)),
        width(c, 1.0),
    ];
    for (((p, truth), tol), want) in r.params.iter().zip([y, z, c]).zip(tolerance).zip(widths) {
        let fitted: f64 = p.value.parse().unwrap();
        assert!(
            (fitted - truth).abs() < tol,
            "{}: {fitted} vs {truth}",
            p.key
        );
        let [lo, hi] = p.ci95.unwrap();
        assert!(
            lo <= truth && truth <= hi,
            "{}: [{lo}, {hi}] misses {truth}",
            p.key
        );
        assert_eq!(p.ci95_at_edge, [false, false], "{}", p.key);
        // The surface's curvature is the likelihood's: the width is the delta method's
        // within a quarter.
        let ratio = (hi - lo) / want;
        assert!(
            (0.75..1.33).contains(&ratio),
            "{}: [{lo}, {hi}] against {want}",
            p.key
        );
    }
    let surface = r.surface.as_ref().unwrap();
    assert!(surface.concave);
    assert!(surface.points >= 10);
    // Every fitted observation is consistent with the fitted point.
    assert!(
        r.observations.iter().all(|o| o.consistent),
        "{:?}",
        r.observations
    );
    // The figures: the rates, each pair's evaluated points, the profiles.
    catchbench_study::report::write_fit_figures(&r, &work).unwrap();
    for stem in [
        "fit-rates",
        "fit-surface-1-2",
        "fit-surface-1-3",
        "fit-surface-2-3",
        "fit-profiles",
    ] {
        assert!(work.join(format!("{stem}.png")).exists(), "{stem}");
        assert!(work.join(format!("{stem}.svg")).exists(), "{stem}");
    }
}

#[test]
fn a_killed_fit_resumes_to_the_same_result() {
    let observed = Observed {
        observation: vec![
            observation("y", "within_y", within(12.0), 200),
            observation("z", "within_z", within(20.0), 200),
        ],
    };
    let spec = SearchSpec {
        ranges: vec![
            range("noise.y_mm", 5.0, 30.0),
            range("noise.z_mm", 5.0, 30.0),
        ],
        start: vec![0.3, 0.6],
        budget: 24,
    };
    let whole = common::scratch("fit_nm_whole");
    let mut run = |dir: &Path, v: &[(String, String)]| run_point(dir, v, 100);
    let expected = nelder_mead(&whole, &observed, &spec, &mut run, &mut |_, _| {}).unwrap();
    // Killed after 7 evaluations (the 8th's study left half written) ...
    let work = common::scratch("fit_nm_resumed");
    let mut done = 0;
    let mut dying = |dir: &Path, v: &[(String, String)]| {
        if done == 7 {
            run_point(dir, v, 100)?;
            let csv = dir.join("throws.csv");
            let bytes = common::read(&csv);
            std::fs::write(&csv, &bytes[..bytes.len() / 2]).unwrap();
            let _ = std::fs::remove_file(dir.join("summary.json"));
            return Err(StudyError::BadFit {
                message: "killed".into(),
            });
        }
        done += 1;
        run_point(dir, v, 100)
    };
    let killed = nelder_mead(&work, &observed, &spec, &mut dying, &mut |_, _| {});
    assert!(matches!(killed, Err(StudyError::BadFit { .. })));
    // ... and resumed: the finished evaluations are reused, the half one completed,
    // and the result is the uninterrupted one's, file for file.
    let mut fresh = 0;
    let mut resumed = |dir: &Path, v: &[(String, String)]| {
        if !dir.exists() {
            fresh += 1;
        }
        run_point(dir, v, 100)
    };
    let again = nelder_mead(&work, &observed, &spec, &mut resumed, &mut |_, _| {}).unwrap();
    assert_eq!(again, expected);
    assert_eq!(fresh as u64, expected.evaluations - 8);
    for e in &expected.path {
        let name = format!("evals/{:04}/throws.csv", e.evaluation);
        assert_eq!(
            common::read(&work.join(&name)),
            common::read(&whole.join(&name)),
            "{name}"
        );
    }
}

#[test]
fn a_budget_below_the_dimensions_minimum_is_refused_before_any_study() {
    let observed = Observed {
        observation: vec![observation("y", "within_y", 0.6, 45)],
    };
    for k in 1..=5 {
        let spec = SearchSpec {
            ranges: (0..k)
                .map(|i| range(&format!("noise.p{i}"), 0.0, 1.0))
                .collect(),
            start: vec![0.5; k],
            budget: min_budget(k) - 1,
        };
        let work = common::scratch("fit_nm_budget");
        let mut studies = 0;
        let mut run = |_: &Path, _: &[(String, String)]| -> Result<(), StudyError> {
            studies += 1;
            Ok(())
        };
        let err = nelder_mead(&work, &observed, &spec, &mut run, &mut |_, _| {}).unwrap_err();
        let text = err.to_string();
        assert!(text.contains(&format!("{}", min_budget(k))), "{text}");
        assert_eq!(studies, 0);
    }
    // k + 1 + (k + 1)(k + 2)/2: 5, 9, 14, 20, 27.
    assert_eq!(
        (1..=5).map(min_budget).collect::<Vec<_>>(),
        [5, 9, 14, 20, 27]
    );
}
