//! Shared fixtures of the integration tests and GPU benchmarks: the GPU context (or a clear
//! skip), small meshes, textures and scenes.
pub mod batching;
pub mod terrain;

use bevy_ecs::world::World;
use engine::app::App;
use engine::assets::{Assets, ColorSpace, MeshData, TextureData};
use engine::camera::ViewportSize;
use engine::camera::{Camera, CameraPlugin};
use engine::render::{
    GpuContext, InstanceData, Material, OffscreenTarget, RenderBatches, RenderError, RenderPlugin,
    Renderer, RendererConfig,
};
use engine::transform::{Transform, TransformPlugin};
use glam::Vec3;
use std::sync::OnceLock;

/// The shared GPU context, or `None` (after one printed skip line) when there is no adapter.
/// With `ENGINE_REQUIRE_GPU=1` a missing adapter is a failure.
pub fn gpu(test: &str) -> Option<GpuContext> {
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    let ctx = CTX.get_or_init(|| {
        GpuContext::headless_with_backends(wgpu::Backends::VULKAN).map_err(|e| e.to_string())
    });
    match ctx {
        Ok(c) => Some(c.clone()),
        Err(e) => {
            if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("ENGINE_REQUIRE_GPU=1 but {e}");
            }
            println!("SKIP {test}: {e}");
            None
        }
    }
}

/// A unit cube (side 1, centred), 24 vertices, clockwise front faces as the engine expects.
pub fn cube() -> MeshData {
    MeshData::cuboid(Vec3::splat(0.5))
}

/// A UV sphere of radius 0.5, clockwise front faces seen from outside.
pub fn sphere() -> MeshData {
    MeshData::uv_sphere(0.5, 24, 48)
}

/// A square of side 2 in the XY plane facing -Z (towards a camera looking down +Z).
pub fn quad() -> MeshData {
    MeshData::square()
}

pub fn checker(a: [u8; 4], b: [u8; 4], cs: ColorSpace) -> TextureData {
    let mut data = Vec::new();
    for y in 0..8 {
        for x in 0..8 {
            data.extend(if (x + y) % 2 == 0 { a } else { b });
        }
    }
    TextureData::from_rgba8(8, 8, data, cs).expect("8x8")
}

/// A renderer for tests: the default settings without polling the shader folder.
pub fn test_renderer(ctx: &GpuContext) -> Result<Renderer, RenderError> {
    Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            ..Default::default()
        },
    )
}

/// [`test_renderer`] uploading its instances through staging memory even where the GPU reads
/// host memory (as on lavapipe): the path of a discrete GPU.
pub fn test_renderer_staged(ctx: &GpuContext) -> Result<Renderer, RenderError> {
    Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            staged_instances: true,
            ..Default::default()
        },
    )
}

/// This frame's instances extracted again (the `Render` schedule) and packed on the CPU into
/// [`RenderBatches::instances`], whatever renderer offers its buffer: what that renderer's
/// buffer must hold after the frame.
pub fn packed_instances(world: &mut World) -> Vec<InstanceData> {
    world.resource_mut::<RenderBatches>().keep_instances = true;
    world.run_schedule(engine::app::Render);
    let mut batches = world.resource_mut::<RenderBatches>();
    batches.keep_instances = false;
    batches.instances.clone()
}

pub fn app() -> App {
    let mut app = App::new();
    app.add_plugins((TransformPlugin, CameraPlugin, RenderPlugin));
    app
}

pub fn camera_at(app: &mut App, eye: Vec3, target: Vec3) -> bevy_ecs::entity::Entity {
    let mut t = Transform::from_translation(eye);
    t.look_to(target - eye, Vec3::Y);
    app.world_mut().spawn((Camera::default(), t)).id()
}

pub fn textured_material(world: &mut World) -> Material {
    let mut tex = world.resource_mut::<Assets<TextureData>>();
    let diffuse = tex.add(checker(
        [220, 90, 40, 255],
        [240, 230, 210, 255],
        ColorSpace::Srgb,
    ));
    let specular = tex.add(TextureData::solid([200, 200, 200, 255], ColorSpace::Linear));
    let glow = tex.add(checker([0, 0, 0, 255], [0, 0, 60, 255], ColorSpace::Srgb));
    Material::from_textures(Some(diffuse), Some(specular), Some(glow))
}

/// A process-wide logger that keeps the records of the threads that asked for them, for tests
/// that check what was logged: tests share one binary (and one logger), and each sees only
/// what was logged on its own thread after its [`capture_logs`].
#[derive(Debug)]
pub struct LogCapture {
    records: std::sync::Mutex<Vec<(std::thread::ThreadId, log::Level, String)>>,
}

static LOG_CAPTURE: LogCapture = LogCapture {
    records: std::sync::Mutex::new(Vec::new()),
};

thread_local! {
    /// The most detailed level this thread captures; `Off` for threads that did not ask.
    static CAPTURING: std::cell::Cell<log::LevelFilter> =
        const { std::cell::Cell::new(log::LevelFilter::Off) };
}

impl log::Log for LogCapture {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= CAPTURING.with(std::cell::Cell::get)
    }
    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        if let Ok(mut records) = self.records.lock() {
            records.push((
                std::thread::current().id(),
                record.level(),
                record.args().to_string(),
            ));
        }
    }
    fn flush(&self) {}
}

/// Captures what this thread logs at `level` and above from now on (the capturing logger is
/// installed by the first test that asks; panics if another logger is installed).
pub fn capture_logs(level: log::LevelFilter) {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        log::set_logger(&LOG_CAPTURE).expect("no other logger in this test binary");
        log::set_max_level(log::LevelFilter::Trace);
    });
    CAPTURING.with(|c| c.set(level));
}

/// The messages this thread logged so far at `level` that contain `needle`.
pub fn logged(level: log::Level, needle: &str) -> Vec<String> {
    let me = std::thread::current().id();
    LOG_CAPTURE
        .records
        .lock()
        .map(|records| {
            records
                .iter()
                .filter(|(thread, l, msg)| *thread == me && *l == level && msg.contains(needle))
                .map(|(_, _, msg)| msg.clone())
                .collect()
        })
        .unwrap_or_default()
}

/// Resident set size of this process in bytes, from `/proc/self/statm` (pages × 4 KiB); `None`
/// where the system has no `/proc` (the memory tests skip there).
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// What the memory tests draw with: a renderer without shader hot reload or MSAA, a `w × h`
/// offscreen target, and [`app`] sized to it.
pub fn memory_test_setup(
    ctx: &GpuContext,
    w: u32,
    h: u32,
) -> Result<(Renderer, OffscreenTarget, App), RenderError> {
    let renderer = Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            samples: Some(1),
            ..Default::default()
        },
    )?;
    let target = OffscreenTarget::new(&renderer, w, h)?;
    let mut app = app();
    app.insert_resource(ViewportSize {
        width: w,
        height: h,
    });
    Ok((renderer, target, app))
}
