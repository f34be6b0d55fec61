//! GPU tests of live assets: animated materials allocate nothing per frame, replaced meshes and
//! textures show the next frame in place, unused and removed assets are freed, CPU copies of
//! assets read from files are released after upload unless kept.
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
use anyhow::{Context as _, Result};
use engine::app::App;
use engine::assets::{
    Assets, ColorSpace, IMPORTER_VERSION, MeshData, SourceStamp, T3dFile, TextureData, TextureRole,
    read_t3d, write_t3d,
};
use engine::render::{
    AmbientLight, DirectionalLight, GpuAssetStats, GpuContext, Material, Mesh, MeshLod, MeshLods,
    OffscreenTarget, Renderer, RendererConfig, RetainCpuData, capture_app_frame,
};
use engine::transform::Transform;
use engine_tests::{app, camera_at, cube, gpu, quad};
use glam::Vec3;

const W: u32 = 64;
const H: u32 = 48;

fn renderer(ctx: &GpuContext) -> Renderer {
    Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            samples: Some(1),
            ..Default::default()
        },
    )
    .expect("renderer")
}

/// 100 cubes over two meshes and three diffuse textures, in view of a camera.
fn hundred_entities() -> (App, Vec<bevy_ecs::entity::Entity>) {
    let mut app = app();
    let world = app.world_mut();
    let meshes = {
        let mut m = world.resource_mut::<Assets<MeshData>>();
        [m.add(cube()), m.add(quad())]
    };
    let textures = {
        let mut t = world.resource_mut::<Assets<TextureData>>();
        [[200, 40, 40, 255], [40, 200, 40, 255], [40, 40, 200, 255]]
            .map(|c| t.add(TextureData::solid(c, ColorSpace::Srgb)))
    };
    let mut entities = Vec::new();
    for i in 0..100 {
        let (x, y) = ((i % 10) as f32, (i / 10) as f32);
        entities.push(
            world
                .spawn((
                    Mesh::new(meshes[i % 2]),
                    Material {
                        diffuse: Some(textures[i % 3]),
                        ..Material::default()
                    },
                    Transform::from_xyz(x - 4.5, y - 4.5, 12.0).with_scale(Vec3::splat(0.8)),
                ))
                .id(),
        );
    }
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    (app, entities)
}

/// Every entity gets new constants and colours derived from the frame number.
fn animate(app: &mut App, frame: u32) {
    let mut q = app.world_mut().query::<&mut Material>();
    for (i, mut m) in q.iter_mut(app.world_mut()).enumerate() {
        let t = frame as f32 * 0.37 + i as f32 * 0.11;
        m.diffuse_color = Vec3::new(t.sin().abs(), (t * 1.3).cos().abs(), 0.5);
        m.glow_color = Vec3::new(0.0, 0.0, (t * 0.7).sin().abs());
        m.c_d = 0.3 + 0.2 * t.cos().abs();
        m.shininess = 5.0 + (frame % 50) as f32;
    }
}

