//! Shaders and pipelines: sources on disk (hot-reloaded) with embedded fallbacks, CPU validation
//! with naga, and pipelines rebuilt inside error scopes so a broken edit keeps the last good one.
//!
//! Everything a pipeline is built from lives here: the depth format, the bind group layouts and
//! the uniform structs they describe. The render module is layered one way: `context` (device)
//! ← `pipeline` (this file) ← `renderer` (uploads, caches, passes) ← `capture` / `surface`.
use super::extract::InstanceData;
use super::gpu_mesh::vertex_layout;
use super::pipeline_cache::{PipelineCache, PipelineKey};
use super::resources::ShaderError;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// The depth buffer's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Bind group 0, once per frame. Same field order as `Frame` in `shaders/phong.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    /// `clip_from_view × view_from_world`.
    pub clip_from_world: [[f32; 4]; 4],
    /// xyz: the eye; w: 0 (padding).
    pub eye: [f32; 4],
    /// xyz: unit direction towards the light; w: 0 (padding).
    pub light_direction: [f32; 4],
    /// rgb: light colour; a: 0 (padding).
    pub light_color: [f32; 4],
    /// rgb: ambient colour; a: 0 (padding).
    pub ambient_color: [f32; 4],
    /// [`DebugView::to_shader_index`](super::DebugView::to_shader_index).
    pub debug_view: u32,
    /// Pads the struct to a multiple of 16 bytes, as WGSL lays it out.
    pub _pad: [u32; 3],
}

const _: () = assert!(size_of::<FrameUniform>() == 144);

/// Bind group 2's constants, one slot per batch in the renderer's material buffer (read at a
/// dynamic offset). Same field order as `MaterialConstants` in `shaders/phong.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniform {
    /// Diffuse weight.
    pub c_d: f32,
    /// Specular weight.
    pub c_s: f32,
    /// Ambient weight.
    pub c_a: f32,
    /// Glow weight.
    pub c_g: f32,
    /// Specular exponent.
    pub shininess: f32,
    /// Scale of the normal map's tangential part (`Material::normal_strength`).
    pub normal_strength: f32,
    /// Pads to the next 16 bytes (vectors are 16-byte aligned in uniforms).
    pub _pad: [f32; 2],
    /// rgb: `Kd`, the diffuse map's factor (linear); a: 0.
    pub diffuse_color: [f32; 4],
    /// rgb: `Ks`, the specular map's factor (linear); a: 0.
    pub specular_color: [f32; 4],
    /// rgb: `Ke`, the glow map's factor (linear); a: 0.
    pub glow_color: [f32; 4],
}

const _: () = assert!(size_of::<MaterialUniform>() == 80);

impl From<&super::components::Material> for MaterialUniform {
    /// Non-finite values become 0, so a bad slider or file never poisons a whole batch.
    fn from(m: &super::components::Material) -> Self {
        let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
        let color = |c: glam::Vec3| [finite(c.x), finite(c.y), finite(c.z), 0.0];
        Self {
            c_d: finite(m.c_d),
            c_s: finite(m.c_s),
            c_a: finite(m.c_a),
            c_g: finite(m.c_g),
            shininess: finite(m.shininess),
            normal_strength: finite(m.normal_strength),
            _pad: [0.0; 2],
            diffuse_color: color(m.diffuse_color),
            specular_color: color(m.specular_color),
            glow_color: color(m.glow_color),
        }
    }
}

/// The bind group layouts of the Phong pipelines, by update frequency: 0 per frame, 1 per
/// texture set (diffuse, specular, glow, normal maps and the sampler), 2 the material constants at a
/// dynamic offset (one slot per batch, rewritten every frame).
#[derive(Debug)]
pub struct BindGroupLayouts {
    /// Group 0: [`FrameUniform`].
    pub frame: wgpu::BindGroupLayout,
    /// Group 1: four 2D textures (diffuse, specular, glow, normal) and a filtering sampler.
    pub textures: wgpu::BindGroupLayout,
    /// Group 2: [`MaterialUniform`], dynamic offset.
    pub constants: wgpu::BindGroupLayout,
}

