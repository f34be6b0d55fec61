//! [`Ground`] (the height query for systems), [`keep_cameras_above_terrain`] and their tests.
use super::components::{Terrain, TerrainClearance};
use super::data::TerrainData;
use crate::assets::Assets;
use crate::flight::{FlightSettings, FlightState};
use crate::transform::Transform;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;

/// The ground under a point, for any system: every [`Terrain`] entity placed by its
/// [`Transform`]'s translation, with its data from [`Assets<TerrainData>`]. Reads only.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use engine::terrain::{Ground, Terrain};
/// use engine::transform::Transform;
///
/// #[derive(Component)]
/// struct Ship;
///
/// fn land(ground: Ground, mut ships: Query<&mut Transform, (With<Ship>, Without<Terrain>)>) {
///     for mut t in &mut ships {
///         if let Some(h) = ground.height_at(t.translation.x, t.translation.z) {
///             t.translation.y = t.translation.y.max(h + 1.0);
///         }
///     }
/// }
///
/// let mut schedule = Schedule::default();
/// schedule.add_systems(land);
/// schedule.run(&mut World::new());
/// ```
/// A system that also writes `Transform` must keep its query off the terrain entities
/// (`Without<Terrain>`), as above.
#[derive(SystemParam)]
pub struct Ground<'w, 's> {
    assets: Option<Res<'w, Assets<TerrainData>>>,
    terrains: Query<'w, 's, (&'static Terrain, &'static Transform)>,
}

/// A flying camera's transform and, when it has one, its flight state.
type FlyingCamera = (&'static mut Transform, Option<&'static mut FlightState>);

impl std::fmt::Debug for Ground<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ground")
            .field("terrains", &self.terrains.iter().len())
            .field("loaded", &self.assets.is_some())
            .finish()
    }
}

impl Ground<'_, '_> {
    /// World height of the highest terrain surface at world (x, z), bilinear over the samples
    /// exactly as the terrain's vertex shader computes it; `None` where no terrain lies under
    /// the point (or none is loaded).
    pub fn height_at(&self, x: f32, z: f32) -> Option<f32> {
        let assets = self.assets.as_deref()?;
        self.terrains
            .iter()
            .filter_map(|(t, at)| t.height_at(assets, at.translation, x, z))
            .reduce(f32::max)
    }
}

/// Lifts every flying camera (an entity with [`FlightSettings`]) that is less than
/// [`TerrainClearance`] above a terrain's surface back to that clearance, and stops its
/// downward velocity. Reads [`Terrain`], its [`Transform`] and [`Assets<TerrainData>`];
/// writes the cameras' `Transform` (and [`FlightState`] velocity). Runs in `Update` after
/// [`FlightSystems::Fly`](crate::flight::FlightSystems), so the camera drawn this frame is
/// never under the ground.
pub fn keep_cameras_above_terrain(
    clearance: Option<Res<TerrainClearance>>,
    ground: Ground,
    mut cameras: Query<FlyingCamera, (With<FlightSettings>, Without<Terrain>)>,
) {
    let clearance = clearance.map_or(TerrainClearance::default().0, |c| c.0);
    for (mut transform, state) in &mut cameras {
        let p = transform.translation;
        let Some(ground) = ground.height_at(p.x, p.z) else {
            continue;
        };
        if p.y < ground + clearance {
            transform.translation.y = ground + clearance;
            if let Some(mut state) = state
                && state.velocity.y < 0.0
            {
                state.velocity.y = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::App;
    use crate::flight::FlightPlugin;
    use crate::input::{ButtonInput, InputPlugin, KeyCode};
    use crate::terrain::TerrainPlugin;
    use glam::Vec3;

    fn app_with_terrain() -> (App, Entity) {
        let mut app = App::new();
        app.add_plugins(InputPlugin)
            .add_plugins(FlightPlugin)
            .add_plugins(TerrainPlugin);
        // A slope rising along +X: height = (x + 50) over a 100-wide field, scale 10.
        let data = TerrainData::from_fn(65, 100.0, 10.0, |x, _| (x + 50.0) / 100.0).expect("field");
        let handle = app
            .world_mut()
            .resource_mut::<Assets<TerrainData>>()
            .add(data);
        app.world_mut().spawn((
            Terrain::new(handle),
            Transform::from_translation(Vec3::new(0.0, -5.0, 0.0)),
        ));
        let camera = app
            .world_mut()
            .spawn((
                FlightSettings::default(),
                Transform::from_translation(Vec3::new(25.0, 0.0, 0.0)),
            ))
            .id();
        (app, camera)
    }

    #[test]
    fn a_camera_below_the_ground_is_lifted_to_the_clearance_in_the_same_frame() {
        let (mut app, camera) = app_with_terrain();
        app.update();
        let y = app
            .world()
            .get::<Transform>(camera)
            .expect("camera")
            .translation
            .y;
        // Ground at x = 25: -5 + 0.75 · 10 = 2.5; clearance 2.
        assert!((y - 4.5).abs() < 1e-4, "camera at {y}, expected 4.5");
    }

    #[test]
    fn flying_down_into_the_ground_stops_at_the_clearance() {
        let (mut app, camera) = app_with_terrain();
        app.world_mut().insert_resource(TerrainClearance(3.0));
        app.world_mut()
            .get_mut::<Transform>(camera)
            .expect("camera")
            .translation
            .y = 50.0;
        for _ in 0..200 {
            app.world_mut()
                .resource_mut::<ButtonInput<KeyCode>>()
                .press(KeyCode::Q);
            app.update();
            let y = app
                .world()
                .get::<Transform>(camera)
                .expect("camera")
                .translation
                .y;
            assert!(
                y >= 2.5 + 3.0 - 1e-4,
                "the camera went under the clearance: {y}"
            );
        }
    }

    #[test]
    fn cameras_outside_the_field_are_left_alone() {
        let (mut app, camera) = app_with_terrain();
        app.world_mut()
            .get_mut::<Transform>(camera)
            .expect("camera")
            .translation = Vec3::new(500.0, -100.0, 0.0);
        app.update();
        let y = app
            .world()
            .get::<Transform>(camera)
            .expect("camera")
            .translation
            .y;
        assert_eq!(y, -100.0);
    }
}
