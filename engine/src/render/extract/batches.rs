//! The draw list extraction fills: one instance as the shader reads it ([`InstanceData`]),
//! what makes instances drawable in one call ([`BatchKey`], [`RenderLayer`]), one instanced
//! draw ([`Batch`]), and the frame's [`RenderBatches`] with the steps that fill it one entity at
//! a time (begin, count, layout, write).
use super::cull::BoundingSphere;
use super::groups::{ChunkGroups, GroupInfo, Groups, RECENT_SETS, next_epoch};
#[cfg(feature = "render")]
use super::staging::InstanceSink;
use crate::assets::{Handle, MeshData};
use crate::camera::CameraView;
use crate::render::components::{Material, MaterialKey, Mesh};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;
use std::ops::Range;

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

/// The layer of a drawable.
#[inline]
pub(super) fn layer_of(cockpit: bool) -> RenderLayer {
    if cockpit {
        RenderLayer::Cockpit
    } else {
        RenderLayer::World
    }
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

/// This frame's draw list. Written by [`extract_render_batches`] in the `Render` schedule;
/// read by the renderer. Its buffers keep their capacity from frame to frame.
///
/// [`extract_render_batches`]: super::extract_render_batches
#[derive(Resource, Debug, Default)]
pub struct RenderBatches {
    /// The batches, world layer first, then cockpit; each range is contiguous.
    pub batches: Vec<Batch>,
    /// Every instance, batch after batch — except in a frame whose instances extraction wrote
    /// straight into a renderer's GPU buffer (a [`Renderer`] asks for that from its first
    /// prepared frame on, unless [`Self::keep_instances`]): then it is empty, and
    /// [`Self::instance_count`] says how many there are.
    ///
    /// [`Renderer`]: crate::render::Renderer
    pub instances: Vec<InstanceData>,
    /// Always pack the instances into [`Self::instances`] (for a tool that reads them), even
    /// when a renderer offers its GPU buffer; the renderer then uploads them from there.
    pub keep_instances: bool,
    /// The camera the frame is seen from (the first [`Camera`]); `None`: nothing is drawn.
    ///
    /// [`Camera`]: crate::camera::Camera
    pub camera: Option<CameraView>,
    pub(super) groups: Groups,
    /// Per mesh handle index: its bounding sphere this frame (`Some(None)`: no such mesh).
    pub(super) spheres: Vec<Option<Option<BoundingSphere>>>,
    /// Per group, as the frame began: what an entity's cached group is checked against.
    pub(super) infos: Vec<GroupInfo>,
    /// The groups of each chunk of a frame, local to the chunk (kept for their allocations).
    pub(super) chunks: Vec<ChunkGroups>,
    /// What the entities' [`DrawGroupCache`](crate::render::DrawGroupCache)s name groups of;
    /// 0 before the first frame.
    pub(super) epoch: u32,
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
        let live = g.entries.iter().filter(|e| e.count > 0).count();
        if g.entries.len() > 64 && g.entries.len() > 2 * live {
            self.epoch = next_epoch();
            g.entries.retain(|e| e.count > 0);
            g.index.clear();
            for (i, e) in g.entries.iter().enumerate() {
                g.index.insert(e.key, i);
            }
        }
        for e in &mut g.entries {
            e.count = 0;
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
    pub(super) fn layout_groups(&mut self) {
        self.batches.clear();
        let mut next = 0u32;
        for layer in [RenderLayer::World, RenderLayer::Cockpit] {
            for e in &mut self.groups.entries {
                if e.key.layer != layer || e.count == 0 {
                    continue;
                }
                e.cursor = next;
                self.batches.push(Batch {
                    key: e.key,
                    material: e.material,
                    instances: next..next + e.count,
                });
                next += e.count;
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
                if let Some(dst) = instances.get_mut(e.cursor as usize) {
                    *dst = InstanceData::from_global(global);
                }
                e.cursor += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::frame::FrameStats;
    use crate::frame::Visibility;
    use crate::render::components::CockpitLayer;
    use crate::render::extract::testing::{mesh_handles, run};
    use glam::{Mat4, Vec3};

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
