//! What the throws of a batch share as their stages run, below every stage: the renderer
//! and camera A's tracker (`Rig`), one submission for all of them, the stopwatch stage a
//! render counts in, and what each throw gathers (`ThrowRun`: its clock, its log, camera
//! A's frames rendered up front); where a frame asks the gantry for the gripper
//! (`GripperPath`).

use catchbench_camera::Frame;
use catchbench_predict::PixelObservation;
use catchbench_render::{FrameRequest, Renderer};
use catchbench_scene::Scene;
use catchbench_vision::Tracker;

use super::timed;
use crate::BenchError;
use crate::record::{ObservationRow, StageTimes};

/// Which stage of a throw's stopwatch a render counts in.
pub(super) type Stage = fn(&mut StageTimes) -> &mut f64;

/// Camera A's renders.
pub(super) fn render_a(c: &mut StageTimes) -> &mut f64 {
    &mut c.render_a_s
}

/// Camera B's renders and its detector.
pub(super) fn render_b(c: &mut StageTimes) -> &mut f64 {
    &mut c.render_b_s
}

/// What one throw of a batch gathers as its stages run: the stopwatch of its stages,
/// its log, and camera A's frames rendered for it up front.
#[derive(Default)]
pub(super) struct ThrowRun {
    pub(super) clock: StageTimes,
    pub(super) log: ThrowLog,
    pub(super) upfront: Upfront,
}

/// What the throws of a batch share: the renderer (both cameras) and camera A's tracker
/// (its buffers only: a detection depends on its frame, background, hint and seed).
pub(super) struct Rig<'r> {
    pub(super) scene: &'r Scene,
    pub(super) renderer: &'r mut Renderer,
    pub(super) tracker: Tracker,
}

impl Rig<'_> {
    /// Renders each throw's `requests` (one list per throw of `runs`, empty for a throw
    /// with nothing to render) in one submission, and gives each throw its frames back in
    /// its order. The submission's time and readback go to `stage` of each throw's
    /// clock, shared by the pixels rendered for it.
    pub(super) fn render_shared(
        &mut self,
        runs: &mut [ThrowRun],
        requests: Vec<Vec<FrameRequest>>,
        stage: Stage,
    ) -> Result<Vec<Vec<Frame>>, BenchError> {
        let counts: Vec<usize> = requests.iter().map(Vec::len).collect();
        let pixels: Vec<f64> = requests
            .iter()
            .map(|r| r.iter().map(|q| q.roi.len() as f64).sum())
            .collect();
        let all: Vec<FrameRequest> = requests.into_iter().flatten().collect();
        if all.is_empty() {
            return Ok(counts.iter().map(|_| Vec::new()).collect());
        }
        let readback_before = self.renderer.total_timings().readback_s;
        let t0 = std::time::Instant::now();
        let frames = self.renderer.render(&all)?;
        let secs = t0.elapsed().as_secs_f64();
        let readback_s = self.renderer.total_timings().readback_s - readback_before;
        if frames.len() != all.len() {
            return Err(BenchError::Scene {
                scene: self.scene.name.clone(),
                reason: format!(
                    "the renderer returned {} frames for {} requests",
                    frames.len(),
                    all.len()
                ),
            });
        }
        let total_px: f64 = pixels.iter().sum::<f64>().max(1.0);
        let mut frames = frames.into_iter();
        let mut out = Vec::with_capacity(counts.len());
        for ((run, n), px) in runs.iter_mut().zip(counts).zip(pixels) {
            let share = px / total_px;
            *stage(&mut run.clock) += share * secs;
            run.clock.readback_s += share * readback_s;
            out.push(frames.by_ref().take(n).collect());
        }
        Ok(out)
    }
}

/// What a throw of a batch asks camera A's renderer for at a stage (a frame of each
/// lane, a triggered shot), its requests taken out when they are rendered.
pub(super) trait AsksFrames {
    /// The requests, taken out.
    fn take_requests(&mut self) -> Vec<FrameRequest>;
}

impl Rig<'_> {
    /// Camera A's renders that each throw of `runs` asks for (none where `asked` has
    /// none), in one submission.
    pub(super) fn render_asked<A: AsksFrames>(
        &mut self,
        runs: &mut [ThrowRun],
        asked: &mut [Option<A>],
    ) -> Result<Vec<Vec<Frame>>, BenchError> {
        let requests = asked
            .iter_mut()
            .map(|a| a.as_mut().map_or_else(Vec::new, AsksFrames::take_requests))
            .collect();
        self.render_shared(runs, requests, render_a)
    }
}

/// `f`'s renders for one throw alone, timed on `stage` of its clock (their readback too).
pub(super) fn render_alone<T>(
    renderer: &mut Renderer,
    clock: &mut StageTimes,
    stage: Stage,
    f: impl FnOnce(&mut Renderer) -> T,
) -> T {
    let readback_before = renderer.total_timings().readback_s;
    let out = timed(stage(clock), || f(renderer));
    clock.readback_s += renderer.total_timings().readback_s - readback_before;
    out
}

/// The throw's record of what the cameras saw (ground truth beside it), and its frames
/// when they are kept.
#[derive(Default)]
pub(super) struct ThrowLog {
    pub(super) observations: Vec<ObservationRow>,
    pub(super) frames: Vec<Frame>,
}

/// Camera A's frames rendered before tracking starts (full-frame mode only: window mode
/// crops a background per frame and renders each frame as it is tracked).
#[derive(Default)]
pub(super) struct Upfront {
    /// Camera A's background.
    pub(super) background: Option<Frame>,
    /// Camera A's frames in time order (taken as they are tracked).
    pub(super) a_frames: Vec<Option<Frame>>,
}

/// Where the gripper is in camera A's frame at a time, given the detections tracked so
/// far (the gantry's plans follow them) and the stage clock.
pub(super) type GripperPath<'p> =
    dyn FnMut(f64, &[PixelObservation], &mut StageTimes) -> Option<[f64; 3]> + 'p;
