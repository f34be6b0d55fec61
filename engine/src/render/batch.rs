//! Extraction and batching: visible (mesh, material, world matrix) entities grouped into one
//! instanced draw per (layer, winding, mesh, submesh, material), with the per-instance matrices
//! packed into one contiguous array ready for upload. No wgpu here: this part builds and is
//! benchmarked without the `render` feature.
use super::components::{CockpitLayer, Material, MaterialKey, Mesh};
use crate::assets::{Aabb, Assets, Handle, MeshData};
use crate::camera::{Camera, CameraView};
use crate::frame::{FrameStats, Visibility};
use crate::transform::GlobalTransform;
use bevy_ecs::change_detection::{ContiguousMut, ContiguousRef, Tick};
use bevy_ecs::prelude::*;
use bevy_tasks::{ComputeTaskPool, TaskPool};
use glam::{Mat4, Vec3, Vec4};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

/// One instance as the vertex shader reads it (vertex buffer, step mode `Instance`).
/// Same field order as `InstanceIn` in `shaders/phong.wgsl`. The shader derives the normal
/// matrix from it (the cofactor matrix of the upper 3×3, negated for a mirroring transform:
/// the inverse-transpose up to a positive factor, which normalising removes), so an instance
/// is the 64 bytes of its world matrix.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceData {
    /// `world_from_local`, four columns.
    pub world_from_local: [[f32; 4]; 4],
}

const _: () = assert!(size_of::<InstanceData>() == 64);

impl InstanceData {
    /// The instance data of a world transform.
    #[inline]
    pub fn from_global(global: &GlobalTransform) -> Self {
        Self {
            world_from_local: global.to_matrix().to_cols_array_2d(),
        }
    }
}

/// Which pass draws a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RenderLayer {
    /// The world pass.
    World,
    /// The cockpit pass, after the world, with its own depth clear.
    Cockpit,
}

/// What makes instances drawable in one call.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BatchKey {
    /// The pass.
    pub layer: RenderLayer,
    /// Negative determinant: drawn with the opposite front face.
    pub mirrored: bool,
    /// The mesh.
    pub mesh: Handle<MeshData>,
    /// The submesh, `None` for all indices.
    pub submesh: Option<u32>,
    /// The material's identity.
    pub material: MaterialKey,
}

/// One instanced draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// What the instances share.
    pub key: BatchKey,
    /// The material (constants and textures).
    pub material: Material,
    /// The instances' range in [`RenderBatches::instances`].
    pub instances: Range<u32>,
}

/// A tiny FxHash: batching hashes one small key per entity, SipHash would dominate.
#[derive(Default)]
struct FxHasher(u64);

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut buf = [0u8; 8];
            buf[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(buf));
        }
    }
    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
    #[inline]
    fn write_u8(&mut self, v: u8) {
        self.write_u64(u64::from(v));
    }
    #[inline]
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// This frame's draw list. Written by [`extract_render_batches`] in the `Render` schedule;
/// read by the renderer. Its buffers keep their capacity from frame to frame.
#[derive(Resource, Debug, Default)]
pub struct RenderBatches {
    /// The batches, world layer first, then cockpit; each range is contiguous.
    pub batches: Vec<Batch>,
    /// Every instance, batch after batch — except in a frame whose instances extraction wrote
    /// straight into a renderer's GPU buffer (a [`Renderer`](super::Renderer) asks for that
    /// from its first prepared frame on, unless [`Self::keep_instances`]): then it is empty,
    /// and [`Self::instance_count`] says how many there are.
    pub instances: Vec<InstanceData>,
    /// Always pack the instances into [`Self::instances`] (for a tool that reads them), even
    /// when a renderer offers its GPU buffer; the renderer then uploads them from there.
    pub keep_instances: bool,
    /// The camera the frame is seen from (the first [`Camera`]); `None`: nothing is drawn.
    pub camera: Option<CameraView>,
    groups: Groups,
    /// Per mesh handle index: its bounding sphere this frame (`Some(None)`: no such mesh).
    spheres: Vec<Option<Option<BoundingSphere>>>,
    /// Per group, as the frame began: what an entity's cached group is checked against.
    infos: Vec<GroupInfo>,
    /// The groups of each chunk of a frame, local to the chunk (kept for their allocations).
    chunks: Vec<ChunkGroups>,
    /// What the entities' [`DrawGroupCache`]s name groups of; 0 before the first frame.
    epoch: u32,
    /// Rows of the last frame that took their group from their cache.
    pub(crate) reused: u32,
    /// Instances this frame.
    instance_count: u32,
    /// The renderer (its [`InstanceSink::id`]) into whose GPU buffer extraction wrote this
    /// frame's instances; `None`: they are in [`Self::instances`].
    pub(crate) uploaded_to: Option<u64>,
    /// Where extraction writes the instances instead of [`Self::instances`], when it can.
    #[cfg(feature = "render")]
    pub(crate) sink: Option<Box<dyn InstanceSink>>,
}

/// Bytes of one [`InstanceData`].
#[cfg(feature = "render")]
pub(crate) const INSTANCE_BYTES: usize = size_of::<InstanceData>();

/// The staging memory of a renderer's instance-buffer write: one place per instance.
#[cfg(feature = "render")]
pub(crate) type InstanceStaging<'a> = wgpu::WriteOnly<'a, [[u8; INSTANCE_BYTES]]>;

/// Instances per block of staging memory handed to a thread whole (a slice of places cannot
/// go to another thread, an array can).
#[cfg(feature = "render")]
const STAGING_BLOCK: usize = 32;

