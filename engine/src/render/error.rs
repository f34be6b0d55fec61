//! The renderer's errors.
use super::resources::ShaderError;

/// What can go wrong in the renderer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No GPU adapter matched.
    #[error(
        "no GPU adapter found (backends tried: {backends}{surface}); set WGPU_BACKEND to pick \
         another backend, or install a software Vulkan driver (Debian/Ubuntu: \
         `apt-get install mesa-vulkan-drivers libvulkan1`)"
    )]
    NoAdapter {
        /// The backends asked for, as `WGPU_BACKEND` (or the default) gave them.
        backends: String,
        /// `", compatible with the window surface"` when a surface was required.
        surface: &'static str,
    },
    /// The adapter refused to give a device.
    #[error("GPU adapter `{adapter}` refused to create a device: {source}")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// Why.
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// The window surface could not be created.
    #[error("could not create a window surface: {0}")]
    CreateSurface(#[from] wgpu::CreateSurfaceError),
    /// A render target of zero or too large a size.
    #[error("render target {width}x{height} is not drawable (each side 1..={max})")]
    BadTargetSize {
        /// Asked width.
        width: u32,
        /// Asked height.
        height: u32,
        /// The device's `max_texture_dimension_2d`.
        max: u32,
    },
    /// [`RenderPlugin`](super::RenderPlugin) was not added, so nothing was extracted.
    #[error("no RenderBatches resource: add RenderPlugin and run a frame before rendering")]
    MissingRenderPlugin,
    /// The device was lost (driver reset or destroyed); rebuild the context.
    #[error("the GPU device was lost")]
    DeviceLost,
    /// A shader failed to compile and no earlier version exists to fall back on.
    #[error("shader error: {0}")]
    Shader(#[from] ShaderError),
    /// Pipeline creation failed validation and no earlier pipeline exists.
    #[error("pipeline `{label}` failed validation: {message}")]
    Pipeline {
        /// The pipeline's label.
        label: String,
        /// wgpu's message.
        message: String,
    },
    /// [`Renderer::insert_pass_after`](super::Renderer::insert_pass_after) named a pass the
    /// renderer does not have.
    #[error("no render pass is labelled `{label}` (the passes: {known})")]
    UnknownPass {
        /// The label asked for.
        label: String,
        /// The labels of the renderer's passes, in order.
        known: String,
    },
    /// A pass with this label is in the pass list already.
    #[error("a render pass labelled `{label}` is in the pass list already")]
    DuplicatePass {
        /// The label.
        label: &'static str,
    },
    /// Reading a captured frame back failed.
    #[error("reading back the captured frame failed: {0}")]
    Readback(String),
}
