//! Shapes built from code: bevelled boxes, swept profiles (beams, arches, cylinders, tori),
//! flat quads and icospheres. Each returns or appends triangles with outward normals and UVs
//! inside the atlas rectangle it is given; `Mesh::orient_by_normals` fixes the winding at the end.

use std::collections::BTreeMap;

use glam::{Mat4, Vec2, Vec3};

use super::mesh::{Mesh, UvRect};

/// A flat quad; `corners` go counter-clockwise around `normal` starting at the rectangle's
/// bottom-left, and map to the corners of `uv` in the same order.
pub fn quad(mesh: &mut Mesh, corners: [Vec3; 4], uv: UvRect) {
    let n = (corners[1] - corners[0]).cross(corners[3] - corners[0]);
    let uvs = [
        uv.at(0.0, 0.0),
        uv.at(1.0, 0.0),
        uv.at(1.0, 1.0),
        uv.at(0.0, 1.0),
    ];
    let ids: Vec<u32> = corners
        .iter()
        .zip(uvs)
        .map(|(&p, t)| mesh.vertex(p, t, n))
        .collect();
    mesh.quad(ids[0], ids[1], ids[2], ids[3]);
}

/// A box centred at the origin with half extents `half`, its edges chamfered by `bevel`. Every
/// face maps to the whole of `uv`; the chamfers map to `bevel_uv` (usually a bright edge colour).
pub fn bevel_box(half: Vec3, bevel: f32, uv: UvRect, bevel_uv: UvRect) -> Mesh {
    bevel_box_faces(half, bevel, [uv; 6], bevel_uv)
}

/// [`bevel_box`] with one atlas rectangle per face, in the order −X, +X, −Y, +Y, −Z, +Z. On the
/// ±Z faces texture `s` runs along +X and `t` along +Y, so a box whose +Z face looks at the viewer
/// shows its rectangle upright.
pub fn bevel_box_faces(half: Vec3, bevel: f32, uvs: [UvRect; 6], bevel_uv: UvRect) -> Mesh {
    let mut m = Mesh::default();
    let b = bevel.clamp(0.0, half.min_element() * 0.95);
    let inner = half - Vec3::splat(b);
    let axis = |i: usize| Vec3::AXES[i];
    // Faces.
    for i in 0..3 {
        // Texture s and t axes of the face: for ±Z that is X then Y.
        let (j, k) = match i {
            0 => (2, 1),
            1 => (0, 2),
            _ => (0, 1),
        };
        for (side, s) in [-1.0f32, 1.0].into_iter().enumerate() {
            let uv = uvs[i * 2 + side];
            let p = |a: f32, c: f32| {
                axis(i) * s * half[i] + axis(j) * a * inner[j] + axis(k) * c * inner[k]
            };
            let n = axis(i) * s;
            let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
            let ids: Vec<u32> = corners
                .iter()
                .map(|&(a, c)| m.vertex(p(a, c), uv.at((a + 1.0) * 0.5, (c + 1.0) * 0.5), n))
                .collect();
            m.quad(ids[0], ids[1], ids[2], ids[3]);
        }
    }
    if b <= 0.0 {
        return m;
    }
    // Edge chamfers: between face i (sign si) and face j (sign sj), running along axis k.
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        for si in [-1.0f32, 1.0] {
            for sj in [-1.0f32, 1.0] {
                let n = axis(i) * si + axis(j) * sj;
                let p1 = |t: f32| {
                    axis(i) * si * half[i] + axis(j) * sj * inner[j] + axis(k) * t * inner[k]
                };
                let p2 = |t: f32| {
                    axis(i) * si * inner[i] + axis(j) * sj * half[j] + axis(k) * t * inner[k]
                };
                let c = bevel_uv;
                let ids = [
                    m.vertex(p1(-1.0), c.at(0.0, 0.0), n),
                    m.vertex(p1(1.0), c.at(1.0, 0.0), n),
                    m.vertex(p2(1.0), c.at(1.0, 1.0), n),
                    m.vertex(p2(-1.0), c.at(0.0, 1.0), n),
                ];
                m.quad(ids[0], ids[1], ids[2], ids[3]);
            }
        }
    }
    // Corner triangles.
    for sx in [-1.0f32, 1.0] {
        for sy in [-1.0f32, 1.0] {
            for sz in [-1.0f32, 1.0] {
                let s = Vec3::new(sx, sy, sz);
                let c = bevel_uv.center();
                let ids: Vec<u32> = (0..3)
                    .map(|i| {
                        let mut p = inner * s;
                        p[i] = half[i] * s[i];
                        m.vertex(p, c, s)
                    })
                    .collect();
                m.triangle(ids[0], ids[1], ids[2]);
            }
        }
    }
    m
}

