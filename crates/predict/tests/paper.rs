//! The paper's estimator on synthetic throws generated from its own model (x by eq. 3,
//! y on a straight XY line through W, z by eq. 13), projected through a distorted, tilted
//! camera at 87 fps up to the 160 ms deadline. Noise-free, it must recover the model's
//! crossing to 0.1 mm and 1e-5 s; under pixel noise, its errors must have the spread the
//! linearised model predicts; bad inputs must give typed errors, never a panic or NaN.

mod common;

use catchbench_predict::{
    AngleFit, Estimator, Geometry, Measurements, PaperEstimator, PaperParams, PixelObservation,
    PredictError, VerticalInit,
};
use common::*;

/// 0.1 mm: the brief's bound for a noise-free prediction from the predictor's own model.
const EXACT_M: f64 = 1e-4;
/// 1e-5 s on the crossing time.
const EXACT_S: f64 = 1e-5;

fn estimator() -> PaperEstimator {
    PaperEstimator::new(PaperParams {
        geometry: Geometry {
            launch_point_m: W,
            gripper_plane_x_m: X_G,
            ..Geometry::default()
        },
        ..PaperParams::default()
    })
}

fn observations() -> Vec<PixelObservation> {
    let model = model();
    let ts = frame_times();
    let ps: Vec<[f64; 3]> = ts.iter().map(|&t| paper_truth(&model, t)).collect();
    observe(&camera(), &ts, &ps)
}

fn measurements(obs: &[PixelObservation]) -> Measurements<'_> {
    Measurements {
        t_launch_s: T_LAUNCH,
        v0_m_s: Some(V0),
        detections: obs,
        barrier_times_s: None,
    }
}

#[test]
fn noise_free_recovers_the_model_crossing() {
    let obs = observations();
    assert_eq!(obs.len(), 14, "87 fps from 10 ms to 160 ms");
    let (y, z, t_g) = paper_truth_crossing(&model());
    for fit in [AngleFit::Last, AngleFit::Mean, AngleFit::LeastSquares] {
        let mut est = estimator();
        est.params.angle_fit = fit;
        let p = est.predict(&camera(), &measurements(&obs)).unwrap();
        assert!((p.y_m - y).abs() < EXACT_M, "{fit:?}: y {} vs {y}", p.y_m);
        assert!((p.z_m - z).abs() < EXACT_M, "{fit:?}: z {} vs {z}", p.z_m);
        assert!((p.t_g_s - t_g).abs() < EXACT_S);
        // In fact far better: the residual is RK4 and the O(h^2) drag term of the secant.
        assert!((p.y_m - y).abs() < 1e-7 && (p.z_m - z).abs() < 2e-6);
        assert!(p.sigma_y_m > 0.0 && p.sigma_z_m > 0.0);
        // The positions are the truth too.
        for pos in &p.positions {
            let q = paper_truth(&model(), pos.t_s);
            let dist = pos.p_m.iter().zip(&q).map(|(a, b)| (a - b).abs());
            assert!(dist.fold(0.0, f64::max) < 1e-7);
        }
    }
}

/// The other readings of the gradient are biased by the amounts their docs state:
/// z_mid by about -g h^2 / 8 (0.16 mm at 87 fps), the literal last-point reading by
/// g h / 2 times the remaining time (millimetres).
#[test]
fn vertical_init_readings() {
    let obs = observations();
    let (_, z, t_g) = paper_truth_crossing(&model());
    let h = 1.0 / FPS;
    let mut est = estimator();
    est.params.vertical_init = VerticalInit::MidpointMean;
    let mid = est.predict(&camera(), &measurements(&obs)).unwrap();
    let bias = -9.81 * h * h / 8.0;
    assert!(
        ((mid.z_m - z) - bias).abs() < 0.2 * bias.abs(),
        "{}",
        mid.z_m - z
    );
    est.params.vertical_init = VerticalInit::LastPoint;
    let last = est.predict(&camera(), &measurements(&obs)).unwrap();
    let t2 = obs.last().unwrap().t_s;
    let bias = 9.81 * h / 2.0 * (t_g - t2);
    assert!(
        ((last.z_m - z) - bias).abs() < 0.2 * bias.abs(),
        "{}",
        last.z_m - z
    );
}

