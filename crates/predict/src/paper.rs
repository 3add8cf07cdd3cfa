//! The paper's estimator (Section IV-C, IV-D), exactly.
//!
//! 1. Each detection at `t_i` gives a spatial position: the line of sight through its pixel
//!    meets the plane `x = W_x + s(t_i - t_launch)` (eq. 5-12), `s` from eq. 3 and the
//!    barrier speed `v0`.
//! 2. The flight projected on the XY plane is a straight line through the launch point
//!    `W`; its angle `xi = atan2(y - W_y, x - W_x)` comes from the last position (as in the
//!    paper) or, optionally, from all of them ([`AngleFit`]).
//! 3. Eq. 3 is integrated until `s` reaches the gripper plane `x_g` at `t_g`; the
//!    horizontal crossing is `y = W_y + tan(xi) (x_g - W_x)`.
//! 4. The vertical crossing integrates eq. 13 to `t_g`, starting from the gradient between
//!    the last two vertical positions ([`VerticalInit`] says how that gradient is read).

use catchbench_camera::Camera;

use crate::geometry::Geometry;
use crate::model::{MAX_FLIGHT_S, PaperFlight};
use crate::spatial::spatial_position;
use crate::{
    Estimator, Measurements, PositionEstimate, PredictError, Prediction, check_detections,
    check_finite, checked_inputs, launch_speed,
};

/// Default assumed pixel noise of a detection, px (for the reported sigmas only).
pub const DEFAULT_PIXEL_SIGMA_PX: f64 = 0.2;
/// Smallest downrange distance `x - W_x` of a position used for the launch angle, m.
/// Closer to the launch point the angle is undefined (the ray meets the plane at `W`).
pub const MIN_DOWNRANGE_M: f64 = 1e-3;
/// Pixel step of the central differences giving the reported sigmas, px.
const SIGMA_PIXEL_STEP_PX: f64 = 1e-3;
/// Detections the paper's estimator needs (two vertical positions for the gradient).
pub const PAPER_MIN_DETECTIONS: usize = 2;

/// How the launch angle xi in the XY plane is obtained from the positions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AngleFit {
    /// From the last position, as in the paper.
    #[default]
    Last,
    /// The mean of the angles of all positions.
    Mean,
    /// The least-squares slope of a line through `W`: `sum(dx dy) / sum(dx^2)`.
    LeastSquares,
}

/// How the paper's "gradient between the last two measured vertical positions" seeds eq. 13.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VerticalInit {
    /// The two-point gradient is the velocity at the midpoint time `(t1 + t2) / 2` (exact
    /// for a parabola, O(h^2) under drag). That velocity is carried to `t2` by eq. 13 and
    /// the integration starts from the last measured position `z2` at `t2`.
    #[default]
    SecantAtMidpoint,
    /// Starts at `t_mid` from `z_mid = (z1 + z2) / 2` with the gradient. `z_mid` lies
    /// `g h^2 / 8` below the true `z(t_mid)` (0.16 mm at 87 fps), so this is biased.
    MidpointMean,
    /// The literal reading: starts at `t2` from `z2` with the gradient as the velocity
    /// (which exceeds the true one at `t2` by `g h / 2`, about 56 mm/s at 87 fps: the
    /// crossing comes out millimetres high).
    LastPoint,
}

/// Parameters of the paper's estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperParams {
    /// The set-up (the paper uses the flight model, the launch point and the gripper
    /// plane; the barrier speed it reads as v_x(0), at the known launch time).
    pub geometry: Geometry,
    /// How the launch angle is fitted.
    pub angle_fit: AngleFit,
    /// How eq. 13 is seeded.
    pub vertical_init: VerticalInit,
    /// Assumed detection noise (standard deviation per pixel coordinate), px; used only for
    /// the reported sigmas.
    pub pixel_sigma_px: f64,
}

