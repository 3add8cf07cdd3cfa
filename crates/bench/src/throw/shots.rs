//! Camera A's render requests (`CameraAShots`: one place for what a frame of camera A
//! shows), the frames rendered before tracking, and the tracker's windows.

use catchbench_camera::{Camera, Frame, Roi};
use catchbench_physics::Flight;
use catchbench_render::{BallExposure, Disc, FrameRequest, SensorModel, gripper_window};
use catchbench_scene::{GantryPolicy, Scene, SensorSpec};
use catchbench_vision::Hint;

use super::ThrowStages;
use super::rig::Upfront;
use super::track::FrameK;
use crate::BenchError;
use crate::faults::Lighting;
use crate::setup::{ball_exposure, gripper_disc, sensor_model};

/// The tracker's search window around a hint, clipped to the sensor: exactly the
/// pixels `Tracker::detect` reads when given this hint.
fn tracker_window(center: [f64; 2], half_px: u32, width: u32, height: u32) -> Option<Roi> {
    let hs = f64::from(half_px);
    // One pixel more on each side than the tracker's own rounding, to be safe.
    let x0 = (center[0] - hs).floor() - 1.0;
    let y0 = (center[1] - hs).floor() - 1.0;
    let x1 = (center[0] + hs).ceil() + 2.0;
    let y1 = (center[1] + hs).ceil() + 2.0;
    let x0 = x0.max(0.0);
    let y0 = y0.max(0.0);
    let x1 = x1.min(f64::from(width));
    let y1 = y1.min(f64::from(height));
    if !(x1 > x0 && y1 > y0) {
        return None;
    }
    Some(Roi {
        x0: x0 as u32,
        y0: y0 as u32,
        width: (x1 - x0) as u32,
        height: (y1 - y0) as u32,
    })
}

/// How one lane's frame k is had in window mode: rendered with its own background crop,
/// or from an earlier lane's with the same window (the lanes share the ball, the time
/// and the noise seed; only their grippers differ). Exact: outside where a gripper can
/// change a frame's pixels (`gripper_window`), the frame is the same without it, and a
/// part of a frame rendered alone is that part of the frame, byte for byte.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum LaneShot {
    /// Its background crop and frame, rendered.
    Own,
    /// Lane p's frame and crop: their grippers change nothing in the window.
    Copy(usize),
    /// Lane p's frame and crop, with the part where the two grippers can differ
    /// rendered again with this lane's gripper.
    Patch(usize, Roi),
}

/// `patch`'s pixels written over `frame`'s, where `patch`'s ROI lies inside `frame`'s.
fn paste(frame: &mut Frame, patch: &Frame) {
    let (f, p) = (frame.roi, patch.roi);
    let (dx, dy) = ((p.x0 - f.x0) as usize, (p.y0 - f.y0) as usize);
    let (fw, pw) = (f.width as usize, p.width as usize);
    for (row, src) in patch.pixels.chunks_exact(pw).enumerate() {
        let at = (dy + row) * fw + dx;
        frame.pixels[at..at + pw].copy_from_slice(src);
    }
}

/// Where the gripper waits until the command: its home at the gantry's centre. Frames
/// are rendered before the plan exists, so frames after the deadline (for the record
/// only) show it there too.
pub(crate) fn gripper_home(scene: &Scene) -> [f64; 3] {
    let [y, z] = scene.gantry.center_m;
    gripper_in_world(scene, catchbench_control::GantryState::at_rest(y, z))
}

/// Where the gripper really is when the gantry is at `s` (in its own coordinates): in
/// the gate plane, off by the gantry's registration to the world.
pub(crate) fn gripper_in_world(scene: &Scene, s: catchbench_control::GantryState) -> [f64; 3] {
    let [oy, oz] = scene.gantry.registration_offset_m();
    [scene.gate.x_m, s.y_m + oy, s.z_m + oz]
}

/// Camera A's render requests for one throw: the true camera and sensor, the ball over
/// each exposure, and the gripper where it waits (or none). One place for what a frame
/// of camera A shows; the loop, the range experiment and the snapshot ask it.
pub(crate) struct CameraAShots<'a> {
    pub(super) camera: Camera,
    sensor: SensorModel,
    sensor_spec: SensorSpec,
    flight: &'a Flight,
    gripper_center_m: Option<[f64; 3]>,
    lighting: Lighting,
    /// The gripper as the camera sees it (where it can change a frame's pixels).
    disc: Disc,
}

impl<'a> CameraAShots<'a> {
    /// Camera A of `scene` watching `flight`, the gripper at `gripper_center_m`.
    pub(crate) fn new(
        scene: &Scene,
        flight: &'a Flight,
        gripper_center_m: Option<[f64; 3]>,
    ) -> Self {
        let a = &scene.cameras.a;
        Self {
            camera: a.camera(),
            sensor: sensor_model(&a.sensor),
            sensor_spec: a.sensor,
            flight,
            gripper_center_m,
            lighting: Lighting::default(),
            disc: gripper_disc(scene),
        }
    }

