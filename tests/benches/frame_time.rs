//! Headless frame time at 1280×720 of 10,000 cubes, instanced against one draw call per entity,
//! on the same adapter in the same run. Needs a GPU adapter (lavapipe works).
//!
//! Run: `cargo bench -p engine-tests --bench frame_time`
use criterion::{Criterion, criterion_group, criterion_main};
use engine::assets::{Assets, MeshData};
use engine::camera::ViewportSize;
use engine::render::{FrameStats, GpuContext, Mesh, OffscreenTarget, Renderer, RendererConfig};
use engine::transform::Transform;
use engine_tests::{app, camera_at, cube, gpu, textured_material};
use glam::Vec3;
use std::time::Duration;

const W: u32 = 1280;
const H: u32 = 720;

struct Scene {
    renderer: Renderer,
    app: engine::app::App,
    target: OffscreenTarget,
}

impl Scene {
    fn new(ctx: &GpuContext, one_draw_per_instance: bool, samples: u32) -> Option<Self> {
        let renderer = Renderer::new(
            ctx,
            RendererConfig {
                no_hot_reload: true,
                one_draw_per_instance,
                samples: Some(samples),
                ..Default::default()
            },
        )
        .map_err(|e| eprintln!("renderer: {e}"))
        .ok()?;
        let target = OffscreenTarget::new(&renderer, W, H)
            .map_err(|e| eprintln!("target: {e}"))
            .ok()?;
        let mut app = app();
        app.insert_resource(ViewportSize {
            width: W,
            height: H,
        });
        let world = app.world_mut();
        let cube_mesh = world.resource_mut::<Assets<MeshData>>().add(cube());
        let material = textured_material(world);
        for i in 0..10_000 {
            let (x, y) = ((i % 100) as f32, (i / 100) as f32);
            world.spawn((
                Mesh::new(cube_mesh),
                material,
                Transform::from_xyz(x - 49.5, y - 49.5, 90.0).with_scale(Vec3::splat(0.6)),
            ));
        }
        camera_at(&mut app, Vec3::ZERO, Vec3::Z);
        Some(Self {
            renderer,
            app,
            target,
        })
    }

    /// One frame: update, record, submit, wait for the GPU.
    fn frame(&mut self) -> FrameStats {
        self.app.update();
        if let Err(e) = self
            .target
            .render_and_wait(&mut self.renderer, self.app.world_mut())
        {
            eprintln!("render: {e}");
        }
        *self.app.world().resource::<FrameStats>()
    }
}

fn frame_time(c: &mut Criterion) {
    let Some(ctx) = gpu("frame_time") else {
        return;
    };
    eprintln!("adapter: {}", ctx.adapter_name());
    // With the renderer's default 4× MSAA, and without: a CPU rasteriser spends most of a frame
    // on multisampled fill and resolve, which hides what the draw calls cost.
    for samples in [4, 1] {
        let mut group = c.benchmark_group(format!("frame_1280x720_10000_cubes_msaa{samples}"));
        group.sample_size(10);
        group.warm_up_time(Duration::from_secs(2));
        group.measurement_time(Duration::from_secs(8));
        for (name, per_entity) in [("instanced", false), ("one_draw_per_entity", true)] {
            let Some(mut scene) = Scene::new(&ctx, per_entity, samples) else {
                return;
            };
            let stats = scene.frame();
            eprintln!("{name}, msaa {samples}: {} draw calls", stats.draw_calls);
            group.bench_function(name, |b| b.iter(|| scene.frame()));
        }
        group.finish();
    }
}

criterion_group!(benches, frame_time);
criterion_main!(benches);
