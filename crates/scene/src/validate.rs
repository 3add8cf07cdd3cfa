//! Physical-range and geometry checks. Each problem is (dotted field path, message).

use crate::Scene;

struct Checker {
    problems: Vec<(String, String)>,
}

impl Checker {
    fn fail(&mut self, field: &str, message: String) {
        self.problems.push((field.to_owned(), message));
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
    fn finite3(&mut self, field: &str, v: [f64; 3]) -> bool {
        v.iter().all(|x| self.finite(field, *x))
    }
}

/// A value as the user would write it: `1e-300`, not 300 digits.
fn num(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Every range and geometry problem of a scene.
pub fn validate(s: &Scene) -> Vec<(String, String)> {
    let mut c = Checker {
        problems: Vec::new(),
    };
    // World.
    c.range(
        "world.gravity_m_s2",
        s.world.gravity_m_s2,
        0.0,
        30.0,
        "m/s^2",
    );
    c.range("world.physics_dt_s", s.world.physics_dt_s, 1e-6, 0.01, "s");
    c.range("world.max_flight_s", s.world.max_flight_s, 0.01, 10.0, "s");
    // Object (Table I: 16-80 g, sizes 17-88 mm; allow a generous margin).
    use crate::ObjectKind;
    let o = &s.object;
    if o.kind != ObjectKind::Cube {
        c.range("object.radius_m", o.radius_m, 1e-3, 0.5, "m");
    }
    if matches!(o.kind, ObjectKind::Cube | ObjectKind::Cylinder) {
        c.range("object.length_m", o.length_m, 1e-3, 1.0, "m");
    }
    if let Some(w) = o.shell_wall_m
        && c.finite("object.shell_wall_m", w)
        && !(w > 0.0 && w <= o.radius_m)
    {
        c.fail(
            "object.shell_wall_m",
            format!("must lie in (0, radius_m] (got {w})"),
        );
    }
    c.range("object.mass_kg", o.mass_kg, 1e-4, 10.0, "kg");
    // Air.
    c.range("air.density_kg_m3", s.air.density_kg_m3, 0.0, 2.0, "kg/m^3");
    c.range("air.drag_coefficient", s.air.drag_coefficient, 0.0, 2.0, "");
    c.range(
        "air.drag_coefficient_sd",
        s.air.drag_coefficient_sd,
        0.0,
        0.5,
        "",
    );
    c.range(
        "air.turbulence_coefficient_rms",
        s.air.turbulence_coefficient_rms,
        0.0,
        1.0,
        "",
    );
    c.positive(
        "air.turbulence_correlation_s",
        s.air.turbulence_correlation_s,
    );
    // Launcher.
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
    use crate::{Device, LaunchModel};
    if l.model == LaunchModel::Spring {
        match (l.device, &l.device_a, &l.device_b) {
            (Device::A, Some(a), _) => device_a(&mut c, a),
            (Device::B, _, Some(b)) => device_b(&mut c, b),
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
    // Barriers.
    let b = &s.barriers;
    c.positive("barriers.first_after_release_m", b.first_after_release_m);
    c.positive("barriers.spacing_m", b.spacing_m);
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
    let last_barrier_x = l.release_point_m[0] + b.first_after_release_m + b.spacing_m;
    if c.finite("gate.x_m", s.gate.x_m) && s.gate.x_m <= last_barrier_x {
        c.fail(
            "gate.x_m",
            format!(
                "the gate must lie beyond the second light barrier at x = {last_barrier_x} m (got {})",
                s.gate.x_m
            ),
        );
    }
    // Gantry.
    let g = &s.gantry;
    c.finite("gantry.center_m", g.center_m[0]);
    c.finite("gantry.center_m", g.center_m[1]);
    c.range("gantry.workspace_m", g.workspace_m[0], 1e-3, 5.0, "m");
    c.range("gantry.workspace_m", g.workspace_m[1], 1e-3, 5.0, "m");
    c.positive("gantry.accel_max_y_m_s2", g.accel_max_y_m_s2);
    c.positive("gantry.vel_max_y_m_s", g.vel_max_y_m_s);
    c.positive("gantry.accel_max_z_m_s2", g.accel_max_z_m_s2);
    c.positive("gantry.vel_max_z_m_s", g.vel_max_z_m_s);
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
    gantry_timing(&mut c, s);
    // Stage.
    c.finite("stage.floor_z_m", s.stage.floor_z_m);
    if c.finite("stage.back_wall_x_m", s.stage.back_wall_x_m)
        && s.stage.back_wall_x_m >= l.release_point_m[0]
    {
        c.fail(
            "stage.back_wall_x_m",
            "the back wall must stand behind the release point (smaller x)".to_owned(),
        );
    }
    if l.release_point_m[2] - s.object.radius_m <= s.stage.floor_z_m {
        c.fail(
            "launcher.release_point_m",
            "the release point must be above the floor".to_owned(),
        );
    }
    for (i, h) in s.stage.device_half_extents_m.iter().enumerate() {
        c.range(
            &format!("stage.device_half_extents_m.{i}"),
            *h,
            0.0,
            2.0,
            "m",
        );
    }
    c.range(
        "stage.portal_opening_m",
        s.stage.portal_opening_m[0],
        g.workspace_m[0],
        5.0,
        "m (at least the workspace)",
    );
    c.range(
        "stage.portal_opening_m",
        s.stage.portal_opening_m[1],
        g.workspace_m[1],
        5.0,
        "m (at least the workspace)",
    );
    c.range("stage.portal_beam_m", s.stage.portal_beam_m, 0.0, 1.0, "m");
    c.range("stage.floor_albedo", s.stage.floor_albedo, 0.0, 1.0, "");
    c.range("stage.wall_albedo", s.stage.wall_albedo, 0.0, 1.0, "");
    let d = s.stage.key_light_direction;
    if c.finite3("stage.key_light_direction", d) && d.iter().all(|x| *x == 0.0) {
        c.fail(
            "stage.key_light_direction",
            "must not be the zero vector".to_owned(),
        );
    }
    c.range("stage.key_radiance", s.stage.key_radiance, 0.0, 10.0, "");
    c.range(
        "stage.ambient_radiance",
        s.stage.ambient_radiance,
        0.0,
        10.0,
        "",
    );
    // Camera A.
    camera(&mut c, "cameras.a", &s.cameras.a, s);
    // Camera B.
    if let Some(b) = &s.cameras.b {
        camera_b(&mut c, b, s);
    }
    // Tracker.
    c.range(
        "tracker.motion_threshold_dn",
        s.tracker.motion_threshold_dn,
        1.0,
        254.0,
        "DN",
    );
    c.range(
        "tracker.sample_fraction",
        s.tracker.sample_fraction,
        1e-3,
        1.0,
        "",
    );
    c.range(
        "tracker.min_confidence",
        s.tracker.min_confidence,
        0.0,
        1.0,
        "",
    );
    if let Some(sd) = s.tracker.centre_noise_px {
        // Beyond a few pixels it is no longer an error of the centre but a wrong ball.
        c.range("tracker.centre_noise_px", sd, 0.0, 5.0, "px");
    }
    if s.tracker.roi_half_size_px == Some(0) {
        c.fail("tracker.roi_half_size_px", "must be > 0".to_owned());
    }
    // Predictor.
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
    survivable(&mut c, s);
    c.problems.extend(crate::fleet::problems(s));
    c.problems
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

fn device_a(c: &mut Checker, a: &crate::DeviceA) {
    let f = |n: &str| format!("launcher.device_a.{n}");
    c.range(&f("arm_length_m"), a.arm_length_m, 0.01, 3.0, "m");
    c.range(
        &f("arm_bar_length_m"),
        a.arm_bar_length_m,
        a.arm_length_m,
        3.5,
        "m (at least arm_length_m)",
    );
    c.range(&f("arm_mass_kg"), a.arm_mass_kg, 1e-3, 100.0, "kg");
    c.range(
        &f("release_elevation_rad"),
        a.release_elevation_rad,
        -1.0,
        1.2,
        "rad",
    );
    c.range(&f("sweep_rad"), a.sweep_rad, 0.1, 3.0, "rad");
    c.positive(&f("spring_stiffness_n_m_rad"), a.spring_stiffness_n_m_rad);
    c.non_negative(&f("spring_preload_rad"), a.spring_preload_rad);
    c.non_negative(&f("bearing_friction_n_m"), a.bearing_friction_n_m);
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
}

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
    c.positive(&f("spring_stiffness_n_m"), b.spring_stiffness_n_m);
    c.positive(&f("spring_compression_m"), b.spring_compression_m);
    c.range(
        &f("stroke_m"),
        b.stroke_m,
        1e-3,
        b.spring_compression_m.max(1e-3),
        "m (at most the compression)",
    );
    c.non_negative(&f("rail_run_out_m"), b.rail_run_out_m);
    c.positive(&f("ram_face_radius_m"), b.ram_face_radius_m);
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
}

/// Camera A's lighting faults: a step of the light or of the level, and a flicker.
fn lighting(c: &mut Checker, at: &str, cam: &crate::CameraSpec) {
    let f = |name: &str| format!("{at}.{name}");
    if let Some(p) = cam.light_step_probability {
        c.range(&f("light_step_probability"), p, 0.0, 1.0, "");
    }
    if let Some(g) = cam.light_step_gain {
        // From a lamp dimmed to a tenth to one ten times as bright.
        c.range(&f("light_step_gain"), g, 0.1, 10.0, "");
    }
    if let Some(d) = cam.light_step_offset_dn {
        c.range(&f("light_step_offset_dn"), d, -255.0, 255.0, "DN");
    }
    if let Some(a) = cam.light_flicker_amplitude {
        c.range(&f("light_flicker_amplitude"), a, 0.0, 1.0, "");
    }
    if let Some(hz) = cam.light_flicker_hz {
        c.range(&f("light_flicker_hz"), hz, 1.0, 10_000.0, "Hz");
    }
}

fn camera(c: &mut Checker, at: &str, cam: &crate::CameraSpec, s: &Scene) {
    if let Some(p) = cam.drop_probability {
        c.range(&format!("{at}.drop_probability"), p, 0.0, 1.0, "");
    }
    for (i, v) in cam.bump_deg.iter().flatten().enumerate() {
        // A bump of more than a few degrees moves the gate out of the frame.
        c.range(&format!("{at}.bump_deg.{i}"), *v, -5.0, 5.0, "degrees");
    }
    for (i, v) in cam.bump_mm.iter().flatten().enumerate() {
        c.range(&format!("{at}.bump_mm.{i}"), *v, -100.0, 100.0, "mm");
    }
    if let Some(sd) = cam.bump_sd_deg {
        c.range(&format!("{at}.bump_sd_deg"), sd, 0.0, 2.0, "degrees");
    }
    if let Some(sd) = cam.bump_sd_mm {
        c.range(&format!("{at}.bump_sd_mm"), sd, 0.0, 50.0, "mm");
    }
    lighting(c, at, cam);
    if let Some(sd) = cam.timestamp_jitter_sd_s {
        // Kept well under a frame interval, so that the stamps keep the frames' order.
        c.range(&format!("{at}.timestamp_jitter_sd_s"), sd, 0.0, 0.002, "s");
    }
    let f = |name: &str| format!("{at}.{name}");
    c.range(&f("fps"), cam.fps, 0.1, 10_000.0, "frames/s");
    c.range(
        &f("first_frame_after_release_s"),
        cam.first_frame_after_release_s,
        0.0,
        1.0,
        "s",
    );
    if !optics(c, at, &cam.intrinsics, &cam.pose, &cam.sensor, cam.fps) {
        return;
    }
    let i = &cam.intrinsics;
    for (name, v) in [("width_px", i.width_px), ("height_px", i.height_px)] {
        if v < MIN_CAMERA_A_SIDE_PX {
            c.fail(
                &f(&format!("intrinsics.{name}")),
                format!(
                    "camera A needs at least {MIN_CAMERA_A_SIDE_PX} px to track and to be calibrated (got {v})"
                ),
            );
        }
    }
    if cam.readout == crate::Readout::Window && s.tracker.roi_half_size_px.is_none() {
        c.fail(
            &f("readout"),
            "\"window\" reads out only the tracker's search window, and the tracker has none: set tracker.roi_half_size_px or read \"full\"".to_owned(),
        );
    }
    let p = &cam.pose;
    // Geometry: camera A stands beyond the gate, faces the ball, and sees the release point.
    if p.position_m[0] <= s.gate.x_m {
        c.fail(
            &f("pose.position_m"),
            format!(
                "the camera stands at x = {} m, behind the gate at x = {} m; camera A must look at the oncoming ball from beyond the gate",
                p.position_m[0], s.gate.x_m
            ),
        );
        return;
    }
    let camera = cam.camera();
    let release = s.launcher.release_point_m;
    let p_c = camera.world_to_camera(&nalgebra_point(release));
    if p_c.z <= 0.0 {
        c.fail(
            &f("pose.yaw_rad"),
            format!(
                "the camera faces away from the release point (depth {:.3} m along its axis)",
                p_c.z
            ),
        );
        return;
    }
    match camera.project(&nalgebra_point(release)) {
        Ok(uv) if camera.in_view(uv, 0.0) => {}
        Ok(uv) => c.fail(
            &f("pose"),
            format!(
                "the release point projects to pixel ({:.1}, {:.1}), outside the {}x{} image",
                uv[0], uv[1], i.width_px, i.height_px
            ),
        ),
        Err(e) => c.fail(&f("pose"), e.to_string()),
    }
}

/// Camera B: its optics and sensor as camera A's, its ROI on the sensor, and the
/// geometry that makes it work: it stands in the gate plane (so the plane is one line
/// of its image), and the nominal passage lies in front of it and inside its ROI.
fn camera_b(c: &mut Checker, b: &crate::CameraBSpec, s: &Scene) {
    let at = "cameras.b";
    let f = |name: &str| format!("{at}.{name}");
    c.range(&f("fps"), b.fps, 0.1, 10_000.0, "frames/s");
    c.range(
        &f("first_frame_after_release_s"),
        b.first_frame_after_release_s,
        0.0,
        1.0,
        "s",
    );
    c.range(&f("window_s"), b.window_s, 0.0, 1.0, "s");
    c.range(&f("trigger_latency_s"), b.trigger_latency_s, 0.0, 0.1, "s");
    c.range(
        &f("motion_threshold_dn"),
        b.motion_threshold_dn,
        1.0,
        254.0,
        "DN",
    );
    if !optics(c, at, &b.intrinsics, &b.pose, &b.sensor, b.fps) {
        return;
    }
    let i = &b.intrinsics;
    let r = &b.roi;
    let mut roi_ok = true;
    for (name, v) in [("width_px", r.width_px), ("height_px", r.height_px)] {
        if v == 0 {
            c.fail(&f(&format!("roi.{name}")), "must be > 0".to_owned());
            roi_ok = false;
        }
    }
    if u64::from(r.x_px) + u64::from(r.width_px) > u64::from(i.width_px) {
        c.fail(
            &f("roi.width_px"),
            format!(
                "the ROI's columns {}..{} leave the {} px wide sensor",
                r.x_px,
                u64::from(r.x_px) + u64::from(r.width_px),
                i.width_px
            ),
        );
        roi_ok = false;
    }
    if u64::from(r.y_px) + u64::from(r.height_px) > u64::from(i.height_px) {
        c.fail(
            &f("roi.height_px"),
            format!(
                "the ROI's rows {}..{} leave the {} px high sensor",
                r.y_px,
                u64::from(r.y_px) + u64::from(r.height_px),
                i.height_px
            ),
        );
        roi_ok = false;
    }
    // In the gate plane: a camera off it sees the plane as a region, not a line, and
    // its trigger would depend on the ball's depth.
    let off = b.pose.position_m[0] - s.gate.x_m;
    if off.abs() > B_OFF_PLANE_MAX_M {
        c.fail(
            &f("pose.position_m"),
            format!(
                "camera B stands {off:.3} m off the gate plane x = {} m; it must stand in it (within {B_OFF_PLANE_MAX_M} m) to see the plane as one line",
                s.gate.x_m
            ),
        );
        return;
    }
    if !roi_ok {
        return;
    }
    let camera = b.camera();
    let pass =
        catchbench_camera::Point3::new(s.gate.x_m, s.gantry.center_m[0], s.gantry.center_m[1]);
    let depth = camera.world_to_camera(&pass).z;
    if depth <= s.object.radius_m {
        c.fail(
            &f("pose.yaw_rad"),
            format!(
                "camera B does not face the gantry centre in the gate plane (depth {depth:.3} m along its axis)"
            ),
        );
        return;
    }
    match camera.project(&pass) {
        Ok([u, v])
            if u >= f64::from(r.x_px) - 0.5
                && u <= f64::from(r.x_px) + f64::from(r.width_px) - 0.5
                && v >= f64::from(r.y_px) - 0.5
                && v <= f64::from(r.y_px) + f64::from(r.height_px) - 0.5 => {}
        Ok([u, v]) => c.fail(
            &f("roi"),
            format!(
                "the nominal passage (x = {}, y = {}, z = {}) m projects to pixel ({u:.1}, {v:.1}), outside camera B's ROI (columns {}..{}, rows {}..{})",
                s.gate.x_m,
                s.gantry.center_m[0],
                s.gantry.center_m[1],
                r.x_px,
                r.x_px + r.width_px,
                r.y_px,
                r.y_px + r.height_px
            ),
        ),
        Err(e) => c.fail(&f("pose"), e.to_string()),
    }
}

/// Camera A's smallest width and height, px: the tracker's search window (2 x 48 + 1
/// px in the shipped scenes) and the checkerboard calibration need room.
const MIN_CAMERA_A_SIDE_PX: u32 = 64;

/// How far camera B's focal point may stand off the gate plane, m: 1 mm shifts its
/// trigger line by 1 mm at the ball (the paper's 5 ms frames move it 50 mm).
const B_OFF_PLANE_MAX_M: f64 = 1e-3;

/// Intrinsics, pose angles and sensor of a camera; false if the pose is unusable.
fn optics(
    c: &mut Checker,
    at: &str,
    i: &catchbench_camera::Intrinsics,
    p: &catchbench_camera::Pose,
    sensor: &crate::SensorSpec,
    fps: f64,
) -> bool {
    if !lens(c, at, i, p) {
        return false;
    }
    sensor_response(c, at, sensor, fps);
    sensor_limits(c, at, sensor);
    true
}

/// A camera's intrinsics and pose (of a scene's camera, at `at`, or of a `CAMERA.toml`,
/// with `at` empty); false if the pose is unusable.
fn lens(
    c: &mut Checker,
    at: &str,
    i: &catchbench_camera::Intrinsics,
    p: &catchbench_camera::Pose,
) -> bool {
    let f = |name: &str| {
        if at.is_empty() {
            name.to_owned()
        } else {
            format!("{at}.{name}")
        }
    };
    if i.width_px == 0 || i.width_px > 16_384 {
        c.fail(
            &f("intrinsics.width_px"),
            format!("must lie in [1, 16384] (got {})", i.width_px),
        );
    }
    if i.height_px == 0 || i.height_px > 16_384 {
        c.fail(
            &f("intrinsics.height_px"),
            format!("must lie in [1, 16384] (got {})", i.height_px),
        );
    }
    c.range(
        &f("intrinsics.pixel_pitch_m"),
        i.pixel_pitch_m,
        1e-7,
        1e-4,
        "m",
    );
    c.range(
        &f("intrinsics.focal_length_m"),
        i.focal_length_m,
        1e-4,
        1.0,
        "m",
    );
    for (name, v) in [
        ("k1", i.distortion.k1),
        ("k2", i.distortion.k2),
        ("k3", i.distortion.k3),
        ("p1", i.distortion.p1),
        ("p2", i.distortion.p2),
    ] {
        c.range(
            &f(&format!("intrinsics.distortion.{name}")),
            v,
            -2.0,
            2.0,
            "",
        );
    }
    if let Some([u, v]) = i.principal_point_px {
        c.range(
            &f("intrinsics.principal_point_px"),
            u,
            0.0,
            f64::from(i.width_px),
            "px (inside the image)",
        );
        c.range(
            &f("intrinsics.principal_point_px"),
            v,
            0.0,
            f64::from(i.height_px),
            "px (inside the image)",
        );
    }
    if !c.finite3(&f("pose.position_m"), p.position_m) {
        return false;
    }
    for v in p.position_m {
        c.range(&f("pose.position_m"), v, -WORLD_M, WORLD_M, "m");
    }
    for (name, v) in [
        ("yaw_rad", p.yaw_rad),
        ("pitch_rad", p.pitch_rad),
        ("roll_rad", p.roll_rad),
    ] {
        c.range(&f(&format!("pose.{name}")), v, -7.0, 7.0, "rad");
    }
    true
}

/// A camera's sensor: the upper bounds that keep the renderer's f32 arithmetic finite
/// (the electrons of a frame and their DN stay far inside f32's range).
fn sensor_limits(c: &mut Checker, at: &str, sn: &crate::SensorSpec) {
    for (name, v, max, unit) in [
        ("full_well_e", sn.full_well_e, 1e8, "e"),
        ("read_noise_e", sn.read_noise_e, 1e5, "e"),
        ("gain_dn_per_e", sn.gain_dn_per_e, 1e3, "DN/e"),
        (
            "radiance_scale_e_per_s",
            sn.radiance_scale_e_per_s,
            1e12,
            "e/s",
        ),
    ] {
        if v > max {
            c.fail(
                &format!("{at}.sensor.{name}"),
                format!("must be at most {max:e} {unit} (got {})", num(v)),
            );
        }
    }
}

/// A camera's exposure, response and noise.
fn sensor_response(c: &mut Checker, at: &str, sn: &crate::SensorSpec, fps: f64) {
    let f = |name: &str| format!("{at}.{name}");
    c.range(
        &f("sensor.exposure_s"),
        sn.exposure_s,
        1e-6,
        0.9 / fps.max(1e-3),
        "s (shorter than a frame)",
    );
    c.positive(&f("sensor.full_well_e"), sn.full_well_e);
    c.non_negative(&f("sensor.read_noise_e"), sn.read_noise_e);
    c.positive(&f("sensor.gain_dn_per_e"), sn.gain_dn_per_e);
    c.range(
        &f("sensor.black_level_dn"),
        sn.black_level_dn,
        0.0,
        254.0,
        "DN",
    );
    c.positive(
        &f("sensor.radiance_scale_e_per_s"),
        sn.radiance_scale_e_per_s,
    );
    c.range(&f("sensor.vignetting"), sn.vignetting, 0.0, 1.0, "");
    if sn.blur_samples == 0 || sn.blur_samples > 64 {
        c.fail(
            &f("sensor.blur_samples"),
            format!("must lie in [1, 64] (got {})", sn.blur_samples),
        );
    }
}

fn nalgebra_point(p: [f64; 3]) -> catchbench_camera::Point3<f64> {
    catchbench_camera::Point3::new(p[0], p[1], p[2])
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
    let mut c = Checker {
        problems: Vec::new(),
    };
    lens(&mut c, "", &cam.intrinsics, &cam.pose);
    c.problems
}