    /// The same shots under a throw's lighting (a step, a flicker).
    pub(crate) fn lit_by(mut self, lighting: Lighting) -> Self {
        self.lighting = lighting;
        self
    }

    /// The same shots from another pose of the camera (a camera bumped after its
    /// calibration).
    pub(crate) fn seen_from(mut self, pose: catchbench_camera::Pose) -> Self {
        self.camera.pose = pose;
        self
    }

    /// The sensor's size, px.
    pub(crate) fn size_px(&self) -> (u32, u32) {
        let i = &self.camera.intrinsics;
        (i.width_px, i.height_px)
    }

    /// The whole sensor.
    pub(crate) fn full(&self) -> Roi {
        let (w, h) = self.size_px();
        Roi::full(w, h)
    }

    /// The frame at exposure mid-time `t_s` (the static scene only, without
    /// `with_ball`), its noise keyed by `noise_seed`, its pixels within `roi`.
    pub(crate) fn request(
        &self,
        t_s: f64,
        with_ball: bool,
        noise_seed: u64,
        roi: Roi,
    ) -> FrameRequest {
        self.request_with_gripper(t_s, with_ball, noise_seed, roi, self.gripper_center_m)
    }

    /// [`Self::request`] with the gripper at `gripper_center_m` in this frame (where the
    /// gantry has moved it).
    /// Where in `roi` frames with the gripper at `a` and at `b` can differ: the bounding
    /// box of the parts each gripper can change (`gripper_window`); `None`: nowhere.
    pub(super) fn grippers_differ(
        &self,
        roi: Roi,
        a: Option<[f64; 3]>,
        b: Option<[f64; 3]>,
    ) -> Option<Roi> {
        if a == b {
            return None;
        }
        let part =
            |g: Option<[f64; 3]>| g.and_then(|g| gripper_window(&self.camera, g, &self.disc, roi));
        match (part(a), part(b)) {
            (Some(x), Some(y)) => {
                let (x0, y0) = (x.x0.min(y.x0), x.y0.min(y.y0));
                let x1 = (x.x0 + x.width).max(y.x0 + y.width);
                let y1 = (x.y0 + x.height).max(y.y0 + y.height);
                Some(Roi {
                    x0,
                    y0,
                    width: x1 - x0,
                    height: y1 - y0,
                })
            }
            (x, y) => x.or(y),
        }
    }

    pub(crate) fn request_with_gripper(
        &self,
        t_s: f64,
        with_ball: bool,
        noise_seed: u64,
        roi: Roi,
        gripper_center_m: Option<[f64; 3]>,
    ) -> FrameRequest {
        FrameRequest {
            camera_name: "a".to_owned(),
            camera: self.camera,
            roi,
            t_mid_s: t_s,
            ball: if with_ball {
                ball_exposure(self.flight, t_s, &self.sensor_spec)
            } else {
                BallExposure::Absent
            },
            gripper_center_m,
            sensor: self.lighting.expose(self.sensor, t_s),
            noise_seed,
        }
    }

    /// The same shot without the gripper (camera A's triggered shot, as B's frames).
    pub(crate) fn without_gripper(&self) -> Self {
        Self {
            gripper_center_m: None,
            ..*self
        }
    }
}

