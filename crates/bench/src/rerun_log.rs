//! `throw --rerun FILE.rrd` (cargo feature `rerun`): a throw as a Rerun recording, on
//! the timeline `sim_time` (the scene's clock, s). Entities:
//! - `world/trajectory/true` (the whole flight, static) and `world/ball` (the ball at
//!   every physics step), `world/estimated` (the position each detection gives,
//!   eq. 5-12), `world/gripper` (the gripper at 1 ms) and `world/gripper_path`,
//!   `world/workspace` (the gate plane's workspace rectangle), `world/passage/true` and
//!   `world/passage/ESTIMATOR` (the predicted passage);
//! - `camera_a/image`, `camera_b/image` and `camera_a_shot/image` (the frames as the
//!   tracker saw them) with `.../detection` and `.../truth` (the detected and the true
//!   centre, pixels);
//! - `prediction/ESTIMATOR/{y,z}` with `{y,z}_minus_sigma` and `{y,z}_plus_sigma`: the
//!   estimator's prediction of the passage as each detection arrives, with its 1-sigma
//!   band, beside `prediction/true/{y,z}`;
//! - `verdict`: a text line per estimator at the passage.

use std::path::Path;

use catchbench_camera::Camera;
use catchbench_predict::{Measurements, PixelObservation};
use catchbench_render::GpuContext;
use catchbench_scene::Scene;

use crate::BenchError;
use crate::calibration::camera_a_for_loop;
use crate::throw::{ObservationRow, ThrowOutcome};
use catchbench_recorded::RecordedError;
use catchbench_recorded::registry::EstimatorRegistry;

/// The recording's timeline.
pub const RERUN_TIMELINE: &str = "sim_time";

/// Writes the Rerun recording of `outcome` (a throw of `scene`, with its frames kept)
/// to `path`.
pub fn write_rerun(
    path: &Path,
    scene: &Scene,
    outcome: &ThrowOutcome,
    ctx: &GpuContext,
) -> Result<(), BenchError> {
    let rr_err = |e: &dyn std::fmt::Display| {
        BenchError::from(RecordedError::Io {
            path: path.to_owned(),
            source: std::io::Error::other(e.to_string()),
        })
    };
    let rec = rerun::RecordingStreamBuilder::new("catchbench")
        .save(path)
        .map_err(|e| rr_err(&e))?;
    let log = Log { rec: &rec };
    log.world(scene, outcome).map_err(|e| rr_err(&e))?;
    log.frames(outcome).map_err(|e| rr_err(&e))?;
    let camera = camera_a_for_loop(scene, ctx)?;
    log.predictions(scene, outcome, &camera)
        .map_err(|e| rr_err(&e))?;
    log.verdicts(outcome).map_err(|e| rr_err(&e))?;
    rec.flush_blocking().map_err(|e| rr_err(&e))?;
    Ok(())
}

struct Log<'r> {
    rec: &'r rerun::RecordingStream,
}

type Logged = Result<(), rerun::RecordingStreamError>;

fn f32s(p: [f64; 3]) -> [f32; 3] {
    p.map(|v| v as f32)
}

