//! Extraction and batching: visible (mesh, material, world matrix) entities grouped into one
//! instanced draw per (layer, winding, mesh, submesh, material), with the per-instance matrices
//! packed into one contiguous array ready for upload. Everything here builds and is benchmarked
//! without the `render` feature; only the seam where the instances go straight into a
//! renderer's staging memory names wgpu, behind that feature: its types are in `staging.rs`,
//! and with the feature [`RenderBatches`] also holds the renderer's sink (`batches.rs`) and
//! `extract_tables` writes through it when offered (`parallel.rs`).
//!
//! What lives where:
//!
//! - this file: the [`extract_render_batches`] system and the entry it shares with the tests
//!   (`extract`, parallel from a number of drawables up), the [`DrawableQuery`] it reads, and
//!   the fallback that groups every entity by its key from scratch (`extract_by_key`);
//! - `batches.rs`: the draw list: [`InstanceData`], [`RenderLayer`], [`BatchKey`], [`Batch`],
//!   [`RenderBatches`] and its frame steps (begin, count, layout, write);
//! - `cull.rs`: [`Frustum`], [`BoundingSphere`] and the in-view and drawn tests (`in_view`,
//!   `is_drawn`);
//! - `groups.rs`: the groups a frame counts into (`Groups`, `GroupEntry`), each chunk's own
//!   (`ChunkGroups`, `ChunkEntry`), what a chunk reads of the frame's (`FrameGroups`,
//!   `GroupInfo`), the epochs that say whose groups an entity's [`DrawGroupCache`] names (the
//!   component itself is in `components.rs`, beside the [`Mesh`] that requires it), and the
//!   small hash the group maps use;
//! - `parallel.rs`: extraction table by table: the row ranges (`TableRows`), cut into chunks
//!   and shared out over the [`ComputeTaskPool`](bevy_tasks::ComputeTaskPool)
//!   (`extract_tables`, `share_out`), and the write pass (`write_instances`);
//! - `staging.rs`: where the write pass puts each instance (`Places`, `Put`, cut along each
//!   chunk entry's `EntryRange`): sub-slices of [`RenderBatches::instances`] (`slice_places`),
//!   or, with the `render` feature, the staging memory of a renderer's instance buffer
//!   (`InstanceSink`, `InstanceStaging`, `staging_places`);
//! - `testing.rs` (tests only): the helpers the tests of these files share.
mod batches;
mod cull;
mod groups;
mod parallel;
mod staging;
#[cfg(test)]
pub(in crate::render) mod testing;

pub use batches::{Batch, BatchKey, InstanceData, RenderBatches, RenderLayer};
#[cfg(feature = "render")]
pub(crate) use parallel::share_out;
#[cfg(feature = "render")]
pub(crate) use staging::{INSTANCE_BYTES, InstanceSink, InstanceStaging};

use super::components::DrawGroupCache;
use super::components::{CockpitLayer, Material, Mesh};
use crate::assets::{Assets, MeshData};
use crate::camera::{Camera, CameraView};
use crate::frame::{FrameStats, Visibility};
use crate::transform::GlobalTransform;
use batches::layer_of;
use bevy_ecs::change_detection::{ContiguousMut, ContiguousRef};
use bevy_ecs::prelude::*;
use cull::{BoundingSphere, Frustum, is_drawn};
use groups::next_epoch;
use parallel::{TableRows, extract_tables};
use std::time::Instant;

/// The drawable entities extraction reads (and the group cache it keeps on each).
pub type DrawableQuery<'w, 's> = Query<
    'w,
    's,
    (
        Ref<'static, Mesh>,
        Ref<'static, Material>,
        &'static GlobalTransform,
        Option<&'static Visibility>,
        Has<CockpitLayer>,
        &'static mut DrawGroupCache,
    ),
>;

/// Drawables from this many up are extracted on every thread of the [`ComputeTaskPool`];
/// below, on the calling thread alone, with no task overhead.
///
/// [`ComputeTaskPool`]: bevy_tasks::ComputeTaskPool
const PARALLEL_MIN_DRAWABLES: usize = 8192;

