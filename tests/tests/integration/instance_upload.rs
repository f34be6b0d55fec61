//! Instances computed straight into a renderer's GPU buffer (from its first prepared frame on)
//! hold what packing them on the CPU gives: every frame, with two renderers drawing one world,
//! with frames that are extracted but never drawn, and after a renderer is dropped. Each case
//! runs both ways a renderer takes them: into mapped instance buffers the frame draws from
//! (where the GPU reads host memory, as on lavapipe) and through staging memory (a discrete
//! GPU's path, forced with `RendererConfig::staged_instances`).
use anyhow::Result;
use engine::app::App;
use engine::assets::{Assets, MeshData};
use engine::render::{GpuContext, InstanceData, Material, Mesh, RenderBatches, Renderer};
use engine::transform::Transform;
use engine_tests::{
    app, camera_at, cube, gpu, packed_instances, test_renderer, test_renderer_staged,
};
use glam::Vec3;

/// Cubes over two meshes and two materials, in view of the camera.
fn scene(n: usize) -> App {
    let mut app = app();
    camera_at(&mut app, Vec3::new(0.0, 0.0, -40.0), Vec3::ZERO);
    let world = app.world_mut();
    let meshes = [cube(), cube()].map(|m| world.resource_mut::<Assets<MeshData>>().add(m));
    for i in 0..n {
        world.spawn((
            Mesh::new(meshes[i % 2]),
            Material {
                c_d: [0.3, 0.6][i / 2 % 2],
                ..Material::default()
            },
            Transform::from_xyz((i % 20) as f32 - 10.0, (i / 20 % 20) as f32 - 10.0, 0.0),
        ));
    }
    app
}

/// Moves every cube a little (a different amount each frame).
fn advance(app: &mut App, frame: usize) {
    let world = app.world_mut();
    let mut transforms = world.query_filtered::<&mut Transform, bevy_ecs::query::With<Mesh>>();
    for mut t in transforms.iter_mut(world) {
        t.translation.z = frame as f32 * 0.01;
    }
}

/// This frame's instances extracted again and packed on the CPU.
fn packed(app: &mut App) -> Vec<InstanceData> {
    packed_instances(app.world_mut())
}

/// Whether this frame's instances went into a GPU buffer (nothing packed on the CPU).
fn written_to_gpu(app: &App) -> bool {
    let batches = app.world().resource::<RenderBatches>();
    batches.instances.is_empty() && batches.instance_count() > 0
}

/// Prepares the frame with `renderer` and submits it (which carries the queued writes).
fn draw(ctx: &GpuContext, renderer: &mut Renderer, app: &mut App) -> Result<()> {
    renderer.prepare(app.world_mut())?;
    ctx.queue.submit(std::iter::empty());
    Ok(())
}

/// A renderer taking its instances through staging memory (`staged`) or, where the GPU reads
/// host memory, into mapped buffers.
fn renderer(ctx: &GpuContext, staged: bool) -> Result<Renderer> {
    Ok(if staged {
        test_renderer_staged(ctx)?
    } else {
        test_renderer(ctx)?
    })
}

/// `renderer`'s instance buffer holds `expected`.
fn assert_holds(renderer: &Renderer, expected: &[InstanceData], what: &str) -> Result<()> {
    let on_gpu = renderer.read_back_instances(expected.len())?;
    assert_eq!(on_gpu.len(), expected.len(), "{what}: instances");
    let first_wrong = on_gpu.iter().zip(expected).position(|(a, b)| a != b);
    assert_eq!(first_wrong, None, "{what}: the first instance that differs");
    Ok(())
}

#[test]
fn two_renderers_drawing_one_world_each_hold_its_instances() -> Result<()> {
    two_renderers(false)
}

#[test]
fn two_renderers_drawing_one_world_each_hold_its_instances_staged() -> Result<()> {
    two_renderers(true)
}

fn two_renderers(staged: bool) -> Result<()> {
    let Some(ctx) = gpu("two_renderers_drawing_one_world_each_hold_its_instances") else {
        return Ok(());
    };
    let mut app = scene(3000);
    let (mut a, mut b) = (renderer(&ctx, staged)?, renderer(&ctx, staged)?);
    for frame in 0..4 {
        advance(&mut app, frame);
        app.update();
        assert_eq!(
            written_to_gpu(&app),
            frame > 0,
            "frame {frame}: straight into the first renderer's buffer after its first frame"
        );
        draw(&ctx, &mut a, &mut app)?;
        draw(&ctx, &mut b, &mut app)?;
        let expected = packed(&mut app);
        assert_eq!(expected.len(), 3000, "frame {frame}: all in view");
        assert_holds(&a, &expected, &format!("frame {frame}, first renderer"))?;
        assert_holds(&b, &expected, &format!("frame {frame}, second renderer"))?;
    }
    Ok(())
}

