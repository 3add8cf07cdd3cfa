//! The 2-DoF gantry: time-optimal moves under its limits, and the plant.
//!
//! Each axis (Y horizontal, Z vertical) moves independently along the time-optimal
//! profile under its acceleration and velocity limits (paper Section II-B): bang-bang
//! when the velocity limit is not reached, trapezoidal when it is. Moves may start from
//! rest or from the axis' current velocity (re-planning a move in progress); they always
//! end at rest on the target, which is first clamped into the workspace.
//!
//! Plans are exact closed forms: [`GantryPlan::state_at`] evaluates the piecewise-constant
//! acceleration profile analytically, so sampling never accumulates error, and the state
//! after arrival is exactly the (clamped) target.

mod profile;

pub use profile::AxisPlan;

/// Limits of one gantry axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisLimits {
    /// Largest acceleration magnitude, m/s^2.
    pub accel_max_m_s2: f64,
    /// Largest velocity magnitude, m/s.
    pub vel_max_m_s: f64,
    /// Lower end of the workspace, m.
    pub min_m: f64,
    /// Upper end of the workspace, m.
    pub max_m: f64,
}

impl AxisLimits {
    /// Checks that the limits are finite, positive and ordered: none of
    /// [`AxisLimits::problems`].
    pub fn validate(&self, axis: &'static str) -> Result<(), ControlError> {
        if self.problems().is_empty() {
            Ok(())
        } else {
            Err(ControlError::InvalidLimits { axis })
        }
    }

    /// What the planner refuses of the limits: each problem's field and why; none when
    /// moves can be planned.
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        for (name, v) in [
            ("accel_max_m_s2", self.accel_max_m_s2),
            ("vel_max_m_s", self.vel_max_m_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                out.push((name, format!("must be a positive number, got {v}")));
            }
        }
        for (name, v) in [("min_m", self.min_m), ("max_m", self.max_m)] {
            if !v.is_finite() {
                out.push((name, format!("must be finite, got {v}")));
            }
        }
        if self.min_m > self.max_m {
            out.push((
                "min_m",
                format!(
                    "the workspace is inverted: min_m = {} > max_m = {}",
                    self.min_m, self.max_m
                ),
            ));
        }
        out
    }

    /// Clamps a target into `[min_m, max_m]`; returns the clamped value and whether it moved.
    pub fn clamp(&self, target_m: f64) -> (f64, bool) {
        let c = target_m.clamp(self.min_m, self.max_m);
        (c, c != target_m)
    }
}

/// Horizontal acceleration limit of the paper's gantry (Section II-B), m/s^2.
pub const PAPER_Y_ACCEL_MAX_M_S2: f64 = 15.0;
/// Horizontal velocity limit of the paper's gantry (Section II-B), m/s.
pub const PAPER_Y_VEL_MAX_M_S: f64 = 2.4;
/// Vertical acceleration limit of the paper's gantry (Section II-B), m/s^2.
pub const PAPER_Z_ACCEL_MAX_M_S2: f64 = 25.0;
/// Vertical velocity limit of the paper's gantry (Section II-B), m/s.
pub const PAPER_Z_VEL_MAX_M_S: f64 = 4.0;
/// Side of the paper's square workspace, 400 mm x 400 mm (Section II-B), m.
pub const PAPER_WORKSPACE_SIDE_M: f64 = 0.4;

/// Limits of both gantry axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GantryLimits {
    /// Horizontal axis (world Y).
    pub y: AxisLimits,
    /// Vertical axis (world Z).
    pub z: AxisLimits,
}

impl GantryLimits {
    /// The paper's gantry (Section II-B): 15 m/s^2 and 2.4 m/s horizontally, 25 m/s^2 and
    /// 4 m/s vertically, and a 400 mm x 400 mm workspace centred on the given point.
    pub fn paper(center_y_m: f64, center_z_m: f64) -> Self {
        let half = PAPER_WORKSPACE_SIDE_M / 2.0;
        Self {
            y: AxisLimits {
                accel_max_m_s2: PAPER_Y_ACCEL_MAX_M_S2,
                vel_max_m_s: PAPER_Y_VEL_MAX_M_S,
                min_m: center_y_m - half,
                max_m: center_y_m + half,
            },
            z: AxisLimits {
                accel_max_m_s2: PAPER_Z_ACCEL_MAX_M_S2,
                vel_max_m_s: PAPER_Z_VEL_MAX_M_S,
                min_m: center_z_m - half,
                max_m: center_z_m + half,
            },
        }
    }

