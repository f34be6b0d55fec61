//! Level of detail for meshes: an entity far from the camera draws a coarser mesh.
//!
//! [`MeshLods`] lists an entity's meshes from finest to coarsest, each with the distance from
//! which it is drawn; [`select_mesh_lods`] points the entity's [`Mesh`] at the right one every
//! frame, before extraction, so culling, batching and drawing see the chosen mesh. No wgpu
//! here.
use super::components::Mesh;
use crate::assets::{Handle, MeshData};
use crate::camera::{Camera, CameraView};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;
use std::fmt;

/// A coarser mesh and the distance from which it is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshLod {
    /// The mesh, with the same submeshes (materials, in the same order) as the finest one.
    pub mesh: Handle<MeshData>,
    /// From this distance between the camera's eye and the entity's origin on, for an entity
    /// of world scale 1; an entity scaled by `s` switches at `s × distance`, so a level is
    /// drawn at about the same size on screen whatever the entity's scale.
    pub distance: f32,
}

/// The meshes an entity draws with distance: `base` up close, then each of `levels` from its
/// distance on. Put it beside the entity's [`Mesh`] (whose `submesh` is kept); the
/// [`RenderPlugin`](super::RenderPlugin) runs [`select_mesh_lods`].
#[derive(Component, Debug, Clone, PartialEq)]
pub struct MeshLods {
    base: Handle<MeshData>,
    levels: Vec<MeshLod>,
}

/// Why a [`MeshLods`] was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshLodError {
    /// A level's distance is not finite or not above zero.
    BadDistance {
        /// The level, 1 for the first coarser mesh.
        level: usize,
        /// Its distance.
        distance: f32,
    },
    /// A level's distance is not beyond the previous level's.
    NotIncreasing {
        /// The level, 1 for the first coarser mesh.
        level: usize,
        /// Its distance.
        distance: f32,
        /// The previous level's.
        previous: f32,
    },
}

impl fmt::Display for MeshLodError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BadDistance { level, distance } => write!(
                f,
                "level {level}: distance {distance} must be a finite number above 0"
            ),
            Self::NotIncreasing {
                level,
                distance,
                previous,
            } => write!(
                f,
                "level {level}: distance {distance} must be beyond the previous level's \
                 ({previous})"
            ),
        }
    }
}

impl std::error::Error for MeshLodError {}

impl MeshLods {
    /// `base` up close, then `levels` (nearest first); distances must be finite, above zero
    /// and increasing.
    pub fn new(base: Handle<MeshData>, levels: Vec<MeshLod>) -> Result<Self, MeshLodError> {
        let mut previous = 0.0f32;
        for (i, l) in levels.iter().enumerate() {
            let level = i + 1;
            if !(l.distance.is_finite() && l.distance > 0.0) {
                return Err(MeshLodError::BadDistance {
                    level,
                    distance: l.distance,
                });
            }
            if l.distance <= previous {
                return Err(MeshLodError::NotIncreasing {
                    level,
                    distance: l.distance,
                    previous,
                });
            }
            previous = l.distance;
        }
        Ok(Self { base, levels })
    }

    /// The finest mesh.
    pub fn base(&self) -> Handle<MeshData> {
        self.base
    }

    /// The coarser levels, nearest first.
    pub fn levels(&self) -> &[MeshLod] {
        &self.levels
    }

    /// The mesh drawn at `distance` (already divided by the entity's scale), for an entity
    /// that draws none of the levels yet.
    #[inline]
    pub fn mesh_at(&self, distance: f32) -> Handle<MeshData> {
        self.mesh_of(self.level_at(distance))
    }

    /// The mesh drawn at `distance` by an entity that draws `current` now: as
    /// [`Self::mesh_at`], except that a level is kept until the distance is more than
    /// [`LOD_HYSTERESIS`] past the switch (beyond `distance × (1 + h)` to go coarser, below
    /// `distance × (1 − h)` to come back), so an entity hovering at a switch distance does
    /// not flip between two meshes every frame. A `current` that is none of the levels
    /// takes [`Self::mesh_at`].
    #[inline]
    pub fn mesh_from(&self, current: Handle<MeshData>, distance: f32) -> Handle<MeshData> {
        let Some(level) = self.level_of(current) else {
            return self.mesh_at(distance);
        };
        // Coarser only when past the widened switch; finer only when within the narrowed one.
        let coarsest_kept = self.level_at(distance * (1.0 / (1.0 - LOD_HYSTERESIS)));
        let finest_kept = self.level_at(distance * (1.0 / (1.0 + LOD_HYSTERESIS)));
        self.mesh_of(level.clamp(finest_kept, coarsest_kept))
    }

    /// The level drawn at `distance`: 0 for the base, `i` for `levels[i - 1]`.
    #[inline]
    fn level_at(&self, distance: f32) -> usize {
        self.levels
            .iter()
            .take_while(|l| distance >= l.distance)
            .count()
    }

