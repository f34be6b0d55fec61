//! The renderer's instance buffer as an [`InstanceSink`]: extraction computes each frame's
//! instances straight into the staging memory of the buffer's write, so the frame's instances
//! are not first packed into [`RenderBatches::instances`](super::RenderBatches) and then
//! copied. Where the GPU reads host memory ([`GpuContext::shares_host_memory`]), they go
//! instead straight into a mapped instance buffer the frame draws from ([`MappedRing`]): no
//! staging memory and no copy at the submit.
//!
//! [`GpuContext::shares_host_memory`]: super::GpuContext::shares_host_memory
use super::batch::{INSTANCE_BYTES, InstanceData, InstanceSink, InstanceStaging};
use super::grow_buffer::GrowBuffer;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    /// Mapped instance buffers, where the GPU reads host memory; `None`: staging writes only.
    pub(crate) mapped: Option<MappedRing>,
}

impl InstanceBuffer {
    /// The buffer the prepared frame draws its instances from: the mapped buffer extraction
    /// wrote, else the one written through staging memory.
    pub(crate) fn drawn(&self) -> Option<&wgpu::Buffer> {
        self.mapped
            .as_ref()
            .and_then(MappedRing::current)
            .or_else(|| self.grow.buffer())
    }

    /// Whether the frame draws from a mapped buffer extraction wrote.
    pub(crate) fn in_place(&self) -> bool {
        self.mapped.as_ref().and_then(MappedRing::current).is_some()
    }

    /// Elements the largest instance buffer holds.
    pub(crate) fn capacity(&self) -> u64 {
        let mapped = self.mapped.as_ref().map_or(0, MappedRing::capacity);
        self.grow.capacity().max(mapped)
    }

    /// The frame's instances did not go into a mapped buffer (they were uploaded through
    /// staging memory): the frame draws from the staging-written buffer.
    pub(crate) fn staged(&mut self) {
        if let Some(ring) = &mut self.mapped {
            ring.release_current();
        }
    }
}

/// Instance buffers written in place while mapped and drawn from once unmapped, a few in
/// turn: each frame's instances go into one that is mapped, which is unmapped for the frame's
/// draws; once the renderer has prepared a later frame it asks for the buffer to be mapped
/// again, which happens when the GPU is done with it (wgpu reports it at a later submit or
/// poll). With none mapped in time and all `MAPPED_BUFFERS` made, a frame goes through
/// staging memory instead.
#[derive(Debug, Default)]
pub(crate) struct MappedRing {
    buffers: Vec<MappedBuffer>,
    /// The buffer of the frame being prepared and drawn.
    current: Option<usize>,
}

/// Mapped instance buffers made at most (one drawn, one on its way back, one spare).
const MAPPED_BUFFERS: usize = 3;

#[derive(Debug)]
struct MappedBuffer {
    buffer: wgpu::Buffer,
    /// Instances it holds.
    capacity: u64,
    /// Mapped: its memory can be written (set by its mapping's callback, or at creation).
    mapped: Arc<AtomicBool>,
    /// Drawn by an earlier frame and not yet asked to map again.
    used: bool,
}

impl MappedRing {
    fn current(&self) -> Option<&wgpu::Buffer> {
        self.current
            .and_then(|i| self.buffers.get(i))
            .map(|b| &b.buffer)
    }

    fn capacity(&self) -> u64 {
        self.buffers.iter().map(|b| b.capacity).max().unwrap_or(0)
    }

    /// The last frame's buffer is done with as far as this renderer is concerned: it will be
    /// mapped again at the next [`Self::map_used`].
    fn release_current(&mut self) {
        if let Some(b) = self.current.take().and_then(|i| self.buffers.get_mut(i)) {
            b.used = true;
        }
    }

    /// Asks every buffer that earlier frames drew from to be mapped again (call after their
    /// frames were submitted, or dropped, and before the current one is recorded: the
    /// current buffer is left alone).
    pub(crate) fn map_used(&mut self) {
        let current = self.current;
        for (i, b) in self.buffers.iter_mut().enumerate() {
            if !b.used || Some(i) == current {
                continue;
            }
            b.used = false;
            let mapped = b.mapped.clone();
            b.buffer
                .slice(..)
                .map_async(wgpu::MapMode::Write, move |result| {
                    // An error (the device lost, the buffer dropped) leaves it unmapped:
                    // frames go through staging memory then.
                    mapped.store(result.is_ok(), Ordering::Release);
                });
        }
    }

    /// Writes `count` instances (`count > 0`) with `fill` into a mapped buffer that holds
    /// them, made (mapped at creation) when none does and fewer than [`MAPPED_BUFFERS`]
    /// exist; unmaps it and makes it the frame's. `false` when none is available.
    fn write(
        &mut self,
        device: &wgpu::Device,
        count: u64,
        fill: &mut dyn FnMut(InstanceStaging<'_>),
    ) -> bool {
        self.release_current();
        let ready = |b: &MappedBuffer| b.mapped.load(Ordering::Acquire);
        let index = match self
            .buffers
            .iter()
            .position(|b| ready(b) && b.capacity >= count)
        {
            Some(i) => i,
            None => {
                // A mapped buffer too small for this frame makes way for a larger one.
                let Some(i) = self
                    .buffers
                    .iter()
                    .position(ready)
                    .or((self.buffers.len() < MAPPED_BUFFERS).then_some(self.buffers.len()))
                else {
                    return false;
                };
                let capacity = count.next_power_of_two().max(64);
                let made = MappedBuffer {
                    buffer: device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("instance buffer (mapped)"),
                        size: capacity * INSTANCE_BYTES as u64,
                        // COPY_SRC: `read_back_instances`.
                        usage: wgpu::BufferUsages::VERTEX
                            | wgpu::BufferUsages::MAP_WRITE
                            | wgpu::BufferUsages::COPY_SRC,
                        mapped_at_creation: true,
                    }),
                    capacity,
                    mapped: Arc::new(AtomicBool::new(true)),
                    used: false,
                };
                if i < self.buffers.len() {
                    self.buffers[i] = made;
                } else {
                    self.buffers.push(made);
                }
                i
            }
        };
        let Some(b) = self.buffers.get_mut(index) else {
            return false;
        };
        let bytes = count * INSTANCE_BYTES as u64;
        let Ok(mut view) = b.buffer.slice(..bytes).get_mapped_range_mut() else {
            return false;
        };
        // `count` whole places: the view is `count · INSTANCE_BYTES` long.
        let (places, _) = view.slice(..).into_chunks::<INSTANCE_BYTES>();
        fill(places);
        drop(view);
        b.buffer.unmap();
        b.mapped.store(false, Ordering::Release);
        self.current = Some(index);
        true
    }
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
            instances.staged();
            fill(wgpu::WriteOnly::default());
            return true;
        };
        if let Some(ring) = &mut instances.mapped
            && ring.write(&self.device, count as u64, fill)
        {
            instances.unprepared = true;
            return true;
        }
        instances.staged();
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
