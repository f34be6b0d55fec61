//! Extraction table by table: each table's rows ([`TableRows`]) cut into chunks of at least
//! `CHUNK_MIN_ROWS`, both passes shared out over the [`ComputeTaskPool`] ([`share_out`]),
//! each chunk counting into its own groups and then writing its instances into its own
//! places (`write_instances`).
use super::batches::{BatchKey, InstanceData, RenderBatches, layer_of};
use super::cull::{BoundingSphere, Frustum, in_view};
use super::groups::{ChunkGroups, FrameGroups, GroupInfo, HIDDEN, MISSED};
#[cfg(feature = "render")]
use super::staging::staging_places;
use super::staging::{EntryRange, Places, Put, slice_places};
use crate::assets::{Assets, MeshData};
use crate::frame::Visibility;
use crate::render::components::DrawGroupCache;
use crate::render::components::{Material, Mesh};
use crate::transform::GlobalTransform;
use bevy_ecs::change_detection::Tick;
use bevy_tasks::{ComputeTaskPool, TaskPool};
use std::sync::{Mutex, PoisonError};

/// The fewest rows a chunk of a parallel extraction gets (small tables are merged into one
/// chunk, large ones cut into several).
const CHUNK_MIN_ROWS: usize = 1024;

/// Chunks per pool thread in a parallel extraction, so a thread that falls behind leaves
/// its share to the others.
const CHUNKS_PER_THREAD: usize = 8;

/// Consecutive rows of one table of drawables, with their change ticks and group caches.
#[derive(Debug)]
pub(super) struct TableRows<'a> {
    pub(super) meshes: &'a [Mesh],
    pub(super) materials: &'a [Material],
    pub(super) globals: &'a [GlobalTransform],
    pub(super) visibility: Option<&'a [Visibility]>,
    pub(super) cockpit: bool,
    pub(super) mesh_changed: &'a [Tick],
    pub(super) material_changed: &'a [Tick],
    pub(super) last_run: Tick,
    pub(super) this_run: Tick,
    pub(super) caches: &'a mut [DrawGroupCache],
}

impl<'a> TableRows<'a> {
    pub(super) fn len(&self) -> usize {
        self.meshes
            .len()
            .min(self.materials.len())
            .min(self.globals.len())
            .min(self.mesh_changed.len())
            .min(self.material_changed.len())
            .min(self.caches.len())
    }

    /// These rows cut into pieces of at most `rows` (at least one row each), pushed in order.
    fn cut(self, rows: usize, into: &mut Vec<TableRows<'a>>) {
        let rows = rows.max(1);
        let mut rest = self;
        loop {
            let len = rest.len();
            if len <= rows {
                if len > 0 {
                    into.push(rest);
                }
                return;
            }
            let (head, tail) = rest.split_at(rows);
            into.push(head);
            rest = tail;
        }
    }

    /// The first `at` rows and the rest (`at < self.len()`).
    fn split_at(self, at: usize) -> (TableRows<'a>, TableRows<'a>) {
        let (caches, caches_tail) = self.caches.split_at_mut(at);
        let (visibility, visibility_tail) =
            self.visibility.map(|v| v.split_at(at.min(v.len()))).unzip();
        let head = TableRows {
            meshes: &self.meshes[..at],
            materials: &self.materials[..at],
            globals: &self.globals[..at],
            visibility,
            cockpit: self.cockpit,
            mesh_changed: &self.mesh_changed[..at],
            material_changed: &self.material_changed[..at],
            last_run: self.last_run,
            this_run: self.this_run,
            caches,
        };
        let tail = TableRows {
            meshes: &self.meshes[at..],
            materials: &self.materials[at..],
            globals: &self.globals[at..],
            visibility: visibility_tail,
            mesh_changed: &self.mesh_changed[at..],
            material_changed: &self.material_changed[at..],
            caches: caches_tail,
            ..head
        };
        (head, tail)
    }

