//! The renderer: two compute passes and one readback per batch.
//!
//! The static scene (everything but the ball and the gripper) does not change between the
//! frames of a camera, so its noise-free radiance (and each pixel ray's vignetting factor)
//! is traced once per camera pose into a cache on the device, in tiles of
//! [`TILE`](caches::TILE) x [`TILE`](caches::TILE) pixels as requests first need them (the
//! `background` pass). Each frame then re-traces the pixels inside the gripper's bounding
//! box with the gripper where that frame has it (the `gripper` pass) and those inside the
//! ball's bounding box whose rays can reach the ball (the `ball` pass), reads the cache for
//! the rest, and applies the sensor model (the `main` pass). The cached and re-traced
//! radiances are the very values the same pixel would get without a cache, so frames do not
//! depend on what was rendered before, on batching, on the ROI or on where the gripper was
//! in other frames.
//!
//! Here the renderer and a batch's one submission; in `layout.rs` what the shader reads
//! (the scene, each frame's and ball's parameters, where each frame's jobs and outputs
//! lie), in `bboxes.rs` the ball's and gripper's pixel boxes, in `caches.rs` the background
//! caches, in `buffers.rs` the pipelines and buffers.

use std::time::{Duration, Instant};

use bytemuck::Zeroable;
use catchbench_camera::Frame;

use crate::{FrameRequest, GpuContext, RenderError, SceneGeometry};
use buffers::{DATA_USAGE, STORAGE_IN, bind_group_layout, check_scope, make_buffer};
use caches::BgCache;
use layout::{
    BallGpu, Batch, FrameGpu, SceneGpu, ball_texture, batch_of, lay_jobs_end_to_end, scene_gpu,
};

mod bboxes;

pub use bboxes::gripper_window;
mod buffers;
mod caches;
mod layout;

pub use layout::{MAX_BALL_SAMPLES, MAX_BOXES};

/// Invocations per workgroup; each invocation of the main pass writes four pixels.
const WORKGROUP_SIZE: u32 = 64;
/// Longest wait for one batch before giving up, seconds (lavapipe: ~1 s per full frame).
const GPU_TIMEOUT_S: u64 = 300;

/// Wall-clock split of the last [`Renderer::render`] call, seconds (for profiling).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderTimings {
    /// CPU: validating the requests and building the GPU parameters.
    pub prepare_s: f64,
    /// Uploading the parameters, encoding and submitting.
    pub submit_s: f64,
    /// Waiting for the GPU (`poll` until the submission is done): the compute.
    pub wait_s: f64,
    /// Mapping the readback buffer and copying the frames out.
    pub readback_s: f64,
}

impl RenderTimings {
    /// Adds `other`'s times to these.
    pub fn add(&mut self, other: &RenderTimings) {
        self.prepare_s += other.prepare_s;
        self.submit_s += other.submit_s;
        self.wait_s += other.wait_s;
        self.readback_s += other.readback_s;
    }
}