impl BindGroupLayouts {
    /// Creates the three layouts.
    pub fn new(device: &wgpu::Device) -> Self {
        let uniform = |size: usize, visibility, dynamic| wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: wgpu::BufferSize::new(size as u64),
            },
            count: None,
        };
        let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame bind group layout"),
            entries: &[uniform(
                size_of::<FrameUniform>(),
                wgpu::ShaderStages::VERTEX_FRAGMENT,
                false,
            )],
        });
        let textures = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material textures bind group layout"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                texture_entry(2),
                texture_entry(4),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let constants = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material constants bind group layout"),
            entries: &[uniform(
                size_of::<MaterialUniform>(),
                wgpu::ShaderStages::FRAGMENT,
                true,
            )],
        });
        Self {
            frame,
            textures,
            constants,
        }
    }
}

/// The MSAA sample count used for `format`: 4 where the adapter supports it for both the
/// colour format and [`DEPTH_FORMAT`], else 1.
pub fn sample_count_for(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> u32 {
    let flags = adapter.get_texture_format_features(format).flags;
    let depth = adapter.get_texture_format_features(DEPTH_FORMAT).flags;
    if flags.sample_count_supported(4) && depth.sample_count_supported(4) {
        4
    } else {
        1
    }
}

/// The shaders the engine ships, as `(file name, embedded copy)`; the Phong shader first.
pub const SHADERS: &[(&str, &str)] = &[
    ("phong.wgsl", include_str!("../../../shaders/phong.wgsl")),
    HUD_SHADER,
];

/// The HUD pass's shader (embedded only, no hot reload).
pub const HUD_SHADER: (&str, &str) = ("hud.wgsl", include_str!("../../../shaders/hud.wgsl"));

/// How often [`Pipelines::poll_changes`] looks at the files' modification times.
pub const RELOAD_POLL_INTERVAL: Duration = Duration::from_millis(250);

/// Vertex attributes of [`InstanceData`]: world matrix columns at 4..=7, normal matrix
/// columns at 8..=10.
pub const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
    4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4
];

/// Parses and validates WGSL with naga, on the CPU. Errors carry file, line and column.
pub fn validate_wgsl(file: &str, source: &str) -> Result<naga::Module, ShaderError> {
    let error = |location: Option<naga::SourceLocation>, message: String| {
        let (line, column) = location.map_or((0, 0), |l| (l.line_number, l.line_position));
        ShaderError {
            file: file.to_owned(),
            line,
            column,
            message,
        }
    };
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| error(e.location(source), e.message().to_owned()))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| {
        error(
            e.location(source),
            e.emit_to_string(source).trim().to_owned(),
        )
    })?;
    Ok(module)
}

/// Where shaders are read from: `ENGINE_SHADER_DIR`, else `shaders/` in the working directory
/// or its nearest ancestor that has one, else beside the running program's nearest ancestor
/// that has one (a binary in the project's `target/`); `None` (embedded copies only) when none
/// exists.
pub fn default_shader_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("ENGINE_SHADER_DIR").map(PathBuf::from)
        && dir.join(SHADERS[0].0).is_file()
    {
        return Some(dir);
    }
    let first = Path::new("shaders").join(SHADERS[0].0);
    let found = crate::assets::io::find_in_ancestors(&first)?;
    found.parent().map(Path::to_path_buf)
}

/// The [`PipelineKey::pass`] of the Phong pipelines: the world pass's label (the cockpit pass
/// draws with them too), which no other pass can take; their variant is the front face
/// ([`phong_variant`]).
pub const PHONG_PIPELINES: &str = "world";

