//! Scene files: typed parameters, strict TOML loading, validation and `--set` overrides.
//!
//! Loading is strict: an unknown key, a wrong type or a value outside its physical
//! range is a [`SceneError`] that names the file, line, column and dotted field path
//! (or the `--set` flag that introduced it). Nothing here panics on any input.

mod error;
mod fleet;
mod inherit;
mod load;
mod overrides;
mod positions;
mod stages;
mod types;
mod validate;

/// The devices' own parameters (the physics stage's), as `[launcher.device_a]` and
/// `[launcher.device_b]` write them, and the physics stage's Table I objects.
pub use catchbench_physics::{DeviceA, DeviceB, ObjectKind};
pub use error::{Location, SceneError, SceneIssue};
pub use fleet::{SPREAD_REACH_SD, observer_camera};
pub use load::{load_camera, load_checked, load_scene, load_scene_str};
pub use overrides::{Override, parse_override};
pub use types::*;

impl Scene {
    /// From a frame of camera A's exposure mid-time until its detection reaches the
    /// predictor, s (exposure, readout of the rows read, transfer and tracking).
    pub fn camera_a_latency_s(&self) -> f64 {
        self.cameras.a.detection_latency_s(
            self.tracker.roi_half_size_px,
            self.predictor.processing_latency_s,
        )
    }

    /// The `"replan"` policy's margin, s: `gantry.replan_margin_s`, else one frame period
    /// of camera A.
    pub fn replan_margin_s(&self) -> f64 {
        self.gantry
            .replan_margin_s
            .unwrap_or(1.0 / self.cameras.a.fps)
    }

    /// The passage expected of the nominal throw without air, s after release: the
    /// gate's distance over the nominal horizontal speed (drag only delays it).
    pub fn nominal_passage_lower_bound_s(&self) -> f64 {
        let l = &self.launcher;
        let vx = l.speed_m_s * l.elevation_rad.cos() * l.azimuth_rad.cos();
        (self.gate.x_m - l.release_point_m[0]) / vx
    }

    /// Switches every stochastic source off, giving the nominal throw (`--ideal`).
    ///
    /// Launch scatter, release-time jitter, drag-coefficient scatter, turbulence, barrier
    /// timer jitter and faults, and sensor noise go; quantisation (pixels, timer ticks) stays.
    pub fn idealize(&mut self) {
        let l = &mut self.launcher;
        l.speed_sd_m_s = 0.0;
        l.elevation_sd_rad = 0.0;
        l.azimuth_sd_rad = 0.0;
        l.release_time_sd_s = 0.0;
        l.device_a = l.device_a.map(DeviceA::without_scatter);
        l.device_b = l.device_b.map(DeviceB::without_scatter);
        self.air.drag_coefficient_sd = 0.0;
        self.air.turbulence = false;
        self.barriers.timer_jitter_sd_s = 0.0;
        self.barriers.fault_probability = 0.0;
        self.barriers.late_edge_probability = None;
        self.cameras.a.sensor.noise = false;
        self.tracker.centre_noise_px = None;
        self.cameras.a.drop_probability = None;
        self.cameras.a.timestamp_jitter_sd_s = None;
        self.cameras.a.bump_sd_deg = None;
        self.cameras.a.bump_sd_mm = None;
        self.cameras.a.bump_deg = None;
        self.cameras.a.bump_mm = None;
        self.gantry.registration_offset_y_m = None;
        self.gantry.registration_offset_z_m = None;
        self.barriers.spacing_error_m = None;
        self.cameras.a.light_step_probability = None;
        self.cameras.a.light_flicker_amplitude = None;
        if let Some(b) = self.cameras.b.as_mut() {
            b.sensor.noise = false;
        }
    }

    /// The resolved scene as TOML, for `catchbench check`.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        toml::to_string_pretty(self).map_err(|e| SceneError::Serialize {
            message: e.to_string(),
        })
    }
}
