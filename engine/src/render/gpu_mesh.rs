//! Meshes on the GPU.
use crate::assets::{MeshData, Vertex};
use std::ops::Range;
use wgpu::util::DeviceExt;

/// The vertex buffer layout of [`Vertex`] (44 bytes: position, texcoord, normal, tangent).
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x2, 2 => Float32x3, 3 => Float32x3];

/// [`VERTEX_ATTRIBUTES`] as a buffer layout.
pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: Vertex::STRIDE as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// A [`MeshData`] uploaded: vertex and index buffers and the submeshes' index ranges.
#[derive(Debug)]
pub struct GpuMesh {
    /// Vertices.
    pub vertex_buffer: wgpu::Buffer,
    /// `u32` indices.
    pub index_buffer: wgpu::Buffer,
    /// All indices.
    pub indices: Range<u32>,
    /// Each submesh's index range, clamped to the index count.
    pub submeshes: Vec<Range<u32>>,
    /// Bytes of both buffers.
    pub bytes: u64,
}

impl GpuMesh {
    /// Uploads a mesh. `None` for a mesh without vertices or triangles: an empty buffer must
    /// never be bound, so such a mesh is simply not drawn.
    pub fn upload(device: &wgpu::Device, mesh: &MeshData, label: &str) -> Option<Self> {
        if mesh.vertices.is_empty() || mesh.indices.len() < 3 {
            return None;
        }
        let buffer = |what: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("{label} {what}")),
                contents,
                // COPY_DST: a reload of the same size is written in place (`update`).
                usage: usage | wgpu::BufferUsages::COPY_DST,
            })
        };
        let vertex_buffer = buffer("vertices", mesh.vertex_bytes(), wgpu::BufferUsages::VERTEX);
        let index_buffer = buffer("indices", mesh.index_bytes(), wgpu::BufferUsages::INDEX);
        Some(Self::with_buffers(mesh, vertex_buffer, index_buffer))
    }

    /// Uploads `mesh` like [`Self::upload`], into `old`'s buffers when their sizes are the
    /// mesh's (a reload of the same shape), else into new ones.
    pub fn update(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        old: Option<Self>,
        mesh: &MeshData,
        label: &str,
    ) -> Option<Self> {
        let same_size = |old: &Self| {
            old.vertex_buffer.size() == mesh.vertex_bytes().len() as u64
                && old.index_buffer.size() == mesh.index_bytes().len() as u64
        };
        match old.filter(same_size) {
            Some(old) if mesh.indices.len() >= 3 => {
                queue.write_buffer(&old.vertex_buffer, 0, mesh.vertex_bytes());
                queue.write_buffer(&old.index_buffer, 0, mesh.index_bytes());
                Some(Self::with_buffers(
                    mesh,
                    old.vertex_buffer,
                    old.index_buffer,
                ))
            }
            _ => Self::upload(device, mesh, label),
        }
    }

    fn with_buffers(
        mesh: &MeshData,
        vertex_buffer: wgpu::Buffer,
        index_buffer: wgpu::Buffer,
    ) -> Self {
        let count = (mesh.indices.len() - mesh.indices.len() % 3) as u32;
        let submeshes = mesh
            .submeshes
            .iter()
            .map(|s| s.index_range.start.min(count)..s.index_range.end.min(count))
            .collect();
        Self {
            vertex_buffer,
            index_buffer,
            indices: 0..count,
            submeshes,
            bytes: (mesh.vertex_bytes().len() + mesh.index_bytes().len()) as u64,
        }
    }

    /// The index range of a submesh (`None`: everything). An unknown submesh draws nothing.
    pub fn range(&self, submesh: Option<u32>) -> Range<u32> {
        match submesh {
            None => self.indices.clone(),
            Some(i) => self.submeshes.get(i as usize).cloned().unwrap_or(0..0),
        }
    }
}

impl super::residency::GpuBytes for GpuMesh {
    fn gpu_bytes(&self) -> u64 {
        self.bytes
    }
}
