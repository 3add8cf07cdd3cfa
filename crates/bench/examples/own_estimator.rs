//! An estimator of your own in a study: `paper` given only the last five detections,
//! run beside the built-in `paper` on the very same throws (a paired comparison).
//!
//! `cargo run --release -p catchbench-bench --example own_estimator -- SCENE OUT [THROWS]`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_bench::{BenchRunner, scene_digest};
use catchbench_camera::Camera;
use catchbench_predict::{Estimator, Measurements, PredictError, Prediction};
use catchbench_recorded::params::estimator_of;
use catchbench_recorded::registry::EstimatorRegistry;
use catchbench_scene::{EstimatorKind, Scene};
use catchbench_study::{RunOptions, StudySpec, run_study, sweep_points};

struct LastFive(Box<dyn Estimator>);

impl Estimator for LastFive {
    fn name(&self) -> &'static str {
        "paper-last5"
    }
    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError> {
        let detections = &m.detections[m.detections.len().saturating_sub(5)..];
        self.0.predict(camera, &Measurements { detections, ..*m })
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (scene, out) = (args[1].as_ref(), std::path::Path::new(&args[2]));
    let mut registry = EstimatorRegistry::builtin();
    registry.register("paper-last5", |s: &Scene| {
        Box::new(LastFive(estimator_of(s, EstimatorKind::Paper)))
    });
    let ctx = catchbench_render::GpuContext::new_blocking(Default::default()).expect("a GPU");
    let points = sweep_points(&[]).expect("no sweep");
    let runner = BenchRunner::new(ctx, scene, &[], false, &points)
        .expect("the scene")
        .with_registry(registry);
    let spec = StudySpec {
        seed: 1,
        throws: args.get(3).map_or(20, |t| t.parse().expect("THROWS")),
        sweeps: Vec::new(),
        estimators: vec!["paper".to_owned(), "paper-last5".to_owned()],
        scene_digest: scene_digest(runner.scenes()).expect("the scene"),
        code_version: env!("CARGO_PKG_VERSION").to_owned(),
    };
    let outcome = run_study(&spec, &RunOptions::default(), out, &runner).expect("the study");
    for g in &outcome.summary.groups {
        println!("{}: {} of {} caught", g.estimator, g.caught, g.throws);
    }
}
