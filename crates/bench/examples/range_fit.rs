//! Prints the range experiment's spans for every Table I scene (scenes/table1/) over 20
//! study seeds of 45 throws: the tool used to fit the noise model (docs/noise-model.md).
//! Each argument `key=value` is applied to every scene as `--set` would be; an argument
//! without `=` keeps only the scenes whose name starts with it.
//!
//! `cargo run --release -p catchbench-bench --example range_fit -- [a-tennis] [air.turbulence_coefficient_rms=0.13]`

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::range_experiment;
use catchbench_scene::{load_scene, parse_override};
use catchbench_study::stats::quantile_sorted;

const SCENES: [&str; 6] = [
    "a-tennis-ball",
    "b-tennis-ball",
    "b-big-sphere",
    "b-small-sphere",
    "b-cube",
    "b-cylinder",
];

/// The median: the study's 0.5-quantile of the sorted spans.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, 0.5).expect("spans")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (sets, only): (Vec<&String>, Vec<&String>) = args.iter().partition(|a| a.contains('='));
    let overrides: Vec<_> = sets.iter().map(|s| parse_override(s).unwrap()).collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/table1");
    for name in SCENES {
        if !only.is_empty() && !only.iter().any(|o| name.starts_with(o.as_str())) {
            continue;
        }
        let scene = load_scene(&dir.join(format!("{name}.toml")), &overrides).unwrap();
        let (mut ry, mut rz) = (Vec::new(), Vec::new());
        let mut first = None;
        for seed in 0..20u64 {
            let (passages, r) = range_experiment(&scene, 45, seed, None).unwrap();
            if seed == 0 {
                first = Some((r, passages.len()));
            }
            ry.push(r.range_y_m);
            rz.push(r.range_z_m);
        }
        let (f, passed) = first.unwrap();
        println!(
            "{name:15} seed 0: {:.0} x {:.0} mm (mean {:.0}, {:.0} mm, {passed} passed); median of 20: {:.0} x {:.0} mm",
            f.range_y_m * 1e3,
            f.range_z_m * 1e3,
            f.mean_y_m * 1e3,
            f.mean_z_m * 1e3,
            median(ry) * 1e3,
            median(rz) * 1e3
        );
    }
}
