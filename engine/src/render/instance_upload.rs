//! The renderer's instance buffer as an [`InstanceSink`]: extraction computes each frame's
//! instances straight into the staging memory of the buffer's write, so the frame's instances
//! are not first packed into [`RenderBatches::instances`](super::RenderBatches) and then
//! copied. Where the GPU reads host memory ([`GpuContext::shares_host_memory`]), they go
//! instead straight into a mapped instance buffer the frame draws from ([`MappedRing`]): no
//! staging memory and no copy at the submit.
//!
//! [`GpuContext::shares_host_memory`]: super::GpuContext::shares_host_memory
use super::extract::{INSTANCE_BYTES, InstanceData, InstanceSink, InstanceStaging};
use super::grow_buffer::GrowBuffer;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, Weak};

/// A renderer's instance buffer, shared with the sink it gives extraction.
pub(crate) type SharedInstances = Arc<Mutex<InstanceBuffer>>;

/// The instance buffers (through staging memory, and the mapped ones where the GPU reads host
/// memory), and whether extraction wrote into one since the renderer last prepared a frame.
#[derive(Debug)]
pub(crate) struct InstanceBuffer {
    pub(crate) grow: GrowBuffer<InstanceData>,
    /// A write (queued through staging memory, or made into a mapped buffer) that no prepared
    /// frame has taken yet. Extraction does not make another one then (it packs into
    /// `RenderBatches::instances`): frames that are extracted but never drawn, and so never
    /// submitted, cannot pile up staging memory or hold on to the mapped buffers.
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

    /// The frame's instances did not go into a mapped buffer: the frame draws from the
    /// staging-written buffer, and the mapped one of the last frame is released.
    fn release_mapped(&mut self) {
        if let Some(ring) = &mut self.mapped {
            ring.release_current();
        }
    }

    /// Uploads a frame's instances packed on the CPU through staging memory; the frame draws
    /// from the staging-written buffer.
    pub(crate) fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        instances: &[InstanceData],
    ) {
        self.release_mapped();
        self.grow.write(device, queue, instances, u64::MAX);
    }
}

/// Instance buffers written in place while mapped and drawn from once unmapped, a few in
/// turn: each frame's instances go into one that is mapped, which is unmapped for the frame's
/// draws; once the renderer has prepared a later frame it asks for the buffer to be mapped
/// again, which happens when the GPU is done with it (wgpu reports it at a later submit or
/// poll). So a prepared frame's commands must be submitted before the renderer prepares the
/// next one (as its frame loops do). With none mapped in time and all `MAPPED_BUFFERS` made,
/// a frame goes through staging memory instead. They only grow (to the next power of two),
/// as the staging-written buffer does; up to `MAPPED_BUFFERS` of the largest size are kept.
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
    /// [`MAPPED`], [`UNMAPPED`] or [`FAILED`]; set by its mapping's callback, at creation and
    /// when it is written.
    state: Arc<AtomicU8>,
    /// Drawn by an earlier frame and not yet asked to map again.
    used: bool,
}

/// [`MappedBuffer::state`]: mapped, its memory can be written.
const MAPPED: u8 = 0;
/// Unmapped: drawn from, or waiting for its mapping.
const UNMAPPED: u8 = 1;
/// Its mapping failed (the device lost, the buffer invalid): it is replaced when needed.
const FAILED: u8 = 2;

