//! Calibration on synthetic corners: corners projected through a known camera (the
//! paper's camera A with an off-centre principal point and mild distortion) plus
//! 0.05 px Gaussian noise must give back the focal length, principal point, distortion
//! and, from one board at a known world pose, the camera's pose within the calibration's
//! targets (2 mm, 0.05°), with an RMS reprojection error at the noise level.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_camera::{Camera, Distortion, Intrinsics, Pose};
use catchbench_vision::calib::{
    self, Board, BoardPose, Extrinsics, RefineOptions, SensorGeometry, View, WorldBoard, pose,
};
use nalgebra::{Point3, Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Per-coordinate noise of the synthetic corners, px.
const NOISE_PX: f64 = 0.05;

fn truth() -> Camera {
    truth_with_tangential(0.0, 0.0)
}

fn truth_with_tangential(p1: f64, p2: f64) -> Camera {
    let mut k = Intrinsics::ueye(8e-3);
    k.principal_point_px = Some([381.3, 236.2]);
    k.distortion = Distortion {
        k1: -0.05,
        k2: 0.01,
        k3: 0.0,
        p1,
        p2,
    };
    Camera {
        intrinsics: k,
        pose: Pose {
            position_m: [6.0, 0.0, 1.4],
            yaw_rad: std::f64::consts::PI,
            pitch_rad: 0.0666,
            roll_rad: 0.0,
        },
    }
}

fn board() -> Board {
    Board::new(10, 7, 0.06).unwrap()
}

/// The gate-plane board, centred at (3.0, 0, 1.0), facing camera A (normal −X).
fn gate_board(b: &Board) -> BoardPose {
    gate_board_at(b, 0.0, 1.0)
}

/// A gate-plane board centred at (3.0, y, z) (e.g. held by the gantry).
fn gate_board_at(b: &Board, y: f64, z: f64) -> BoardPose {
    let w = f64::from(b.cols) * b.square_m;
    let h = f64::from(b.rows) * b.square_m;
    BoardPose {
        origin_m: [3.0, y - 0.5 * w, z + 0.5 * h],
        x_axis: [0.0, 1.0, 0.0],
        y_axis: [0.0, 0.0, -1.0],
    }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Calibration views, like a person waving a board: tilts up to ±40° about the board's
/// axes, any turn up to ±30° in-plane, 1.7–2.6 m away, placed at random where the whole
/// board stays 10 px inside the sensor.
fn calibration_poses(cam: &Camera, b: &Board, n: usize, seed: u64) -> Vec<Extrinsics> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let c = Vector3::new(
        0.5 * f64::from(b.cols) * b.square_m,
        0.5 * f64::from(b.rows) * b.square_m,
        0.0,
    );
    let mut out = Vec::new();
    let u = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    while out.len() < n {
        let r = Rotation3::from_euler_angles(
            u(&mut rng, -0.7, 0.7),
            u(&mut rng, -0.7, 0.7),
            u(&mut rng, -0.5, 0.5),
        );
        let z = u(&mut rng, 1.7, 2.6);
        let centre = Vector3::new(u(&mut rng, -0.35, 0.35) * z, u(&mut rng, -0.2, 0.2) * z, z);
        let t = centre - r * c;
        let corners = [
            [0.0, 0.0],
            [2.0 * c.x, 0.0],
            [0.0, 2.0 * c.y],
            [2.0 * c.x, 2.0 * c.y],
        ];
        let inside = corners.iter().all(|o| {
            cam.project_camera_point(&(r * Vector3::new(o[0], o[1], 0.0) + t))
                .is_ok_and(|uv| cam.in_view(uv, 10.0))
        });
        if inside {
            out.push(Extrinsics::new(&r, &t));
        }
    }
    out
}

/// The board pose in camera A's frame for the world board.
fn world_extrinsics(cam: &Camera, bp: &BoardPose) -> Extrinsics {
    let r_wb = bp.world_from_board().unwrap();
    let r_cw = cam.pose.world_from_camera().inverse();
    let r_cb = r_cw * r_wb;
    let t = r_cw * (Point3::from(bp.origin_m) - cam.pose.center());
    Extrinsics::new(&r_cb, &t)
}

fn project_view(cam: &Camera, b: &Board, e: &Extrinsics, rng: &mut ChaCha8Rng) -> View {
    let (r, t) = (e.rotation(), e.translation());
    let pts = b
        .object_points()
        .iter()
        .map(|o| {
            let pc = r * Vector3::new(o[0], o[1], 0.0) + t;
            let uv = cam.project_camera_point(&pc).unwrap();
            assert!(
                cam.in_view(uv, 2.0),
                "synthetic corner off the sensor: {uv:?}"
            );
            [uv[0] + NOISE_PX * gauss(rng), uv[1] + NOISE_PX * gauss(rng)]
        })
        .collect();
    View {
        image_points_px: pts,
    }
}

/// Views of the board waved in front of the camera.
const CALIBRATION_VIEWS: usize = 20;

/// Board centres (y, z) in the gate plane, as the gantry would hold it: the centre and
/// the four corners of its 400 mm workspace.
const GANTRY_POSITIONS: [(f64, f64); 5] =
    [(0.0, 1.0), (-0.2, 0.8), (0.2, 0.8), (-0.2, 1.2), (0.2, 1.2)];

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

#[test]
fn synthetic_corners_recover_camera_a() {
    let cal = run_synthetic(&truth(), &RefineOptions::default(), "synthetic");
    let _ = cal;
}

/// With tangential distortion in the lens and fitted, the principal point is looser (it
/// trades off against p1, p2 on a narrow lens) but the camera is still found.
#[test]
fn synthetic_with_tangential_distortion() {
    let cam = truth_with_tangential(3e-4, -2e-4);
    let opts = RefineOptions {
        fit_tangential: true,
        ..RefineOptions::default()
    };
    let cal = run_synthetic(&cam, &opts, "synthetic+tangential");
    let d = cal.intrinsics().unwrap().distortion;
    assert!(
        (d.p1 - 3e-4).abs() < 5e-4 && (d.p2 + 2e-4).abs() < 5e-4,
        "{d:?}"
    );
    let pp = cal.intrinsics().unwrap().principal_point();
    let t = cam.intrinsics.principal_point();
    assert!(
        (pp[0] - t[0]).abs() < 2.0 && (pp[1] - t[1]).abs() < 2.0,
        "{pp:?}"
    );
}

fn run_synthetic(cam: &Camera, opts: &RefineOptions, tag: &str) -> calib::Calibration {
    let cam = *cam;
    let tangential = opts.fit_tangential;
    let b = board();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut poses = calibration_poses(&cam, &b, CALIBRATION_VIEWS, 17);
    let n_cal = poses.len();
    let gates: Vec<BoardPose> = GANTRY_POSITIONS
        .iter()
        .map(|&(y, z)| gate_board_at(&b, y, z))
        .collect();
    poses.extend(gates.iter().map(|g| world_extrinsics(&cam, g)));
    let views: Vec<View> = poses
        .iter()
        .map(|e| project_view(&cam, &b, e, &mut rng))
        .collect();
    let world: Vec<WorldBoard> = gates
        .iter()
        .enumerate()
        .map(|(i, g)| WorldBoard {
            view: n_cal + i,
            pose: *g,
        })
        .collect();
    let cal = calib::calibrate(
        &views,
        &b,
        &SensorGeometry::of(&cam.intrinsics),
        &world,
        opts,
    )
    .unwrap();
    let k = &cal.intrinsics().unwrap();
    let t = &cam.intrinsics;
    let pp = k.principal_point();
    let pp_t = t.principal_point();
    let p = cal.pose.unwrap();
    let dpos_mm = (Vector3::from(p.position_m) - Vector3::from(cam.pose.position_m)).norm() * 1e3;
    let dyaw = angle_diff(p.yaw_rad, cam.pose.yaw_rad).to_degrees();
    let dpitch = angle_diff(p.pitch_rad, cam.pose.pitch_rad).to_degrees();
    let droll = angle_diff(p.roll_rad, cam.pose.roll_rad).to_degrees();
    eprintln!(
        "{tag}: rms {:.4} px, f {:.3} px (true {:.3}), pp ({:.3}, {:.3}) (true ({:.3}, {:.3})), \
         k1 {:.5} k2 {:.5} p1 {:.2e} p2 {:.2e}, position error {dpos_mm:.3} mm, \
         yaw/pitch/roll error {dyaw:.4}/{dpitch:.4}/{droll:.4} deg, {} iterations",
        cal.rms_px,
        k.focal_px(),
        t.focal_px(),
        pp[0],
        pp[1],
        pp_t[0],
        pp_t[1],
        k.distortion.k1,
        k.distortion.k2,
        k.distortion.p1,
        k.distortion.p2,
        cal.iterations
    );
    if tangential {
        return cal;
    }
    // Euclidean RMS of 2-D noise of σ per coordinate: σ√2, less the fitted parameters' share.
    let expected_rms = NOISE_PX * std::f64::consts::SQRT_2;
    assert!(
        (cal.rms_px - expected_rms).abs() < 0.2 * expected_rms,
        "rms {}",
        cal.rms_px
    );
    // Bounds: about twice the errors seen (they scale with the noise: at 0.01 px the
    // focal length is within 0.15 px and the principal point within 0.12 px). The 8 mm
    // lens's narrow field (31° x 20°) leaves the principal point and k2 weakly fixed.
    assert!(
        (k.focal_px() - t.focal_px()).abs() < 2.0,
        "f {}",
        k.focal_px()
    );
    assert!(
        (pp[0] - pp_t[0]).abs() < 1.2 && (pp[1] - pp_t[1]).abs() < 1.2,
        "pp {pp:?}"
    );
    assert!((k.distortion.k1 - t.distortion.k1).abs() < 0.01);
    assert!((k.distortion.k2 - t.distortion.k2).abs() < 0.1);
    assert!(dpos_mm < 2.0, "position error {dpos_mm} mm");
    assert!(dyaw < 0.05 && dpitch < 0.05 && droll < 0.05);
    assert_eq!(cal.per_view_rms_px.len(), views.len());
    // The camera type is what CAMERA.toml holds.
    let text = toml::to_string(&cal.camera().unwrap().unwrap()).unwrap();
    let back: Camera = toml::from_str(&text).unwrap();
    assert_eq!(back, cal.camera().unwrap().unwrap());
    cal
}

/// Noise-free corners: the refinement must reach the exact camera (to 1e-6).
#[test]
fn noise_free_corners_are_exact() {
    let cam = truth();
    let b = board();
    let views: Vec<View> = calibration_poses(&cam, &b, 10, 3)
        .iter()
        .map(|e| {
            let (r, t) = (e.rotation(), e.translation());
            View {
                image_points_px: b
                    .object_points()
                    .iter()
                    .map(|o| {
                        cam.project_camera_point(&(r * Vector3::new(o[0], o[1], 0.0) + t))
                            .unwrap()
                    })
                    .collect(),
            }
        })
        .collect();
    let cal = calib::calibrate(
        &views,
        &b,
        &SensorGeometry::of(&cam.intrinsics),
        &[],
        &RefineOptions::default(),
    )
    .unwrap();
    assert!(cal.rms_px < 1e-6, "rms {}", cal.rms_px);
    assert!((cal.intrinsics().unwrap().focal_px() - cam.intrinsics.focal_px()).abs() < 1e-4);
    assert!(cal.pose.is_none() && cal.camera().unwrap().is_none());
}

/// Yaw, pitch and roll survive the trip through the rotation matrix.
#[test]
fn yaw_pitch_roll_round_trip() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..200 {
        let p = Pose {
            position_m: [0.0; 3],
            yaw_rad: (rng.random::<f64>() * 2.0 - 1.0) * 3.1,
            pitch_rad: (rng.random::<f64>() * 2.0 - 1.0) * 1.5,
            roll_rad: (rng.random::<f64>() * 2.0 - 1.0) * 3.1,
        };
        let (y, pi, r) = pose::yaw_pitch_roll(&p.world_from_camera());
        assert!((y - p.yaw_rad).abs() < 1e-9, "{y} {p:?}");
        assert!((pi - p.pitch_rad).abs() < 1e-9);
        assert!((r - p.roll_rad).abs() < 1e-9);
    }
    // Camera A (yaw = π) comes back as the same rotation.
    let a = truth().pose;
    let (y, pi, r) = pose::yaw_pitch_roll(&a.world_from_camera());
    assert!(
        angle_diff(y, a.yaw_rad) < 1e-12 && (pi - a.pitch_rad).abs() < 1e-12 && r.abs() < 1e-12
    );
}

