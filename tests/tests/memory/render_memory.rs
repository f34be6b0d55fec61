//! Resident memory of a game that animates the materials of 100 entities every frame for
//! 3,000 frames stays flat (well under 40 MB of growth). Its own test binary, so no other test
//! allocates in the same process while it measures. Linux only (reads `/proc/self/statm`).
//!
//! Without an adapter it prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
use anyhow::{Context as _, Result};
use engine::assets::{Assets, ColorSpace, MeshData, TextureData};
use engine::render::{Material, Mesh};
use engine::transform::Transform;
use engine_tests::{camera_at, cube, gpu, memory_test_setup, resident_bytes};
use glam::Vec3;

#[test]
fn animating_100_materials_for_3000_frames_holds_memory_flat() -> Result<()> {
    let _serial = super::serial();
    let Some(ctx) = gpu("memory_flat") else {
        return Ok(());
    };
    if resident_bytes().is_none() {
        println!("SKIP memory_flat: no /proc/self/statm on this system");
        return Ok(());
    }
    let (w, h) = (64, 48);
    let (mut renderer, mut target, mut app) = memory_test_setup(&ctx, w, h)?;
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<MeshData>>().add(cube());
    let texture = world
        .resource_mut::<Assets<TextureData>>()
        .add(TextureData::solid([200, 200, 200, 255], ColorSpace::Srgb));
    for i in 0..100 {
        let (x, y) = ((i % 10) as f32, (i / 10) as f32);
        world.spawn((
            Mesh::new(mesh),
            Material {
                diffuse: Some(texture),
                ..Material::default()
            },
            Transform::from_xyz(x - 4.5, y - 4.5, 12.0).with_scale(Vec3::splat(0.8)),
        ));
    }
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    let mut frame = |app: &mut engine::app::App, n: u32| -> Result<()> {
        let mut q = app.world_mut().query::<&mut Material>();
        for (i, mut m) in q.iter_mut(app.world_mut()).enumerate() {
            // A new value every frame for every entity: every frame is 100 new material keys.
            let t = n as f32 * 0.013 + i as f32 * 0.07;
            m.diffuse_color = Vec3::new(t.sin().abs(), t.cos().abs(), 0.5);
            m.glow_color = Vec3::splat((t * 3.0).sin().abs());
            m.c_s = 0.2 + 0.2 * t.sin().abs();
        }
        app.update();
        target.render_and_wait(&mut renderer, app.world_mut())?;
        Ok(())
    };
    // Warm up: caches, allocator pools and the driver settle.
    for n in 0..200 {
        frame(&mut app, n)?;
    }
    let start = resident_bytes().context("/proc/self/statm")?;
    for n in 200..3200 {
        frame(&mut app, n)?;
    }
    let end = resident_bytes().context("/proc/self/statm")?;
    let growth = end.saturating_sub(start);
    println!(
        "resident memory over 3,000 animated frames: {:.1} MB -> {:.1} MB, growth {:.2} MB",
        start as f64 / 1e6,
        end as f64 / 1e6,
        growth as f64 / 1e6
    );
    assert!(
        growth < 40_000_000,
        "resident memory grew by {:.1} MB over 3,000 frames",
        growth as f64 / 1e6
    );
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}
