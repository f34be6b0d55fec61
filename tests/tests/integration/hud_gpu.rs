//! GPU tests of the HUD overlay: rectangles, rings and text land on the pixels they name, in
//! their colours (sRGB-encoded by the target), alpha-blended over the frame and drawn over the
//! world; an empty HUD changes nothing; the vertex buffer stays put over thousands of frames of
//! changing text.
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
//! The captured picture is written to `hud.png` in Cargo's test temporary folder
//! (`target/tmp/`).
use anyhow::{Result, ensure};
use engine::app::App;
use engine::assets::{Assets, MeshData};
use engine::hud::{Hud, HudPlugin, font};
use engine::render::{
    CAPTURE_FORMAT, ClearColor, GpuContext, Material, Mesh, OffscreenTarget, RenderTarget,
    Renderer, RendererConfig, capture_app_frame, capture_world, read_back_rgba8,
};
use engine::transform::Transform;
use engine_tests::{app, camera_at, cube, gpu};
use glam::{Vec2, Vec3, Vec4};
use image::RgbaImage;

const W: u32 = 256;
const H: u32 = 192;
/// Largest per-channel difference from the expected sRGB byte.
const TOLERANCE: u8 = 2;

const BACKGROUND: Vec4 = Vec4::new(0.02, 0.02, 0.04, 1.0);
const RED_RECT: (Vec2, Vec2, Vec4) = (
    Vec2::new(8.0, 8.0),
    Vec2::new(40.0, 24.0),
    Vec4::new(0.8, 0.2, 0.1, 1.0),
);
const HALF_WHITE_RECT: (Vec2, Vec2, Vec4) = (
    Vec2::new(8.0, 40.0),
    Vec2::new(40.0, 24.0),
    Vec4::new(1.0, 1.0, 1.0, 0.5),
);
/// Over the cube in the middle of the frame.
const OVER_WORLD_RECT: (Vec2, Vec2, Vec4) = (
    Vec2::new(124.0, 92.0),
    Vec2::new(8.0, 8.0),
    Vec4::new(0.1, 0.7, 0.2, 1.0),
);
const TEXT_AT: Vec2 = Vec2::new(8.0, 150.0);
const TEXT_HEIGHT: f32 = 14.0;
const TEXT_COLOR: Vec4 = Vec4::new(1.0, 0.9, 0.2, 1.0);
const RING: (Vec2, f32, f32, Vec4) = (
    Vec2::new(210.0, 150.0),
    20.0,
    4.0,
    Vec4::new(0.2, 0.6, 1.0, 1.0),
);

fn renderer(ctx: &GpuContext) -> Result<Renderer> {
    Ok(engine_tests::test_renderer(ctx)?)
}

/// A lit cube in front of the camera over a dark clear colour; with `hud`, the [`HudPlugin`]
/// and a system that draws the test's elements every frame.
fn scene(hud: bool) -> App {
    let mut app = app();
    app.insert_resource(ClearColor(BACKGROUND));
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<MeshData>>().add(cube());
    world.spawn((
        Mesh::new(mesh),
        Material::default(),
        Transform::from_xyz(0.0, 0.0, 0.0),
    ));
    camera_at(&mut app, Vec3::new(0.0, 0.0, -2.5), Vec3::ZERO);
    if hud {
        app.add_plugins(HudPlugin);
        app.add_systems(engine::app::Update, draw_test_hud);
    }
    app
}

fn draw_test_hud(mut hud: bevy_ecs::prelude::ResMut<Hud>) {
    for (min, size, color) in [RED_RECT, HALF_WHITE_RECT, OVER_WORLD_RECT] {
        hud.rect(min, size, color);
    }
    hud.text(TEXT_AT, TEXT_HEIGHT, "1", TEXT_COLOR);
    hud.text(
        Vec2::new(60.0, 8.0),
        14.0,
        "SCORE 1234\nHull: 87% [ok]",
        Vec4::ONE,
    );
    let (center, radius, width, color) = RING;
    hud.ring(center, radius, width, color);
    hud.line(center - Vec2::X * 8.0, center + Vec2::X * 8.0, 2.0, color);
}

fn linear_to_srgb(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let e = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0).round() as u8
}

fn encoded(linear: Vec4) -> [u8; 3] {
    [linear.x, linear.y, linear.z].map(linear_to_srgb)
}

/// The largest channel difference between pixel (x, y) and `expected`.
fn off_by(img: &RgbaImage, x: u32, y: u32, expected: [u8; 3]) -> u8 {
    let p = img.get_pixel(x, y);
    (0..3)
        .map(|c| p[c].abs_diff(expected[c]))
        .max()
        .unwrap_or(0)
}

fn assert_pixel(img: &RgbaImage, x: u32, y: u32, expected: [u8; 3], what: &str) -> Result<()> {
    let d = off_by(img, x, y, expected);
    ensure!(
        d <= TOLERANCE,
        "{what}: pixel ({x}, {y}) is {:?}, expected {expected:?} (off by {d})",
        img.get_pixel(x, y)
    );
    Ok(())
}

