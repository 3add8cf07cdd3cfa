//! The pipeline's steps one by one, against closed forms.

#![allow(clippy::unwrap_used)] // test helpers outside #[test]: a failure should panic

use catchbench_camera::{Frame, Roi};
use catchbench_vision::VoteMode;
use catchbench_vision::refine::{Circle, kasa_fit, parabola_peak, robust_circle_fit};
use catchbench_vision::steps::{
    self, AccGeometry, LogKernel, Rect, argmax, box_filter, laplacian_of_gaussian, log_tmp_width,
    sample_points, sobel_at,
};

fn frame(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Frame {
    let mut px = Vec::new();
    for y in 0..h {
        for x in 0..w {
            px.push(f(x, y));
        }
    }
    Frame::new("t", 0.0, Roi::full(w, h), px).unwrap()
}

/// `b(|I − B − offset|)`: the difference, its threshold and the median offset.
#[test]
fn motion_and_offset() {
    let bg = frame(8, 8, |x, _| 50 + x as u8);
    let fr = frame(
        8,
        8,
        |x, y| if x == 3 && y == 4 { 10 } else { 60 + x as u8 },
    );
    let region = Rect {
        x0: 0,
        y0: 0,
        width: 8,
        height: 8,
    };
    assert_eq!(steps::background_offset_dn(&fr, &bg, region).unwrap(), 10);
    let (mut d, mut m) = (vec![0.0; 64], vec![0; 64]);
    let n = steps::motion(&fr, &bg, region, 10, 20.0, &mut d, &mut m).unwrap();
    assert_eq!(n, 1);
    assert_eq!(d[4 * 8 + 3], 53.0); // |10 − 53 − 10|
    assert_eq!(m[4 * 8 + 3], 1);
    assert_eq!(d[0], 0.0);
    // Too small a buffer is an error.
    assert!(steps::motion(&fr, &bg, region, 0, 20.0, &mut d[..10], &mut m).is_err());
}

/// The LoG kernels are normalised: a constant gives 0, a quadratic `a (x² + y²)` gives
/// `4a` everywhere away from the border.
#[test]
fn log_of_a_quadratic() {
    let k = LogKernel::new(1.5).unwrap();
    let (w, h) = (40usize, 30usize);
    let src: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 - 20.0, (i / w) as f32 - 15.0);
            0.5 * (x * x + y * y) + 7.0
        })
        .collect();
    let region = Rect {
        x0: 10,
        y0: 8,
        width: 20,
        height: 14,
    };
    let tw = log_tmp_width(region, w, &k);
    let (mut a, mut b, mut d) = (vec![0.0; tw * 14], vec![0.0; tw * 14], vec![0.0; 20 * 14]);
    laplacian_of_gaussian(&src, w, h, region, &k, &mut a, &mut b, &mut d).unwrap();
    for v in d {
        assert!((v - 2.0).abs() < 1e-3, "{v}");
    }
    assert!(LogKernel::new(0.0).is_err());
}

/// The sample is `ceil(fraction · n)` distinct points, the same for the same seed.
#[test]
fn sampling() {
    let pts: Vec<[u32; 2]> = (0..100).map(|i| [i, 0]).collect();
    let (mut a, mut b) = (pts.clone(), pts.clone());
    assert_eq!(sample_points(&mut a, 0.2, 5), 20);
    assert_eq!(sample_points(&mut b, 0.2, 5), 20);
    assert_eq!(a[..20], b[..20]);
    let mut c = pts.clone();
    sample_points(&mut c, 0.2, 6);
    assert_ne!(a[..20], c[..20]);
    let mut s = a[..20].to_vec();
    s.sort();
    s.dedup();
    assert_eq!(s.len(), 20);
}

/// Sobel on a ramp `3x − 2y` gives 8 × (3, −2).
#[test]
fn sobel_of_a_ramp() {
    let img: Vec<f32> = (0..25)
        .map(|i| 3.0 * (i % 5) as f32 - 2.0 * (i / 5) as f32)
        .collect();
    assert_eq!(sobel_at(&img, 5, 5, 2, 2), [24.0, -16.0]);
}

/// Points on a circle voting inwards along the gradient of a bright disc hit its
/// centre; the two-sided vote also hits the outer ring.
#[test]
fn votes_meet_at_the_centre() {
    let (w, h) = (41usize, 41usize);
    let img: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64 - 20.0, (i / w) as f64 - 20.0);
            (100.0 / (1.0 + (x.hypot(y) - 10.0).exp())) as f32
        })
        .collect();
    let pts: Vec<[u32; 2]> = (0..36)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 36.0;
            [
                (20.0 + 10.0 * a.cos()).round() as u32,
                (20.0 + 10.0 * a.sin()).round() as u32,
            ]
        })
        .collect();
    let geom = AccGeometry {
        width: w,
        height: h,
        pad: 0,
        origin: [0, 0],
    };
    for (mode, cast) in [(VoteMode::OneSided, 36), (VoteMode::TwoSided, 72)] {
        let mut acc = vec![0u32; w * h];
        let n = steps::vote(&pts, &img, w, h, 10.0, mode, &mut acc, geom).unwrap();
        assert_eq!(n, cast);
        let (mut tmp, mut boxed) = (vec![0; w * h], vec![0; w * h]);
        box_filter(&acc, w, h, 1, &mut tmp, &mut boxed).unwrap();
        let (x, y, v) = argmax(&boxed, w, h, 3).unwrap();
        assert_eq!((x, y), (20.0, 20.0));
        assert!(v >= 30, "{v}");
    }
}

/// A plateau of tied maxima is answered by its middle.
#[test]
fn argmax_plateau() {
    let mut acc = vec![0u32; 25];
    acc[2 * 5 + 1] = 4;
    acc[2 * 5 + 2] = 4;
    assert_eq!(argmax(&acc, 5, 5, 3), Some((1.5, 2.0, 4)));
    assert_eq!(argmax(&[0; 4], 2, 2, 1), None);
}

/// Circle fits recover a known circle from exact and trimmed points.
#[test]
fn circle_fits() {
    let mut pts: Vec<[f64; 2]> = (0..40)
        .map(|k| {
            let a = k as f64 * 0.157;
            [3.3 + 9.0 * a.cos(), -1.7 + 9.0 * a.sin()]
        })
        .collect();
    let c = kasa_fit(&pts).unwrap();
    assert!((c.x - 3.3).abs() < 1e-9 && (c.y + 1.7).abs() < 1e-9 && (c.r - 9.0).abs() < 1e-9);
    // Outliers are trimmed.
    pts.extend([[3.3, -1.7 + 4.0], [3.3 + 2.0, -1.7], [0.0, 0.0]]);
    let mut scratch = Vec::new();
    let Circle { x, y, r } = robust_circle_fit(&mut pts, &mut scratch).unwrap();
    assert!((x - 3.3).abs() < 1e-6 && (y + 1.7).abs() < 1e-6 && (r - 9.0).abs() < 1e-6);
    assert!((parabola_peak(1.0, 3.0, 2.0) - (0.5 * (1.0 - 2.0) / (1.0 - 6.0 + 2.0))).abs() < 1e-12);
}
