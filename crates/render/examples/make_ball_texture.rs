//! Generates `assets/tennis_ball.png`, the ball's equirectangular grey albedo texture.
//!
//! Run with `cargo run -p catchbench-render --example make_ball_texture`; the output is
//! committed and embedded into the renderer with `include_bytes!`, so this only needs
//! rerunning when the look of the ball should change. The output is deterministic.
//!
//! Layout: column `i` is longitude `(i + 0.5) / W * 2 pi - pi` (body-frame `atan2(y, x)`),
//! row `j` is latitude `pi / 2 - (j + 0.5) / H * pi` (body-frame `asin(z)`), so the top
//! row is the body's +Z pole. Values are albedo * 255.
//!
//! The seam is the classic tennis-ball curve on the unit sphere,
//! `(a cos t + b cos 3t, a sin t - b sin 3t, 2 sqrt(ab) sin 2t)` with `a + b = 1`,
//! which lies exactly on the sphere. The felt is bright (albedo ~0.85 with a fine fuzz),
//! the seam band is darker (~0.62) so that rotation is visible without breaking the
//! silhouette against a darker background.

use std::f64::consts::PI;

/// Texture width in texels (longitude).
const WIDTH: u32 = 256;
/// Texture height in texels (latitude).
const HEIGHT: u32 = 128;
/// Seam curve shape parameter `b` (`a = 1 - b`); 0.3 looks like a tennis ball.
const SEAM_B: f64 = 0.3;
/// Half width of the seam band, radians on the ball (about 2 mm on a 33 mm radius).
const SEAM_HALF_WIDTH_RAD: f64 = 0.055;
/// Width of the soft transition at the seam's edge, radians.
const SEAM_EDGE_RAD: f64 = 0.02;
/// Mean felt albedo.
const FELT_ALBEDO: f64 = 0.85;
/// Seam albedo.
const SEAM_ALBEDO: f64 = 0.62;
/// Peak-to-peak amplitude of the felt's fuzz.
const FUZZ_AMPLITUDE: f64 = 0.06;

fn hash(mut x: u32) -> u32 {
    x = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let w = ((x >> ((x >> 28) + 4)) ^ x).wrapping_mul(277_803_737);
    (w >> 22) ^ w
}

fn unit_hash(i: u32, j: u32) -> f64 {
    f64::from(hash(i ^ hash(j.wrapping_add(0x9e37_79b9)))) / f64::from(u32::MAX)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = 1.0 - SEAM_B;
    let b = SEAM_B;
    let c = 2.0 * (a * b).sqrt();
    let seam: Vec<[f64; 3]> = (0..2048)
        .map(|k| {
            let t = f64::from(k) / 2048.0 * 2.0 * PI;
            [
                a * t.cos() + b * (3.0 * t).cos(),
                a * t.sin() - b * (3.0 * t).sin(),
                c * (2.0 * t).sin(),
            ]
        })
        .collect();
    let mut img = image::GrayImage::new(WIDTH, HEIGHT);
    for j in 0..HEIGHT {
        let lat = PI / 2.0 - (f64::from(j) + 0.5) / f64::from(HEIGHT) * PI;
        for i in 0..WIDTH {
            let lon = (f64::from(i) + 0.5) / f64::from(WIDTH) * 2.0 * PI - PI;
            let p = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()];
            let max_dot = seam
                .iter()
                .map(|s| p[0] * s[0] + p[1] * s[1] + p[2] * s[2])
                .fold(-1.0_f64, f64::max);
            let dist = max_dot.clamp(-1.0, 1.0).acos();
            // 1 inside the seam band, 0 on the felt, smooth in between.
            let x = ((SEAM_HALF_WIDTH_RAD + SEAM_EDGE_RAD - dist) / SEAM_EDGE_RAD).clamp(0.0, 1.0);
            let seam_weight = x * x * (3.0 - 2.0 * x);
            // Fuzz: fine per-texel noise plus a coarser blotch (8x8 texel cells).
            let fine = unit_hash(i, j) - 0.5;
            let coarse = unit_hash(i / 8 + 1000, j / 8 + 1000) - 0.5;
            let felt = FELT_ALBEDO + FUZZ_AMPLITUDE * (0.6 * fine + 0.4 * coarse);
            let albedo = felt * (1.0 - seam_weight) + SEAM_ALBEDO * seam_weight;
            let v = (albedo * 255.0).round().clamp(0.0, 255.0) as u8;
            img.put_pixel(i, j, image::Luma([v]));
        }
    }
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/tennis_ball.png");
    img.save(&path)?;
    println!("wrote {}", path.display());
    Ok(())
}
