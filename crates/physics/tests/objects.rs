//! Table I's objects: inertia and orientation-dependent frontal area.
//! - A thick shell's inertia lies between the solid sphere's 2/5 m r^2 and the thin
//!   shell's 2/3 m r^2 (the tennis ball: 0.56 m r^2, Cross's measured 0.55).
//! - Projected areas: exact closed forms (cube face-on a^2, along a body diagonal
//!   sqrt(3) a^2; cylinder end-on pi r^2, side-on 2 r L), and rapier's collider carries
//!   the mass and inertia we set.
//! - The cube and the cylinder tumble: a non-spherical body released spinning about a
//!   non-principal axis changes its frontal area in flight.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_physics::{
    AirEffects, ObjectFlightParams, ObjectKind, ObjectParams, Release, simulate_object_flight,
};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

#[test]
fn inertia_of_each_object() {
    let t = ObjectParams::tennis_ball();
    let i = t.principal_inertia_kg_m2()[0] / (t.mass_kg * t.radius_m * t.radius_m);
    eprintln!("tennis ball I = {i:.4} m r^2");
    assert!(i > 0.4 && i < 2.0 / 3.0 && (i - 0.56).abs() < 0.01);
    let s = ObjectParams::table1(ObjectKind::SmallSphere);
    assert_eq!(s.radius_m, 0.0175);
    assert!((s.principal_inertia_kg_m2()[1] - 0.4 * 0.020 * 0.0175 * 0.0175).abs() < 1e-15);
    let c = ObjectParams::table1(ObjectKind::Cylinder);
    let [ix, iy, iz] = c.principal_inertia_kg_m2();
    assert!((iy - 0.5 * 0.049 * 0.03 * 0.03).abs() < 1e-15);
    assert!((ix - 0.049 * (3.0 * 0.0009 + 0.088 * 0.088) / 12.0).abs() < 1e-15);
    assert_eq!(ix, iz);
    let collider = c.collider();
    assert!((collider.mass() - 0.049).abs() < 1e-12);
    let mp = collider.mass_properties();
    assert!((mp.principal_inertia().y - iy).abs() < 1e-12);
}

#[test]
fn frontal_areas_are_the_exact_projections() {
    let cube = ObjectParams::table1(ObjectKind::Cube);
    let a2 = 0.028 * 0.028;
    let id = UnitQuaternion::identity();
    assert!((cube.frontal_area_m2(&id, &Vector3::x()) - a2).abs() < 1e-15);
    let diag = Vector3::new(1.0, 1.0, 1.0);
    assert!((cube.frontal_area_m2(&id, &diag) - 3f64.sqrt() * a2).abs() < 1e-12);
    // Rotating the body by 45 deg about Z shows two faces: sqrt(2) a^2.
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI / 4.0);
    assert!((cube.frontal_area_m2(&q, &Vector3::x()) - 2f64.sqrt() * a2).abs() < 1e-12);
    let cyl = ObjectParams::table1(ObjectKind::Cylinder);
    let end_on = cyl.frontal_area_m2(&id, &Vector3::y());
    let side_on = cyl.frontal_area_m2(&id, &Vector3::x());
    assert!((end_on - PI * 0.03 * 0.03).abs() < 1e-15);
    assert!((side_on - 2.0 * 0.03 * 0.088).abs() < 1e-15);
    let ball = ObjectParams::tennis_ball();
    assert!((ball.frontal_area_m2(&q, &diag) - PI * 0.0325 * 0.0325).abs() < 1e-15);
}

#[test]
fn the_cube_and_the_cylinder_tumble() {
    for kind in [ObjectKind::Cube, ObjectKind::Cylinder] {
        let object = ObjectParams::table1(kind);
        let p = ObjectFlightParams {
            gravity_m_s2: 9.81,
            dt_s: 1e-3,
            max_flight_s: 0.6,
            object,
            density_kg_m3: 1.204,
            drag_coefficient: object.drag_coefficient,
            effects: AirEffects::deterministic(),
            release: Release {
                t_s: 0.0,
                position_m: [0.0, 0.0, 1.0],
                velocity_m_s: [10.0, 0.0, 1.6],
                spin_rad_s: [15.0, 5.0, 10.0],
                rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
            },
            gate_x_m: 3.0,
            floor_z_m: 0.0,
            after_gate_s: 0.0,
        };
        let f = simulate_object_flight(&p, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        let areas: Vec<f64> = f
            .states()
            .iter()
            .map(|s| {
                let [x, y, z, w] = s.rotation_xyzw;
                let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
                object.frontal_area_m2(&q, &Vector3::from(s.velocity_m_s))
            })
            .collect();
        let lo = areas.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = areas.iter().cloned().fold(0.0, f64::max);
        eprintln!(
            "{kind:?}: frontal area {:.0}..{:.0} mm^2",
            lo * 1e6,
            hi * 1e6
        );
        // The cylinder side-on (2 r L) to its maximum sqrt((2rL)^2 + (pi r^2)^2) is 1.13.
        assert!(hi / lo > 1.1, "{kind:?} did not tumble: {lo}..{hi}");
        assert!(f.gate().is_some());
    }
}
