//! Shared fixtures of the integration tests and GPU benchmarks: the GPU context (or a clear
//! skip), small meshes, textures and scenes.
pub mod batching;

use bevy_ecs::world::World;
use engine::app::App;
use engine::assets::{Aabb, Assets, ColorSpace, MeshData, Submesh, TextureData, Vertex};
use engine::camera::ViewportSize;
use engine::camera::{Camera, CameraPlugin};
use engine::render::{
    GpuContext, Material, OffscreenTarget, RenderError, RenderPlugin, Renderer, RendererConfig,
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
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
        let u = if n.y.abs() > 0.5 {
            Vec3::X
        } else {
            Vec3::Y.cross(n)
        };
        let v = n.cross(u);
        let base = vertices.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            vertices.push(Vertex {
                position: (0.5 * (n + a * u + b * v)).to_array(),
                texcoord: [(a + 1.0) / 2.0, (1.0 - b) / 2.0],
                normal: n.to_array(),
                tangent: u.to_array(),
            });
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh(vertices, indices)
}

/// A UV sphere of radius 0.5, clockwise front faces seen from outside.
pub fn sphere() -> MeshData {
    let (rings, segments) = (24u32, 48u32);
    let mut vertices = Vec::new();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            vertices.push(Vertex {
                position: (0.5 * n).to_array(),
                texcoord: [s as f32 / segments as f32, r as f32 / rings as f32],
                normal: n.to_array(),
                tangent: Vec3::new(-phi.sin(), 0.0, phi.cos()).to_array(),
            });
        }
    }
    let mut indices = Vec::new();
    let at = |r: u32, s: u32| r * (segments + 1) + s;
    for r in 0..rings {
        for s in 0..segments {
            for tri in [
                [at(r, s), at(r + 1, s), at(r + 1, s + 1)],
                [at(r, s), at(r + 1, s + 1), at(r, s + 1)],
            ] {
                let p = tri.map(|i| Vec3::from(vertices[i as usize].position));
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                if n.length_squared() < 1e-12 {
                    continue; // degenerate at the poles
                }
                // The engine's front faces: (p1 - p0) × (p2 - p0) points outwards.
                if n.dot(p[0] + p[1] + p[2]) > 0.0 {
                    indices.extend(tri);
                } else {
                    indices.extend([tri[0], tri[2], tri[1]]);
                }
            }
        }
    }
    mesh(vertices, indices)
}

/// A square of side 2 in the XY plane facing -Z (towards a camera looking down +Z).
pub fn quad() -> MeshData {
    let n = -Vec3::Z;
    let (u, v) = (Vec3::X, Vec3::Y);
    let vertices = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(a, b)| Vertex {
            position: (a * u + b * v).to_array(),
            texcoord: [(a + 1.0) / 2.0, (1.0 - b) / 2.0],
            normal: n.to_array(),
            tangent: u.to_array(),
        })
        .to_vec();
    // Clockwise seen from -Z: (p1-p0)×(p2-p0) must point at the viewer (-Z).
    mesh(vertices, vec![0, 2, 1, 0, 3, 2])
}

pub fn mesh(vertices: Vec<Vertex>, indices: Vec<u32>) -> MeshData {
    let bounds = Aabb::from_positions(vertices.iter().map(|v| &v.position)).unwrap_or(Aabb {
        min: [0.0; 3],
        max: [0.0; 3],
    });
    let n = indices.len() as u32;
    MeshData {
        vertices,
        indices,
        bounds,
        submeshes: vec![Submesh {
            material: 0,
            index_range: 0..n,
        }],
        material_names: vec![String::new()],
    }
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

/// A process-wide logger that keeps every record, for tests that check what was logged. Each
/// test binary that uses it installs it once, with [`capture_logs`].
#[derive(Debug)]
pub struct LogCapture {
    records: std::sync::Mutex<Vec<(log::Level, String)>>,
}

static LOG_CAPTURE: LogCapture = LogCapture {
    records: std::sync::Mutex::new(Vec::new()),
};

impl log::Log for LogCapture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if let Ok(mut records) = self.records.lock() {
            records.push((record.level(), record.args().to_string()));
        }
    }
    fn flush(&self) {}
}

/// Installs the capturing logger at `level` (panics if another logger is installed).
pub fn capture_logs(level: log::LevelFilter) {
    log::set_logger(&LOG_CAPTURE).expect("no other logger in this test binary");
    log::set_max_level(level);
}

/// The messages logged so far at `level` that contain `needle`.
pub fn logged(level: log::Level, needle: &str) -> Vec<String> {
    LOG_CAPTURE
        .records
        .lock()
        .map(|records| {
            records
                .iter()
                .filter(|(l, msg)| *l == level && msg.contains(needle))
                .map(|(_, msg)| msg.clone())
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
