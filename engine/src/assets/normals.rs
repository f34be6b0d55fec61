//! Vertex normals: generated smooth within a crease angle where missing, and replacing
//! zero-length or non-finite ones. Never NaN, also for degenerate triangles.

use std::collections::HashMap;

use glam::Vec3;

use super::mesh::Vertex;

/// Above this many triangles sharing one position the crease test is skipped (plain smooth
/// average), so a hostile fan cannot make generation quadratic.
const MAX_CREASE_FAN: usize = 512;

/// What [`fill_normals`] did.
#[derive(Debug, Default, PartialEq, Eq)]
pub(crate) struct NormalStats {
    /// Vertices (after splitting) that received a generated normal.
    pub generated: usize,
    /// Triangles with zero area.
    pub degenerate_triangles: usize,
}

/// The area-weighted normal of the triangle `a, b, c` (engine space; see `obj.rs` for why the
/// formula is the same as in the OBJ's right-handed space once the winding is flipped).
pub(crate) fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    (b - a).cross(c - a)
}

fn is_usable_normal(n: [f32; 3]) -> bool {
    let v = Vec3::from(n);
    v.is_finite() && v.length_squared() > 1e-20
}

/// Normalises every usable normal, and generates a normal for every vertex whose normal is
/// unusable (zero, non-finite) or flagged in `missing`. Generated normals are smooth over the
/// triangles that share the vertex position and whose normals are within `crease_angle_radians`
/// of the corner's triangle; where a vertex needs different normals in different triangles it
/// is split. Returns what it did.
pub(crate) fn fill_normals(
    vertices: &mut Vec<Vertex>,
    indices: &mut [u32],
    missing: bool,
    crease_angle_radians: f32,
) -> NormalStats {
    let mut stats = NormalStats::default();
    let needs: Vec<bool> = vertices
        .iter()
        .map(|v| missing || !is_usable_normal(v.normal))
        .collect();
    for (v, &need) in vertices.iter_mut().zip(&needs) {
        if !need {
            v.normal = Vec3::from(v.normal).normalize().to_array();
        }
    }
    let tri_count = indices.len() / 3;
    let pos = |i: u32| -> Vec3 {
        vertices
            .get(i as usize)
            .map_or(Vec3::ZERO, |v| v.position.into())
    };
    let mut face: Vec<Vec3> = Vec::with_capacity(tri_count);
    for t in indices.chunks_exact(3) {
        let n = face_normal(pos(t[0]), pos(t[1]), pos(t[2]));
        let n = if n.is_finite() { n } else { Vec3::ZERO };
        if n.length_squared() <= 1e-30 {
            stats.degenerate_triangles += 1;
        }
        face.push(n);
    }
    if !needs.iter().any(|&n| n) {
        return stats;
    }
    let key = |p: [f32; 3]| p.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
    // Triangles around each position that needs a normal.
    let mut around: HashMap<[u32; 3], Vec<u32>> = HashMap::new();
    for (t, tri) in indices.chunks_exact(3).enumerate() {
        for &i in tri {
            if needs.get(i as usize).copied().unwrap_or(false) {
                let p = vertices[i as usize].position;
                around.entry(key(p)).or_default().push(t as u32);
            }
        }
    }
    let crease_cos = crease_angle_radians.cos();
    let unit: Vec<Vec3> = face.iter().map(|n| n.normalize_or_zero()).collect();
    let mut assigned: Vec<Option<[u32; 3]>> = vec![None; vertices.len()];
    let mut split: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
    for t in 0..tri_count {
        for k in 0..3 {
            let slot = 3 * t + k;
            let i = indices[slot];
            if !needs.get(i as usize).copied().unwrap_or(false) {
                continue;
            }
            let p = vertices[i as usize].position;
            let fan = around.get(&key(p)).map_or(&[][..], Vec::as_slice);
            let smooth_all = fan.len() > MAX_CREASE_FAN;
            let mut sum = Vec3::ZERO;
            for &t2 in fan {
                let t2 = t2 as usize;
                if smooth_all || t2 == t || unit[t].dot(unit[t2]) >= crease_cos {
                    sum += face[t2];
                }
            }
            if sum.length_squared() <= 1e-30 {
                sum = fan.iter().map(|&t2| face[t2 as usize]).sum();
            }
            let n = sum.try_normalize().unwrap_or(Vec3::Y).to_array();
            let bits = n.map(f32::to_bits);
            match assigned[i as usize] {
                None => {
                    assigned[i as usize] = Some(bits);
                    vertices[i as usize].normal = n;
                    stats.generated += 1;
                }
                Some(b) if b == bits => {}
                Some(_) => {
                    let new = *split.entry((i, bits)).or_insert_with(|| {
                        let mut v = vertices[i as usize];
                        v.normal = n;
                        vertices.push(v);
                        stats.generated += 1;
                        (vertices.len() - 1) as u32
                    });
                    indices[slot] = new;
                }
            }
        }
    }
    // A needing vertex used by no triangle still must not be zero.
    for (v, a) in vertices.iter_mut().zip(&assigned) {
        if a.is_none() && !is_usable_normal(v.normal) {
            v.normal = [0.0, 1.0, 0.0];
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn v(p: [f32; 3]) -> Vertex {
        Vertex {
            position: p,
            ..Default::default()
        }
    }

    #[test]
    fn flat_quad_gets_shared_smooth_normal() {
        let mut vs = vec![
            v([0.0, 0.0, 0.0]),
            v([1.0, 0.0, 0.0]),
            v([1.0, 1.0, 0.0]),
            v([0.0, 1.0, 0.0]),
        ];
        let mut idx = vec![0, 1, 2, 0, 2, 3];
        let s = fill_normals(&mut vs, &mut idx, true, 60f32.to_radians());
        assert_eq!(vs.len(), 4, "coplanar triangles must not split vertices");
        assert_eq!(s.generated, 4);
        for x in &vs {
            assert!(
                (Vec3::from(x.normal) - Vec3::Z).length() < 1e-6,
                "{:?}",
                x.normal
            );
        }
    }

    #[test]
    fn sharp_edge_splits_vertices_beyond_crease_angle() {
        // Two triangles folded 90 degrees along the edge 0-1.
        let mut vs = vec![
            v([0.0, 0.0, 0.0]),
            v([1.0, 0.0, 0.0]),
            v([0.0, 1.0, 0.0]),
            v([0.0, 0.0, 1.0]),
        ];
        let mut idx = vec![0, 1, 2, 1, 0, 3];
        fill_normals(&mut vs, &mut idx, true, 30f32.to_radians());
        assert_eq!(vs.len(), 6, "the two shared edge vertices must be split");
        let n0 = Vec3::from(vs[idx[0] as usize].normal);
        let n1 = Vec3::from(vs[idx[4] as usize].normal);
        assert!(
            n0.dot(n1).abs() < 1e-5,
            "faces keep their own normals: {n0} {n1}"
        );
    }

    #[test]
    fn degenerate_triangle_gets_finite_normal() {
        let mut vs = vec![v([1.0, 1.0, 1.0]); 3];
        let mut idx = vec![0, 1, 2];
        let s = fill_normals(&mut vs, &mut idx, true, 1.0);
        assert_eq!(s.degenerate_triangles, 1);
        assert!(
            vs.iter().all(|x| Vec3::from(x.normal).is_normalized()),
            "{vs:?}"
        );
    }

    #[test]
    fn zero_normal_replaced_given_normal_kept_and_normalised() {
        let mut vs = vec![v([0.0, 0.0, 0.0]), v([1.0, 0.0, 0.0]), v([0.0, 1.0, 0.0])];
        vs[1].normal = [0.0, 0.0, 5.0];
        vs[2].normal = [0.0, 3.0, 0.0];
        let mut idx = vec![0, 1, 2];
        let s = fill_normals(&mut vs, &mut idx, false, 1.0);
        assert_eq!(s.generated, 1, "only the zero normal is generated");
        assert_eq!(vs[0].normal, [0.0, 0.0, 1.0]);
        assert_eq!(
            vs[2].normal,
            [0.0, 1.0, 0.0],
            "given normals are normalised"
        );
    }
}
