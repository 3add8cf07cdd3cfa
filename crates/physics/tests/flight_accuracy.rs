//! The one flight integrator (`simulate_object_flight`) against what does not depend on
//! it: with every noise source off, the rapier flight of the tennis ball must match an
//! independent high-accuracy integration of the same ODE to 0.1 mm at the gate 3 m
//! away. The ODE is gravity plus 3-D quadratic drag, dv/dt = g - k/m |v| v, and with
//! Magnus lift at a constant spin (spin decay off) the term
//! 1/2 rho A C_L(S)/m |v| (omega_hat x v) with Stepanek's C_L(S) = S / (2.022 S + 0.981),
//! written out here independently of the library. A drag-free throw must lie on the
//! closed-form parabola to 1e-9 m: with the leapfrog start, symplectic Euler is exact for
//! constant acceleration.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use catchbench_physics::{
    AirEffects, Flight, ObjectFlightParams, ObjectParams, PhysicsError, Release, Termination,
    simulate_object_flight,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn params(dt_s: f64, spin: [f64; 3], magnus: bool) -> ObjectFlightParams {
    ObjectFlightParams {
        gravity_m_s2: 9.81,
        dt_s,
        max_flight_s: 1.0,
        object: ObjectParams::tennis_ball(),
        density_kg_m3: 1.204,
        drag_coefficient: 0.55,
        effects: AirEffects {
            drag: true,
            magnus,
            turbulence: None,
            spin_decay: None,
        },
        release: Release {
            t_s: 0.0,
            position_m: [0.0, 0.0, 1.0],
            velocity_m_s: [9.88, 0.35, 1.52],
            spin_rad_s: spin,
            rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        },
        gate_x_m: 3.0,
        floor_z_m: 0.0,
        after_gate_s: 0.01,
    }
}

/// The same throw without drag (a parabola).
fn drag_free(mut p: ObjectFlightParams) -> ObjectFlightParams {
    p.effects.drag = false;
    p
}

fn fly(p: &ObjectFlightParams) -> Flight {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    simulate_object_flight(p, &mut rng).unwrap()
}

