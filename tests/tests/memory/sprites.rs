//! Sprites that change every frame for thousands of frames keep the renderer's sprite
//! resources and the process's resident memory flat.
use anyhow::{Context as _, Result};
use engine::app::{App, Time};
use engine::assets::{Assets, ColorSpace, TextureData};
use engine::particles::ParticleEmitter;
use engine::render::{FrameStats, Renderer};
use engine::sprite::{Sprite, SpriteBlend};
use engine::transform::Transform;
use engine_tests::{camera_at, gpu, memory_test_setup, resident_bytes};
use glam::{Vec3, Vec4};
use std::time::Duration;

#[test]
fn sprites_changing_every_frame_keep_gpu_resources_and_memory_flat() -> Result<()> {
    let _serial = super::serial();
    let Some(ctx) = gpu("sprite_memory_flat") else {
        return Ok(());
    };
    if resident_bytes().is_none() {
        println!("SKIP sprite_memory_flat: no /proc/self/statm on this system");
        return Ok(());
    }
    let (mut renderer, mut target, mut app) = memory_test_setup(&ctx, 64, 48)?;
    app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)));
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    let textures: Vec<_> = {
        let mut t = app.world_mut().resource_mut::<Assets<TextureData>>();
        (0..3)
            .map(|i| {
                t.add(TextureData::solid(
                    [80 * i, 200, 255, 200],
                    ColorSpace::Srgb,
                ))
            })
            .collect()
    };
    app.world_mut().spawn((
        ParticleEmitter {
            rate_per_second: 600.0,
            lifetime_secs: (0.2, 0.8),
            max_particles: 2000,
            ..ParticleEmitter::default()
        },
        Transform::from_xyz(0.0, 0.0, 8.0),
    ));
    let mut frame = |renderer: &mut Renderer, app: &mut App, n: u32| -> Result<()> {
        // A different number of sprites, with other textures, colours and places, every frame.
        let world = app.world_mut();
        let old: Vec<_> = world
            .query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<Sprite>>()
            .iter(world)
            .collect();
        for e in old {
            world.despawn(e);
        }
        for i in 0..(20 + n % 50) {
            let t = (n + i) as f32 * 0.1;
            world.spawn((
                Sprite {
                    texture: Some(textures[((n + i) % 3) as usize]),
                    color: Vec4::new(t.sin().abs(), 0.5, 1.0, 0.5),
                    blend: if i % 2 == 0 {
                        SpriteBlend::Alpha
                    } else {
                        SpriteBlend::Additive
                    },
                    ..Sprite::default()
                },
                Transform::from_xyz(t.sin() * 3.0, t.cos() * 2.0, 6.0 + (i % 7) as f32),
            ));
        }
        app.update();
        target.render_and_wait(renderer, app.world_mut())?;
        Ok(())
    };
    for n in 0..200 {
        frame(&mut renderer, &mut app, n)?;
    }
    let start = resident_bytes().context("/proc/self/statm")?;
    let resources = renderer.sprite_resources();
    for n in 200..2200 {
        frame(&mut renderer, &mut app, n)?;
    }
    let end = resident_bytes().context("/proc/self/statm")?;
    let stats = *app.world().resource::<FrameStats>();
    assert!(
        stats.sprites > 20 && stats.draw_calls > 3,
        "sprites and particles were drawn: {stats:?}"
    );
    let (capacity, bind_groups) = renderer.sprite_resources();
    assert_eq!(
        bind_groups, resources.1,
        "texture bind groups stay as they were after warm-up"
    );
    assert!(
        capacity <= (2000u64 + 70).next_power_of_two(),
        "the instance buffer is bounded by the most sprites a frame can hold: {capacity}"
    );
    assert!(
        resources.1 <= 4,
        "one bind group per texture (and white): {resources:?}"
    );
    let growth = end.saturating_sub(start) as f64 / 1e6;
    println!("sprite_memory_flat: {growth:.1} MB growth over 2,000 frames");
    assert!(
        growth < 16.0,
        "resident memory grew {growth:.1} MB over 2,000 frames"
    );
    Ok(())
}