impl MappedBuffer {
    fn state(&self) -> u8 {
        self.state.load(Ordering::Acquire)
    }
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
            let state = b.state.clone();
            b.buffer
                .slice(..)
                .map_async(wgpu::MapMode::Write, move |result| {
                    // An error (the device lost, the buffer dropped): replaced when needed.
                    let to = if result.is_ok() { MAPPED } else { FAILED };
                    state.store(to, Ordering::Release);
                });
        }
    }

    /// Writes `count` instances (`count > 0`) with `fill` into a mapped buffer that holds
    /// them, made (mapped at creation) when none does, in place of a mapped or failed one that
    /// is too small or while fewer than [`MAPPED_BUFFERS`] exist; unmaps it and makes it the
    /// frame's. `false` when none is available (or `count` would not fit in one buffer):
    /// `fill` was not called.
    fn write(
        &mut self,
        device: &wgpu::Device,
        count: u64,
        fill: &mut dyn FnMut(InstanceStaging<'_>),
    ) -> bool {
        self.release_current();
        let most = device.limits().max_buffer_size / INSTANCE_BYTES as u64;
        if count > most {
            return false;
        }
        let index = match self
            .buffers
            .iter()
            .position(|b| b.state() == MAPPED && b.capacity >= count)
        {
            Some(i) => i,
            None => {
                let replaceable = |b: &MappedBuffer| b.state() != UNMAPPED;
                let Some(i) = self
                    .buffers
                    .iter()
                    .position(replaceable)
                    .or((self.buffers.len() < MAPPED_BUFFERS).then_some(self.buffers.len()))
                else {
                    return false;
                };
                let capacity = count.next_power_of_two().max(64).min(most);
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
                    state: Arc::new(AtomicU8::new(MAPPED)),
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
            // Not mapped after all (its creation failed, say): replaced when needed.
            b.state.store(FAILED, Ordering::Release);
            return false;
        };
        // `count` whole places: the view is `count · INSTANCE_BYTES` long.
        let (places, _) = view.slice(..).into_chunks::<INSTANCE_BYTES>();
        fill(places);
        drop(view);
        b.buffer.unmap();
        b.state.store(UNMAPPED, Ordering::Release);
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
            instances.release_mapped();
            fill(wgpu::WriteOnly::default());
            return true;
        };
        // (The ring's write releases its last frame's buffer, whether it takes this one or not.)
        if let Some(ring) = &mut instances.mapped
            && ring.write(&self.device, count as u64, fill)
        {
            instances.unprepared = true;
            return true;
        }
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::render::context::test_gpu;

    /// Writes `count` instances numbered from `first` into the ring; whether it took them.
    fn write(ring: &mut MappedRing, device: &wgpu::Device, count: u64, first: u32) -> bool {
        ring.write(device, count, &mut |places| {
            for (i, place) in places.into_iter().enumerate() {
                let mut data = [0u8; INSTANCE_BYTES];
                data[..4].copy_from_slice(&(first + i as u32).to_le_bytes());
                place.write(data);
            }
        })
    }

    /// The first word of each of the current buffer's first `count` instances.
    fn current_words(ring: &MappedRing, ctx: &crate::render::GpuContext, count: u64) -> Vec<u32> {
        let buffer = ring.current().unwrap();
        let bytes = super::super::grow_buffer::read_back(
            &ctx.device,
            &ctx.queue,
            buffer,
            count * INSTANCE_BYTES as u64,
        )
        .unwrap();
        bytes
            .chunks(INSTANCE_BYTES)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }

    #[test]
    fn the_ring_takes_turns_and_declines_while_no_buffer_is_mapped() {
        let Some(ctx) = test_gpu("the_ring_takes_turns_and_declines_while_no_buffer_is_mapped")
        else {
            return;
        };
        if !ctx.shares_host_memory() {
            println!("SKIP the_ring_takes_turns: the adapter's GPU does not read host memory");
            return;
        }
        let device = &ctx.device;
        let mut ring = MappedRing::default();
        // Three frames, none of their buffers asked back: three buffers, then none free.
        for frame in 0..3 {
            assert!(write(&mut ring, device, 100, frame * 1000), "frame {frame}");
            assert_eq!(
                ring.current,
                Some(frame as usize),
                "a new buffer each frame"
            );
        }
        assert!(
            !write(&mut ring, device, 100, 3000),
            "no mapped buffer and three made: declined (the frame goes through staging)"
        );
        assert_eq!(
            ring.current, None,
            "the declined frame draws from no mapped buffer"
        );
        assert_eq!(ring.buffers.len(), MAPPED_BUFFERS);
        // The earlier frames' buffers asked back; once the device is polled they are mapped.
        ring.map_used();
        device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        assert!(
            ring.buffers.iter().all(|b| b.state() == MAPPED),
            "every buffer came back"
        );
        assert!(write(&mut ring, device, 100, 4000));
        assert_eq!(
            current_words(&ring, &ctx, 100),
            (4000..4100).collect::<Vec<_>>(),
            "written in place, as filled"
        );
        // More than they hold: a mapped one too small makes way for a larger one.
        ring.release_current();
        ring.map_used();
        device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        assert!(write(&mut ring, device, 5000, 0));
        assert_eq!(ring.buffers.len(), MAPPED_BUFFERS, "replaced, not added");
        assert_eq!(ring.capacity(), 8192);
        assert_eq!(
            current_words(&ring, &ctx, 5000),
            (0..5000).collect::<Vec<_>>()
        );
        // A frame too large for any buffer the device allows is declined before anything.
        let most = device.limits().max_buffer_size / INSTANCE_BYTES as u64;
        let mut called = false;
        assert!(!ring.write(device, most + 1, &mut |_| called = true));
        assert!(!called, "nothing filled");
    }
}
