//! The groups instances are counted into: the frame's ([`Groups`], one per batch key, kept
//! from frame to frame), each chunk's own while a parallel extraction counts
//! ([`ChunkGroups`], [`ChunkEntry`]), what the chunks read of the frame's ([`FrameGroups`],
//! [`GroupInfo`]), and the epochs that say whose groups an entity's [`DrawGroupCache`] (the
//! group its drawable fell into last) names.
//!
//! [`DrawGroupCache`]: crate::render::DrawGroupCache
use super::batches::{BatchKey, RenderLayer};
use super::cull::{BoundingSphere, Frustum};
use crate::render::components::{Material, Mesh};
use crate::transform::GlobalTransform;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicU32, Ordering};

/// A tiny FxHash: batching hashes one small key per entity, SipHash would dominate.
#[derive(Default)]
pub(super) struct FxHasher(u64);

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

#[derive(Debug, Default)]
pub(super) struct Groups {
    pub(super) index: HashMap<BatchKey, usize, BuildHasherDefault<FxHasher>>,
    /// Key, material, instance count this frame, write cursor.
    pub(super) entries: Vec<GroupEntry>,
    /// The group of each drawable in query order (`u32::MAX`: hidden).
    pub(super) slots: Vec<u32>,
    /// Recently looked-up keys and their groups, in sets of two picked by a hash of the
    /// whole key: neighbours in a table, and entities interleaved over a few groups, hit here
    /// instead of hashing the whole key for the map.
    pub(super) recent: [[Option<(BatchKey, u32)>; 2]; RECENT_SETS],
}

/// One of [`Groups::entries`].
#[derive(Debug, Clone, Copy)]
pub(super) struct GroupEntry {
    /// The key.
    pub(super) key: BatchKey,
    /// The material.
    pub(super) material: Material,
    /// Instances this frame.
    pub(super) count: u32,
    /// Write cursor: where the group's next instance goes.
    pub(super) cursor: u32,
}

/// Sets in [`Groups::recent`] (a power of two).
pub(super) const RECENT_SETS: usize = 32;