/// The Phong pipeline variant for `front_face`: 0 for ordinary instances (`Cw`), 1 for
/// mirrored ones (`Ccw`).
pub fn phong_variant(front_face: wgpu::FrontFace) -> u32 {
    match front_face {
        wgpu::FrontFace::Cw => 0,
        wgpu::FrontFace::Ccw => 1,
    }
}

/// The Phong shader's module, its layouts and hot reload; its pipeline variants live in the
/// renderer's [`PipelineCache`] under [`PHONG_PIPELINES`]. Lives in the renderer.
#[derive(Debug)]
pub struct Pipelines {
    dir: Option<PathBuf>,
    file: &'static str,
    embedded: &'static str,
    source: String,
    modified: Option<SystemTime>,
    last_poll: Instant,
    module: wgpu::ShaderModule,
    layouts: BindGroupLayouts,
    layout: wgpu::PipelineLayout,
    /// Errors of the last (re)build; empty when it succeeded.
    pub errors: Vec<ShaderError>,
    /// Successful builds so far.
    pub generation: u64,
}

impl Pipelines {
    /// Creates the bind group layouts and loads `phong.wgsl` from `dir` (falling back to the
    /// embedded copy when the file is absent or broken at start-up).
    pub fn new(device: &wgpu::Device, dir: Option<PathBuf>) -> Result<Self, ShaderError> {
        let layouts = BindGroupLayouts::new(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong pipeline layout"),
            bind_group_layouts: &[
                Some(&layouts.frame),
                Some(&layouts.textures),
                Some(&layouts.constants),
            ],
            immediate_size: 0,
        });
        let (file, embedded) = SHADERS[0];
        let mut errors = Vec::new();
        let mut modified = None;
        let mut source = embedded.to_owned();
        if let Some(path) = dir.as_ref().map(|d| d.join(file)) {
            match std::fs::read_to_string(&path) {
                Ok(s) => match validate_wgsl(&path.display().to_string(), &s) {
                    Ok(_) => {
                        source = s;
                        modified = mtime(&path);
                    }
                    Err(e) => {
                        log::error!("{e}; using the built-in {file}");
                        modified = mtime(&path);
                        errors.push(e);
                    }
                },
                Err(e) => log::warn!("{}: {e}; using the built-in copy", path.display()),
            }
        }
        let module = create_module(device, &display_name(dir.as_deref(), file), &source)?;
        Ok(Self {
            dir,
            file,
            embedded,
            source,
            modified,
            last_poll: Instant::now(),
            module,
            layouts,
            layout,
            errors,
            generation: 1,
        })
    }

    /// The bind group layouts the pipelines are built with.
    pub fn layouts(&self) -> &BindGroupLayouts {
        &self.layouts
    }

    /// Builds the Phong pipeline for `key` (the cache's builder); a failure is also recorded
    /// in [`Self::errors`].
    pub fn build(
        &mut self,
        device: &wgpu::Device,
        key: PipelineKey,
    ) -> Result<wgpu::RenderPipeline, String> {
        build_pipeline(device, &self.layout, &self.module, key).inspect_err(|message| {
            self.errors.push(ShaderError {
                file: display_name(self.dir.as_deref(), self.file),
                line: 0,
                column: 0,
                message: message.clone(),
            });
        })
    }

    /// Checks the shader file's modification time, at most every [`RELOAD_POLL_INTERVAL`],
    /// and reloads when it changed. Returns `true` when new pipelines are in use.
    pub fn poll_changes(&mut self, device: &wgpu::Device, cache: &mut PipelineCache) -> bool {
        if self.last_poll.elapsed() < RELOAD_POLL_INTERVAL {
            return false;
        }
        self.last_poll = Instant::now();
        let Some(path) = self.dir.as_ref().map(|d| d.join(self.file)) else {
            return false;
        };
        let now = mtime(&path);
        if now.is_none() || now == self.modified {
            return false;
        }
        self.reload(device, cache)
    }

    /// Reloads the shader from disk now (the game binds this to F5). On any error — parse,
    /// validation, module or pipeline creation — the old pipelines stay in use and the error,
    /// with file, line and column, goes to [`Self::errors`] and the log. Returns `true` when
    /// the new shader is in use (every Phong pipeline of `cache` rebuilt from it).
    pub fn reload(&mut self, device: &wgpu::Device, cache: &mut PipelineCache) -> bool {
        let Some(path) = self.dir.as_ref().map(|d| d.join(self.file)) else {
            // No folder: the embedded copy is all there is.
            self.source = self.embedded.to_owned();
            return false;
        };
        self.modified = mtime(&path);
        let name = path.display().to_string();
        let source = match std::fs::read_to_string(&path) {
            Ok(s) => s,
            Err(e) => {
                self.fail(ShaderError {
                    file: name,
                    line: 0,
                    column: 0,
                    message: e.to_string(),
                });
                return false;
            }
        };
        if let Err(e) = validate_wgsl(&name, &source) {
            self.fail(e);
            return false;
        }
        let module = match create_module(device, &name, &source) {
            Ok(m) => m,
            Err(e) => {
                self.fail(e);
                return false;
            }
        };
        let mut variants = Vec::new();
        for key in cache.keys_of(PHONG_PIPELINES) {
            match build_pipeline(device, &self.layout, &module, key) {
                Ok(p) => variants.push((key, p)),
                Err(message) => {
                    self.fail(ShaderError {
                        file: name,
                        line: 0,
                        column: 0,
                        message,
                    });
                    return false;
                }
            }
        }
        self.module = module;
        cache.replace_pass(PHONG_PIPELINES, variants);
        self.source = source;
        self.errors.clear();
        self.generation += 1;
        log::info!("reloaded {name}");
        true
    }

    fn fail(&mut self, e: ShaderError) {
        log::error!("shader reload failed, keeping the last good pipeline: {e}");
        self.errors = vec![e];
    }
}