impl Default for PaperParams {
    /// The default [`Geometry`] (the paper's tennis-ball model, a 0.5 ms step, launch at
    /// the origin and the gripper plane 3 m downrange).
    fn default() -> Self {
        Self {
            geometry: Geometry::default(),
            angle_fit: AngleFit::default(),
            vertical_init: VerticalInit::default(),
            pixel_sigma_px: DEFAULT_PIXEL_SIGMA_PX,
        }
    }
}

impl PaperParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PredictError> {
        self.geometry.validate_flight()?;
        if !(self.pixel_sigma_px.is_finite() && self.pixel_sigma_px >= 0.0) {
            return Err(PredictError::InvalidParameter {
                what: "pixel_sigma_px",
            });
        }
        Ok(())
    }

    /// The integrators of the model.
    pub fn flight(&self) -> PaperFlight {
        self.geometry.flight()
    }
}

/// The paper's estimator (`"paper"`).
///
/// The reported sigmas propagate `pixel_sigma_px` of independent noise on every detection
/// pixel used through a central-difference Jacobian of the prediction (the linearised
/// model). They leave out the barrier speed's error and the model's own error (rho, c_w,
/// 3-D drag, turbulence), which usually dominate; they are a floor, not a total.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PaperEstimator {
    /// Its parameters.
    pub params: PaperParams,
}

/// The crossing of the gripper plane: (y, z, t_g).
type Crossing = (f64, f64, f64);

impl PaperEstimator {
    /// The estimator with these parameters.
    pub fn new(params: PaperParams) -> Self {
        Self { params }
    }

    /// The planes `x = c_i` (eq. 9-12) at the detection times.
    fn planes(&self, v0: f64, m: &Measurements) -> Vec<f64> {
        let flight = self.params.flight();
        let wx = self.params.geometry.launch_point_m[0];
        m.detections
            .iter()
            .map(|d| wx + flight.distance_at(v0, d.t_s - m.t_launch_s).0)
            .collect()
    }

    /// Eq. 5-12 for every detection: the spatial positions the estimate rests on.
    pub fn positions(
        &self,
        camera: &Camera,
        m: &Measurements,
    ) -> Result<Vec<PositionEstimate>, PredictError> {
        self.params.validate()?;
        let v0 = launch_speed(m)?;
        check_detections(m)?;
        let planes = self.planes(v0, m);
        m.detections
            .iter()
            .zip(&planes)
            .map(|(d, &c)| {
                Ok(PositionEstimate {
                    t_s: d.t_s,
                    p_m: spatial_position(camera, d.u_px, d.v_px, c)?,
                })
            })
            .collect()
    }

    /// tan(xi): the slope dy/dx of the flight's straight line in the XY plane through W.
    fn slope_xy(&self, positions: &[PositionEstimate]) -> Result<f64, PredictError> {
        let [wx, wy, _] = self.params.geometry.launch_point_m;
        let mut offsets = positions.iter().map(|p| (p.p_m[0] - wx, p.p_m[1] - wy));
        let slope = match self.params.angle_fit {
            AngleFit::Last => {
                let (dx, dy) = offsets.next_back().ok_or(PredictError::TooFewDetections {
                    required: 1,
                    actual: 0,
                })?;
                if dx < MIN_DOWNRANGE_M {
                    return Err(PredictError::InvalidParameter {
                        what: "last position too close to the launch point for an angle",
                    });
                }
                dy.atan2(dx).tan()
            }
            AngleFit::Mean => {
                let (sum, n) = offsets
                    .filter(|&(dx, _)| dx >= MIN_DOWNRANGE_M)
                    .fold((0.0, 0usize), |(s, n), (dx, dy)| (s + dy.atan2(dx), n + 1));
                if n == 0 {
                    return Err(PredictError::InvalidParameter {
                        what: "no position far enough from the launch point for an angle",
                    });
                }
                (sum / n as f64).tan()
            }
            AngleFit::LeastSquares => {
                let (sxy, sxx) = offsets.fold((0.0, 0.0), |(sxy, sxx), (dx, dy)| {
                    (sxy + dx * dy, sxx + dx * dx)
                });
                if sxx < MIN_DOWNRANGE_M * MIN_DOWNRANGE_M {
                    return Err(PredictError::InvalidParameter {
                        what: "positions too close to the launch point for an angle",
                    });
                }
                sxy / sxx
            }
        };
        if slope.is_finite() {
            Ok(slope)
        } else {
            Err(PredictError::NonFinite {
                what: "launch angle",
            })
        }
    }

