//! [`GrowBuffer`]: a labelled GPU buffer of plain elements that is rewritten every frame and
//! only ever grows (to the next power of two), so a steady frame allocates nothing. The
//! renderer's instance buffer, the sprite pass's instances and the HUD's vertices use it.

/// A grow-only buffer of `T`s with a fixed label and usage.
#[derive(Debug)]
pub(crate) struct GrowBuffer<T> {
    label: &'static str,
    usage: wgpu::BufferUsages,
    min_capacity: u64,
    buffer: Option<wgpu::Buffer>,
    capacity: u64,
    _element: std::marker::PhantomData<T>,
}

impl<T: bytemuck::Pod> GrowBuffer<T> {
    /// An empty buffer (nothing is created until the first write) of `usage` (plus
    /// `COPY_DST`), never smaller than `min_capacity` elements once created.
    pub(crate) fn new(label: &'static str, usage: wgpu::BufferUsages, min_capacity: u64) -> Self {
        Self {
            label,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            min_capacity,
            buffer: None,
            capacity: 0,
            _element: std::marker::PhantomData,
        }
    }

    /// Writes `data` at the start of the buffer, first replacing it with one of the next power
    /// of two elements (at least `min_capacity`, at most `max_elements`) when it is too small.
    /// `data` must fit in `max_elements`. Returns the buffer, `None` when `data` is empty.
    pub(crate) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &[T],
        max_elements: u64,
    ) -> Option<&wgpu::Buffer> {
        let buffer = self.reserve(device, data.len() as u64, max_elements)?;
        write_bytes(queue, buffer, bytemuck::cast_slice(data));
        Some(buffer)
    }

    /// The buffer, first replaced with one of the next power of two elements (at least
    /// `min_capacity`, at most `max_elements`) when it holds fewer than `count`. `None` when
    /// `count` is 0.
    pub(crate) fn reserve(
        &mut self,
        device: &wgpu::Device,
        count: u64,
        max_elements: u64,
    ) -> Option<&wgpu::Buffer> {
        if count == 0 {
            return None;
        }
        if count > self.capacity {
            let capacity = count
                .next_power_of_two()
                .max(self.min_capacity)
                .min(max_elements.max(count));
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: capacity * size_of::<T>() as u64,
                usage: self.usage,
                mapped_at_creation: false,
            }));
            self.capacity = capacity;
        }
        self.buffer.as_ref()
    }

    /// The buffer, once a write has created it.
    pub(crate) fn buffer(&self) -> Option<&wgpu::Buffer> {
        self.buffer.as_ref()
    }

    /// Elements the buffer holds (0 before the first write).
    pub(crate) fn capacity(&self) -> u64 {
        self.capacity
    }
}

/// Writes of this many bytes and more are copied into their staging memory by every thread of
/// the [`ComputeTaskPool`](bevy_tasks::ComputeTaskPool), the calling one included.
const PARALLEL_COPY_MIN_BYTES: usize = 1 << 20;

/// Bytes per piece of a parallel copy.
const PARALLEL_COPY_PIECE_BYTES: usize = 256 << 10;

/// `queue.write_buffer(buffer, 0, bytes)`; a large write goes through `write_buffer_with`,
/// its staging memory filled in pieces shared over the compute pool's threads (the copy is
/// bound by first touches of fresh staging pages, which threads take in parallel).
fn write_bytes(queue: &wgpu::Queue, buffer: &wgpu::Buffer, bytes: &[u8]) {
    let pool = bevy_tasks::ComputeTaskPool::get_or_init(bevy_tasks::TaskPool::default);
    let size = wgpu::BufferSize::new(bytes.len() as u64);
    let view = match size {
        Some(size) if bytes.len() >= PARALLEL_COPY_MIN_BYTES && pool.thread_num() > 1 => {
            queue.write_buffer_with(buffer, 0, size)
        }
        _ => None,
    };
    let Some(mut view) = view else {
        queue.write_buffer(buffer, 0, bytes);
        return;
    };
    // Whole pieces as arrays (a `WriteOnly` of an array can go to another thread, one of a
    // slice cannot), the remainder on this thread.
    let (whole, mut remainder) = view.slice(..).into_chunks::<PARALLEL_COPY_PIECE_BYTES>();
    let sources = bytes.chunks_exact(PARALLEL_COPY_PIECE_BYTES);
    let tail = sources.remainder();
    let pieces: Vec<_> = whole.into_iter().zip(sources).collect();
    super::extract::share_out(
        pool,
        pieces,
        |(dst, src): (wgpu::WriteOnly<'_, [u8; PARALLEL_COPY_PIECE_BYTES]>, &[u8])| {
            let mut dst: wgpu::WriteOnly<'_, [u8]> = dst.into();
            dst.copy_from_slice(src);
        },
    );
    remainder.copy_from_slice(tail);
}

/// The first `len` bytes of `buffer` (which has `COPY_SRC`), copied back to the CPU through a
/// readback buffer; blocks until the GPU is done with every submitted frame.
pub(crate) fn read_back(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buffer: &wgpu::Buffer,
    len: u64,
) -> Result<Vec<u8>, super::RenderError> {
    if len == 0 {
        return Ok(Vec::new());
    }
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("buffer readback"),
        size: len,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("buffer readback copy"),
    });
    encoder.copy_buffer_to_buffer(buffer, 0, &readback, 0, len);
    queue.submit([encoder.finish()]);
    let (sender, receiver) = std::sync::mpsc::channel();
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, move |result| {
            let _ = sender.send(result);
        });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|_| super::RenderError::DeviceLost)?;
    if !matches!(receiver.recv(), Ok(Ok(()))) {
        return Err(super::RenderError::DeviceLost);
    }
    let bytes = readback
        .slice(..)
        .get_mapped_range()
        .map_err(|_| super::RenderError::DeviceLost)?
        .to_vec();
    readback.unmap();
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::render::context::test_gpu;

    #[test]
    fn large_writes_copied_by_several_threads_arrive_whole() {
        let Some(ctx) = test_gpu("large_writes_copied_by_several_threads_arrive_whole") else {
            return;
        };
        // Two threads, so the write takes the shared path whatever the machine.
        bevy_tasks::ComputeTaskPool::get_or_init(|| {
            bevy_tasks::TaskPoolBuilder::new().num_threads(2).build()
        });
        let mut grow = GrowBuffer::<u32>::new("grow buffer test", wgpu::BufferUsages::COPY_SRC, 1);
        // Small (one plain write), then large: several whole pieces and a remainder.
        const { assert!(5 * PARALLEL_COPY_PIECE_BYTES + 4 * 1234 >= PARALLEL_COPY_MIN_BYTES) };
        for len in [1000usize, (5 * PARALLEL_COPY_PIECE_BYTES + 4 * 1234) / 4] {
            let data: Vec<u32> = (0..len as u32)
                .map(|i| i.wrapping_mul(2_654_435_761))
                .collect();
            let buffer = grow
                .write(&ctx.device, &ctx.queue, &data, u64::MAX)
                .unwrap()
                .clone();
            let back = read_back(&ctx.device, &ctx.queue, &buffer, (len * 4) as u64).unwrap();
            let back: &[u32] = bytemuck::cast_slice(&back);
            let first_wrong = back.iter().zip(&data).position(|(a, b)| a != b);
            assert_eq!(
                first_wrong, None,
                "{len} elements: the first element that differs"
            );
        }
    }
}