/// Renders batches of frames of one static scene.
#[derive(Debug)]
pub struct Renderer {
    timings: RenderTimings,
    total: RenderTimings,
    ctx: GpuContext,
    pipeline: wgpu::ComputePipeline,
    bg_pipeline: wgpu::ComputePipeline,
    /// The ball pass: sampled, and swept (`FrameGpu::blur`).
    ball_pipelines: [wgpu::ComputePipeline; 2],
    grip_pipeline: wgpu::ComputePipeline,
    /// The gripper disc (its bounding box per frame).
    gripper: crate::Disc,
    layout: wgpu::BindGroupLayout,
    scene_buf: wgpu::Buffer,
    /// The ball texture's texels at the start of the data buffer (the caches follow).
    texel_count: u64,
    /// The texture, then the background caches.
    data_buf: wgpu::Buffer,
    caches: Vec<BgCache>,
    /// Pixels of the static scene traced into the caches so far.
    traced_px: u64,
    /// Counts `render` calls (the caches' LRU clock).
    batch: u64,
    frames_buf: wgpu::Buffer,
    balls_buf: wgpu::Buffer,
    out_buf: wgpu::Buffer,
    read_buf: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl Renderer {
    /// Builds the pipeline and uploads the static scene and the ball texture.
    pub fn new(ctx: &GpuContext, scene: &SceneGeometry) -> Result<Self, RenderError> {
        let device = &ctx.device;
        let (texels, tex_w, tex_h) = ball_texture()?;
        let scene_data = scene_gpu(scene, tex_w, tex_h)?;

        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("catchbench-render raycast"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../shader.wgsl").into()),
        });
        let layout = bind_group_layout(device);
        let [pipeline, bg_pipeline, sampled, swept, grip_pipeline] = buffers::pipelines(
            device,
            &layout,
            &module,
            [
                "main",
                "background",
                "ball_sampled",
                "ball_swept",
                "gripper",
            ],
        );
        let scene_buf = make_buffer(
            device,
            "scene",
            std::mem::size_of::<SceneGpu>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        ctx.queue
            .write_buffer(&scene_buf, 0, bytemuck::bytes_of(&scene_data));
        let data_buf = make_buffer(
            device,
            "texture and background caches",
            (texels.len() * 4) as u64,
            DATA_USAGE,
        );
        ctx.queue
            .write_buffer(&data_buf, 0, bytemuck::cast_slice(&texels));
        let frames_buf = make_buffer(
            device,
            "frames",
            16 * std::mem::size_of::<FrameGpu>() as u64,
            STORAGE_IN,
        );
        let balls_buf = make_buffer(
            device,
            "balls",
            256 * std::mem::size_of::<BallGpu>() as u64,
            STORAGE_IN,
        );
        let (out_buf, read_buf) = buffers::output_buffers(device, 1 << 20);
        let bind_group = Self::bind(
            device,
            &layout,
            [&scene_buf, &frames_buf, &balls_buf, &data_buf, &out_buf],
        );
        check_scope(validation, "building the pipeline")?;
        check_scope(oom, "building the pipeline")?;
        Ok(Self {
            timings: RenderTimings::default(),
            total: RenderTimings::default(),
            traced_px: 0,
            ctx: ctx.clone(),
            pipeline,
            bg_pipeline,
            ball_pipelines: [sampled, swept],
            grip_pipeline,
            gripper: scene.gripper,
            layout,
            scene_buf,
            texel_count: texels.len() as u64,
            data_buf,
            caches: Vec::new(),
            batch: 0,
            frames_buf,
            balls_buf,
            out_buf,
            read_buf,
            bind_group,
        })
    }

    /// The context the renderer draws with.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Where the time of the last [`Renderer::render`] call went.
    pub fn last_timings(&self) -> RenderTimings {
        self.timings
    }

    /// Where the time of every [`Renderer::render`] call so far went, summed.
    pub fn total_timings(&self) -> RenderTimings {
        self.total
    }

    /// Pixels of the static scene (the background caches) traced so far: each camera
    /// pose's pixels once, unless its cache had to be dropped.
    pub fn traced_background_px(&self) -> u64 {
        self.traced_px
    }

    /// Renders a batch of frames in one submission and one readback.
    ///
    /// Frames come back in request order, each with its request's camera name, `t_mid_s`
    /// and ROI. The same batch gives byte-identical frames on the same machine.
    pub fn render(&mut self, requests: &[FrameRequest]) -> Result<Vec<Frame>, RenderError> {
        let result = self.render_batch(requests);
        if result.is_err() {
            // The background passes may not have run: trace the caches again next time.
            self.caches.clear();
        }
        result
    }

    /// One batch: its parameters and jobs laid out, the background jobs claimed from the
    /// caches, one submission, one readback.
    fn render_batch(&mut self, requests: &[FrameRequest]) -> Result<Vec<Frame>, RenderError> {
        let t0 = Instant::now();
        let mut batch = batch_of(requests, &self.gripper)?;
        let out_bytes = batch.out_words * 4;
        let groups_x = batch.max_words.div_ceil(u64::from(WORKGROUP_SIZE));
        let limits = self.ctx.device.limits();
        let max_groups = u64::from(limits.max_compute_workgroups_per_dimension);
        if groups_x > max_groups
            || requests.len() as u64 > max_groups
            || out_bytes > limits.max_storage_buffer_binding_size
        {
            return Err(RenderError::BatchTooLarge {
                frames: requests.len(),
                bytes: out_bytes,
            });
        }
        let total_bytes = batch.pixel_words * 4;
        if total_bytes == 0 {
            return requests
                .iter()
                .map(|r| Ok(Frame::new(&r.camera_name, r.t_mid_s, r.roi, Vec::new())?))
                .collect();
        }
        if batch.balls.is_empty() {
            batch.balls.push(BallGpu::zeroed());
        }
        self.claim_background_jobs(&mut batch.frames, requests)?;
        batch.pass_px = lay_jobs_end_to_end(&mut batch.frames);
        self.ensure_capacity(
            std::mem::size_of_val(batch.frames.as_slice()) as u64,
            std::mem::size_of_val(batch.balls.as_slice()) as u64,
            out_bytes,
            0,
        );

        let device = &self.ctx.device;
        let t1 = Instant::now();
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let submission = self.submit(&batch, groups_x, max_groups, total_bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        let slice = self.read_buf.slice(..total_bytes);
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver only disappears if render() already returned with an error.
            let _ = tx.send(r);
        });
        let t2 = Instant::now();
        let mut t3 = t2;
        let result = check_scope(validation, "rendering")
            .and_then(|()| check_scope(oom, "rendering"))
            .and_then(|()| {
                Self::read_back(
                    device,
                    submission,
                    &rx,
                    slice,
                    requests,
                    &batch.word_ranges,
                    &mut t3,
                )
            });
        // Also cancels a pending map on the error paths, so the next batch can map again.
        self.read_buf.unmap();
        let t4 = Instant::now();
        self.timings = RenderTimings {
            prepare_s: (t1 - t0).as_secs_f64(),
            submit_s: (t2 - t1).as_secs_f64(),
            wait_s: (t3 - t2).as_secs_f64(),
            readback_s: (t4 - t3).as_secs_f64(),
        };
        self.total.add(&self.timings);
        result
    }

