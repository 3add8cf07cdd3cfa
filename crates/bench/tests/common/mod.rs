//! What the bench's tests share.
#![allow(dead_code, clippy::unwrap_used)] // each test binary uses a part; tests may panic

use std::path::Path;

use catchbench_bench::GantryRow;
use catchbench_scene::{Scene, load_scene, parse_override};

/// The paper's device-A scene with `sets` (a field and its TOML value) set, as `--set`
/// sets them.
pub fn paper_scene(sets: &[(&str, &str)]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let overrides: Vec<_> = sets
        .iter()
        .map(|(k, v)| parse_override(&format!("{k}={v}")).unwrap())
        .collect();
    load_scene(&path, &overrides).unwrap()
}

/// The gripper's centre at `t_s`: the gantry's trace (`gantry.csv`'s rows, every 1 ms)
/// interpolated, in the gate plane.
pub fn gripper_at(scene: &Scene, trace: &[GantryRow], t_s: f64) -> [f64; 3] {
    let k = trace
        .iter()
        .position(|r| r.t_s > t_s)
        .unwrap_or(trace.len() - 1)
        .max(1);
    let (a, b) = (&trace[k - 1], &trace[k]);
    let w = ((t_s - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
    let lerp = |p: f64, q: f64| p + w * (q - p);
    [
        scene.gate.x_m,
        lerp(a.state.y_m, b.state.y_m),
        lerp(a.state.z_m, b.state.z_m),
    ]
}