impl ThrowStages<'_> {
    /// Camera A's frames rendered before tracking: in full-frame mode its background
    /// and, under `paper`, its frames (the gripper rests at home through the frames the
    /// policy uses; under `replan` it leaves with the first estimate, differently for
    /// each estimator, and under `oracle` at the launch: their frames are rendered as
    /// they are tracked). None in window mode.
    pub(super) fn upfront_requests(&self) -> Vec<FrameRequest> {
        let (s, shots) = (self.schedule, self.shots);
        if s.window_half_px.is_some() {
            return Vec::new();
        }
        let full = shots.full();
        let mut requests = vec![shots.request(s.t_launch_s, false, s.a_background_seed, full)];
        if self.scene.gantry.policy == GantryPolicy::Paper {
            requests.extend(
                s.a_times_s
                    .iter()
                    .zip(&s.a_frame_seeds)
                    .map(|(&t, &seed)| shots.request(t, true, seed, full)),
            );
        }
        requests
    }

    /// The frames of [`Self::upfront_requests`], rendered.
    pub(super) fn upfront(&self, frames: Vec<Frame>) -> Result<Upfront, BenchError> {
        if self.schedule.window_half_px.is_some() {
            return Ok(Upfront::default());
        }
        let mut frames = frames.into_iter();
        let background = frames
            .next()
            .ok_or_else(|| self.no_frame("the renderer returned no background frame".to_owned()))?;
        Ok(Upfront {
            background: Some(background),
            a_frames: frames.map(Some).collect(),
        })
    }

    /// What frame `k` at `t_s` needs rendered for each lane, the gripper where that lane
    /// has it: in full-frame mode the frame (unless the one rendered up front shows the
    /// same gripper); in window mode the background crop and the frame's, exactly the
    /// pixels a full frame's crop has (the sensor noise is keyed by sensor pixel), far
    /// fewer to render. The background is the set-up's before the throw, with the
    /// gripper at home.
    pub(super) fn camera_a_requests(
        &self,
        upfront: &mut Upfront,
        k: usize,
        t_s: f64,
        frame_seed: u64,
        hints: &[Option<Hint>],
        grippers: &[Option<[f64; 3]>],
    ) -> (Vec<Option<Frame>>, Vec<FrameRequest>, Vec<LaneShot>) {
        let shots = self.shots;
        let Some(half) = self.schedule.window_half_px else {
            let upfront_frame = upfront.a_frames.get_mut(k).and_then(Option::take);
            let mut requests = Vec::new();
            let ready = grippers
                .iter()
                .map(|&g| {
                    let ready = upfront_frame
                        .as_ref()
                        .filter(|_| shots.gripper_center_m == g)
                        .cloned();
                    if ready.is_none() {
                        requests.push(shots.request_with_gripper(
                            t_s,
                            true,
                            frame_seed,
                            shots.full(),
                            g,
                        ));
                    }
                    ready
                })
                .collect();
            return (ready, requests, Vec::new());
        };
        let mut requests = Vec::new();
        let mut plans = Vec::with_capacity(hints.len());
        let mut own: Vec<(usize, Roi)> = Vec::new();
        for (i, (hint, &g)) in hints.iter().zip(grippers).enumerate() {
            let roi = self.window(half, hint.as_ref());
            let plan = match own.iter().find(|(_, r)| *r == roi) {
                Some(&(p, _)) => match shots.grippers_differ(roi, grippers[p], g) {
                    Some(part) => LaneShot::Patch(p, part),
                    None => LaneShot::Copy(p),
                },
                None => {
                    own.push((i, roi));
                    LaneShot::Own
                }
            };
            match plan {
                LaneShot::Own => requests.extend([
                    shots.request(
                        self.schedule.t_launch_s,
                        false,
                        self.schedule.a_background_seed,
                        roi,
                    ),
                    shots.request_with_gripper(t_s, true, frame_seed, roi, g),
                ]),
                LaneShot::Patch(_, part) => {
                    requests.push(shots.request_with_gripper(t_s, true, frame_seed, part, g));
                }
                LaneShot::Copy(_) => {}
            }
            plans.push(plan);
        }
        (Vec::new(), requests, plans)
    }

    /// Each lane's frame of `frame` and, in window mode, its background crop, from
    /// `rendered` (the frames of its requests).
    pub(super) fn camera_a_shots(
        &self,
        frame: &mut FrameK,
        rendered: Vec<Frame>,
    ) -> Result<Vec<(Frame, Option<Frame>)>, BenchError> {
        let t_s = frame.t_s;
        let no_frame = || self.no_frame(format!("the renderer returned no frame for t = {t_s} s"));
        let mut rendered = rendered.into_iter();
        if self.schedule.window_half_px.is_none() {
            return std::mem::take(&mut frame.ready)
                .into_iter()
                .map(|f| {
                    f.or_else(|| rendered.next())
                        .map(|f| (f, None))
                        .ok_or_else(no_frame)
                })
                .collect();
        }
        let mut out: Vec<(Frame, Option<Frame>)> = Vec::with_capacity(frame.grippers.len());
        for plan in std::mem::take(&mut frame.lane_shots) {
            let shot = match plan {
                LaneShot::Own => {
                    let bg = rendered.next().ok_or_else(no_frame)?;
                    (rendered.next().ok_or_else(no_frame)?, Some(bg))
                }
                LaneShot::Copy(p) => out.get(p).cloned().ok_or_else(no_frame)?,
                LaneShot::Patch(p, _) => {
                    let (mut f, bg) = out.get(p).cloned().ok_or_else(no_frame)?;
                    paste(&mut f, &rendered.next().ok_or_else(no_frame)?);
                    (f, bg)
                }
            };
            out.push(shot);
        }
        if out.len() != frame.grippers.len() {
            return Err(no_frame());
        }
        Ok(out)
    }

    /// The tracker's window around the hint, else the whole sensor.
    pub(super) fn window(&self, half_px: u32, hint: Option<&Hint>) -> Roi {
        let (width, height) = self.shots.size_px();
        hint.and_then(|h| h.center_px)
            .and_then(|c| tracker_window(c, half_px, width, height))
            .unwrap_or_else(|| self.shots.full())
    }
}
