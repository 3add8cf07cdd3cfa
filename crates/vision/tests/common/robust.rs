//! The tracker's robustness cases on synthetic frames with known truth (`synthetic.rs`):
//! a changed background (a global brightness change of the hall between B and I_t, an
//! object that appeared in the background), partial occlusion (a gantry portal beam, the
//! gripper disc) and a ball partly outside the frame. Shared by `tests/robustness.rs`
//! (bounds) and `examples/robustness.rs` (the table in docs/tracker-vs-hough.md).
#![allow(dead_code, clippy::unwrap_used)] // test helpers: a failure should panic

use catchbench_camera::Frame;
use catchbench_vision::synthetic::{self, Bar, Disc, Scene, Texture};
use catchbench_vision::{Hint, Tracker, TrackerParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Frame size, px: large enough that a ball of up to 13 px radius and an object of
/// 40 × 24 px fit apart.
pub const W: u32 = 192;
pub const H: u32 = 160;

/// Sensor noise of both frames, DN (the paper scene's default is 2.5-3 DN).
pub const NOISE_DN: f64 = 2.5;

/// The cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Nothing changed but the ball.
    Clean,
    /// The hall 12 DN brighter in I_t than in B (below the 20 DN threshold).
    Brighter12,
    /// The hall 30 DN brighter in I_t than in B (above the threshold).
    Brighter30,
    /// The hall 15 DN darker.
    Darker15,
    /// An object (40 × 24 px, +70 DN) that appeared in the background since B, away
    /// from the ball.
    NewObject,
    /// A vertical 5 px beam of the gantry portal (dark, static) across the ball,
    /// within half a radius of its centre.
    PortalBeam,
    /// The gripper disc (1.5 r, dark, static) in front of the ball, covering a
    /// crescent of about a quarter of it.
    Gripper,
    /// The ball's centre 0.3-0.6 r inside an edge of the frame (about 30-40 % of the
    /// disc outside).
    PartlyOutside,
}

pub const CASES: [Case; 8] = [
    Case::Clean,
    Case::Brighter12,
    Case::Brighter30,
    Case::Darker15,
    Case::NewObject,
    Case::PortalBeam,
    Case::Gripper,
    Case::PartlyOutside,
];

/// One frame pair and the truth.
pub struct Sample {
    pub frame: Frame,
    pub background: Frame,
    pub disc: Disc,
}

