//! The rendered ball must sit where the camera model projects it, and be as large as it
//! says: background-subtracted mask centroid within 0.3 px of `Camera::project(centre)`
//! and mask minor semi-axis within 0.3 px of the silhouette's, at 2.5, 4 and 6 m, on axis
//! and near the sensor's corners, without and with lens distortion.
//!
//! The silhouette of a sphere (centre at camera depth Z, radius R) through a pinhole is
//! an ellipse whose minor (tangential) semi-axis is exactly `f R / sqrt(Z^2 - R^2)`
//! (solve `(p.c)^2 = |p|^2 (|c|^2 - R^2)` on the plane z = 1); `apparent_radius_px`
//! returns exactly that, and the render is checked against it everywhere.
//!
//! Expected errors (all well below the bound): the silhouette's centre lies
//! `~f (R/Z)^2 tan(theta)` outward of the projected centre (< 0.07 px here); k1 = -0.1
//! shrinks the tangential size near the corners by about `1 + k1 r^2` (~0.9 %, < 0.17 px
//! at 2.5 m); thresholding at half the ball's median contrast on a textured ball biases
//! the radius by < 0.1 px.

use crate::common::{ball_at, ctx, request};
use catchbench_camera::{Camera, Distortion, Intrinsics, Pose, Roi};
use catchbench_render::{Lighting, PlaneMaterial, Renderer, SceneGeometry, SensorModel};
use nalgebra::{Point3, Vector3};

/// Centroid and radius tolerance, pixels (the sub-pixel accuracy requirement).
const TOLERANCE_PX: f64 = 0.3;
/// ROI side around each ball, pixels (a 2.5 m ball is ~36 px across).
const ROI_SIDE: u32 = 96;

/// Flat scene for geometry: dark uniform wall, no floor, ambient-only light, so the ball
/// (albedo 0.62-0.87) stands out by 120-170 DN everywhere on its disc.
fn flat_scene() -> SceneGeometry {
    SceneGeometry {
        floor_z_m: None,
        back_wall_x_m: Some(-1.5),
        wall: PlaneMaterial::uniform(0.05),
        lighting: Lighting {
            key_direction: [1.0, 0.0, 0.0],
            key_radiance: 0.0,
            ambient_radiance: 1.0,
            background_radiance: 0.05,
        },
        ..SceneGeometry::default()
    }
}

fn camera(distortion: Distortion) -> Camera {
    let mut intrinsics = Intrinsics::ueye(8e-3);
    intrinsics.distortion = distortion;
    Camera {
        intrinsics,
        pose: Pose {
            position_m: [6.0, 0.0, 1.4],
            yaw_rad: std::f64::consts::PI,
            pitch_rad: 0.03,
            roll_rad: 0.01,
        },
    }
}

/// World point at camera depth `depth_m` seen at pixel (u, v).
fn point_at_pixel(cam: &Camera, u: f64, v: f64, depth_m: f64) -> [f64; 3] {
    let (x, y) = cam.pixel_to_normalized(u, v);
    let p = cam.pose.world_from_camera() * Vector3::new(x * depth_m, y * depth_m, depth_m)
        + cam.pose.center().coords;
    [p.x, p.y, p.z]
}

fn roi_around(cam: &Camera, uv: [f64; 2]) -> Roi {
    let w = cam.intrinsics.width_px;
    let h = cam.intrinsics.height_px;
    let half = f64::from(ROI_SIDE / 2);
    let x0 = ((uv[0] - half).round().max(0.0) as u32).min(w - ROI_SIDE);
    let y0 = ((uv[1] - half).round().max(0.0) as u32).min(h - ROI_SIDE);
    Roi {
        x0,
        y0,
        width: ROI_SIDE,
        height: ROI_SIDE,
    }
}

