//! The noise model's defaults reproduce the reading of Section II in docs/paper-readings.md
//! (issue 3; the fit is recorded in docs/noise-model.md):
//! - device A with the tennis ball, 45 throws, spans about 260 mm horizontally and
//!   165 mm vertically: within +-25 % on each axis for the default seed (0) and for
//!   the median over 20 seeds;
//! - device B is narrower horizontally than A (its guide rail);
//! - the small sphere scatters least (Section II-B: small, light objects scatter least
//!   because the turbulence grows with Re), on both axes, among B's objects.
//!
//! Throw seeds are the bench's SplitMix64 of (seed, i). Physics only: ~6000 throws.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_physics::{Device, ObjectKind, ObjectParams, RangeSetup, range_experiment};
use catchbench_study::throw_seed;

fn spans(device: Device, seeds: u64) -> (Vec<f64>, Vec<f64>) {
    let setup = RangeSetup::new(device);
    let (mut ry, mut rz) = (Vec::new(), Vec::new());
    for s in 0..seeds {
        let throws: Vec<u64> = (0..45).map(|i| throw_seed(s, i)).collect();
        let r = range_experiment(&setup, &throws).unwrap();
        assert_eq!(r.passages.len(), 45, "every throw reaches the gate");
        ry.push(r.range_y_m);
        rz.push(r.range_z_m);
    }
    (ry, rz)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn within(x: f64, target: f64) -> bool {
    (x / target - 1.0).abs() <= 0.25
}

#[test]
fn device_a_tennis_ball_spans_260_by_165_mm() {
    let (ry, rz) = spans(Device::a(ObjectParams::tennis_ball()), 20);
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
    let (ay, _) = spans(Device::a(ObjectParams::tennis_ball()), seeds);
    let a_y = median(ay);
    let mut rows = Vec::new();
    for kind in [
        ObjectKind::TennisBall,
        ObjectKind::BigSphere,
        ObjectKind::SmallSphere,
        ObjectKind::Cube,
        ObjectKind::Cylinder,
    ] {
        let (ry, rz) = spans(Device::b(ObjectParams::table1(kind)), seeds);
        let (my, mz) = (median(ry), median(rz));
        eprintln!(
            "B {kind:?}: median of {seeds} {:.0} x {:.0} mm",
            my * 1e3,
            mz * 1e3
        );
        rows.push((kind, my, mz));
    }
    let (_, b_y, _) = rows[0];
    assert!(b_y < 0.5 * a_y, "B tennis {b_y} vs A {a_y}");
    let (_, sy, sz) = rows[2];
    for &(kind, y, z) in &rows {
        if kind != ObjectKind::SmallSphere {
            assert!(sy < y && sz < z, "small {sy} x {sz} vs {kind:?} {y} x {z}");
        }
    }
}