/// Paints a hard-edged disc (4 × 4 supersampled coverage) of `dn` into `px`.
fn paint_disc(px: &mut [u8], c: [f64; 2], r: f64, dn: f64) {
    for y in 0..H as usize {
        for x in 0..W as usize {
            let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
            if dx.hypot(dy) > r + 1.0 {
                continue;
            }
            let mut cov = 0.0;
            for j in 0..4 {
                for i in 0..4 {
                    let sx = x as f64 - 0.375 + 0.25 * i as f64;
                    let sy = y as f64 - 0.375 + 0.25 * j as f64;
                    if (sx - c[0]).hypot(sy - c[1]) <= r {
                        cov += 1.0 / 16.0;
                    }
                }
            }
            let v = &mut px[y * W as usize + x];
            *v = (f64::from(*v) * (1.0 - cov) + dn * cov)
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }
}

/// Sample `i` of `case`.
pub fn sample(case: Case, i: u64) -> Sample {
    let mut rng = ChaCha8Rng::seed_from_u64(0x0b57_0000 + i);
    let texture = Texture::new(W, H, 90.0, 25.0, &mut rng);
    let r: f64 = rng.random_range(7.0..13.0);
    let contrast: f64 = rng.random_range(60.0..100.0);
    let m = r + 4.0;
    let mut c = [
        rng.random_range(m..f64::from(W) - 1.0 - m),
        rng.random_range(m..f64::from(H) - 1.0 - m),
    ];
    if case == Case::PartlyOutside {
        let d = rng.random_range(0.3..0.6) * r;
        match rng.random_range(0..4) {
            0 => c[0] = d - 0.5,
            1 => c[0] = f64::from(W) - 0.5 - d,
            2 => c[1] = d - 0.5,
            _ => c[1] = f64::from(H) - 0.5 - d,
        }
    }
    let disc = Disc {
        center_px: c,
        radius_px: r,
        dn: 90.0 + contrast,
        shading_dn: 0.0,
    };
    let bar = (case == Case::PortalBeam).then(|| {
        let x = c[0] + rng.random_range(-0.5..0.5) * r;
        Bar {
            x0_px: x - 2.5,
            x1_px: x + 2.5,
            dn: 40.0,
        }
    });
    let offset_dn = match case {
        Case::Brighter12 => 12.0,
        Case::Brighter30 => 30.0,
        Case::Darker15 => -15.0,
        _ => 0.0,
    };
    let mut background = synthetic::frame(
        &texture,
        &Scene {
            bar,
            noise_sigma_dn: NOISE_DN,
            ..Scene::default()
        },
        &mut rng,
    );
    let mut frame = synthetic::frame(
        &texture,
        &Scene {
            disc: Some(disc),
            bar,
            offset_dn,
            noise_sigma_dn: NOISE_DN,
        },
        &mut rng,
    );
    match case {
        Case::NewObject => {
            // A 40 × 24 px object, its nearest point at least r + 12 px from the ball.
            let (ow, oh) = (40usize, 24usize);
            loop {
                let x0 = rng.random_range(0..W as usize - ow);
                let y0 = rng.random_range(0..H as usize - oh);
                let nx = c[0].clamp(x0 as f64, (x0 + ow) as f64);
                let ny = c[1].clamp(y0 as f64, (y0 + oh) as f64);
                if (nx - c[0]).hypot(ny - c[1]) < r + 12.0 {
                    continue;
                }
                for y in y0..y0 + oh {
                    for x in x0..x0 + ow {
                        let v = &mut frame.pixels[y * W as usize + x];
                        *v = v.saturating_add(70);
                    }
                }
                break;
            }
        }
        Case::Gripper => {
            // A disc of 1.5 r whose rim cuts about a quarter of the ball.
            let g = 1.5 * r;
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let d = g + 0.45 * r;
            let gc = [c[0] + d * a.cos(), c[1] + d * a.sin()];
            for px in [&mut frame.pixels, &mut background.pixels] {
                paint_disc(px, gc, g, 55.0);
            }
        }
        _ => {}
    }
    Sample {
        frame,
        background,
        disc,
    }
}

/// Detection rate and centre error of one tracker over `n` samples of a case.
#[derive(Clone, Copy, Debug, Default)]
pub struct Score {
    pub n: usize,
    pub detected: usize,
    /// Detections more than `FAR_PX` from the truth.
    pub far: usize,
    /// RMS and max centre error over the detections within `FAR_PX`, px.
    pub rms_px: f64,
    pub max_px: f64,
}

/// A detection this far from the truth is counted as wrong (not a centre error).
pub const FAR_PX: f64 = 3.0;

/// Runs `params` (whole frame, radius hint only) over samples `0..n` of `case`.
pub fn score(params: TrackerParams, case: Case, n: u64) -> Score {
    let mut tracker = Tracker::new(W, H, params);
    let mut s = Score {
        n: n as usize,
        ..Score::default()
    };
    let mut se = 0.0;
    let mut near = 0usize;
    for i in 0..n {
        let smp = sample(case, i);
        let hint = Hint {
            radius_px: smp.disc.radius_px,
            center_px: None,
        };
        let Some(d) = tracker
            .detect(&smp.frame, &smp.background, &hint, i)
            .unwrap()
        else {
            continue;
        };
        s.detected += 1;
        let e = (d.u_px - smp.disc.center_px[0]).hypot(d.v_px - smp.disc.center_px[1]);
        if e > FAR_PX {
            s.far += 1;
            continue;
        }
        near += 1;
        se += e * e;
        s.max_px = s.max_px.max(e);
    }
    s.rms_px = (se / near.max(1) as f64).sqrt();
    s
}

/// Ours (the defaults) and the paper's pipeline as printed, both on the whole frame.
pub fn ours() -> TrackerParams {
    TrackerParams {
        roi_half_size_px: None,
        ..TrackerParams::default()
    }
}

pub fn paper() -> TrackerParams {
    TrackerParams {
        roi_half_size_px: None,
        ..TrackerParams::paper()
    }
}