    /// Eq. 13's start (t0, z0, vz0) from the last two positions.
    fn vertical_start(&self, p1: &PositionEstimate, p2: &PositionEstimate) -> (f64, f64, f64) {
        let flight = self.params.flight();
        let (t1, z1, t2, z2) = (p1.t_s, p1.p_m[2], p2.t_s, p2.p_m[2]);
        let gradient = (z2 - z1) / (t2 - t1);
        let t_mid = 0.5 * (t1 + t2);
        match self.params.vertical_init {
            VerticalInit::SecantAtMidpoint => {
                let (_, vz2) = flight.vertical_at(0.0, gradient, t_mid, t2);
                (t2, z2, vz2)
            }
            VerticalInit::MidpointMean => (t_mid, 0.5 * (z1 + z2), gradient),
            VerticalInit::LastPoint => (t2, z2, gradient),
        }
    }

    /// `t_g`: when eq. 3's flight distance reaches the gripper plane.
    fn gripper_time(&self, v0: f64, t_launch_s: f64) -> Result<f64, PredictError> {
        let distance_m =
            self.params.geometry.gripper_plane_x_m - self.params.geometry.launch_point_m[0];
        self.params
            .flight()
            .time_to_distance(v0, distance_m)
            .map(|dt| t_launch_s + dt)
            .ok_or(PredictError::NeverReachesGripper {
                distance_m,
                max_flight_s: MAX_FLIGHT_S,
            })
    }

    /// The crossing (y, z) at `t_g` from the positions (at least two).
    fn crossing(&self, positions: &[PositionEstimate], t_g: f64) -> Result<Crossing, PredictError> {
        let n = positions.len();
        if n < PAPER_MIN_DETECTIONS {
            return Err(PredictError::TooFewDetections {
                required: PAPER_MIN_DETECTIONS,
                actual: n,
            });
        }
        let [wx, wy, _] = self.params.geometry.launch_point_m;
        let slope = self.slope_xy(positions)?;
        let y = wy + slope * (self.params.geometry.gripper_plane_x_m - wx);
        let (t0, z0, vz0) = self.vertical_start(&positions[n - 2], &positions[n - 1]);
        let (z, _) = self.params.flight().vertical_at(z0, vz0, t0, t_g);
        Ok((y, z, t_g))
    }

    /// Sigmas of (y, z) from `pixel_sigma_px` on the pixels that influence the estimate.
    fn sigmas(
        &self,
        camera: &Camera,
        m: &Measurements,
        planes: &[f64],
        positions: &[PositionEstimate],
        t_g: f64,
    ) -> Result<(f64, f64), PredictError> {
        let sigma = self.params.pixel_sigma_px;
        if sigma == 0.0 {
            return Ok((0.0, 0.0));
        }
        let n = positions.len();
        let first = match self.params.angle_fit {
            AngleFit::Last => n - PAPER_MIN_DETECTIONS,
            AngleFit::Mean | AngleFit::LeastSquares => 0,
        };
        let (mut var_y, mut var_z) = (0.0, 0.0);
        let mut work = positions.to_vec();
        for j in first..n {
            let d = &m.detections[j];
            for axis in 0..2 {
                let mut eval = |delta: f64| -> Result<Crossing, PredictError> {
                    let (u, v) = if axis == 0 {
                        (d.u_px + delta, d.v_px)
                    } else {
                        (d.u_px, d.v_px + delta)
                    };
                    work[j].p_m = spatial_position(camera, u, v, planes[j])?;
                    let out = self.crossing(&work, t_g);
                    work[j] = positions[j];
                    out
                };
                let plus = eval(SIGMA_PIXEL_STEP_PX)?;
                let minus = eval(-SIGMA_PIXEL_STEP_PX)?;
                let jy = (plus.0 - minus.0) / (2.0 * SIGMA_PIXEL_STEP_PX);
                let jz = (plus.1 - minus.1) / (2.0 * SIGMA_PIXEL_STEP_PX);
                var_y += jy * jy;
                var_z += jz * jz;
            }
        }
        Ok((sigma * var_y.sqrt(), sigma * var_z.sqrt()))
    }