    /// The mesh of a level (0: the base).
    #[inline]
    fn mesh_of(&self, level: usize) -> Handle<MeshData> {
        level
            .checked_sub(1)
            .and_then(|i| self.levels.get(i))
            .map_or(self.base, |l| l.mesh)
    }

    /// The level that draws `mesh`, the finest if several do.
    #[inline]
    fn level_of(&self, mesh: Handle<MeshData>) -> Option<usize> {
        if mesh == self.base {
            return Some(0);
        }
        self.levels
            .iter()
            .position(|l| l.mesh == mesh)
            .map(|i| i + 1)
    }
}

/// How far past a switch distance, as a fraction of it, an entity must move before
/// [`select_mesh_lods`] changes its level (both ways): 5 %, so a level switching at 100 units
/// is taken at 105 going out and left at 95 coming back.
pub const LOD_HYSTERESIS: f32 = 0.05;

/// Points each [`MeshLods`] entity's [`Mesh`] at the level for its distance from the first
/// [`Camera`]'s eye, divided by the entity's largest world scale, with
/// [`LOD_HYSTERESIS`] around each switch ([`MeshLods::mesh_from`]; an entity whose `Mesh`
/// was just added takes [`MeshLods::mesh_at`]). Writes the `Mesh` only
/// when the level changes, so change detection sees real switches only. No camera: nothing
/// changes.
///
/// **Reads** `CameraView` (the first `Camera`'s), `GlobalTransform`, `MeshLods`. **Writes**
/// `Mesh`. Runs in `Render`, before extraction, after `PostUpdate` has propagated transforms
/// and updated the camera view.
pub fn select_mesh_lods(
    cameras: Query<&CameraView, With<Camera>>,
    mut drawables: Query<(&GlobalTransform, &MeshLods, &mut Mesh)>,
) {
    let Some(eye) = cameras.iter().next().map(|view| view.eye) else {
        return;
    };
    for (global, lods, mut mesh) in &mut drawables {
        let scale = global.max_scale();
        let distance = glam::Vec3::from(global.affine().translation).distance(eye);
        // A zero or broken scale draws the finest mesh.
        let scaled = if scale > 0.0 && scale.is_finite() {
            distance / scale
        } else {
            0.0
        };
        // A mesh just added (a new entity) takes its level as is, with no margin.
        let chosen = if mesh.is_added() {
            lods.mesh_at(scaled)
        } else {
            lods.mesh_from(mesh.mesh, scaled)
        };
        if mesh.mesh != chosen {
            mesh.mesh = chosen;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::transform::Transform;
    use glam::Vec3;

    use super::super::extract::testing::mesh_handles as handles;

    fn lods(h: &[Handle<MeshData>]) -> MeshLods {
        MeshLods::new(
            h[0],
            vec![
                MeshLod {
                    mesh: h[1],
                    distance: 100.0,
                },
                MeshLod {
                    mesh: h[2],
                    distance: 400.0,
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn distances_must_be_positive_finite_and_increasing() {
        let h = handles(3);
        let level = |mesh, distance| MeshLod { mesh, distance };
        assert!(
            MeshLods::new(h[0], vec![]).is_ok(),
            "no levels: always the base"
        );
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert!(
                matches!(
                    MeshLods::new(h[0], vec![level(h[1], bad)]),
                    Err(MeshLodError::BadDistance { level: 1, .. })
                ),
                "{bad} is refused"
            );
        }
        let err = MeshLods::new(h[0], vec![level(h[1], 50.0), level(h[2], 50.0)]).unwrap_err();
        assert_eq!(
            err,
            MeshLodError::NotIncreasing {
                level: 2,
                distance: 50.0,
                previous: 50.0
            }
        );
        assert!(err.to_string().contains("level 2"), "{err}");
    }

    #[test]
    fn the_level_follows_the_distance_divided_by_the_scale() {
        let h = handles(3);
        let l = lods(&h);
        assert_eq!(l.mesh_at(0.0), h[0]);
        assert_eq!(l.mesh_at(99.9), h[0]);
        assert_eq!(l.mesh_at(100.0), h[1], "a level starts at its distance");
        assert_eq!(l.mesh_at(399.0), h[1]);
        assert_eq!(l.mesh_at(1e9), h[2]);

        let mut world = World::new();
        world.spawn((
            Camera::default(),
            CameraView {
                eye: Vec3::ZERO,
                ..CameraView::default()
            },
        ));
        let at = |x: f32, s: f32| {
            GlobalTransform::from(Transform::from_xyz(x, 0.0, 0.0).with_scale(Vec3::splat(s)))
        };
        let near = world
            .spawn((at(50.0, 1.0), Mesh::new(h[2]), l.clone()))
            .id();
        let mid = world
            .spawn((at(150.0, 1.0), Mesh::new(h[0]), l.clone()))
            .id();
        let far = world
            .spawn((at(500.0, 1.0), Mesh::new(h[0]), l.clone()))
            .id();
        // Twice as big: 500 units away counts as 250, the middle level.
        let big = world
            .spawn((at(500.0, 2.0), Mesh::new(h[0]), l.clone()))
            .id();
        let plain = world.spawn((at(500.0, 1.0), Mesh::new(h[0]))).id();
        world.run_system_cached(select_mesh_lods).unwrap();
        let mesh = |w: &World, e| w.get::<Mesh>(e).unwrap().mesh;
        assert_eq!(mesh(&world, near), h[0]);
        assert_eq!(mesh(&world, mid), h[1]);
        assert_eq!(mesh(&world, far), h[2]);
        assert_eq!(mesh(&world, big), h[1]);
        assert_eq!(
            mesh(&world, plain),
            h[0],
            "an entity without levels is left alone"
        );
    }

    #[test]
    fn a_level_is_kept_until_the_distance_is_past_the_switch_by_the_hysteresis() {
        let h = handles(3);
        let l = lods(&h);
        // Going out from the base: kept to 105, the first level from there.
        assert_eq!(l.mesh_from(h[0], 100.0), h[0]);
        assert_eq!(l.mesh_from(h[0], 104.9), h[0]);
        assert_eq!(l.mesh_from(h[0], 105.3), h[1]);
        // Coming back: the first level kept down to 95.
        assert_eq!(l.mesh_from(h[1], 99.0), h[1]);
        assert_eq!(l.mesh_from(h[1], 95.1), h[1]);
        assert_eq!(l.mesh_from(h[1], 94.9), h[0]);
        // A jump skips levels, each switch passed with its own margin.
        assert_eq!(l.mesh_from(h[0], 1000.0), h[2]);
        assert_eq!(l.mesh_from(h[2], 396.0), h[2]);
        assert_eq!(l.mesh_from(h[2], 300.0), h[1]);
        assert_eq!(l.mesh_from(h[2], 10.0), h[0]);
        // A mesh that is none of the levels takes the plain level.
        let other = handles(4)[3];
        assert_eq!(l.mesh_from(other, 101.0), h[1]);

        // Through the system, an entity hovering at the switch: one change, not one a frame.
        let mut world = World::new();
        let camera = world.spawn((Camera::default(), CameraView::default())).id();
        let e = world
            .spawn((
                GlobalTransform::from(Transform::from_xyz(0.0, 0.0, 90.0)),
                Mesh::new(h[0]),
                l,
            ))
            .id();
        let mut switches = 0;
        let mut last = h[0];
        for frame in 0..200 {
            // 90 → 110 → 90 …, a slow sway across the switch at 100.
            let z = -(10.0 + 10.0 * (frame as f32 * 0.2).sin());
            world.get_mut::<CameraView>(camera).unwrap().eye = Vec3::new(0.0, 0.0, z);
            world.run_system_cached(select_mesh_lods).unwrap();
            let now = world.get::<Mesh>(e).unwrap().mesh;
            if now != last {
                switches += 1;
                last = now;
            }
        }
        // Each sway past 105 and back below 95 is two switches (about 6 sways in 200 frames).
        assert!((2..=14).contains(&switches), "{switches} switches");
        // Swaying only between 97 and 103 never switches.
        world.get_mut::<CameraView>(camera).unwrap().eye = Vec3::ZERO;
        world.run_system_cached(select_mesh_lods).unwrap();
        let before = world.get::<Mesh>(e).unwrap().mesh;
        for frame in 0..200 {
            let z = 90.0 - (100.0 + 3.0 * (frame as f32 * 0.5).sin());
            world.get_mut::<CameraView>(camera).unwrap().eye = Vec3::new(0.0, 0.0, z);
            world.run_system_cached(select_mesh_lods).unwrap();
            assert_eq!(world.get::<Mesh>(e).unwrap().mesh, before, "frame {frame}");
        }
    }

    #[test]
    fn the_mesh_is_written_only_when_the_level_changes() {
        let h = handles(3);
        let mut world = World::new();
        let camera = world.spawn((Camera::default(), CameraView::default())).id();
        let e = world
            .spawn((
                GlobalTransform::from(Transform::from_xyz(0.0, 0.0, 150.0)),
                Mesh::with_submesh(h[0], 2),
                lods(&h),
            ))
            .id();
        world.run_system_cached(select_mesh_lods).unwrap();
        world.clear_trackers();
        // Same distance: no write, so no change.
        world.run_system_cached(select_mesh_lods).unwrap();
        let changed = |w: &mut World| {
            w.query_filtered::<Entity, Changed<Mesh>>()
                .iter(w)
                .any(|x| x == e)
        };
        assert!(!changed(&mut world), "an unchanged level writes nothing");
        // The camera flies away: the coarsest level, the submesh kept.
        world.get_mut::<CameraView>(camera).unwrap().eye = Vec3::new(0.0, 0.0, -1000.0);
        world.clear_trackers();
        world.run_system_cached(select_mesh_lods).unwrap();
        assert!(changed(&mut world), "a new level is a change");
        assert_eq!(*world.get::<Mesh>(e).unwrap(), Mesh::with_submesh(h[2], 2));
    }
}
