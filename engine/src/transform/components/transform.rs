use super::GlobalTransform;
use bevy_ecs::component::Component;
use glam::{Affine3A, EulerRot, Mat3, Mat4, Quat, Vec3};

/// Position, rotation and scale of an entity relative to its parent (or to the world, for a
/// root).
///
/// Written by game code (in `Update`); read by
/// [`propagate_transforms`](crate::transform::propagate_transforms) in `PostUpdate`, which
/// writes the [`GlobalTransform`] that every `Transform` requires.
///
/// The matrix is `T · R · S` for column vectors: a point is scaled, then rotated, then
/// translated. Engine space is left-handed, +Y up, +Z forward.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(GlobalTransform)]
pub struct Transform {
    /// Position relative to the parent.
    pub translation: Vec3,
    /// Orientation relative to the parent.
    pub rotation: Quat,
    /// Scale along the local axes.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// No translation, rotation or scale.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A translation.
    pub const fn from_xyz(x: f32, y: f32, z: f32) -> Self {
        Self::from_translation(Vec3::new(x, y, z))
    }

    /// A translation.
    pub const fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A rotation.
    pub const fn from_rotation(rotation: Quat) -> Self {
        Self {
            rotation,
            ..Self::IDENTITY
        }
    }

    /// A scale.
    pub const fn from_scale(scale: Vec3) -> Self {
        Self {
            scale,
            ..Self::IDENTITY
        }
    }

    /// Decomposes an affine matrix (scale must be non-zero for an exact round trip).
    pub fn from_matrix(matrix: Mat4) -> Self {
        let (scale, rotation, translation) = matrix.to_scale_rotation_translation();
        Self {
            translation,
            rotation,
            scale,
        }
    }

    /// This transform with another translation.
    #[must_use]
    pub const fn with_translation(mut self, translation: Vec3) -> Self {
        self.translation = translation;
        self
    }

    /// This transform with another rotation.
    #[must_use]
    pub const fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// This transform with another scale.
    #[must_use]
    pub const fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    /// The local-to-parent matrix, `T · R · S`.
    #[inline]
    pub fn to_matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// The local-to-parent matrix as an affine transform, `T · R · S`.
    #[inline]
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Local +Z (forward, in this left-handed engine) in parent space.
    #[inline]
    pub fn forward(&self) -> Vec3 {
        self.rotation * Vec3::Z
    }

    /// Local +X (right) in parent space.
    #[inline]
    pub fn right(&self) -> Vec3 {
        self.rotation * Vec3::X
    }

    /// Local +Y (up) in parent space.
    #[inline]
    pub fn up(&self) -> Vec3 {
        self.rotation * Vec3::Y
    }

    /// Rotates so that local +Z points along `direction` with local +Y as close to `up` as
    /// possible. Leaves the rotation unchanged when either is zero or they are parallel.
    pub fn look_to(&mut self, direction: Vec3, up: Vec3) {
        let forward = direction.normalize_or_zero();
        let right = up.cross(forward).normalize_or_zero();
        if forward == Vec3::ZERO || right == Vec3::ZERO {
            return;
        }
        let up = forward.cross(right);
        self.rotation = Quat::from_mat3(&Mat3::from_cols(right, up, forward));
    }

    /// Sets the rotation from yaw (about +Y) then pitch (about local +X), in radians.
    pub fn set_yaw_pitch(&mut self, yaw_radians: f32, pitch_radians: f32) {
        self.rotation = Quat::from_euler(EulerRot::YXZ, yaw_radians, pitch_radians, 0.0);
    }

    /// Rotates about the parent's +Y axis.
    pub fn rotate_y(&mut self, angle_radians: f32) {
        self.rotation = Quat::from_rotation_y(angle_radians) * self.rotation;
    }

    /// Rotates about the local +X axis (pitch).
    pub fn rotate_local_x(&mut self, angle_radians: f32) {
        self.rotation *= Quat::from_rotation_x(angle_radians);
    }

    /// This transform applied to a point.
    #[inline]
    pub fn transform_point(&self, point: Vec3) -> Vec3 {
        self.translation + self.rotation * (self.scale * point)
    }

    /// `parent × self`: this transform expressed in the parent's parent space.
    pub fn to_global(&self, parent: &GlobalTransform) -> GlobalTransform {
        GlobalTransform::from_affine(parent.affine() * self.to_affine())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    #[test]
    fn matrix_is_translation_times_rotation_times_scale() {
        let t = Transform::from_xyz(1.0, 2.0, 3.0)
            .with_rotation(Quat::from_rotation_y(FRAC_PI_2))
            .with_scale(Vec3::new(2.0, 3.0, 4.0));
        let expected = Mat4::from_translation(t.translation)
            * Mat4::from_quat(t.rotation)
            * Mat4::from_scale(t.scale);
        assert!(t.to_matrix().abs_diff_eq(expected, 1e-6), "T·R·S");
        let p = Vec3::new(1.0, 1.0, 1.0);
        assert!(
            t.to_matrix()
                .transform_point3(p)
                .abs_diff_eq(t.transform_point(p), 1e-5)
        );
    }

    #[test]
    fn forward_is_plus_z_and_look_to_points_it() {
        assert_eq!(Transform::IDENTITY.forward(), Vec3::Z);
        let mut t = Transform::IDENTITY;
        t.look_to(Vec3::X, Vec3::Y);
        assert!(t.forward().abs_diff_eq(Vec3::X, 1e-6));
        assert!(t.up().abs_diff_eq(Vec3::Y, 1e-6));
        // Left-handed: looking along +X, right is -Z.
        assert!(t.right().abs_diff_eq(-Vec3::Z, 1e-6));
    }
}
