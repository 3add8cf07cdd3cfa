//! The tracker's fast step-1 paths give exactly what the plain ones give: the mask
//! without the difference image (`motion_mask`, `motion_mask_counting`) and the
//! difference image on a part (`abs_diff`) equal `motion`'s, and the subsampled median
//! with its exact check (`background_offset_dn`) equals a sort of all differences, on
//! random frames with random brightness offsets, noise, sizes and regions.

#![allow(clippy::unwrap_used)]

use catchbench_camera::{Frame, Roi};
use catchbench_vision::steps::{self, Rect};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn frame(roi: Roi, px: Vec<u8>) -> Frame {
    Frame::new("a", 0.0, roi, px).unwrap()
}

/// A background, and a frame = background + offset + noise + a bright blob.
fn pair(rng: &mut ChaCha8Rng) -> (Frame, Frame, Rect) {
    let (w, h) = (rng.random_range(1..200u32), rng.random_range(1..120u32));
    let roi = Roi::full(w, h);
    let base: i32 = rng.random_range(0..256);
    let offset: i32 = rng.random_range(-40..40);
    let noise: i32 = rng.random_range(0..12);
    let bg: Vec<u8> = (0..roi.len())
        .map(|_| (base + rng.random_range(-30..=30)).clamp(0, 255) as u8)
        .collect();
    let (cx, cy, r) = (
        rng.random_range(0..w) as i32,
        rng.random_range(0..h) as i32,
        rng.random_range(0..30i32),
    );
    let fr: Vec<u8> = bg
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let (x, y) = ((i as u32 % w) as i32, (i as u32 / w) as i32);
            let blob = if (x - cx).pow(2) + (y - cy).pow(2) <= r * r {
                90
            } else {
                0
            };
            let n = if noise > 0 {
                rng.random_range(-noise..=noise)
            } else {
                0
            };
            (i32::from(b) + offset + n + blob).clamp(0, 255) as u8
        })
        .collect();
    let x0 = rng.random_range(0..w);
    let y0 = rng.random_range(0..h);
    let region = Rect {
        x0,
        y0,
        width: rng.random_range(1..=w - x0),
        height: rng.random_range(1..=h - y0),
    };
    (frame(roi, fr), frame(roi, bg), region)
}

fn naive_median(fr: &Frame, bg: &Frame, region: Rect) -> i32 {
    let w = fr.roi.width as usize;
    let mut d: Vec<i32> = Vec::new();
    for y in region.y0..region.y0 + region.height {
        for x in region.x0..region.x0 + region.width {
            let i = y as usize * w + x as usize;
            d.push(i32::from(fr.pixels[i]) - i32::from(bg.pixels[i]));
        }
    }
    d.sort_unstable();
    d[d.len().div_ceil(2) - 1]
}

#[test]
fn fast_step_one_equals_the_plain_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for case in 0..400 {
        let (fr, bg, region) = pair(&mut rng);
        let offset = steps::background_offset_dn(&fr, &bg, region).unwrap();
        assert_eq!(offset, naive_median(&fr, &bg, region), "case {case}");
        let thr = [1.0f32, 12.5, 20.0, 255.0][case % 4];
        let n = region.len();
        let (mut d0, mut m0) = (vec![0.0; n], vec![0; n]);
        let c0 = steps::motion(&fr, &bg, region, offset, thr, &mut d0, &mut m0).unwrap();
        let mut m1 = vec![7; n];
        let c1 = steps::motion_mask(&fr, &bg, region, offset, thr, &mut m1).unwrap();
        assert_eq!((c0, &m0), (c1, &m1), "case {case}");
        let cand = steps::background_offset_candidate(&fr, &bg, region)
            .unwrap()
            .unwrap();
        let mut m2 = vec![7; n];
        let (c2, below, at_or_below) =
            steps::motion_mask_counting(&fr, &bg, region, cand, thr, &mut m2).unwrap();
        let half = (n as u64).div_ceil(2);
        assert_eq!(
            below < half && at_or_below >= half,
            cand == offset,
            "case {case}: candidate {cand}, median {offset}"
        );
        if cand == offset {
            assert_eq!((c2, &m2), (c0, &m0), "case {case}");
        }
        // The difference image on a part of the region.
        let part = Rect {
            x0: region.width / 3,
            y0: region.height / 4,
            width: region.width / 2 + 1,
            height: region.height / 2 + 1,
        };
        let mut d1 = vec![-1.0; n];
        steps::abs_diff(&fr, &bg, region, part, offset, &mut d1).unwrap();
        let w = region.width as usize;
        for (i, (&a, &b)) in d0.iter().zip(&d1).enumerate() {
            let (x, y) = ((i % w) as u32, (i / w) as u32);
            let inside = x >= part.x0
                && y >= part.y0
                && x < part.x0 + part.width
                && y < part.y0 + part.height;
            assert_eq!(
                if inside { a } else { -1.0 },
                b,
                "case {case} at ({x}, {y})"
            );
        }
    }
}