impl Groups {
    /// The group of `key`, appended (with `material` and no instances) when new.
    #[inline(always)]
    pub(super) fn group_of(&mut self, key: BatchKey, material: &Material) -> u32 {
        let set = &mut self.recent[key.recent_set()];
        match set {
            [Some((k, s)), _] | [_, Some((k, s))] if k.same_as(&key) => *s,
            _ => {
                let s = match self.index.get(&key) {
                    Some(&i) => i as u32,
                    None => {
                        let i = self.entries.len();
                        self.entries.push(GroupEntry {
                            key,
                            material: *material,
                            count: 0,
                            cursor: 0,
                        });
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
    pub(super) fn count(
        &mut self,
        item: Option<(&Mesh, &Material, &GlobalTransform, RenderLayer)>,
    ) {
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
            e.count += 1;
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

/// A fresh epoch, never 0, never handed out twice (in practice): every [`RenderBatches`]
/// gets its own, and a new one whenever its groups' indices move, so no entity's
/// [`DrawGroupCache`] can name a group of another set or a moved one.
///
/// [`RenderBatches`]: super::RenderBatches
/// [`DrawGroupCache`]: crate::render::DrawGroupCache
pub(super) fn next_epoch() -> u32 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    loop {
        let epoch = NEXT.fetch_add(1, Ordering::Relaxed);
        if epoch != 0 {
            return epoch;
        }
    }
}

/// A row that is not drawn this frame, in [`ChunkGroups::slots`].
pub(super) const HIDDEN: u32 = u32::MAX;

/// Flags a row of [`ChunkGroups::slots`] whose group cache the write pass sets.
pub(super) const MISSED: u32 = 1 << 31;

/// Direct-mapped entries of [`ChunkGroups::direct`] (a power of two).
const DIRECT: usize = 256;

/// What the chunks of a frame read while they count: the frame's groups as the frame began.
#[derive(Clone, Copy)]
pub(super) struct FrameGroups<'a> {
    pub(super) groups: &'a Groups,
    /// Per frame group: what a cached row is checked against, and its mesh's bounds.
    pub(super) infos: &'a [GroupInfo],
    /// Per mesh handle index: its bounding sphere (`Some(None)`: no such mesh).
    pub(super) spheres: &'a [Option<Option<BoundingSphere>>],
    pub(super) frustum: Option<&'a Frustum>,
    pub(super) epoch: u32,
}

/// What a cached row's group is checked against and culled with.
#[derive(Debug, Clone, Copy)]
pub(super) struct GroupInfo {
    pub(super) layer: RenderLayer,
    pub(super) mirrored: bool,
    /// The mesh's bounding sphere, `None` when it has no bounds (never culled).
    pub(super) sphere: Option<BoundingSphere>,
}

/// One chunk's groups: each is a group the frame already had, or a key new this frame. Each
/// appears once, so a batch's instances from this chunk are one range, in row order.
#[derive(Debug, Default)]
pub(super) struct ChunkGroups {
    /// The frame group of each (`NEW` until the merge gives a new key one) and the rows
    /// counted.
    pub(super) entries: Vec<ChunkEntry>,
    /// The entries of keys new this frame, with their key and material.
    pub(super) new: Vec<(u32, BatchKey, Material)>,
    /// Per row: the entry (`| MISSED` for a row grouped by key), or `HIDDEN`.
    pub(super) slots: Vec<u32>,
    /// Frame group → entry, direct-mapped by the group's low bits…
    direct: Vec<DirectEntry>,
    /// …and for the groups that collide there.
    by_group: HashMap<u32, u32, BuildHasherDefault<FxHasher>>,
    /// New keys → entry.
    by_key: HashMap<BatchKey, u32, BuildHasherDefault<FxHasher>>,
    /// Recently looked-up keys and their entries, as in [`Groups::recent`].
    recent: [[Option<(BatchKey, u32)>; 2]; RECENT_SETS],
    /// Rows that took their cached group.
    pub(super) reused: u32,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct ChunkEntry {
    pub(super) group: u32,
    pub(super) count: u32,
}

/// One of [`ChunkGroups::direct`]: a frame group and its entry in the chunk.
#[derive(Debug, Clone, Copy)]
struct DirectEntry {
    group: u32,
    entry: u32,
}

/// [`ChunkEntry::group`] of a key the frame's groups do not have yet.
const NEW: u32 = u32::MAX;

impl ChunkGroups {
    /// Empties the chunk's groups, keeping the allocations.
    pub(super) fn clear(&mut self) {
        self.entries.clear();
        self.new.clear();
        self.slots.clear();
        self.direct.clear();
        self.direct.resize(
            DIRECT,
            DirectEntry {
                group: NEW,
                entry: 0,
            },
        );
        self.by_group.clear();
        self.by_key.clear();
        self.recent = [[None; 2]; RECENT_SETS];
        self.reused = 0;
    }

    /// The entry of frame group `group`.
    #[inline(always)]
    pub(super) fn of_frame_group(&mut self, group: u32) -> u32 {
        let direct = &mut self.direct[group as usize & (DIRECT - 1)];
        if direct.group == group {
            return direct.entry;
        }
        let entries = &mut self.entries;
        let entry = *self.by_group.entry(group).or_insert_with(|| {
            entries.push(ChunkEntry { group, count: 0 });
            entries.len() as u32 - 1
        });
        *direct = DirectEntry { group, entry };
        entry
    }

    /// The entry of `key` (the frame group's, when the frame has one).
    #[inline]
    pub(super) fn of_key(&mut self, key: BatchKey, material: &Material, frame: &Groups) -> u32 {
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
    pub(super) fn tally(&mut self) {
        for &slot in &self.slots {
            if slot != HIDDEN
                && let Some(e) = self.entries.get_mut((slot & !MISSED) as usize)
            {
                e.count += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::{Aabb, Assets, Handle, MeshData};
    use crate::frame::Visibility;
    use crate::render::components::CockpitLayer;
    use crate::render::extract::testing::{
        extract_reference, extract_sequential, mesh_handles, run_with, spawn_camera_at_origin,
    };
    use crate::render::extract::{PARALLEL_MIN_DRAWABLES, RenderBatches, extract_render_batches};
    use bevy_ecs::prelude::*;
    use glam::{Mat4, Vec3};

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
