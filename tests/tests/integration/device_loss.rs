//! A lost GPU device: the renderer replaces it and the frame goes on. The default scene (its
//! model files, textures, skybox and terrain: every kind of asset a file gives back) and a
//! mesh made in code are drawn; the device is destroyed (as a driver reset would lose it);
//! the next capture recovers and draws the same picture on a new device, from assets read
//! again from their files.
use anyhow::{Context as _, Result, ensure};
use engine::assets::{Assets, MeshData, TextureData};
use engine::render::{
    GpuAssetStats, GpuContext, Mesh, Pass, PassStats, RecordContext, Renderer, RendererConfig,
    capture_app_frame, capture_world, passes,
};
use engine::scene::{ScenePlugin, load_scene};
use engine::terrain::TerrainPlugin;
use engine::transform::Transform;
use engine_tests::{app, capture_logs, cube, gpu, logged};
use std::path::Path;

const W: u32 = 160;
const H: u32 = 90;

/// A game's pass that draws nothing: it must come back after the cockpit pass.
#[derive(Debug)]
struct Marker;

impl Pass for Marker {
    fn label(&self) -> &'static str {
        "marker"
    }
    fn record(&mut self, _ctx: &mut RecordContext<'_>) -> PassStats {
        PassStats::default()
    }
}

#[test]
fn a_lost_device_is_replaced_and_the_scene_drawn_again_from_its_files() -> Result<()> {
    // Availability only: this test destroys its device, so it makes one of its own.
    if gpu("device_loss").is_none() {
        return Ok(());
    }
    capture_logs(log::LevelFilter::Warn);
    let ctx = GpuContext::headless_with_backends(engine::render::wgpu::Backends::VULKAN)?;
    let mut renderer = Renderer::new(
        &ctx,
        RendererConfig {
            no_hot_reload: true,
            samples: Some(1),
            ..Default::default()
        },
    )?;
    renderer.insert_pass_after(passes::COCKPIT, Marker)?;
    let mut app = app();
    app.add_plugins((ScenePlugin, TerrainPlugin));
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/cockpit.ron");
    load_scene(app.world_mut(), &scene)?;
    // A mesh made in code: nothing could read it again, so it keeps its CPU copy.
    let made = app
        .world_mut()
        .resource_mut::<Assets<MeshData>>()
        .add(cube());
    app.world_mut()
        .spawn((Mesh::new(made), Transform::from_xyz(0.0, 0.0, 6.0)));
    let before = capture_app_frame(&mut renderer, &mut app, W, H)?;
    let stats = *app.world().resource::<GpuAssetStats>();
    let world = app.world();
    let released_meshes = world
        .resource::<Assets<MeshData>>()
        .iter()
        .filter(|(_, m)| m.is_released())
        .count();
    ensure!(
        released_meshes > 0 && stats.skybox_bytes > 0 && stats.terrain_bytes > 0,
        "the scene's models, sky and terrain are on the GPU only: {stats:?}"
    );
    let kept = world
        .resource::<Assets<MeshData>>()
        .get(made)
        .context("made")?;
    ensure!(
        !kept.is_released(),
        "a mesh made in code keeps its CPU copy"
    );
    let labels = renderer.pass_labels();

    ctx.device.destroy();
    // The device-lost callback runs when the device is next maintained.
    let _ = ctx.device.poll(engine::render::wgpu::PollType::Poll);
    ensure!(ctx.is_lost(), "the destroyed device is lost");
    // The same extracted frame, drawn again: the capture recovers on the way.
    let after = capture_world(&mut renderer, app.world_mut(), W, H)?;
    let new = renderer.context().clone();
    ensure!(!new.is_lost(), "the renderer draws on a new device");
    ensure!(
        before == after,
        "the frame after the loss is the frame before it"
    );
    let again = *app.world().resource::<GpuAssetStats>();
    ensure!(
        (
            again.meshes,
            again.textures,
            again.skybox_bytes,
            again.terrain_bytes
        ) == (
            stats.meshes,
            stats.textures,
            stats.skybox_bytes,
            stats.terrain_bytes
        ),
        "every asset is on the new device: {again:?}, before {stats:?}"
    );
    let world = app.world();
    ensure!(
        world
            .resource::<Assets<MeshData>>()
            .iter()
            .filter(|(_, m)| m.is_released())
            .count()
            == released_meshes,
        "the meshes read again are released again after their upload"
    );
    ensure!(
        world
            .resource::<Assets<TextureData>>()
            .iter()
            .all(|(h, t)| t.is_released()
                || world.resource::<Assets<TextureData>>().path(h).is_none()),
        "every texture from a file is on the GPU only again"
    );
    ensure!(
        renderer.pass_labels() == labels,
        "the game's pass is back in its place: {:?}",
        renderer.pass_labels()
    );
    let lines = logged(log::Level::Warn, "GPU device was lost");
    ensure!(lines.len() == 1, "one line says what happened: {lines:?}");
    // And the frames after it go on.
    let next = capture_app_frame(&mut renderer, &mut app, W, H)?;
    ensure!(next.dimensions() == (W, H));
    ensure!(
        new.uncaptured_error_count() == 0,
        "no validation error on the new device"
    );
    Ok(())
}