    /// Where the ball is expected at time `t_s` (for the tracker's radius / ROI hint).
    ///
    /// x from eq. 3's `s(t)`. With two or more detections: y on the straight XY line
    /// through W and the positions ([`AngleFit`]); z by eq. 13 from the last two positions.
    /// With fewer: along `nominal_dir` (any length, positive x) from W, with y on the
    /// straight line and z by eq. 13 from W at the launch with `v_z = v0 dir_z / dir_x`.
    pub fn expected_position(
        &self,
        camera: &Camera,
        m: &Measurements,
        t_s: f64,
        nominal_dir: [f64; 3],
    ) -> Result<[f64; 3], PredictError> {
        self.params.validate()?;
        let v0 = launch_speed(m)?;
        check_detections(m)?;
        check_finite(&[t_s], "t_s")?;
        let flight = self.params.flight();
        let [wx, wy, wz] = self.params.geometry.launch_point_m;
        let (s, _) = flight.distance_at(v0, t_s - m.t_launch_s);
        let x = wx + s;
        let out = if m.detections.len() >= PAPER_MIN_DETECTIONS {
            let positions = self.positions(camera, m)?;
            let n = positions.len();
            let slope = self.slope_xy(&positions)?;
            let (t0, z0, vz0) = self.vertical_start(&positions[n - 2], &positions[n - 1]);
            let (z, _) = flight.vertical_at(z0, vz0, t0, t_s);
            [x, wy + slope * s, z]
        } else {
            check_finite(&nominal_dir, "nominal_dir")?;
            let [dx, dy, dz] = nominal_dir;
            if dx.is_nan() || dx <= 0.0 {
                return Err(PredictError::InvalidParameter {
                    what: "nominal_dir must point downrange (positive x)",
                });
            }
            let (z, _) = flight.vertical_at(wz, v0 * dz / dx, m.t_launch_s, t_s);
            [x, wy + dy / dx * s, z]
        };
        check_finite(&out, "expected position")?;
        Ok(out)
    }
}

impl Estimator for PaperEstimator {
    fn name(&self) -> &'static str {
        "paper"
    }

    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError> {
        self.params.validate()?;
        let v0 = checked_inputs(m, PAPER_MIN_DETECTIONS)?;
        let planes = self.planes(v0, m);
        let positions = m
            .detections
            .iter()
            .zip(&planes)
            .map(|(d, &c)| {
                Ok(PositionEstimate {
                    t_s: d.t_s,
                    p_m: spatial_position(camera, d.u_px, d.v_px, c)?,
                })
            })
            .collect::<Result<Vec<_>, PredictError>>()?;
        let t_g = self.gripper_time(v0, m.t_launch_s)?;
        let (y, z, t_g) = self.crossing(&positions, t_g)?;
        let (sigma_y, sigma_z) = self.sigmas(camera, m, &planes, &positions, t_g)?;
        check_finite(&[y, z, t_g, sigma_y, sigma_z], "prediction")?;
        Ok(Prediction {
            y_m: y,
            z_m: z,
            t_g_s: t_g,
            sigma_y_m: sigma_y,
            sigma_z_m: sigma_z,
            positions,
        })
    }
}
