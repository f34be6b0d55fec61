//! The renderer's instance buffer as an [`InstanceSink`]: extraction computes each frame's
//! instances straight into the staging memory of the buffer's write, so the frame's instances
//! are not first packed into [`RenderBatches::instances`](super::RenderBatches) and then
//! copied.
use super::batch::{INSTANCE_BYTES, InstanceData, InstanceSink, InstanceStaging};
use super::grow_buffer::GrowBuffer;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, Weak};

/// A renderer's instance buffer, shared with the sink it gives extraction.
pub(crate) type SharedInstances = Arc<Mutex<InstanceBuffer>>;

/// The instance buffer, and whether extraction wrote into it since the renderer last
/// prepared a frame.
#[derive(Debug)]
pub(crate) struct InstanceBuffer {
    pub(crate) grow: GrowBuffer<InstanceData>,
    /// A write is queued that no prepared frame has taken yet. Extraction does not queue
    /// another one then (it packs into `RenderBatches::instances`): frames that are extracted
    /// but never drawn, and so never submitted, cannot pile up staging memory.
    pub(crate) unprepared: bool,
}

/// A new renderer identity, never handed out twice.
pub(crate) fn next_renderer_id() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The instance buffer, locked (a panic while it was locked leaves nothing half-written that
/// matters: the next frame rewrites it).
pub(crate) fn lock(instances: &SharedInstances) -> MutexGuard<'_, InstanceBuffer> {
    instances.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The sink: the renderer's identity, its device and queue, and its instance buffer (weakly:
/// a renderer that is dropped stops taking instances).
#[derive(Debug)]
pub(crate) struct InstanceUpload {
    pub(crate) id: u64,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) instances: Weak<Mutex<InstanceBuffer>>,
}

impl InstanceSink for InstanceUpload {
    fn id(&self) -> u64 {
        self.id
    }

    fn is_alive(&self) -> bool {
        self.instances.strong_count() > 0
    }

    fn write(&self, count: usize, fill: &mut dyn FnMut(InstanceStaging<'_>)) -> bool {
        let Some(instances) = self.instances.upgrade() else {
            return false;
        };
        let mut instances = lock(&instances);
        if instances.unprepared {
            return false;
        }
        let Some(size) = wgpu::BufferSize::new((count * INSTANCE_BYTES) as u64) else {
            // Nothing to draw, nothing to write.
            fill(wgpu::WriteOnly::default());
            return true;
        };
        let Some(buffer) = instances.grow.reserve(&self.device, count as u64, u64::MAX) else {
            return false;
        };
        let Some(mut view) = self.queue.write_buffer_with(buffer, 0, size) else {
            return false;
        };
        // `count` whole places: the view is `count · INSTANCE_BYTES` long.
        let (places, _) = view.slice(..).into_chunks::<INSTANCE_BYTES>();
        fill(places);
        drop(view);
        instances.unprepared = true;
        true
    }
}
