//! The batching-and-upload scene: 100,000 cubes over 10 (mesh, material) pairs, all in view,
//! whose world transforms change every frame. Shared by the `batching` benchmark and the test
//! that checks the benchmark measures what it claims.
//!
//! One [`BatchingScene::frame`] is the path a frame's instances take through the engine:
//! the `Render` schedule (extraction, frustum culling, batching, and — from the renderer's
//! second frame on — the instances computed straight into its mapped instance buffer where the
//! GPU reads host memory, else into the staging memory of its instance-buffer write; see
//! [`BatchingScene::new_staged`]), then [`Renderer::prepare`] (the frame's other uploads), then
//! an empty `submit` and a wait for the queue. The submit is what makes the queued writes happen (and
//! frees their staging memory); a drawn frame gets it from the submit of its command buffer.
//! [`BatchingScene::floor`] is the least an upload of the same bytes can cost: one
//! `write_buffer` of an already packed `Vec`, with the same submit and wait.
use crate::{app, cube};
use bevy_ecs::query::{QueryState, With};
use bevy_ecs::world::World;
use engine::app::{App, Render};
use engine::assets::{Assets, MeshData};
use engine::camera::{Camera, CameraView};
use engine::render::{
    FrameStats, GpuContext, InstanceData, Material, Mesh, PreparedFrame, RenderBatches,
    RenderError, Renderer, RendererConfig,
};
use engine::transform::{GlobalTransform, Transform};
use glam::{Affine3A, Quat, Vec3, Vec3A};

/// Instances in the scene.
pub const INSTANCES: usize = 100_000;
/// Distinct meshes (each a separate cube asset).
pub const MESHES: usize = 5;
/// Distinct materials.
pub const MATERIALS: usize = 2;

/// The scene, its renderer and the floor's buffer.
pub struct BatchingScene {
    app: App,
    renderer: Renderer,
    /// The transforms of frame 0, in spawn order; frame `n` moves each along +X by a few
    /// centimetres so every instance changes every frame and stays in view.
    base: Vec<Affine3A>,
    globals: QueryState<&'static mut GlobalTransform, With<Mesh>>,
    frame: u32,
    floor_bytes: Vec<u8>,
    floor_buffer: wgpu::Buffer,
    /// The transforms of frame 0 already sorted by batch, for [`Self::floor_with_packing`].
    sorted: Vec<GlobalTransform>,
    packed: Vec<InstanceData>,
}

impl std::fmt::Debug for BatchingScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchingScene")
            .field("frame", &self.frame)
            .field("instances", &self.base.len())
            .finish_non_exhaustive()
    }
}

/// A varied transform (scale, rotation, position on a 100 × 100 × 10 grid) for instance `i`.
fn transform(i: usize) -> Affine3A {
    let f = i as f32;
    Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.5 + (i % 7) as f32 * 0.1),
        Quat::from_rotation_y(f * 0.01) * Quat::from_rotation_x(f * 0.003),
        Vec3::new(
            (i % 100) as f32,
            (i / 100 % 100) as f32,
            (i / 10_000) as f32,
        ),
    )
}