impl Log<'_> {
    fn at(&self, t_s: f64) {
        self.rec.set_duration_secs(RERUN_TIMELINE, t_s);
    }

    /// The flight, the gripper, the workspace and the passages.
    fn world(&self, scene: &Scene, o: &ThrowOutcome) -> Logged {
        let x_gate = scene.gate.x_m;
        let flight: Vec<[f32; 3]> = o.trajectory.iter().map(|s| f32s(s.position_m)).collect();
        self.rec.log_static(
            "world/trajectory/true",
            &rerun::LineStrips3D::new([flight]).with_colors([rerun::Color::from_rgb(220, 40, 40)]),
        )?;
        let g = &scene.gantry;
        let (cy, cz, hy, hz) = (
            g.center_m[0],
            g.center_m[1],
            0.5 * g.workspace_m[0],
            0.5 * g.workspace_m[1],
        );
        let corner = |sy: f64, sz: f64| f32s([x_gate, cy + sy * hy, cz + sz * hz]);
        self.rec.log_static(
            "world/workspace",
            &rerun::LineStrips3D::new([[
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
                corner(-1.0, -1.0),
            ]]),
        )?;
        let radius = scene.object.radius_m as f32;
        for s in &o.trajectory {
            self.at(s.t_s);
            self.rec.log(
                "world/ball",
                &rerun::Points3D::new([f32s(s.position_m)]).with_radii([radius]),
            )?;
        }
        let path: Vec<[f32; 3]> = o
            .gantry
            .iter()
            .map(|r| f32s([x_gate, r.state.y_m, r.state.z_m]))
            .collect();
        self.rec
            .log_static("world/gripper_path", &rerun::LineStrips3D::new([path]))?;
        let half_tol = (0.5 * g.gripper_tolerance_m) as f32;
        for r in &o.gantry {
            self.at(r.t_s);
            self.rec.log(
                "world/gripper",
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [f32s([x_gate, r.state.y_m, r.state.z_m])],
                    [[0.005, half_tol, half_tol]],
                ),
            )?;
        }
        for row in o.observations.iter().filter(|r| r.camera == "a") {
            if let Some(p) = row.est_m {
                self.at(row.t_s);
                self.rec
                    .log("world/estimated", &rerun::Points3D::new([f32s(p)]))?;
            }
        }
        if let Some(p) = o.record().and_then(|r| r.pass_true_m) {
            self.rec.log_static(
                "world/passage/true",
                &rerun::Points3D::new([f32s(p)]).with_labels(["true passage"]),
            )?;
        }
        for r in &o.records {
            if let Some(p) = r.pass_pred_m {
                self.rec.log_static(
                    format!("world/passage/{}", r.estimator),
                    &rerun::Points3D::new([f32s(p)]).with_labels([r.estimator.as_str()]),
                )?;
            }
        }
        Ok(())
    }

    /// Every kept frame at its exposure mid-time, with the detected and the true centre.
    fn frames(&self, o: &ThrowOutcome) -> Logged {
        for f in &o.frames {
            let entity = format!("camera_{}", f.camera);
            self.at(f.t_mid_s);
            self.rec.log(
                format!("{entity}/image"),
                &rerun::Image::from_l8(f.pixels.clone(), [f.roi.width, f.roi.height]),
            )?;
            let row = o
                .observations
                .iter()
                .find(|r| r.camera == f.camera && r.t_s == f.t_mid_s);
            let Some(row) = row else { continue };
            let local = |uv: [f64; 2]| {
                [
                    (uv[0] - f64::from(f.roi.x0)) as f32,
                    (uv[1] - f64::from(f.roi.y0)) as f32,
                ]
            };
            self.centres(&entity, row, local)?;
        }
        Ok(())
    }

    fn centres(
        &self,
        entity: &str,
        row: &ObservationRow,
        local: impl Fn([f64; 2]) -> [f32; 2],
    ) -> Logged {
        if let Some(uv) = row.uv_px {
            let r = row.radius_px.unwrap_or(3.0) as f32;
            self.rec.log(
                format!("{entity}/detection"),
                &rerun::Points2D::new([local(uv)])
                    .with_radii([r])
                    .with_colors([rerun::Color::from_rgb(40, 200, 40)]),
            )?;
        }
        if let Some(uv) = row.uv_true_px {
            self.rec.log(
                format!("{entity}/truth"),
                &rerun::Points2D::new([local(uv)])
                    .with_radii([1.5])
                    .with_colors([rerun::Color::from_rgb(220, 40, 40)]),
            )?;
        }
        Ok(())
    }

    /// Each estimator's prediction as each detection arrives (the loop's measurements,
    /// the calibrated camera), with its 1-sigma band, and the true passage beside it.
    fn predictions(&self, scene: &Scene, o: &ThrowOutcome, camera: &Camera) -> Logged {
        let names: Vec<String> = o.records.iter().map(|r| r.estimator.clone()).collect();
        let Ok(estimators) = EstimatorRegistry::builtin().make(&names, scene) else {
            return Ok(());
        };
        let inputs = &o.inputs;
        let truth = o.record().and_then(|r| r.pass_true_m);
        let min = scene.predictor.min_detections;
        for k in 0..inputs.detections.len() {
            let t_arrival = inputs.detections[k].t_s + inputs.latency_s;
            let seen: Vec<PixelObservation> = inputs.detections[..=k].to_vec();
            self.at(t_arrival);
            if let Some(p) = truth {
                self.scalar("prediction/true/y", p[1])?;
                self.scalar("prediction/true/z", p[2])?;
            }
            if seen.len() < min {
                continue;
            }
            let m = Measurements {
                t_launch_s: inputs.t_launch_s,
                v0_m_s: inputs.v0_m_s,
                detections: &seen,
                barrier_times_s: inputs.barrier_times_s,
            };
            for est in &estimators {
                let Ok(p) = est.predict(camera, &m) else {
                    continue;
                };
                let base = format!("prediction/{}", est.name());
                for (axis, v, sd) in [("y", p.y_m, p.sigma_y_m), ("z", p.z_m, p.sigma_z_m)] {
                    self.scalar(&format!("{base}/{axis}"), v)?;
                    if sd.is_finite() {
                        self.scalar(&format!("{base}/{axis}_minus_sigma"), v - sd)?;
                        self.scalar(&format!("{base}/{axis}_plus_sigma"), v + sd)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn scalar(&self, entity: &str, v: f64) -> Logged {
        self.rec.log(entity, &rerun::Scalars::new([v]))
    }

    /// One line per estimator at the passage: caught or missed, and why.
    fn verdicts(&self, o: &ThrowOutcome) -> Logged {
        for r in &o.records {
            self.at(r.t_pass_s.unwrap_or(r.command_time_s));
            let mm = |v: Option<f64>| {
                v.map_or_else(|| "n/a".to_owned(), |x| format!("{:+.1} mm", x * 1e3))
            };
            let (text, level) = if r.caught {
                (
                    format!("{}: caught", r.estimator),
                    rerun::TextLogLevel::INFO,
                )
            } else {
                (
                    format!(
                        "{}: missed ({})",
                        r.estimator,
                        r.miss_reason.map_or("unknown", |m| m.as_str())
                    ),
                    rerun::TextLogLevel::WARN,
                )
            };
            let g = r.gripper_err_m;
            let text = format!(
                "{text}; prediction error y {}, z {}; gripper error y {}, z {}",
                mm(r.err_y_m),
                mm(r.err_z_m),
                mm(g.map(|g| g[0])),
                mm(g.map(|g| g[1]))
            );
            self.rec
                .log("verdict", &rerun::TextLog::new(text).with_level(level))?;
        }
        Ok(())
    }
}
