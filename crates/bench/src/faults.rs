//! Faults of the real set-up that act on camera A's light (a step of the lighting, a
//! flicker), and the fault events of a throw (the `blame` module blames misses on them).

use catchbench_render::SensorModel;
use catchbench_scene::{CameraSpec, Scene};
use rand::RngExt;
use serde::Serialize;

use catchbench_study::{Stream, stream};

/// The light camera A's scene gets during one throw: steady, or a step at a drawn time,
/// or a flicker of a drawn phase, or both.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Lighting {
    step: Option<LightStep>,
    flicker: Option<Flicker>,
}

/// A step of the lighting at `t_s`: the light times `gain`, every pixel `offset_dn` up.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LightStep {
    t_s: f64,
    gain: f64,
    offset_dn: f64,
}

/// The light modulated by `1 + amplitude sin(omega t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Flicker {
    amplitude: f64,
    omega_rad_s: f64,
    phase_rad: f64,
}

impl Lighting {
    /// Throw `seed`'s lighting: three draws of its own stream, in a fixed order (whether
    /// the step happens, when, the flicker's phase), made only where the scene sets a
    /// lighting fault, so that switching one on changes no other draw. The step falls
    /// uniformly between release and the nominal passage.
    pub(crate) fn draw(scene: &Scene, seed: u64) -> Self {
        let a = &scene.cameras.a;
        let p_step = a.light_step_probability.unwrap_or(0.0);
        let amplitude = a.light_flicker_amplitude.unwrap_or(0.0);
        if p_step <= 0.0 && amplitude <= 0.0 {
            return Self::default();
        }
        let mut rng = stream(seed, Stream::Lighting);
        let [happens, when, phase]: [f64; 3] = std::array::from_fn(|_| rng.random());
        let t0 = scene.launcher.release_time_s;
        // A step that changes nothing is no event.
        let step = (happens < p_step && step_changes_light(a)).then(|| LightStep {
            t_s: t0 + when * scene.nominal_passage_lower_bound_s(),
            gain: a.light_step_gain.unwrap_or(1.0),
            offset_dn: a.light_step_offset_dn.unwrap_or(0.0),
        });
        let flicker = (amplitude > 0.0).then(|| Flicker {
            amplitude,
            omega_rad_s: std::f64::consts::TAU * a.light_flicker_hz.unwrap_or(100.0),
            phase_rad: std::f64::consts::TAU * phase,
        });
        Self { step, flicker }
    }

    /// When the lighting steps in this throw, s (none: it does not).
    pub(crate) fn step_time_s(&self) -> Option<f64> {
        self.step.map(|s| s.t_s)
    }

    /// The sensor of a frame exposed around `t_mid_s`: its radiance scale times the light
    /// averaged over the exposure, its black level raised by the offset for the share of
    /// the exposure after the step. Steady light leaves the sensor as it is.
    pub(crate) fn expose(&self, sensor: SensorModel, t_mid_s: f64) -> SensorModel {
        if self.step.is_none() && self.flicker.is_none() {
            return sensor;
        }
        let half = 0.5 * sensor.exposure_s.max(0.0);
        let (a, b) = (t_mid_s - half, t_mid_s + half);
        let (split, gain, offset_dn) = match self.step {
            Some(s) => (s.t_s.clamp(a, b), s.gain, s.offset_dn),
            None => (b, 1.0, 0.0),
        };
        let (light, after) = if b > a {
            let light =
                (self.light_integral(a, split) + gain * self.light_integral(split, b)) / (b - a);
            (light, (b - split) / (b - a))
        } else {
            let after = if self.step.is_some_and(|s| s.t_s <= t_mid_s) {
                1.0
            } else {
                0.0
            };
            (
                self.flicker_at(t_mid_s) * (1.0 + (gain - 1.0) * after),
                after,
            )
        };
        SensorModel {
            radiance_scale: sensor.radiance_scale * light,
            black_level_dn: sensor.black_level_dn + offset_dn * after,
            ..sensor
        }
    }

    /// The flicker's factor at `t_s` (1 without flicker).
    fn flicker_at(&self, t_s: f64) -> f64 {
        self.flicker.map_or(1.0, |f| {
            1.0 + f.amplitude * (f.omega_rad_s * t_s + f.phase_rad).sin()
        })
    }