fn save(img: &RgbaImage, name: &str) -> Result<()> {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    img.save(&path)?;
    println!("wrote {}", path.display());
    Ok(())
}

#[test]
fn hud_rects_text_and_ring_land_on_their_pixels_in_their_colours() -> Result<()> {
    let Some(ctx) = gpu("hud_rects_text_and_ring_land_on_their_pixels_in_their_colours") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut app = scene(true);
    let img = capture_app_frame(&mut r, &mut app, W, H)?;
    save(&img, "hud.png")?;
    let background = encoded(BACKGROUND);

    // The opaque rect: every pixel inside in its colour, the pixels around it untouched.
    let (min, size, color) = RED_RECT;
    let (x0, y0, x1, y1) = (
        min.x as u32,
        min.y as u32,
        (min.x + size.x) as u32,
        (min.y + size.y) as u32,
    );
    for y in y0..y1 {
        for x in x0..x1 {
            assert_pixel(&img, x, y, encoded(color), "inside the opaque rect")?;
        }
    }
    for x in x0 - 1..=x1 {
        assert_pixel(&img, x, y0 - 1, background, "above the opaque rect")?;
        assert_pixel(&img, x, y1, background, "below the opaque rect")?;
    }
    for y in y0..y1 {
        assert_pixel(&img, x0 - 1, y, background, "left of the opaque rect")?;
        assert_pixel(&img, x1, y, background, "right of the opaque rect")?;
    }

    // The 50 % white rect: halfway between the background and white, in linear light.
    let (min, size, color) = HALF_WHITE_RECT;
    let half = color * color.w + BACKGROUND * (1.0 - color.w);
    let centre = min + size / 2.0;
    assert_pixel(
        &img,
        centre.x as u32,
        centre.y as u32,
        encoded(half),
        "the 50 % rect blends halfway in linear light",
    )?;
    ensure!(
        off_by(&img, centre.x as u32, centre.y as u32, encoded(Vec4::ONE)) > 50,
        "the 50 % rect is not opaque"
    );

    // Drawn over the world: the rect in the middle covers the cube, which shows around it.
    let (min, size, color) = OVER_WORLD_RECT;
    let centre = min + size / 2.0;
    assert_pixel(
        &img,
        centre.x as u32,
        centre.y as u32,
        encoded(color),
        "HUD over the cube",
    )?;
    let beside = (min.x as u32 - 6, centre.y as u32);
    ensure!(
        off_by(&img, beside.0, beside.1, background) > 10,
        "no cube beside the centre rect at {beside:?}: {:?}",
        img.get_pixel(beside.0, beside.1)
    );

    // The '1': each font pixel is a 2×2 block (14 px cell), lit where the font says.
    let scale = 2;
    let mut lit = 0;
    for fy in 0..font::GLYPH_HEIGHT {
        for fx in 0..font::GLYPH_WIDTH {
            let expected = if font::is_lit('1', fx, fy) {
                lit += 1;
                encoded(TEXT_COLOR)
            } else {
                background
            };
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let x = TEXT_AT.x as u32 + fx * scale + dx;
                let y = TEXT_AT.y as u32 + fy * scale + dy;
                assert_pixel(
                    &img,
                    x,
                    y,
                    expected,
                    &format!("'1' font pixel ({fx}, {fy})"),
                )?;
            }
        }
    }
    ensure!(lit >= 7, "the '1' glyph lit only {lit} font pixels");

    // The ring: lit on its radius, clear inside (off the line) and outside.
    let (center, radius, _, color) = RING;
    for dir in [
        Vec2::Y,
        -Vec2::Y,
        Vec2::new(0.6, 0.8),
        Vec2::new(-0.8, -0.6),
    ] {
        let p = center + dir * radius;
        assert_pixel(&img, p.x as u32, p.y as u32, encoded(color), "on the ring")?;
        for r in [radius - 6.0, radius + 6.0] {
            let q = center + dir * r;
            assert_pixel(&img, q.x as u32, q.y as u32, background, "off the ring")?;
        }
    }
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