    /// Assigns these rows, in order, to the chunk's `local` groups (appending one slot per
    /// row; [`ChunkGroups::tally`] counts them). A row whose cached group is still its own
    /// takes it; the others are grouped by key (and their caches invalidated until the write
    /// pass names their group).
    fn assign(&mut self, local: &mut ChunkGroups, frame: &FrameGroups<'_>) {
        let layer = layer_of(self.cockpit);
        let len = self.len();
        let mut slots = std::mem::take(&mut local.slots);
        let start = slots.len();
        slots.resize(start + len, HIDDEN);
        let mut reused = 0;
        let (last_run, this_run) = (self.last_run, self.this_run);
        let rows = self
            .meshes
            .iter()
            .zip(self.materials)
            .zip(self.globals)
            .zip(self.mesh_changed.iter().zip(self.material_changed))
            .zip(self.caches.iter_mut())
            .zip(&mut slots[start..]);
        for (i, (((((mesh, material), global), (mesh_tick, material_tick)), cache), slot)) in
            rows.enumerate()
        {
            if mesh_tick.is_newer_than(last_run, this_run)
                || material_tick.is_newer_than(last_run, this_run)
            {
                cache.epoch = 0;
            }
            if self.visibility.and_then(|v| v.get(i)) == Some(&Visibility::Hidden) {
                continue;
            }
            let mirrored = global.is_mirrored();
            let cached = (cache.epoch == frame.epoch)
                .then(|| frame.infos.get(cache.group as usize))
                .flatten()
                .filter(|info| info.layer == layer && info.mirrored == mirrored);
            if let Some(info) = cached {
                if in_view(frame.frustum, || info.sphere, global, self.cockpit) {
                    *slot = local.of_frame_group(cache.group);
                    reused += 1;
                }
                continue;
            }
            cache.epoch = 0;
            let sphere = || {
                frame
                    .spheres
                    .get(mesh.mesh.index() as usize)
                    .copied()
                    .flatten()
                    .flatten()
            };
            if !in_view(frame.frustum, sphere, global, self.cockpit) {
                continue;
            }
            let key = BatchKey {
                layer,
                mirrored,
                mesh: mesh.mesh,
                submesh: mesh.submesh,
                material: material.key(),
            };
            *slot = local.of_key(key, material, frame.groups) | MISSED;
        }
        local.slots = slots;
        local.reused += reused;
    }
}

/// One chunk of an extraction: consecutive pieces of rows (whole small tables, or part of a
/// large one), in query order.
type Chunk<'a, 'r> = &'r mut [TableRows<'a>];