/// A closed 2D cross-section for [`sweep`].
#[derive(Debug, Clone)]
pub struct Profile {
    pub points: Vec<Vec2>,
    /// Smooth normals (circles) instead of one flat normal per edge (chamfered rectangles).
    pub smooth: bool,
}

impl Profile {
    pub fn circle(radius: f32, segments: usize) -> Self {
        let points = (0..segments)
            .map(|i| {
                let a = i as f32 / segments as f32 * std::f32::consts::TAU;
                Vec2::new(a.cos(), a.sin()) * radius
            })
            .collect();
        Self {
            points,
            smooth: true,
        }
    }

    /// A `w`×`h` rectangle with its corners cut by `c`.
    pub fn chamfer_rect(w: f32, h: f32, c: f32) -> Self {
        let (x, y) = (w * 0.5, h * 0.5);
        let c = c.min(x.min(y) * 0.9);
        let points = [
            (x, y - c),
            (x - c, y),
            (-x + c, y),
            (-x, y - c),
            (-x, -y + c),
            (-x + c, -y),
            (x - c, -y),
            (x, -y + c),
        ]
        .iter()
        .map(|&(a, b)| Vec2::new(a, b))
        .collect();
        Self {
            points,
            smooth: false,
        }
    }
}

/// How texture coordinates run along a swept path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlongPath {
    /// The whole path spans the rectangle once.
    Stretch,
    /// Every path segment spans the whole rectangle (repeating tiles, e.g. rows of windows).
    PerSegment,
}

/// Sweeps `profile` along `path`. The profile's `y` axis follows `up` (kept perpendicular to the
/// path), its `x` axis is `up × tangent`. `closed` joins the last point to the first (rings);
/// otherwise both ends get flat caps. Texture `s` runs around the profile, `t` along the path.
pub fn sweep(
    mesh: &mut Mesh,
    path: &[Vec3],
    profile: &Profile,
    up: Vec3,
    closed: bool,
    uv: UvRect,
    along: AlongPath,
) {
    let n = path.len();
    if n < 2 {
        return;
    }
    let tangent = |i: usize| -> Vec3 {
        let (prev, next) = if closed {
            (path[(i + n - 1) % n], path[(i + 1) % n])
        } else {
            (path[i.saturating_sub(1)], path[(i + 1).min(n - 1)])
        };
        (next - prev).normalize_or(Vec3::Z)
    };
    let frames: Vec<(Vec3, Vec3)> = (0..n)
        .map(|i| {
            let t = tangent(i);
            let y = (up - t * t.dot(up)).normalize_or(Vec3::Y);
            (y.cross(t), y)
        })
        .collect();
    let centroid = profile.points.iter().copied().sum::<Vec2>() / profile.points.len() as f32;
    let perimeter: Vec<f32> = {
        let mut acc = vec![0.0];
        for j in 0..profile.points.len() {
            let a = profile.points[j];
            let b = profile.points[(j + 1) % profile.points.len()];
            acc.push(acc[j] + a.distance(b));
        }
        acc
    };
    let total_perimeter = perimeter[profile.points.len()].max(1e-6);
    let mut length = vec![0.0];
    let segments = if closed { n } else { n - 1 };
    for i in 0..segments {
        length.push(length[i] + path[i].distance(path[(i + 1) % n]));
    }
    let total_length = length[segments].max(1e-6);
    let ring_point = |i: usize, p: Vec2| {
        let (x, y) = frames[i % n];
        path[i % n] + x * p.x + y * p.y
    };
    let ring_dir = |i: usize, d: Vec2| {
        let (x, y) = frames[i % n];
        x * d.x + y * d.y
    };
    let m = profile.points.len();
    for i in 0..segments {
        let (t0, t1) = match along {
            AlongPath::Stretch => (length[i] / total_length, length[i + 1] / total_length),
            AlongPath::PerSegment => (0.0, 1.0),
        };
        for j in 0..m {
            let (a, b) = (profile.points[j], profile.points[(j + 1) % m]);
            let edge = b - a;
            let mut flat = Vec2::new(edge.y, -edge.x);
            if flat.dot((a + b) * 0.5 - centroid) < 0.0 {
                flat = -flat;
            }
            let (na, nb) = if profile.smooth {
                (a - centroid, b - centroid)
            } else {
                (flat, flat)
            };
            let (s0, s1) = (
                perimeter[j] / total_perimeter,
                perimeter[j + 1] / total_perimeter,
            );
            let ids = [
                mesh.vertex(ring_point(i, a), uv.at(s0, t0), ring_dir(i, na)),
                mesh.vertex(ring_point(i, b), uv.at(s1, t0), ring_dir(i, nb)),
                mesh.vertex(ring_point(i + 1, b), uv.at(s1, t1), ring_dir(i + 1, nb)),
                mesh.vertex(ring_point(i + 1, a), uv.at(s0, t1), ring_dir(i + 1, na)),
            ];
            mesh.quad(ids[0], ids[1], ids[2], ids[3]);
        }
    }
    if !closed {
        for (i, sign) in [(0, -1.0f32), (n - 1, 1.0)] {
            let normal = tangent(i) * sign;
            let c = mesh.vertex(ring_point(i, centroid), uv.center(), normal);
            let ids: Vec<u32> = profile
                .points
                .iter()
                .map(|&p| mesh.vertex(ring_point(i, p), uv.center(), normal))
                .collect();
            for j in 0..m {
                mesh.triangle(c, ids[j], ids[(j + 1) % m]);
            }
        }
    }
}

