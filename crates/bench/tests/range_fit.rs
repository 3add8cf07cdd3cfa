//! The noise model's values reproduce the reading of Section II that docs/noise-model.md
//! fits, through the shipped Table I scenes and the bench's range experiment (the one
//! `catchbench range` runs, on the throws a study would draw):
//! - device A with the tennis ball, 45 throws, spans about 260 mm horizontally and
//!   165 mm vertically: within +-25 % on each axis for seed 0 and for the median over 20
//!   seeds;
//! - device B is narrower horizontally than A (its guide rail);
//! - the small sphere scatters least (Section II-B: small, light objects scatter least,
//!   since the turbulence grows with Re), on both axes, among B's objects.
//!
//! Physics only (no renderer): about 2,500 throws.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::range_experiment;
use catchbench_scene::{Scene, load_scene};
use catchbench_study::stats::quantile_sorted;

fn table1(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/table1")
        .join(format!("{name}.toml"));
    load_scene(&path, &[]).unwrap()
}

/// Eq. 1's spans of 45 throws for each of `seeds` study seeds, m.
fn spans(scene: &Scene, seeds: u64) -> (Vec<f64>, Vec<f64>) {
    let (mut ry, mut rz) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let (passages, summary) = range_experiment(scene, 45, seed, None).unwrap();
        assert_eq!(passages.len(), 45, "every throw reaches the gate");
        ry.push(summary.range_y_m);
        rz.push(summary.range_z_m);
    }
    (ry, rz)
}

/// The median: the study's 0.5-quantile of the sorted spans.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, 0.5).expect("spans")
}

fn within(x: f64, target: f64) -> bool {
    (x / target - 1.0).abs() <= 0.25
}

#[test]
fn device_a_tennis_ball_spans_260_by_165_mm() {
    let (ry, rz) = spans(&table1("a-tennis-ball"), 20);
    let (y0, z0) = (ry[0], rz[0]);
    let (my, mz) = (median(ry), median(rz));
    eprintln!(
        "A tennis: seed 0 {:.0} x {:.0} mm; median of 20 {:.0} x {:.0} mm",
        y0 * 1e3,
        z0 * 1e3,
        my * 1e3,
        mz * 1e3
    );
    assert!(
        within(y0, 0.260) && within(z0, 0.165),
        "seed 0: {y0} x {z0}"
    );
    assert!(
        within(my, 0.260) && within(mz, 0.165),
        "median: {my} x {mz}"
    );
}

#[test]
fn device_b_is_narrower_and_the_small_sphere_scatters_least() {
    let seeds = 7;
    let (ay, _) = spans(&table1("a-tennis-ball"), seeds);
    let a_y = median(ay);
    let objects = [
        "b-tennis-ball",
        "b-big-sphere",
        "b-small-sphere",
        "b-cube",
        "b-cylinder",
    ];
    let mut rows = Vec::new();
    for name in objects {
        let (ry, rz) = spans(&table1(name), seeds);
        let (my, mz) = (median(ry), median(rz));
        eprintln!(
            "{name}: median of {seeds} {:.0} x {:.0} mm",
            my * 1e3,
            mz * 1e3
        );
        rows.push((name, my, mz));
    }
    let (_, b_y, _) = rows[0];
    assert!(b_y < 0.5 * a_y, "B tennis {b_y} vs A {a_y}");
    let (_, sy, sz) = rows[2];
    for &(name, y, z) in &rows {
        if name != "b-small-sphere" {
            assert!(sy < y && sz < z, "small {sy} x {sz} vs {name} {y} x {z}");
        }
    }
}