/// Mask centroid, minor semi-axis (2 sqrt(smallest covariance eigenvalue), exact for a
/// uniform ellipse) and area radius of |I - B| above half the ball's median contrast.
fn measure(ball: &[u8], bg: &[u8], roi: Roi) -> ([f64; 2], f64, f64) {
    /// A first, loose threshold: a third of the darkest (seam) contrast, 200 * (0.62 - 0.05) DN.
    const FIRST_THRESHOLD_DN: i32 = 38;
    let diff: Vec<i32> = ball
        .iter()
        .zip(bg)
        .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
        .collect();
    let mut inside: Vec<i32> = diff
        .iter()
        .copied()
        .filter(|&d| d > FIRST_THRESHOLD_DN)
        .collect();
    assert!(
        inside.len() > 50,
        "ball not found: {} mask pixels",
        inside.len()
    );
    inside.sort_unstable();
    let threshold = inside[inside.len() / 2] / 2;
    let (mut n, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &d) in diff.iter().enumerate() {
        if d > threshold {
            let x = f64::from(roi.x0) + (i as u32 % roi.width) as f64;
            let y = f64::from(roi.y0) + (i as u32 / roi.width) as f64;
            n += 1.0;
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            sxy += x * y;
        }
    }
    let (cx, cy) = (sx / n, sy / n);
    let (vxx, vyy, vxy) = (sxx / n - cx * cx, syy / n - cy * cy, sxy / n - cx * cy);
    let tr = vxx + vyy;
    let det = vxx * vyy - vxy * vxy;
    let lambda_min = tr / 2.0 - (tr * tr / 4.0 - det).max(0.0).sqrt();
    (
        [cx, cy],
        2.0 * lambda_min.sqrt(),
        (n / std::f64::consts::PI).sqrt(),
    )
}

fn check(distortion: Distortion) {
    let ctx = ctx();
    let scene = flat_scene();
    let mut renderer = Renderer::new(&ctx, &scene).unwrap();
    let cam = camera(distortion);
    let sensor = SensorModel {
        noise: false,
        ..SensorModel::default()
    };
    let targets = [
        (375.5, 239.5),
        (45.0, 45.0),
        (707.0, 436.0),
        (60.0, 420.0),
        (690.0, 55.0),
    ];
    let mut cases = Vec::new();
    let mut requests = Vec::new();
    for &depth in &[2.5, 4.0, 6.0] {
        for &(u, v) in &targets {
            let c = point_at_pixel(&cam, u, v, depth);
            let p = Point3::from(c);
            let uv = cam.project(&p).unwrap();
            let radius_m = catchbench_render::TENNIS_BALL_RADIUS_M;
            let r = cam.apparent_radius_px(&p, radius_m).unwrap();
            let z = cam.depth(&p);
            let f = cam.intrinsics.focal_px();
            let exact = f * radius_m / (z * z - radius_m.powi(2)).sqrt();
            let roi = roi_around(&cam, uv);
            // A rotated ball, so the seam crosses the visible disc.
            let mut samples = ball_at(c);
            samples[0].rotation_xyzw = [0.3, -0.2, 0.5, 0.787_4];
            requests.push(request(cam, roi, samples, sensor));
            requests.push(request(cam, roi, Vec::new(), sensor));
            cases.push((depth, uv, r, exact, roi));
        }
    }
    let frames = renderer.render(&requests).unwrap();
    let mut worst = (0.0_f64, 0.0_f64);
    for (k, &(depth, uv, r, exact, roi)) in cases.iter().enumerate() {
        let (c, minor, area_r) = measure(&frames[2 * k].pixels, &frames[2 * k + 1].pixels, roi);
        let (du, dv) = (c[0] - uv[0], c[1] - uv[1]);
        let e_c = du.hypot(dv);
        let e_r = (minor - exact).abs();
        eprintln!(
            "depth {depth} m at ({:.1}, {:.1}): centroid error ({du:+.3}, {dv:+.3}) px, \
             minor semi-axis {minor:.3} px (area radius {area_r:.3}) vs silhouette \
             {exact:.3} px, apparent_radius_px {r:.3} px",
            uv[0], uv[1]
        );
        assert!(
            e_c < TOLERANCE_PX,
            "centroid off by {e_c:.3} px at depth {depth}, {uv:?}"
        );
        assert!(
            e_r < TOLERANCE_PX,
            "radius off by {e_r:.3} px at depth {depth}, {uv:?}"
        );
        // The camera model's formula and the closed form agree to rounding.
        assert!(
            (r - exact).abs() < 1e-9,
            "apparent_radius_px {r} vs {exact}"
        );
        let e_a = (minor - r).abs();
        assert!(
            e_a < TOLERANCE_PX,
            "apparent_radius_px off by {e_a:.3} px at {uv:?}"
        );
        worst = (worst.0.max(e_c), worst.1.max(e_r));
    }
    eprintln!(
        "worst centroid error {:.3} px, worst radius error {:.3} px",
        worst.0, worst.1
    );
}

