//! The GPU objects: the shader's bind group layout and pipelines, the buffers (made,
//! bound and grown), and wgpu's error scopes as errors.

use super::Renderer;
use crate::RenderError;

/// A compute shader's storage buffer at `binding`.
fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A buffer of at least `size` bytes (16 at least, a multiple of 16).
pub(super) fn make_buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16).next_multiple_of(16),
        usage,
        mapped_at_creation: false,
    })
}

/// Pops an error scope, turning a captured wgpu error into [`RenderError::Gpu`].
pub(super) fn check_scope(
    scope: wgpu::ErrorScopeGuard,
    during: &'static str,
) -> Result<(), RenderError> {
    match pollster::block_on(scope.pop()) {
        None => Ok(()),
        Some(e) => Err(RenderError::Gpu {
            during,
            message: e.to_string(),
        }),
    }
}

/// The usage of the per-batch input buffers (frames, balls).
pub(super) const STORAGE_IN: wgpu::BufferUsages =
    wgpu::BufferUsages::STORAGE.union(wgpu::BufferUsages::COPY_DST);

/// The data buffer's (texture and caches): copied into a larger one when it grows.
pub(super) const DATA_USAGE: wgpu::BufferUsages = STORAGE_IN.union(wgpu::BufferUsages::COPY_SRC);

/// The shader's bindings: the scene (uniform), the frames and balls (read), the texture
/// and caches, and the output.
pub(super) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("catchbench-render"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            storage_entry(1, true),
            storage_entry(2, true),
            storage_entry(3, false),
            storage_entry(4, false),
        ],
    })
}

/// The shader's compute pipelines, one per entry point of `entries`, in that order.
pub(super) fn pipelines<const N: usize>(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    entries: [&str; N],
) -> [wgpu::ComputePipeline; N] {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("catchbench-render"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    entries.map(|entry| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("catchbench-render raycast"),
            layout: Some(&pipeline_layout),
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    })
}

/// The output buffer of `size` bytes and its readback buffer.
pub(super) fn output_buffers(device: &wgpu::Device, size: u64) -> (wgpu::Buffer, wgpu::Buffer) {
    (
        make_buffer(
            device,
            "output",
            size,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        ),
        make_buffer(
            device,
            "readback",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        ),
    )
}

impl Renderer {
    pub(super) fn bind(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        bufs: [&wgpu::Buffer; 5],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry<'_>> = bufs
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("catchbench-render"),
            layout,
            entries: &entries,
        })
    }

    /// Grows the per-batch buffers to hold at least the given sizes (bytes).
    pub(super) fn ensure_capacity(&mut self, frames: u64, balls: u64, out: u64, data: u64) {
        let device = &self.ctx.device;
        let mut rebind = false;
        if self.data_buf.size() < data {
            let grown = make_buffer(
                device,
                "texture and background caches",
                data.next_multiple_of(1 << 20),
                DATA_USAGE,
            );
            // The texture and the tiles traced so far come along.
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("catchbench-render grow the caches"),
            });
            encoder.copy_buffer_to_buffer(&self.data_buf, 0, &grown, 0, self.data_buf.size());
            self.ctx.queue.submit([encoder.finish()]);
            self.data_buf = grown;
            rebind = true;
        }
        let grow = |size: u64| size.next_power_of_two();
        if self.frames_buf.size() < frames {
            self.frames_buf = make_buffer(device, "frames", grow(frames), STORAGE_IN);
            rebind = true;
        }
        if self.balls_buf.size() < balls {
            self.balls_buf = make_buffer(device, "balls", grow(balls), STORAGE_IN);
            rebind = true;
        }
        if self.out_buf.size() < out {
            (self.out_buf, self.read_buf) = output_buffers(device, grow(out));
            rebind = true;
        }
        if rebind {
            self.bind_group = Self::bind(
                device,
                &self.layout,
                [
                    &self.scene_buf,
                    &self.frames_buf,
                    &self.balls_buf,
                    &self.data_buf,
                    &self.out_buf,
                ],
            );
        }
    }
}
