//! Terrain memory stays flat while the camera moves, and replacing the terrain frees the old
//! GPU copy.
use anyhow::{Context as _, Result, ensure};
use engine::app::App;
use engine::assets::Assets;
use engine::render::Renderer;
use engine::terrain::{Terrain, TerrainData};
use engine::transform::Transform;
use engine_tests::terrain::{add_terrain, camera, coloured_hills};
use engine_tests::{gpu, memory_test_setup, resident_bytes};
use glam::Vec3;

#[test]
fn terrain_memory_stays_flat_while_the_camera_moves() -> Result<()> {
    let _serial = super::serial();
    let Some(ctx) = gpu("terrain_memory_stays_flat_while_the_camera_moves") else {
        return Ok(());
    };
    let Some(_) = resident_bytes() else {
        println!("SKIP terrain_memory_stays_flat_while_the_camera_moves: no /proc");
        return Ok(());
    };
    let (mut renderer, mut target, mut app) = memory_test_setup(&ctx, 128, 64)?;
    add_terrain(&mut app, coloured_hills(513, 2048.0));
    let cam = camera(
        &mut app,
        Vec3::new(0.0, 200.0, 0.0),
        Vec3::new(1.0, -0.3, 0.0),
    );
    let mut frame = |app: &mut App, renderer: &mut Renderer, i: u32| -> Result<()> {
        let t = i as f32 * 0.05;
        if let Some(mut tr) = app.world_mut().get_mut::<Transform>(cam) {
            tr.translation = Vec3::new(
                800.0 * t.cos(),
                150.0 + 600.0 * (0.3 * t).sin().abs(),
                800.0 * t.sin(),
            );
            tr.look_to(Vec3::new(-t.sin(), -0.3, t.cos()), Vec3::Y);
        }
        app.update();
        target.render_and_wait(renderer, app.world_mut())?;
        Ok(())
    };
    // Warm up over a whole loop of the path, so every buffer reached its size.
    for i in 0..130 {
        frame(&mut app, &mut renderer, i)?;
    }
    let resources = renderer.terrain_resources();
    // 513² R32Float heights, and two 256² RGBA8 maps with their mip chains.
    let chain: u64 = (0..9).map(|level| (256u64 >> level).pow(2) * 4).sum();
    let expected = 513 * 513 * 4 + 2 * chain;
    ensure!(
        resources.0 == expected && renderer.gpu_assets().terrain_bytes == resources.0,
        "the terrain's GPU bytes ({}) are counted in the GPU asset total ({:?}), about {expected}",
        resources.0,
        renderer.gpu_assets()
    );
    let before = resident_bytes().unwrap_or(0);
    for i in 0..300 {
        frame(&mut app, &mut renderer, i)?;
    }
    let after = resident_bytes().unwrap_or(0);
    ensure!(
        renderer.terrain_resources() == resources,
        "terrain GPU resources changed: {resources:?} -> {:?}",
        renderer.terrain_resources()
    );
    let growth = after.saturating_sub(before);
    ensure!(
        growth < 8 << 20,
        "resident memory grew by {growth} bytes over 300 frames"
    );
    // Replacing the terrain frees the old GPU copy. Each copy is about 1.8 MB (513² R32Float
    // heights, two 256² maps with mips), held in process memory on a software adapter: 24
    // replacements that leaked would grow it by over 40 MB.
    let handle = app
        .world_mut()
        .query::<&Terrain>()
        .iter(app.world())
        .next()
        .map(|t| t.data)
        .context("terrain")?;
    let before = resident_bytes().unwrap_or(0);
    for i in 0..24 {
        app.world_mut()
            .resource_mut::<Assets<TerrainData>>()
            .replace(handle, coloured_hills(513, 2048.0));
        frame(&mut app, &mut renderer, i)?;
        ensure!(
            renderer.terrain_resources().0 == resources.0,
            "replacement {i}: the terrain's GPU bytes changed"
        );
    }
    let growth = resident_bytes().unwrap_or(0).saturating_sub(before);
    ensure!(
        growth < 16 << 20,
        "resident memory grew by {growth} bytes over 24 replacements: old copies kept"
    );
    Ok(())
}