#[test]
fn frames_extracted_but_never_drawn_pack_on_the_cpu() -> Result<()> {
    undrawn_frames(false)
}

#[test]
fn frames_extracted_but_never_drawn_pack_on_the_cpu_staged() -> Result<()> {
    undrawn_frames(true)
}

fn undrawn_frames(staged: bool) -> Result<()> {
    let Some(ctx) = gpu("frames_extracted_but_never_drawn_pack_on_the_cpu") else {
        return Ok(());
    };
    let mut app = scene(500);
    let mut renderer = renderer(&ctx, staged)?;
    app.update();
    draw(&ctx, &mut renderer, &mut app)?;
    advance(&mut app, 1);
    app.update();
    assert!(written_to_gpu(&app), "drawn frames write into the buffer");
    // Not drawn (a skipped surface frame): the write above is not taken by a prepared frame
    // (through staging memory: queued and not submitted), so the next frames do not write
    // more, they pack.
    for frame in 2..6 {
        advance(&mut app, frame);
        app.update();
        assert!(!written_to_gpu(&app), "frame {frame}: packed on the CPU");
    }
    draw(&ctx, &mut renderer, &mut app)?;
    assert_holds(&renderer, &packed(&mut app), "the frame drawn at last")?;
    advance(&mut app, 6);
    app.update();
    assert!(written_to_gpu(&app), "once drawn, into the buffer again");
    draw(&ctx, &mut renderer, &mut app)?;
    assert_holds(&renderer, &packed(&mut app), "the next frame")
}

#[test]
fn a_dropped_renderer_stops_taking_instances() -> Result<()> {
    dropped_renderer(false)
}

#[test]
fn a_dropped_renderer_stops_taking_instances_staged() -> Result<()> {
    dropped_renderer(true)
}

fn dropped_renderer(staged: bool) -> Result<()> {
    let Some(ctx) = gpu("a_dropped_renderer_stops_taking_instances") else {
        return Ok(());
    };
    let mut app = scene(500);
    let mut first = renderer(&ctx, staged)?;
    app.update();
    draw(&ctx, &mut first, &mut app)?;
    drop(first);
    app.update();
    assert!(!written_to_gpu(&app), "packed on the CPU with no renderer");
    let mut second = renderer(&ctx, staged)?;
    draw(&ctx, &mut second, &mut app)?;
    assert_holds(&second, &packed(&mut app), "uploaded from the CPU")?;
    advance(&mut app, 1);
    app.update();
    assert!(written_to_gpu(&app), "the new renderer's buffer is offered");
    draw(&ctx, &mut second, &mut app)?;
    assert_holds(
        &second,
        &packed(&mut app),
        "written straight into the new buffer",
    )
}

/// Where the GPU reads host memory, frames take turns over a few mapped instance buffers for
/// as long as they run, growing with the scene: every frame's instances are written in place
/// and hold what packing gives, however many frames, and the buffers stay few.
#[test]
fn mapped_instance_buffers_take_turns_frame_after_frame() -> Result<()> {
    let test = "mapped_instance_buffers_take_turns_frame_after_frame";
    let Some(ctx) = gpu(test) else {
        return Ok(());
    };
    if !ctx.shares_host_memory() {
        println!("SKIP {test}: the adapter's GPU does not read host memory");
        return Ok(());
    }
    let mut app = scene(500);
    let mut renderer = test_renderer(&ctx)?;
    let staged = test_renderer_staged(&ctx)?;
    assert!(
        !staged.instances_written_in_place(),
        "forced through staging"
    );
    app.update();
    draw(&ctx, &mut renderer, &mut app)?;
    for frame in 1..40 {
        if frame == 20 {
            // More instances than the buffers hold: larger ones replace them.
            let world = app.world_mut();
            let mesh = world.resource_mut::<Assets<MeshData>>().add(cube());
            for i in 0..1500 {
                world.spawn((
                    Mesh::new(mesh),
                    Material::default(),
                    Transform::from_xyz((i % 30) as f32 - 15.0, (i / 30) as f32 * 0.2 - 5.0, 1.0),
                ));
            }
        }
        advance(&mut app, frame);
        app.update();
        assert!(written_to_gpu(&app), "frame {frame}: not packed on the CPU");
        draw(&ctx, &mut renderer, &mut app)?;
        assert!(
            renderer.instances_written_in_place(),
            "frame {frame}: written in place, not through staging memory"
        );
        let expected = packed(&mut app);
        assert_eq!(expected.len(), if frame < 20 { 500 } else { 2000 });
        assert_holds(&renderer, &expected, &format!("frame {frame}"))?;
    }
    assert_eq!(
        renderer.instance_capacity(),
        2048,
        "the buffers grew to the next power of two once"
    );
    Ok(())
}