/// Pixel noise of 0.2 px (seeded): the spread of the errors matches the linearised model,
/// sigma * |J| with J the numerical Jacobian w.r.t. the last two pixel measurements, to
/// 20 %; and the reported sigmas are that linearised value.
#[test]
fn noise_spread_matches_linearisation() {
    const SIGMA_PX: f64 = 0.2;
    const TRIALS: usize = 1000;
    let cam = camera();
    let obs = observations();
    let mut est = estimator();
    est.params.pixel_sigma_px = SIGMA_PX;
    let nominal = est.predict(&cam, &measurements(&obs)).unwrap();
    // The test's own Jacobian over the last two detections.
    let n = obs.len();
    let step = 1e-3;
    let (mut var_y, mut var_z) = (0.0, 0.0);
    for j in n - 2..n {
        for axis in 0..2 {
            let eval = |delta: f64| {
                let mut o = obs.clone();
                if axis == 0 {
                    o[j].u_px += delta;
                } else {
                    o[j].v_px += delta;
                }
                est.predict(&cam, &measurements(&o)).unwrap()
            };
            let (p, m) = (eval(step), eval(-step));
            var_y += ((p.y_m - m.y_m) / (2.0 * step)).powi(2);
            var_z += ((p.z_m - m.z_m) / (2.0 * step)).powi(2);
        }
    }
    let lin_y = SIGMA_PX * var_y.sqrt();
    let lin_z = SIGMA_PX * var_z.sqrt();
    assert!((nominal.sigma_y_m - lin_y).abs() < 1e-3 * lin_y);
    assert!((nominal.sigma_z_m - lin_z).abs() < 1e-3 * lin_z);
    let mut noise = Noise::new(87);
    let (mut ey, mut ez) = (Vec::new(), Vec::new());
    for _ in 0..TRIALS {
        let noisy = noise.perturb(&obs, SIGMA_PX);
        let p = est.predict(&cam, &measurements(&noisy)).unwrap();
        ey.push(p.y_m - nominal.y_m);
        ez.push(p.z_m - nominal.z_m);
    }
    let (sd_y, sd_z) = (sd(&ey), sd(&ez));
    eprintln!(
        "paper under 0.2 px: sd_y {sd_y:.2e} (lin {lin_y:.2e}), sd_z {sd_z:.2e} (lin {lin_z:.2e})"
    );
    assert!((sd_y / lin_y - 1.0).abs() < 0.2, "{sd_y} vs {lin_y}");
    assert!((sd_z / lin_z - 1.0).abs() < 0.2, "{sd_z} vs {lin_z}");
}

#[test]
fn too_few_detections() {
    let obs = observations();
    for k in 0..2 {
        let err = estimator()
            .predict(&camera(), &measurements(&obs[..k]))
            .unwrap_err();
        assert_eq!(
            err,
            PredictError::TooFewDetections {
                required: 2,
                actual: k
            }
        );
    }
}

#[test]
fn speed_errors() {
    let obs = observations();
    let mut m = measurements(&obs);
    m.v0_m_s = None;
    assert_eq!(
        estimator().predict(&camera(), &m).unwrap_err(),
        PredictError::NoSpeed
    );
    for v0 in [0.0, -3.0, f64::NAN, f64::INFINITY] {
        m.v0_m_s = Some(v0);
        assert!(matches!(
            estimator().predict(&camera(), &m),
            Err(PredictError::InvalidSpeed { .. })
        ));
    }
}

