//! The paper's flight model integrators against closed forms: eq. 3 (x-drag only) has
//! v(t) = v0 / (1 + k v0 t / m) and s(t) = (m / k) ln(1 + k v0 t / m); eq. 13 with k = 0
//! is the drag-free parabola; the default 5 ms step agrees with a 100x finer one, in eq. 3
//! and eq. 13 and in the 3-D flight of the least-squares fit and the EKF.

mod common;

use catchbench_predict::model::DEFAULT_RK4_STEP_S;
use catchbench_predict::{FlightModel, PaperFlight};
use common::{s_closed, t_closed};

fn flight(step: f64) -> PaperFlight {
    PaperFlight::new(FlightModel::paper_tennis_ball(), step)
}

/// RK4 of eq. 3 matches the closed form to 1e-9 m (and 1e-9 m/s) over a 0.5 s flight.
#[test]
fn eq3_matches_closed_form() {
    let f = flight(DEFAULT_RK4_STEP_S);
    let model = f.model;
    let c = model.k_over_m();
    // k = 0.55 * 1.294 * pi * 0.0325^2 / 2 = 1.1805e-3 kg/m.
    assert!((model.k() - 1.1805e-3).abs() < 1e-6, "k = {}", model.k());
    for v0 in [5.0, 10.0, 14.0] {
        for dt in [0.0, 0.0123, 0.1, 0.16, 0.3117, 0.5] {
            let (s, v) = f.distance_at(v0, dt);
            let v_exact = v0 / (1.0 + c * v0 * dt);
            assert!((s - s_closed(&model, v0, dt)).abs() < 1e-9, "s at {dt}");
            assert!((v - v_exact).abs() < 1e-9, "v at {dt}");
        }
    }
}

/// time_to_distance inverts distance_at and matches the closed form to 1e-9 s.
#[test]
fn time_to_distance_inverts_distance_at() {
    let f = flight(DEFAULT_RK4_STEP_S);
    for s in [0.0, 0.001, 0.2, 1.0, 2.9999, 3.0, 4.2] {
        let dt = f.time_to_distance(10.0, s).unwrap();
        assert!((dt - t_closed(&f.model, 10.0, s)).abs() < 1e-9, "t at {s}");
        let (s_back, _) = f.distance_at(10.0, dt);
        assert!((s_back - s).abs() < 1e-9, "{s_back} vs {s}");
    }
    assert_eq!(f.time_to_distance(10.0, -0.1), None);
    assert_eq!(f.time_to_distance(0.0, 1.0), None);
    assert_eq!(f.time_to_distance(f64::NAN, 1.0), None);
    // 1 mm/s never covers 3 m within 10 s.
    assert_eq!(f.time_to_distance(1e-3, 3.0), None);
}

/// Eq. 13 with k = 0 is the parabola z0 + vz0 t - g t^2 / 2 (RK4 is exact on it).
#[test]
fn eq13_without_drag_is_the_parabola() {
    let mut model = FlightModel::paper_tennis_ball();
    model.drag_coefficient = 0.0;
    let f = PaperFlight::new(model, DEFAULT_RK4_STEP_S);
    let g = model.gravity_m_s2;
    for (z0, vz0) in [(1.0, 1.6), (0.5, -2.0), (2.0, 0.0)] {
        for dt in [0.0, 0.01, 0.1234, 0.3, -0.05] {
            let (z, vz) = f.vertical_at(z0, vz0, 0.2, 0.2 + dt);
            assert!((z - (z0 + vz0 * dt - 0.5 * g * dt * dt)).abs() < 1e-12);
            assert!((vz - (vz0 - g * dt)).abs() < 1e-12);
        }
    }
}

/// Drag opposes the motion in eq. 13: a rising ball decelerates faster than g, a falling
/// one accelerates slower than g (r = -1 before the apex, +1 after).
#[test]
fn eq13_drag_opposes_motion() {
    let f = flight(DEFAULT_RK4_STEP_S);
    let g = f.model.gravity_m_s2;
    let h = 1e-3;
    let (_, up) = f.vertical_at(0.0, 3.0, 0.0, h);
    assert!((up - 3.0) / h < -g);
    let (_, down) = f.vertical_at(0.0, -3.0, 0.0, h);
    assert!((down + 3.0) / h > -g);
}

/// The default step agrees with a 100x finer integration to 1e-9 m over a flight.
#[test]
fn default_step_matches_fine_step() {
    let coarse = flight(DEFAULT_RK4_STEP_S);
    let fine = flight(DEFAULT_RK4_STEP_S / 100.0);
    for dt in [0.05, 0.16, 0.31] {
        let (a, _) = coarse.distance_at(10.0, dt);
        let (b, _) = fine.distance_at(10.0, dt);
        assert!((a - b).abs() < 1e-9);
        let (za, _) = coarse.vertical_at(1.0, 1.6, 0.0, dt);
        let (zb, _) = fine.vertical_at(1.0, 1.6, 0.0, dt);
        assert!((za - zb).abs() < 1e-9, "{za} vs {zb}");
    }
}

/// The 3-D flight the least-squares fit and the EKF integrate (drag, gravity and a
/// constant side and lift acceleration): at the default step, its crossings of the
/// barriers' and the gripper's planes agree with a 100x finer step's to 1e-9 m and 1e-9 s.
#[test]
fn flight3d_default_step_matches_fine_step() {
    use catchbench_predict::Flight3d;
    let model = FlightModel::paper_tennis_ball();
    let at = |h: f64| Flight3d {
        k_over_m: model.k_over_m(),
        gravity_m_s2: model.gravity_m_s2,
        extra_accel_m_s2: [0.0, 0.4, 0.6],
        rk4_step_s: h,
    };
    let (coarse, fine) = (at(DEFAULT_RK4_STEP_S), at(DEFAULT_RK4_STEP_S / 100.0));
    for v0 in [[9.0, 0.2, 1.5], [12.0, -0.3, 0.8], [6.0, 0.0, 2.5]] {
        for x_plane in [0.02, 0.1, 1.5, 3.0] {
            let a = coarse.crossing([0.0, 0.0, 1.0], v0, x_plane).unwrap();
            let b = fine.crossing([0.0, 0.0, 1.0], v0, x_plane).unwrap();
            assert!(
                (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9 && (a.2 - b.2).abs() < 1e-9,
                "{v0:?} at x = {x_plane}: {a:?} vs {b:?}"
            );
        }
    }
}
