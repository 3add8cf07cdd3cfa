//! The cameras' checks: camera A (its faults, clock, optics, sensor and the geometry
//! that lets it see the throw), camera B (the same optics, its ROI, and standing in the
//! gate plane), and a `CAMERA.toml`'s lens and pose.

use super::{Checker, WORLD_M, num};
use crate::Scene;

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

/// Camera A: its faults, its clock, its optics and sensor, its size, its readout and its
/// geometry.
pub(super) fn camera_a(c: &mut Checker, s: &Scene) {
    let at = "cameras.a";
    let cam = &s.cameras.a;
    faults(c, at, cam);
    let f = |name: &str| format!("{at}.{name}");
    clock(c, at, cam.fps, cam.first_frame_after_release_s);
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
    camera_a_geometry(c, at, cam, s);
}

/// A camera's frame clock: its rate and the phase of its first frame after release.
fn clock(c: &mut Checker, at: &str, fps: f64, first_frame_after_release_s: f64) {
    c.range(&format!("{at}.fps"), fps, 0.1, 10_000.0, "frames/s");
    c.range(
        &format!("{at}.first_frame_after_release_s"),
        first_frame_after_release_s,
        0.0,
        1.0,
        "s",
    );
}

/// Camera A's faults: lost frames, a bump, the PC's timestamps, the lighting.
fn faults(c: &mut Checker, at: &str, cam: &crate::CameraSpec) {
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
}

/// Camera A stands beyond the gate, faces the ball, and sees the release point.
fn camera_a_geometry(c: &mut Checker, at: &str, cam: &crate::CameraSpec, s: &Scene) {
    let f = |name: &str| format!("{at}.{name}");
    let i = &cam.intrinsics;
    let p = &cam.pose;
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
pub(super) fn camera_b(c: &mut Checker, b: &crate::CameraBSpec, s: &Scene) {
    let at = "cameras.b";
    let f = |name: &str| format!("{at}.{name}");
    clock(c, at, b.fps, b.first_frame_after_release_s);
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
    let roi_ok = camera_b_roi(c, b);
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
    if roi_ok {
        camera_b_sees_the_passage(c, b, s);
    }
}

/// Camera B's ROI is not empty and lies on its sensor; false if not.
fn camera_b_roi(c: &mut Checker, b: &crate::CameraBSpec) -> bool {
    let (i, r) = (&b.intrinsics, &b.roi);
    let axes = [
        (
            "width_px", r.x_px, r.width_px, i.width_px, "columns", "wide",
        ),
        (
            "height_px",
            r.y_px,
            r.height_px,
            i.height_px,
            "rows",
            "high",
        ),
    ];
    let mut roi_ok = true;
    for (name, start, len, side, lines, across) in axes {
        let field = format!("cameras.b.roi.{name}");
        let end = u64::from(start) + u64::from(len);
        if len == 0 {
            c.fail(&field, "must be > 0".to_owned());
        } else if end > u64::from(side) {
            c.fail(
                &field,
                format!("the ROI's {lines} {start}..{end} leave the {side} px {across} sensor"),
            );
        } else {
            continue;
        }
        roi_ok = false;
    }
    roi_ok
}

/// The nominal passage (the gantry's centre in the gate plane) lies in front of camera B
/// and inside its ROI.
fn camera_b_sees_the_passage(c: &mut Checker, b: &crate::CameraBSpec, s: &Scene) {
    let f = |name: &str| format!("cameras.b.{name}");
    let r = &b.roi;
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
pub(super) fn lens(
    c: &mut Checker,
    at: &str,
    i: &catchbench_camera::Intrinsics,
    p: &catchbench_camera::Pose,
) -> bool {
    let f = |name: &str| in_section(at, name);
    c.pixels(&f("intrinsics.width_px"), i.width_px);
    c.pixels(&f("intrinsics.height_px"), i.height_px);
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
    pose(c, at, p)
}

/// A camera's pose: a finite position in the world and angles within a turn; false if
/// the position is unusable.
fn pose(c: &mut Checker, at: &str, p: &catchbench_camera::Pose) -> bool {
    let f = |name: &str| in_section(at, name);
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

/// `name` in the section `at` (none: the file's top level).
fn in_section(at: &str, name: &str) -> String {
    if at.is_empty() {
        name.to_owned()
    } else {
        format!("{at}.{name}")
    }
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
