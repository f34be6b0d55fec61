use bevy_ecs::{component::Component, resource::Resource};
use glam::{Mat4, Vec3};

/// A perspective camera. Put it on an entity with a
/// [`Transform`](crate::transform::Transform): the entity's world matrix places the eye.
///
/// Written by game code (field of view, clip planes) and by
/// [`camera_aspect_follows_viewport`](super::camera_aspect_follows_viewport) (aspect, from
/// [`ViewportSize`]). Read by [`update_camera_views`](super::update_camera_views).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(CameraView, crate::transform::Transform)]
pub struct Camera {
    /// Vertical field of view.
    pub fov_y_radians: f32,
    /// Near clip plane distance, > 0.
    pub near: f32,
    /// Far clip plane distance, > `near`.
    pub far: f32,
    /// Width / height of the render target.
    pub aspect: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            fov_y_radians: 60f32.to_radians(),
            near: 0.05,
            far: 5000.0,
            aspect: 16.0 / 9.0,
        }
    }
}

impl Camera {
    /// `clip_from_view`: left-handed, depth 0..1 (DirectX). Degenerate parameters (zero or
    /// negative aspect, planes out of order, a field of view outside (0, π)) are clamped to
    /// the nearest usable value instead of producing NaN.
    pub fn clip_from_view(&self) -> Mat4 {
        let fov = if self.fov_y_radians.is_finite() {
            self.fov_y_radians.clamp(1e-3, std::f32::consts::PI - 1e-3)
        } else {
            Camera::default().fov_y_radians
        };
        let aspect = if self.aspect.is_finite() && self.aspect > 0.0 {
            self.aspect
        } else {
            1.0
        };
        let near = if self.near.is_finite() && self.near > 0.0 {
            self.near
        } else {
            Camera::default().near
        };
        let far = if self.far.is_finite() && self.far > near {
            self.far
        } else {
            near * 2.0
        };
        glam::camera::lh::proj::directx::perspective(fov, aspect, near, far)
    }
}

/// A camera's matrices for this frame.
///
/// Written by [`update_camera_views`](super::update_camera_views) in `PostUpdate`, after
/// transform propagation; read by the renderer.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// The camera's world matrix (DXUT `GetWorldMatrix`).
    pub world_from_view: Mat4,
    /// Its inverse (DXUT `GetViewMatrix`).
    pub view_from_world: Mat4,
    /// The projection (DXUT `GetProjMatrix`).
    pub clip_from_view: Mat4,
    /// `clip_from_view × view_from_world`.
    pub clip_from_world: Mat4,
    /// The eye in world space (DXUT `GetEyePt`).
    pub eye: Vec3,
}

impl Default for CameraView {
    fn default() -> Self {
        let clip_from_view = Camera::default().clip_from_view();
        Self {
            world_from_view: Mat4::IDENTITY,
            view_from_world: Mat4::IDENTITY,
            clip_from_view,
            clip_from_world: clip_from_view,
            eye: Vec3::ZERO,
        }
    }
}

/// Size in pixels of the target the cameras render to. Written by the window layer on
/// resize and by headless capture; cameras take their aspect from it.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewportSize {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Default for ViewportSize {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
        }
    }
}

impl ViewportSize {
    /// Width / height, or `None` for a zero-sized (minimised) target.
    pub fn aspect(&self) -> Option<f32> {
        (self.width > 0 && self.height > 0).then(|| self.width as f32 / self.height as f32)
    }
}
