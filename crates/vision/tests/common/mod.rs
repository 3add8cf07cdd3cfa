//! Shared ground-truth cases for the tracker's tests and `examples/tracker_stats.rs`.
#![allow(dead_code, clippy::unwrap_used)] // test helpers: a failure should panic

use catchbench_camera::Frame;
use catchbench_vision::synthetic::{self, Disc, Scene, Texture};
use catchbench_vision::{Hint, Tracker, TrackerParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Side of the square test frames, px.
pub const SIZE: u32 = 128;

/// One frame with its background and the truth.
pub struct Case {
    pub frame: Frame,
    pub background: Frame,
    pub disc: Disc,
}

/// How the case generator draws a case.
#[derive(Clone, Copy, Debug)]
pub struct CaseSpec {
    pub noise_sigma_dn: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Ball darker than the background.
    pub dark: bool,
    pub shading_dn: f64,
    /// Ball contrast range against the texture's extreme, DN.
    pub contrast_dn: (f64, f64),
}

impl Default for CaseSpec {
    fn default() -> Self {
        Self {
            noise_sigma_dn: 0.0,
            r_min: 6.0,
            r_max: 15.0,
            dark: false,
            shading_dn: 0.0,
            contrast_dn: (60.0, 100.0),
        }
    }
}

/// Case `i` of a reproducible series: a textured 128 × 128 background (mean 90 DN,
/// ± 25 DN), a ball of `contrast_dn` (default 60–100 DN) contrast at a random sub-pixel centre fully in view.
pub fn case(spec: CaseSpec, i: u64) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_0000 + i);
    let (mean, amp) = if spec.dark {
        (160.0, 25.0)
    } else {
        (90.0, 25.0)
    };
    let texture = Texture::new(SIZE, SIZE, mean, amp, &mut rng);
    let r = rng.random_range(spec.r_min..=spec.r_max);
    let lo = r + 4.0;
    let hi = f64::from(SIZE) - 1.0 - r - 4.0;
    let center = [rng.random_range(lo..hi), rng.random_range(lo..hi)];
    let contrast = rng.random_range(spec.contrast_dn.0..spec.contrast_dn.1);
    let dn = if spec.dark {
        mean - amp - contrast + 25.0
    } else {
        mean + amp + contrast - 25.0
    };
    let disc = Disc {
        center_px: center,
        radius_px: r,
        dn,
        shading_dn: spec.shading_dn,
    };
    let noise = spec.noise_sigma_dn;
    let background = synthetic::frame(
        &texture,
        &Scene {
            noise_sigma_dn: noise,
            ..Scene::default()
        },
        &mut rng,
    );
    let frame = synthetic::frame(
        &texture,
        &Scene {
            disc: Some(disc),
            noise_sigma_dn: noise,
            ..Scene::default()
        },
        &mut rng,
    );
    Case {
        frame,
        background,
        disc,
    }
}

/// Statistics of a series.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    pub n: usize,
    pub detected: usize,
    pub rms_px: f64,
    pub max_px: f64,
    pub mean_confidence: f64,
    /// Mean votes at the peak per px of radius.
    pub votes_per_r: f64,
    /// Mean edge points per px of radius.
    pub edges_per_r: f64,
}

/// Runs `n` cases through a tracker with `params`; the hint is the true radius and a
/// centre 3 px off the truth.
pub fn run(params: TrackerParams, spec: CaseSpec, n: u64) -> Stats {
    let mut tracker = Tracker::new(SIZE, SIZE, params);
    let (mut det, mut se, mut max, mut conf) = (0usize, 0.0, 0.0f64, 0.0);
    let (mut vr, mut er) = (0.0, 0.0);
    for i in 0..n {
        let c = case(spec, i);
        let hint = Hint {
            radius_px: c.disc.radius_px,
            center_px: Some([c.disc.center_px[0] + 3.0, c.disc.center_px[1] - 2.0]),
        };
        if let Some(d) = tracker.detect(&c.frame, &c.background, &hint, i).unwrap() {
            det += 1;
            let e = (d.u_px - c.disc.center_px[0]).hypot(d.v_px - c.disc.center_px[1]);
            se += e * e;
            max = max.max(e);
            conf += d.confidence;
            vr += f64::from(d.votes) / c.disc.radius_px;
            er += f64::from(d.edge_points) / c.disc.radius_px;
        }
    }
    Stats {
        n: n as usize,
        detected: det,
        rms_px: (se / det.max(1) as f64).sqrt(),
        max_px: max,
        mean_confidence: conf / det.max(1) as f64,
        votes_per_r: vr / det.max(1) as f64,
        edges_per_r: er / det.max(1) as f64,
    }
}
