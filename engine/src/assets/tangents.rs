//! Tangents from texture coordinates (per-triangle `dP/du`, accumulated per vertex and made
//! orthogonal to the normal). Never NaN: where the UVs are degenerate an arbitrary unit vector
//! orthogonal to the normal is used.

use glam::{Vec2, Vec3};

use super::mesh::Vertex;

/// Writes a unit tangent, orthogonal to the (unit) normal, into every vertex. Returns the
/// number of triangles whose UVs were degenerate (no tangent could be derived from them).
pub(crate) fn compute_tangents(vertices: &mut [Vertex], indices: &[u32]) -> usize {
    let mut acc = vec![Vec3::ZERO; vertices.len()];
    let mut degenerate = 0;
    for t in indices.chunks_exact(3) {
        let (Some(a), Some(b), Some(c)) = (
            vertices.get(t[0] as usize),
            vertices.get(t[1] as usize),
            vertices.get(t[2] as usize),
        ) else {
            continue;
        };
        let e1 = Vec3::from(b.position) - Vec3::from(a.position);
        let e2 = Vec3::from(c.position) - Vec3::from(a.position);
        let d1 = Vec2::from(b.texcoord) - Vec2::from(a.texcoord);
        let d2 = Vec2::from(c.texcoord) - Vec2::from(a.texcoord);
        let det = d1.x * d2.y - d2.x * d1.y;
        let tangent = (e1 * d2.y - e2 * d1.y) / det;
        if det.abs() < 1e-20 || !tangent.is_finite() || tangent.length_squared() < 1e-30 {
            degenerate += 1;
            continue;
        }
        // Weight by triangle area so slivers do not dominate.
        let w = e1.cross(e2).length();
        for &i in t {
            if let Some(s) = acc.get_mut(i as usize) {
                *s += tangent.normalize() * w;
            }
        }
    }
    for (v, t) in vertices.iter_mut().zip(acc) {
        let n = Vec3::from(v.normal).try_normalize().unwrap_or(Vec3::Y);
        let ortho = t - n * n.dot(t);
        let tangent = ortho
            .try_normalize()
            .unwrap_or_else(|| n.any_orthonormal_vector());
        v.tangent = tangent.to_array();
    }
    degenerate
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn tangent_follows_u_direction() {
        let mut vs = vec![
            Vertex {
                position: [0.0, 0.0, 0.0],
                texcoord: [0.0, 0.0],
                normal: [0.0, 0.0, -1.0],
                ..Default::default()
            },
            Vertex {
                position: [1.0, 0.0, 0.0],
                texcoord: [1.0, 0.0],
                normal: [0.0, 0.0, -1.0],
                ..Default::default()
            },
            Vertex {
                position: [0.0, 1.0, 0.0],
                texcoord: [0.0, 1.0],
                normal: [0.0, 0.0, -1.0],
                ..Default::default()
            },
        ];
        assert_eq!(compute_tangents(&mut vs, &[0, 1, 2]), 0);
        for v in &vs {
            assert!(
                (Vec3::from(v.tangent) - Vec3::X).length() < 1e-6,
                "{:?}",
                v.tangent
            );
        }
    }

    #[test]
    fn degenerate_uvs_give_finite_orthogonal_tangent() {
        let mut vs = vec![
            Vertex {
                normal: [0.0, 1.0, 0.0],
                ..Default::default()
            };
            3
        ];
        assert_eq!(compute_tangents(&mut vs, &[0, 1, 2]), 1);
        for v in &vs {
            let t = Vec3::from(v.tangent);
            assert!(t.is_normalized() && t.dot(Vec3::Y).abs() < 1e-6, "{t}");
        }
    }
}
