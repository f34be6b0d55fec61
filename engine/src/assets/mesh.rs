//! CPU-side mesh data in engine space, ready to be uploaded by the renderer.

use std::ops::Range;

/// One vertex, laid out exactly as the seed's T3d vertex and as the `.t3d` file stores it.
///
/// Engine space: left-handed, +Y up, +Z forward. Texture coordinates have their origin at the
/// top-left of the image (the OBJ's `v` is flipped on import). `normal` and `tangent` are unit
/// length and finite. No padding: 11 `f32`s.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub texcoord: [f32; 2],
    pub normal: [f32; 3],
    pub tangent: [f32; 3],
}

const _: () = assert!(size_of::<Vertex>() == 44);

impl Vertex {
    /// Bytes per vertex.
    pub const STRIDE: usize = size_of::<Vertex>();

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.position
            .iter()
            .chain(&self.texcoord)
            .chain(&self.normal)
            .chain(&self.tangent)
            .all(|c| c.is_finite())
    }
}

/// An axis-aligned bounding box in engine space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Aabb {
    /// The bounds of the given positions; `None` when there are none.
    pub fn from_positions<'a>(positions: impl IntoIterator<Item = &'a [f32; 3]>) -> Option<Self> {
        let mut it = positions.into_iter();
        let first = *it.next()?;
        let mut b = Aabb {
            min: first,
            max: first,
        };
        for p in it {
            for (i, c) in p.iter().enumerate() {
                b.min[i] = b.min[i].min(*c);
                b.max[i] = b.max[i].max(*c);
            }
        }
        Some(b)
    }
}

/// A range of the index buffer drawn with one material.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Submesh {
    /// Index into [`MeshData::material_names`] (and into `Model::materials`).
    pub material: usize,
    /// Range of [`MeshData::indices`]; its length is a non-zero multiple of 3.
    pub index_range: Range<u32>,
}

/// A triangle mesh: vertices, `u32` indices (three per triangle, clockwise front faces as seen
/// in the left-handed engine space), bounds and one submesh per material.
///
/// Invariants (upheld by the importer and checked by the `.t3d` reader): at least one triangle,
/// every index below `vertices.len()`, every float finite, submeshes cover disjoint ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub bounds: Aabb,
    pub submeshes: Vec<Submesh>,
    /// The material name of each material slot as written in the OBJ (`""` is the default
    /// material).
    pub material_names: Vec<String>,
}

impl MeshData {
    /// A mesh with bounds and no vertices: what culling and batching read, for benchmarks and
    /// tests of them (a renderer draws nothing for it).
    pub fn bounds_only(bounds: Aabb) -> Self {
        Self {
            vertices: Vec::new(),
            indices: Vec::new(),
            bounds,
            submeshes: Vec::new(),
            material_names: Vec::new(),
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The vertex buffer as bytes.
    pub fn vertex_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.vertices)
    }

    /// The index buffer as bytes.
    pub fn index_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.indices)
    }

    /// Drops the vertices and indices (their memory too), keeping bounds, submesh ranges and
    /// material names: what culling, batching and scene code need once the mesh is on the GPU.
    /// The renderer calls this after uploading a mesh read from a file (one the file can give
    /// back) unless it is listed in `render::RetainCpuData`. Replacing the asset (`Assets::replace`) brings data back.
    pub fn release_cpu_data(&mut self) {
        self.vertices = Vec::new();
        self.indices = Vec::new();
    }

    /// Whether the vertices and indices were released (a valid mesh always has some).
    pub fn is_released(&self) -> bool {
        self.vertices.is_empty() && self.indices.is_empty()
    }

    /// Checks the invariants; returns what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if self.indices.is_empty() || self.vertices.is_empty() {
            return Err("no triangles".to_owned());
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(format!(
                "index count {} is not a multiple of 3",
                self.indices.len()
            ));
        }
        let n = self.vertices.len();
        if let Some((i, &idx)) = self
            .indices
            .iter()
            .enumerate()
            .find(|(_, i)| **i as usize >= n)
        {
            return Err(format!("index {i} is {idx} but there are {n} vertices"));
        }
        if let Some(i) = self.vertices.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite component"));
        }
        let b = &self.bounds;
        if !b.min.iter().chain(&b.max).all(|c| c.is_finite()) {
            return Err("non-finite bounds".to_owned());
        }
        for (i, s) in self.submeshes.iter().enumerate() {
            let r = &s.index_range;
            if r.start > r.end
                || r.end as usize > self.indices.len()
                || r.start % 3 != 0
                || r.end % 3 != 0
            {
                return Err(format!("submesh {i} has a bad index range {r:?}"));
            }
            if s.material >= self.material_names.len() {
                return Err(format!(
                    "submesh {i} uses material slot {} of {}",
                    s.material,
                    self.material_names.len()
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn bounds_cover_all_positions() {
        let b = Aabb::from_positions(&[[1.0, -2.0, 3.0], [-1.0, 5.0, 0.0]]).unwrap();
        assert_eq!(b.min, [-1.0, -2.0, 0.0]);
        assert_eq!(b.max, [1.0, 5.0, 3.0]);
        assert!(
            Aabb::from_positions(&[]).is_none(),
            "no positions, no bounds"
        );
    }

    #[test]
    fn validate_rejects_out_of_range_index() {
        let m = MeshData {
            vertices: vec![Vertex::default(); 3],
            indices: vec![0, 1, 3],
            bounds: Aabb {
                min: [0.0; 3],
                max: [0.0; 3],
            },
            submeshes: vec![],
            material_names: vec![],
        };
        assert!(m.validate().unwrap_err().contains("index 2"));
    }
}
