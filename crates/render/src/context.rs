//! Obtaining a wgpu device: split from using one, so callers and tests pass their own.

use crate::RenderError;

/// Name of the environment variable that picks the backend: `vulkan`, `gl` or `auto`.
pub const BACKEND_ENV_VAR: &str = "CATCHBENCH_WGPU_BACKEND";

/// How to fix a missing adapter: the hint of [`RenderError::NoAdapter`] for `vulkan`.
pub const NO_ADAPTER_HINT: &str = "install a Vulkan driver; for the software one (lavapipe), \
    on Debian: apt-get install mesa-vulkan-drivers libvulkan1. Alternatively try the OpenGL \
    backend with CATCHBENCH_WGPU_BACKEND=gl (Mesa llvmpipe: apt-get install libegl1 \
    libegl-mesa0 libgl1-mesa-dri)";

/// The hint for `gl`.
const NO_GL_ADAPTER_HINT: &str = "install an OpenGL ES 3.1 driver with EGL; for the software \
    one (Mesa llvmpipe), on Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri. \
    Alternatively try Vulkan with CATCHBENCH_WGPU_BACKEND=vulkan (Mesa lavapipe: apt-get \
    install mesa-vulkan-drivers libvulkan1)";

/// The hint for `auto`, which tried both.
const NO_ANY_ADAPTER_HINT: &str = "neither a Vulkan nor an OpenGL driver was found. Install \
    a GPU driver, or Mesa's software renderers: on Debian, apt-get install \
    mesa-vulkan-drivers libvulkan1 (Vulkan: lavapipe) or apt-get install libegl1 \
    libegl-mesa0 libgl1-mesa-dri (OpenGL: llvmpipe); tools/setup installs both";

/// Which wgpu backend to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BackendChoice {
    /// Vulkan on a real GPU; on a CPU-only machine, OpenGL on llvmpipe if it is there
    /// (see [`GpuContext::new`]), else Vulkan on lavapipe; else any backend.
    #[default]
    Auto,
    /// Vulkan only (lavapipe on a machine without a GPU).
    Vulkan,
    /// OpenGL / GLES only (llvmpipe on a machine without a GPU).
    Gl,
}

impl BackendChoice {
    /// Parses `vulkan`, `gl` or `auto` (case-insensitive).
    pub fn parse(value: &str) -> Result<Self, RenderError> {
        match value.trim().to_ascii_lowercase().as_str() {
            "auto" | "" => Ok(Self::Auto),
            "vulkan" | "vk" => Ok(Self::Vulkan),
            "gl" | "gles" | "opengl" => Ok(Self::Gl),
            _ => Err(RenderError::InvalidBackend {
                value: value.to_owned(),
            }),
        }
    }

    /// Reads [`BACKEND_ENV_VAR`]; unset means [`BackendChoice::Auto`].
    pub fn from_env() -> Result<Self, RenderError> {
        match std::env::var(BACKEND_ENV_VAR) {
            Ok(v) => Self::parse(&v),
            Err(_) => Ok(Self::Auto),
        }
    }

    /// What to install when no adapter was found.
    fn no_adapter_hint(self) -> &'static str {
        match self {
            Self::Auto => NO_ANY_ADAPTER_HINT,
            Self::Vulkan => NO_ADAPTER_HINT,
            Self::Gl => NO_GL_ADAPTER_HINT,
        }
    }

    /// The backend sets to try, in order.
    fn attempts(self) -> Vec<wgpu::Backends> {
        match self {
            Self::Auto => vec![wgpu::Backends::VULKAN, wgpu::Backends::all()],
            Self::Vulkan => vec![wgpu::Backends::VULKAN],
            Self::Gl => vec![wgpu::Backends::GL],
        }
    }
}

/// A device, its queue and what it is. Cheap to clone (wgpu handles are reference counted)
/// and `Send + Sync`, so one context can serve renderers on several threads.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The adapter the device came from.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's description (name, backend, driver).
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Obtains an adapter and a device for the chosen backend.
    ///
    /// Returns [`RenderError::NoAdapter`] (with the fix in its message) when there is none.
    ///
    /// With [`BackendChoice::Auto`], a Vulkan adapter that is a CPU device (Mesa's
    /// lavapipe) gives way to the OpenGL backend on Mesa's llvmpipe when that exists:
    /// with wgpu 30, lavapipe's resident memory grows by about 0.37 MB per submission
    /// (measured: 40 closed-loop throws, 190 -> 500 MB; llvmpipe GL stays at 89 MB) and
    /// renders more slowly (20.2 s against 14.6 s for the same 40 throws). Both give
    /// byte-identical frames. A real GPU keeps Vulkan.
    pub async fn new(choice: BackendChoice) -> Result<Self, RenderError> {
        let mut tried = Vec::new();
        for backends in choice.attempts() {
            tried.push(format!("{backends:?}"));
            let Some(adapter) = Self::adapter(backends).await else {
                continue;
            };
            if choice == BackendChoice::Auto
                && adapter.get_info().device_type == wgpu::DeviceType::Cpu
                && let Some(gl) = Self::adapter(wgpu::Backends::GL).await
            {
                return Self::from_adapter(gl).await;
            }
            return Self::from_adapter(adapter).await;
        }
        Err(RenderError::NoAdapter {
            backends: tried.join(", then "),
            hint: choice.no_adapter_hint().to_owned(),
        })
    }

    async fn adapter(backends: wgpu::Backends) -> Option<wgpu::Adapter> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        };
        instance.request_adapter(&options).await.ok()
    }

    /// [`GpuContext::new`], blocking the calling thread.
    pub fn new_blocking(choice: BackendChoice) -> Result<Self, RenderError> {
        pollster::block_on(Self::new(choice))
    }

    /// [`GpuContext::new_blocking`] with the backend from [`BACKEND_ENV_VAR`].
    pub fn from_env_blocking() -> Result<Self, RenderError> {
        Self::new_blocking(BackendChoice::from_env()?)
    }

    /// Creates the device on a given adapter, with the downlevel limits the renderer needs
    /// (four storage buffers, compute shaders), so it runs on GLES 3.1 class devices too.
    pub async fn from_adapter(adapter: wgpu::Adapter) -> Result<Self, RenderError> {
        let info = adapter.get_info();
        let supported = adapter.limits();
        let mut limits = wgpu::Limits::downlevel_defaults();
        // Large batches need large output buffers; take what the adapter offers, up to 1 GiB.
        limits.max_storage_buffer_binding_size = supported
            .max_storage_buffer_binding_size
            .clamp(limits.max_storage_buffer_binding_size, 1 << 30);
        limits.max_buffer_size = supported
            .max_buffer_size
            .clamp(limits.max_buffer_size, 1 << 30);
        let desc = wgpu::DeviceDescriptor {
            label: Some("catchbench-render"),
            required_limits: limits,
            ..Default::default()
        };
        let (device, queue) =
            adapter
                .request_device(&desc)
                .await
                .map_err(|source| RenderError::RequestDevice {
                    adapter: info.name.clone(),
                    source,
                })?;
        Ok(Self {
            adapter,
            device,
            queue,
            info,
        })
    }

    /// The adapter's backend, e.g. `"Vulkan"` or `"Gl"`.
    pub fn backend_name(&self) -> String {
        format!("{:?}", self.info.backend)
    }

    /// The adapter's driver and its version, e.g. `"llvmpipe Mesa 22.3.6"`.
    pub fn driver(&self) -> String {
        format!("{} {}", self.info.driver, self.info.driver_info)
            .trim()
            .to_owned()
    }

    /// The adapter's name and backend, e.g. `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)"`.
    pub fn describe(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }
}