/// A renderer's instance buffer, offered to extraction so that the instances are computed
/// straight into the memory the GPU copies them from (no copy of the whole frame's instances
/// from [`RenderBatches::instances`]).
#[cfg(feature = "render")]
pub(crate) trait InstanceSink: Send + Sync + std::fmt::Debug {
    /// The renderer's identity (see [`RenderBatches::uploaded_to`]).
    fn id(&self) -> u64;
    /// Whether the renderer still exists.
    fn is_alive(&self) -> bool;
    /// Queues a write of `count` instances at the start of the instance buffer (grown when
    /// too small), calling `fill` with its staging memory, `count` places, to write them into.
    /// `false` when it cannot (the renderer is gone, the device lost): `fill` was not called.
    fn write(&self, count: usize, fill: &mut dyn FnMut(InstanceStaging<'_>)) -> bool;
}

/// The places of one chunk entry, as they go to the thread that writes them.
trait Places: Send {
    /// What writes into them, on that thread.
    type Cursor: Put;
    fn cursor(self) -> Self::Cursor;
}

/// Writes one instance into the next place.
trait Put {
    fn put(&mut self, data: InstanceData);
}

impl<'a> Places for std::slice::IterMut<'a, InstanceData> {
    type Cursor = Self;
    fn cursor(self) -> Self {
        self
    }
}

impl Put for std::slice::IterMut<'_, InstanceData> {
    #[inline(always)]
    fn put(&mut self, data: InstanceData) {
        if let Some(place) = self.next() {
            *place = data;
        }
    }
}

/// A run of staging places: whole blocks, or single places where a block is shared by two
/// chunk entries.
#[cfg(feature = "render")]
enum StagingPlace<'a> {
    Block(wgpu::WriteOnly<'a, [[u8; INSTANCE_BYTES]; STAGING_BLOCK]>),
    One(wgpu::WriteOnly<'a, [u8; INSTANCE_BYTES]>),
}

#[cfg(feature = "render")]
impl<'a> Places for Vec<StagingPlace<'a>> {
    type Cursor = StagingCursor<'a>;
    fn cursor(self) -> StagingCursor<'a> {
        StagingCursor {
            places: self.into_iter(),
            block: None,
        }
    }
}

/// Writes through a chunk entry's staging places in order.
#[cfg(feature = "render")]
struct StagingCursor<'a> {
    places: std::vec::IntoIter<StagingPlace<'a>>,
    block: Option<wgpu::WriteOnlyIter<'a, [u8; INSTANCE_BYTES]>>,
}

#[cfg(feature = "render")]
impl Put for StagingCursor<'_> {
    #[inline(always)]
    fn put(&mut self, data: InstanceData) {
        loop {
            if let Some(place) = self.block.as_mut().and_then(Iterator::next) {
                place.write(bytemuck::cast(data));
                return;
            }
            match self.places.next() {
                Some(StagingPlace::Block(block)) => self.block = Some(block.into_iter()),
                Some(StagingPlace::One(place)) => {
                    place.write(bytemuck::cast(data));
                    return;
                }
                None => return,
            }
        }
    }
}

/// The staging places of each chunk entry: `staging` cut along `ranges` (which tile it in
/// order), in whole blocks where an entry covers one.
#[cfg(feature = "render")]
fn staging_places<'a>(
    staging: InstanceStaging<'a>,
    locals: &[ChunkGroups],
    ranges: &[(u32, usize, usize)],
) -> Vec<Vec<Vec<StagingPlace<'a>>>> {
    let mut outs: Vec<Vec<Vec<StagingPlace<'a>>>> = locals
        .iter()
        .map(|local| local.entries.iter().map(|_| Vec::new()).collect())
        .collect();
    let (blocks, tail) = staging.into_chunks::<STAGING_BLOCK>();
    let (mut blocks, mut tail) = (blocks.into_iter(), tail.into_iter());
    // The rest of a block shared by two entries.
    let mut split: Option<wgpu::WriteOnlyIter<'a, [u8; INSTANCE_BYTES]>> = None;
    for &(_, c, i) in ranges {
        let mut need = locals[c].entries[i].count as usize;
        let Some(places) = outs.get_mut(c).and_then(|outs| outs.get_mut(i)) else {
            continue;
        };
        while need > 0 {
            if let Some(one) = split.as_mut().and_then(Iterator::next) {
                places.push(StagingPlace::One(one));
                need -= 1;
                continue;
            }
            split = None;
            match blocks.next() {
                Some(block) if need >= STAGING_BLOCK => {
                    places.push(StagingPlace::Block(block));
                    need -= STAGING_BLOCK;
                }
                Some(block) => split = Some(block.into_iter()),
                None => match tail.next() {
                    Some(one) => {
                        places.push(StagingPlace::One(one));
                        need -= 1;
                    }
                    None => break,
                },
            }
        }
    }
    outs
}

#[derive(Debug, Default)]
struct Groups {
    index: HashMap<BatchKey, usize, BuildHasherDefault<FxHasher>>,
    /// Key, material, instance count this frame, write cursor.
    entries: Vec<(BatchKey, Material, u32, u32)>,
    /// The group of each drawable in query order (`u32::MAX`: hidden).
    slots: Vec<u32>,
    /// Recently looked-up keys and their groups, in sets of two picked by a hash of the
    /// whole key: neighbours in a table, and entities interleaved over a few groups, hit here
    /// instead of hashing the whole key for the map.
    recent: [[Option<(BatchKey, u32)>; 2]; RECENT_SETS],
}

/// Sets in [`Groups::recent`] (a power of two).
const RECENT_SETS: usize = 32;

impl Groups {
    /// The group of `key`, appended (with `material` and no instances) when new.
    #[inline(always)]
    fn group_of(&mut self, key: BatchKey, material: &Material) -> u32 {
        let set = &mut self.recent[key.recent_set()];
        match set {
            [Some((k, s)), _] | [_, Some((k, s))] if k.same_as(&key) => *s,
            _ => {
                let s = match self.index.get(&key) {
                    Some(&i) => i as u32,
                    None => {
                        let i = self.entries.len();
                        self.entries.push((key, *material, 0, 0));
                        self.index.insert(key, i);
                        i as u32
                    }
                };
                // The newest in front, the older one second, the oldest forgotten.
                *set = [Some((key, s)), set[0]];
                s
            }
        }
    }