/// Both passes over table rows, shared out over the [`ComputeTaskPool`] in chunks when
/// `parallel` (else one chunk on this thread), in two steps each:
///
/// 1. Each chunk counts its rows into groups of its own: the frame groups its rows' caches
///    name, or their keys. The chunks' groups are then merged in chunk order into the frame's
///    (a new key gets its group where it first appears in query order, as from scratch), and
///    the frame's groups are laid out into batches.
/// 2. Each batch's range is cut by chunk, in chunk order (the instances of a batch stay in
///    query order), and each chunk writes its instances into its own disjoint sub-slices and
///    the group of each row it grouped by key into the row's cache.
pub(super) fn extract_tables(
    batches: &mut RenderBatches,
    frustum: Option<&Frustum>,
    meshes: Option<&Assets<MeshData>>,
    tables: Vec<TableRows<'_>>,
    parallel: bool,
) {
    let pool = ComputeTaskPool::get_or_init(TaskPool::default);
    let threads = pool.thread_num().max(1);
    let total: usize = tables.iter().map(TableRows::len).sum();
    let chunk_rows = if parallel {
        total
            .div_ceil(threads * CHUNKS_PER_THREAD)
            .max(CHUNK_MIN_ROWS)
    } else {
        total.max(1)
    };

    // Every mesh's bounding sphere, read by all chunks (mesh indices are never reused).
    let mut spheres = std::mem::take(&mut batches.spheres);
    spheres.clear();
    for (handle, data) in meshes.into_iter().flat_map(|m| m.iter()) {
        let index = handle.index() as usize;
        if index >= spheres.len() {
            spheres.resize(index + 1, None);
        }
        spheres[index] = Some(Some(BoundingSphere::of(&data.bounds)));
    }
    let mut infos = std::mem::take(&mut batches.infos);
    infos.clear();
    infos.extend(batches.groups.entries.iter().map(|e| {
        GroupInfo {
            layer: e.key.layer,
            mirrored: e.key.mirrored,
            sphere: spheres
                .get(e.key.mesh.index() as usize)
                .copied()
                .flatten()
                .flatten(),
        }
    }));

    // Pieces of at most `chunk_rows`, gathered into chunks of at least `chunk_rows`.
    let mut pieces: Vec<TableRows<'_>> = Vec::new();
    for table in tables {
        table.cut(chunk_rows, &mut pieces);
    }
    let mut chunks: Vec<Chunk<'_, '_>> = Vec::new();
    let mut rest = &mut pieces[..];
    while !rest.is_empty() {
        let mut rows = 0;
        let mut n = 0;
        while n < rest.len() && rows < chunk_rows {
            rows += rest[n].len();
            n += 1;
        }
        let (chunk, tail) = std::mem::take(&mut rest).split_at_mut(n);
        chunks.push(chunk);
        rest = tail;
    }

    // 1. Count, each chunk into its own groups.
    let mut locals = std::mem::take(&mut batches.chunks);
    if locals.len() < chunks.len() {
        locals.resize_with(chunks.len(), ChunkGroups::default);
    }
    let frame = FrameGroups {
        groups: &batches.groups,
        infos: &infos,
        spheres: &spheres,
        frustum,
        epoch: batches.epoch,
    };
    share_out(
        pool,
        chunks.iter_mut().zip(locals.iter_mut()).collect(),
        |(chunk, local)| {
            local.clear();
            for piece in chunk.iter_mut() {
                piece.assign(local, &frame);
            }
            local.tally();
        },
    );
    let locals_used = &mut locals[..chunks.len()];
    // Merge in chunk order: each new key gets its frame group.
    batches.reused = 0;
    for local in locals_used.iter_mut() {
        batches.reused += local.reused;
        for &(entry, key, material) in &local.new {
            let group = batches.groups.group_of(key, &material);
            if let Some(e) = local.entries.get_mut(entry as usize) {
                e.group = group;
            }
        }
        for e in &local.entries {
            if let Some(g) = batches.groups.entries.get_mut(e.group as usize) {
                g.count += e.count;
            }
        }
    }
    batches.layout_groups();
    // Each chunk entry's first instance: its frame group's cursor, in chunk order.
    let mut ranges: Vec<EntryRange> = Vec::new();
    for (c, local) in locals_used.iter_mut().enumerate() {
        for (i, e) in local.entries.iter_mut().enumerate() {
            let Some(g) = batches.groups.entries.get_mut(e.group as usize) else {
                e.count = 0;
                continue;
            };
            ranges.push(EntryRange {
                start: g.cursor,
                chunk: c,
                entry: i,
            });
            g.cursor += e.count;
        }
    }
    ranges.sort_unstable();

    // 2. Write, each chunk into its own sub-slices of the instances: straight into the
    //    renderer's staging memory when it offers it, else into `instances`.
    let epoch = batches.epoch;
    let count = batches.instance_count();
    let locals_used = &*locals_used;
    #[cfg(feature = "render")]
    if let Some(sink) = batches.sink.as_deref().filter(|_| !batches.keep_instances) {
        let written = sink.write(count, &mut |staging| {
            let outs = staging_places(staging, locals_used, &ranges);
            write_instances(pool, outs, &mut chunks, locals_used, epoch);
        });
        if written {
            batches.uploaded_to = Some(sink.id());
            // Not kept for a later frame: a frame packed on the CPU is the exception then.
            batches.instances = Vec::new();
        }
    }
    if batches.uploaded_to.is_none() {
        batches
            .instances
            .resize(count, bytemuck::Zeroable::zeroed());
        let outs = slice_places(&mut batches.instances, locals_used, &ranges);
        write_instances(pool, outs, &mut chunks, locals_used, epoch);
    }
    batches.chunks = locals;
    batches.spheres = spheres;
    batches.infos = infos;
}

/// The write pass: each chunk writes the instance data of its drawn rows into its entries'
/// places (`outs`, per chunk, per entry), in row order, and the group of each row it grouped
/// by key into the row's cache.
fn write_instances<P: Places>(
    pool: &TaskPool,
    outs: Vec<Vec<P>>,
    chunks: &mut [Chunk<'_, '_>],
    locals: &[ChunkGroups],
    epoch: u32,
) {
    share_out(
        pool,
        chunks.iter_mut().zip(locals.iter()).zip(outs).collect(),
        |((chunk, local), outs)| {
            let mut outs: Vec<P::Cursor> = outs.into_iter().map(Places::cursor).collect();
            let mut slots = local.slots.iter();
            for piece in chunk.iter_mut() {
                let len = piece.len();
                let rows = piece.globals.iter().zip(piece.caches.iter_mut()).take(len);
                for ((global, cache), &slot) in rows.zip(&mut slots) {
                    if slot == HIDDEN {
                        continue;
                    }
                    let entry = slot & !MISSED;
                    if let Some(out) = outs.get_mut(entry as usize) {
                        out.put(InstanceData::from_global(global));
                    }
                    if slot & MISSED != 0
                        && let Some(e) = local.entries.get(entry as usize)
                    {
                        *cache = DrawGroupCache {
                            epoch,
                            group: e.group,
                        };
                    }
                }
            }
        },
    );
}

