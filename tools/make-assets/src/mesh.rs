//! The CPU mesh the generator builds: indexed triangles with position, texture coordinate and
//! normal, plus atlas rectangles for the UVs.

use glam::{Mat3, Mat4, Vec2, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    pub pos: Vec3,
    pub uv: Vec2,
    pub normal: Vec3,
}

#[derive(Debug, Clone, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub triangles: Vec<[u32; 3]>,
}

/// A rectangle of a texture atlas in OBJ texture coordinates (`v` = 0 is the image's bottom row).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvRect {
    pub u0: f32,
    pub v0: f32,
    pub u1: f32,
    pub v1: f32,
}

impl UvRect {
    /// A rectangle given in image pixels (`y` down from the top row) of a `size`×`size` atlas.
    /// Texture coordinates are pulled half a texel inwards so bilinear filtering stays inside.
    pub fn from_px(x: f32, y: f32, w: f32, h: f32, size: f32) -> Self {
        let inset = 0.5;
        Self {
            u0: (x + inset) / size,
            u1: (x + w - inset) / size,
            v0: 1.0 - (y + h - inset) / size,
            v1: 1.0 - (y + inset) / size,
        }
    }

    /// `s`, `t` in `[0, 1]` across the rectangle; `t` = 1 is the top of the painted region.
    pub fn at(&self, s: f32, t: f32) -> Vec2 {
        Vec2::new(
            self.u0 + (self.u1 - self.u0) * s,
            self.v0 + (self.v1 - self.v0) * t,
        )
    }

    pub fn center(&self) -> Vec2 {
        self.at(0.5, 0.5)
    }
}

impl Mesh {
    pub fn vertex(&mut self, pos: Vec3, uv: Vec2, normal: Vec3) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(Vertex {
            pos,
            uv,
            normal: normal.normalize_or(Vec3::Y),
        });
        index
    }

    pub fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.triangles.push([a, b, c]);
    }

    pub fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangle(a, b, c);
        self.triangle(a, c, d);
    }

    /// Appends `other` with its positions moved by `transform` (normals by its inverse transpose).
    pub fn append(&mut self, other: &Mesh, transform: Mat4) {
        let base = self.vertices.len() as u32;
        let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
        for v in &other.vertices {
            self.vertices.push(Vertex {
                pos: transform.transform_point3(v.pos),
                uv: v.uv,
                normal: (normal_matrix * v.normal).normalize_or(Vec3::Y),
            });
        }
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }

    /// Makes every triangle counter-clockwise seen from the side its normals point to (the OBJ
    /// convention in a right-handed file). Shapes only promise outward normals; this fixes the order.
    pub fn orient_by_normals(&mut self) {
        for t in &mut self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let geometric = (b.pos - a.pos).cross(c.pos - a.pos);
            if geometric.dot(a.normal + b.normal + c.normal) < 0.0 {
                t.swap(1, 2);
            }
        }
    }

    /// Drops triangles whose area is (nearly) zero; bevels of zero width produce them.
    pub fn remove_degenerate(&mut self) {
        let vertices = &self.vertices;
        self.triangles.retain(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].pos);
            (b - a).cross(c - a).length_squared() > 1e-12
        });
    }

    /// Recomputes smooth normals from the triangles (area weighted), for shared-vertex meshes.
    pub fn smooth_normals(&mut self) {
        let mut sums = vec![Vec3::ZERO; self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize].pos);
            let n = (b - a).cross(c - a);
            for &i in t {
                sums[i as usize] += n;
            }
        }
        for (v, n) in self.vertices.iter_mut().zip(sums) {
            v.normal = n.normalize_or(Vec3::Y);
        }
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), v| {
                (lo.min(v.pos), hi.max(v.pos))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orient_by_normals_makes_winding_follow_the_normal() {
        let mut m = Mesh::default();
        let a = m.vertex(Vec3::ZERO, Vec2::ZERO, Vec3::Z);
        let b = m.vertex(Vec3::Y, Vec2::ZERO, Vec3::Z);
        let c = m.vertex(Vec3::X, Vec2::ZERO, Vec3::Z);
        m.triangle(a, b, c); // clockwise seen from +Z
        m.orient_by_normals();
        let [a, b, c] = m.triangles[0].map(|i| m.vertices[i as usize].pos);
        assert!(
            (b - a).cross(c - a).z > 0.0,
            "triangle should be counter-clockwise seen from +Z"
        );
    }

    #[test]
    fn uv_rect_flips_image_rows() {
        let r = UvRect::from_px(0.0, 0.0, 512.0, 512.0, 1024.0);
        assert!(
            r.v1 > 0.99 && r.v0 > 0.49,
            "top-left image quarter is the top of UV space: {r:?}"
        );
    }
}
