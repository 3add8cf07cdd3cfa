//! Any board a user has, and wide-angle lenses: a board whose 180° turn looks the same (9 x 7 squares, 8 x 6 inner corners)
//! seen through a wide-angle lens (k1 = −0.25, k2 = 0.06, as OpenCV's sample camera)
//! must be found and calibrated as well as through a mild one (k1 = −0.05).
//!
//! Eight views per lens are rendered here on the CPU (each pixel's 3 x 3 jittered samples
//! undistorted by Newton's method and cast onto the board plane, 2 DN noise). Every inner
//! corner must be found within 0.2 px of its exact distorted projection (3 x 3 samples
//! alias a little more than the 8 x 8 of `calib_corners.rs`; up to the
//! board's 180° turn, which the finder cannot and need not tell), and the calibration
//! must give back the focal length within 0.2 %, the principal point within 1 px, k1
//! within 0.01 and an RMS reprojection below 0.1 px, for both lenses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "common/board.rs"]
mod board;

use board::pose;
use catchbench_camera::Distortion;
use catchbench_vision::calib::{self, Board, CornerParams, RefineOptions, SensorGeometry, View};
use nalgebra::{Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const W: usize = 480;
const H: usize = 360;
const F_PX: f64 = 400.0;
const CX: f64 = 243.2;
const CY: f64 = 178.7;

/// 9 x 7 squares: both counts odd, so a 180° turn maps the board onto itself.
fn board() -> Board {
    Board::new(9, 7, 0.03).unwrap()
}

/// The exact pixel of camera point `p` through the lens.
fn project(d: &Distortion, p: &Vector3<f64>) -> [f64; 2] {
    let (xd, yd) = d.distort(p.x / p.z, p.y / p.z);
    [F_PX * xd + CX, F_PX * yd + CY]
}

/// Renders the board at `p_camera = r p_board + t` through lens `d` (3 x 3 jittered
/// samples per pixel, each undistorted by Newton's method); returns the image and the
/// exact projections of the inner corners (row-major).
fn render(
    b: &Board,
    d: &Distortion,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
    seed: u64,
) -> (Vec<u8>, Vec<[f64; 2]>) {
    let mut jitter_rng = ChaCha8Rng::seed_from_u64(seed);
    let mut jitter = move || jitter_rng.random::<f64>();
    let ray = |pu: f64, pv: f64| {
        let (x, y) = d.undistort((pu - CX) / F_PX, (pv - CY) / F_PX);
        Vector3::new(x, y, 1.0)
    };
    let sampling = board::Sampling {
        width: W,
        height: H,
        samples: 3,
        ray: &ray,
        jitter: &mut jitter,
    };
    let img = board::render(
        b,
        r,
        t,
        sampling,
        &mut ChaCha8Rng::seed_from_u64(seed + 1000),
    );
    let truth = b
        .object_points()
        .iter()
        .map(|o| project(d, &(r * Vector3::new(o[0], o[1], 0.0) + t)))
        .collect();
    (img, truth)
}

/// Views spread over the image (the corners reach where the wide lens bends most) and
/// tilted by up to 0.4 rad, at several in-plane turns.
const POSES: [(f64, f64, f64, [f64; 3]); 8] = [
    (0.0, 0.0, 0.1, [0.0, 0.0, 0.42]),
    (0.3, 0.0, 0.0, [0.07, 0.05, 0.5]),
    (0.0, 0.35, 0.3, [-0.07, -0.05, 0.5]),
    (-0.3, 0.2, -0.2, [0.07, -0.05, 0.5]),
    (0.25, -0.3, 1.2, [-0.07, 0.05, 0.5]),
    (-0.2, -0.35, 2.5, [0.0, 0.04, 0.48]),
    (0.4, 0.1, -0.6, [0.04, -0.03, 0.52]),
    (-0.1, 0.3, std::f64::consts::PI, [-0.03, 0.0, 0.46]),
];

/// The worst corner error of `found` against `truth` or its 180° turn (the better).
fn corner_error(found: &[[f64; 2]], truth: &[[f64; 2]]) -> f64 {
    let worst = |rev: bool| {
        found
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let q = if rev {
                    truth[truth.len() - 1 - k]
                } else {
                    truth[k]
                };
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    };
    worst(false).min(worst(true))
}

fn finds_and_calibrates(d: Distortion, tag: &str) {
    let b = board();
    assert!(b.turn_symmetric());
    let mut views = Vec::new();
    for (i, &(ax, ay, az, centre)) in POSES.iter().enumerate() {
        let (r, t) = pose(ax, ay, az, centre, &b);
        let (img, truth) = render(&b, &d, &r, &t, 100 + i as u64);
        for q in &truth {
            assert!(
                q[0] > 10.0 && q[1] > 10.0 && q[0] < W as f64 - 10.0 && q[1] < H as f64 - 10.0,
                "{tag} view {i}: corner {q:?} near the edge (a test set-up error)"
            );
        }
        let found = calib::find_corners(&img, W, H, &b, &CornerParams::default())
            .unwrap_or_else(|e| panic!("{tag} view {i}: {e}"));
        assert_eq!(found.len(), b.corner_count());
        let e = corner_error(&found, &truth);
        eprintln!("{tag} view {i}: worst corner error {e:.4} px");
        assert!(e < 0.2, "{tag} view {i}: a corner {e} px off");
        views.push(View {
            image_points_px: found,
        });
    }
    let sensor = SensorGeometry {
        width_px: W as u32,
        height_px: H as u32,
        pixel_pitch_m: 1.0,
    };
    let cal = calib::calibrate(&views, &b, &sensor, &[], &RefineOptions::default()).unwrap();
    let k = &cal.intrinsics().unwrap();
    let [cx, cy] = k.principal_point();
    eprintln!(
        "{tag}: f {:.3} px (true {F_PX}), c ({cx:.3}, {cy:.3}) (true ({CX}, {CY})), k1 {:.4} \
         (true {}), k2 {:.4} (true {}), RMS {:.4} px",
        k.focal_px(),
        k.distortion.k1,
        d.k1,
        k.distortion.k2,
        d.k2,
        cal.rms_px
    );
    assert!(
        (k.focal_px() - F_PX).abs() < 0.002 * F_PX,
        "{tag}: f {}",
        k.focal_px()
    );
    assert!(
        ((cx - CX).powi(2) + (cy - CY).powi(2)).sqrt() < 1.0,
        "{tag}: c ({cx}, {cy})"
    );
    assert!(
        (k.distortion.k1 - d.k1).abs() < 0.01,
        "{tag}: k1 {}",
        k.distortion.k1
    );
    assert!(cal.rms_px < 0.1, "{tag}: RMS {}", cal.rms_px);
}

#[test]
fn wide_angle_lens_and_a_turn_symmetric_board() {
    finds_and_calibrates(
        Distortion {
            k1: -0.25,
            k2: 0.06,
            ..Distortion::default()
        },
        "wide",
    );
}

#[test]
fn mild_lens_and_a_turn_symmetric_board() {
    finds_and_calibrates(
        Distortion {
            k1: -0.05,
            ..Distortion::default()
        },
        "mild",
    );
}

/// Such a board cannot anchor a world pose: its axes are known only up to the turn.
#[test]
fn turn_symmetric_board_is_refused_as_a_world_anchor() {
    let b = board();
    let d = Distortion::default();
    let views: Vec<View> = POSES
        .iter()
        .take(3)
        .map(|&(ax, ay, az, c)| {
            let (r, t) = pose(ax, ay, az, c, &b);
            View {
                image_points_px: b
                    .object_points()
                    .iter()
                    .map(|o| project(&d, &(r * Vector3::new(o[0], o[1], 0.0) + t)))
                    .collect(),
            }
        })
        .collect();
    let sensor = SensorGeometry {
        width_px: W as u32,
        height_px: H as u32,
        pixel_pitch_m: 1.0,
    };
    let world = [calib::WorldBoard {
        view: 0,
        pose: calib::BoardPose {
            origin_m: [0.0, 0.0, 1.0],
            x_axis: [1.0, 0.0, 0.0],
            y_axis: [0.0, 1.0, 0.0],
        },
    }];
    let e = calib::calibrate(&views, &b, &sensor, &world, &RefineOptions::default());
    assert!(
        matches!(
            e,
            Err(calib::CalibError::AmbiguousWorldBoard { cols: 9, rows: 7 })
        ),
        "{e:?}"
    );
    // Without world views the same views calibrate.
    assert!(calib::calibrate(&views, &b, &sensor, &[], &RefineOptions::default()).is_ok());
}
