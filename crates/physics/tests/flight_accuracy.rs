//! The rapier flight (`simulate_object_flight`, the one flight integrator) must match an
//! independent high-accuracy integration of the same ODE (gravity plus 3-D quadratic
//! drag, dv/dt = g - k/m |v| v): within 0.1 mm at the gate 3 m away. A drag-free throw
//! must land on the closed-form parabola to 1e-6 mm: with the leapfrog start, symplectic
//! Euler is exact for constant acceleration.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use catchbench_physics::{
    AirEffects, Flight, ObjectFlightParams, ObjectParams, Release, Termination,
    simulate_object_flight,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The tennis ball (56 g, r = 32.5 mm: a sphere, so its frontal area is pi r^2 in any
/// orientation), drag on or off, no lift, no turbulence.
fn params(drag: bool, dt_s: f64) -> ObjectFlightParams {
    ObjectFlightParams {
        gravity_m_s2: 9.81,
        dt_s,
        max_flight_s: 1.0,
        object: ObjectParams::tennis_ball(),
        density_kg_m3: 1.204,
        drag_coefficient: 0.55,
        effects: AirEffects {
            drag,
            magnus: false,
            turbulence: None,
            spin_decay: None,
        },
        release: Release {
            t_s: 0.0,
            position_m: [0.0, 0.0, 1.0],
            velocity_m_s: [9.88, 0.35, 1.52],
            spin_rad_s: [0.0; 3],
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        },
        gate_x_m: 3.0,
        floor_z_m: 0.0,
        after_gate_s: 0.01,
    }
}

fn fly(p: &ObjectFlightParams) -> Flight {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    simulate_object_flight(p, &mut rng).unwrap()
}

/// Classical RK4 of the same ODE at a tiny step, independent of the world's code.
fn reference_gate(p: &ObjectFlightParams, h: f64) -> (f64, [f64; 3]) {
    let r = p.object.radius_m;
    let area = std::f64::consts::PI * r * r;
    let k = if p.effects.drag {
        0.5 * p.density_kg_m3 * p.drag_coefficient * area / p.object.mass_kg
    } else {
        0.0
    };
    let g = p.gravity_m_s2;
    let acc = |v: [f64; 3]| {
        let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [-k * s * v[0], -k * s * v[1], -g - k * s * v[2]]
    };
    let mut x = p.release.position_m;
    let mut v = p.release.velocity_m_s;
    let mut t = p.release.t_s;
    loop {
        let add =
            |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
        let k1v = acc(v);
        let k1x = v;
        let k2v = acc(add(v, k1v, h / 2.0));
        let k2x = add(v, k1v, h / 2.0);
        let k3v = acc(add(v, k2v, h / 2.0));
        let k3x = add(v, k2v, h / 2.0);
        let k4v = acc(add(v, k3v, h));
        let k4x = add(v, k3v, h);
        let mut xn = x;
        let mut vn = v;
        for i in 0..3 {
            xn[i] += h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
            vn[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        if xn[0] >= p.gate_x_m {
            // Linear interpolation within a 1e-6 s step: error ~ a h^2 / 8 ~ 1e-12 m.
            let s = (p.gate_x_m - x[0]) / (xn[0] - x[0]);
            let pos = [
                x[0] + s * (xn[0] - x[0]),
                x[1] + s * (xn[1] - x[1]),
                x[2] + s * (xn[2] - x[2]),
            ];
            return (t + s * h, pos);
        }
        x = xn;
        v = vn;
        t += h;
    }
}

#[test]
fn drag_free_flight_is_the_closed_form_parabola() {
    let p = params(false, 1e-3);
    let flight = fly(&p);
    assert_eq!(flight.termination(), Termination::PassedGate);
    for s in flight.states().iter().step_by(17) {
        let t = s.t_s;
        let [vx, vy, vz] = p.release.velocity_m_s;
        let expect = [vx * t, vy * t, 1.0 + vz * t - 0.5 * 9.81 * t * t];
        for k in 0..3 {
            assert!(
                (s.position_m[k] - expect[k]).abs() < 1e-9,
                "t = {t}: axis {k}: {} vs {}",
                s.position_m[k],
                expect[k]
            );
        }
        assert!((s.velocity_m_s[2] - (vz - 9.81 * t)).abs() < 1e-9);
    }
    let gate = flight.gate().unwrap();
    let t_gate = 3.0 / p.release.velocity_m_s[0];
    assert!((gate.t_s - t_gate).abs() < 1e-9, "{} vs {t_gate}", gate.t_s);
}

#[test]
fn drag_flight_matches_an_independent_rk4_at_the_gate_to_0_1_mm() {
    for dt in [1e-3, 2e-3] {
        let p = params(true, dt);
        let flight = fly(&p);
        let gate = flight.gate().unwrap();
        let (t_ref, pos_ref) = reference_gate(&p, 1e-6);
        let dy = (gate.position_m[1] - pos_ref[1]).abs();
        let dz = (gate.position_m[2] - pos_ref[2]).abs();
        eprintln!(
            "dt = {dt}: gate error dy = {:.2e} m, dz = {:.2e} m, dt_pass = {:.2e} s",
            dy,
            dz,
            gate.t_s - t_ref
        );
        assert!(dy < 1e-4 && dz < 1e-4, "dt {dt}: dy {dy}, dz {dz}");
        assert!((gate.t_s - t_ref).abs() < 1e-5);
    }
}

#[test]
fn state_at_interpolates_between_steps() {
    let p = params(true, 1e-3);
    let flight = fly(&p);
    let (t_ref, pos_ref) = reference_gate(&p, 1e-6);
    let s = flight.state_at(t_ref);
    for k in 0..3 {
        assert!((s.position_m[k] - pos_ref[k]).abs() < 1e-4);
    }
}

#[test]
fn invalid_parameters_are_errors_not_panics() {
    let mut p = params(true, 1e-3);
    p.dt_s = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert!(simulate_object_flight(&p, &mut rng).is_err());
    let mut p = params(true, 1e-3);
    p.release.velocity_m_s[0] = f64::NAN;
    assert!(simulate_object_flight(&p, &mut rng).is_err());
}
