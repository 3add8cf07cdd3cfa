//! What every estimator knows of the set-up before the throw: the flight model, where
//! the launch is, where the gripper plane is, and where the light barriers sit. The
//! `paper`, `lsq` and `ekf` estimators each embed one [`Geometry`]; the bench builds it
//! once from the scene.

use crate::model::{DEFAULT_RK4_STEP_S, FlightModel, PaperFlight, TENNIS_BALL_RADIUS_M};
use crate::{Measurements, PredictError, check_finite, first_problem};

/// The paper's throw distance (Section I: 3 m), the default gripper plane, m.
pub const DEFAULT_GRIPPER_PLANE_X_M: f64 = 3.0;
/// Default distance along X from the launch point to the first light barrier, m (paper
/// Section IV-A: the barriers sit 200-300 mm after release).
pub const DEFAULT_BARRIER_FIRST_M: f64 = 0.2;
/// Default spacing of the two light barriers, m (eq. 2: 100 mm).
pub const DEFAULT_BARRIER_SPACING_M: f64 = 0.1;
/// Default SD of the barrier speed, m/s (0.1 m over ~10 ms: a 50 us timing error).
pub const DEFAULT_V0_SIGMA_M_S: f64 = 0.05;

/// The set-up as the estimators know it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// The object and the air (eq. 3, 4, 13).
    pub model: FlightModel,
    /// RK4 step, s.
    pub rk4_step_s: f64,
    /// The launch point W, world coordinates, m.
    pub launch_point_m: [f64; 3],
    /// X of the gripper plane, m.
    pub gripper_plane_x_m: f64,
    /// Radius of the object, m: a beam breaks when the leading surface reaches it, with
    /// the centre `object_radius_m` short of the beam.
    pub object_radius_m: f64,
    /// Distance along X from the launch point to the first barrier, m.
    pub barrier_first_m: f64,
    /// Spacing of the barriers, m.
    pub barrier_spacing_m: f64,
    /// SD of the barrier speed, m/s (the weight `lsq` and `ekf` give it).
    pub v0_sigma_m_s: f64,
    /// The barrier speed is the mean v_x between the beams (true) or v_x(0) (false, the
    /// paper's reading, which `paper` always takes).
    pub v0_is_barrier_mean: bool,
    /// Anchor the launch time on the first barrier's reading, when there is one
    /// ([`Measurements::anchored_on_barrier`]); false: the known launch time. `paper`
    /// always uses the known launch time, as printed.
    pub anchor_on_barrier: bool,
}

impl Default for Geometry {
    /// The paper's tennis-ball model, a 0.5 ms step, launch at the origin, the gripper
    /// plane 3 m downrange, and the barriers 200 and 300 mm after release.
    fn default() -> Self {
        Self {
            model: FlightModel::paper_tennis_ball(),
            rk4_step_s: DEFAULT_RK4_STEP_S,
            launch_point_m: [0.0; 3],
            gripper_plane_x_m: DEFAULT_GRIPPER_PLANE_X_M,
            object_radius_m: TENNIS_BALL_RADIUS_M,
            barrier_first_m: DEFAULT_BARRIER_FIRST_M,
            barrier_spacing_m: DEFAULT_BARRIER_SPACING_M,
            v0_sigma_m_s: DEFAULT_V0_SIGMA_M_S,
            v0_is_barrier_mean: true,
            anchor_on_barrier: true,
        }
    }
}

impl Geometry {
    /// Checks the flight model, the launch point and the gripper plane (what `paper`
    /// uses): the first of [`Geometry::flight_problems`].
    pub fn validate_flight(&self) -> Result<(), PredictError> {
        first_problem(self.flight_problems())
    }

    /// Checks everything, the barriers included (what `lsq` and `ekf` use): the first of
    /// [`Geometry::problems`].
    pub fn validate(&self) -> Result<(), PredictError> {
        first_problem(self.problems())
    }