#[test]
fn ball_matches_projection_without_distortion() {
    check(Distortion::default());
}

#[test]
fn ball_matches_projection_with_distortion() {
    check(Distortion {
        k1: -0.1,
        p1: 1e-3,
        ..Distortion::default()
    });
}

/// Motion blur: a ball moving 12 px sideways during the exposure (16 samples) smears into
/// the convolution of its disc with the path, so the contrast-weighted centroid is the
/// mean of the samples' projections (within the 0.3 px bound) and the weighted variance
/// along the motion grows by the path's `L^2 (n^2 - 1) / (12 n^2)` over the static ball's
/// (within 5 %; subtracting the static ball's moments removes its own anisotropy, e.g. the
/// off-axis ellipse; what remains is quantisation of the smear's faint ends).
#[test]
fn motion_blur_smears_along_the_path() {
    let ctx = ctx();
    let scene = flat_scene();
    let mut renderer = Renderer::new(&ctx, &scene).unwrap();
    let cam = camera(Distortion::default());
    let depth = 4.0;
    let c0 = point_at_pixel(&cam, 300.0, 200.0, depth);
    let path_px = 12.0;
    let n = 16;
    // Camera-frame +x (image right) in world coordinates, scaled to `path_px` pixels.
    let right =
        cam.pose.world_from_camera() * Vector3::x() * (path_px * depth / cam.intrinsics.focal_px());
    let samples: Vec<_> = (0..n)
        .map(|k| {
            let s = (f64::from(k) + 0.5) / f64::from(n) - 0.5;
            let mut b = ball_at([
                c0[0] + s * right.x,
                c0[1] + s * right.y,
                c0[2] + s * right.z,
            ]);
            b[0].rotation_xyzw = [0.0, 0.0, 0.0, 1.0];
            b[0]
        })
        .collect();
    let mean_uv = samples.iter().fold([0.0, 0.0], |acc, s| {
        let uv = cam.project(&Point3::from(s.center_m)).unwrap();
        [acc[0] + uv[0] / f64::from(n), acc[1] + uv[1] / f64::from(n)]
    });
    let roi = roi_around(&cam, mean_uv);
    let sensor = SensorModel {
        noise: false,
        ..SensorModel::default()
    };
    let frames = renderer
        .render(&[
            request(cam, roi, samples, sensor),
            request(cam, roi, Vec::new(), sensor),
            request(cam, roi, ball_at(c0), sensor),
        ])
        .unwrap();
    let (c, blurred) = weighted_moments(&frames[0].pixels, &frames[1].pixels, roi);
    let (_, still) = weighted_moments(&frames[2].pixels, &frames[1].pixels, roi);
    let excess = blurred - still;
    let want = path_px * path_px * (f64::from(n * n) - 1.0) / (12.0 * f64::from(n * n));
    eprintln!(
        "blur: centroid ({:.3}, {:.3}) vs ({:.3}, {:.3}); variance excess {excess:.2} px^2 \
         (blurred {blurred:.2}, still {still:.2}) vs {want:.2} px^2",
        c[0], c[1], mean_uv[0], mean_uv[1]
    );
    assert!((c[0] - mean_uv[0]).hypot(c[1] - mean_uv[1]) < TOLERANCE_PX);
    assert!(
        (excess / want - 1.0).abs() < 0.05,
        "variance excess {excess} vs {want}"
    );
}

/// |I - B|-weighted centroid and (variance along x - variance along y).
fn weighted_moments(ball: &[u8], bg: &[u8], roi: Roi) -> ([f64; 2], f64) {
    let (mut w, mut sx, mut sy, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, (&a, &b)) in ball.iter().zip(bg).enumerate() {
        let d = (f64::from(a) - f64::from(b)).abs();
        let x = f64::from(roi.x0) + f64::from(i as u32 % roi.width);
        let y = f64::from(roi.y0) + f64::from(i as u32 / roi.width);
        w += d;
        sx += d * x;
        sy += d * y;
        sxx += d * x * x;
        syy += d * y * y;
    }
    let (cx, cy) = (sx / w, sy / w);
    ([cx, cy], (sxx / w - cx * cx) - (syy / w - cy * cy))
}
