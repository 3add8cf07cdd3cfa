//! Physical-range and geometry checks, one function per section of the scene. Each
//! problem is (dotted field path, message). A section checks the scene's own ranges
//! (what a plausible set-up has) and then asks the stages that take its values what they
//! refuse (`crate::stages`: the physics, the tracker, the estimators, the gantry), so
//! that a scene the validator accepts is one every stage runs.

mod cameras;

use crate::Scene;
use crate::stages;

/// The problems found so far, one per field: the first said of a field is kept (the
/// scene's range, which names the bounds, before a stage's refusal of the same value).
#[derive(Default)]
struct Checker {
    problems: Vec<(String, String)>,
}

impl Checker {
    fn fail(&mut self, field: &str, message: String) {
        if !self.problems.iter().any(|(f, _)| f == field) {
            self.problems.push((field.to_owned(), message));
        }
    }
    /// A stage's problems, each at its scene key.
    fn refused(&mut self, problems: Vec<stages::Issue>) {
        for (field, message) in problems {
            self.fail(&field, message);
        }
    }
    fn finite(&mut self, field: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.fail(field, format!("must be a finite number (got {v})"));
            false
        }
    }
    fn positive(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v <= 0.0 {
            self.fail(field, format!("must be > 0 (got {})", num(v)));
        }
    }
    fn non_negative(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v < 0.0 {
            self.fail(field, format!("must be >= 0 (got {})", num(v)));
        }
    }
    fn range(&mut self, field: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if self.finite(field, v) && !(lo..=hi).contains(&v) {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            self.fail(
                field,
                format!("must lie in [{lo}, {hi}]{unit} (got {})", num(v)),
            );
        }
    }
    fn at_least(&mut self, field: &str, v: f64, lo: f64, unit: &str) {
        if self.finite(field, v) && v < lo {
            self.fail(
                field,
                format!("must be at least {lo} {unit} (got {})", num(v)),
            );
        }
    }
    /// A length in pixels: at least one, at most a sensor's side ([`MAX_SIDE_PX`]).
    fn pixels(&mut self, field: &str, v: u32) {
        if !(1..=MAX_SIDE_PX).contains(&v) {
            self.fail(field, format!("must lie in [1, {MAX_SIDE_PX}] (got {v})"));
        }
    }
    fn finite3(&mut self, field: &str, v: [f64; 3]) -> bool {
        v.iter().all(|x| self.finite(field, *x))
    }
}

/// The longest side of a sensor, px (and so of any window on one).
const MAX_SIDE_PX: u32 = 16_384;