    /// What `paper` refuses of the set-up: the flight model's and the step's problems,
    /// a launch point or gripper plane that is not finite; each names its field.
    pub fn flight_problems(&self) -> Vec<PredictError> {
        let mut out = self.flight().problems();
        out.extend(check_finite(&self.launch_point_m, "launch_point_m").err());
        out.extend(check_finite(&[self.gripper_plane_x_m], "gripper_plane_x_m").err());
        out
    }

    /// What `lsq` and `ekf` refuse of the set-up: [`Geometry::flight_problems`], then
    /// the barrier speed's SD and the barriers (the first must lie more than the
    /// object's radius beyond the launch point, where the centre is at its break).
    pub fn problems(&self) -> Vec<PredictError> {
        let mut out = self.flight_problems();
        let positive = [
            ("v0_sigma_m_s", self.v0_sigma_m_s),
            ("barrier_spacing_m", self.barrier_spacing_m),
        ];
        out.extend(
            positive
                .into_iter()
                .filter(|(_, x)| !(x.is_finite() && *x > 0.0))
                .map(|(what, _)| PredictError::InvalidParameter { what }),
        );
        if !(self.object_radius_m.is_finite() && self.object_radius_m >= 0.0) {
            out.push(PredictError::InvalidParameter {
                what: "object_radius_m",
            });
        }
        let (s1, _) = self.barrier_offsets();
        if !(s1.is_finite() && s1 > 0.0) {
            out.push(PredictError::InvalidParameter {
                what: "barrier_first_m",
            });
        }
        out
    }

    /// The 1-D integrators of the model (eq. 3, 4, 13).
    pub fn flight(&self) -> PaperFlight {
        PaperFlight::new(self.model, self.rk4_step_s)
    }

    /// Distance along X from the launch point to the centre at each barrier's break, m.
    pub fn barrier_offsets(&self) -> (f64, f64) {
        let s1 = self.barrier_first_m - self.object_radius_m;
        (s1, s1 + self.barrier_spacing_m)
    }

    /// X of the centre at the two barrier breaks, m.
    pub fn barrier_x(&self) -> (f64, f64) {
        let wx = self.launch_point_m[0];
        let (s1, s2) = self.barrier_offsets();
        (wx + s1, wx + s2)
    }

    /// The launch v_x for the barrier speed `v0`: the mean v_x between the beams carried
    /// back to the launch under the model's drag (`v0_is_barrier_mean`), else `v0` itself.
    pub fn launch_vx(&self, v0: f64) -> f64 {
        if self.v0_is_barrier_mean {
            let (s1, s2) = self.barrier_offsets();
            speed_at_launch(v0, self.model.k_over_m(), s1, s2)
        } else {
            v0
        }
    }

    /// `m` with the launch time anchored on the first barrier's reading for the barrier
    /// speed `v0` (`anchor_on_barrier`), else `m` itself.
    pub fn anchored<'a>(&self, m: &Measurements<'a>, v0: f64) -> Measurements<'a> {
        if !self.anchor_on_barrier {
            return *m;
        }
        let (s1, _) = self.barrier_offsets();
        m.anchored_on_barrier(self.model.k_over_m(), self.launch_vx(v0), s1)
    }
}

/// Converts the mean speed over `[s1, s2]` of 1-D quadratic drag (`v = v0 e^{-c s}`) to
/// the speed at s = 0: `v0 = v_b (e^{c s2} - e^{c s1}) / (c (s2 - s1))`, m/s.
pub(crate) fn speed_at_launch(v_mean: f64, c_per_m: f64, s1_m: f64, s2_m: f64) -> f64 {
    let ds = s2_m - s1_m;
    if c_per_m * ds <= 0.0 {
        return v_mean;
    }
    v_mean * ((c_per_m * s2_m).exp() - (c_per_m * s1_m).exp()) / (c_per_m * ds)
}
