//! What each stage refuses of the parameters a scene gives it, by the stage's own check:
//! the physics' (`DeviceA::problems`, `DeviceB::problems`, `ObjectParams::problems`,
//! `flight_problems`, `gravity_problems`), the tracker's (`TrackerParams::problems`),
//! the estimators' (`Geometry::problems`) and the gantry's (`AxisLimits::problems`).
//! Each function builds the stage's parameters from the scene, runs the stage's check
//! and names each problem by the scene key it comes from, so that the validator refuses
//! what a stage would refuse, at the line that set it, without restating the stage's
//! rules. (The renderer is the one stage not asked: the scene cannot link it. What it
//! refuses of a scene, a ball without a radius and a key light without a direction, the
//! object's and the stage's checks refuse.)

use catchbench_control::AxisLimits;
use catchbench_physics::{
    ObjectParams, Problem, TurbulenceModel, flight_problems, gravity_problems,
};
use catchbench_predict::{FlightModel, Geometry, PredictError};
use catchbench_vision::{TrackerParams, VisionError};

use crate::{DeviceA, DeviceB, ObjectKind, Scene};

/// A problem at its scene key: (dotted field, message).
pub(crate) type Issue = (String, String);

/// The physics' problems of the object (the flight refuses them, with any launch).
pub(crate) fn object(s: &Scene) -> Vec<Issue> {
    let o = &s.object;
    let params = ObjectParams {
        kind: o.kind,
        mass_kg: o.mass_kg,
        radius_m: o.radius_m,
        length_m: o.length_m,
        shell_wall_m: o.shell_wall_m,
        drag_coefficient: s.air.drag_coefficient,
    };
    physics(params.problems(), |name| match name {
        "object.drag_coefficient" => "air.drag_coefficient".to_owned(),
        other => other.to_owned(),
    })
}

/// The physics' problems of the world's step, time limit and gravity, and of the air's
/// turbulence (when it is on).
pub(crate) fn flight(s: &Scene) -> Vec<Issue> {
    let a = &s.air;
    let turbulence = a.turbulence.then_some(TurbulenceModel {
        coefficient_rms_ref: a.turbulence_coefficient_rms,
        reynolds_ref: a.turbulence_reynolds_ref,
        reynolds_exponent: a.turbulence_reynolds_exponent,
        correlation_s: a.turbulence_correlation_s,
        ..TurbulenceModel::default()
    });
    let w = &s.world;
    let mut problems = flight_problems(w.physics_dt_s, w.max_flight_s, turbulence.as_ref());
    problems.extend(gravity_problems(w.gravity_m_s2));
    physics(problems, |name| {
        match name {
            "dt_s" => "world.physics_dt_s",
            "max_flight_s" => "world.max_flight_s",
            "gravity_m_s2" => "world.gravity_m_s2",
            "turbulence.correlation_s" => "air.turbulence_correlation_s",
            _ => "air",
        }
        .to_owned()
    })
}

/// The swing's problems of device A's own parameters.
pub(crate) fn device_a(a: &DeviceA) -> Vec<Issue> {
    physics(a.problems(), |name| format!("launcher.device_a.{name}"))
}

/// The push's problems of device B's own parameters.
pub(crate) fn device_b(b: &DeviceB) -> Vec<Issue> {
    physics(b.problems(), |name| format!("launcher.device_b.{name}"))
}

fn physics(problems: Vec<Problem>, key: impl Fn(&str) -> String) -> Vec<Issue> {
    problems
        .into_iter()
        .map(|(name, reason)| (key(name), format!("the physics refuses it: {reason}")))
        .collect()
}

