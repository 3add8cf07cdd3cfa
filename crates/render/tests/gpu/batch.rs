//! Camera A's full frame and a 128x128 ROI both render; a batch of N requests returns N
//! frames in order with their camera, time and ROI; bad requests are errors, not panics.
//! Also prints the time per frame (informative only: tests never assert on wall time).

use crate::common::{ball_at, camera_a, ctx, quiet_sensor, request};
use catchbench_camera::Roi;
use catchbench_render::{
    BackendChoice, MAX_BALL_SAMPLES, NO_ADAPTER_HINT, RenderError, Renderer, SceneGeometry,
};
use std::time::Instant;

#[test]
fn full_frame_roi_and_batch() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    let cam = camera_a(0.06);
    let full = Roi::full(752, 480);
    let small = Roi {
        x0: 300,
        y0: 100,
        width: 128,
        height: 128,
    };
    let n = 5;
    let batch: Vec<_> = (0..n)
        .map(|k| {
            let mut r = request(
                cam,
                if k == 0 { full } else { small },
                ball_at([1.5, 0.0, 1.15]),
                quiet_sensor(),
            );
            r.t_mid_s = 0.1 + 0.005 * f64::from(k);
            r.camera_name = format!("cam{k}");
            r
        })
        .collect();
    let frames = renderer.render(&batch).unwrap();
    assert_eq!(frames.len(), n as usize);
    for (f, r) in frames.iter().zip(&batch) {
        assert_eq!(f.t_mid_s, r.t_mid_s);
        assert_eq!(f.camera, r.camera_name);
        assert_eq!(f.roi, r.roi);
        assert_eq!(f.pixels.len(), r.roi.len());
        // The scene is lit: no frame is black.
        assert!(f.pixels.iter().map(|&p| u64::from(p)).sum::<u64>() > 20 * r.roi.len() as u64);
    }
    // Timing (after the warm-up above).
    let t = Instant::now();
    renderer.render(&batch[..1]).unwrap();
    let full_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    renderer.render(&batch[1..]).unwrap();
    let roi_s = t.elapsed().as_secs_f64() / f64::from(n - 1);
    eprintln!(
        "timing on {}: full 752x480 frame {:.1} ms, 128x128 ROI frame {:.1} ms (batch of {})",
        ctx.describe(),
        full_s * 1e3,
        roi_s * 1e3,
        n - 1
    );
    // Empty batches are fine.
    assert!(renderer.render(&[]).unwrap().is_empty());
}

#[test]
fn bad_requests_are_errors() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::default()).unwrap();
    let cam = camera_a(0.0);
    let outside = Roi {
        x0: 700,
        y0: 0,
        width: 100,
        height: 10,
    };
    let err = renderer
        .render(&[request(cam, outside, Vec::new(), quiet_sensor())])
        .unwrap_err();
    assert!(
        matches!(err, RenderError::RoiOutOfSensor { index: 0, .. }),
        "{err}"
    );
    let many = ball_at([1.5, 0.0, 1.0]).repeat(MAX_BALL_SAMPLES + 1);
    let err = renderer
        .render(&[request(cam, Roi::full(752, 480), many, quiet_sensor())])
        .unwrap_err();
    assert!(matches!(err, RenderError::TooManySamples { .. }), "{err}");
    // A swept ball that turns 1 rad in half a 0.5 ms exposure (the rotation series hold
    // to 0.8), and one with a non-finite velocity, are refused by the field's name.
    for (velocity_m_s, angular_velocity_rad_s, field) in [
        (
            [6.0, 0.0, 0.0],
            [0.0, 4000.0, 0.0],
            "ball.angular_velocity_rad_s",
        ),
        ([f64::NAN, 0.0, 0.0], [0.0; 3], "ball.velocity_m_s"),
    ] {
        let mut swept = request(cam, Roi::full(752, 480), Vec::new(), quiet_sensor());
        swept.ball = catchbench_render::BallExposure::Swept(catchbench_render::BallMotion {
            pose: ball_at([1.5, 0.0, 1.0])[0],
            velocity_m_s,
            angular_velocity_rad_s,
        });
        let err = renderer.render(&[swept]).unwrap_err();
        assert!(
            matches!(err, RenderError::InvalidParameter { name, .. } if name == field),
            "{err}"
        );
    }
    // The renderer still works after refusing a batch.
    let ok = renderer.render(&[request(
        cam,
        Roi {
            x0: 0,
            y0: 0,
            width: 8,
            height: 3,
        },
        Vec::new(),
        quiet_sensor(),
    )]);
    assert_eq!(ok.unwrap()[0].pixels.len(), 24);
}

#[test]
fn backend_choice_parses() {
    assert_eq!(
        BackendChoice::parse("vulkan").unwrap(),
        BackendChoice::Vulkan
    );
    assert_eq!(BackendChoice::parse("GL").unwrap(), BackendChoice::Gl);
    assert_eq!(BackendChoice::parse("auto").unwrap(), BackendChoice::Auto);
    assert!(matches!(
        BackendChoice::parse("metal"),
        Err(RenderError::InvalidBackend { .. })
    ));
    let no = RenderError::NoAdapter {
        backends: "VULKAN".to_owned(),
        hint: "x".to_owned(),
    };
    assert!(no.to_string().contains("VULKAN"));
    assert!(NO_ADAPTER_HINT.contains("apt-get install mesa-vulkan-drivers"));
}

/// The context and the renderer can move to (and the context be shared across) threads.
#[test]
fn context_is_shareable() {
    fn assert_send_sync<T: Send + Sync>() {}
    fn assert_send<T: Send>() {}
    assert_send_sync::<catchbench_render::GpuContext>();
    assert_send::<Renderer>();
    let ctx = ctx();
    let handle = std::thread::spawn(move || {
        let mut r = Renderer::new(&ctx, &SceneGeometry::default()).unwrap();
        let roi = Roi {
            x0: 0,
            y0: 0,
            width: 16,
            height: 4,
        };
        r.render(&[request(camera_a(0.0), roi, Vec::new(), quiet_sensor())])
            .unwrap()
    });
    assert_eq!(handle.join().unwrap()[0].pixels.len(), 64);
}
