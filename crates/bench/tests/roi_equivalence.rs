//! Rendering only the tracker's search window must not change what the tracker sees:
//! the renderer's noise is keyed by sensor pixel, so a window is an exact crop of the
//! full frame, and the tracker reads no pixel outside it. The same throw rendered both
//! ways must give byte-identical records and detections (with noise on).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::{ThrowOptions, render_geometry, run_throw};
use catchbench_render::{BackendChoice, GpuContext, Renderer};
use catchbench_scene::load_scene;

#[test]
fn window_rendering_equals_full_frames() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let scene = load_scene(&path, &[]).unwrap();
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    let mut renderer = Renderer::new(&ctx, &render_geometry(&scene)).unwrap();
    for seed in [11_u64, 12] {
        let base = ThrowOptions {
            keep_frames: false,
            frames_until_pass: false,
            render_roi: false,
        };
        let full = run_throw(&scene, seed, &mut renderer, base).unwrap();
        let roi = run_throw(
            &scene,
            seed,
            &mut renderer,
            ThrowOptions {
                render_roi: true,
                ..base
            },
        )
        .unwrap();
        assert!(
            full.record().unwrap().frames_detected >= 10,
            "{:?}",
            full.record()
        );
        assert_eq!(
            serde_json::to_string(&full.records).unwrap(),
            serde_json::to_string(&roi.records).unwrap(),
            "seed {seed}"
        );
        assert_eq!(full.observations, roi.observations, "seed {seed}");
    }
}
