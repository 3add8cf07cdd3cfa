//! Synthetic grey frames with known ground truth, for the tracker's tests and stats:
//! an anti-aliased (supersampled) disc at a sub-pixel centre over a textured
//! background, with optional shading, an occluding bar, a global brightness offset and
//! Gaussian noise from a seeded RNG.

use catchbench_camera::{Frame, Roi};
use rand::{Rng, RngExt};

/// Supersampling per axis for pixels cut by the disc's edge (64 samples: coverage to
/// 1/64, a centroid error far below 0.01 px over a whole circle).
pub const SUPERSAMPLE: usize = 8;

/// A smooth background texture: a mean plus four sinusoids of random direction, phase
/// and 12–60 px wavelength, in `mean ± amplitude` DN.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Row-major grey values, DN (not yet rounded).
    pub values: Vec<f32>,
}

impl Texture {
    /// A random texture.
    pub fn new<R: Rng + ?Sized>(
        width: u32,
        height: u32,
        mean_dn: f64,
        amplitude_dn: f64,
        rng: &mut R,
    ) -> Self {
        let waves: Vec<(f64, f64, f64)> = (0..4)
            .map(|_| {
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                let k = std::f64::consts::TAU / rng.random_range(12.0..60.0);
                let phase = rng.random_range(0.0..std::f64::consts::TAU);
                (k * angle.cos(), k * angle.sin(), phase)
            })
            .collect();
        let mut values = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let s: f64 = waves
                    .iter()
                    .map(|&(kx, ky, ph)| (kx * f64::from(x) + ky * f64::from(y) + ph).sin())
                    .sum();
                values.push((mean_dn + amplitude_dn * s / 4.0) as f32);
            }
        }
        Self {
            width,
            height,
            values,
        }
    }

    /// A flat background.
    pub fn uniform(width: u32, height: u32, dn: f64) -> Self {
        Self {
            width,
            height,
            values: vec![dn as f32; width as usize * height as usize],
        }
    }
}

/// The ball: a disc, brighter or darker than the background.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre (u, v), px, OpenCV convention (pixel i covers [i − ½, i + ½]).
    pub center_px: [f64; 2],
    /// Radius, px.
    pub radius_px: f64,
    /// Grey value at the centre, DN.
    pub dn: f64,
    /// Shading: grey value changes by this much from the centre to the right edge (and
    /// the opposite to the left), DN.
    pub shading_dn: f64,
}

/// A static vertical bar in front of the ball (also in the background frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Left edge, px (pixel edge coordinates: pixel i spans [i − ½, i + ½]).
    pub x0_px: f64,
    /// Right edge, px.
    pub x1_px: f64,
    /// Grey value, DN.
    pub dn: f64,
}

/// What a frame shows besides the texture.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scene {
    /// The ball, if any.
    pub disc: Option<Disc>,
    /// A static occluder in front of everything.
    pub bar: Option<Bar>,
    /// A global brightness offset added to every pixel, DN.
    pub offset_dn: f64,
    /// Standard deviation of additive Gaussian noise, DN.
    pub noise_sigma_dn: f64,
}

/// A standard normal deviate (Box–Muller).
pub fn gaussian<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The disc's mean grey value and coverage over the pixel centred at (x, y).
fn disc_pixel(d: &Disc, x: f64, y: f64) -> (f64, f64) {
    let (dx, dy) = (x - d.center_px[0], y - d.center_px[1]);
    let dist = dx.hypot(dy);
    let shade = |sx: f64| d.dn + d.shading_dn * (sx - d.center_px[0]) / d.radius_px;
    if dist <= d.radius_px - 0.75 {
        return (shade(x), 1.0);
    }
    if dist >= d.radius_px + 0.75 {
        return (0.0, 0.0);
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 0..SUPERSAMPLE {
        for i in 0..SUPERSAMPLE {
            let sx = x - 0.5 + (i as f64 + 0.5) / SUPERSAMPLE as f64;
            let sy = y - 0.5 + (j as f64 + 0.5) / SUPERSAMPLE as f64;
            if (sx - d.center_px[0]).hypot(sy - d.center_px[1]) <= d.radius_px {
                sum += shade(sx);
                n += 1;
            }
        }
    }
    if n == 0 {
        (0.0, 0.0)
    } else {
        (
            sum / n as f64,
            n as f64 / (SUPERSAMPLE * SUPERSAMPLE) as f64,
        )
    }
}

/// Renders the scene over the texture: full-texture row-major 8-bit pixels.
pub fn render<R: Rng + ?Sized>(texture: &Texture, scene: &Scene, rng: &mut R) -> Vec<u8> {
    let mut out = Vec::with_capacity(texture.values.len());
    for y in 0..texture.height as usize {
        for x in 0..texture.width as usize {
            let bg = f64::from(
                texture
                    .values
                    .get(y * texture.width as usize + x)
                    .copied()
                    .unwrap_or(0.0),
            );
            let (xf, yf) = (x as f64, y as f64);
            let mut v = bg;
            if let Some(d) = &scene.disc {
                let (dn, cov) = disc_pixel(d, xf, yf);
                v = v * (1.0 - cov) + dn * cov;
            }
            if let Some(b) = &scene.bar {
                let cov = ((xf + 0.5).min(b.x1_px) - (xf - 0.5).max(b.x0_px)).clamp(0.0, 1.0);
                v = v * (1.0 - cov) + b.dn * cov;
            }
            v += scene.offset_dn;
            if scene.noise_sigma_dn > 0.0 {
                v += scene.noise_sigma_dn * gaussian(rng);
            }
            out.push(v.round().clamp(0.0, 255.0) as u8);
        }
    }
    out
}

/// Cuts `roi` out of a full `width`-wide image into a frame (clipped to the image).
pub fn crop(pixels: &[u8], width: u32, roi: Roi, t_mid_s: f64) -> Frame {
    let mut out = Vec::with_capacity(roi.len());
    for y in roi.y0..roi.y0 + roi.height {
        let s = y as usize * width as usize + roi.x0 as usize;
        out.extend_from_slice(pixels.get(s..s + roi.width as usize).unwrap_or(&[]));
    }
    out.resize(roi.len(), 0);
    Frame {
        camera: "synthetic".to_owned(),
        t_mid_s,
        roi,
        pixels: out,
    }
}

/// Renders the scene as a full frame.
pub fn frame<R: Rng + ?Sized>(texture: &Texture, scene: &Scene, rng: &mut R) -> Frame {
    Frame {
        camera: "synthetic".to_owned(),
        t_mid_s: 0.0,
        roi: Roi::full(texture.width, texture.height),
        pixels: render(texture, scene, rng),
    }
}