    /// Counts one drawable (`None`: hidden) into its group and records its slot.
    #[inline]
    fn count(&mut self, item: Option<(&Mesh, &Material, &GlobalTransform, RenderLayer)>) {
        let Some((mesh, material, global, layer)) = item else {
            self.slots.push(u32::MAX);
            return;
        };
        let key = BatchKey {
            layer,
            mirrored: global.is_mirrored(),
            mesh: mesh.mesh,
            submesh: mesh.submesh,
            material: material.key(),
        };
        let slot = self.group_of(key, material);
        if let Some(e) = self.entries.get_mut(slot as usize) {
            e.2 += 1;
        }
        self.slots.push(slot);
    }
}

impl BatchKey {
    /// `self == other`, without branches or a call (the derived equality calls `memcmp` for
    /// the material's words): the test of every cache hit.
    #[inline(always)]
    fn same_as(&self, other: &Self) -> bool {
        let words = self
            .material
            .0
            .iter()
            .zip(&other.material.0)
            .fold(0, |diff, (a, b)| diff | (a ^ b));
        words == 0
            && self.mesh == other.mesh
            && self.submesh == other.submesh
            && self.mirrored == other.mirrored
            && self.layer == other.layer
    }

    /// The set of [`Groups::recent`] that may hold this key: a hash of every word of the key
    /// made of independent multiplies (no dependency chain, so it vectorises), its top bits.
    #[inline]
    fn recent_set(&self) -> usize {
        const ODD: [u32; 19] = [
            0x52E6_B439,
            0xF2A7_4DE5,
            0x269E_0D37,
            0x6513_270F,
            0xA6A3_A451,
            0x0C5C_7FD1,
            0x128B_2F33,
            0xD23F_0825,
            0x892F_902B,
            0x1818_E811,
            0x5D9D_C9F9,
            0x9531_985D,
            0x0ED9_0475,
            0xE8E2_5D95,
            0x81E7_4EF5,
            0x36F6_75CD,
            0x0999_50D9,
            0x1600_A35B,
            0x6F03_675B,
        ];
        let mut h = self
            .mesh
            .index()
            .wrapping_mul(0x6B0D_549B)
            .wrapping_add(
                self.submesh
                    .map_or(0x11E2_0B8F, |s| s.wrapping_mul(0x3D9C_1725)),
            )
            .wrapping_add(
                (u32::from(self.mirrored) | (self.layer as u32) << 1).wrapping_mul(0x1738_F7D9),
            );
        for (word, k) in self.material.0.iter().zip(ODD) {
            h = h.wrapping_add(word.wrapping_mul(k));
        }
        (h >> (32 - RECENT_SETS.trailing_zeros())) as usize
    }
}

impl RenderBatches {
    /// Starts a frame: zeroes every group's count, keeping the allocations. Groups that stayed
    /// empty are forgotten when they outnumber the live ones (no unbounded growth); the
    /// groups' indices then move, and every entity's cached group is forgotten with them.
    pub fn begin(&mut self, camera: Option<CameraView>) {
        self.camera = camera;
        self.uploaded_to = None;
        if self.epoch == 0 {
            self.epoch = next_epoch();
        }
        let g = &mut self.groups;
        let live = g.entries.iter().filter(|e| e.2 > 0).count();
        if g.entries.len() > 64 && g.entries.len() > 2 * live {
            self.epoch = next_epoch();
            g.entries.retain(|e| e.2 > 0);
            g.index.clear();
            for (i, e) in g.entries.iter().enumerate() {
                g.index.insert(e.0, i);
            }
        }
        for e in &mut g.entries {
            e.2 = 0;
        }
        g.slots.clear();
        // Group indices may have moved (retain above): forget them.
        g.recent = [[None; 2]; RECENT_SETS];
    }

    /// Counts one drawable (`None`: hidden) into its group. Call in query order, then
    /// [`Self::layout`], then [`Self::write`] in the same order.
    #[inline]
    pub fn count(&mut self, item: Option<(&Mesh, &Material, &GlobalTransform, RenderLayer)>) {
        self.groups.count(item);
    }

    /// Lays the groups out, world layer first: fills [`Self::batches`] and sizes
    /// [`Self::instances`] (keeping its allocation).
    pub fn layout(&mut self) {
        self.layout_groups();
        self.instances
            .resize(self.instance_count as usize, bytemuck::Zeroable::zeroed());
    }

    /// Instances this frame: the length of [`Self::instances`], unless extraction wrote them
    /// straight into a renderer's GPU buffer.
    pub fn instance_count(&self) -> usize {
        self.instance_count as usize
    }

    /// [`Self::layout`] without sizing [`Self::instances`].
    fn layout_groups(&mut self) {
        self.batches.clear();
        let mut next = 0u32;
        for layer in [RenderLayer::World, RenderLayer::Cockpit] {
            for e in &mut self.groups.entries {
                if e.0.layer != layer || e.2 == 0 {
                    continue;
                }
                e.3 = next;
                self.batches.push(Batch {
                    key: e.0,
                    material: e.1,
                    instances: next..next + e.2,
                });
                next += e.2;
            }
        }
        self.instance_count = next;
    }

    /// Writes the instance data of the drawables counted, in the same order, straight into
    /// their place in [`Self::instances`].
    #[inline]
    pub fn write<'a>(&mut self, globals: impl Iterator<Item = &'a GlobalTransform>) {
        let RenderBatches {
            instances, groups, ..
        } = self;
        for (global, &slot) in globals.zip(&groups.slots) {
            if let Some(e) = groups.entries.get_mut(slot as usize) {
                if let Some(dst) = instances.get_mut(e.3 as usize) {
                    *dst = InstanceData::from_global(global);
                }
                e.3 += 1;
            }
        }
    }
}

