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
        let count = data.len() as u64;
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
        let buffer = self.buffer.as_ref()?;
        queue.write_buffer(buffer, 0, bytemuck::cast_slice(data));
        Some(buffer)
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
