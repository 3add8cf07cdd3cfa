//! What the estimators could reach, without rendering: per throw of SCENE,
//! - the oracle floor: the true state at the deadline, flown on without the turbulence
//!   still to come ([`PhysicsThrow::oracle_gate_error`]);
//! - the `ekf` on synthetic detections: the true ball centre projected through the true
//!   camera A at its frame times, plus Gaussian pixel noise of SIGMA_PX, with the
//!   barrier readings, up to the deadline minus the processing latency; as configured,
//!   with the turbulence as white noise instead of filter states, and with the known
//!   nominal launch time instead of the launch anchored on the first barrier; and the
//!   `paper` and `lsq` estimators on the same detections.
//!
//! `cargo run --release -p catchbench-bench --example estimator_floor -- SCENE [THROWS] [SIGMA_PX] [KEY=VALUE]...`
//! (the trailing arguments are `--set` overrides of the scene).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_predict::{
    EkfEstimator, EkfParams, Estimator, Geometry, Measurements, PixelObservation,
};
use catchbench_scene::EstimatorKind;
use nalgebra::Point3;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: estimator_floor SCENE [THROWS] [SIGMA_PX]");
    let n: u64 = args.get(2).map_or(500, |s| s.parse().expect("THROWS"));
    let sigma_px: f64 = args.get(3).map_or(0.2, |s| s.parse().expect("SIGMA_PX"));
    let overrides: Vec<_> = args
        .iter()
        .skip(4)
        .map(|a| catchbench_scene::parse_override(a).expect("KEY=VALUE"))
        .collect();
    let scene =
        catchbench_scene::load_scene(std::path::Path::new(path), &overrides).expect("scene");
    let t0 = scene.launcher.release_time_s;
    let t_cmd = t0 + scene.gantry.deadline_s;
    let cam = scene.cameras.a.camera();
    let variants = ekf_variants(catchbench_recorded::params::ekf_params(&scene));
    let mut oracle = Vec::new();
    let mut errs = vec![Vec::new(); variants.len()];
    let mut others = vec![Vec::new(); 2];
    for i in 0..n {
        let seed = catchbench_study::throw_seed(1, i);
        let p = catchbench_bench::physics_throw(&scene, seed).expect("physics");
        let Some(gate) = p.flight.gate() else {
            continue;
        };
        if let Some(e) = p.oracle_gate_error(&scene, t_cmd).expect("oracle") {
            oracle.push(e);
        }
        let dets = noisy_detections(&scene, &p.flight, &cam, t_cmd, sigma_px, seed);
        let m = Measurements {
            t_launch_s: t0,
            v0_m_s: p.barriers.speed_m_s(scene.barriers.spacing_m),
            detections: &dets,
            barrier_times_s: match p.barriers.measured_times_s {
                [Some(t1), Some(t2)] => Some([t1, t2]),
                _ => None,
            },
        };
        let miss = |y_m: f64, z_m: f64| [y_m - gate.position_m[1], z_m - gate.position_m[2]];
        for (k, (_, params)) in variants.iter().enumerate() {
            if let Ok(pr) = EkfEstimator::new(*params).predict(&cam, &m) {
                errs[k].push(miss(pr.y_m, pr.z_m));
            }
        }
        for (k, kind) in [EstimatorKind::Paper, EstimatorKind::Lsq]
            .into_iter()
            .enumerate()
        {
            let est = catchbench_recorded::params::estimator_of(&scene, kind);
            if let Ok(pr) = est.predict(&cam, &m) {
                others[k].push(miss(pr.y_m, pr.z_m));
            }
        }
    }
    println!(
        "{path}, pixel noise {sigma_px} px, deadline {} s:",
        scene.gantry.deadline_s
    );
    show("oracle", &oracle);
    for (k, (name, _)) in variants.iter().enumerate() {
        show(name, &errs[k]);
    }
    show("paper", &others[0]);
    show("lsq", &others[1]);
}

/// The `ekf` as configured (`base`), with the turbulence as white noise, with a looser
/// lift bias, and with the known nominal launch time.
fn ekf_variants(base: EkfParams) -> [(&'static str, EkfParams); 5] {
    [
        ("ekf", base),
        (
            "ekf white",
            EkfParams {
                turbulence_states: false,
                ..base
            },
        ),
        (
            "ekf lift 0.5",
            EkfParams {
                bias_sigma_m_s2: 0.5,
                ..base
            },
        ),
        (
            "ekf lift 1.0",
            EkfParams {
                bias_sigma_m_s2: 1.0,
                ..base
            },
        ),
        (
            "ekf t_known",
            EkfParams {
                geometry: Geometry {
                    anchor_on_barrier: false,
                    ..base.geometry
                },
                ..base
            },
        ),
    ]
}

/// The true ball centre of `flight` projected through `cam` at camera A's frame times
/// whose detections arrive by `t_cmd`, plus Gaussian pixel noise of `sigma_px` from a
/// stream seeded with the throw's `seed`.
fn noisy_detections(
    scene: &catchbench_scene::Scene,
    flight: &catchbench_physics::Flight,
    cam: &catchbench_camera::Camera,
    t_cmd: f64,
    sigma_px: f64,
    seed: u64,
) -> Vec<PixelObservation> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma_px).expect("sigma");
    catchbench_bench::frame_times(scene, t_cmd)
        .into_iter()
        .filter(|t| t + scene.camera_a_latency_s() <= t_cmd)
        .filter_map(|t| {
            let s = flight.state_at(t);
            let [x, y, z] = s.position_m;
            let uv = cam.project(&Point3::new(x, y, z)).ok()?;
            Some(PixelObservation {
                t_s: t,
                u_px: uv[0] + noise.sample(&mut rng),
                v_px: uv[1] + noise.sample(&mut rng),
            })
        })
        .collect()
}

/// One line: the mean and SD of the y and z errors, mm, and the share within 12.5 mm on
/// both axes.
fn show(name: &str, e: &[[f64; 2]]) {
    let m = e.len() as f64;
    let stat = |k: usize| {
        let mu = e.iter().map(|v| v[k]).sum::<f64>() / m;
        let sd = (e.iter().map(|v| (v[k] - mu).powi(2)).sum::<f64>() / m).sqrt();
        (mu * 1e3, sd * 1e3)
    };
    let ((my, sy), (mz, sz)) = (stat(0), stat(1));
    let both = e
        .iter()
        .filter(|v| v[0].abs() <= 0.0125 && v[1].abs() <= 0.0125)
        .count() as f64;
    println!(
        "{name:>11}: {} throws, y {my:+.2} ± {sy:.2} mm, z {mz:+.2} ± {sz:.2} mm, both within 12.5 mm {:.1} %",
        e.len(),
        both / m * 100.0
    );
}
