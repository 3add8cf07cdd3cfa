//! The tracker's fast step-1 paths give exactly what the plain ones give: the mask
//! without the difference image (`motion_mask`, `motion_mask_counting`) and the
//! difference image on a part (`abs_diff`) equal `motion`'s, and the subsampled median
//! with its exact check (`background_offset_dn`) equals a sort of all differences, on
//! random frames with random brightness offsets, noise, sizes and regions.

#![allow(clippy::unwrap_used)]

use catchbench_camera::{Frame, Roi};
use catchbench_vision::steps::{self, LogKernel, Rect};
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

/// The whole-row path (a region spanning full rows: the u8 pass over the region at once)
/// and the per-row motion counts give `motion`'s mask, the exact median check and
/// `motion_bbox`'s box, with and without the check, at offsets inside and outside the
/// u8 pass's range.
#[test]
fn whole_rows_and_row_counts_equal_the_plain_step() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for case in 0..300 {
        let (fr, bg, part) = pair(&mut rng);
        let (w, h) = (fr.roi.width, fr.roi.height);
        // The full frame, full-width bands and the random part.
        let y0 = part.y0;
        let band = Rect {
            x0: 0,
            y0,
            width: w,
            height: h - y0,
        };
        for region in [
            Rect {
                x0: 0,
                y0: 0,
                width: w,
                height: h,
            },
            band,
            part,
        ] {
            let median = steps::background_offset_dn(&fr, &bg, region).unwrap();
            let n = region.len();
            let (rw, rh) = (region.width as usize, region.height as usize);
            let thr = [1.0f32, 12.5, 20.0, 255.0][case % 4];
            for offset in [median, median - 1, median + 1, median + 30] {
                let (mut d0, mut m0) = (vec![0.0; n], vec![0; n]);
                let c0 = steps::motion(&fr, &bg, region, offset, thr, &mut d0, &mut m0).unwrap();
                let bbox0 = steps::motion_bbox(&m0, rw, rh).unwrap();
                for check in [false, true] {
                    let mut m1 = vec![9; n];
                    let mut rows = vec![7; rh];
                    let (c1, below, at_or_below) = steps::motion_mask_rows(
                        &fr, &bg, region, offset, thr, check, &mut m1, &mut rows,
                    )
                    .unwrap();
                    assert_eq!((c0, &m0), (c1, &m1), "case {case} {region:?} off {offset}");
                    for (r, &c) in rows.iter().enumerate() {
                        let want = m0[r * rw..(r + 1) * rw].iter().map(|&v| u32::from(v)).sum();
                        assert_eq!(c, want, "case {case} row {r}");
                    }
                    assert_eq!(
                        steps::motion_bbox_in_rows(&m1, rw, rh, &rows).unwrap(),
                        bbox0,
                        "case {case}"
                    );
                    if check {
                        let half = (n as u64).div_ceil(2);
                        assert_eq!(
                            below < half && at_or_below >= half,
                            offset == median,
                            "case {case} {region:?}: offset {offset}, median {median}"
                        );
                    }
                }
            }
        }
    }
}