/// A value as the user would write it: `1e-300`, not 300 digits.
fn num(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Every range and geometry problem of a scene, and every value a stage refuses.
pub fn validate(s: &Scene) -> Vec<(String, String)> {
    let mut c = Checker::default();
    world(&mut c, s);
    object(&mut c, s);
    air(&mut c, s);
    launcher(&mut c, s);
    barriers(&mut c, s);
    gate(&mut c, s);
    gantry(&mut c, s);
    stage(&mut c, s);
    cameras::camera_a(&mut c, s);
    if let Some(b) = &s.cameras.b {
        cameras::camera_b(&mut c, b, s);
    }
    tracker(&mut c, s);
    predictor(&mut c, s);
    survivable(&mut c, s);
    c.problems.extend(crate::fleet::problems(s));
    c.problems
}

/// The clock and gravity (the flight's own rules are with the air's, in [`air`]).
fn world(c: &mut Checker, s: &Scene) {
    let w = &s.world;
    c.range("world.gravity_m_s2", w.gravity_m_s2, 0.0, 30.0, "m/s^2");
    c.range("world.physics_dt_s", w.physics_dt_s, 1e-6, 0.01, "s");
    c.range("world.max_flight_s", w.max_flight_s, 0.01, 10.0, "s");
}

/// The object (Table I: 16-80 g, sizes 17-88 mm; allow a generous margin), then what
/// the physics refuses of it.
fn object(c: &mut Checker, s: &Scene) {
    use crate::ObjectKind;
    let o = &s.object;
    if o.kind != ObjectKind::Cube {
        c.range("object.radius_m", o.radius_m, 1e-3, 0.5, "m");
    }
    if matches!(o.kind, ObjectKind::Cube | ObjectKind::Cylinder) {
        c.range("object.length_m", o.length_m, 1e-3, 1.0, "m");
    }
    c.range("object.mass_kg", o.mass_kg, 1e-4, 10.0, "kg");
    c.refused(stages::object(s));
}

/// The air, then what the flight refuses of its step, time limit, gravity and turbulence.
fn air(c: &mut Checker, s: &Scene) {
    let a = &s.air;
    c.range("air.density_kg_m3", a.density_kg_m3, 0.0, 2.0, "kg/m^3");
    c.range("air.drag_coefficient", a.drag_coefficient, 0.0, 2.0, "");
    c.range(
        "air.drag_coefficient_sd",
        a.drag_coefficient_sd,
        0.0,
        0.5,
        "",
    );
    c.range(
        "air.turbulence_coefficient_rms",
        a.turbulence_coefficient_rms,
        0.0,
        1.0,
        "",
    );
    c.positive("air.turbulence_correlation_s", a.turbulence_correlation_s);
    c.refused(stages::flight(s));
}

/// The nominal launch and its scatter, and the spring device the scene names.
fn launcher(c: &mut Checker, s: &Scene) {
    use crate::{Device, LaunchModel};
    let l = &s.launcher;
    c.finite3("launcher.release_point_m", l.release_point_m);
    c.non_negative("launcher.release_time_s", l.release_time_s);
    c.range("launcher.speed_m_s", l.speed_m_s, 0.1, 100.0, "m/s");
    c.range("launcher.elevation_rad", l.elevation_rad, -1.2, 1.2, "rad");
    c.range("launcher.azimuth_rad", l.azimuth_rad, -1.2, 1.2, "rad");
    c.range(
        "launcher.speed_sd_m_s",
        l.speed_sd_m_s,
        0.0,
        0.5 * l.speed_m_s.abs(),
        "m/s",
    );
    c.range(
        "launcher.elevation_sd_rad",
        l.elevation_sd_rad,
        0.0,
        0.3,
        "rad",
    );
    c.range("launcher.azimuth_sd_rad", l.azimuth_sd_rad, 0.0, 0.3, "rad");
    c.range(
        "launcher.release_time_sd_s",
        l.release_time_sd_s,
        0.0,
        0.05,
        "s",
    );
    if l.model != LaunchModel::Spring {
        return;
    }
    match (l.device, &l.device_a, &l.device_b) {
        (Device::A, Some(a), _) => device_a(c, a),
        (Device::B, _, Some(b)) => device_b(c, b),
        (Device::A, None, _) => c.fail(
            "launcher.device_a",
            "model = \"spring\" with device A needs a [launcher.device_a] table".to_owned(),
        ),
        (Device::B, _, None) => c.fail(
            "launcher.device_b",
            "model = \"spring\" with device B needs a [launcher.device_b] table".to_owned(),
        ),
    }
}

/// Device A's plausible ranges, then what its swing refuses.
fn device_a(c: &mut Checker, a: &crate::DeviceA) {
    let f = |n: &str| format!("launcher.device_a.{n}");
    c.range(&f("arm_length_m"), a.arm_length_m, 0.01, 3.0, "m");
    c.range(&f("arm_bar_length_m"), a.arm_bar_length_m, 0.01, 3.5, "m");
    c.range(&f("arm_mass_kg"), a.arm_mass_kg, 1e-3, 100.0, "kg");
    c.range(
        &f("release_elevation_rad"),
        a.release_elevation_rad,
        -1.0,
        1.2,
        "rad",
    );
    c.range(&f("sweep_rad"), a.sweep_rad, 0.1, 3.0, "rad");
    c.range(
        &f("stop_overtravel_rad"),
        a.stop_overtravel_rad,
        0.0,
        1.0,
        "rad",
    );
    c.range(
        &f("spring_energy_sd_rel"),
        a.spring_energy_sd_rel,
        0.0,
        0.3,
        "",
    );
    c.range(
        &f("release_timing_sd_s"),
        a.release_timing_sd_s,
        0.0,
        0.05,
        "s",
    );
    c.range(
        &f("lateral_wobble_sd_rad"),
        a.lateral_wobble_sd_rad,
        0.0,
        0.3,
        "rad",
    );
    c.range(&f("dt_s"), a.dt_s, 1e-6, 1e-2, "s");
    c.refused(stages::device_a(a));
}

/// Device B's plausible ranges, then what its push refuses.
fn device_b(c: &mut Checker, b: &crate::DeviceB) {
    let f = |n: &str| format!("launcher.device_b.{n}");
    c.range(
        &f("rail_elevation_rad"),
        b.rail_elevation_rad,
        -1.0,
        1.2,
        "rad",
    );
    c.range(&f("ram_mass_kg"), b.ram_mass_kg, 1e-3, 100.0, "kg");
    c.at_least(&f("stroke_m"), b.stroke_m, 1e-3, "m");
    c.range(&f("ram_face_friction"), b.ram_face_friction, 0.0, 2.0, "");
    c.range(&f("rail_friction"), b.rail_friction, 0.0, 2.0, "");
    c.range(&f("latch_delay_s"), b.latch_delay_s, 0.0, 1.0, "s");
    c.range(&f("latch_jitter_sd_s"), b.latch_jitter_sd_s, 0.0, 0.1, "s");
    c.range(
        &f("spring_energy_sd_rel"),
        b.spring_energy_sd_rel,
        0.0,
        0.3,
        "",
    );
    c.range(
        &f("ram_face_offset_sd_m"),
        b.ram_face_offset_sd_m,
        0.0,
        0.05,
        "m",
    );
    c.range(&f("rail_play_sd_rad"), b.rail_play_sd_rad, 0.0, 0.3, "rad");
    c.range(&f("dt_s"), b.dt_s, 1e-6, 1e-2, "s");
    c.refused(stages::device_b(b));
}

/// The light barriers' timer and faults (where they stand, the estimators check).
fn barriers(c: &mut Checker, s: &Scene) {
    let b = &s.barriers;
    c.range(
        "barriers.timer_resolution_s",
        b.timer_resolution_s,
        0.0,
        1e-3,
        "s",
    );
    c.range(
        "barriers.timer_jitter_sd_s",
        b.timer_jitter_sd_s,
        0.0,
        1e-3,
        "s",
    );
    c.range(
        "barriers.fault_probability",
        b.fault_probability,
        0.0,
        1.0,
        "",
    );
    if let Some(p) = b.late_edge_probability {
        c.range("barriers.late_edge_probability", p, 0.0, 1.0, "");
        if p > 0.0 && b.late_edge_s.is_none() {
            c.fail(
                "barriers.late_edge_probability",
                "needs barriers.late_edge_s: how late a late edge comes".to_owned(),
            );
        }
    }
    if let Some(d) = b.late_edge_s {
        // Longer than the 10 ms between the barriers it is no longer an edge, late.
        c.range("barriers.late_edge_s", d, 0.0, 0.005, "s");
    }
}

/// The gate lies beyond the second light barrier.
fn gate(c: &mut Checker, s: &Scene) {
    let b = &s.barriers;
    let last_barrier_x = s.launcher.release_point_m[0] + b.first_after_release_m + b.spacing_m;
    if c.finite("gate.x_m", s.gate.x_m) && s.gate.x_m <= last_barrier_x {
        c.fail(
            "gate.x_m",
            format!(
                "the gate must lie beyond the second light barrier at x = {last_barrier_x} m (got {})",
                s.gate.x_m
            ),
        );
    }
}

/// The gantry's workspace, limits and gripper, then what its planner refuses, then its
/// timing.
fn gantry(c: &mut Checker, s: &Scene) {
    let g = &s.gantry;
    c.finite("gantry.center_m", g.center_m[0]);
    c.finite("gantry.center_m", g.center_m[1]);
    c.range("gantry.workspace_m", g.workspace_m[0], 1e-3, 5.0, "m");
    c.range("gantry.workspace_m", g.workspace_m[1], 1e-3, 5.0, "m");
    c.positive("gantry.gripper_tolerance_m", g.gripper_tolerance_m);
    let smallest = g.workspace_m[0].min(g.workspace_m[1]);
    if g.gripper_tolerance_m > smallest {
        c.fail(
            "gantry.gripper_tolerance_m",
            format!(
                "the gripper tolerance {} m is larger than the gantry's workspace ({} m)",
                g.gripper_tolerance_m, smallest
            ),
        );
    }
    c.range("gantry.gripper_radius_m", g.gripper_radius_m, 0.0, 0.5, "m");
    c.refused(stages::gantry(s));
    gantry_timing(c, s);
}

/// The deadline and the last re-plan lie in the flight and before the passage (that of
/// the nominal throw without air, which drag only delays); the re-plan margin is a
/// time within the flight.
fn gantry_timing(c: &mut Checker, s: &Scene) {
    let g = &s.gantry;
    if let Some(m) = g.replan_margin_s {
        c.range(
            "gantry.replan_margin_s",
            m,
            0.0,
            s.world.max_flight_s,
            "s (at most world.max_flight_s)",
        );
    }
    let passage = s.nominal_passage_lower_bound_s();
    for (field, t) in [
        ("gantry.deadline_s", Some(g.deadline_s)),
        ("gantry.replan_until_s", g.replan_until_s),
    ] {
        let Some(t) = t.filter(|&t| c.finite(field, t)) else {
            continue;
        };
        if t <= 0.0 || t >= s.world.max_flight_s {
            c.fail(
                field,
                format!(
                    "must lie in (0, world.max_flight_s = {}) s (got {t})",
                    s.world.max_flight_s
                ),
            );
        } else if passage.is_finite() && passage > 0.0 && t >= passage {
            c.fail(
                field,
                format!(
                    "{t} s lies after the passage: the nominal throw reaches the gate {passage:.3} s after release even without air"
                ),
            );
        }
    }
}

/// The scenery the cameras see: the floor below the release point, the wall behind it,
/// the device's housing, the portal around the workspace, the lights.
fn stage(c: &mut Checker, s: &Scene) {
    let st = &s.stage;
    let l = &s.launcher;
    c.finite("stage.floor_z_m", st.floor_z_m);
    if c.finite("stage.back_wall_x_m", st.back_wall_x_m) && st.back_wall_x_m >= l.release_point_m[0]
    {
        c.fail(
            "stage.back_wall_x_m",
            "the back wall must stand behind the release point (smaller x)".to_owned(),
        );
    }
    if l.release_point_m[2] - s.object.radius_m <= st.floor_z_m {
        c.fail(
            "launcher.release_point_m",
            "the release point must be above the floor".to_owned(),
        );
    }
    for (i, h) in st.device_half_extents_m.iter().enumerate() {
        c.range(
            &format!("stage.device_half_extents_m.{i}"),
            *h,
            0.0,
            2.0,
            "m",
        );
    }
    let g = &s.gantry;
    for i in 0..2 {
        c.range(
            "stage.portal_opening_m",
            st.portal_opening_m[i],
            g.workspace_m[i],
            5.0,
            "m (at least the workspace)",
        );
    }
    c.range("stage.portal_beam_m", st.portal_beam_m, 0.0, 1.0, "m");
    c.range("stage.floor_albedo", st.floor_albedo, 0.0, 1.0, "");
    c.range("stage.wall_albedo", st.wall_albedo, 0.0, 1.0, "");
    let d = st.key_light_direction;
    if c.finite3("stage.key_light_direction", d) && d.iter().all(|x| *x == 0.0) {
        c.fail(
            "stage.key_light_direction",
            "must not be the zero vector".to_owned(),
        );
    }
    c.range("stage.key_radiance", st.key_radiance, 0.0, 10.0, "");
    c.range("stage.ambient_radiance", st.ambient_radiance, 0.0, 10.0, "");
}

/// The tracker's settings, then what the tracker refuses of them.
fn tracker(c: &mut Checker, s: &Scene) {
    let t = &s.tracker;
    c.range(
        "tracker.motion_threshold_dn",
        t.motion_threshold_dn,
        1.0,
        254.0,
        "DN",
    );
    c.range("tracker.sample_fraction", t.sample_fraction, 1e-3, 1.0, "");
    c.range("tracker.min_confidence", t.min_confidence, 0.0, 1.0, "");
    if let Some(sd) = t.centre_noise_px {
        // Beyond a few pixels it is no longer an error of the centre but a wrong ball.
        c.range("tracker.centre_noise_px", sd, 0.0, 5.0, "px");
    }
    if let Some(half) = t.roi_half_size_px {
        c.pixels("tracker.roi_half_size_px", half);
    }
    c.refused(stages::tracker(s));
}

/// The predictor's model and timing, then what the estimators refuse of the set-up.
fn predictor(c: &mut Checker, s: &Scene) {
    let p = &s.predictor;
    c.range(
        "predictor.air_density_kg_m3",
        p.air_density_kg_m3,
        0.0,
        2.0,
        "kg/m^3",
    );
    c.range(
        "predictor.drag_coefficient",
        p.drag_coefficient,
        0.0,
        2.0,
        "",
    );
    c.range("predictor.rk4_step_s", p.rk4_step_s, 1e-6, 0.01, "s");
    c.range(
        "predictor.processing_latency_s",
        p.processing_latency_s,
        0.0,
        0.1,
        "s",
    );
    if p.min_detections < 2 {
        c.fail(
            "predictor.min_detections",
            format!(
                "the paper's estimator needs at least 2 detections (got {})",
                p.min_detections
            ),
        );
    }
    c.refused(stages::estimators(s));
}

/// Half the side of the world every position must lie in, m (the shipped cell spans
/// a few metres; far-off positions only lose f32 precision in the renderer).
const WORLD_M: f64 = 100.0;

/// The longest flight in physics steps (`world.max_flight_s / world.physics_dt_s`): a
/// million steps of 1 µs is a second of flight, and no throw needs more.
const MAX_FLIGHT_STEPS: f64 = 1e6;

/// The largest share of its speed that drag may take from the object in one physics
/// step: the explicit step is stable and accurate only well below 1.
const MAX_DRAG_PER_STEP: f64 = 0.2;

/// What the physics cannot survive though each value lies in its own range: forces that
/// blow up (a turbulence exponent of 1e9), energy from nowhere (a negative spin decay),
/// a drag too strong for the step, endless flights, far-off positions.
fn survivable(c: &mut Checker, s: &Scene) {
    let a = &s.air;
    if let Some(k) = a.spin_decay_coefficient {
        c.range("air.spin_decay_coefficient", k, 0.0, 1.0, "");
    }
    c.range(
        "air.turbulence_reynolds_ref",
        a.turbulence_reynolds_ref,
        1e2,
        1e8,
        "",
    );
    c.range(
        "air.turbulence_reynolds_exponent",
        a.turbulence_reynolds_exponent,
        0.0,
        4.0,
        "(the side force grows as Re^p)",
    );
    let l = &s.launcher;
    for v in l.release_point_m {
        c.range("launcher.release_point_m", v, -WORLD_M, WORLD_M, "m");
    }
    c.range("launcher.release_time_s", l.release_time_s, 0.0, 1e3, "s");
    c.range("gate.x_m", s.gate.x_m, -WORLD_M, WORLD_M, "m");
    for v in s.gantry.center_m {
        c.range("gantry.center_m", v, -WORLD_M, WORLD_M, "m");
    }
    let w = &s.world;
    if w.physics_dt_s > 0.0 && w.max_flight_s / w.physics_dt_s > MAX_FLIGHT_STEPS {
        c.fail(
            "world.max_flight_s",
            format!(
                "{} s at physics_dt_s = {} s is {:.0} steps; at most {MAX_FLIGHT_STEPS:.0}",
                w.max_flight_s,
                w.physics_dt_s,
                w.max_flight_s / w.physics_dt_s
            ),
        );
    }
    // Drag's deceleration over one step, at the fastest plausible launch (nominal speed
    // and c_w plus four standard deviations): dv/v = h * rho * c_w * A * v / (2 m).
    let o = &s.object;
    if a.drag && o.mass_kg > 0.0 {
        let cw = a.drag_coefficient + 4.0 * a.drag_coefficient_sd;
        let v = l.speed_m_s + 4.0 * l.speed_sd_m_s;
        let share =
            w.physics_dt_s * a.density_kg_m3 * cw * o.frontal_area_m2() * v / (2.0 * o.mass_kg);
        if share > MAX_DRAG_PER_STEP {
            c.fail(
                "world.physics_dt_s",
                format!(
                    "drag would take {:.0} % of the object's speed in one {} s step (at most {:.0} %): shorten the step, or make the object heavier or smaller",
                    100.0 * share,
                    w.physics_dt_s,
                    100.0 * MAX_DRAG_PER_STEP
                ),
            );
        }
    }
}

/// Every range problem of a camera read from a `CAMERA.toml` (intrinsics and pose).
pub fn validate_camera(cam: &catchbench_camera::Camera) -> Vec<(String, String)> {
    let mut c = Checker::default();
    cameras::lens(&mut c, "", &cam.intrinsics, &cam.pose);
    c.problems
}