/// The six planes of a view frustum, for culling bounding spheres.
#[derive(Debug, Clone, Copy)]
pub struct Frustum {
    /// Unit plane normals and offsets, one plane per lane: a point `p` is inside when
    /// `normal · p + d ≥ 0` for every plane. Planes 0–3 in the first vector, 4 and 5 (twice)
    /// in the second, so one sphere is tested against all six with a few vector operations.
    xs: [Vec4; 2],
    ys: [Vec4; 2],
    zs: [Vec4; 2],
    ds: [Vec4; 2],
}

impl Frustum {
    /// The planes of a left-handed, depth 0..1 projection × view matrix (Gribb–Hartmann).
    pub fn from_clip_from_world(m: Mat4) -> Self {
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(|p| {
            let length = p.truncate().length();
            if length > 0.0 && length.is_finite() {
                p / length
            } else {
                Vec4::new(0.0, 0.0, 0.0, 1.0) // degenerate: culls nothing
            }
        });
        let lanes = |component: fn(Vec4) -> f32| {
            let c = planes.map(component);
            [
                Vec4::new(c[0], c[1], c[2], c[3]),
                Vec4::new(c[4], c[5], c[4], c[5]),
            ]
        };
        Self {
            xs: lanes(|p| p.x),
            ys: lanes(|p| p.y),
            zs: lanes(|p| p.z),
            ds: lanes(|p| p.w),
        }
    }

    /// Whether a mesh with the `local` bounding sphere, placed by `global`, may be in view.
    /// Conservative: never culls something visible.
    #[inline]
    pub fn intersects_sphere(&self, local: BoundingSphere, global: &GlobalTransform) -> bool {
        let affine = global.affine();
        let centre = affine.transform_point3a(local.centre);
        let radius = local.radius * global.max_scale();
        if !(radius.is_finite() && centre.is_finite()) {
            return true;
        }
        let (x, y, z) = (
            Vec4::splat(centre.x),
            Vec4::splat(centre.y),
            Vec4::splat(centre.z),
        );
        let least = Vec4::splat(-radius);
        let inside = |i: usize| {
            (self.xs[i] * x + self.ys[i] * y + self.zs[i] * z + self.ds[i])
                .cmpge(least)
                .all()
        };
        inside(0) && inside(1)
    }
}

/// A sphere around a mesh's bounds, in the mesh's own space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    /// Centre of the bounds.
    pub centre: glam::Vec3A,
    /// Half the diagonal of the bounds.
    pub radius: f32,
}

impl BoundingSphere {
    /// The sphere through the corners of `bounds`.
    pub fn of(bounds: &Aabb) -> Self {
        let (min, max) = (Vec3::from(bounds.min), Vec3::from(bounds.max));
        Self {
            centre: ((min + max) * 0.5).into(),
            radius: (max - min).length() * 0.5,
        }
    }
}

/// The batch group an entity's drawable fell into at its last extraction, kept on the entity
/// (a component every [`Mesh`] requires) so that while its `Mesh` and `Material` stay
/// unchanged a frame finds its group without reading its material or building its key.
/// Written by [`extract_render_batches`] alone, without change detection; there is nothing to
/// set. It names a group only of the [`RenderBatches`] whose epoch it carries, and only while
/// the group's layer and winding are still the entity's; a default one names none.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawGroupCache {
    /// The [`RenderBatches::epoch`] the group index belongs to; 0: none.
    epoch: u32,
    /// The index of the group in the frame's groups.
    group: u32,
}

/// A fresh epoch, never 0, never handed out twice (in practice): every [`RenderBatches`]
/// gets its own, and a new one whenever its groups' indices move, so no entity's
/// [`DrawGroupCache`] can name a group of another set or a moved one.
fn next_epoch() -> u32 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    loop {
        let epoch = NEXT.fetch_add(1, Ordering::Relaxed);
        if epoch != 0 {
            return epoch;
        }
    }
}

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
const PARALLEL_MIN_DRAWABLES: usize = 8192;

/// The fewest rows a chunk of a parallel extraction gets (small tables are merged into one
/// chunk, large ones cut into several).
const CHUNK_MIN_ROWS: usize = 1024;

/// Chunks per pool thread in a parallel extraction, so a thread that falls behind leaves
/// its share to the others.
const CHUNKS_PER_THREAD: usize = 8;

/// Extracts the visible drawables into [`RenderBatches`], grouped for instancing.
///
/// **Reads** `Mesh`, `Material`, `GlobalTransform`, `Visibility`, `CockpitLayer`, the first
/// `Camera`'s `CameraView`. **Writes** [`RenderBatches`], [`FrameStats`] (`batches`,
/// `instances`, `extract`), each drawable's [`DrawGroupCache`], and — when a renderer has
/// offered its instance buffer (a [`Renderer`](super::Renderer) does once it has prepared a
/// frame) — the instances into that buffer's staging memory, queued on its queue, instead of
/// into [`RenderBatches::instances`]. Runs in `Render`, so after transform propagation and the
/// camera views of `PostUpdate`.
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
            let tables: Vec<Rows<'_>> = tables
                .map(
                    |(meshes, materials, globals, visibility, cockpit, caches)| {
                        let (mesh_changed, material_changed) = (
                            meshes.changed_ticks_slice(),
                            materials.changed_ticks_slice(),
                        );
                        Rows {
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
            let parallel = tables.iter().map(Rows::len).sum::<usize>() >= parallel_min;
            extract_tables(&mut batches, frustum.as_ref(), meshes, tables, parallel);
        }
        // Not reached while every component read is table-stored: grouping by key from scratch.
        Err(_) => extract_by_key(&mut batches, frustum.as_ref(), meshes, &drawables),
    }
    stats.batches = batches.batches.len() as u32;
    stats.instances = batches.instance_count() as u32;
    stats.extract = start.elapsed();
}

