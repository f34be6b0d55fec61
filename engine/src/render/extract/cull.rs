//! Culling: the view [`Frustum`], a mesh's [`BoundingSphere`], and whether a drawable is in
//! view (`in_view`) and drawn (`is_drawn`: in view and not hidden).
use crate::assets::Aabb;
use crate::frame::Visibility;
use crate::transform::GlobalTransform;
use glam::{Mat4, Vec3, Vec4};

/// The six planes of a view frustum, for culling bounding spheres.
#[derive(Debug, Clone, Copy)]
pub struct Frustum {
    /// Unit plane normals and offsets, one plane per lane: a point `p` is inside when
    /// `normal · p + d ≥ 0` for every plane. Planes 0–3 in the first vector, 4 and 5 (twice)
    /// in the second, so one sphere is tested against all six with a few vector operations.
    xs: [Vec4; 2],
    ys: [Vec4; 2],
    zs: [Vec4; 2],
    ds: [Vec4; 2],
}

impl Frustum {
    /// The planes of a left-handed, depth 0..1 projection × view matrix (Gribb–Hartmann).
    pub fn from_clip_from_world(m: Mat4) -> Self {
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(|p| {
            let length = p.truncate().length();
            if length > 0.0 && length.is_finite() {
                p / length
            } else {
                Vec4::new(0.0, 0.0, 0.0, 1.0) // degenerate: culls nothing
            }
        });
        let lanes = |component: fn(Vec4) -> f32| {
            let c = planes.map(component);
            [
                Vec4::new(c[0], c[1], c[2], c[3]),
                Vec4::new(c[4], c[5], c[4], c[5]),
            ]
        };
        Self {
            xs: lanes(|p| p.x),
            ys: lanes(|p| p.y),
            zs: lanes(|p| p.z),
            ds: lanes(|p| p.w),
        }
    }

    /// Whether a mesh with the `local` bounding sphere, placed by `global`, may be in view.
    /// Conservative: never culls something visible.
    #[inline]
    pub fn intersects_sphere(&self, local: BoundingSphere, global: &GlobalTransform) -> bool {
        let affine = global.affine();
        let centre = affine.transform_point3a(local.centre);
        let radius = local.radius * global.max_scale();
        if !(radius.is_finite() && centre.is_finite()) {
            return true;
        }
        let (x, y, z) = (
            Vec4::splat(centre.x),
            Vec4::splat(centre.y),
            Vec4::splat(centre.z),
        );
        let least = Vec4::splat(-radius);
        let inside = |i: usize| {
            (self.xs[i] * x + self.ys[i] * y + self.zs[i] * z + self.ds[i])
                .cmpge(least)
                .all()
        };
        inside(0) && inside(1)
    }
}

/// A sphere around a mesh's bounds, in the mesh's own space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    /// Centre of the bounds.
    pub centre: glam::Vec3A,
    /// Half the diagonal of the bounds.
    pub radius: f32,
}

impl BoundingSphere {
    /// The sphere through the corners of `bounds`.
    pub fn of(bounds: &Aabb) -> Self {
        let (min, max) = (Vec3::from(bounds.min), Vec3::from(bounds.max));
        Self {
            centre: ((min + max) * 0.5).into(),
            radius: (max - min).length() * 0.5,
        }
    }
}

/// Whether a drawable is drawn: not hidden, and in view (always, on the cockpit layer, which
/// rides with the camera).
#[inline]
pub(super) fn is_drawn(
    frustum: Option<&Frustum>,
    sphere: impl FnOnce() -> Option<BoundingSphere>,
    global: &GlobalTransform,
    visibility: Option<&Visibility>,
    cockpit: bool,
) -> bool {
    visibility != Some(&Visibility::Hidden) && in_view(frustum, sphere, global, cockpit)
}

/// Whether a drawable is in view (always, on the cockpit layer).
#[inline]
pub(super) fn in_view(
    frustum: Option<&Frustum>,
    sphere: impl FnOnce() -> Option<BoundingSphere>,
    global: &GlobalTransform,
    cockpit: bool,
) -> bool {
    cockpit
        || frustum.is_none_or(|frustum| {
            sphere().is_none_or(|sphere| frustum.intersects_sphere(sphere, global))
        })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::{Assets, MeshData};
    use crate::render::components::{CockpitLayer, Material, Mesh};
    use crate::render::extract::RenderBatches;
    use crate::render::extract::testing::{run, spawn_camera_at_origin};
    use crate::transform::Transform;
    use bevy_ecs::world::World;

    #[test]
    fn entities_outside_the_view_are_culled_but_never_the_cockpit_layer() {
        let mut world = World::new();
        let mut assets = Assets::<MeshData>::default();
        let cube = assets.add(MeshData::bounds_only(Aabb {
            min: [-0.5; 3],
            max: [0.5; 3],
        }));
        world.insert_resource(assets);
        spawn_camera_at_origin(&mut world);
        let at = |x: f32, y: f32, z: f32| GlobalTransform::from(Transform::from_xyz(x, y, z));
        let material = Material::default();
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, 10.0))); // ahead
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, -10.0))); // behind
        world.spawn((Mesh::new(cube), material, at(100.0, 0.0, 10.0))); // far right
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, 1e5))); // past far
        // The right edge of the view is at x = 10·tan(30°)·16/9 ≈ 10.26 at this depth, and the
        // cube's bounding sphere has a radius of ≈ 0.87; the side plane leans ≈ 46°, so a centre
        // 2.2 past the edge is ≈ 1.6 away from the plane.
        world.spawn((Mesh::new(cube), material, at(10.6, 0.0, 10.0))); // partly in
        world.spawn((Mesh::new(cube), material, at(12.5, 0.0, 10.0))); // out
        world.spawn((Mesh::new(cube), material, at(0.0, 0.0, -10.0), CockpitLayer));
        run(&mut world);
        let batches = world.resource::<RenderBatches>();
        assert_eq!(
            batches.instances.len(),
            3,
            "ahead, the partly visible one and the cockpit-layer one are drawn"
        );
    }
}
