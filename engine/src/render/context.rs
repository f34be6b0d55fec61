//! The GPU context: instance, adapter, device and queue, headless or for a window surface.
use super::error::RenderError;
use std::sync::{
    Arc,
    atomic::{AtomicBool, Ordering},
};

/// Instance, adapter, device and queue, with the error handling the renderer relies on:
/// uncaptured validation errors are logged (never the default panic) and a device-lost flag is
/// kept, because a lost device silently ignores later calls.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The wgpu instance.
    pub instance: wgpu::Instance,
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    lost: Arc<AtomicBool>,
    uncaptured_errors: Arc<std::sync::atomic::AtomicU64>,
}

impl GpuContext {
    /// A context without a window, for capture and tests. Honours `WGPU_BACKEND` and
    /// `WGPU_ADAPTER_NAME`.
    pub fn headless() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        Self::from_instance(instance, None)
    }

    /// A headless context on the given backends when `WGPU_BACKEND` is unset (it still wins
    /// when set), e.g. `Backends::VULKAN` to skip the GLES probe in tests.
    pub fn headless_with_backends(backends: wgpu::Backends) -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc.with_env());
        Self::from_instance(instance, None)
    }

    /// A context whose adapter can present to `surface` (created from `instance`).
    pub fn for_surface(
        instance: wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<Self, RenderError> {
        Self::from_instance(instance, Some(surface))
    }

    fn from_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, RenderError> {
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            force_fallback_adapter: false,
            compatible_surface: surface,
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options)).map_err(|e| {
            log::debug!("request_adapter: {e}");
            RenderError::NoAdapter {
                backends: backends_tried(),
                surface: if surface.is_some() {
                    ", compatible with the window surface"
                } else {
                    ""
                },
            }
        })?;
        let info = adapter.get_info();
        log::info!(
            "GPU adapter: {} ({:?}, {:?})",
            info.name,
            info.backend,
            info.device_type
        );
        // Where the GPU reads host memory (a CPU adapter such as lavapipe, an integrated GPU),
        // the renderer writes each frame's instances where the GPU reads them (see
        // `GpuContext::shares_host_memory`), which needs buffers both mapped and bound.
        let mappable = wgpu::Features::MAPPABLE_PRIMARY_BUFFERS;
        let required_features = if reads_host_memory(&info) && adapter.features().contains(mappable)
        {
            mappable
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("engine device"),
            required_features,
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|source| RenderError::RequestDevice {
            adapter: info.name.clone(),
            source,
        })?;
        let uncaptured_errors = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let counter = uncaptured_errors.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            counter.fetch_add(1, Ordering::Relaxed);
            // wgpu's message names the labelled object the error is about.
            log::error!("wgpu error: {error}");
        }));
        let lost = Arc::new(AtomicBool::new(false));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            flag.store(true, Ordering::SeqCst);
            if reason != wgpu::DeviceLostReason::Destroyed {
                log::error!("GPU device lost ({reason:?}): {message}");
            }
        });
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            lost,
            uncaptured_errors,
        })
    }

    /// A new adapter and device from the same instance, for a context whose device was lost
    /// (see [`Renderer::recover`](super::Renderer::recover)); `surface`: the window surface
    /// the new adapter must present to, if any. The same environment variables choose it.
    pub fn recreate(&self, surface: Option<&wgpu::Surface<'_>>) -> Result<Self, RenderError> {
        Self::from_instance(self.instance.clone(), surface)
    }

    /// `true` once the device is lost: later GPU calls do nothing; rebuild the context.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// Validation errors that reached the uncaptured-error handler so far (each was logged).
    pub fn uncaptured_error_count(&self) -> u64 {
        self.uncaptured_errors.load(Ordering::Relaxed)
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    /// Whether the GPU reads host memory (a CPU adapter or an integrated GPU) and the device
    /// lets a vertex buffer be mapped: the renderer then writes each frame's instances into
    /// mapped instance buffers the GPU draws from, with no staging copy.
    pub fn shares_host_memory(&self) -> bool {
        reads_host_memory(&self.adapter.get_info())
            && self
                .device
                .features()
                .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS)
    }

    /// The largest texture side the device accepts.
    pub fn max_texture_dimension(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }
}

/// Whether the adapter's GPU reads host memory: a CPU adapter, or an integrated GPU.
fn reads_host_memory(info: &wgpu::AdapterInfo) -> bool {
    matches!(
        info.device_type,
        wgpu::DeviceType::Cpu | wgpu::DeviceType::IntegratedGpu
    )
}

fn backends_tried() -> String {
    match std::env::var("WGPU_BACKEND") {
        Ok(v) => format!("WGPU_BACKEND={v}"),
        Err(_) => format!("{:?} (default; WGPU_BACKEND unset)", wgpu::Backends::all()),
    }
}

/// The headless context for the engine's own GPU unit tests, or `None` after one skip line
/// (a failure with `ENGINE_REQUIRE_GPU=1`, as CI sets).
#[cfg(test)]
pub(crate) fn test_gpu(test: &str) -> Option<GpuContext> {
    match GpuContext::headless_with_backends(wgpu::Backends::VULKAN) {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            let required = std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1");
            assert!(!required, "ENGINE_REQUIRE_GPU=1 but {e}");
            println!("SKIP {test}: {e}");
            None
        }
    }
}