#[test]
fn non_finite_and_unordered_inputs() {
    let obs = observations();
    for field in 0..3 {
        let mut o = obs.clone();
        let d = &mut o[5];
        match field {
            0 => d.u_px = f64::NAN,
            1 => d.v_px = f64::NEG_INFINITY,
            _ => d.t_s = f64::NAN,
        }
        assert!(matches!(
            estimator().predict(&camera(), &measurements(&o)),
            Err(PredictError::NonFinite { .. })
        ));
    }
    let mut o = obs.clone();
    o.swap(3, 4);
    assert!(matches!(
        estimator().predict(&camera(), &measurements(&o)),
        Err(PredictError::UnorderedDetections { index: 4, .. })
    ));
    let mut m = measurements(&obs);
    m.t_launch_s = obs[2].t_s + 1e-3;
    assert!(matches!(
        estimator().predict(&camera(), &m),
        Err(PredictError::DetectionBeforeLaunch { .. })
    ));
}

/// A camera the ball has flown past (its detection plane lies behind the camera) and a
/// camera whose rays are parallel to the planes x = c.
#[test]
fn behind_camera_and_parallel_ray() {
    let obs = observations();
    let mut cam = camera();
    cam.pose.position_m[0] = 1.0;
    assert!(matches!(
        estimator().predict(&cam, &measurements(&obs)),
        Err(PredictError::BehindCamera { .. })
    ));
    let mut side = camera();
    side.intrinsics.distortion = Default::default();
    side.intrinsics.principal_point_px = None;
    side.pose = catchbench_camera::Pose {
        position_m: [1.0, -3.0, 1.0],
        yaw_rad: std::f64::consts::FRAC_PI_2,
        pitch_rad: 0.0,
        roll_rad: 0.0,
    };
    let centre = [
        PixelObservation {
            t_s: T_LAUNCH + 0.05,
            u_px: 375.5,
            v_px: 239.5,
        },
        PixelObservation {
            t_s: T_LAUNCH + 0.06,
            u_px: 375.5,
            v_px: 239.5,
        },
    ];
    assert!(matches!(
        estimator().predict(&side, &measurements(&centre)),
        Err(PredictError::ParallelRay { .. })
    ));
}

#[test]
fn never_reaches_gripper() {
    let obs = observations();
    let mut est = estimator();
    est.params.geometry.gripper_plane_x_m = -1.0;
    assert!(matches!(
        est.predict(&camera(), &measurements(&obs)),
        Err(PredictError::NeverReachesGripper { .. })
    ));
    est.params.geometry.gripper_plane_x_m = f64::NAN;
    assert!(matches!(
        est.predict(&camera(), &measurements(&obs)),
        Err(PredictError::NonFinite { .. })
    ));
}

/// The hint: with detections it is the model's truth at any time; without, it follows the
/// nominal direction (exact here, since the nominal direction is the true launch one).
#[test]
fn expected_position() {
    let obs = observations();
    let est = estimator();
    let cam = camera();
    let dir = [V0, V0 * SLOPE_Y, VZ0];
    for k in [0, 1, 5, 14] {
        let m = measurements(&obs[..k]);
        for dt in [0.02, 0.1, 0.2, 0.3] {
            let t = T_LAUNCH + dt;
            let p = est.expected_position(&cam, &m, t, dir).unwrap();
            let q = paper_truth(&model(), t);
            let dist = p.iter().zip(&q).map(|(a, b)| (a - b).abs());
            assert!(
                dist.fold(0.0, f64::max) < 1e-5,
                "k {k} dt {dt}: {p:?} vs {q:?}"
            );
        }
    }
    let none = measurements(&obs[..0]);
    assert!(matches!(
        est.expected_position(&cam, &none, T_LAUNCH + 0.1, [0.0, 0.0, 1.0]),
        Err(PredictError::InvalidParameter { .. })
    ));
    let mut m = measurements(&obs);
    m.v0_m_s = None;
    assert_eq!(
        est.expected_position(&cam, &m, T_LAUNCH + 0.1, dir),
        Err(PredictError::NoSpeed)
    );
}
