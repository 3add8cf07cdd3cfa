//! Statistics: Wilson intervals against their closed form, and the summary of a small
//! fixed set of rows against a hand computation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use catchbench_study::stats::{Z_95, quantile_sorted};
use catchbench_study::{SweepPoint, ThrowRow, summarize, wilson_interval};

/// The Wilson score interval written out: (p + z²/2n ± z √(p(1−p)/n + z²/4n²)) / (1 + z²/n).
fn closed_form(k: f64, n: f64, z: f64) -> (f64, f64) {
    let p = k / n;
    let c = p + z * z / (2.0 * n);
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    let d = 1.0 + z * z / n;
    ((c - h) / d, (c + h) / d)
}

#[test]
fn wilson_matches_the_closed_form_and_the_paper_numbers() {
    // The paper's 29/45 and 28/45 (Section V).
    let (lo, hi) = wilson_interval(29, 45, 1.96);
    let (clo, chi) = closed_form(29.0, 45.0, 1.96);
    assert!((lo - clo).abs() < 1e-12 && (hi - chi).abs() < 1e-12);
    // Independently: 29/45 with z = 1.96 gives [0.49836, 0.76781].
    assert!((lo - 0.498_355).abs() < 1e-5, "{lo}");
    assert!((hi - 0.767_811).abs() < 1e-5, "{hi}");
    let (lo, hi) = wilson_interval(28, 45, 1.96);
    assert!((lo - 0.476_297).abs() < 1e-5 && (hi - 0.748_921).abs() < 1e-5);
    for (k, n) in [
        (0u64, 10u64),
        (10, 10),
        (1, 1),
        (5, 1000),
        (500, 1000),
        (999, 1000),
    ] {
        let (lo, hi) = wilson_interval(k, n, Z_95);
        let (clo, chi) = closed_form(k as f64, n as f64, Z_95);
        assert!((lo - clo.max(0.0)).abs() < 1e-12, "{k}/{n}");
        assert!((hi - chi.min(1.0)).abs() < 1e-12, "{k}/{n}");
        assert!(lo <= k as f64 / n as f64 && k as f64 / n as f64 <= hi);
    }
    assert_eq!(wilson_interval(0, 0, Z_95), (0.0, 1.0));
}

fn row(
    throw: u64,
    est: &str,
    err: Option<(f64, f64)>,
    grip: Option<(f64, f64)>,
    caught: bool,
    reason: Option<&str>,
    in_reach: bool,
) -> ThrowRow {
    ThrowRow {
        throw,
        estimator: est.into(),
        caught,
        miss_reason: reason.map(str::to_owned),
        err_y_m: err.map(|e| e.0),
        err_z_m: err.map(|e| e.1),
        gripper_err_y_m: grip.map(|g| g.0),
        gripper_err_z_m: grip.map(|g| g.1),
        in_reach,
        ..ThrowRow::default()
    }
}

#[test]
fn summary_matches_a_hand_computation() {
    let _ = SweepPoint {
        index: 0,
        overrides: vec![],
    };
    let rows = vec![
        row(
            0,
            "paper",
            Some((0.010, -0.005)),
            Some((0.004, 0.002)),
            true,
            None,
            true,
        ),
        row(
            1,
            "paper",
            Some((-0.013, 0.012)),
            Some((0.011, 0.001)),
            false,
            Some("prediction_error"),
            true,
        ),
        row(
            2,
            "paper",
            Some((0.025, 0.001)),
            Some((0.020, 0.0)),
            false,
            Some("prediction_error"),
            true,
        ),
        row(3, "paper", None, None, false, Some("not_detected"), true),
        row(
            4,
            "paper",
            Some((0.002, -0.021)),
            Some((0.001, -0.003)),
            false,
            Some("out_of_reach"),
            false,
        ),
        row(
            0,
            "lsq",
            Some((0.0, 0.0)),
            Some((0.0, 0.0)),
            true,
            None,
            true,
        ),
    ];
    let s = summarize(&rows);
    assert_eq!(s.groups.len(), 2);
    let g = &s.groups[0];
    assert_eq!(g.estimator, "paper");
    assert_eq!((g.throws, g.caught, g.with_error), (5, 1, 4));
    assert_eq!(g.catch_rate, 0.2);
    let (lo, hi) = wilson_interval(1, 5, Z_95);
    assert_eq!(g.catch_rate_ci95, [lo, hi]);
    // |err_y| ≤ 12.5 mm: 10, 2 → 2 (13 and 25 are out); |err_z|: 5, 12, 1 → 3 (21 out).
    assert_eq!(g.within_12_5mm_y, 2);
    assert_eq!(g.within_12_5mm_z, 3);
    // Both: throws 0 only (throw 1 has 13 mm horizontally, throw 4 21 mm vertically).
    assert_eq!(g.within_12_5mm_both, 1);
    // Over 20 mm on either axis: throw 2 (25 mm y) and throw 4 (21 mm z).
    assert_eq!(g.over_20mm, 2);
    assert_eq!(g.over_20mm_rate.rate, 0.4);
    // err_y: 10, −13, 25, 2 mm → mean 6 mm; sd = √(((4)² + (−19)² + 19² + (−4)²)/3) mm.
    let ey = &g.err_y_m;
    assert_eq!(ey.n, 4);
    assert!((ey.mean_m.unwrap() - 0.006).abs() < 1e-15);
    let sd = ((16.0 + 361.0 + 361.0 + 16.0) / 3.0f64).sqrt() * 1e-3;
    assert!((ey.sd_m.unwrap() - sd).abs() < 1e-15);
    // Sorted: −13, 2, 10, 25 → median (2 + 10)/2 = 6; p5 at rank 0.15: −13 + 0.15·15 = −10.75.
    assert!((ey.p50_m.unwrap() - 0.006).abs() < 1e-15);
    assert!((ey.p5_m.unwrap() + 0.010_75).abs() < 1e-15);
    // p95 at rank 2.85: 10 + 0.85·15 = 22.75 mm.
    assert!((ey.p95_m.unwrap() - 0.022_75).abs() < 1e-15);
    assert_eq!(g.miss_reasons["prediction_error"], 2);
    assert_eq!(g.miss_reasons["not_detected"], 1);
    assert_eq!(g.miss_reasons["out_of_reach"], 1);
    assert_eq!(g.in_reach, 4);
    let r = g.catch_rate_in_reach.as_ref().unwrap();
    assert_eq!((r.count, r.rate), (1, 0.25));
    // Required full-width tolerances: 8, 22, 40, 6 mm (throw 3 has none). 95 % of 5
    // throws needs 5 catches: impossible; so is 99 %.
    assert_eq!(g.tolerance_for_95pct_m, None);
    let l = &s.groups[1];
    assert_eq!((l.estimator.as_str(), l.throws, l.caught), ("lsq", 1, 1));
    assert_eq!(l.tolerance_for_99pct_m, Some(0.0));
    assert_eq!(l.err_y_m.sd_m, None);
}

#[test]
fn quantiles_on_a_known_set() {
    let v: Vec<f64> = (1..=101).map(f64::from).collect();
    assert_eq!(quantile_sorted(&v, 0.05), Some(6.0));
    assert_eq!(quantile_sorted(&v, 0.95), Some(96.0));
}