/// Whether a drawable is drawn: not hidden, and in view (always, on the cockpit layer, which
/// rides with the camera).
#[inline]
fn is_drawn(
    frustum: Option<&Frustum>,
    sphere: impl FnOnce() -> Option<BoundingSphere>,
    global: &GlobalTransform,
    visibility: Option<&Visibility>,
    cockpit: bool,
) -> bool {
    visibility != Some(&Visibility::Hidden) && in_view(frustum, sphere, global, cockpit)
}

/// Whether a drawable is in view (always, on the cockpit layer).
#[inline]
fn in_view(
    frustum: Option<&Frustum>,
    sphere: impl FnOnce() -> Option<BoundingSphere>,
    global: &GlobalTransform,
    cockpit: bool,
) -> bool {
    cockpit
        || frustum.is_none_or(|frustum| {
            sphere().is_none_or(|sphere| frustum.intersects_sphere(sphere, global))
        })
}

/// The layer of a drawable.
#[inline]
fn layer_of(cockpit: bool) -> RenderLayer {
    if cockpit {
        RenderLayer::Cockpit
    } else {
        RenderLayer::World
    }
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

/// Consecutive rows of one table of drawables, with their change ticks and group caches.
#[derive(Debug)]
struct Rows<'a> {
    meshes: &'a [Mesh],
    materials: &'a [Material],
    globals: &'a [GlobalTransform],
    visibility: Option<&'a [Visibility]>,
    cockpit: bool,
    mesh_changed: &'a [Tick],
    material_changed: &'a [Tick],
    last_run: Tick,
    this_run: Tick,
    caches: &'a mut [DrawGroupCache],
}

impl<'a> Rows<'a> {
    fn len(&self) -> usize {
        self.meshes
            .len()
            .min(self.materials.len())
            .min(self.globals.len())
            .min(self.mesh_changed.len())
            .min(self.material_changed.len())
            .min(self.caches.len())
    }

