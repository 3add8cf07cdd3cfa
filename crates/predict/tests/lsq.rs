//! The least-squares estimator on throws generated with full 3-D drag (F = -k |v| v plus
//! gravity): noise-free it recovers the crossing to 0.1 mm and 1e-5 s; under 0.2 px pixel
//! noise (and the prior's 0.05 m/s on the barrier speed) it beats the paper's estimator, whose model decouples the drag and which uses
//! only the last two detections; its sigmas match the Monte Carlo spread.

mod common;

use catchbench_predict::{
    Estimator, Geometry, LsqEstimator, LsqParams, Measurements, PaperEstimator, PaperParams,
    PixelObservation, PredictError,
};
use common::*;

/// 0.1 mm: the brief's bound for a noise-free prediction from the estimator's own model.
const EXACT_M: f64 = 1e-4;

/// The drag-only fit (the barrier speed read as v_x(0), as these throws are made).
fn lsq() -> LsqEstimator {
    LsqEstimator::new(LsqParams {
        geometry: Geometry {
            launch_point_m: W,
            gripper_plane_x_m: X_G,
            ..LsqParams::drag_only().geometry
        },
        ..LsqParams::drag_only()
    })
}

fn observations() -> Vec<PixelObservation> {
    let ts = frame_times();
    observe(&camera(), &ts, &drag3d_truth(&model(), &ts))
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
fn noise_free_3d_drag_is_exact() {
    let obs = observations();
    let (y, z, t_g) = drag3d_truth_crossing(&model());
    let est = lsq();
    assert_eq!(est.name(), "lsq");
    let p = est.predict(&camera(), &measurements(&obs)).unwrap();
    assert!((p.y_m - y).abs() < EXACT_M, "y {} vs {y}", p.y_m);
    assert!((p.z_m - z).abs() < EXACT_M, "z {} vs {z}", p.z_m);
    assert!((p.t_g_s - t_g).abs() < 1e-5);
    assert!((p.y_m - y).abs() < 1e-6 && (p.z_m - z).abs() < 1e-6);
    assert!(p.sigma_y_m > 0.0 && p.sigma_z_m > 0.0);
    assert_eq!(p.positions.len(), obs.len());
}

#[test]
fn beats_the_paper_under_pixel_noise() {
    const SIGMA_PX: f64 = 0.2;
    const TRIALS: usize = 200;
    let cam = camera();
    let obs = observations();
    let (y, z, _) = drag3d_truth_crossing(&model());
    let paper = PaperEstimator::new(PaperParams {
        geometry: Geometry {
            launch_point_m: W,
            gripper_plane_x_m: X_G,
            ..Geometry::default()
        },
        ..PaperParams::default()
    });
    let est = lsq();
    let mut noise = Noise::new(2024);
    let (mut py, mut pz, mut ly, mut lz) = (vec![], vec![], vec![], vec![]);
    let mut sig = (0.0, 0.0);
    for _ in 0..TRIALS {
        let noisy = noise.perturb(&obs, SIGMA_PX);
        // The barrier speed scatters as the prior says (both estimators get it).
        let mut m = measurements(&noisy);
        m.v0_m_s = Some(V0 + est.params.geometry.v0_sigma_m_s * noise.normal());
        let a = paper.predict(&cam, &m).unwrap();
        let b = est.predict(&cam, &m).unwrap();
        py.push(a.y_m - y);
        pz.push(a.z_m - z);
        ly.push(b.y_m - y);
        lz.push(b.z_m - z);
        sig = (b.sigma_y_m, b.sigma_z_m);
    }
    eprintln!(
        "rms paper y {:.2e} z {:.2e} | lsq y {:.2e} z {:.2e} | lsq sigma {:.2e} {:.2e} sd {:.2e} {:.2e}",
        rms(&py),
        rms(&pz),
        rms(&ly),
        rms(&lz),
        sig.0,
        sig.1,
        sd(&ly),
        sd(&lz)
    );
    assert!(rms(&ly) < rms(&py));
    assert!(rms(&lz) < rms(&pz));
    // The covariance-based sigmas describe the spread (200 trials: ~5 % sampling error).
    assert!((sd(&ly) / sig.0 - 1.0).abs() < 0.25);
    assert!((sd(&lz) / sig.1 - 1.0).abs() < 0.25);
}

#[test]
fn errors() {
    let obs = observations();
    let est = lsq();
    let mut m = measurements(&obs);
    m.v0_m_s = None;
    assert_eq!(
        est.predict(&camera(), &m).unwrap_err(),
        PredictError::NoSpeed
    );
    m.v0_m_s = Some(-1.0);
    assert!(matches!(
        est.predict(&camera(), &m),
        Err(PredictError::InvalidSpeed { .. })
    ));
    for k in 0..2 {
        assert_eq!(
            est.predict(&camera(), &measurements(&obs[..k]))
                .unwrap_err(),
            PredictError::TooFewDetections {
                required: 2,
                actual: k
            }
        );
    }
    let mut o = obs.clone();
    o[3].v_px = f64::NAN;
    assert!(matches!(
        est.predict(&camera(), &measurements(&o)),
        Err(PredictError::NonFinite { .. })
    ));
    let mut cam = camera();
    cam.pose.position_m[0] = 1.0;
    assert!(est.predict(&cam, &measurements(&obs)).is_err());
}