/// The box filter's running sums and the vectorised maximum equal the plain window sum
/// and the first maximum in scan order, on random sparse accumulators and radii.
#[test]
fn box_filter_and_argmax_equal_the_plain_ones() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..300 {
        let (w, h) = (rng.random_range(1..70usize), rng.random_range(1..70usize));
        let r = rng.random_range(0..5usize);
        let acc: Vec<u32> = (0..w * h)
            .map(|_| {
                if rng.random_range(0..4) == 0 {
                    rng.random_range(0..6)
                } else {
                    0
                }
            })
            .collect();
        // Buffers longer than the image, with stale values past it (the tracker's grow
        // and are reused across frames): they must not leak in.
        let mut acc = acc;
        acc.extend(std::iter::repeat_n(9, 3 * w));
        let (mut tmp, mut dst) = (vec![5; w * h + 3 * w], vec![5; w * h + 3 * w]);
        steps::box_filter(&acc, w, h, r, &mut tmp, &mut dst).unwrap();
        let dst = &dst[..w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = 0;
                for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                    for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                        s += acc[yy * w + xx];
                    }
                }
                assert_eq!(dst[y * w + x], s, "case {case} at ({x}, {y})");
            }
        }
        let best = dst.iter().copied().max().unwrap_or(0);
        let got = steps::argmax(dst, w, h, 2 * r + 1);
        if best == 0 {
            assert_eq!(got, None, "case {case}");
        } else {
            let i = dst.iter().position(|&v| v == best).unwrap();
            let (bx, by) = (i % w, i / w);
            let t = 2 * r + 1;
            let (mut sx, mut sy, mut k) = (0, 0, 0);
            for y in by..(by + t + 1).min(h) {
                for x in bx.saturating_sub(t)..(bx + t + 1).min(w) {
                    if dst[y * w + x] == best {
                        (sx, sy, k) = (sx + x, sy + y, k + 1);
                    }
                }
            }
            let want = (sx as f64 / k as f64, sy as f64 / k as f64, best);
            assert_eq!(got, Some(want), "case {case}");
        }
    }
}

/// The LoG's tap-by-tap interior loop gives, bit for bit, the per-pixel sum with the
/// border replicated (the plain form of `laplacian_of_gaussian`), on random images,
/// σ and work rectangles.
#[test]
fn log_interior_loop_equals_the_per_pixel_sum() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for case in 0..200 {
        let (w, h) = (rng.random_range(1..90usize), rng.random_range(1..60usize));
        let src: Vec<f32> = (0..w * h)
            .map(|_| rng.random_range(0..120) as f32)
            .collect();
        let sigma = [0.8, 1.5, 2.2][case % 3];
        let kernel = LogKernel::new(sigma).unwrap();
        let x0 = rng.random_range(0..w as u32);
        let y0 = rng.random_range(0..h as u32);
        let work = Rect {
            x0,
            y0,
            width: rng.random_range(1..=w as u32 - x0),
            height: rng.random_range(1..=h as u32 - y0),
        };
        let tw = steps::log_tmp_width(work, w, &kernel);
        let (mut ta, mut tb) = (
            vec![0.0; tw * work.height as usize],
            vec![0.0; tw * work.height as usize],
        );
        let mut dst = vec![0.0; work.len()];
        steps::laplacian_of_gaussian(&src, w, h, work, &kernel, &mut ta, &mut tb, &mut dst)
            .unwrap();
        // The plain form: the same vertical pass, then per pixel the taps in order.
        let (g, g2) = kernel.taps();
        let k = kernel.radius();
        let ex0 = (work.x0 as usize).saturating_sub(k);
        let (rw, rh) = (work.width as usize, work.height as usize);
        for r in 0..rh {
            let y = work.y0 as usize + r;
            let (mut a, mut b) = (vec![0.0f32; tw], vec![0.0f32; tw]);
            for (j, (&wg, &wg2)) in g.iter().zip(g2).enumerate() {
                let sy = (y + j).saturating_sub(k).min(h - 1);
                for c in 0..tw {
                    let v = src[sy * w + ex0 + c];
                    a[c] += wg * v;
                    b[c] += wg2 * v;
                }
            }
            for c in 0..rw {
                let x = c + work.x0 as usize - ex0;
                let mut s = 0.0f32;
                for (i, (&wg, &wg2)) in g.iter().zip(g2).enumerate() {
                    let sx = (x + i).saturating_sub(k).min(tw - 1);
                    s += wg2 * a[sx] + wg * b[sx];
                }
                assert_eq!(
                    dst[r * rw + c].to_bits(),
                    s.to_bits(),
                    "case {case} at ({c}, {r})"
                );
            }
        }
    }
}
