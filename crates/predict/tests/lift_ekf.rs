//! The lift-aware least squares and the EKF against the world's force law (drag, Magnus
//! lift of a ball with 33 rad/s topspin, gravity; an independent integrator in
//! `common/world.rs`). Noise-free, both must recover the gripper-plane crossing: the
//! lift drops the ball ~15 mm at the gate, which a constant vertical acceleration (LSQ)
//! or bias state (EKF) absorbs, to 0.5 mm (LSQ) and 2 mm (EKF). Under 0.2 px pixel noise
//! the fit must be within 12.5 mm on both axes in at least 95 % of 200 throws.

mod common;

use catchbench_camera::Camera;
use catchbench_predict::{
    EkfEstimator, EkfParams, Estimator, FlightModel, Geometry, LsqEstimator, LsqParams,
    Measurements, PaperEstimator, PaperParams, PixelObservation, PredictError,
};
use common::world::{Flight, RADIUS, World};
use common::*;

/// The arm's rate, the spin at release (brief: ~33 rad/s), rad/s.
const SPIN_RAD_S: f64 = 33.0;
/// The brief's noise-free bounds, m.
const LSQ_EXACT_M: f64 = 5e-4;
const EKF_EXACT_M: f64 = 2e-3;
/// The paper's tolerance (Section V: 12.5 mm), m.
const TOL_M: f64 = 12.5e-3;
/// Barrier speed noise, m/s (a 50 us timer jitter over 0.1 m at 10 m/s).
const V0_SD_M_S: f64 = 0.05;
/// Barrier layout (brief: first beam 0.2 m after release, 0.1 m apart), m.
const BARRIER_FIRST_M: f64 = 0.2;
const BARRIER_SPACING_M: f64 = 0.1;

fn direction() -> [f64; 3] {
    let v = drag3d_velocity();
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// The predictor's model: the paper's rho 1.294 (mismatched on purpose) or the world's.
fn predictor_model(world_rho: bool) -> FlightModel {
    let mut m = FlightModel::paper_tennis_ball();
    if world_rho {
        m.air_density_kg_m3 = common::world::WORLD_RHO;
    }
    m
}

/// The test's set-up with the predictor's `model`.
fn geometry(model: FlightModel) -> Geometry {
    Geometry {
        model,
        launch_point_m: W,
        gripper_plane_x_m: X_G,
        ..Geometry::default()
    }
}

fn lsq(model: FlightModel) -> LsqEstimator {
    LsqEstimator::new(LsqParams {
        geometry: geometry(model),
        ..LsqParams::default()
    })
}

fn lsq_drag_only(model: FlightModel) -> LsqEstimator {
    LsqEstimator::new(LsqParams {
        geometry: Geometry {
            model,
            launch_point_m: W,
            gripper_plane_x_m: X_G,
            ..LsqParams::drag_only().geometry
        },
        ..LsqParams::drag_only()
    })
}

fn ekf(model: FlightModel) -> EkfEstimator {
    EkfEstimator::new(EkfParams {
        geometry: geometry(model),
        ..EkfParams::default()
    })
}

fn paper(model: FlightModel) -> PaperEstimator {
    PaperEstimator::new(PaperParams {
        geometry: geometry(model),
        ..PaperParams::default()
    })
}

/// One throw: observations, the barrier speed, the true crossing (y, z, t_g).
struct Throw {
    obs: Vec<PixelObservation>,
    v0: f64,
    truth: (f64, f64, f64),
}

fn throw(world: &World, cam: &Camera, noise: &mut Noise) -> Throw {
    let flight = Flight::simulate(world, W, drag3d_velocity(), noise);
    let ts = frame_times();
    let ps: Vec<[f64; 3]> = ts.iter().map(|t| flight.position(t - T_LAUNCH)).collect();
    let obs = observe(cam, &ts, &ps);
    let v0 = flight.barrier_speed(W[0] + BARRIER_FIRST_M - RADIUS, BARRIER_SPACING_M);
    let (y, z, dt) = flight.crossing(X_G);
    Throw {
        obs,
        v0,
        truth: (y, z, T_LAUNCH + dt),
    }
}

fn measurements<'a>(obs: &'a [PixelObservation], v0: f64) -> Measurements<'a> {
    Measurements {
        t_launch_s: T_LAUNCH,
        v0_m_s: Some(v0),
        detections: obs,
        barrier_times_s: None,
    }
}

