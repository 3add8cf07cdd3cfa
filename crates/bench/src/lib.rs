//! The closed loop of one throw: the rapier world flies the ball, the light barriers
//! time it, camera A's frames are rendered with wgpu, the tracker finds the ball in
//! them, the predictor computes the interception point at the deadline, the gantry
//! moves under its limits, and the verdict is taken when the ball crosses the plane.
//!
//! This crate is the only one that sees everything: it keeps the ground truth for the
//! records and the verdict, and hands each stage only what its real counterpart would see (ARCHITECTURE.md).

mod annotate;
mod budget;
pub mod calib_cache;
mod calibration;
mod camera_b;
mod camera_file;
mod check;
mod faults;
mod measurements;
mod misses;
mod output;
mod perf;
mod range;
mod registry;
#[cfg(feature = "rerun")]
mod rerun_log;
mod rng;
mod setup;
mod snapshot;
mod study;
mod throw;
mod track;
mod user_csv;

pub use annotate::write_annotated_png;
pub use budget::{Budget, BudgetRow, Paired, PredictionErrors, Source, run_budget, sources};
pub use calibration::{
    BoardSpec, CalibrationReport, CameraDifference, ImageCalibration, WORLD_VIEWS_COLUMNS,
    calibrate_camera_a, calibrate_camera_a_with, calibrate_from_images, camera_a_for_loop,
    camera_file_text, camera_toml, detect_corners_in, read_camera_toml, read_world_views,
};
pub use camera_b::expected_passage_s;
pub use camera_file::{
    CameraFormat, PixelIntrinsics, is_yaml, opencv_yaml, parse_camera_yaml, read_camera_file,
    ros_yaml,
};
/// The frame types camera B's detector takes, for callers without the camera crate.
pub use catchbench_camera::{Frame, Roi};
pub use check::dry_run;
pub use faults::FaultEvents;
#[cfg(feature = "parquet")]
pub use measurements::write_measurements_parquet;
pub use measurements::{
    DETECTIONS_PARQUET, MEASUREMENTS_FILE, MEASUREMENTS_PARQUET, SETUP_FILE, SavedDetection,
    SavedMeasurements, SavedSetup, SavedTruth, TRUTH_FILE, TRUTH_PARQUET, copy_measurement_setup,
    measurement_sidecars, scene_file, score, write_measurement_setup,
};
pub use misses::keep_misses;
pub use output::{
    GANTRY_HEADER, GIF_SLOW_MOTION, OBSERVATIONS_HEADER, TRAJECTORY_HEADER, write_outputs,
    write_throw_views,
};
pub use perf::{PerfReport, run_perf};
pub use range::{
    MeanSd, MeasurementSummary, ObservedPassage, PASSAGES_HEADER, PASSAGES_OBSERVED_HEADER,
    Passage, RangeSummary, range_experiment, write_range,
};
pub use registry::{EstimatorFactory, EstimatorRegistry};
#[cfg(feature = "rerun")]
pub use rerun_log::{RERUN_TIMELINE, write_rerun};
pub use rng::{Stream, stream, throw_seed};
pub use setup::{render_geometry, sensor_model, tracker_params};
pub use snapshot::{CameraId, FrameTruth, render_snapshot};
pub use study::{BenchRunner, report_index, row, scene_digest};
pub use throw::{
    EstimatorInputs, GantryRow, MissReason, ObservationRow, PhysicsThrow, StageTimes, ThrowOptions,
    ThrowOutcome, ThrowRecord, ball_samples, ekf_params, estimator_of, frame_times, physics_throw,
    run_throw, run_throw_estimators,
};

pub use track::{
    FrameFile, IMAGE_EXTENSIONS, RadiusHint, Skipped, TIMES_COLUMNS, TrackOptions, TrackOutcome,
    TrackRow, detections_csv, frame_files, is_image, parse_times_csv, read_grey, read_grey_image,
    read_times_csv, time_from_name, track_frames, write_detections,
};
pub use user_csv::{CsvRow, UserCsv};

/// Errors of the closed loop.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Rendering failed (including: no GPU adapter).
    #[error(transparent)]
    Render(#[from] catchbench_render::RenderError),
    /// The world could not be simulated.
    #[error(transparent)]
    Physics(#[from] catchbench_physics::PhysicsError),
    /// The tracker rejected its input.
    #[error(transparent)]
    Vision(#[from] catchbench_vision::VisionError),
    /// The scene cannot be turned into a world.
    #[error("scene `{scene}`: {reason}")]
    Scene {
        /// Scene name.
        scene: String,
        /// What is wrong.
        reason: String,
    },
    /// Writing the outputs failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A scene file or override is invalid.
    #[error(transparent)]
    SceneFile(#[from] catchbench_scene::SceneError),
    /// A study failed.
    #[error(transparent)]
    Study(#[from] catchbench_study::StudyError),
    /// Camera calibration failed.
    #[error("camera calibration: {0}")]
    Calibration(String),
    /// A user's input file or flag is unusable (the CLI's exit status 2).
    #[error("{what}: {reason}")]
    Input {
        /// The file or flag.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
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
