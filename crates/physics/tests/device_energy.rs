//! Each device's launch speed must follow from its spring energy.
//!
//! Device A: 1/2 k_theta ((theta0 + sweep)^2 - theta0^2) = 1/2 I_pivot omega^2, plus the
//! rise of arm and object against gravity, plus the bearing friction's work; v = omega L.
//! Device B: 1/2 k (x_c^2 - x_e^2) = 1/2 (m_ram + m) v^2, plus the rise along the incline,
//! plus the rail's sliding friction on the object, then a short run-out to the rail's end.
//!
//! With the scatter off, rapier's speed must match the balance to 0.5 % (the swing's
//! and the push's symplectic-Euler error and contact compliance are far below it:
//! measured 0.03 % for A and 0.16 % for B). With the default scatter, the mean of 30
//! throws must match it to 1.5 % (the scatter is zero-mean in energy, so the mean speed
//! sits ~sd^2/8 below; the sampling error of the mean is ~0.5 % for B's 4 %).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_physics::{
    DeviceA, DeviceAParams, DeviceB, DeviceBParams, ObjectKind, ObjectParams, launch_device_a,
    launch_device_b,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn speed(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn device_a_speed_follows_from_the_torsion_spring_energy() {
    let quiet = DeviceAParams {
        device: DeviceA::default().without_scatter(),
        ..DeviceAParams::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let r = launch_device_a(&quiet, &mut rng).unwrap();
    let (v, expect) = (speed(r.velocity_m_s), quiet.nominal_release_speed_m_s());
    eprintln!("A quiet: rapier {v:.4} m/s, energy balance {expect:.4} m/s");
    assert!((v / expect - 1.0).abs() < 0.005, "{v} vs {expect}");
    // Released at the stop with the nominal elevation, spinning with the arm.
    let el = r.velocity_m_s[2].atan2(r.velocity_m_s[0]);
    assert!(
        (el - quiet.device.release_elevation_rad).abs() < 1e-3,
        "elevation {el}"
    );
    assert!((r.spin_rad_s[1] - v / quiet.device.arm_length_m).abs() < 1e-6 * v);
    for (a, b) in r.position_m.iter().zip(quiet.release_point_m) {
        assert!((a - b).abs() < 1e-3, "release point {:?}", r.position_m);
    }

    let p = DeviceAParams::default();
    let n = 30;
    let mean = (0..n)
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + i);
            speed(launch_device_a(&p, &mut rng).unwrap().velocity_m_s)
        })
        .sum::<f64>()
        / n as f64;
    eprintln!("A default: mean of {n} = {mean:.4} m/s");
    assert!((mean / p.nominal_release_speed_m_s() - 1.0).abs() < 0.015);
}

#[test]
fn device_b_speed_follows_from_the_linear_spring_energy() {
    for kind in [ObjectKind::TennisBall, ObjectKind::SmallSphere] {
        let quiet = DeviceBParams {
            object: ObjectParams::table1(kind),
            device: DeviceB::default().without_scatter(),
            ..DeviceBParams::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let r = launch_device_b(&quiet, &mut rng).unwrap();
        let (v, expect) = (speed(r.velocity_m_s), quiet.nominal_release_speed_m_s());
        eprintln!("B quiet {kind:?}: rapier {v:.4} m/s, energy balance {expect:.4} m/s");
        assert!((v / expect - 1.0).abs() < 0.005, "{v} vs {expect}");
        // A centred push leaves along the rail, from its end, after the latch delay.
        assert!(r.velocity_m_s[1].abs() < 1e-6);
        let el = r.velocity_m_s[2].atan2(r.velocity_m_s[0]);
        assert!(
            (el - quiet.device.rail_elevation_rad).abs() < 2e-3,
            "elevation {el}"
        );
        assert!(r.t_s > quiet.device.latch_delay_s);
    }
    let p = DeviceBParams::default();
    let n = 30;
    let mean = (0..n)
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + i);
            speed(launch_device_b(&p, &mut rng).unwrap().velocity_m_s)
        })
        .sum::<f64>()
        / n as f64;
    eprintln!("B default: mean of {n} = {mean:.4} m/s");
    assert!((mean / p.nominal_release_speed_m_s() - 1.0).abs() < 0.015);
}

#[test]
fn launches_are_deterministic_and_bad_parameters_are_errors() {
    let p = DeviceBParams::default();
    let a = launch_device_b(&p, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    let b = launch_device_b(&p, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    assert_eq!(a, b);
    let bad = DeviceAParams {
        device: DeviceA {
            dt_s: 0.0,
            ..DeviceA::default()
        },
        ..DeviceAParams::default()
    };
    assert!(launch_device_a(&bad, &mut ChaCha8Rng::seed_from_u64(3)).is_err());
    let bad = DeviceBParams {
        device: DeviceB {
            stroke_m: 0.2,
            ..DeviceB::default()
        },
        ..DeviceBParams::default()
    };
    assert!(launch_device_b(&bad, &mut ChaCha8Rng::seed_from_u64(3)).is_err());
}

/// The paper scenes step device A's swing at 2 ms (4 rapier substeps, for throughput);
/// there too the launch speed must follow from the spring energy to 0.5 % (measured
/// +0.22 %; +0.11 % at 1 ms, +0.03 % at 0.25 ms).
#[test]
fn device_a_at_the_scenes_step_still_follows_its_energy() {
    let quiet = DeviceAParams {
        device: DeviceA {
            dt_s: 2e-3,
            ..DeviceA::default().without_scatter()
        },
        ..DeviceAParams::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let r = launch_device_a(&quiet, &mut rng).unwrap();
    let (v, expect) = (speed(r.velocity_m_s), quiet.nominal_release_speed_m_s());
    eprintln!("A quiet at dt 2 ms: rapier {v:.4} m/s, energy balance {expect:.4} m/s");
    assert!((v / expect - 1.0).abs() < 0.005, "{v} vs {expect}");
}

/// The shipped device-B scenes step the ram at 0.2 ms; there too the launch speed must
/// follow from the spring energy to 0.5 % (measured +0.26 %; +0.16 % at 0.1 ms).
#[test]
fn device_b_at_the_scenes_step_still_follows_its_energy() {
    let quiet = DeviceBParams {
        device: DeviceB {
            dt_s: 2e-4,
            ..DeviceB::default().without_scatter()
        },
        ..DeviceBParams::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let r = launch_device_b(&quiet, &mut rng).unwrap();
    let (v, expect) = (speed(r.velocity_m_s), quiet.nominal_release_speed_m_s());
    eprintln!("B quiet at dt 0.2 ms: rapier {v:.4} m/s, energy balance {expect:.4} m/s");
    assert!((v / expect - 1.0).abs() < 0.005, "{v} vs {expect}");
}