#[test]
fn noise_free_magnus_is_recovered() {
    let cam = camera();
    let mut noise = Noise::new(1);
    let world = World::ideal(SPIN_RAD_S, direction());
    let t = throw(&world, &cam, &mut noise);
    let no_spin = throw(&World::ideal(0.0, direction()), &cam, &mut noise);
    let drop = t.truth.1 - no_spin.truth.1;
    eprintln!("Magnus drop at the gate: {:.2} mm", drop * 1e3);
    assert!(drop < -5e-3, "topspin must drop the ball: {drop}");
    let m = measurements(&t.obs, t.v0);
    for world_rho in [true, false] {
        let model = predictor_model(world_rho);
        let rows: [(&str, Box<dyn Estimator>); 4] = [
            ("paper", Box::new(paper(model))),
            ("lsq-drag", Box::new(lsq_drag_only(model))),
            ("lsq", Box::new(lsq(model))),
            ("ekf", Box::new(ekf(model))),
        ];
        for (name, est) in &rows {
            let p = est.predict(&cam, &m).unwrap();
            eprintln!(
                "rho {}: {name:9} dy {:+.3} mm dz {:+.3} mm dt {:+.3} ms (sigma {:.2} {:.2} mm)",
                model.air_density_kg_m3,
                (p.y_m - t.truth.0) * 1e3,
                (p.z_m - t.truth.1) * 1e3,
                (p.t_g_s - t.truth.2) * 1e3,
                p.sigma_y_m * 1e3,
                p.sigma_z_m * 1e3
            );
        }
        // The world's force law with the predictor's own air: the fits must be exact.
        if world_rho {
            let p = lsq(model).predict(&cam, &m).unwrap();
            assert!((p.y_m - t.truth.0).abs() < LSQ_EXACT_M, "lsq y");
            assert!((p.z_m - t.truth.1).abs() < LSQ_EXACT_M, "lsq z");
            let e = ekf(model).predict(&cam, &m).unwrap();
            assert!((e.y_m - t.truth.0).abs() < EKF_EXACT_M, "ekf y");
            assert!((e.z_m - t.truth.1).abs() < EKF_EXACT_M, "ekf z");
            assert_eq!(e.positions.len(), t.obs.len());
            assert!(e.sigma_y_m > 0.0 && e.sigma_z_m > 0.0);
        }
    }
    let fit = lsq(predictor_model(true)).fit(&cam, &m).unwrap();
    eprintln!(
        "fit: v {:?}, a_lift {:.3} m/s^2, drag {:+.4}, iterations {}",
        fit.velocity_m_s, fit.lift_m_s2, fit.drag_rel, fit.iterations
    );
    assert!(fit.lift_m_s2 < 0.0);
}

/// Per-estimator errors over a Monte Carlo.
#[derive(Default)]
struct Tally {
    dy: Vec<f64>,
    dz: Vec<f64>,
    within: usize,
    sigma_y: f64,
    sigma_z: f64,
}

impl Tally {
    fn push(&mut self, p: &catchbench_predict::Prediction, truth: (f64, f64, f64)) {
        let (dy, dz) = (p.y_m - truth.0, p.z_m - truth.1);
        self.dy.push(dy);
        self.dz.push(dz);
        self.within += usize::from(dy.abs() <= TOL_M && dz.abs() <= TOL_M);
        self.sigma_y += p.sigma_y_m;
        self.sigma_z += p.sigma_z_m;
    }

    fn share(&self) -> f64 {
        self.within as f64 / self.dy.len() as f64
    }
}