/// Classical RK4 at a tiny step of the same force law, written out independently.
fn reference_gate(p: &ObjectFlightParams, h: f64) -> (f64, [f64; 3]) {
    let r = p.object.radius_m;
    let area = std::f64::consts::PI * r * r;
    let m = p.object.mass_kg;
    let k = if p.effects.drag {
        0.5 * p.density_kg_m3 * p.drag_coefficient * area / m
    } else {
        0.0
    };
    let w = p.release.spin_rad_s;
    let wn = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let magnus = p.effects.magnus && wn > 0.0;
    let acc = |v: [f64; 3]| {
        let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let mut a = [-k * s * v[0], -k * s * v[1], -9.81 - k * s * v[2]];
        if magnus {
            let sr = r * wn / s;
            let cl = 1.0 / (2.022 + 0.981 / sr);
            let c = 0.5 * p.density_kg_m3 * area * cl * s / m / wn;
            let cross = [
                w[1] * v[2] - w[2] * v[1],
                w[2] * v[0] - w[0] * v[2],
                w[0] * v[1] - w[1] * v[0],
            ];
            for i in 0..3 {
                a[i] += c * cross[i];
            }
        }
        a
    };
    let add =
        |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
    let (mut x, mut v, mut t) = (p.release.position_m, p.release.velocity_m_s, 0.0);
    loop {
        let k1v = acc(v);
        let k2v = acc(add(v, k1v, h / 2.0));
        let k3v = acc(add(v, k2v, h / 2.0));
        let k4v = acc(add(v, k3v, h));
        let (k1x, k2x, k3x, k4x) = (
            v,
            add(v, k1v, h / 2.0),
            add(v, k2v, h / 2.0),
            add(v, k3v, h),
        );
        let mut xn = x;
        let mut vn = v;
        for i in 0..3 {
            xn[i] += h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
            vn[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        if xn[0] >= p.gate_x_m {
            let s = (p.gate_x_m - x[0]) / (xn[0] - x[0]);
            return (
                t + s * h,
                add(x, [xn[0] - x[0], xn[1] - x[1], xn[2] - x[2]], s),
            );
        }
        x = xn;
        v = vn;
        t += h;
    }
}

#[test]
fn magnus_flight_matches_an_independent_rk4_at_the_gate_to_0_1_mm() {
    // Device A's topspin (arm rate ~33 rad/s about +Y) and a strong mixed spin.
    for spin in [[0.0, 33.6, 0.0], [20.0, -150.0, 60.0]] {
        // 4 ms is the shipped scenes' `physics_dt_s`.
        for dt in [1e-3, 2e-3, 4e-3] {
            let p = params(dt, spin, true);
            let f = simulate_object_flight(&p, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
            let g = f.gate().unwrap();
            let (t_ref, pos_ref) = reference_gate(&p, 1e-6);
            let (dy, dz) = (g.position_m[1] - pos_ref[1], g.position_m[2] - pos_ref[2]);
            eprintln!(
                "spin {spin:?} dt {dt}: dy {dy:.2e} m, dz {dz:.2e} m, dt_pass {:.2e} s",
                g.t_s - t_ref
            );
            assert!(dy.abs() < 1e-4 && dz.abs() < 1e-4, "dy {dy} dz {dz}");
            assert!((g.t_s - t_ref).abs() < 1e-5);
        }
    }
    // The lift is there: topspin pulls the ball down by centimetres over 3 m.
    let lift = reference_gate(&params(1e-3, [0.0, 33.6, 0.0], true), 1e-5).1[2];
    let none = reference_gate(&params(1e-3, [0.0, 33.6, 0.0], false), 1e-5).1[2];
    eprintln!("topspin drop {:.1} mm", (none - lift) * 1e3);
    assert!(none - lift > 5e-3);
}

/// rapier clamps a step's rotation to pi/4 (|omega| <= pi / (4 h)): at 5 ms a 163 rad/s
/// spin would be cut to 157 rad/s without a word. The flight refuses such a step with a
/// typed error naming `dt_s` instead.
#[test]
fn a_step_too_coarse_for_the_spin_is_refused() {
    let p = params(5e-3, [20.0, -150.0, 60.0], true);
    match simulate_object_flight(&p, &mut ChaCha8Rng::seed_from_u64(1)) {
        Err(PhysicsError::InvalidParameter { name, .. }) => assert_eq!(name, "dt_s"),
        Err(e) => panic!("expected a dt_s error, got {e}"),
        Ok(_) => panic!("a 163 rad/s spin at 5 ms steps was accepted"),
    }
    let ok = params(4e-3, [20.0, -150.0, 60.0], true);
    assert!(simulate_object_flight(&ok, &mut ChaCha8Rng::seed_from_u64(1)).is_ok());
}

#[test]
fn drag_free_flight_is_the_closed_form_parabola() {
    let p = drag_free(params(1e-3, [0.0; 3], false));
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
        let p = params(dt, [0.0; 3], false);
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
    let p = params(1e-3, [0.0; 3], false);
    let flight = fly(&p);
    let (t_ref, pos_ref) = reference_gate(&p, 1e-6);
    let s = flight.state_at(t_ref);
    for k in 0..3 {
        assert!((s.position_m[k] - pos_ref[k]).abs() < 1e-4);
    }
}

#[test]
fn invalid_parameters_are_errors_not_panics() {
    let mut p = params(1e-3, [0.0; 3], false);
    p.dt_s = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert!(simulate_object_flight(&p, &mut rng).is_err());
    let mut p = params(1e-3, [0.0; 3], false);
    p.release.velocity_m_s[0] = f64::NAN;
    assert!(simulate_object_flight(&p, &mut rng).is_err());
}
