//! The crate's one error type.

use std::path::PathBuf;

use catchbench_camera::Roi;

/// Everything that can go wrong in the tracker, its image steps and the PGM loader.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// The frame's ROI does not lie on the sensor the tracker was built for.
    #[error(
        "frame ROI ({x0}, {y0}) {width}x{height} does not fit the tracker's \
         {sensor_width}x{sensor_height} sensor"
    )]
    FrameOutsideSensor {
        /// Left column of the frame ROI.
        x0: u32,
        /// Top row of the frame ROI.
        y0: u32,
        /// Frame ROI width.
        width: u32,
        /// Frame ROI height.
        height: u32,
        /// Sensor width the tracker was built for.
        sensor_width: u32,
        /// Sensor height the tracker was built for.
        sensor_height: u32,
    },
    /// A frame's pixel buffer does not match its ROI.
    #[error("{which} holds {actual} pixels, its {width}x{height} ROI needs {expected}")]
    FrameSize {
        /// "frame" or "background".
        which: &'static str,
        /// ROI width.
        width: u32,
        /// ROI height.
        height: u32,
        /// Pixels the ROI needs.
        expected: usize,
        /// Pixels present.
        actual: usize,
    },
    /// The background does not cover the frame's ROI.
    #[error("background ROI {background:?} does not cover the frame ROI {frame:?}")]
    BackgroundDoesNotCover {
        /// The frame's ROI.
        frame: Roi,
        /// The background's ROI.
        background: Roi,
    },
    /// The predicted radius is not a usable number of pixels.
    #[error("hint radius {radius_px} px is not finite and in (0, {max_px}]")]
    InvalidRadius {
        /// The radius given.
        radius_px: f64,
        /// Largest radius accepted (the sensor's smaller half-size).
        max_px: f64,
    },
    /// The predicted centre is not finite.
    #[error("hint centre ({u_px}, {v_px}) px is not finite")]
    InvalidCenter {
        /// Column coordinate given.
        u_px: f64,
        /// Row coordinate given.
        v_px: f64,
    },
    /// A tracker parameter is out of its range.
    #[error("tracker parameter {name} = {value} is out of range: {expected}")]
    InvalidParam {
        /// Field of `TrackerParams`.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must lie in.
        expected: &'static str,
    },
    /// A caller-allocated buffer of an image step is too small.
    #[error("{name} buffer holds {actual} elements, a {width}x{height} image needs {expected}")]
    BufferSize {
        /// Which buffer.
        name: &'static str,
        /// Image width.
        width: usize,
        /// Image height.
        height: usize,
        /// Elements needed.
        expected: usize,
        /// Elements present.
        actual: usize,
    },
    /// A file could not be read or written.
    #[error("cannot access {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A file is not a valid binary PGM.
    #[error("{path} is not a valid binary PGM (P5, maxval <= 255): {reason}")]
    Pgm {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

/// Checks that a buffer holds at least `width * height` elements.
pub(crate) fn check_len(
    name: &'static str,
    actual: usize,
    width: usize,
    height: usize,
) -> Result<(), VisionError> {
    let expected = width.saturating_mul(height);
    if actual < expected {
        Err(VisionError::BufferSize {
            name,
            width,
            height,
            expected,
            actual,
        })
    } else {
        Ok(())
    }
}