    /// These rows cut into pieces of at most `rows` (at least one row each), pushed in order.
    fn cut(self, rows: usize, into: &mut Vec<Rows<'a>>) {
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
    fn split_at(self, at: usize) -> (Rows<'a>, Rows<'a>) {
        let (caches, caches_tail) = self.caches.split_at_mut(at);
        let visibility = self.visibility.map(|v| v.split_at(at.min(v.len())));
        let head = Rows {
            meshes: &self.meshes[..at],
            materials: &self.materials[..at],
            globals: &self.globals[..at],
            visibility: visibility.map(|v| v.0),
            cockpit: self.cockpit,
            mesh_changed: &self.mesh_changed[..at],
            material_changed: &self.material_changed[..at],
            last_run: self.last_run,
            this_run: self.this_run,
            caches,
        };
        let tail = Rows {
            meshes: &self.meshes[at..],
            materials: &self.materials[at..],
            globals: &self.globals[at..],
            visibility: visibility.map(|v| v.1),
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

/// A row that is not drawn this frame, in [`ChunkGroups::slots`].
const HIDDEN: u32 = u32::MAX;

/// Flags a row of [`ChunkGroups::slots`] whose group cache the write pass sets.
const MISSED: u32 = 1 << 31;

/// Direct-mapped entries of [`ChunkGroups::direct`] (a power of two).
const DIRECT: usize = 256;

/// What the chunks of a frame read while they count: the frame's groups as the frame began.
#[derive(Clone, Copy)]
struct FrameGroups<'a> {
    groups: &'a Groups,
    /// Per frame group: what a cached row is checked against, and its mesh's bounds.
    infos: &'a [GroupInfo],
    /// Per mesh handle index: its bounding sphere (`Some(None)`: no such mesh).
    spheres: &'a [Option<Option<BoundingSphere>>],
    frustum: Option<&'a Frustum>,
    epoch: u32,
}

/// What a cached row's group is checked against and culled with.
#[derive(Debug, Clone, Copy)]
struct GroupInfo {
    layer: RenderLayer,
    mirrored: bool,
    /// The mesh's bounding sphere, `None` when it has no bounds (never culled).
    sphere: Option<BoundingSphere>,
}

/// One chunk's groups: each is a group the frame already had, or a key new this frame. Each
/// appears once, so a batch's instances from this chunk are one range, in row order.
#[derive(Debug, Default)]
struct ChunkGroups {
    /// The frame group of each (`NEW` until the merge gives a new key one) and the rows
    /// counted.
    entries: Vec<ChunkEntry>,
    /// The entries of keys new this frame, with their key and material.
    new: Vec<(u32, BatchKey, Material)>,
    /// Per row: the entry (`| MISSED` for a row grouped by key), or `HIDDEN`.
    slots: Vec<u32>,
    /// Frame group → entry, direct-mapped by the group's low bits…
    direct: Vec<(u32, u32)>,
    /// …and for the groups that collide there.
    by_group: HashMap<u32, u32, BuildHasherDefault<FxHasher>>,
    /// New keys → entry.
    by_key: HashMap<BatchKey, u32, BuildHasherDefault<FxHasher>>,
    /// Recently looked-up keys and their entries, as in [`Groups::recent`].
    recent: [[Option<(BatchKey, u32)>; 2]; RECENT_SETS],
    /// Rows that took their cached group.
    reused: u32,
}

#[derive(Debug, Clone, Copy)]
struct ChunkEntry {
    group: u32,
    count: u32,
}

/// [`ChunkEntry::group`] of a key the frame's groups do not have yet.
const NEW: u32 = u32::MAX;

impl ChunkGroups {
    /// Empties the chunk's groups, keeping the allocations.
    fn clear(&mut self) {
        self.entries.clear();
        self.new.clear();
        self.slots.clear();
        self.direct.clear();
        self.direct.resize(DIRECT, (NEW, 0));
        self.by_group.clear();
        self.by_key.clear();
        self.recent = [[None; 2]; RECENT_SETS];
        self.reused = 0;
    }

    /// The entry of frame group `group`.
    #[inline(always)]
    fn of_frame_group(&mut self, group: u32) -> u32 {
        let direct = &mut self.direct[group as usize & (DIRECT - 1)];
        if direct.0 == group {
            return direct.1;
        }
        let entries = &mut self.entries;
        let entry = *self.by_group.entry(group).or_insert_with(|| {
            entries.push(ChunkEntry { group, count: 0 });
            entries.len() as u32 - 1
        });
        *direct = (group, entry);
        entry
    }

    /// The entry of `key` (the frame group's, when the frame has one).
    #[inline]
    fn of_key(&mut self, key: BatchKey, material: &Material, frame: &Groups) -> u32 {
        let set = key.recent_set();
        if let [Some((k, entry)), _] | [_, Some((k, entry))] = self.recent[set]
            && k.same_as(&key)
        {
            return entry;
        }
        let entry = match frame.index.get(&key) {
            Some(&group) => self.of_frame_group(group as u32),
            None => {
                let (entries, new) = (&mut self.entries, &mut self.new);
                *self.by_key.entry(key).or_insert_with(|| {
                    let entry = entries.len() as u32;
                    entries.push(ChunkEntry {
                        group: NEW,
                        count: 0,
                    });
                    new.push((entry, key, *material));
                    entry
                })
            }
        };
        let set = &mut self.recent[set];
        *set = [Some((key, entry)), set[0]];
        entry
    }

    /// Counts the rows of each entry from the slots.
    fn tally(&mut self) {
        for &slot in &self.slots {
            if slot != HIDDEN
                && let Some(e) = self.entries.get_mut((slot & !MISSED) as usize)
            {
                e.count += 1;
            }
        }
    }
}

/// One chunk of an extraction: consecutive pieces of rows (whole small tables, or part of a
/// large one), in query order.
type Chunk<'a, 'r> = &'r mut [Rows<'a>];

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
fn extract_tables(
    batches: &mut RenderBatches,
    frustum: Option<&Frustum>,
    meshes: Option<&Assets<MeshData>>,
    tables: Vec<Rows<'_>>,
    parallel: bool,
) {
    let pool = ComputeTaskPool::get_or_init(TaskPool::default);
    let threads = pool.thread_num().max(1);
    let total: usize = tables.iter().map(Rows::len).sum();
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
            layer: e.0.layer,
            mirrored: e.0.mirrored,
            sphere: spheres
                .get(e.0.mesh.index() as usize)
                .copied()
                .flatten()
                .flatten(),
        }
    }));

    // Pieces of at most `chunk_rows`, gathered into chunks of at least `chunk_rows`.
    let mut pieces: Vec<Rows<'_>> = Vec::new();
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
                g.2 += e.count;
            }
        }
    }
    batches.layout_groups();
    // Each chunk entry's first instance: its frame group's cursor, in chunk order.
    let mut ranges: Vec<(u32, usize, usize)> = Vec::new();
    for (c, local) in locals_used.iter_mut().enumerate() {
        for (i, e) in local.entries.iter_mut().enumerate() {
            let Some(g) = batches.groups.entries.get_mut(e.group as usize) else {
                e.count = 0;
                continue;
            };
            ranges.push((g.3, c, i));
            g.3 += e.count;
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

/// The places of each chunk entry in `instances`: it cut along `ranges` (which tile it in
/// order).
fn slice_places<'a>(
    instances: &'a mut [InstanceData],
    locals: &[ChunkGroups],
    ranges: &[(u32, usize, usize)],
) -> Vec<Vec<std::slice::IterMut<'a, InstanceData>>> {
    let mut outs: Vec<Vec<std::slice::IterMut<'a, InstanceData>>> = locals
        .iter()
        .map(|local| local.entries.iter().map(|_| [].iter_mut()).collect())
        .collect();
    let mut rest = instances;
    let mut at = 0u32;
    for &(start, c, i) in ranges {
        let len = locals[c].entries[i].count;
        // The ranges tile the instances from 0, in order: `start == at` always.
        if start != at {
            break;
        }
        let Some((head, tail)) = std::mem::take(&mut rest).split_at_mut_checked(len as usize)
        else {
            break;
        };
        if let Some(out) = outs.get_mut(c).and_then(|outs| outs.get_mut(i)) {
            *out = head.iter_mut();
        }
        rest = tail;
        at = start + len;
    }
    outs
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
pub(super) mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::Assets;
    use crate::transform::Transform;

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
    fn spawn_camera_at_origin(world: &mut World) {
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

    fn run(world: &mut World) {
        world.init_resource::<RenderBatches>();
        world.init_resource::<FrameStats>();
        world.run_system_cached(extract_render_batches).unwrap();
    }

    #[test]
    fn entities_outside_the_view_are_culled_but_never_the_cockpit_layer() {
        let mut world = World::new();
        let mut assets = Assets::<MeshData>::default();
        let cube = assets.add(MeshData::bounds_only(Aabb {
            min: [-0.5; 3],
            max: [0.5; 3],
        }));
        world.insert_resource(assets);
        spawn_camera_at_origin(&mut world);
        let at = |x: f32, y: f32, z: f32| GlobalTransform::from(Transform::from_xyz(x, y, z));
        let material = Material::default();
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, 10.0))); // ahead
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, -10.0))); // behind
        world.spawn((Mesh::new(cube), material, at(100.0, 0.0, 10.0))); // far right
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, 1e5))); // past far
        // The right edge of the view is at x = 10·tan(30°)·16/9 ≈ 10.26 at this depth, and the
        // cube's bounding sphere has a radius of ≈ 0.87; the side plane leans ≈ 46°, so a centre
        // 2.2 past the edge is ≈ 1.6 away from the plane.
        world.spawn((Mesh::new(cube), material, at(10.6, 0.0, 10.0))); // partly in
        world.spawn((Mesh::new(cube), material, at(12.5, 0.0, 10.0))); // out
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, -10.0), CockpitLayer));
        run(&mut world);
        let batches = world.resource::<RenderBatches>();
        assert_eq!(
            batches.instances.len(),
            3,
            "ahead, the partly visible one and the cockpit-layer one are drawn"
        );
    }

    #[test]
    fn instances_group_by_mesh_and_material_into_contiguous_ranges() {
        let mut world = World::new();
        let meshes = mesh_handles(2);
        let red = Material {
            c_d: 0.9,
            ..Material::default()
        };
        let blue = Material::default();
        for i in 0..100 {
            world.spawn((
                Mesh::new(meshes[i % 2]),
                if i % 3 == 0 { red } else { blue },
                GlobalTransform::from_translation(Vec3::new(i as f32, 0.0, 0.0)),
            ));
        }
        world.spawn((
            Mesh::new(meshes[0]),
            red,
            GlobalTransform::IDENTITY,
            Visibility::Hidden,
        ));
        run(&mut world);
        let b = world.resource::<RenderBatches>();
        assert_eq!(b.batches.len(), 4, "2 meshes × 2 materials");
        assert_eq!(b.instances.len(), 100, "the hidden entity is skipped");
        let mut next = 0;
        for batch in &b.batches {
            assert_eq!(batch.instances.start, next, "ranges are contiguous");
            next = batch.instances.end;
            for inst in &b.instances[batch.instances.start as usize..batch.instances.end as usize] {
                let x = inst.world_from_local[3][0] as usize;
                assert_eq!(
                    meshes[x % 2],
                    batch.key.mesh,
                    "instance {x} in its mesh's batch"
                );
            }
        }
    }

    #[test]
    fn mirrored_and_cockpit_instances_get_their_own_batches_cockpit_last() {
        let mut world = World::new();
        let meshes = mesh_handles(1);
        world.spawn((
            Mesh::new(meshes[0]),
            GlobalTransform::IDENTITY,
            CockpitLayer,
        ));
        world.spawn((Mesh::new(meshes[0]), GlobalTransform::IDENTITY));
        world.spawn((
            Mesh::new(meshes[0]),
            GlobalTransform::from_matrix(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))),
        ));
        run(&mut world);
        let b = world.resource::<RenderBatches>();
        assert_eq!(b.batches.len(), 3);
        assert_eq!(
            b.batches[2].key.layer,
            RenderLayer::Cockpit,
            "cockpit drawn last"
        );
        assert_eq!(
            b.batches.iter().filter(|b| b.key.mirrored).count(),
            1,
            "the mirrored instance is batched apart"
        );
    }

    #[test]
    fn group_capacity_is_reused_across_frames() {
        let mut world = World::new();
        let meshes = mesh_handles(1);
        for _ in 0..10 {
            world.spawn((Mesh::new(meshes[0]), GlobalTransform::IDENTITY));
        }
        run(&mut world);
        let cap = world.resource::<RenderBatches>().instances.capacity();
        run(&mut world);
        assert_eq!(world.resource::<RenderBatches>().instances.capacity(), cap);
        assert_eq!(world.resource::<FrameStats>().instances, 10);
    }

    /// [`extract`] on one thread whatever the number of drawables.
    fn extract_sequential(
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
    fn extract_reference(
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
    fn run_with<M>(
        world: &mut World,
        batches: RenderBatches,
        system: impl IntoSystem<(), (), M> + 'static,
    ) -> RenderBatches {
        world.insert_resource(batches);
        world.init_resource::<FrameStats>();
        world.run_system_cached(system).unwrap();
        world.remove_resource::<RenderBatches>().unwrap()
    }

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

    /// A frame's changes for [`cached_groups_match_grouping_from_scratch`]: every way an
    /// entity's group can change, or its cache go stale, while it is drawn, hidden or culled.
    fn change_frame(world: &mut World, meshes: &[Handle<MeshData>], frame: usize) {
        let entities: Vec<Entity> = world
            .query_filtered::<Entity, With<Mesh>>()
            .iter(world)
            .collect();
        for (i, entity) in entities.into_iter().enumerate() {
            let mut e = world.entity_mut(entity);
            match (i * 7 + frame * 3) % 41 {
                // A new material (a group the frame may not have yet).
                0 => e.get_mut::<Material>().unwrap().c_d = 0.01 * (frame % 5) as f32,
                // Another mesh.
                1 => {
                    e.insert(Mesh::new(meshes[(i + frame) % meshes.len()]));
                }
                // The same material written again (changed, but the same group).
                2 => {
                    let same = *e.get::<Material>().unwrap();
                    *e.get_mut::<Material>().unwrap() = same;
                }
                // The winding flips, Mesh and Material untouched.
                3 => {
                    let g = *e.get::<GlobalTransform>().unwrap();
                    let flip = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
                    e.insert(GlobalTransform::from_matrix(g.to_matrix() * flip));
                }
                // The layer changes (the entity moves table, its cache with it).
                4 => {
                    if e.contains::<CockpitLayer>() {
                        e.remove::<CockpitLayer>();
                    } else {
                        e.insert(CockpitLayer);
                    }
                }
                // Hidden, its material changed while hidden, shown again later.
                5 => {
                    e.insert(Visibility::Hidden);
                    e.get_mut::<Material>().unwrap().c_s = 0.3;
                }
                6 | 7 => {
                    e.insert(Visibility::Visible);
                }
                // Out of view with a new material, back in view later.
                8 => {
                    e.insert(GlobalTransform::from_translation(Vec3::new(
                        900.0, 0.0, 10.0,
                    )));
                    e.get_mut::<Material>().unwrap().c_a = 0.2 + 0.01 * (frame % 3) as f32;
                }
                9 | 10 => {
                    let back = Vec3::new((i % 9) as f32 - 4.0, 0.0, 12.0);
                    e.insert(GlobalTransform::from_translation(back));
                }
                11 => e.despawn(),
                _ => {}
            }
        }
        // New entities, and on some frames a burst of one-off materials that leaves many
        // empty groups behind it (the next frame forgets them and the groups move).
        let burst = if frame % 4 == 1 { 200 } else { 20 };
        for k in 0..burst {
            world.spawn((
                Mesh::new(meshes[k % meshes.len()]),
                Material {
                    c_g: if burst > 20 { k as f32 * 1e-3 } else { 0.5 },
                    ..Material::default()
                },
                GlobalTransform::from_translation(Vec3::new((k % 9) as f32 - 4.0, 1.0, 15.0)),
            ));
        }
        if frame % 4 == 2 {
            let burst: Vec<Entity> = world
                .query::<(Entity, &Material)>()
                .iter(world)
                .filter(|(_, m)| m.c_g != 0.5 && m.c_g < 0.3)
                .map(|(e, _)| e)
                .collect();
            for e in burst {
                world.despawn(e);
            }
        }
    }

    /// The cached paths (in chunks on the pool, and on one thread) against grouping every
    /// entity from scratch, over frames that change every input of a group.
    fn cached_groups_match_grouping_from_scratch(parallel: bool) {
        let mut world = World::new();
        let mut assets = Assets::<MeshData>::default();
        let meshes: Vec<_> = (0..3)
            .map(|_| {
                assets.add(MeshData::bounds_only(Aabb {
                    min: [-0.5; 3],
                    max: [0.5; 3],
                }))
            })
            .collect();
        world.insert_resource(assets);
        spawn_camera_at_origin(&mut world);
        let n = if parallel {
            2 * PARALLEL_MIN_DRAWABLES
        } else {
            3000
        };
        for i in 0..n {
            world.spawn((
                Mesh::new(meshes[i % 3]),
                Material {
                    c_d: [0.2, 0.5][i % 2],
                    ..Material::default()
                },
                GlobalTransform::from_translation(Vec3::new(
                    (i % 9) as f32 - 4.0,
                    (i % 5) as f32 - 2.0,
                    10.0 + i as f32 * 1e-3,
                )),
            ));
        }
        let (mut cached, mut reference) = (RenderBatches::default(), RenderBatches::default());
        let (mut reused_all, mut moved) = (false, 0);
        for frame in 0..12 {
            let epoch = cached.epoch;
            cached = if parallel {
                run_with(&mut world, cached, extract_render_batches)
            } else {
                run_with(&mut world, cached, extract_sequential)
            };
            reference = run_with(&mut world, reference, extract_reference);
            assert_eq!(cached.chunks.len() > 1, parallel, "frame {frame}: chunks");
            assert!(
                cached.batches == reference.batches,
                "frame {frame}: batches"
            );
            assert!(
                cached.instances == reference.instances,
                "frame {frame}: instances"
            );
            let drawn = cached.instances.len() as u32;
            if frame == 0 || cached.epoch != epoch {
                // Nothing cached yet, or the groups moved (the one-off groups forgotten).
                moved += usize::from(frame > 0);
                assert_eq!(cached.reused, 0, "frame {frame}: no cache names a group");
            } else if frame % 3 == 0 {
                // A frame with no changes: every drawn entity takes its cached group.
                assert_eq!(cached.reused, drawn, "frame {frame}: every group reused");
                reused_all = true;
            } else {
                assert!(
                    cached.reused > drawn / 2 && cached.reused < drawn,
                    "frame {frame}: most, not all, reused ({} of {drawn})",
                    cached.reused
                );
            }
            if frame % 3 != 2 {
                change_frame(&mut world, &meshes, frame);
            }
        }
        assert!(moved > 0, "the groups moved at least once");
        assert!(reused_all, "a frame after no changes reuses every group");
    }

    #[test]
    fn cached_groups_in_chunks_match_grouping_from_scratch() {
        cached_groups_match_grouping_from_scratch(true);
    }

    #[test]
    fn cached_groups_on_one_thread_match_grouping_from_scratch() {
        cached_groups_match_grouping_from_scratch(false);
    }

    #[test]
    fn a_new_set_of_batches_ignores_the_caches_of_the_old_one() {
        let mut world = World::new();
        let meshes = mesh_handles(2);
        for i in 0..50 {
            world.spawn((Mesh::new(meshes[i % 2]), GlobalTransform::IDENTITY));
        }
        let first = run_with(&mut world, RenderBatches::default(), extract_render_batches);
        let first = run_with(&mut world, first, extract_render_batches);
        assert_eq!(first.reused, 50);
        // A fresh set whose groups start in another order: the old caches would misplace.
        world.spawn((Mesh::new(meshes[1]), GlobalTransform::IDENTITY));
        let mut fresh = RenderBatches::default();
        fresh.groups.group_of(
            BatchKey {
                layer: RenderLayer::World,
                mirrored: false,
                mesh: meshes[1],
                submesh: None,
                material: Material::default().key(),
            },
            &Material::default(),
        );
        let fresh = run_with(&mut world, fresh, extract_render_batches);
        assert_eq!(fresh.reused, 0);
        assert_eq!(fresh.batches[0].key.mesh, meshes[1]);
        assert_eq!(fresh.batches[0].instances.len(), 26);
        assert_eq!(fresh.batches[1].instances.len(), 25);
    }
}