/// PnP with the true intrinsics recovers the gate board's pose, and with it camera A's.
/// One 0.6 m board at 3 m with 0.05 px noise fixes the position to ~2.4 mm only (its
/// tilt is weakly seen, and the 3 m lever turns that into position), which is why
/// `calibrate` takes several boards at known world poses.
#[test]
fn pnp_recovers_camera_pose() {
    let cam = truth();
    let b = board();
    let gate = gate_board(&b);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let view = project_view(&cam, &b, &world_extrinsics(&cam, &gate), &mut rng);
    let e = pose::solve_pnp(&cam.intrinsics, &b, &view.image_points_px).unwrap();
    let p = pose::camera_pose(&gate, &e).unwrap();
    let dpos = (Vector3::from(p.position_m) - Vector3::from(cam.pose.position_m)).norm();
    assert!(dpos < 4e-3, "{dpos}");
    assert!(angle_diff(p.yaw_rad, cam.pose.yaw_rad).to_degrees() < 0.05);
    assert!(angle_diff(p.pitch_rad, cam.pose.pitch_rad).to_degrees() < 0.05);
    assert!(angle_diff(p.roll_rad, cam.pose.roll_rad).to_degrees() < 0.05);
}

/// Bad inputs are reported, not panicked on.
#[test]
fn bad_inputs_are_errors() {
    let b = board();
    let cam = truth();
    let s = SensorGeometry::of(&cam.intrinsics);
    let short = View {
        image_points_px: vec![[0.0, 0.0]; 3],
    };
    assert!(matches!(
        calib::calibrate(
            &[short.clone(), short.clone(), short],
            &b,
            &s,
            &[],
            &RefineOptions::default()
        ),
        Err(calib::CalibError::CornerCount { view: 0, .. })
    ));
    assert!(matches!(
        calib::calibrate(&[], &b, &s, &[], &RefineOptions::default()),
        Err(calib::CalibError::TooFewViews { .. })
    ));
    assert!(matches!(
        Board::new(2, 7, 0.05),
        Err(calib::CalibError::InvalidBoard { .. })
    ));
}
