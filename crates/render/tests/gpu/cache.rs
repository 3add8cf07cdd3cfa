//! The static scene's caches: two cameras rendered in turn (camera A's frames and camera
//! B's strips, a batch holding one of them at a time, as the loop renders them) each trace
//! their static scene once, not again at every turn; and a batch that mixes frames with
//! and without a ball, a gripper or untraced background gives each frame the bytes it has
//! alone.

use crate::common::{ball_at, camera_a, ctx, quiet_sensor, request};
use catchbench_camera::{Camera, Intrinsics, Pose, Roi};
use catchbench_render::{FrameRequest, Renderer, SceneGeometry, SensorModel};

/// A camera at the side of the flight, looking across it (as camera B does).
fn side_camera() -> Camera {
    Camera {
        intrinsics: Intrinsics::ueye(3.5e-3),
        pose: Pose {
            position_m: [3.0, -0.8, 1.2],
            yaw_rad: std::f64::consts::FRAC_PI_2,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    }
}

#[test]
fn two_cameras_in_turn_trace_their_static_scenes_once() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    let a = request(
        camera_a(0.06),
        Roi::full(752, 480),
        Vec::new(),
        quiet_sensor(),
    );
    let strip = Roi {
        x0: 0,
        y0: 176,
        width: 752,
        height: 128,
    };
    let b = request(
        side_camera(),
        strip,
        ball_at([3.0, 0.0, 1.2]),
        quiet_sensor(),
    );
    let first_a = renderer.render(std::slice::from_ref(&a)).unwrap();
    let after_a = renderer.traced_background_px();
    assert_eq!(after_a, 752 * 480, "camera A's whole sensor");
    let first_b = renderer.render(std::slice::from_ref(&b)).unwrap();
    let after_b = renderer.traced_background_px();
    assert!(after_b - after_a >= strip.len() as u64, "camera B's strip");
    for _ in 0..3 {
        assert_eq!(renderer.render(std::slice::from_ref(&a)).unwrap(), first_a);
        assert_eq!(renderer.render(std::slice::from_ref(&b)).unwrap(), first_b);
    }
    assert_eq!(renderer.traced_background_px(), after_b, "traced again");
}

#[test]
fn a_mixed_batch_gives_each_frame_its_own_bytes() {
    let ctx = ctx();
    let geometry = SceneGeometry::paper_like(3.0);
    let sensor = SensorModel::default();
    let window = |x0: u32, y0: u32| Roi {
        x0,
        y0,
        width: 98,
        height: 98,
    };
    let cam = camera_a(0.06);
    let around = |p: [f64; 3]| {
        let [u, v] = cam.project(&catchbench_camera::Point3::from(p)).unwrap();
        window(u as u32 - 49, v as u32 - 49)
    };
    let (ball, grip) = (around([1.5, 0.0, 1.15]), around([3.0, 0.0, 1.0]));
    let with = |roi: Roi, ball: bool, gripper: Option<[f64; 3]>, seed: u64| FrameRequest {
        gripper_center_m: gripper,
        noise_seed: seed,
        ..request(
            cam,
            roi,
            if ball {
                ball_at([1.5, 0.0, 1.15])
            } else {
                Vec::new()
            },
            sensor,
        )
    };
    let gripper = Some([3.0, 0.0, 1.0]);
    let batch = vec![
        with(ball, false, None, 1),
        with(ball, true, None, 2),
        with(Roi::full(752, 480), false, gripper, 3),
        with(window(10, 10), true, gripper, 4),
        with(grip, true, gripper, 5),
        with(ball, true, gripper, 6),
        request(
            side_camera(),
            window(330, 200),
            ball_at([3.0, 0.0, 1.2]),
            sensor,
        ),
        with(window(600, 370), false, None, 7),
    ];
    let mut together = Renderer::new(&ctx, &geometry).unwrap();
    let frames = together.render(&batch).unwrap();
    // The ball and the gripper are where the windows are: their passes have work.
    assert_ne!(frames[0].pixels, frames[1].pixels, "no ball in the window");
    let plain = together.render(&[with(grip, true, None, 5)]).unwrap();
    assert_ne!(
        frames[4].pixels, plain[0].pixels,
        "no gripper in the window"
    );
    for (k, (frame, req)) in frames.iter().zip(&batch).enumerate() {
        // Alone, on a renderer that has traced nothing yet.
        let mut alone = Renderer::new(&ctx, &geometry).unwrap();
        let expected = alone.render(std::slice::from_ref(req)).unwrap();
        assert_eq!(frame, &expected[0], "frame {k}");
    }
}
