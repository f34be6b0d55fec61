//! GPU tests of the sprite pass: alpha sprites blend back to front whatever order they were
//! spawned in, the world's depth hides sprites behind opaque geometry, a particle burst at a
//! fixed frame matches its golden image. (That sprites changing every frame for thousands of
//! frames keep the renderer's sprite resources and memory flat is in the memory tests.)
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
//! Golden references live in `tests/golden/`; `UPDATE_GOLDEN=1` rewrites them, a missing one
//! fails.
use crate::golden::check_golden;
use anyhow::{Context as _, Result};
use engine::app::{App, Time};
use engine::assets::{Assets, ColorSpace, MeshData, TextureData};
use engine::particles::ParticleEmitter;
use engine::render::{FrameStats, GpuContext, Material, Mesh, Renderer, capture_app_frame};
use engine::sprite::{Sprite, SpriteBlend};
use engine::transform::Transform;
use engine_tests::{app, camera_at, cube, gpu};
use glam::{Vec2, Vec3, Vec4};
use image::RgbaImage;
use std::path::Path;
use std::time::Duration;

const W: u32 = 128;
const H: u32 = 96;

fn renderer(ctx: &GpuContext) -> Result<Renderer> {
    Ok(engine_tests::test_renderer(ctx)?)
}

/// The shared test app (its render plugin brings sprites and particles) with a fixed 1/60 s step, camera at the origin
/// looking down +Z.
fn sprite_app() -> App {
    let mut app = app();
    app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)));
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    app
}

fn plain(color: Vec4, size: f32) -> Sprite {
    Sprite {
        size: Vec2::splat(size),
        color,
        ..Sprite::default()
    }
}

fn pixel(image: &RgbaImage, x: u32, y: u32) -> [u8; 4] {
    image.get_pixel(x, y).0
}

#[test]
fn overlapping_alpha_sprites_show_the_nearer_in_front_whatever_the_spawn_order() -> Result<()> {
    let Some(ctx) = gpu("alpha_sprite_order") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let red = (
        plain(Vec4::new(1.0, 0.0, 0.0, 0.6), 1.0),
        Vec3::new(-0.3, 0.0, 5.0),
    );
    let blue = (
        plain(Vec4::new(0.0, 0.0, 1.0, 0.6), 1.6),
        Vec3::new(0.3, 0.0, 8.0),
    );
    let mut images = Vec::new();
    for order in [[red, blue], [blue, red]] {
        let mut app = sprite_app();
        for (sprite, at) in order {
            app.world_mut()
                .spawn((sprite, Transform::from_translation(at)));
        }
        let image = capture_app_frame(&mut r, &mut app, W, H)?;
        let stats = *app.world().resource::<FrameStats>();
        assert_eq!(stats.sprites, 2, "two sprite instances laid out");
        let [rr, _, bb, _] = pixel(&image, W / 2, H / 2);
        // Nearer red over farther blue: red 0.6, blue 0.6 × 0.4 = 0.24 (linear) at the overlap.
        assert!(
            rr > bb + 40,
            "the overlap shows the nearer (red) sprite on top: {:?}",
            pixel(&image, W / 2, H / 2)
        );
        assert!(
            bb > 60,
            "and the blue one through it: {:?}",
            pixel(&image, W / 2, H / 2)
        );
        images.push(image);
    }
    let differing = images[0]
        .pixels()
        .zip(images[1].pixels())
        .filter(|(a, b)| (0..4).any(|c| a.0[c].abs_diff(b.0[c]) > 2))
        .count();
    assert_eq!(differing, 0, "spawn order does not change the picture");
    Ok(())
}

#[test]
fn a_sprite_behind_an_opaque_cube_is_hidden_and_one_in_front_is_not() -> Result<()> {
    let Some(ctx) = gpu("sprite_depth_test") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let shot = |r: &mut Renderer, sprite_z: Option<f32>| -> Result<RgbaImage> {
        let mut app = sprite_app();
        let world = app.world_mut();
        let mesh = world.resource_mut::<Assets<MeshData>>().add(cube());
        world.spawn((
            Mesh::new(mesh),
            Material::default(),
            Transform::from_xyz(0.0, 0.0, 5.0).with_scale(Vec3::splat(1.5)),
        ));
        if let Some(z) = sprite_z {
            world.spawn((
                plain(Vec4::new(0.0, 1.0, 0.0, 1.0), 8.0),
                Transform::from_xyz(0.0, 0.0, z),
            ));
        }
        Ok(capture_app_frame(r, &mut app, W, H)?)
    };
    let none = shot(&mut r, None)?;
    let behind = shot(&mut r, Some(9.0))?;
    let in_front = shot(&mut r, Some(3.0))?;
    let centre = |i: &RgbaImage| pixel(i, W / 2, H / 2);
    let close = |a: [u8; 4], b: [u8; 4]| (0..3).all(|c| a[c].abs_diff(b[c]) <= 2);
    assert!(
        close(centre(&behind), centre(&none)),
        "behind the cube the sprite is hidden: {:?} vs {:?}",
        centre(&behind),
        centre(&none)
    );
    let beside = pixel(&behind, W / 2, H * 3 / 4);
    assert!(
        beside[1] > 200 && beside[0] < 40,
        "around the cube the sprite behind it shows: {beside:?}"
    );
    assert!(
        centre(&in_front)[1] > 200 && centre(&in_front)[0] < 40,
        "in front of the cube it covers it: {:?}",
        centre(&in_front)
    );
    Ok(())
}

fn glow_texture(world: &mut bevy_ecs::world::World) -> Result<engine::assets::Handle<TextureData>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/sprites/glow.png");
    let data = engine::assets::load_texture(&path, ColorSpace::Srgb, 1024)
        .with_context(|| format!("loading {}", path.display()))?;
    Ok(world.resource_mut::<Assets<TextureData>>().add(data))
}

#[test]
fn a_particle_burst_at_frame_20_matches_its_golden_image() -> Result<()> {
    let Some(ctx) = gpu("particle_burst_golden") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut shots = Vec::new();
    for _ in 0..2 {
        let mut app = sprite_app();
        let world = app.world_mut();
        let glow = glow_texture(world)?;
        let mut boom = ParticleEmitter::burst(200);
        boom.lifetime_secs = (0.6, 1.2);
        boom.speed = (3.0, 6.0);
        boom.drag = 1.5;
        boom.gravity = Vec3::new(0.0, -1.0, 0.0);
        boom.size = (0.5, 1.2);
        boom.color = (Vec4::new(1.0, 0.7, 0.3, 1.0), Vec4::new(0.8, 0.1, 0.0, 0.0));
        boom.texture = Some(glow);
        boom.blend = SpriteBlend::Additive;
        boom.seed = 2024;
        let entity = world.spawn((boom, Transform::from_xyz(0.0, 0.0, 6.0))).id();
        for _ in 0..19 {
            app.update();
        }
        let image = capture_app_frame(&mut r, &mut app, W, H)?;
        let live = app
            .world()
            .get::<engine::particles::ParticleState>(entity)
            .map(|s| s.len());
        assert_eq!(live, Some(200), "all 200 alive at frame 20 (life >= 0.6 s)");
        assert_eq!(app.world().resource::<FrameStats>().sprites, 200);
        shots.push(image);
    }
    let lit = shots[0].pixels().filter(|p| p.0[0] > 80).count();
    assert!(lit > 200, "the burst lights a cloud of pixels: {lit}");
    assert_eq!(
        shots[0].as_raw(),
        shots[1].as_raw(),
        "the same seed draws the same frame"
    );
    check_golden("particle_burst", &shots[0])
}
