//! The crate's error type.

/// Everything that can go wrong obtaining a device or rendering a batch.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter for the requested backends (typically: no Vulkan driver installed).
    #[error("no wgpu adapter found for backends {backends}: {hint}")]
    NoAdapter {
        /// The backends that were tried, as wgpu names them.
        backends: String,
        /// How to fix it.
        hint: String,
    },
    /// `CATCHBENCH_WGPU_BACKEND` holds something other than `vulkan`, `gl` or `auto`.
    #[error("CATCHBENCH_WGPU_BACKEND={value:?} is not one of vulkan, gl, auto")]
    InvalidBackend {
        /// The value found.
        value: String,
    },
    /// The adapter refused to create a device.
    #[error("requesting a device from adapter {adapter:?} failed")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's error.
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// wgpu reported a validation or out-of-memory error.
    #[error("wgpu error while {during}: {message}")]
    Gpu {
        /// What the renderer was doing.
        during: &'static str,
        /// wgpu's message.
        message: String,
    },
    /// Waiting for the GPU failed or timed out.
    #[error("waiting for the GPU failed")]
    Poll {
        /// wgpu's error.
        #[source]
        source: wgpu::PollError,
    },
    /// Mapping the readback buffer failed.
    #[error("mapping the readback buffer failed: {message}")]
    BufferMap {
        /// What went wrong.
        message: String,
    },
    /// The request's ROI does not lie on the camera's sensor.
    #[error(
        "request {index}: ROI {width}x{height} at ({x0}, {y0}) is not inside the \
         {sensor_width}x{sensor_height} sensor"
    )]
    RoiOutOfSensor {
        /// Index of the request in the batch.
        index: usize,
        /// ROI left column.
        x0: u32,
        /// ROI top row.
        y0: u32,
        /// ROI width.
        width: u32,
        /// ROI height.
        height: u32,
        /// Sensor width.
        sensor_width: u32,
        /// Sensor height.
        sensor_height: u32,
    },
    /// Too many ball samples in one request.
    #[error("request {index} has {actual} ball samples, at most {max} are supported")]
    TooManySamples {
        /// Index of the request in the batch.
        index: usize,
        /// Samples given.
        actual: usize,
        /// The limit ([`crate::MAX_BALL_SAMPLES`]).
        max: usize,
    },
    /// Too many boxes in the scene.
    #[error("the scene has {actual} boxes, at most {max} are supported")]
    TooManyBoxes {
        /// Boxes given.
        actual: usize,
        /// The limit ([`crate::MAX_BOXES`]).
        max: usize,
    },
    /// A batch too large for one dispatch or one buffer.
    #[error("batch of {frames} frames and {bytes} output bytes exceeds the device's limits")]
    BatchTooLarge {
        /// Frames in the batch.
        frames: usize,
        /// Output bytes needed.
        bytes: u64,
    },
    /// A non-finite or out-of-range parameter.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The embedded ball texture could not be decoded.
    #[error("decoding the embedded ball texture failed")]
    Texture {
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// Building a frame from the readback failed (a bug).
    #[error("building the frame failed")]
    Frame {
        /// The frame's error.
        #[from]
        source: catchbench_camera::FrameError,
    },
    /// Reading or writing a PNG failed.
    #[error("PNG I/O on {path}")]
    Png {
        /// The file.
        path: std::path::PathBuf,
        /// The codec's error.
        #[source]
        source: image::ImageError,
    },
}