/// The tracker's problems of the values the scene sets (its other parameters are the
/// tracker's defaults).
pub(crate) fn tracker(s: &Scene) -> Vec<Issue> {
    let t = &s.tracker;
    let params = TrackerParams {
        motion_threshold_dn: t.motion_threshold_dn,
        sample_fraction: t.sample_fraction,
        roi_half_size_px: t.roi_half_size_px,
        min_confidence: t.min_confidence,
        ..TrackerParams::default()
    };
    params
        .problems()
        .into_iter()
        .map(|e| {
            let key = match &e {
                VisionError::InvalidParam { name, .. } => format!("tracker.{name}"),
                _ => "tracker".to_owned(),
            };
            (key, format!("the tracker refuses it: {e}"))
        })
        .collect()
}

/// The estimators' problems of the set-up they are given: the predictor's model of the
/// object and the air, the release point, the gate and the barriers (`lsq` and `ekf`
/// check all of it, whichever estimator the scene names, since a study may run them all).
pub(crate) fn estimators(s: &Scene) -> Vec<Issue> {
    let p = &s.predictor;
    let geometry = Geometry {
        model: FlightModel {
            mass_kg: s.object.mass_kg,
            drag_coefficient: p.drag_coefficient,
            air_density_kg_m3: p.air_density_kg_m3,
            frontal_area_m2: s.object.frontal_area_m2(),
            gravity_m_s2: s.world.gravity_m_s2,
        },
        rk4_step_s: p.rk4_step_s,
        launch_point_m: s.launcher.release_point_m,
        gripper_plane_x_m: s.gate.x_m,
        object_radius_m: s.object.radius_m,
        barrier_first_m: s.barriers.first_after_release_m,
        barrier_spacing_m: s.barriers.spacing_m,
        ..Geometry::default()
    };
    let size = match s.object.kind {
        ObjectKind::Cube => "object.length_m",
        _ => "object.radius_m",
    };
    geometry
        .problems()
        .into_iter()
        .map(|e| {
            let key = match &e {
                PredictError::InvalidParameter { what } | PredictError::NonFinite { what } => {
                    match *what {
                        "mass_kg" => "object.mass_kg",
                        "drag_coefficient" => "predictor.drag_coefficient",
                        "air_density_kg_m3" => "predictor.air_density_kg_m3",
                        "frontal_area_m2" => size,
                        "gravity_m_s2" => "world.gravity_m_s2",
                        "rk4_step_s" => "predictor.rk4_step_s",
                        "launch_point_m" => "launcher.release_point_m",
                        "gripper_plane_x_m" => "gate.x_m",
                        "object_radius_m" => "object.radius_m",
                        "barrier_first_m" => "barriers.first_after_release_m",
                        "barrier_spacing_m" => "barriers.spacing_m",
                        _ => "predictor",
                    }
                }
                _ => "predictor",
            };
            (key.to_owned(), format!("the estimators refuse it: {e}"))
        })
        .collect()
}

/// The gantry planner's problems of each axis' limits and workspace.
pub(crate) fn gantry(s: &Scene) -> Vec<Issue> {
    let g = &s.gantry;
    let axes = [
        ("y", 0, g.accel_max_y_m_s2, g.vel_max_y_m_s),
        ("z", 1, g.accel_max_z_m_s2, g.vel_max_z_m_s),
    ];
    let mut out = Vec::new();
    for (axis, i, accel, vel) in axes {
        let limits = AxisLimits {
            accel_max_m_s2: accel,
            vel_max_m_s: vel,
            min_m: g.center_m[i] - 0.5 * g.workspace_m[i],
            max_m: g.center_m[i] + 0.5 * g.workspace_m[i],
        };
        out.extend(limits.problems().into_iter().map(|(name, reason)| {
            let key = match name {
                "accel_max_m_s2" => format!("gantry.accel_max_{axis}_m_s2"),
                "vel_max_m_s" => format!("gantry.vel_max_{axis}_m_s"),
                _ => "gantry.workspace_m".to_owned(),
            };
            (
                key,
                format!("the gantry refuses its {axis} axis: {name} {reason}"),
            )
        }));
    }
    out
}
