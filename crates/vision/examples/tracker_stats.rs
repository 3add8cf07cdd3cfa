//! Centre-error RMS per refinement and vote mode on synthetic ground truth, and the
//! time per 752 × 480 frame. Run with
//! `cargo run --release -p catchbench-vision --example tracker_stats`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use catchbench_camera::Roi;
use catchbench_vision::synthetic::{self, Disc, Scene, Texture};
use catchbench_vision::{Hint, Refine, Tracker, TrackerParams, VoteMode};
use common::{CaseSpec, run};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let n = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200u64);
    println!(
        "{n} frames per row, 128x128, r = 6-15 px, textured background (90 +- 25 DN); \
         contrast 60-100 DN above the texture's maximum, last block 25-40 DN"
    );
    println!(
        "{:<10} {:<10} {:>6} {:>10} {:>10} {:>10} {:>6} {:>8} {:>8}",
        "refine", "vote", "noise", "detected", "rms_px", "max_px", "conf", "votes/r", "edges/r"
    );
    for (noise, contrast) in [
        (0.0, (60.0, 100.0)),
        (2.5, (60.0, 100.0)),
        (3.0, (25.0, 40.0)),
    ] {
        for refine in [Refine::None, Refine::Parabolic, Refine::CircleFit] {
            for vote in [VoteMode::OneSided, VoteMode::TwoSided] {
                let params = TrackerParams {
                    refine,
                    vote,
                    ..TrackerParams::default()
                };
                let spec = CaseSpec {
                    noise_sigma_dn: noise,
                    contrast_dn: contrast,
                    ..CaseSpec::default()
                };
                let s = run(params, spec, n);
                println!(
                    "{:<10} {:<10} {:>6.1} {:>5}/{:<4} {:>10.3} {:>10.3} {:>6.2} {:>8.2} {:>8.2}",
                    format!("{refine:?}"),
                    format!("{vote:?}"),
                    noise,
                    s.detected,
                    s.n,
                    s.rms_px,
                    s.max_px,
                    s.mean_confidence,
                    s.votes_per_r,
                    s.edges_per_r
                );
            }
        }
    }

    // Timing on a full 752 x 480 frame with a ball, no hint centre (motion bounding box).
    let (w, h) = (752, 480);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let texture = Texture::new(w, h, 90.0, 25.0, &mut rng);
    let disc = Disc {
        center_px: [400.3, 210.7],
        radius_px: 9.0,
        dn: 190.0,
        shading_dn: 0.0,
    };
    let bg = synthetic::frame(
        &texture,
        &Scene {
            noise_sigma_dn: 2.5,
            ..Scene::default()
        },
        &mut rng,
    );
    let fr = synthetic::frame(
        &texture,
        &Scene {
            disc: Some(disc),
            noise_sigma_dn: 2.5,
            ..Scene::default()
        },
        &mut rng,
    );
    for (label, center) in [
        ("no hint centre", None),
        ("hint centre", Some([402.0, 208.0])),
    ] {
        let mut tracker = Tracker::new(w, h, TrackerParams::default());
        let hint = Hint {
            radius_px: 9.0,
            center_px: center,
        };
        let reps = 200;
        let t0 = Instant::now();
        let mut last = None;
        for i in 0..reps {
            last = tracker.detect(&fr, &bg, &hint, i).ok().flatten();
        }
        let dt = t0.elapsed().as_secs_f64() / f64::from(reps as u32);
        println!(
            "752x480, {label}: {:.3} ms/frame (single thread), detection {:?}",
            dt * 1e3,
            last.map(|d| (d.u_px, d.v_px))
        );
    }
    let _ = Roi::full(1, 1);
}