/// Extracts the visible drawables into [`RenderBatches`], grouped for instancing.
///
/// **Reads** `Mesh`, `Material`, `GlobalTransform`, `Visibility`, `CockpitLayer`, the first
/// `Camera`'s `CameraView`. **Writes** [`RenderBatches`], [`FrameStats`] (`batches`,
/// `instances`, `extract`), each drawable's [`DrawGroupCache`], and — when a renderer has
/// offered its instance buffer (a [`Renderer`](crate::render::Renderer) does once it has
/// prepared a frame) — the instances into that buffer's staging memory, queued on its queue,
/// instead of into [`RenderBatches::instances`]. Runs in `Render`, so after transform
/// propagation and the camera views of `PostUpdate`.
///
/// # Cost
///
/// Two passes over the drawables: one counts each into its group (after the frustum and
/// visibility tests), the other writes its instance data straight into its place, so the
/// instance data is written once, already contiguous per batch (and, with a renderer, in the
/// memory the GPU copies it from). An entity whose `Mesh` and
/// `Material` did not change since the last extraction (and whose layer and winding did not
/// either) takes its group from the previous frame without reading its material or building
/// its key. From `PARALLEL_MIN_DRAWABLES` (8192) drawables up, both passes are shared out in
/// chunks of table rows over the [`ComputeTaskPool`]'s threads, the calling thread included.
/// The result is the same either way, and the same as grouping every entity by its key from
/// scratch: the same batches in the same order, and the instances of each batch in query
/// order.
///
/// [`ComputeTaskPool`]: bevy_tasks::ComputeTaskPool
pub fn extract_render_batches(
    batches: ResMut<RenderBatches>,
    stats: ResMut<FrameStats>,
    cameras: Query<&CameraView, With<Camera>>,
    meshes: Option<Res<Assets<MeshData>>>,
    drawables: DrawableQuery,
) {
    extract(
        batches,
        stats,
        cameras,
        meshes,
        drawables,
        PARALLEL_MIN_DRAWABLES,
    );
}

/// [`extract_render_batches`], parallel from `parallel_min` drawables up.
fn extract(
    mut batches: ResMut<RenderBatches>,
    mut stats: ResMut<FrameStats>,
    cameras: Query<&CameraView, With<Camera>>,
    meshes: Option<Res<Assets<MeshData>>>,
    mut drawables: DrawableQuery,
    parallel_min: usize,
) {
    let start = Instant::now();
    let camera = cameras.iter().next().copied();
    batches.begin(camera);
    let frustum = camera.map(|view| Frustum::from_clip_from_world(view.clip_from_world));
    let meshes = meshes.as_deref();
    match drawables.contiguous_iter_mut() {
        Ok(tables) => {
            let tables: Vec<TableRows<'_>> = tables
                .map(
                    |(meshes, materials, globals, visibility, cockpit, caches)| {
                        let (mesh_changed, material_changed) = (
                            meshes.changed_ticks_slice(),
                            materials.changed_ticks_slice(),
                        );
                        TableRows {
                            last_run: meshes.last_run_tick(),
                            this_run: meshes.this_run_tick(),
                            mesh_changed,
                            material_changed,
                            meshes: ContiguousRef::into_inner(meshes),
                            materials: ContiguousRef::into_inner(materials),
                            globals,
                            visibility,
                            cockpit,
                            caches: ContiguousMut::bypass_change_detection_split(caches).0,
                        }
                    },
                )
                .collect();
            let parallel = tables.iter().map(TableRows::len).sum::<usize>() >= parallel_min;
            extract_tables(&mut batches, frustum.as_ref(), meshes, tables, parallel);
        }
        // Not reached while every component read is table-stored: grouping by key from scratch.
        Err(_) => extract_by_key(&mut batches, frustum.as_ref(), meshes, &drawables),
    }
    stats.batches = batches.batches.len() as u32;
    stats.instances = batches.instance_count() as u32;
    stats.extract = start.elapsed();
}

/// Both passes one entity at a time, in query order, every entity grouped by its key from
/// scratch: for drawables that are not all table-stored. Each mesh's bounding sphere is worked
/// out on first use. Entities' group caches are not read or written, so they are all
/// invalidated (a new epoch).
fn extract_by_key(
    batches: &mut RenderBatches,
    frustum: Option<&Frustum>,
    meshes: Option<&Assets<MeshData>>,
    drawables: &DrawableQuery,
) {
    batches.epoch = next_epoch();
    let mut spheres = std::mem::take(&mut batches.spheres);
    spheres.clear();
    for (mesh, material, global, visibility, cockpit, _) in drawables {
        let sphere = || {
            let index = mesh.mesh.index() as usize;
            if index >= spheres.len() {
                spheres.resize(index + 1, None);
            }
            *spheres[index].get_or_insert_with(|| {
                meshes
                    .and_then(|m| m.get(mesh.mesh))
                    .map(|data| BoundingSphere::of(&data.bounds))
            })
        };
        let drawn = is_drawn(frustum, sphere, global, visibility, cockpit);
        batches.count(drawn.then_some((&*mesh, &*material, global, layer_of(cockpit))));
    }
    batches.spheres = spheres;
    batches.layout();
    batches.write(drawables.iter().map(|(_, _, global, _, _, _)| global));
}