/// Runs `work` on every item, shared out over the calling thread and up to
/// `pool.thread_num() - 1` pool threads, which take the items in turn.
pub(crate) fn share_out<T: Send>(pool: &TaskPool, items: Vec<T>, work: impl Fn(T) + Sync) {
    let helpers = pool
        .thread_num()
        .saturating_sub(1)
        .min(items.len().saturating_sub(1));
    let queue = Mutex::new(items.into_iter());
    let take = || {
        loop {
            let next = queue.lock().unwrap_or_else(PoisonError::into_inner).next();
            let Some(item) = next else { break };
            work(item);
        }
    };
    if helpers == 0 {
        take();
        return;
    }
    let take = &take;
    pool.scope(|scope| {
        for _ in 0..helpers {
            scope.spawn(async move { take() });
        }
        take();
    });
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::Aabb;
    use crate::render::components::CockpitLayer;
    use crate::render::extract::testing::{extract_sequential, run_with, spawn_camera_at_origin};
    use crate::render::extract::{PARALLEL_MIN_DRAWABLES, RenderLayer, extract_render_batches};
    use bevy_ecs::prelude::*;
    use glam::{Mat4, Vec3};

    #[derive(Component)]
    struct Tag;

    #[test]
    fn parallel_extraction_matches_one_thread_exactly() {
        let mut world = World::new();
        let mut assets = Assets::<MeshData>::default();
        let cube = |assets: &mut Assets<MeshData>| {
            assets.add(MeshData::bounds_only(Aabb {
                min: [-0.5; 3],
                max: [0.5; 3],
            }))
        };
        let meshes = [cube(&mut assets), cube(&mut assets), cube(&mut assets)];
        let gone = cube(&mut assets);
        assets.remove(gone); // no bounds: never culled
        world.insert_resource(assets);
        spawn_camera_at_origin(&mut world);
        let materials = [0.2, 0.5, 0.8].map(|c_d| Material {
            c_d,
            ..Material::default()
        });
        let n = 3 * PARALLEL_MIN_DRAWABLES;
        for i in 0..n {
            // Most in view ahead, every 7th far to the side (culled), every 11th mirrored.
            let x = if i % 7 == 0 {
                500.0
            } else {
                (i % 9) as f32 - 4.0
            };
            let sx = if i % 11 == 0 { -1.0 } else { 1.0 };
            let global = GlobalTransform::from_matrix(
                Mat4::from_translation(Vec3::new(x, (i % 5) as f32 - 2.0, 10.0 + i as f32 * 1e-3))
                    * Mat4::from_scale(Vec3::new(sx, 1.0, 1.0)),
            );
            let mesh = match i % 13 {
                0 => Mesh::new(gone),
                1 => Mesh {
                    submesh: Some(1),
                    ..Mesh::new(meshes[0])
                },
                k => Mesh::new(meshes[k % 3]),
            };
            let mut entity =
                world.spawn((mesh, materials[i % 3 / 2 + (i % 17 == 0) as usize], global));
            // Several tables: a tag, the cockpit layer, hidden ones.
            match i % 10 {
                0 => {
                    entity.insert(CockpitLayer);
                }
                1 => {
                    entity.insert(Visibility::Hidden);
                }
                2 | 3 => {
                    entity.insert(Tag);
                }
                _ => {}
            }
        }
        let (mut parallel, mut one_thread) = (RenderBatches::default(), RenderBatches::default());
        for frame in 0..3 {
            parallel = run_with(&mut world, parallel, extract_render_batches);
            one_thread = run_with(&mut world, one_thread, extract_sequential);
            assert!(
                parallel.chunks.len() > 1,
                "frame {frame}: extracted in several chunks"
            );
            assert!(parallel.batches.len() >= 8, "frame {frame}: a varied scene");
            assert!(
                parallel
                    .batches
                    .iter()
                    .any(|b| b.key.mirrored && b.key.layer == RenderLayer::Cockpit)
            );
            let instances = parallel.instances.len();
            assert!(
                instances < n * 9 / 10 && instances > n / 2,
                "frame {frame}: hidden and culled entities are left out ({instances} of {n})"
            );
            assert!(
                parallel.batches == one_thread.batches,
                "frame {frame}: batches"
            );
            assert!(
                parallel.instances == one_thread.instances,
                "frame {frame}: instances"
            );
            // The next frame: some despawned, some shown, some moved into view.
            let entities: Vec<Entity> = world
                .query_filtered::<Entity, With<Mesh>>()
                .iter(&world)
                .collect();
            for (i, entity) in entities.into_iter().enumerate() {
                match (i + frame) % 23 {
                    0 => {
                        world.despawn(entity);
                    }
                    1 => {
                        world.entity_mut(entity).insert(Visibility::Visible);
                    }
                    2 => {
                        world
                            .entity_mut(entity)
                            .insert(GlobalTransform::from_translation(Vec3::new(0.0, 0.0, 20.0)));
                    }
                    _ => {}
                }
            }
        }
    }
}