/// Runs `trials` throws of `world` (c_w scattered 0.55 +- 0.024 per throw as in the
/// world), 0.2 px pixel noise and the barrier noise; returns paper, lsq, ekf (the side
/// acceleration as states) and ekf (white turbulence) tallies.
fn monte_carlo(turbulence: bool, trials: usize, seed: u64) -> [Tally; 4] {
    const SIGMA_PX: f64 = 0.2;
    let cam = camera();
    let model = predictor_model(false);
    let white = EkfEstimator::new(EkfParams {
        turbulence_states: false,
        ..ekf(model).params
    });
    let ests: [Box<dyn Estimator>; 4] = [
        Box::new(paper(model)),
        Box::new(lsq(model)),
        Box::new(ekf(model)),
        Box::new(white),
    ];
    let mut tallies: [Tally; 4] = Default::default();
    let mut noise = Noise::new(seed);
    for _ in 0..trials {
        let mut world = World::ideal(SPIN_RAD_S, direction());
        world.c_w = 0.55 + 0.024 * noise.normal();
        world.turbulence = turbulence;
        let t = throw(&world, &cam, &mut noise);
        let noisy = noise.perturb(&t.obs, SIGMA_PX);
        let v0 = t.v0 + V0_SD_M_S * noise.normal();
        let m = measurements(&noisy, v0);
        for (est, tally) in ests.iter().zip(&mut tallies) {
            match est.predict(&cam, &m) {
                Ok(p) => tally.push(&p, t.truth),
                Err(e) => panic!("{} failed: {e}", est.name()),
            }
        }
    }
    let names = ["paper", "lsq", "ekf", "ekf-w"];
    eprintln!(
        "{trials} throws, 0.2 px, turbulence {turbulence}: estimator | rms y mm | rms z mm | mean y mm | mean z mm | mean sigma y, z mm | within 12.5 mm both"
    );
    for (name, t) in names.iter().zip(&tallies) {
        let n = t.dy.len() as f64;
        eprintln!(
            "  {name:5} | {:6.2} | {:6.2} | {:+6.2} | {:+6.2} | {:5.2} {:5.2} | {:5.1} %",
            rms(&t.dy) * 1e3,
            rms(&t.dz) * 1e3,
            t.dy.iter().sum::<f64>() / n * 1e3,
            t.dz.iter().sum::<f64>() / n * 1e3,
            t.sigma_y / n * 1e3,
            t.sigma_z / n * 1e3,
            100.0 * t.share()
        );
    }
    tallies
}

#[test]
fn pixel_noise_monte_carlo() {
    let [paper, lsq, ekf, _] = monte_carlo(false, 200, 2025);
    assert!(lsq.share() >= 0.95, "lsq within 12.5 mm: {}", lsq.share());
    assert!(
        rms(&lsq.dz) < rms(&paper.dz),
        "lsq must beat the paper in z"
    );
    assert!(ekf.share() >= 0.9, "ekf within 12.5 mm: {}", ekf.share());
    // The LSQ's covariance sigmas describe its spread when the model is right up to the
    // fitted parameters (200 trials: ~5 % sampling error; the rho mismatch adds a bias).
    let n = lsq.dy.len() as f64;
    assert!((sd(&lsq.dy) / (lsq.sigma_y / n) - 1.0).abs() < 0.25);
    assert!((sd(&lsq.dz) / (lsq.sigma_z / n) - 1.0).abs() < 0.25);
    // The EKF's sigmas include the turbulence process noise: conservative here.
    assert!(sd(&ekf.dy) <= ekf.sigma_y / n && sd(&ekf.dz) <= ekf.sigma_z / n);
}

#[test]
fn turbulence_as_filter_states_gives_honest_sigmas() {
    // The world's side force is an OU process (tau 0.1 s). Carried as filter states
    // (Singer), the EKF's reported sigmas must describe its actual spread under
    // turbulence (200 throws: ~5 % sampling error; bound 20 %), where white acceleration
    // noise of the same power overstates it by half (measured 1.49 and 1.67), and it
    // must predict no worse (measured rms y 5.54 vs 5.72 mm, z 6.90 vs 6.72 mm). The
    // turbulence after the deadline is error no estimator can remove.
    let [_, lsq, singer, white] = monte_carlo(true, 200, 7);
    assert!(lsq.dy.iter().chain(&lsq.dz).all(|x| x.is_finite()));
    let n = singer.dy.len() as f64;
    let ratio = |t: &Tally| (t.sigma_y / n / rms(&t.dy), t.sigma_z / n / rms(&t.dz));
    let (sy, sz) = ratio(&singer);
    let (wy, wz) = ratio(&white);
    assert!(
        (sy - 1.0).abs() < 0.2 && (sz - 1.0).abs() < 0.2,
        "singer sigma / rms: {sy}, {sz}"
    );
    assert!(wy > 1.3 && wz > 1.3, "white sigma / rms: {wy}, {wz}");
    let (rs, rw) = (
        rms(&singer.dy).hypot(rms(&singer.dz)),
        rms(&white.dy).hypot(rms(&white.dz)),
    );
    assert!(rs <= 1.02 * rw, "singer {rs} m vs white {rw} m");
}