    /// Uploads the batch's parameters and submits its passes, then the copy of its
    /// `total_bytes` of pixels into the readback buffer.
    fn submit(
        &self,
        batch: &Batch,
        groups_x: u64,
        max_groups: u64,
        total_bytes: u64,
    ) -> wgpu::SubmissionIndex {
        let queue = &self.ctx.queue;
        queue.write_buffer(&self.frames_buf, 0, bytemuck::cast_slice(&batch.frames));
        queue.write_buffer(&self.balls_buf, 0, bytemuck::cast_slice(&batch.balls));
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("catchbench-render batch"),
            });
        // The background, gripper and ball passes run over all frames' jobs end to end
        // (striding where they are larger than the dispatch); each runs only when some
        // frame has pixels for it (and each ball method only when some frame uses it).
        let [bg_px, grip_px, ball_px] = batch.pass_px;
        let [sampled, swept] = batch.ball_methods;
        for (label, pipeline, px) in [
            ("background", &self.bg_pipeline, bg_px),
            ("gripper", &self.grip_pipeline, grip_px),
            (
                "ball sampled",
                &self.ball_pipelines[0],
                if sampled { ball_px } else { 0 },
            ),
            (
                "ball swept",
                &self.ball_pipelines[1],
                if swept { ball_px } else { 0 },
            ),
        ] {
            if px == 0 {
                continue;
            }
            let groups = px.div_ceil(u64::from(WORKGROUP_SIZE)).min(max_groups);
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(groups as u32, 1, 1);
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("raycast"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(groups_x as u32, batch.frames.len() as u32, 1);
        }
        encoder.copy_buffer_to_buffer(&self.out_buf, 0, &self.read_buf, 0, total_bytes);
        queue.submit([encoder.finish()])
    }

    /// Waits for `submission` and copies each frame's pixels out of the mapped `slice`;
    /// `waited` is set to when the GPU finished.
    fn read_back(
        device: &wgpu::Device,
        submission: wgpu::SubmissionIndex,
        rx: &std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
        slice: wgpu::BufferSlice<'_>,
        requests: &[FrameRequest],
        word_ranges: &[(u64, u64)],
        waited: &mut Instant,
    ) -> Result<Vec<Frame>, RenderError> {
        device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: Some(Duration::from_secs(GPU_TIMEOUT_S)),
            })
            .map_err(|source| RenderError::Poll { source })?;
        *waited = Instant::now();
        match rx.recv_timeout(Duration::from_secs(GPU_TIMEOUT_S)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(RenderError::BufferMap {
                    message: e.to_string(),
                });
            }
            Err(e) => {
                return Err(RenderError::BufferMap {
                    message: format!("map callback never ran: {e}"),
                });
            }
        }
        let view = slice
            .get_mapped_range()
            .map_err(|e| RenderError::BufferMap {
                message: e.to_string(),
            })?;
        let bytes: &[u8] = &view;
        let mut out = Vec::with_capacity(requests.len());
        for (req, &(offset, _)) in requests.iter().zip(word_ranges) {
            let start = (offset * 4) as usize;
            let pixels = bytes
                .get(start..start + req.roi.len())
                .ok_or_else(|| RenderError::BufferMap {
                    message: "readback shorter than the batch".to_owned(),
                })?
                .to_vec();
            out.push(Frame::new(&req.camera_name, req.t_mid_s, req.roi, pixels)?);
        }
        Ok(out)
    }
}
