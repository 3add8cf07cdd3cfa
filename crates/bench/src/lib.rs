//! The closed loop of one throw: the rapier world flies the ball, the light barriers
//! time it, camera A's frames are rendered with wgpu, the tracker finds the ball in
//! them, the predictor computes the interception point at the deadline, the gantry
//! moves under its limits, and the verdict is taken when the ball crosses the plane.
//!
//! This crate is the only one that sees everything: it keeps the ground truth for the
//! records and the verdict, and hands each stage only what its real counterpart would see (ARCHITECTURE.md).

mod annotate;
mod ball_set;
mod blame;
mod budget;
pub mod calib_cache;
mod calibration;
mod camera_b;
mod check;
mod faults;
mod measurements;
mod misses;
mod observer;
mod output;
mod perf;
mod range;
mod record;
#[cfg(feature = "rerun")]
mod rerun_log;
mod score;
mod setup;
mod snapshot;
mod study;
mod throw;

pub use annotate::write_annotated_png;
pub use budget::{Budget, BudgetRow, Paired, PredictionErrors, Source, run_budget, sources};
pub use calibration::{
    CalibrationReport, calibrate_camera_a, calibrate_camera_a_with, camera_a_for_loop,
};
pub use camera_b::expected_passage_s;
pub use check::dry_run;
pub use faults::FaultEvents;
#[cfg(feature = "parquet")]
pub use measurements::write_measurements_parquet;
pub use measurements::{
    DETECTIONS_PARQUET, MEASUREMENTS_FILE, MEASUREMENTS_PARQUET, SETUP_FILE, SavedDetection,
    SavedMeasurements, SavedSetup, SavedTruth, TRUTH_FILE, TRUTH_PARQUET, copy_measurement_setup,
    measurement_sidecars, scene_file,
};
pub use misses::keep_misses;
pub use output::{
    GANTRY_HEADER, GIF_SLOW_MOTION, OBSERVATION_CAMERA, OBSERVATIONS_HEADER, TRAJECTORY_HEADER,
    observation_cells, write_outputs, write_throw_views,
};
pub use perf::{PerfReport, run_perf};
pub use range::{
    MeanSd, MeasurementSummary, ObservedPassage, PASSAGES_HEADER, PASSAGES_OBSERVED_HEADER,
    Passage, RangeSummary, range_experiment, write_range,
};
#[cfg(feature = "rerun")]
pub use rerun_log::{RERUN_TIMELINE, write_rerun};
pub use score::score;
pub use setup::{ball_exposure, render_geometry, sensor_model};
pub use snapshot::{CameraId, FrameTruth, render_snapshot};
pub use study::{
    BenchRunner, STUDY_BATCH, report_index, row, scene_digest, write_measurement_setup,
};
pub use throw::{
    EstimatorInputs, GantryRow, MissReason, ObservationRow, PhysicsThrow, StageTimes, ThrowOptions,
    ThrowOutcome, ThrowRecord, frame_times, physics_throw, run_throw, run_throw_batch,
    run_throw_estimators,
};

/// Errors of the closed loop.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Rendering failed (including: no GPU adapter).
    #[error(transparent)]
    Render(#[from] catchbench_render::RenderError),
    /// The world could not be simulated.
    #[error(transparent)]
    Physics(#[from] catchbench_physics::PhysicsError),
    /// The scene cannot be turned into a world.
    #[error("scene `{scene}`: {reason}")]
    Scene {
        /// Scene name.
        scene: String,
        /// What is wrong.
        reason: String,
    },
    /// A study failed.
    #[error(transparent)]
    Study(#[from] catchbench_study::StudyError),
    /// A user's file or flag, an output that cannot be written, the calibration or the
    /// tracker failed (the same errors as the recorded-data paths').
    #[error(transparent)]
    Recorded(#[from] catchbench_recorded::RecordedError),
    /// Serialising a record failed.
    #[error("cannot serialise {what}: {source}")]
    Json {
        /// What was being written.
        what: &'static str,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
}

impl From<catchbench_scene::SceneError> for BenchError {
    fn from(e: catchbench_scene::SceneError) -> Self {
        Self::Recorded(e.into())
    }
}

impl From<catchbench_vision::VisionError> for BenchError {
    fn from(e: catchbench_vision::VisionError) -> Self {
        Self::Recorded(e.into())
    }
}
