//! The sensor model: electrons from radiance, shot and read noise, gain, 8-bit output.

/// Photo-electric conversion and noise of a monochrome CMOS sensor (SI units in names).
///
/// Per pixel: `e = min(L * v * radiance_scale * exposure_s, full_well_e)` with `L` the
/// mean scene radiance over the pixel and the exposure, `v = 1 - vignetting * (1 - cos^4
/// theta)` the vignetting factor for the ray's angle `theta` to the optical axis. With
/// noise, `e += sqrt(e) n1 + read_noise_e n2` (Gaussian approximation of Poisson shot
/// noise plus Gaussian read noise, `n1, n2 ~ N(0, 1)`). Then
/// `DN = clamp(round(black_level_dn + gain_dn_per_e * e), 0, 255)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Exposure time, seconds.
    pub exposure_s: f64,
    /// Full-well capacity, electrons.
    pub full_well_e: f64,
    /// Read noise standard deviation, electrons.
    pub read_noise_e: f64,
    /// Conversion gain, DN per electron.
    pub gain_dn_per_e: f64,
    /// Black level (offset), DN.
    pub black_level_dn: f64,
    /// Electrons per unit radiance per second of exposure.
    pub radiance_scale: f64,
    /// cos^4 vignetting strength, 0 (none) to 1 (full natural vignetting).
    pub vignetting: f64,
    /// Shot and read noise on (off: only quantisation).
    pub noise: bool,
}

impl Default for SensorModel {
    /// 0.5 ms exposure; radiance 1 (a white surface facing the default key light) gives
    /// 8000 e- (80 % of the 10 000 e- full well) and 5 + 0.025 * 8000 = 205 DN.
    fn default() -> Self {
        Self {
            exposure_s: 0.5e-3,
            full_well_e: 10_000.0,
            read_noise_e: 12.0,
            gain_dn_per_e: 0.025,
            black_level_dn: 5.0,
            radiance_scale: 1.6e7,
            vignetting: 0.0,
            noise: true,
        }
    }
}

impl SensorModel {
    /// Mean electrons for a pixel of radiance `radiance` on the optical axis.
    pub fn electrons(&self, radiance: f64) -> f64 {
        (radiance * self.radiance_scale * self.exposure_s).min(self.full_well_e)
    }

    /// Expected DN (before clamping) for `radiance` on the optical axis.
    pub fn mean_dn(&self, radiance: f64) -> f64 {
        self.black_level_dn + self.gain_dn_per_e * self.electrons(radiance)
    }

    /// Expected DN variance for `radiance` on the optical axis with noise on, including
    /// the 1/12 DN^2 of uniform quantisation.
    pub fn variance_dn2(&self, radiance: f64) -> f64 {
        let e = self.electrons(radiance);
        let noise = if self.noise {
            self.gain_dn_per_e * self.gain_dn_per_e * (e + self.read_noise_e * self.read_noise_e)
        } else {
            0.0
        };
        noise + 1.0 / 12.0
    }
}
