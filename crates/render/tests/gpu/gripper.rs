//! The gripper is a dynamic object, like the ball: drawn where each request puts it, not
//! part of the cached static scene. A frame does not depend on where the gripper was in
//! the frames rendered before it, and the pixels the gripper changes are those of its
//! disc, seen through the camera (its centre projects to their centroid).

use crate::common::{ball_at, camera_a, ctx, quiet_sensor, request};
use catchbench_camera::{Point3, Roi};
use catchbench_render::{FrameRequest, Renderer, SceneGeometry};

const FULL: Roi = Roi {
    x0: 0,
    y0: 0,
    width: 752,
    height: 480,
};

fn with_gripper(g: Option<[f64; 3]>) -> FrameRequest {
    let mut r = request(
        camera_a(0.06),
        FULL,
        ball_at([1.5, 0.0, 1.15]),
        quiet_sensor(),
    );
    r.gripper_center_m = g;
    r
}

/// A frame rendered after frames with the gripper elsewhere (in one batch, and in earlier
/// batches of the same renderer) is byte for byte the frame a fresh renderer gives.
#[test]
fn a_frame_does_not_depend_on_where_the_gripper_was_before() {
    let ctx = ctx();
    let scene = SceneGeometry::paper_like(3.0);
    let places = [[3.0, 0.0, 1.0], [3.0, 0.12, 0.9], [3.0, -0.15, 1.1]];
    let mut fresh = Vec::new();
    for g in places {
        let mut r = Renderer::new(&ctx, &scene).unwrap();
        fresh.push(r.render(&[with_gripper(Some(g))]).unwrap().pop().unwrap());
    }
    let mut shared = Renderer::new(&ctx, &scene).unwrap();
    let batch: Vec<_> = places.iter().map(|&g| with_gripper(Some(g))).collect();
    let in_batch = shared.render(&batch).unwrap();
    for (a, b) in in_batch.iter().zip(&fresh) {
        assert!(
            a.pixels == b.pixels,
            "a batch's frame differs from a fresh render"
        );
    }
    // Again, one by one, in reverse order, after the batch.
    for (g, b) in places.iter().zip(&fresh).rev() {
        let f = shared
            .render(&[with_gripper(Some(*g))])
            .unwrap()
            .pop()
            .unwrap();
        assert!(
            f.pixels == b.pixels,
            "a later frame depends on earlier gripper positions"
        );
    }
}

/// The pixels the gripper changes (against the frame without it) surround the projection
/// of its centre (their centroid within 1 px of it: the disc faces the camera almost
/// squarely), lie within its apparent radius plus its thickness's perspective and the
/// anti-aliasing footprint, and move with it.
#[test]
fn the_gripper_is_drawn_where_the_request_puts_it() {
    let ctx = ctx();
    let scene = SceneGeometry::paper_like(3.0);
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    let none = r.render(&[with_gripper(None)]).unwrap().pop().unwrap();
    let cam = camera_a(0.06);
    for g in [[3.0, 0.0, 1.0], [3.0, 0.12, 0.9], [3.0, -0.15, 1.1]] {
        let f = r.render(&[with_gripper(Some(g))]).unwrap().pop().unwrap();
        let changed: Vec<(f64, f64)> = (0..FULL.len())
            .filter(|&i| f.pixels[i] != none.pixels[i])
            .map(|i| ((i % 752) as f64, (i / 752) as f64))
            .collect();
        assert!(
            changed.len() > 100,
            "the gripper at {g:?} changes {} pixels",
            changed.len()
        );
        let c = Point3::new(g[0], g[1], g[2]);
        let [u, v] = cam.project(&c).unwrap();
        let radius_px = cam.apparent_radius_px(&c, scene.gripper.radius_m).unwrap();
        let n = changed.len() as f64;
        let (mu, mv) = changed
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
        assert!(
            (mu - u).hypot(mv - v) < 1.0,
            "centroid ({mu:.2}, {mv:.2}) against the projected centre ({u:.2}, {v:.2})"
        );
        let reach = radius_px * 1.1 + 2.0;
        let far = changed
            .iter()
            .map(|(x, y)| (x - u).hypot(y - v))
            .fold(0.0, f64::max);
        assert!(
            far <= reach,
            "a changed pixel {far:.1} px from the centre (disc {radius_px:.1} px)"
        );
    }
}

/// What the bench relies on to render each re-planning lane's gripper and not its whole
/// frame: two frames that differ only in the gripper's place are byte for byte the same
/// outside the parts of the frame `gripper_window` gives for the two places, and that
/// part rendered alone is byte for byte the same part of the whole frame (the second
/// place hides part of the ball, so that its part holds the ball pass's pixels too).
#[test]
fn a_gripper_changes_a_frame_only_inside_its_window() {
    let ctx = ctx();
    let scene = SceneGeometry::paper_like(3.0);
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    let cam = camera_a(0.06);
    let (a, b) = ([3.0, 0.0, 1.1], [3.0, 0.01, 1.22]);
    let frames = r
        .render(&[with_gripper(Some(a)), with_gripper(Some(b))])
        .unwrap();
    let parts: Vec<Roi> = [a, b]
        .iter()
        .filter_map(|&g| catchbench_render::gripper_window(&cam, g, &scene.gripper, FULL))
        .collect();
    assert_eq!(parts.len(), 2, "both grippers are in view");
    let inside = |x: u32, y: u32| {
        parts
            .iter()
            .any(|p| x >= p.x0 && x < p.x0 + p.width && y >= p.y0 && y < p.y0 + p.height)
    };
    let mut differing = 0;
    for (i, (pa, pb)) in frames[0].pixels.iter().zip(&frames[1].pixels).enumerate() {
        let (x, y) = (i as u32 % FULL.width, i as u32 / FULL.width);
        if pa != pb {
            differing += 1;
            assert!(
                inside(x, y),
                "pixel ({x}, {y}) changed outside the grippers' windows"
            );
        }
    }
    assert!(
        differing > 100,
        "moving the gripper changed only {differing} pixels"
    );
    let part = parts[1];
    let ball = cam.project(&Point3::new(1.5, 0.0, 1.15)).unwrap();
    assert!(
        ball[0] >= f64::from(part.x0)
            && ball[0] < f64::from(part.x0 + part.width)
            && ball[1] >= f64::from(part.y0)
            && ball[1] < f64::from(part.y0 + part.height),
        "the ball at {ball:?} is not in the part {part:?}"
    );
    let mut alone = with_gripper(Some(b));
    alone.roi = part;
    let patch = r.render(&[alone]).unwrap().pop().unwrap();
    for (row, line) in patch.pixels.chunks_exact(part.width as usize).enumerate() {
        let at = (part.y0 as usize + row) * FULL.width as usize + part.x0 as usize;
        assert!(
            line == &frames[1].pixels[at..at + part.width as usize],
            "row {row} of the part rendered alone differs from the whole frame's"
        );
    }
}
