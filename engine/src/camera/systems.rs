//! Camera systems.
use super::{Camera, CameraView, ViewportSize};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;

/// Sets every camera's aspect from [`ViewportSize`] when the size changes or a camera is
/// added. A zero-sized (minimised) target leaves the aspect as it was.
///
/// **Reads** [`ViewportSize`]. **Writes** [`Camera::aspect`]. Runs before
/// [`update_camera_views`].
pub fn camera_aspect_follows_viewport(
    viewport: Option<Res<ViewportSize>>,
    mut cameras: Query<(&mut Camera, Ref<CameraView>)>,
) {
    let Some(viewport) = viewport else { return };
    let Some(aspect) = viewport.aspect() else {
        return;
    };
    for (mut camera, view) in &mut cameras {
        if (viewport.is_changed() || view.is_added()) && camera.aspect != aspect {
            camera.aspect = aspect;
        }
    }
}

/// Computes each camera's [`CameraView`] from its [`GlobalTransform`] and [`Camera`].
///
/// **Reads** `Camera`, `GlobalTransform`. **Writes** `CameraView`. Runs in `PostUpdate`
/// after transform propagation, so the view matches this frame's camera position.
pub fn update_camera_views(mut cameras: Query<(&Camera, &GlobalTransform, &mut CameraView)>) {
    for (camera, global, mut view) in &mut cameras {
        let world_from_view = global.to_matrix();
        let view_from_world = global.affine().inverse();
        let view_from_world = if view_from_world.is_finite() {
            glam::Mat4::from(view_from_world)
        } else {
            // A zero-scaled camera has no inverse; keep last frame's view.
            view.view_from_world
        };
        let clip_from_view = camera.clip_from_view();
        *view = CameraView {
            world_from_view,
            view_from_world,
            clip_from_view,
            clip_from_world: clip_from_view * view_from_world,
            eye: global.translation(),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        app::App,
        camera::CameraPlugin,
        transform::{Transform, TransformPlugin},
    };
    use glam::{Quat, Vec3, Vec4};

    fn app() -> App {
        let mut app = App::new();
        app.add_plugins((TransformPlugin, CameraPlugin));
        app
    }

    #[test]
    fn point_ahead_projects_to_centre_with_depth_in_zero_to_one() {
        let mut app = app();
        let cam = app
            .world_mut()
            .spawn((Camera::default(), Transform::from_xyz(0.0, 0.0, -10.0)))
            .id();
        app.update();
        let view = *app.world().get::<CameraView>(cam).unwrap();
        let clip = view.clip_from_world * Vec4::new(0.0, 0.0, 0.0, 1.0);
        let ndc = clip.truncate() / clip.w;
        assert!(
            ndc.x.abs() < 1e-6 && ndc.y.abs() < 1e-6,
            "centre, got {ndc}"
        );
        assert!(ndc.z > 0.0 && ndc.z < 1.0, "depth in (0,1), got {}", ndc.z);
        let near = Camera::default().near;
        let at_near = view.clip_from_view * Vec4::new(0.0, 0.0, near, 1.0);
        assert!(
            (at_near.z / at_near.w).abs() < 1e-6,
            "near plane maps to depth 0"
        );
        // +X is right and +Y is up on screen.
        let right = view.clip_from_world * Vec4::new(1.0, 1.0, 0.0, 1.0);
        assert!(
            right.x > 0.0 && right.y > 0.0,
            "left-handed, +Y up: {right}"
        );
    }

    #[test]
    fn view_is_inverse_of_camera_world_and_eye_is_its_position() {
        let mut app = app();
        let t = Transform::from_xyz(3.0, 4.0, 5.0).with_rotation(Quat::from_rotation_y(1.0));
        let cam = app.world_mut().spawn((Camera::default(), t)).id();
        app.update();
        let view = *app.world().get::<CameraView>(cam).unwrap();
        assert!(
            (view.view_from_world * view.world_from_view).abs_diff_eq(glam::Mat4::IDENTITY, 1e-5)
        );
        assert!(view.eye.abs_diff_eq(Vec3::new(3.0, 4.0, 5.0), 1e-6));
    }

    #[test]
    fn aspect_follows_the_viewport_and_ignores_zero_size() {
        let mut app = app();
        let cam = app.world_mut().spawn(Camera::default()).id();
        app.insert_resource(ViewportSize {
            width: 800,
            height: 200,
        });
        app.update();
        assert_eq!(app.world().get::<Camera>(cam).unwrap().aspect, 4.0);
        app.insert_resource(ViewportSize {
            width: 0,
            height: 0,
        });
        app.update();
        assert_eq!(
            app.world().get::<Camera>(cam).unwrap().aspect,
            4.0,
            "minimised keeps the last aspect"
        );
    }

    #[test]
    fn degenerate_parameters_give_a_finite_projection() {
        let camera = Camera {
            fov_y_radians: 0.0,
            near: -1.0,
            far: f32::NAN,
            aspect: 0.0,
        };
        assert!(camera.clip_from_view().is_finite());
    }
}
