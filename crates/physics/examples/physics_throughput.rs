//! Physics-only throughput on one core: flights (release to gate, tennis ball, all air
//! effects on) at h = 1 ms and 2 ms with their gate accuracy against h = 0.05 ms, and
//! whole throws (device + flight) for A and B.
//! `cargo run --release -p catchbench-physics --example physics_throughput`

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use catchbench_physics::{
    AirEffects, DeviceAParams, DeviceBParams, ObjectFlightParams, ObjectParams, Release,
    launch_device_a, launch_device_b, simulate_object_flight,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let release = launch_device_a(&DeviceAParams::default(), &mut ChaCha8Rng::seed_from_u64(1))
        .expect("launch");
    let params = |dt_s: f64, effects: AirEffects| ObjectFlightParams {
        gravity_m_s2: 9.81,
        dt_s,
        max_flight_s: 0.8,
        object: ObjectParams::tennis_ball(),
        density_kg_m3: 1.204,
        drag_coefficient: 0.55,
        effects,
        release,
        gate_x_m: 3.0,
        floor_z_m: 0.0,
        after_gate_s: 0.0,
    };
    let gate = |dt: f64, e: AirEffects| {
        simulate_object_flight(&params(dt, e), &mut ChaCha8Rng::seed_from_u64(1))
            .expect("flight")
            .gate()
            .expect("gate")
    };
    let det = AirEffects::deterministic();
    let reference = gate(5e-5, det);
    for dt in [1e-3, 2e-3] {
        let g = gate(dt, det);
        let err = ((g.position_m[1] - reference.position_m[1]).powi(2)
            + (g.position_m[2] - reference.position_m[2]).powi(2))
        .sqrt();
        let n = 2000;
        let t0 = Instant::now();
        for i in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(i);
            let f = simulate_object_flight(&params(dt, AirEffects::default()), &mut rng);
            std::hint::black_box(f.ok());
        }
        let rate = n as f64 / t0.elapsed().as_secs_f64();
        println!(
            "flight h = {:.0} ms: {rate:.0} flights/s, gate error (noise off) vs h = 0.05 ms: {:.2e} mm",
            dt * 1e3,
            err * 1e3
        );
    }
    type Launch = fn(&mut ChaCha8Rng) -> Option<Release>;
    let devices: [(&str, Launch); 2] = [
        ("A", |rng| {
            launch_device_a(&DeviceAParams::default(), rng).ok()
        }),
        ("B", |rng| {
            launch_device_b(&DeviceBParams::default(), rng).ok()
        }),
    ];
    for (name, launch) in devices {
        let n = 500;
        let t0 = Instant::now();
        for i in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(i);
            let flight = launch(&mut rng).map(|release| {
                let p = ObjectFlightParams {
                    release,
                    ..params(1e-3, AirEffects::default())
                };
                simulate_object_flight(&p, &mut rng).ok()
            });
            std::hint::black_box(flight);
        }
        let rate = n as f64 / t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        for i in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(i);
            std::hint::black_box(launch(&mut rng));
        }
        let dev_rate = n as f64 / t1.elapsed().as_secs_f64();
        println!(
            "device {name} + flight (h = 1 ms): {rate:.0} throws/s; device alone: {dev_rate:.0} launches/s"
        );
    }
}