    /// The integral of the flicker's factor from `a` to `b`, s.
    fn light_integral(&self, a: f64, b: f64) -> f64 {
        let Some(f) = self.flicker else {
            return b - a;
        };
        let cos = |t: f64| (f.omega_rad_s * t + f.phase_rad).cos();
        (b - a) - f.amplitude / f.omega_rad_s * (cos(b) - cos(a))
    }
}

/// Whether camera A's lighting step, when it comes, changes anything: a gain other
/// than 1 or an offset other than 0.
fn step_changes_light(a: &CameraSpec) -> bool {
    a.light_step_gain.is_some_and(|g| g != 1.0) || a.light_step_offset_dn.is_some_and(|d| d != 0.0)
}

/// Whether camera A has a lighting fault that can act: a step that changes the light or
/// the level, with a probability above 0, or a flicker (a budget source then).
pub(crate) fn lighting_fault_set(a: &CameraSpec) -> bool {
    a.light_step_probability.is_some_and(|p| p > 0.0) && step_changes_light(a)
        || a.light_flicker_amplitude.is_some_and(|x| x > 0.0)
}

/// The fault events of one throw that a miss may be blamed on, in the order they are
/// tried.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FaultEvents {
    /// Camera A's frames lost on the way to the PC.
    pub frames_lost: usize,
    /// Light-barrier edges that came late.
    pub late_edges: usize,
    /// The lighting's step, s, when it came before camera A's last frame.
    pub light_step_s: Option<f64>,
    /// Camera A's frames (of this estimator's) in which the ball's centre was behind the
    /// gripper, as the true camera saw them.
    #[serde(skip_serializing_if = "is_zero")]
    pub frames_hidden: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl FaultEvents {
    /// Whether nothing happened.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(step: Option<LightStep>, flicker: Option<Flicker>) -> Lighting {
        Lighting { step, flicker }
    }

    /// The default sensor with a 1 ms exposure.
    fn sensor() -> SensorModel {
        SensorModel {
            exposure_s: 1e-3,
            ..SensorModel::default()
        }
    }

    #[test]
    fn steady_light_leaves_the_sensor_as_it_is() {
        assert_eq!(Lighting::default().expose(sensor(), 0.1), sensor());
    }

    #[test]
    fn a_step_inside_the_exposure_counts_for_its_share() {
        let step = LightStep {
            t_s: 0.1 + 0.25e-3,
            gain: 0.5,
            offset_dn: 8.0,
        };
        let l = lit(Some(step), None);
        // A quarter of the 1 ms exposure after the step: light 0.75 + 0.25 * 0.5.
        let s = l.expose(sensor(), 0.1);
        assert!((s.radiance_scale / sensor().radiance_scale - 0.875).abs() < 1e-12);
        assert!((s.black_level_dn - (5.0 + 0.25 * 8.0)).abs() < 1e-12);
        // Wholly before and wholly after.
        assert_eq!(l.expose(sensor(), 0.09), sensor());
        let after = l.expose(sensor(), 0.11);
        assert!((after.radiance_scale / sensor().radiance_scale - 0.5).abs() < 1e-12);
        assert!((after.black_level_dn - 13.0).abs() < 1e-12);
    }

    #[test]
    fn the_flicker_is_averaged_over_the_exposure() {
        // 100 Hz, 20 %: the mean over an exposure T centred on t is
        // 1 + A sinc(pi f T) sin(omega t + phase), against a fine midpoint sum.
        let f = Flicker {
            amplitude: 0.2,
            omega_rad_s: std::f64::consts::TAU * 100.0,
            phase_rad: 0.3,
        };
        let l = lit(None, Some(f));
        for t in [0.0, 0.0013, 0.0042, 0.1337] {
            let got = l.expose(sensor(), t).radiance_scale / sensor().radiance_scale;
            let n = 10_000;
            let sum: f64 = (0..n)
                .map(|k| {
                    let tk = t - 0.5e-3 + (k as f64 + 0.5) * 1e-3 / n as f64;
                    l.flicker_at(tk)
                })
                .sum();
            assert!((got - sum / n as f64).abs() < 1e-9, "{got} at {t}");
            let x = std::f64::consts::PI * 100.0 * 1e-3;
            let closed = 1.0 + 0.2 * x.sin() / x * (f.omega_rad_s * t + 0.3).sin();
            assert!((got - closed).abs() < 1e-12);
        }
    }
}