fn mtime(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

fn display_name(dir: Option<&Path>, file: &str) -> String {
    match dir {
        Some(d) => d.join(file).display().to_string(),
        None => format!("<embedded>/{file}"),
    }
}

/// Creates a shader module inside a validation error scope and turns compilation messages into
/// a [`ShaderError`] with line and column.
pub(crate) fn create_module(
    device: &wgpu::Device,
    name: &str,
    source: &str,
) -> Result<wgpu::ShaderModule, ShaderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let info = pollster::block_on(module.get_compilation_info());
    let scoped = pollster::block_on(scope.pop());
    if let Some(m) = info
        .messages
        .iter()
        .find(|m| m.message_type == wgpu::CompilationMessageType::Error)
    {
        let (line, column) = m
            .location
            .map_or((0, 0), |l| (l.line_number, l.line_position));
        return Err(ShaderError {
            file: name.to_owned(),
            line,
            column,
            message: m.message.clone(),
        });
    }
    if let Some(e) = scoped {
        return Err(ShaderError {
            file: name.to_owned(),
            line: 0,
            column: 0,
            message: e.to_string(),
        });
    }
    Ok(module)
}

/// A bind group of `resources` at bindings 0, 1, 2, ... of `layout`, labelled `label`: every
/// bind group of the engine's passes is laid out that way.
pub(crate) fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: &[wgpu::BindingResource<'_>],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .enumerate()
        .map(|(binding, resource)| wgpu::BindGroupEntry {
            binding: binding as u32,
            resource: resource.clone(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// Where the engine's render pipelines differ. Every one draws triangle lists with `vs_main`
/// and `fs_main` of one module into one colour target, without stencil or depth bias.
pub(crate) struct PipelineSpec<'a> {
    /// The pipeline's label, also the start of its error.
    pub label: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub front_face: wgpu::FrontFace,
    pub cull_mode: Option<wgpu::Face>,
    /// Depth write and compare against [`DEPTH_FORMAT`]; `None`: no depth attachment.
    pub depth: Option<(bool, wgpu::CompareFunction)>,
    pub samples: u32,
    pub format: wgpu::TextureFormat,
    pub blend: Option<wgpu::BlendState>,
}

/// Creates the pipeline `spec` describes inside a validation error scope, so a pipeline the
/// device refuses (a shader that does not fit its layout or targets) is an error naming the
/// pipeline's label, never a device error at the next submit. Used by every pass.
pub(crate) fn create_render_pipeline_checked(
    device: &wgpu::Device,
    spec: &PipelineSpec<'_>,
) -> Result<wgpu::RenderPipeline, String> {
    let descriptor = wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: spec.front_face,
            cull_mode: spec.cull_mode,
            ..Default::default()
        },
        depth_stencil: spec.depth.map(|(write, compare)| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: spec.samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: spec.module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: spec.format,
                blend: spec.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    };
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let pipeline = device.create_render_pipeline(&descriptor);
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(format!("{}: {e}", spec.label)),
        None => Ok(pipeline),
    }
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    key: PipelineKey,
) -> Result<wgpu::RenderPipeline, String> {
    let front_face = if key.variant == phong_variant(wgpu::FrontFace::Ccw) {
        wgpu::FrontFace::Ccw
    } else {
        wgpu::FrontFace::Cw
    };
    let label = format!(
        "phong pipeline ({:?}, {}x, front {front_face:?})",
        key.format, key.samples
    );
    let instance_layout = wgpu::VertexBufferLayout {
        array_stride: size_of::<InstanceData>() as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &INSTANCE_ATTRIBUTES,
    };
    create_render_pipeline_checked(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module,
            buffers: &[Some(vertex_layout()), Some(instance_layout)],
            front_face,
            cull_mode: Some(wgpu::Face::Back),
            depth: Some((true, wgpu::CompareFunction::Less)),
            samples: key.samples,
            format: key.format,
            blend: None,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cargo test` runs in `engine/`: the search up from the working directory finds the
    /// project's `shaders/` one level up, as `cargo run` from a crate's folder does.
    #[test]
    fn the_shader_folder_is_found_from_a_crate_folder() {
        if std::env::var_os("ENGINE_SHADER_DIR").is_some() {
            eprintln!("skipped: ENGINE_SHADER_DIR is set");
            return;
        }
        let found = default_shader_dir().expect("shaders/ found above engine/");
        let expected = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
        assert_eq!(
            std::fs::canonicalize(&found).ok(),
            std::fs::canonicalize(&expected).ok(),
            "found {}",
            found.display()
        );
    }

    /// Every `.wgsl` in `shaders/` parses and validates (no GPU needed).
    #[test]
    fn every_shader_in_the_folder_validates() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
        let mut checked = 0;
        let mut failures = Vec::new();
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "wgsl") {
                let source = std::fs::read_to_string(&path).unwrap_or_default();
                if let Err(e) = validate_wgsl(&path.display().to_string(), &source) {
                    failures.push(e.to_string());
                }
                checked += 1;
            }
        }
        assert!(checked >= 1, "no shaders found in {}", dir.display());
        assert!(
            failures.is_empty(),
            "invalid shaders:\n{}",
            failures.join("\n")
        );
    }

    #[test]
    fn embedded_copies_validate() {
        for (name, source) in SHADERS {
            if let Err(e) = validate_wgsl(name, source) {
                panic!("embedded {e}");
            }
        }
    }

    #[test]
    fn errors_carry_line_and_column() {
        let e = validate_wgsl("bad.wgsl", "fn main() {\n  let x = ;\n}\n").unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("bad.wgsl", 2), "{e}");
        assert!(e.column > 0, "{e}");
        assert!(e.to_string().starts_with("bad.wgsl:2:"), "{e}");
    }
}
