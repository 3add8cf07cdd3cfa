//! A batch of throws run in lockstep (one render submission per stage for all of them)
//! gives each throw exactly the outcome it has alone: its records, what its cameras
//! saw, its gantry's trace and its estimators' inputs. The batch holds throws that
//! differ where lockstep could mix them up: frames lost at different frame indices,
//! camera A bumped to a different pose in each throw, and under `replan` a lane per
//! estimator with its own gripper.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_bench::{ThrowOptions, render_geometry, run_throw_batch, run_throw_estimators};
use catchbench_recorded::params::estimator_of;
use catchbench_render::{BackendChoice, GpuContext, Renderer};
use catchbench_scene::EstimatorKind;

mod common;
use common::paper_scene;

#[test]
fn a_throw_s_outcome_does_not_depend_on_its_batch() {
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    let opts = ThrowOptions::STUDY;
    for policy in ["paper", "replan"] {
        let scene = paper_scene(&[
            ("gantry.policy", &format!("\"{policy}\"")),
            ("cameras.a.calibration", "\"ground_truth\""),
            ("cameras.a.drop_probability", "0.15"),
            ("cameras.a.bump_sd_mm", "0.5"),
        ]);
        let mut renderer = Renderer::new(&ctx, &render_geometry(&scene)).unwrap();
        let ests: Vec<_> = [EstimatorKind::Paper, EstimatorKind::Ekf]
            .into_iter()
            .map(|k| estimator_of(&scene, k))
            .collect();
        let seeds = [3, 4, 5];
        let batch = run_throw_batch(&scene, &seeds, &mut renderer, opts, &ests).unwrap();
        assert_eq!(batch.len(), seeds.len());
        for (together, &seed) in batch.iter().zip(&seeds) {
            let alone = run_throw_estimators(&scene, seed, &mut renderer, opts, &ests).unwrap();
            let what = format!("{policy}, seed {seed}");
            assert_eq!(together.records, alone.records, "{what}");
            assert_eq!(together.observations, alone.observations, "{what}");
            assert_eq!(together.gantry, alone.gantry, "{what}");
            assert_eq!(together.inputs, alone.inputs, "{what}");
        }
        // Three different throws, which lost frames at different indices: the lockstep
        // met a lost frame in one throw beside a tracked one in another.
        assert!(batch[0].records != batch[1].records && batch[1].records != batch[2].records);
        let lost: Vec<usize> = batch
            .iter()
            .map(|o| o.records[0].fault_events.frames_lost)
            .collect();
        assert!(
            lost.iter().any(|&n| n > 0),
            "{policy}: frames lost {lost:?}"
        );
        let missing = |o: &catchbench_bench::ThrowOutcome| {
            o.observations
                .iter()
                .filter(|r| r.camera == "a" && !r.detected)
                .map(|r| r.t_s.to_bits())
                .collect::<Vec<u64>>()
        };
        assert!(batch.windows(2).any(|w| missing(&w[0]) != missing(&w[1])));
    }
}
