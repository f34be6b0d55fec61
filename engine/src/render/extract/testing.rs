//! Helpers the extraction tests share (and the level-of-detail tests, for mesh handles): a
//! camera, a run of the system, the one-thread and from-scratch extractions the cached and
//! parallel paths are checked against.
#![allow(clippy::unwrap_used)]
use super::cull::Frustum;
use super::{DrawableQuery, RenderBatches, extract, extract_by_key, extract_render_batches};
use crate::assets::{Assets, Handle, MeshData};
use crate::camera::{Camera, CameraView};
use crate::frame::FrameStats;
use bevy_ecs::prelude::*;

/// `n` meshes with empty bounds.
pub(in crate::render) fn mesh_handles(n: usize) -> Vec<Handle<MeshData>> {
    let mut assets = Assets::<MeshData>::default();
    (0..n)
        .map(|_| {
            assets.add(MeshData::bounds_only(crate::assets::Aabb {
                min: [0.0; 3],
                max: [0.0; 3],
            }))
        })
        .collect()
}

/// A default camera at the origin looking along +Z.
pub(super) fn spawn_camera_at_origin(world: &mut World) {
    let camera = crate::camera::Camera::default();
    let clip_from_view = camera.clip_from_view();
    world.spawn((
        camera,
        CameraView {
            clip_from_view,
            clip_from_world: clip_from_view,
            ..CameraView::default()
        },
    ));
}

pub(super) fn run(world: &mut World) {
    world.init_resource::<RenderBatches>();
    world.init_resource::<FrameStats>();
    world.run_system_cached(extract_render_batches).unwrap();
}

/// [`extract`] on one thread whatever the number of drawables.
pub(super) fn extract_sequential(
    batches: ResMut<RenderBatches>,
    stats: ResMut<FrameStats>,
    cameras: Query<&CameraView, With<Camera>>,
    meshes: Option<Res<Assets<MeshData>>>,
    drawables: DrawableQuery,
) {
    extract(batches, stats, cameras, meshes, drawables, usize::MAX);
}

/// Every entity grouped by its key from scratch, on one thread: what the cached paths
/// must match.
pub(super) fn extract_reference(
    mut batches: ResMut<RenderBatches>,
    mut stats: ResMut<FrameStats>,
    cameras: Query<&CameraView, With<Camera>>,
    meshes: Option<Res<Assets<MeshData>>>,
    drawables: DrawableQuery,
) {
    let camera = cameras.iter().next().copied();
    batches.begin(camera);
    let frustum = camera.map(|view| Frustum::from_clip_from_world(view.clip_from_world));
    extract_by_key(
        &mut batches,
        frustum.as_ref(),
        meshes.as_deref(),
        &drawables,
    );
    stats.instances = batches.instances.len() as u32;
}

/// Runs `system` with `batches` as the world's [`RenderBatches`] and gives them back.
pub(super) fn run_with<M>(
    world: &mut World,
    batches: RenderBatches,
    system: impl IntoSystem<(), (), M> + 'static,
) -> RenderBatches {
    world.insert_resource(batches);
    world.init_resource::<FrameStats>();
    world.run_system_cached(system).unwrap();
    world.remove_resource::<RenderBatches>().unwrap()
}
