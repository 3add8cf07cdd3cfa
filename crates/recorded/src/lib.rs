//! What catchbench does with recorded data, without a GPU and without the rapier world:
//! the tracker on a user's frames (`catchbench track`), camera calibration from a user's
//! images of a checkerboard (`catchbench calibrate --images`), camera files
//! (`CAMERA.toml`, OpenCV's and ROS's YAML), the CSVs users write, and the tracker's and
//! the estimators' parameters from a scene, which the simulated loop
//! (`catchbench-bench`) builds through the same functions.

pub mod calibration;
pub mod camera_file;
pub mod params;
pub mod registry;
pub mod track;
pub mod user_csv;

/// Errors of the recorded-data paths.
#[derive(Debug, thiserror::Error)]
pub enum RecordedError {
    /// The tracker rejected its input.
    #[error(transparent)]
    Vision(#[from] catchbench_vision::VisionError),
    /// A scene or camera file is invalid.
    #[error(transparent)]
    SceneFile(#[from] catchbench_scene::SceneError),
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
    /// Writing an output failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}