    /// Checks both axes.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.y.validate("y")?;
        self.z.validate("z")
    }
}

/// Errors of the gantry planner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A limit is non-finite, not positive, or the workspace is inverted.
    #[error("invalid limits on axis {axis}")]
    InvalidLimits {
        /// `"y"` or `"z"`.
        axis: &'static str,
    },
    /// An input (state, target or time) is NaN or infinite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A command earlier than the plan in force.
    #[error("a command at {t_s} s comes before the current plan's start at {plan_start_s} s")]
    CommandInThePast {
        /// The command's time, s.
        t_s: f64,
        /// When the current plan started, s.
        plan_start_s: f64,
    },
}

/// The gantry's state: position, velocity and acceleration of both axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GantryState {
    /// Horizontal position, m.
    pub y_m: f64,
    /// Vertical position, m.
    pub z_m: f64,
    /// Horizontal velocity, m/s.
    pub vy_m_s: f64,
    /// Vertical velocity, m/s.
    pub vz_m_s: f64,
    /// Horizontal acceleration, m/s^2.
    pub ay_m_s2: f64,
    /// Vertical acceleration, m/s^2.
    pub az_m_s2: f64,
}

impl GantryState {
    /// At rest at the given position.
    pub fn at_rest(y_m: f64, z_m: f64) -> Self {
        Self {
            y_m,
            z_m,
            ..Self::default()
        }
    }
}

/// A planned move of both axes.
#[derive(Clone, Debug, PartialEq)]
pub struct GantryPlan {
    /// The horizontal axis' profile.
    pub y: AxisPlan,
    /// The vertical axis' profile.
    pub z: AxisPlan,
    /// True if the requested Y target lay outside the workspace and was clamped.
    pub clamped_y: bool,
    /// True if the requested Z target lay outside the workspace and was clamped.
    pub clamped_z: bool,
}

impl GantryPlan {
    /// The state at time `t_s`: the start state extrapolated at constant velocity before
    /// `t_start` (at rest, for a move from rest), and at rest on the target after arrival.
    pub fn state_at(&self, t_s: f64) -> GantryState {
        let (y_m, vy_m_s, ay_m_s2) = self.y.state_at(t_s);
        let (z_m, vz_m_s, az_m_s2) = self.z.state_at(t_s);
        GantryState {
            y_m,
            z_m,
            vy_m_s,
            vz_m_s,
            ay_m_s2,
            az_m_s2,
        }
    }

    /// When both axes have arrived, s (sim time).
    pub fn arrival_time_s(&self) -> f64 {
        self.y.arrival_time_s().max(self.z.arrival_time_s())
    }

    /// When the plan starts, s.
    pub fn start_time_s(&self) -> f64 {
        self.y.start_time_s()
    }

    /// The (clamped) target the plan ends at, m.
    pub fn target_m(&self) -> (f64, f64) {
        (self.y.target_m(), self.z.target_m())
    }
}

/// Plans the time-optimal move from `start` to the target, starting at `t_start_s`.
///
/// The target is clamped into the workspace (recorded in `clamped_y`, `clamped_z`). Each
/// axis starts from `start`'s velocity on that axis (zero for a rest-to-rest move; a
/// starting speed above the axis' limit is first braked down to it) and ends at rest.
/// The start acceleration is ignored (the drives are taken to switch acceleration
/// instantly, as in a bang-bang model).
///
/// A non-finite input or invalid limits give a plan that holds `start`'s position (where
/// finite) forever; use [`try_plan_move`] to get the error instead.
pub fn plan_move(
    start: GantryState,
    target_y_m: f64,
    target_z_m: f64,
    t_start_s: f64,
    limits: &GantryLimits,
) -> GantryPlan {
    match try_plan_move(start, target_y_m, target_z_m, t_start_s, limits) {
        Ok(plan) => plan,
        Err(_) => {
            let finite_or_zero = |x: f64| if x.is_finite() { x } else { 0.0 };
            let t0 = finite_or_zero(t_start_s);
            GantryPlan {
                y: AxisPlan::hold(finite_or_zero(start.y_m), t0),
                z: AxisPlan::hold(finite_or_zero(start.z_m), t0),
                clamped_y: false,
                clamped_z: false,
            }
        }
    }
}

