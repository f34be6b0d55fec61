//! Built-in meshes made in code: a box, a UV sphere and a square, with normals, tangents and
//! texture coordinates, clockwise front faces as the engine expects. For projectiles,
//! explosion flashes, markers and tests, where a model file would be overkill.
use super::mesh::{Aabb, MeshData, Submesh, Vertex};
use glam::Vec3;

impl MeshData {
    /// One submesh over `indices`, bounds from the vertices: the shape of every built-in mesh.
    /// `vertices` must not be empty and `indices` must index them, three per triangle.
    pub fn from_triangles(vertices: Vec<Vertex>, indices: Vec<u32>) -> MeshData {
        let bounds = Aabb::from_positions(vertices.iter().map(|v| &v.position)).unwrap_or(Aabb {
            min: [0.0; 3],
            max: [0.0; 3],
        });
        let n = indices.len() as u32;
        MeshData {
            vertices,
            indices,
            bounds,
            submeshes: vec![Submesh {
                material: 0,
                index_range: 0..n,
            }],
            material_names: vec![String::new()],
        }
    }

    /// A box of the given half extents, centred on the origin: 24 vertices (flat faces).
    /// `MeshData::cuboid(Vec3::splat(0.5))` is the unit cube.
    pub fn cuboid(half: Vec3) -> MeshData {
        let mut vertices = Vec::with_capacity(24);
        let mut indices = Vec::with_capacity(36);
        for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            let u = if n.y.abs() > 0.5 {
                Vec3::X
            } else {
                Vec3::Y.cross(n)
            };
            let v = n.cross(u);
            let base = vertices.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                vertices.push(Vertex {
                    position: (half * (n + a * u + b * v)).to_array(),
                    texcoord: [(a + 1.0) / 2.0, (1.0 - b) / 2.0],
                    normal: n.to_array(),
                    tangent: u.to_array(),
                });
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        Self::from_triangles(vertices, indices)
    }

    /// A UV sphere of `radius` with `rings` (at least 2) by `segments` (at least 3) quads, smooth
    /// normals, `u` around +Y and `v` from the top.
    pub fn uv_sphere(radius: f32, rings: u32, segments: u32) -> MeshData {
        let (rings, segments) = (rings.max(2), segments.max(3));
        let mut vertices = Vec::with_capacity(((rings + 1) * (segments + 1)) as usize);
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let phi = std::f32::consts::TAU * s as f32 / segments as f32;
                let n = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                vertices.push(Vertex {
                    position: (radius * n).to_array(),
                    texcoord: [s as f32 / segments as f32, r as f32 / rings as f32],
                    normal: n.to_array(),
                    tangent: Vec3::new(-phi.sin(), 0.0, phi.cos()).to_array(),
                });
            }
        }
        let mut indices = Vec::with_capacity((rings * segments * 6) as usize);
        let at = |r: u32, s: u32| r * (segments + 1) + s;
        for r in 0..rings {
            for s in 0..segments {
                for tri in [
                    [at(r, s), at(r + 1, s), at(r + 1, s + 1)],
                    [at(r, s), at(r + 1, s + 1), at(r, s + 1)],
                ] {
                    let p = tri.map(|i| Vec3::from(vertices[i as usize].position));
                    let n = (p[1] - p[0]).cross(p[2] - p[0]);
                    if n.length_squared() < 1e-12 * radius * radius * radius * radius {
                        continue; // degenerate at the poles
                    }
                    // The engine's front faces: (p1 - p0) × (p2 - p0) points outwards.
                    if n.dot(p[0] + p[1] + p[2]) > 0.0 {
                        indices.extend(tri);
                    } else {
                        indices.extend([tri[0], tri[2], tri[1]]);
                    }
                }
            }
        }
        Self::from_triangles(vertices, indices)
    }

    /// A square of side 2 in the XY plane facing −Z (towards a camera looking down +Z).
    pub fn square() -> MeshData {
        let n = -Vec3::Z;
        let (u, v) = (Vec3::X, Vec3::Y);
        let vertices = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(a, b)| Vertex {
                position: (a * u + b * v).to_array(),
                texcoord: [(a + 1.0) / 2.0, (1.0 - b) / 2.0],
                normal: n.to_array(),
                tangent: u.to_array(),
            })
            .to_vec();
        // Clockwise seen from −Z: (p1 − p0) × (p2 − p0) points at the viewer (−Z).
        Self::from_triangles(vertices, vec![0, 2, 1, 0, 3, 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's clockwise normal points away from the centre, and every mesh is valid.
    fn faces_outwards(mesh: &MeshData) {
        assert_eq!(mesh.validate(), Ok(()));
        for t in mesh.indices.chunks_exact(3) {
            let p = [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.vertices[i as usize].position));
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            assert!(
                n.dot(p[0] + p[1] + p[2]) > 0.0,
                "triangle {t:?} faces inwards"
            );
        }
    }

    #[test]
    fn box_and_sphere_face_outwards_with_the_asked_size() {
        let b = MeshData::cuboid(Vec3::new(0.5, 1.0, 2.0));
        faces_outwards(&b);
        assert_eq!(b.bounds.max, [0.5, 1.0, 2.0]);
        assert_eq!(b.triangle_count(), 12);
        let s = MeshData::uv_sphere(3.0, 8, 16);
        faces_outwards(&s);
        for v in &s.vertices {
            assert!((Vec3::from(v.position).length() - 3.0).abs() < 1e-4);
            assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
        }
        assert_eq!(s.triangle_count(), 2 * 8 * 16 - 2 * 16, "no pole slivers");
    }

    #[test]
    fn the_square_faces_minus_z() {
        let q = MeshData::square();
        assert_eq!(q.validate(), Ok(()));
        let p = [0, 2, 1].map(|i| Vec3::from(q.vertices[i].position));
        assert!((p[1] - p[0]).cross(p[2] - p[0]).z < 0.0);
    }
}
