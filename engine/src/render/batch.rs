//! Extraction and batching: visible (mesh, material, world matrix) entities grouped into one
//! instanced draw per (layer, winding, mesh, submesh, material), with the per-instance matrices
//! packed into one contiguous array ready for upload. No wgpu here: this part builds and is
//! benchmarked without the `render` feature.
use super::components::{CockpitLayer, Material, MaterialKey, Mesh, Visibility};
use super::resources::FrameStats;
use crate::assets::{Handle, MeshData};
use crate::camera::{Camera, CameraView};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::Range;
use std::time::Instant;

/// One instance as the vertex shader reads it (vertex buffer, step mode `Instance`).
/// Same field order as `InstanceIn` in `shaders/phong.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceData {
    /// `world_from_local`, four columns.
    pub world_from_local: [[f32; 4]; 4],
    /// The normal matrix (inverse-transpose of the upper 3×3), three columns, each padded
    /// with a zero `w` to 16 bytes.
    pub normal_from_local: [[f32; 4]; 3],
}

const _: () = assert!(size_of::<InstanceData>() == 112);

impl InstanceData {
    /// The instance data of a world transform.
    #[inline]
    pub fn from_global(global: &GlobalTransform) -> Self {
        let n = global.normal_matrix();
        Self {
            world_from_local: global.to_matrix().to_cols_array_2d(),
            normal_from_local: [
                n.x_axis.extend(0.0).to_array(),
                n.y_axis.extend(0.0).to_array(),
                n.z_axis.extend(0.0).to_array(),
            ],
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
    /// Every instance, batch after batch.
    pub instances: Vec<InstanceData>,
    /// The camera the frame is seen from (the first [`Camera`]); `None`: nothing is drawn.
    pub camera: Option<CameraView>,
    groups: Groups,
}

#[derive(Debug, Default)]
struct Groups {
    index: HashMap<BatchKey, usize, BuildHasherDefault<FxHasher>>,
    /// Key, material, instance count this frame, write cursor.
    entries: Vec<(BatchKey, Material, u32, u32)>,
    /// The group of each drawable in query order (`u32::MAX`: hidden).
    slots: Vec<u32>,
    /// The last key looked up and its group: neighbours in a table often share one.
    last: Option<(BatchKey, u32)>,
}

impl RenderBatches {
    /// Starts a frame: zeroes every group's count, keeping the allocations. Groups that stayed
    /// empty are forgotten when they outnumber the live ones (no unbounded growth).
    pub fn begin(&mut self, camera: Option<CameraView>) {
        self.camera = camera;
        let g = &mut self.groups;
        let live = g.entries.iter().filter(|e| e.2 > 0).count();
        if g.entries.len() > 64 && g.entries.len() > 2 * live {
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
        g.last = None;
    }

    /// Counts one drawable (`None`: hidden) into its group. Call in query order, then
    /// [`Self::layout`], then [`Self::write`] in the same order.
    #[inline]
    pub fn count(&mut self, item: Option<(&Mesh, &Material, &GlobalTransform, RenderLayer)>) {
        let g = &mut self.groups;
        let Some((mesh, material, global, layer)) = item else {
            g.slots.push(u32::MAX);
            return;
        };
        let key = BatchKey {
            layer,
            mirrored: global.is_mirrored(),
            mesh: mesh.mesh,
            submesh: mesh.submesh,
            material: material.key(),
        };
        let slot = match g.last {
            Some((k, s)) if k == key => s,
            _ => {
                let s = match g.index.get(&key) {
                    Some(&i) => i as u32,
                    None => {
                        let i = g.entries.len();
                        g.entries.push((key, *material, 0, 0));
                        g.index.insert(key, i);
                        i as u32
                    }
                };
                g.last = Some((key, s));
                s
            }
        };
        g.entries[slot as usize].2 += 1;
        g.slots.push(slot);
    }

    /// Lays the groups out, world layer first: fills [`Self::batches`] and sizes
    /// [`Self::instances`] (keeping its allocation).
    pub fn layout(&mut self) {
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
        self.instances
            .resize(next as usize, bytemuck::Zeroable::zeroed());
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

/// The drawable entities extraction reads.
pub type DrawableQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Mesh,
        &'static Material,
        &'static GlobalTransform,
        Option<&'static Visibility>,
        Has<CockpitLayer>,
    ),
>;

/// Extracts the visible drawables into [`RenderBatches`], grouped for instancing.
///
/// **Reads** `Mesh`, `Material`, `GlobalTransform`, `Visibility`, `CockpitLayer`, the first
/// `Camera`'s `CameraView`. **Writes** [`RenderBatches`], [`FrameStats`] (`batches`,
/// `instances`, `extract`). Runs in `Render`, so after transform propagation and the camera
/// views of `PostUpdate`.
pub fn extract_render_batches(
    mut batches: ResMut<RenderBatches>,
    mut stats: ResMut<FrameStats>,
    cameras: Query<&CameraView, With<Camera>>,
    drawables: DrawableQuery,
) {
    let start = Instant::now();
    batches.begin(cameras.iter().next().copied());
    // Two passes over the query: count into groups, then write each instance in place, so
    // the instance data is written once, already contiguous per batch.
    for (mesh, material, global, visibility, cockpit) in &drawables {
        let layer = if cockpit {
            RenderLayer::Cockpit
        } else {
            RenderLayer::World
        };
        let visible = visibility != Some(&Visibility::Hidden);
        batches.count(visible.then_some((mesh, material, global, layer)));
    }
    batches.layout();
    batches.write(drawables.iter().map(|(_, _, global, _, _)| global));
    stats.batches = batches.batches.len() as u32;
    stats.instances = batches.instances.len() as u32;
    stats.extract = start.elapsed();
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::Assets;
    use glam::{Mat4, Vec3};

    fn mesh_handles(n: usize) -> Vec<Handle<MeshData>> {
        let mut assets = Assets::<MeshData>::default();
        (0..n)
            .map(|_| {
                assets.add(MeshData {
                    vertices: vec![],
                    indices: vec![],
                    bounds: crate::assets::Aabb {
                        min: [0.0; 3],
                        max: [0.0; 3],
                    },
                    submeshes: vec![],
                    material_names: vec![],
                })
            })
            .collect()
    }

    fn run(world: &mut World) {
        world.init_resource::<RenderBatches>();
        world.init_resource::<FrameStats>();
        world.run_system_cached(extract_render_batches).unwrap();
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
}