/// As [`plan_move`], but reports non-finite inputs and invalid limits as errors.
pub fn try_plan_move(
    start: GantryState,
    target_y_m: f64,
    target_z_m: f64,
    t_start_s: f64,
    limits: &GantryLimits,
) -> Result<GantryPlan, ControlError> {
    limits.validate()?;
    let finite = [
        ("start.y_m", start.y_m),
        ("start.z_m", start.z_m),
        ("start.vy_m_s", start.vy_m_s),
        ("start.vz_m_s", start.vz_m_s),
        ("target_y_m", target_y_m),
        ("target_z_m", target_z_m),
        ("t_start_s", t_start_s),
    ];
    if let Some((what, _)) = finite.iter().find(|(_, x)| !x.is_finite()) {
        return Err(ControlError::NonFinite { what });
    }
    let (ty, clamped_y) = limits.y.clamp(target_y_m);
    let (tz, clamped_z) = limits.z.clamp(target_z_m);
    Ok(GantryPlan {
        y: AxisPlan::time_optimal(start.y_m, start.vy_m_s, ty, t_start_s, &limits.y),
        z: AxisPlan::time_optimal(start.z_m, start.vz_m_s, tz, t_start_s, &limits.z),
        clamped_y,
        clamped_z,
    })
}

/// The gantry plant: it follows its current plan and re-plans from its current state
/// when commanded. It keeps every plan it was given, so its state at any time is that of
/// the plan in force then (a command later than the ball's passage does not move the
/// gripper at the passage).
#[derive(Clone, Debug, PartialEq)]
pub struct Gantry {
    limits: GantryLimits,
    /// The plans before the current one, in the order commanded: the first holds the
    /// start position; each later one starts no earlier than the one before.
    earlier: Vec<GantryPlan>,
    /// The last plan commanded.
    plan: GantryPlan,
}

impl Gantry {
    /// A gantry at rest at `(y_m, z_m)` from time `t_s` on.
    pub fn new(limits: GantryLimits, y_m: f64, z_m: f64, t_s: f64) -> Self {
        let plan = plan_move(GantryState::at_rest(y_m, z_m), y_m, z_m, t_s, &limits);
        Self {
            limits,
            earlier: Vec::new(),
            plan,
        }
    }

    /// Commands a move to the target at `t_s`, starting from the state the current plan
    /// has then (so a move in progress is re-planned from its current velocity). A
    /// command before the current plan's start is refused.
    pub fn command(
        &mut self,
        target_y_m: f64,
        target_z_m: f64,
        t_s: f64,
    ) -> Result<&GantryPlan, ControlError> {
        let current = &self.plan;
        if t_s < current.start_time_s() {
            return Err(ControlError::CommandInThePast {
                t_s,
                plan_start_s: current.start_time_s(),
            });
        }
        let now = current.state_at(t_s);
        let plan = try_plan_move(now, target_y_m, target_z_m, t_s, &self.limits)?;
        self.earlier.push(std::mem::replace(&mut self.plan, plan));
        Ok(&self.plan)
    }

    /// The state at `t_s`: that of the plan in force then (the last one commanded at or
    /// before `t_s`; the first before any start).
    pub fn state_at(&self, t_s: f64) -> GantryState {
        self.plan_at(t_s).state_at(t_s)
    }

    /// The plan in force at `t_s`.
    pub fn plan_at(&self, t_s: f64) -> &GantryPlan {
        if self.plan.start_time_s() <= t_s {
            return &self.plan;
        }
        let after = self.earlier.partition_point(|p| p.start_time_s() <= t_s);
        self.earlier
            .get(after.saturating_sub(1))
            .unwrap_or(&self.plan)
    }

    /// The current (last commanded) plan.
    pub fn plan(&self) -> &GantryPlan {
        &self.plan
    }

    /// How many moves were commanded (the start position's hold not counted).
    pub fn commands(&self) -> usize {
        self.earlier.len()
    }

    /// The limits.
    pub fn limits(&self) -> &GantryLimits {
        &self.limits
    }
}
