//! Render batching: extraction + grouping by (mesh, material) + instance packing of 100,000
//! instances over 10 (mesh, material) pairs, against a floor — a plain loop writing the same
//! instance buffer from an array of world transforms already sorted by group. Both compute the
//! world and normal matrices; the difference is the ECS query, the grouping and the copy into
//! one contiguous buffer. No GPU involved: `cargo bench -p engine-tests --bench batching` times
//! the same path with the renderer's upload.
//!
//! Run: `cargo bench -p engine-bench --bench render`
use bevy_ecs::prelude::*;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use engine::assets::{Aabb, Assets, MeshData};
use engine::camera::{Camera, CameraView};
use engine::render::{
    FrameStats, InstanceData, Material, Mesh, RenderBatches, extract_render_batches,
};
use engine::transform::{GlobalTransform, Transform};
use glam::{Quat, Vec3};
use std::hint::black_box;

const INSTANCES: usize = 100_000;
const MESHES: usize = 5;
const MATERIALS: usize = 2;

fn transform(i: usize) -> GlobalTransform {
    let f = i as f32;
    GlobalTransform::from_affine(glam::Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.5 + (i % 7) as f32 * 0.1),
        Quat::from_rotation_y(f * 0.01) * Quat::from_rotation_x(f * 0.003),
        Vec3::new(
            (i % 100) as f32,
            (i / 100 % 100) as f32,
            (i / 10_000) as f32,
        ),
    ))
}

fn scene() -> (World, Schedule, Vec<GlobalTransform>) {
    let mut world = World::new();
    let mut assets = Assets::<MeshData>::default();
    let meshes: Vec<_> = (0..MESHES)
        .map(|_| {
            assets.add(MeshData::bounds_only(Aabb {
                min: [-0.5; 3],
                max: [0.5; 3],
            }))
        })
        .collect();
    let materials: Vec<_> = (0..MATERIALS)
        .map(|m| Material {
            c_d: 0.5 + m as f32 * 0.1,
            ..Material::default()
        })
        .collect();
    let mut by_group = vec![Vec::new(); MESHES * MATERIALS];
    for i in 0..INSTANCES {
        let group = i % (MESHES * MATERIALS);
        let g = transform(i);
        world.spawn((
            Mesh::new(meshes[group % MESHES]),
            materials[group / MESHES],
            g,
        ));
        by_group[group].push(g);
    }
    world.insert_resource(assets);
    // A camera that sees the whole grid, so every instance passes the frustum test.
    let camera = Camera::default();
    let eye = Transform::from_xyz(50.0, 50.0, -150.0);
    let view_from_world = eye.to_matrix().inverse();
    world.spawn((
        camera,
        CameraView {
            clip_from_world: camera.clip_from_view() * view_from_world,
            view_from_world,
            ..CameraView::default()
        },
    ));
    world.init_resource::<RenderBatches>();
    world.init_resource::<FrameStats>();
    let mut schedule = Schedule::default();
    schedule.add_systems(extract_render_batches);
    schedule.run(&mut world); // warm: groups and buffers at capacity
    (world, schedule, by_group.into_iter().flatten().collect())
}

fn bench(c: &mut Criterion) {
    let (mut world, mut schedule, sorted) = scene();
    assert_eq!(
        world.resource::<RenderBatches>().batches.len(),
        MESHES * MATERIALS
    );
    let mut group = c.benchmark_group("render_batching_100k_10_pairs");
    group.throughput(Throughput::Elements(INSTANCES as u64));
    group.bench_function("engine_extract_batch_pack", |b| {
        b.iter(|| {
            schedule.run(&mut world);
            black_box(world.resource::<RenderBatches>().instances.len());
        })
    });
    let mut buffer: Vec<InstanceData> = Vec::with_capacity(INSTANCES);
    group.bench_function("floor_plain_loop", |b| {
        b.iter(|| {
            buffer.clear();
            for g in black_box(&sorted) {
                buffer.push(InstanceData::from_global(g));
            }
            black_box(buffer.len());
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
