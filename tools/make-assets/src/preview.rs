//! Previews of the generated assets, drawn by the engine itself: each OBJ under `assets/` is
//! imported with `engine::assets`, spawned as entities with the MTL's materials, and one frame is
//! rendered headless by `engine::render` (its Phong shader, its sRGB target) and read back. What
//! the preview shows is what the game shows.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use engine::app::App;
use engine::assets::{Assets, ImportOptions, MeshData, TextureData, TextureRole, import_obj};
use engine::camera::{Camera as EngineCamera, CameraPlugin};
use engine::render::{
    AmbientLight, ClearColor, DirectionalLight, GpuContext, Material, Mesh, RenderPlugin, Renderer,
    RendererConfig, capture_app_frame,
};
use engine::transform::{Transform, TransformPlugin};
use glam::{Mat4, Vec3, Vec4};
use image::RgbaImage;

/// The largest texture side uploaded (the generator's atlases are 1024).
const MAX_TEXTURE_DIMENSION: u32 = 8192;

/// One model to draw and where it sits in the world.
#[derive(Debug, Clone)]
pub struct Item {
    pub obj: PathBuf,
    /// Places the model as the engine imported it (engine space: the importer has already
    /// negated Z).
    pub world_from_model: Mat4,
}

impl Item {
    pub fn new(obj: &Path, world_from_model: Mat4) -> Self {
        Self {
            obj: obj.to_path_buf(),
            world_from_model,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Camera {
    /// Left-handed view space: +X right, +Y up, +Z forward.
    pub view_from_world: Mat4,
    pub fov_y_radians: f32,
    pub near: f32,
}

/// Imports `item` and spawns one entity per submesh with its MTL material. Any importer
/// warning or texture that fails to load is an error: the generator's own files must be clean.
fn spawn_item(app: &mut App, item: &Item) -> Result<()> {
    let model = import_obj(&item.obj, &ImportOptions::default())
        .with_context(|| format!("importing {} (run make-assets first)", item.obj.display()))?;
    if let Some(w) = model.report.warnings.first() {
        bail!("{}: the importer had to repair it: {w}", item.obj.display());
    }
    let world = app.world_mut();
    let submeshes = model.mesh.submeshes.clone();
    let mesh = world
        .resource_mut::<Assets<MeshData>>()
        .add_from_file(model.mesh, &item.obj);
    for (index, submesh) in submeshes.iter().enumerate() {
        let from_mtl = model
            .materials
            .get(submesh.material)
            .with_context(|| format!("{}: submesh without material", item.obj.display()))?;
        let mut texture = |path: &Option<PathBuf>, role: TextureRole| -> Result<_> {
            let Some(path) = path else {
                return Ok(None);
            };
            let (handle, error) = world.resource_mut::<Assets<TextureData>>().load_texture(
                path,
                role,
                MAX_TEXTURE_DIMENSION,
            );
            match error {
                Some(e) => Err(anyhow::Error::new(e)),
                None => Ok(Some(handle)),
            }
        };
        let material = Material {
            diffuse: texture(&from_mtl.diffuse_texture, TextureRole::Diffuse)?,
            specular: texture(&from_mtl.specular_texture, TextureRole::Specular)?,
            glow: texture(&from_mtl.glow_texture, TextureRole::Glow)?,
            normal: texture(&from_mtl.normal_texture, TextureRole::Normal)?,
            normal_strength: from_mtl.normal_strength,
            shininess: from_mtl.shininess,
            diffuse_color: Vec3::from(from_mtl.diffuse_factor),
            specular_color: Vec3::from(from_mtl.specular_factor),
            glow_color: Vec3::from(from_mtl.glow_factor),
            ..Material::default()
        };
        let index = u32::try_from(index).context("too many submeshes")?;
        world.spawn((
            Mesh::with_submesh(mesh, index),
            material,
            Transform::from_matrix(item.world_from_model),
        ));
    }
    Ok(())
}

/// Renders `items` at `width`×`height` (4× MSAA where the adapter has it) over black, lit by a
/// white directional light from `light_dir` (pointing towards the light, world space) and a
/// white ambient light, with the material weights of the seed (the render `Material` defaults).
pub fn render(
    items: &[Item],
    camera: Camera,
    light_dir: Vec3,
    width: u32,
    height: u32,
) -> Result<RgbaImage> {
    let ctx = GpuContext::headless().context(
        "previews are drawn by the engine's renderer and need a GPU adapter \
         (a software Vulkan driver such as lavapipe works)",
    )?;
    let mut renderer = Renderer::new(
        &ctx,
        RendererConfig {
            no_hot_reload: true,
            ..RendererConfig::default()
        },
    )
    .context("cannot start the renderer")?;
    let mut app = App::new();
    app.add_plugins((TransformPlugin, CameraPlugin, RenderPlugin));
    app.insert_resource(DirectionalLight {
        direction: light_dir,
        color: Vec3::ONE,
    });
    app.insert_resource(AmbientLight { color: Vec3::ONE });
    app.insert_resource(ClearColor(Vec4::new(0.0, 0.0, 0.0, 1.0)));
    for item in items {
        spawn_item(&mut app, item)?;
    }
    app.world_mut().spawn((
        EngineCamera {
            fov_y_radians: camera.fov_y_radians,
            near: camera.near,
            ..EngineCamera::default()
        },
        Transform::from_matrix(camera.view_from_world.inverse()),
    ));
    capture_app_frame(&mut renderer, &mut app, width, height).context("rendering the preview")
}
