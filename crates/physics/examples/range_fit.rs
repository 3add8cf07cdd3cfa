//! Prints the range experiment's spans for every device and object over 20 seeds of 45
//! throws: the tool used to fit the noise model (docs/noise-model.md).
//! `cargo run --release -p catchbench-physics --example range_fit`

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use catchbench_physics::{
    Device, DeviceAParams, DeviceBParams, ObjectKind, ObjectParams, RangeSetup, launch_device_a,
    launch_device_b, range_experiment,
};
use catchbench_study::throw_seed;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let quiet_a = DeviceAParams {
        spring_energy_sd_rel: 0.0,
        release_timing_sd_s: 0.0,
        lateral_wobble_sd_rad: 0.0,
        ..DeviceAParams::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = launch_device_a(&quiet_a, &mut rng).unwrap();
    let v = r.velocity_m_s;
    println!(
        "A: nominal {:.4} m/s, rapier {:.4} m/s, v {:?}, spin {:?}, t {:.4}",
        quiet_a.nominal_release_speed_m_s(),
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
        v,
        r.spin_rad_s,
        r.t_s
    );
    let quiet_b = DeviceBParams {
        spring_energy_sd_rel: 0.0,
        latch_jitter_sd_s: 0.0,
        ram_face_offset_sd_m: 0.0,
        rail_play_sd_rad: 0.0,
        ..DeviceBParams::default()
    };
    let r = launch_device_b(&quiet_b, &mut rng).unwrap();
    let v = r.velocity_m_s;
    println!(
        "B: nominal {:.4} m/s, rapier {:.4} m/s, v {:?}, spin {:?}, pos {:?} t {:.4}",
        quiet_b.nominal_release_speed_m_s(),
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
        v,
        r.spin_rad_s,
        r.position_m,
        r.t_s
    );
    let only = std::env::args().nth(1);
    let cases: Vec<(&str, Device)> = vec![
        ("A tennis", Device::a(ObjectParams::tennis_ball())),
        ("B tennis", Device::b(ObjectParams::tennis_ball())),
        (
            "B big",
            Device::b(ObjectParams::table1(ObjectKind::BigSphere)),
        ),
        (
            "B small",
            Device::b(ObjectParams::table1(ObjectKind::SmallSphere)),
        ),
        ("B cube", Device::b(ObjectParams::table1(ObjectKind::Cube))),
        (
            "B cylinder",
            Device::b(ObjectParams::table1(ObjectKind::Cylinder)),
        ),
    ];
    // Overrides for fitting runs: FIT_TURB, FIT_WOBBLE, FIT_TIMING, FIT_FACE, FIT_PLAY.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    for (name, mut dev) in cases {
        match &mut dev {
            Device::A(p) => {
                if let Some(x) = env("FIT_WOBBLE") {
                    p.lateral_wobble_sd_rad = x;
                }
                if let Some(x) = env("FIT_TIMING") {
                    p.release_timing_sd_s = x;
                }
            }
            Device::B(p) => {
                if let Some(x) = env("FIT_FACE") {
                    p.ram_face_offset_sd_m = x;
                }
                if let Some(x) = env("FIT_PLAY") {
                    p.rail_play_sd_rad = x;
                }
                if let Some(x) = env("FIT_BFRIC") {
                    p.ram_face_friction = x;
                }
                if let Some(x) = env("FIT_BENERGY") {
                    p.spring_energy_sd_rel = x;
                }
            }
        }
        if only.as_deref().is_some_and(|o| !name.starts_with(o)) {
            continue;
        }
        let mut setup = RangeSetup::new(dev);
        if let (Some(x), Some(t)) = (env("FIT_TURB"), setup.effects.turbulence.as_mut()) {
            t.coefficient_rms_ref = x;
        }
        if let (Some(x), Some(t)) = (env("FIT_P"), setup.effects.turbulence.as_mut()) {
            t.reynolds_exponent = x;
        }
        let (mut ry, mut rz) = (Vec::new(), Vec::new());
        let mut first = None;
        for s in 0..20u64 {
            let seeds: Vec<u64> = (0..45).map(|i| throw_seed(s, i)).collect();
            let r = range_experiment(&setup, &seeds).unwrap();
            if s == 0 {
                first = Some((
                    r.range_y_m,
                    r.range_z_m,
                    r.mean_y_m,
                    r.mean_z_m,
                    r.passages.len(),
                ));
            }
            ry.push(r.range_y_m);
            rz.push(r.range_z_m);
        }
        let f = first.unwrap();
        println!(
            "{name:12} seed0 {:.0} x {:.0} mm (mean {:.0},{:.0} mm, {} passed); median {:.0} x {:.0} mm",
            f.0 * 1e3,
            f.1 * 1e3,
            f.2 * 1e3,
            f.3 * 1e3,
            f.4,
            median(ry) * 1e3,
            median(rz) * 1e3
        );
    }
}