/// A device releases with a timing scatter (device A: ~1 ms from its spring-energy
/// scatter) that the known nominal launch time does not carry; the first light barrier
/// sees the actual release. Noise-free, with the world's air: a release 1.5 ms late
/// costs the fits with the nominal time several millimetres (the ball is ~15 mm behind
/// where they think, so it crosses later and lower); anchored on the barrier reading,
/// `lsq` and `ekf` stay within their exact-recovery bounds.
#[test]
fn a_late_release_is_found_by_the_first_barrier() {
    const LATE_S: f64 = 1.5e-3;
    let cam = camera();
    let mut noise = Noise::new(3);
    let world = World::ideal(SPIN_RAD_S, direction());
    let flight = Flight::simulate(&world, W, drag3d_velocity(), &mut noise);
    let t_true = T_LAUNCH + LATE_S;
    let ts = frame_times();
    let ps: Vec<[f64; 3]> = ts.iter().map(|t| flight.position(t - t_true)).collect();
    let obs = observe(&cam, &ts, &ps);
    let x1 = W[0] + BARRIER_FIRST_M - RADIUS;
    let v0 = flight.barrier_speed(x1, BARRIER_SPACING_M);
    let (y, z, _) = flight.crossing(X_G);
    let barriers = [
        t_true + flight.time_at_x(x1),
        t_true + flight.time_at_x(x1 + BARRIER_SPACING_M),
    ];
    let nominal = measurements(&obs, v0);
    let anchored = Measurements {
        barrier_times_s: Some(barriers),
        ..nominal
    };
    // The anchor itself: the 1-D drag flight back from the first break (the 3-D
    // flight's v_x differs a little from it), within 20 us of the true release.
    let model = predictor_model(true);
    let vx = flight.barrier_speed(W[0] + 1e-4, 1e-4);
    let t_a = anchored
        .anchored_on_barrier(model.k_over_m(), vx, BARRIER_FIRST_M - RADIUS)
        .t_launch_s;
    assert!((t_a - t_true).abs() < 2e-5, "anchor {t_a} vs {t_true}");
    let err = |p: &catchbench_predict::Prediction| (p.y_m - y).abs().max((p.z_m - z).abs());
    let l = lsq(model);
    let e = ekf(model);
    let (l_nominal, l_anchor) = (
        err(&l.predict(&cam, &nominal).unwrap()),
        err(&l.predict(&cam, &anchored).unwrap()),
    );
    let (e_nominal, e_anchor) = (
        err(&e.predict(&cam, &nominal).unwrap()),
        err(&e.predict(&cam, &anchored).unwrap()),
    );
    eprintln!(
        "late by {} ms: lsq {:.2} -> {:.2} mm, ekf {:.2} -> {:.2} mm",
        LATE_S * 1e3,
        l_nominal * 1e3,
        l_anchor * 1e3,
        e_nominal * 1e3,
        e_anchor * 1e3
    );
    assert!(l_anchor < LSQ_EXACT_M && e_anchor < EKF_EXACT_M);
    assert!(l_nominal > 3.0 * l_anchor.max(LSQ_EXACT_M));
    assert!(e_nominal > 2.0 * e_anchor.max(EKF_EXACT_M / 2.0));
    // Without barrier readings the anchor is the known launch time.
    assert_eq!(
        nominal
            .anchored_on_barrier(model.k_over_m(), vx, BARRIER_FIRST_M - RADIUS)
            .t_launch_s,
        T_LAUNCH
    );
}

