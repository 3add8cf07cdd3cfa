//! 8-bit grey frames with their sim-clock timestamp and region of interest.

/// A rectangular region of interest on the sensor, in whole pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Roi {
    /// Left column of the ROI on the sensor.
    pub x0: u32,
    /// Top row of the ROI on the sensor.
    pub y0: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Roi {
    /// The full sensor.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            width,
            height,
        }
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True if the ROI has no pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Errors building a frame.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FrameError {
    /// The pixel buffer does not match the ROI.
    #[error("frame buffer holds {actual} bytes, the {width}x{height} ROI needs {expected}")]
    SizeMismatch {
        /// ROI width.
        width: u32,
        /// ROI height.
        height: u32,
        /// Bytes expected.
        expected: usize,
        /// Bytes given.
        actual: usize,
    },
}

/// An 8-bit monochrome frame: row-major pixels of `roi`, with the exposure mid-time.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Name of the camera that took it ("a", "b").
    pub camera: String,
    /// Exposure mid-time on the sim clock, seconds.
    pub t_mid_s: f64,
    /// The sensor region the pixels cover.
    pub roi: Roi,
    /// Row-major 8-bit grey values, `roi.width * roi.height` of them.
    pub pixels: Vec<u8>,
}

impl Frame {
    /// Builds a frame, checking that the buffer matches the ROI.
    pub fn new(camera: &str, t_mid_s: f64, roi: Roi, pixels: Vec<u8>) -> Result<Self, FrameError> {
        if pixels.len() != roi.len() {
            return Err(FrameError::SizeMismatch {
                width: roi.width,
                height: roi.height,
                expected: roi.len(),
                actual: pixels.len(),
            });
        }
        Ok(Self {
            camera: camera.to_owned(),
            t_mid_s,
            roi,
            pixels,
        })
    }

    /// Pixel value at ROI-local coordinates, or `None` outside.
    pub fn get(&self, x: u32, y: u32) -> Option<u8> {
        if x < self.roi.width && y < self.roi.height {
            self.pixels
                .get(y as usize * self.roi.width as usize + x as usize)
                .copied()
        } else {
            None
        }
    }
}