#[test]
fn an_empty_hud_leaves_the_frame_unchanged() -> Result<()> {
    let Some(ctx) = gpu("an_empty_hud_leaves_the_frame_unchanged") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut without = scene(false);
    let plain = capture_app_frame(&mut r, &mut without, W, H)?;
    let mut empty = scene(false);
    empty.add_plugins(HudPlugin);
    let with_empty_hud = capture_app_frame(&mut r, &mut empty, W, H)?;
    ensure!(plain == with_empty_hud, "an empty HUD changed the frame");
    assert_eq!(r.hud_vertex_capacity(), 0, "no HUD buffer for an empty HUD");
    // One rect, pushed after the frame's update, shows in capture_world.
    empty.world_mut().resource_mut::<Hud>().rect(
        Vec2::new(1.0, 1.0),
        Vec2::new(3.0, 3.0),
        Vec4::ONE,
    );
    let with_rect = capture_world(&mut r, empty.world_mut(), W, H)?;
    let changed = plain
        .pixels()
        .zip(with_rect.pixels())
        .filter(|(a, b)| a != b)
        .count();
    ensure!(
        changed == 9,
        "a 3×3 rect changed {changed} pixels, expected 9"
    );
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

#[test]
fn the_hud_vertex_buffer_stays_put_over_thousands_of_frames_of_changing_text() -> Result<()> {
    let Some(ctx) = gpu("the_hud_vertex_buffer_stays_put_over_thousands_of_frames") else {
        return Ok(());
    };
    let mut r = Renderer::new(
        &ctx,
        RendererConfig {
            no_hot_reload: true,
            samples: Some(1),
            ..Default::default()
        },
    )?;
    let (w, h) = (64, 48);
    let mut target = OffscreenTarget::new(&r, w, h)?;
    let mut app = app();
    app.add_plugins(HudPlugin);
    let mut most = 0usize;
    let mut capacities = Vec::new();
    for n in 0..2000u32 {
        app.update();
        {
            let mut hud = app.world_mut().resource_mut::<Hud>();
            hud.text(Vec2::new(2.0, 2.0), 7.0, &format!("SCORE {n}"), Vec4::ONE);
            hud.ring(Vec2::new(32.0, 30.0), 4.0 + (n % 12) as f32, 1.0, Vec4::ONE);
            most = most.max(hud.vertices().len());
        }
        target.render_and_wait(&mut r, app.world_mut())?;
        capacities.push(r.hud_vertex_capacity());
    }
    let last = capacities.last().copied().unwrap_or(0);
    let expected = (most as u64).next_power_of_two().max(1024);
    ensure!(
        last == expected,
        "capacity {last} vertices after 2000 frames of at most {most}: expected {expected}"
    );
    let grown = capacities.windows(2).filter(|p| p[0] != p[1]).count();
    ensure!(
        grown <= 1,
        "the HUD vertex buffer was recreated {grown} times"
    );
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}

/// Renders `app`'s last extracted frame into a new `w × h` texture of `format` and reads it
/// back (four bytes a pixel in the format's own channel order).
fn render_into(
    r: &mut Renderer,
    app: &mut App,
    format: wgpu::TextureFormat,
    (w, h): (u32, u32),
) -> Result<Vec<u8>> {
    let ctx = r.context().clone();
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("hud test target"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("hud test target view"),
        ..Default::default()
    });
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("hud test encoder"),
        });
    let target = RenderTarget {
        view: &view,
        format,
        width: w,
        height: h,
    };
    r.render(app.world_mut(), &target, &mut encoder)?;
    Ok(read_back_rgba8(&ctx, encoder, &texture, w, h)?)
}

#[test]
fn the_hud_is_drawn_into_each_target_format_and_scales_with_its_size() -> Result<()> {
    let Some(ctx) = gpu("the_hud_is_drawn_into_each_target_format_and_scales_with_its_size") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut app = app();
    app.insert_resource(ClearColor(Vec4::new(0.0, 0.0, 0.0, 1.0)));
    app.add_plugins(HudPlugin);
    let grey = Vec4::new(0.5, 0.25, 1.0, 1.0);
    app.add_systems(
        engine::app::Update,
        move |mut hud: bevy_ecs::prelude::ResMut<Hud>| {
            hud.rect(Vec2::new(4.0, 2.0), Vec2::new(2.0, 1.0), grey);
        },
    );
    app.update();
    let pixel = |bytes: &[u8], w: u32, x: u32, y: u32| -> [u8; 3] {
        let i = ((y * w + x) * 4) as usize;
        [bytes[i], bytes[i + 1], bytes[i + 2]]
    };
    // Linear target: the colour is written as it is; sRGB target: encoded.
    for (format, expected) in [
        (wgpu::TextureFormat::Rgba8Unorm, [128, 64, 255]),
        (CAPTURE_FORMAT, encoded(grey)),
    ] {
        for (w, h) in [(64u32, 16u32), (128, 48)] {
            let bytes = render_into(&mut r, &mut app, format, (w, h))?;
            let lit: Vec<(u32, u32)> = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .filter(|&(x, y)| pixel(&bytes, w, x, y) != [0, 0, 0])
                .collect();
            ensure!(
                lit == [(4, 2), (5, 2)],
                "{format:?} {w}x{h}: lit pixels {lit:?}, expected (4, 2) and (5, 2)"
            );
            let got = pixel(&bytes, w, 4, 2);
            let d = (0..3)
                .map(|c| got[c].abs_diff(expected[c]))
                .max()
                .unwrap_or(0);
            ensure!(d <= TOLERANCE, "{format:?}: {got:?}, expected {expected:?}");
        }
    }
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}