impl BatchingScene {
    /// Builds the scene and runs one frame, so the renderer has uploaded the meshes and grown
    /// its instance buffer, and the floor has its packed bytes (the engine's own instances of
    /// that frame) and a buffer of the same size.
    pub fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        Self::with_renderer(ctx, false)
    }

    /// [`Self::new`] with a renderer that uploads the instances through staging memory even
    /// where the GPU reads host memory (`RendererConfig::staged_instances`): the path a
    /// discrete GPU takes.
    pub fn new_staged(ctx: &GpuContext) -> Result<Self, RenderError> {
        Self::with_renderer(ctx, true)
    }

    fn with_renderer(ctx: &GpuContext, staged_instances: bool) -> Result<Self, RenderError> {
        let renderer = Renderer::new(
            ctx,
            RendererConfig {
                no_hot_reload: true,
                staged_instances,
                ..Default::default()
            },
        )?;
        let mut app = app();
        let world = app.world_mut();
        let meshes: Vec<_> = (0..MESHES)
            .map(|_| world.resource_mut::<Assets<MeshData>>().add(cube()))
            .collect();
        let materials: Vec<_> = (0..MATERIALS)
            .map(|m| Material {
                c_d: 0.5 + m as f32 * 0.1,
                ..Material::default()
            })
            .collect();
        let base: Vec<_> = (0..INSTANCES).map(transform).collect();
        let pairs = MESHES * MATERIALS;
        let sorted = (0..pairs)
            .flat_map(|pair| base.iter().skip(pair).step_by(pairs))
            .map(|&affine| GlobalTransform::from_affine(affine))
            .collect();
        // Interleaved in the table: the worst order for a "same key as the last one" cache.
        world.spawn_batch(base.iter().enumerate().map(|(i, &affine)| {
            let pair = i % (MESHES * MATERIALS);
            (
                Mesh::new(meshes[pair % MESHES]),
                materials[pair / MESHES],
                GlobalTransform::from_affine(affine),
            )
        }));
        // A camera that sees the whole grid, so every instance pays the frustum test and is
        // kept. Its view is set here: the frame runs `Render` only, not `PostUpdate`.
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
        let globals = world.query_filtered::<&mut GlobalTransform, With<Mesh>>();
        let floor_buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("batching floor buffer"),
            size: (INSTANCES * size_of::<InstanceData>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut scene = Self {
            app,
            renderer,
            base,
            globals,
            frame: 0,
            floor_bytes: Vec::new(),
            floor_buffer,
            sorted,
            packed: Vec::with_capacity(INSTANCES),
        };
        scene.frame()?;
        scene.floor_bytes =
            bytemuck::cast_slice(&scene.world().resource::<RenderBatches>().instances).to_vec();
        Ok(scene)
    }

    /// The scene's world.
    pub fn world(&self) -> &World {
        self.app.world()
    }

    /// The renderer.
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The bytes the floor uploads (the packed instances of the first frame).
    pub fn floor_bytes(&self) -> &[u8] {
        &self.floor_bytes
    }

    /// Moves every instance for the next frame (not part of what is timed: in a game the
    /// simulation and transform propagation do this).
    pub fn advance(&mut self) {
        self.frame = self.frame.wrapping_add(1);
        let offset = Vec3A::new((self.frame % 16) as f32 * 0.01, 0.0, 0.0);
        let world = self.app.world_mut();
        for (mut global, base) in self.globals.iter_mut(world).zip(&self.base) {
            *global = GlobalTransform::from_affine(Affine3A {
                matrix3: base.matrix3,
                translation: base.translation + offset,
            });
        }
    }

    /// The engine's path: `Render` (extract, cull, batch, instances into the renderer's
    /// staging memory), the renderer's prepare (the other uploads), submit and wait.
    pub fn frame(&mut self) -> Result<PreparedFrame, RenderError> {
        let world = self.app.world_mut();
        world.run_schedule(Render);
        let prepared = self.renderer.prepare(world)?;
        let ctx = self.renderer.context();
        ctx.queue.submit(std::iter::empty());
        // Waiting without a timeout fails only when the device is gone.
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|_| RenderError::DeviceLost)?;
        Ok(prepared)
    }

    /// The floor: one `write_buffer` of the packed bytes, submit and wait. One byte changes
    /// each call so the bytes are not the same every frame.
    pub fn floor(&mut self) -> Result<(), RenderError> {
        if let Some(first) = self.floor_bytes.first_mut() {
            *first = first.wrapping_add(1);
        }
        let ctx = self.renderer.context();
        ctx.queue
            .write_buffer(&self.floor_buffer, 0, &self.floor_bytes);
        ctx.queue.submit(std::iter::empty());
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|_| RenderError::DeviceLost)?;
        Ok(())
    }

    /// A second floor, the least any renderer does per frame: compute every instance's data
    /// (world and normal matrix) in a plain loop over transforms already sorted by batch, then
    /// the same upload as [`Self::floor`].
    pub fn floor_with_packing(&mut self) -> Result<(), RenderError> {
        self.packed.clear();
        self.packed
            .extend(self.sorted.iter().map(InstanceData::from_global));
        let ctx = self.renderer.context();
        ctx.queue
            .write_buffer(&self.floor_buffer, 0, bytemuck::cast_slice(&self.packed));
        ctx.queue.submit(std::iter::empty());
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|_| RenderError::DeviceLost)?;
        Ok(())
    }

    /// This frame's instances extracted again and packed into [`RenderBatches::instances`]
    /// (the renderer's GPU buffer left as it is): what the renderer's buffer must hold.
    pub fn packed_again(&mut self) -> Vec<InstanceData> {
        crate::packed_instances(self.app.world_mut())
    }

    /// The stats of the last frame.
    pub fn stats(&self) -> FrameStats {
        *self.world().resource::<FrameStats>()
    }
}