#[test]
fn ekf_edge_cases_are_typed_errors() {
    let cam = camera();
    let mut noise = Noise::new(3);
    let t = throw(&World::ideal(SPIN_RAD_S, direction()), &cam, &mut noise);
    let est = ekf(predictor_model(false));
    assert_eq!(est.name(), "ekf");
    let mut m = measurements(&t.obs, t.v0);
    m.v0_m_s = None;
    assert_eq!(est.predict(&cam, &m).unwrap_err(), PredictError::NoSpeed);
    m.v0_m_s = Some(f64::NAN);
    assert!(matches!(
        est.predict(&cam, &m),
        Err(PredictError::InvalidSpeed { .. })
    ));
    for k in 0..2 {
        assert_eq!(
            est.predict(&cam, &measurements(&t.obs[..k], t.v0))
                .unwrap_err(),
            PredictError::TooFewDetections {
                required: 2,
                actual: k
            }
        );
    }
    let mut o = t.obs.clone();
    o[2].u_px = f64::NAN;
    for e in [&est as &dyn Estimator, &lsq(predictor_model(false))] {
        assert!(matches!(
            e.predict(&cam, &measurements(&o, t.v0)),
            Err(PredictError::NonFinite { .. })
        ));
    }
    let mut bad = est;
    bad.params.pixel_sigma_px = 0.0;
    assert!(matches!(
        bad.predict(&cam, &measurements(&t.obs, t.v0)),
        Err(PredictError::InvalidParameter { .. })
    ));
    // A camera inside the flight: detections behind it, an error, not a NaN.
    let mut inside = cam;
    inside.pose.position_m[0] = 0.05;
    assert!(est.predict(&inside, &measurements(&t.obs, t.v0)).is_err());
    // A throw too slow to reach the gripper plane.
    let r = est.predict(&cam, &measurements(&t.obs, 1e-3));
    assert!(r.is_err() || r.is_ok_and(|p| p.y_m.is_finite() && p.z_m.is_finite()));
    // LSQ: v0 missing and too few detections, with the lift defaults.
    let l = lsq(predictor_model(false));
    assert_eq!(
        l.predict(&cam, &Measurements { v0_m_s: None, ..m })
            .unwrap_err(),
        PredictError::NoSpeed
    );
    assert!(matches!(
        l.predict(&cam, &measurements(&t.obs[..1], t.v0)),
        Err(PredictError::TooFewDetections { .. })
    ));
}

/// Re-planning predicts again at every detection (`predict_again`, with what the last call
/// kept): the EKF's carried filter gives what a fresh filter gives, to the bit; the
/// least-squares fit, started from its last solution, the same crossing to 1 um; and what
/// was kept of one throw is not carried into another.
#[test]
fn predicting_again_as_detections_arrive_is_predicting_afresh() {
    let cam = camera();
    let mut noise = Noise::new(7);
    let world = World::ideal(SPIN_RAD_S, direction());
    let throws: Vec<Throw> = (0..2).map(|_| throw(&world, &cam, &mut noise)).collect();
    let noisy: Vec<Vec<PixelObservation>> =
        throws.iter().map(|t| noise.perturb(&t.obs, 0.2)).collect();
    let model = predictor_model(false);
    let ests: [(Box<dyn Estimator>, f64); 2] =
        [(Box::new(ekf(model)), 0.0), (Box::new(lsq(model)), 1e-6)];
    for (est, tol) in &ests {
        let mut memo = catchbench_predict::Memo::default();
        let mut again = 0;
        // Throw 0 detection by detection, then throw 1 with throw 0's memo.
        for (t, obs) in throws.iter().zip(&noisy) {
            for k in 3..=obs.len() {
                let m = measurements(&obs[..k], t.v0);
                let fresh = est.predict(&cam, &m).unwrap();
                let carried = est.predict_again(&cam, &m, &mut memo).unwrap();
                let (dy, dz) = (carried.y_m - fresh.y_m, carried.z_m - fresh.z_m);
                assert!(
                    dy.abs() <= *tol && dz.abs() <= *tol,
                    "{} at {k} detections: {dy:e}, {dz:e}",
                    est.name()
                );
                if *tol == 0.0 {
                    assert_eq!(carried, fresh, "{} at {k}", est.name());
                }
                again += 1;
            }
        }
        assert!(again > 20);
    }
}