/// The counts a renderer holds never exceed their settled value while 100 materials change
/// every frame for 1,000 frames, and what is drawn does change.
#[test]
fn hundred_animated_materials_keep_gpu_counts_bounded_for_1000_frames() -> Result<()> {
    let Some(ctx) = gpu("animated_materials_bounded") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let (mut app, _) = hundred_entities();
    app.insert_resource(engine::camera::ViewportSize {
        width: W,
        height: H,
    });
    let mut target = OffscreenTarget::new(&r, W, H)?;
    let mut settled: Option<GpuAssetStats> = None;
    for frame in 0..1000u32 {
        animate(&mut app, frame);
        app.update();
        target.render_and_wait(&mut r, app.world_mut())?;
        let now = r.gpu_assets();
        assert_eq!(
            *app.world().resource::<GpuAssetStats>(),
            now,
            "the resource mirrors the renderer"
        );
        match settled {
            None => settled = Some(now),
            Some(s) => {
                assert_eq!(now.meshes, 2, "frame {frame}: two meshes");
                assert_eq!(now.textures, 3, "frame {frame}: three textures");
                assert!(
                    now.texture_sets <= s.texture_sets
                        && now.material_slots <= s.material_slots
                        && now.total_bytes() <= s.total_bytes(),
                    "frame {frame}: {now:?} grew past {s:?}"
                );
            }
        }
    }
    let s = settled.context("no frame")?;
    assert_eq!(s.texture_sets, 3, "one bind group per texture: {s:?}");
    assert!(s.material_slots >= 100 && s.material_slots <= 128, "{s:?}");
    // The animation reaches the screen: two frames with different colours differ.
    animate(&mut app, 0);
    let a = capture_app_frame(&mut r, &mut app, W, H)?;
    animate(&mut app, 7);
    let b = capture_app_frame(&mut r, &mut app, W, H)?;
    assert_ne!(a, b, "changed materials must change the picture");
    assert_eq!(r.gpu_assets(), s, "capturing allocates no asset either");
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

/// A quad filling the centre with a red texture, seen head on.
fn red_quad_scene() -> (
    App,
    engine::assets::Handle<MeshData>,
    engine::assets::Handle<TextureData>,
) {
    let mut app = app();
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<MeshData>>().add(quad());
    let texture = world
        .resource_mut::<Assets<TextureData>>()
        .add(TextureData::solid([255, 0, 0, 255], ColorSpace::Srgb));
    world.spawn((
        Mesh::new(mesh),
        Material {
            glow: Some(texture),
            glow_color: Vec3::ONE,
            c_d: 0.0,
            c_s: 0.0,
            c_a: 0.0,
            c_g: 1.0,
            ..Material::default()
        },
        // Near enough to fill the view but for the edges.
        Transform::from_xyz(0.0, 0.0, 1.5),
    ));
    world.insert_resource(AmbientLight { color: Vec3::ZERO });
    world.insert_resource(DirectionalLight::default());
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    (app, mesh, texture)
}

#[test]
fn replaced_mesh_and_texture_show_the_next_frame_without_growing_the_counts() -> Result<()> {
    let Some(ctx) = gpu("replace_assets") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let (mut app, mesh, texture) = red_quad_scene();
    let before = capture_app_frame(&mut r, &mut app, W, H)?;
    let counts = r.gpu_assets();
    assert_eq!((counts.meshes, counts.textures), (1, 1), "{counts:?}");
    let centre = |img: &image::RgbaImage| img.get_pixel(W / 2, H / 2).0;
    let corner = |img: &image::RgbaImage| img.get_pixel(W / 8, H / 8).0;
    assert_eq!(centre(&before), [255, 0, 0, 255], "red texture");
    assert_eq!(
        corner(&before),
        [255, 0, 0, 255],
        "the quad fills the corner"
    );

    let world = app.world_mut();
    world
        .resource_mut::<Assets<TextureData>>()
        .replace(
            texture,
            TextureData::solid([0, 255, 0, 255], ColorSpace::Srgb),
        )
        .context("replace texture")?;
    let green = capture_app_frame(&mut r, &mut app, W, H)?;
    assert_eq!(
        centre(&green),
        [0, 255, 0, 255],
        "the new texture, next frame"
    );
    assert_eq!(r.gpu_assets(), counts, "replacing a texture grows nothing");

    let mut small = quad();
    for v in &mut small.vertices {
        v.position = (Vec3::from(v.position) * 0.25).to_array();
    }
    small.bounds = engine::assets::Aabb {
        min: [-0.25, -0.25, 0.0],
        max: [0.25, 0.25, 0.0],
    };
    app.world_mut()
        .resource_mut::<Assets<MeshData>>()
        .replace(mesh, small)
        .context("replace mesh")?;
    let shrunk = capture_app_frame(&mut r, &mut app, W, H)?;
    assert_eq!(centre(&shrunk), [0, 255, 0, 255], "still covers the centre");
    assert_ne!(corner(&shrunk), [0, 255, 0, 255], "the new, smaller mesh");
    let after = r.gpu_assets();
    assert_eq!(
        (after.meshes, after.textures, after.texture_sets),
        (counts.meshes, counts.textures, counts.texture_sets),
        "replacing a mesh grows nothing: {after:?} vs {counts:?}"
    );
    assert!(after.mesh_bytes <= counts.mesh_bytes, "{after:?}");
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

/// A renderer that drew [`hundred_entities`] once, with every CPU copy kept
/// ([`RetainCpuData::all`]), so GPU copies nothing uses can be freed (they can be uploaded
/// again).
fn hundred_entities_drawn_keeping_cpu_copies(
    ctx: &GpuContext,
) -> Result<(Renderer, App, Vec<bevy_ecs::entity::Entity>)> {
    let mut r = renderer(ctx);
    let (mut app, entities) = hundred_entities();
    app.insert_resource(RetainCpuData {
        all: true,
        ..Default::default()
    });
    capture_app_frame(&mut r, &mut app, W, H)?;
    assert_eq!(r.gpu_assets().meshes, 2, "both meshes are drawn");
    Ok((r, app, entities))
}

#[test]
fn every_level_of_detail_of_a_drawn_entity_stays_on_the_gpu() -> Result<()> {
    let Some(ctx) = gpu("lods_stay") else {
        return Ok(());
    };
    let (mut r, mut app, entities) = hundred_entities_drawn_keeping_cpu_copies(&ctx)?;
    let mesh = |app: &App, e| app.world().get::<Mesh>(e).map(|m| m.mesh);
    let (near, far) = (
        mesh(&app, entities[0]).context("mesh 0")?,
        mesh(&app, entities[1]).context("mesh 1")?,
    );
    for e in &entities[1..] {
        app.world_mut().despawn(*e);
    }
    // The one entity left draws its near mesh; its far level is not drawn this frame.
    let lods = MeshLods::new(
        near,
        vec![MeshLod {
            mesh: far,
            distance: 1e9,
        }],
    )?;
    app.world_mut().entity_mut(entities[0]).insert(lods);
    capture_app_frame(&mut r, &mut app, W, H)?;
    r.free_unused(app.world_mut());
    assert_eq!(
        r.gpu_assets().meshes,
        2,
        "the level the entity may switch to next frame stays"
    );
    app.world_mut().entity_mut(entities[0]).remove::<MeshLods>();
    r.free_unused(app.world_mut());
    assert_eq!(r.gpu_assets().meshes, 1, "without levels it is unused");
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

#[test]
fn unused_and_removed_assets_are_freed() -> Result<()> {
    let Some(ctx) = gpu("free_unused") else {
        return Ok(());
    };
    let (mut r, mut app, entities) = hundred_entities_drawn_keeping_cpu_copies(&ctx)?;
    assert_eq!(r.gpu_assets().textures, 3);
    // Only the entities with mesh 0 and texture 0 stay (i % 6 == 0).
    for (i, e) in entities.iter().enumerate() {
        if i % 6 != 0 {
            app.world_mut().despawn(*e);
        }
    }
    capture_app_frame(&mut r, &mut app, W, H)?;
    r.free_unused(app.world_mut());
    let s = r.gpu_assets();
    assert_eq!((s.meshes, s.textures), (1, 1), "{s:?}");

    // Without a call, a sweep frees within SWEEP_INTERVAL frames: remove the last mesh from
    // its Assets.
    let mesh = app.world().get::<Mesh>(entities[0]).context("mesh")?.mesh;
    app.world_mut()
        .resource_mut::<Assets<MeshData>>()
        .remove(mesh)
        .context("remove")?;
    for _ in 0..=engine::render::SWEEP_INTERVAL {
        capture_app_frame(&mut r, &mut app, W, H)?;
    }
    let s = *app.world().resource::<GpuAssetStats>();
    assert_eq!(s.meshes, 0, "a mesh removed from Assets is freed: {s:?}");
    assert_eq!(s.mesh_bytes, 0, "{s:?}");
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

/// [`red_quad_scene`] with its mesh and texture read from files in `dir` (a `.t3d` and a
/// PNG), as a scene loads them: the renderer may drop their CPU copies, a file gives them back.
fn red_quad_from_files(
    dir: &std::path::Path,
) -> Result<(
    App,
    engine::assets::Handle<MeshData>,
    engine::assets::Handle<TextureData>,
)> {
    let (mut app, mesh, texture) = red_quad_scene();
    let mesh_path = dir.join("quad.t3d");
    write_t3d(
        &mesh_path,
        &T3dFile {
            mesh: quad(),
            source_hash: 0,
            importer_version: IMPORTER_VERSION,
            source_stamp: SourceStamp::UNKNOWN,
            material_libraries: Vec::new(),
            warnings: Vec::new(),
        },
    )?;
    let png = dir.join("red.png");
    image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 0, 0, 255])).save(&png)?;
    let world = app.world_mut();
    let from_file = world
        .resource_mut::<Assets<MeshData>>()
        .add_from_file(read_t3d(&mesh_path)?.mesh, &mesh_path);
    let (red, error) =
        world
            .resource_mut::<Assets<TextureData>>()
            .load_texture(&png, TextureRole::Glow, 4096);
    anyhow::ensure!(error.is_none(), "{error:?}");
    for (mut m, mut material) in world.query::<(&mut Mesh, &mut Material)>().iter_mut(world) {
        m.mesh = from_file;
        material.glow = Some(red);
    }
    world.resource_mut::<Assets<MeshData>>().remove(mesh);
    world.resource_mut::<Assets<TextureData>>().remove(texture);
    Ok((app, from_file, red))
}

#[test]
fn cpu_copies_of_file_assets_are_released_after_upload_unless_kept() -> Result<()> {
    let Some(ctx) = gpu("release_cpu_data") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let dir = tempfile::tempdir()?;
    let (mut app, mesh, texture) = red_quad_from_files(dir.path())?;
    // Listed in RetainCpuData: kept although its file could give it back.
    let kept_path = dir.path().join("kept.t3d");
    std::fs::copy(dir.path().join("quad.t3d"), &kept_path)?;
    let kept = app
        .world_mut()
        .resource_mut::<Assets<MeshData>>()
        .add_from_file(cube(), &kept_path);
    // Made in code: nothing could read it again, so it is kept.
    let made = app
        .world_mut()
        .resource_mut::<Assets<MeshData>>()
        .add(cube());
    let mut retain = RetainCpuData::default();
    retain.meshes.insert(kept);
    app.insert_resource(retain);
    app.world_mut()
        .spawn((Mesh::new(kept), Transform::from_xyz(0.0, 0.0, 3.0)));
    app.world_mut()
        .spawn((Mesh::new(made), Transform::from_xyz(0.0, 0.0, 4.0)));
    let first = capture_app_frame(&mut r, &mut app, W, H)?;
    let meshes = app.world().resource::<Assets<MeshData>>();
    let released = meshes.get(mesh).context("mesh")?;
    assert!(released.is_released(), "vertices and indices dropped");
    assert_eq!(released.submeshes.len(), 1, "submesh ranges stay");
    assert_eq!(released.bounds.max, [1.0, 1.0, 0.0], "bounds stay");
    assert!(
        !meshes.get(kept).context("kept")?.is_released(),
        "a mesh listed in RetainCpuData keeps its data"
    );
    assert!(
        !meshes.get(made).context("made")?.is_released(),
        "a mesh made in code keeps its data"
    );
    let textures = app.world().resource::<Assets<TextureData>>();
    let t = textures.get(texture).context("texture")?;
    assert!(t.is_released() && t.width == 1, "texels dropped, size kept");
    // Drawing goes on from the GPU copies.
    let second = capture_app_frame(&mut r, &mut app, W, H)?;
    assert_eq!(first, second, "the released assets still draw");
    let centre = second.get_pixel(W / 2, H / 2).0;
    assert_eq!(centre, [255, 0, 0, 255]);
    Ok(())
}
