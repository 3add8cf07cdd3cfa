//! The calibration's error type.

/// Everything that can go wrong in corner detection, Zhang's method and PnP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibError {
    /// The board description is unusable.
    #[error(
        "board of {cols}x{rows} squares of {square_m} m is unusable: it needs at least \
         3x3 squares and a finite, positive square size"
    )]
    InvalidBoard {
        /// Squares along the board's x axis.
        cols: u32,
        /// Squares along the board's y axis.
        rows: u32,
        /// Side of a square, metres.
        square_m: f64,
    },
    /// A board's world pose is unusable.
    #[error("board pose is unusable: {reason}")]
    InvalidBoardPose {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The image buffer does not match its size.
    #[error("image holds {actual} pixels, a {width}x{height} image needs {expected}")]
    ImageSize {
        /// Image width, px.
        width: usize,
        /// Image height, px.
        height: usize,
        /// Pixels needed.
        expected: usize,
        /// Pixels present.
        actual: usize,
    },
    /// The checkerboard's full grid of inner corners was not found.
    #[error("checkerboard not found: best grid had {found} of {expected} inner corners")]
    PatternNotFound {
        /// Corners of the largest consistent grid found.
        found: usize,
        /// Inner corners of the board.
        expected: usize,
    },
    /// The board looks the same turned by 180°, so it cannot anchor a world pose.
    #[error(
        "a board of {cols}x{rows} squares looks the same turned by 180 degrees: its views \
         cannot anchor the world pose (one of cols and rows must be even, the other odd)"
    )]
    AmbiguousWorldBoard {
        /// Squares along the board's x axis.
        cols: u32,
        /// Squares along the board's y axis.
        rows: u32,
    },
    /// The whole board was not in the image: its grid runs into the image's edge.
    #[error(
        "board cut by the image's edge: {found} of {expected} inner corners inside, the \
         grid runs on past the border"
    )]
    BoardCutByEdge {
        /// Corners of the largest consistent grid found.
        found: usize,
        /// Inner corners of the board.
        expected: usize,
    },
    /// A view does not hold one image point per inner corner.
    #[error("view {view} holds {actual} image points, the board has {expected} inner corners")]
    CornerCount {
        /// Index of the view.
        view: usize,
        /// Inner corners of the board.
        expected: usize,
        /// Points given.
        actual: usize,
    },
    /// An image point is not finite.
    #[error("view {view}, point {point} is not finite")]
    NonFinitePoint {
        /// Index of the view.
        view: usize,
        /// Index of the point.
        point: usize,
    },
    /// Too few views for the requested estimate.
    #[error("{what} needs at least {required} views, {actual} given")]
    TooFewViews {
        /// What needs them.
        what: &'static str,
        /// Views needed.
        required: usize,
        /// Views given.
        actual: usize,
    },
    /// The index of the world-pose view is not a view.
    #[error("world view {index} is not one of the {views} views")]
    WorldViewOutOfRange {
        /// Index given.
        index: usize,
        /// Views given.
        views: usize,
    },
    /// The sensor geometry is unusable.
    #[error("sensor {width_px}x{height_px} px with pitch {pixel_pitch_m} m is unusable")]
    InvalidSensor {
        /// Width, px.
        width_px: u32,
        /// Height, px.
        height_px: u32,
        /// Pixel pitch, metres.
        pixel_pitch_m: f64,
    },
    /// The lens model refused (e.g. a model the renderer cannot carry).
    #[error(transparent)]
    Lens(#[from] catchbench_camera::LensError),
    /// A linear estimate is degenerate (e.g. all views parallel to the sensor).
    #[error("degenerate configuration: {what}")]
    Degenerate {
        /// Which estimate failed and why.
        what: &'static str,
    },
}