/// A straight beam (or cylinder, with a circle profile) from `a` to `b`.
pub fn beam(mesh: &mut Mesh, a: Vec3, b: Vec3, profile: &Profile, up: Vec3, uv: UvRect) {
    sweep(mesh, &[a, b], profile, up, false, uv, AlongPath::Stretch);
}

/// Points on a circle of `radius` around `center` in the plane spanned by `x` and `y`, from
/// angle `a0` to `a1` (radians) inclusive.
pub fn arc(
    center: Vec3,
    x: Vec3,
    y: Vec3,
    radius: f32,
    a0: f32,
    a1: f32,
    steps: usize,
) -> Vec<Vec3> {
    (0..=steps)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f32 / steps as f32;
            center + (x * a.cos() + y * a.sin()) * radius
        })
        .collect()
}

/// A full ring of `steps` points (no repeated end point), for closed sweeps.
pub fn ring(center: Vec3, x: Vec3, y: Vec3, radius: f32, steps: usize) -> Vec<Vec3> {
    let mut pts = arc(center, x, y, radius, 0.0, std::f32::consts::TAU, steps);
    pts.pop();
    pts
}

/// A unit icosphere with shared vertices (UVs left at zero), subdivided `levels` times.
pub fn icosphere(levels: u32) -> Mesh {
    let t = (1.0 + 5.0f32.sqrt()) * 0.5;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut midpoints: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let mut m = Mesh::default();
    for p in positions {
        m.vertex(p, Vec2::ZERO, p);
    }
    m.triangles = faces;
    m
}

/// A transform whose local `x`, `y`, `z` axes are `x`, `y`, `z` and whose origin is `origin`.
pub fn frame(origin: Vec3, x: Vec3, y: Vec3, z: Vec3) -> Mat4 {
    Mat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        origin.extend(1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uv() -> UvRect {
        UvRect {
            u0: 0.0,
            v0: 0.0,
            u1: 1.0,
            v1: 1.0,
        }
    }

    #[test]
    fn bevel_box_normals_point_outwards() {
        let mut m = bevel_box(Vec3::new(1.0, 2.0, 3.0), 0.2, uv(), uv());
        m.orient_by_normals();
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize].pos);
            let n = (b - a).cross(c - a);
            assert!(n.dot((a + b + c) / 3.0) > 0.0, "box triangle faces inwards");
        }
    }

    #[test]
    fn icosphere_has_expected_triangle_count() {
        assert_eq!(
            icosphere(2).triangles.len(),
            20 * 16,
            "each level splits every triangle in four"
        );
    }
}
