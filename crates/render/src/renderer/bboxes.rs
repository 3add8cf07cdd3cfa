//! Pixel boxes that surely contain the ball and the gripper, and their parts inside a ROI:
//! where the ball and gripper passes re-trace.

use catchbench_camera::Camera;
use nalgebra::Point3;

/// Margin of the ball's pixel bounding box: relative to its apparent radius, to cover the
/// lens distortion's local magnification, and absolute, for the anti-aliasing footprint.
const BBOX_RELATIVE_MARGIN: f64 = 0.25;

/// Absolute margin of the ball's bounding box, pixels.
const BBOX_ABSOLUTE_MARGIN_PX: f64 = 3.0;

/// Pixel bounding box `[u0, v0, u1, v1]` (inclusive) that surely contains the ball over
/// the exposure (`exposure_s` long): all its samples, or a swept ball at both ends of its
/// path (the path is straight, so the two ends' boxes hold it); the whole sensor when the
/// ball is too close to (or behind) the camera.
pub(super) fn ball_bbox(camera: &Camera, ball: &crate::BallExposure, exposure_s: f64) -> [i32; 4] {
    match ball {
        crate::BallExposure::Absent => spheres_bbox(camera, std::iter::empty()),
        crate::BallExposure::Sampled(samples) => {
            spheres_bbox(camera, samples.iter().map(|s| (s.center_m, s.radius_m)))
        }
        crate::BallExposure::Swept(m) => {
            let end = |sign: f64| {
                let c = m.pose.center_m;
                let v = m.velocity_m_s;
                let dt = sign * 0.5 * exposure_s;
                (
                    [c[0] + v[0] * dt, c[1] + v[1] * dt, c[2] + v[2] * dt],
                    m.pose.radius_m,
                )
            };
            spheres_bbox(camera, [end(-1.0), end(1.0)].into_iter())
        }
    }
}

/// The part `[x0, y0, width, height]` of the inclusive pixel box `b` inside `roi`, if any.
pub(super) fn within_roi(b: [i32; 4], roi: catchbench_camera::Roi) -> Option<[u32; 4]> {
    let x0 = i64::from(b[0]).max(i64::from(roi.x0));
    let y0 = i64::from(b[1]).max(i64::from(roi.y0));
    let x1 = (i64::from(b[2]) + 1).min(i64::from(roi.x0) + i64::from(roi.width));
    let y1 = (i64::from(b[3]) + 1).min(i64::from(roi.y0) + i64::from(roi.height));
    // Inside the ROI, so all of these fit in u32.
    (x1 > x0 && y1 > y0).then(|| [x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32])
}

/// The part of `roi` where the gripper disc centred at `center_m` can change a frame's
/// pixels (the gripper pass's job there); `None` where it cannot reach `roi`. Outside it
/// a frame's pixels are those of the same frame without the gripper, byte for byte.
pub fn gripper_window(
    camera: &Camera,
    center_m: [f64; 3],
    disc: &crate::Disc,
    roi: catchbench_camera::Roi,
) -> Option<catchbench_camera::Roi> {
    within_roi(gripper_bbox(camera, center_m, disc), roi).map(|[x0, y0, width, height]| {
        catchbench_camera::Roi {
            x0,
            y0,
            width,
            height,
        }
    })
}

/// Pixel bounding box that surely contains the gripper disc centred at `center_m`: that
/// of its bounding sphere.
pub(super) fn gripper_bbox(camera: &Camera, center_m: [f64; 3], disc: &crate::Disc) -> [i32; 4] {
    let r = disc.radius_m.hypot(0.5 * disc.thickness_m);
    spheres_bbox(camera, std::iter::once((center_m, r)))
}

/// Pixel bounding box `[u0, v0, u1, v1]` (inclusive) that surely contains the spheres
/// (centre, radius, m); the whole sensor when one is too close to (or behind) the camera.
fn spheres_bbox(camera: &Camera, spheres: impl Iterator<Item = ([f64; 3], f64)>) -> [i32; 4] {
    let w = camera.intrinsics.width_px as i32;
    let h = camera.intrinsics.height_px as i32;
    let full = [0, 0, w - 1, h - 1];
    let mut bbox = [i32::MAX, i32::MAX, i32::MIN, i32::MIN];
    for (center_m, radius_m) in spheres {
        let c = Point3::from(center_m);
        if camera.depth(&c) < 2.0 * radius_m {
            return full;
        }
        let (Ok(uv), Ok(r)) = (camera.project(&c), camera.apparent_radius_px(&c, radius_m)) else {
            return full;
        };
        let m = r * (1.0 + BBOX_RELATIVE_MARGIN) + BBOX_ABSOLUTE_MARGIN_PX;
        let lo = |x: f64| (x - m).floor().clamp(-1.0e6, 1.0e6) as i32;
        let hi = |x: f64| (x + m).ceil().clamp(-1.0e6, 1.0e6) as i32;
        bbox = [
            bbox[0].min(lo(uv[0])),
            bbox[1].min(lo(uv[1])),
            bbox[2].max(hi(uv[0])),
            bbox[3].max(hi(uv[1])),
        ];
    }
    bbox
}
