//! The crate's error type.

/// Why an estimator could not give a prediction. Estimators never panic and never
/// return NaN: every failure is one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PredictError {
    /// No launch speed from the light barriers.
    #[error("no launch speed measured by the light barriers")]
    NoSpeed,
    /// The launch speed is not a positive finite number.
    #[error("launch speed {v0_m_s} m/s is not positive and finite")]
    InvalidSpeed {
        /// The measured speed, m/s.
        v0_m_s: f64,
    },
    /// Not enough detections for the estimate.
    #[error("{actual} detections, at least {required} required")]
    TooFewDetections {
        /// How many the estimator needs.
        required: usize,
        /// How many it got.
        actual: usize,
    },
    /// The ray meets the plane behind the camera's focal point.
    #[error("intersection behind the camera (line parameter {lambda}, must exceed 1)")]
    BehindCamera {
        /// The line parameter of eq. 12 (1 is the focal point).
        lambda: f64,
    },
    /// The ray is (nearly) parallel to the plane x = c.
    #[error("ray parallel to the plane x = c (direction x component {direction_x})")]
    ParallelRay {
        /// The x component of the unit ray direction.
        direction_x: f64,
    },
    /// The flight model never reaches the gripper plane.
    #[error(
        "ball never reaches the gripper plane {distance_m} m downrange within {max_flight_s} s"
    )]
    NeverReachesGripper {
        /// The gripper plane's distance from the launch point along X, m.
        distance_m: f64,
        /// The longest flight integrated, s.
        max_flight_s: f64,
    },
    /// A NaN or infinite input.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// Detection times are not strictly increasing.
    #[error("detection {index} at {t_s} s is not after the previous one")]
    UnorderedDetections {
        /// Index of the offending detection.
        index: usize,
        /// Its time, s.
        t_s: f64,
    },
    /// A detection was taken before the launch.
    #[error("detection at {t_s} s precedes the launch at {t_launch_s} s")]
    DetectionBeforeLaunch {
        /// The detection's time, s.
        t_s: f64,
        /// The launch time, s.
        t_launch_s: f64,
    },
    /// A model or estimator parameter is invalid.
    #[error("invalid parameter: {what}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
    },
    /// An estimator written outside this crate (a Python one, say) gave no prediction.
    #[error("{estimator}: {message}")]
    External {
        /// The estimator's name.
        estimator: String,
        /// Why, in its words.
        message: String,
    },
    /// The least-squares fit did not converge to a finite solution.
    #[error("fit did not converge after {iterations} iterations")]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
    },
}
