use super::Transform;
use bevy_ecs::component::Component;
use glam::{Affine3A, Mat3, Mat3A, Mat4, Vec3};

/// The world matrix of an entity: its [`Transform`] composed with all of its ancestors'.
///
/// Written only by [`propagate_transforms`](crate::transform::propagate_transforms) in
/// `PostUpdate` (in [`TransformSystems::Propagate`](crate::transform::TransformSystems));
/// read by the camera and the renderer. Writes from elsewhere are overwritten the next time
/// the entity or an ancestor changes.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct GlobalTransform(Affine3A);

impl Default for GlobalTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<Transform> for GlobalTransform {
    fn from(transform: Transform) -> Self {
        Self(transform.to_affine())
    }
}

impl GlobalTransform {
    /// The identity.
    pub const IDENTITY: Self = Self(Affine3A::IDENTITY);

    /// From an affine matrix.
    #[inline]
    pub const fn from_affine(affine: Affine3A) -> Self {
        Self(affine)
    }

    /// From a matrix whose last row is (0, 0, 0, 1).
    pub fn from_matrix(matrix: Mat4) -> Self {
        Self(Affine3A::from_mat4(matrix))
    }

    /// A translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Self(Affine3A::from_translation(translation))
    }

    /// The world matrix (`world_from_local`).
    #[inline]
    pub fn to_matrix(&self) -> Mat4 {
        Mat4::from(self.0)
    }

    /// The world matrix as an affine transform.
    #[inline]
    pub fn affine(&self) -> Affine3A {
        self.0
    }

    /// The world-space position of the local origin.
    #[inline]
    pub fn translation(&self) -> Vec3 {
        self.0.translation.into()
    }

    /// Local +Z in world space (not normalised when scaled).
    #[inline]
    pub fn forward(&self) -> Vec3 {
        self.0.matrix3.z_axis.into()
    }

    /// `self × local`.
    #[inline]
    pub fn mul_transform(&self, local: &Transform) -> Self {
        Self(self.0 * local.to_affine())
    }

    /// The matrix that takes local normals to world normals: the inverse-transpose of the
    /// upper 3×3.
    ///
    /// Never NaN. When the 3×3 is singular (a zero scale) or not finite, the inverse does not
    /// exist; the fallback is then the cofactor matrix scaled to a largest element of 1 — it
    /// still maps the normals of the faces that keep an area (those of a squashed axis) to
    /// the right direction — or the identity when even that is zero or not finite.
    pub fn normal_matrix(&self) -> Mat3 {
        Mat3::from(self.normal_matrix3a())
    }

    /// [`Self::normal_matrix`] with 16-byte columns (no unaligned reloads of 12-byte columns
    /// on the way).
    #[inline]
    pub(crate) fn normal_matrix3a(&self) -> Mat3A {
        let m = self.0.matrix3;
        let (cofactor, det) = cofactor_and_determinant(m);
        // The usual case, in f32: with the product of the squared axis lengths between 1e-12
        // and 1e12, `det² > 1e-24·|x|²|y|²|z|²` (the invertibility test of the f64 path,
        // squared) can neither overflow nor underflow and the inverse is finite. NaN fails
        // the range test and takes the other path.
        let product =
            m.x_axis.length_squared() * m.y_axis.length_squared() * m.z_axis.length_squared();
        if (1e-12..=1e12).contains(&product) && det * det > 1e-24 * product {
            return cofactor * (1.0 / det);
        }
        normal_matrix_of_unusual(cofactor, det, m)
    }

    /// The length of the longest of the three axes: how much the world matrix scales a
    /// sphere's radius at most (bounds for culling, distances for level of detail).
    #[inline]
    pub fn max_scale(&self) -> f32 {
        let m = self.0.matrix3;
        m.x_axis
            .length_squared()
            .max(m.y_axis.length_squared())
            .max(m.z_axis.length_squared())
            .sqrt()
    }

    /// `true` when the world matrix mirrors (negative determinant): triangle winding flips.
    pub fn is_mirrored(&self) -> bool {
        self.0.matrix3.determinant() < 0.0
    }
}

/// The cofactor matrix of `m` and its determinant. The inverse-transpose is the cofactor
/// matrix over the determinant: one set of cross products serves the determinant, the
/// inverse and the fallback (the renderer's vertex shader does the same, see
/// `normal_matrix` in `shaders/phong.wgsl`).
#[inline]
fn cofactor_and_determinant(m: Mat3A) -> (Mat3A, f32) {
    let cofactor = Mat3A::from_cols(
        m.y_axis.cross(m.z_axis),
        m.z_axis.cross(m.x_axis),
        m.x_axis.cross(m.y_axis),
    );
    (cofactor, m.x_axis.dot(cofactor.x_axis))
}

/// [`GlobalTransform::normal_matrix3a`] for very large, very small, singular or non-finite
/// axes: the test in f64, then the fallbacks.
#[cold]
#[inline(never)]
fn normal_matrix_of_unusual(cofactor: Mat3A, det: f32, m: Mat3A) -> Mat3A {
    // |x|·|y|·|z| in f64, where the product of squares cannot overflow.
    let scale = (f64::from(m.x_axis.length_squared())
        * f64::from(m.y_axis.length_squared())
        * f64::from(m.z_axis.length_squared()))
    .sqrt();
    if det.is_finite() && scale.is_finite() && f64::from(det.abs()) > 1e-12 * scale && scale > 0.0 {
        let n = cofactor * (1.0 / det);
        if n.is_finite() {
            return n;
        }
    }
    let largest = cofactor
        .to_cols_array()
        .iter()
        .fold(0.0f32, |acc, v| acc.max(v.abs()));
    if largest.is_finite() && largest > 0.0 {
        let n = cofactor * (1.0 / largest);
        if n.is_finite() {
            return n;
        }
    }
    Mat3A::IDENTITY
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn normal_matrix_is_inverse_transpose_under_non_uniform_scale() {
        let g = GlobalTransform::from(
            Transform::from_rotation(Quat::from_rotation_z(0.7))
                .with_scale(Vec3::new(1.0, 4.0, 0.5)),
        );
        let m = Mat3::from(g.affine().matrix3);
        assert!(g.normal_matrix().abs_diff_eq(m.inverse().transpose(), 1e-5));
        // A normal stays perpendicular to a transformed tangent.
        let (tangent, normal) = (Vec3::new(1.0, 1.0, 0.0), Vec3::new(1.0, -1.0, 0.0));
        let dot = (m * tangent).dot(g.normal_matrix() * normal);
        assert!(
            dot.abs() < 1e-5,
            "normal perpendicular after transform, dot = {dot}"
        );
    }

    #[test]
    fn the_f32_path_gives_what_the_f64_path_gives() {
        let mut taken = 0;
        for i in 0..2000u32 {
            let f = i as f32;
            let scale = Vec3::new(
                10f32.powf((f * 0.37).sin() * 3.5),
                10f32.powf((f * 0.71).cos() * 3.5),
                10f32.powf((f * 1.13).sin() * 3.5) * if i % 3 == 0 { -1.0 } else { 1.0 },
            );
            let g = GlobalTransform::from(
                Transform::from_rotation(Quat::from_euler(
                    glam::EulerRot::YXZ,
                    f * 0.3,
                    f * 0.7,
                    f * 1.1,
                ))
                .with_scale(scale),
            );
            let m = g.affine().matrix3;
            let (cofactor, det) = cofactor_and_determinant(m);
            let product =
                m.x_axis.length_squared() * m.y_axis.length_squared() * m.z_axis.length_squared();
            if (1e-12..=1e12).contains(&product) {
                taken += 1;
            }
            assert_eq!(
                g.normal_matrix3a(),
                normal_matrix_of_unusual(cofactor, det, m),
                "scale {scale}"
            );
        }
        // Both paths were exercised.
        assert!(taken > 500 && taken < 2000, "{taken} took the f32 path");
    }

    #[test]
    fn normal_matrix_of_zero_scale_is_finite() {
        for scale in [Vec3::ZERO, Vec3::new(0.0, 1.0, 1.0), Vec3::splat(f32::NAN)] {
            let g = GlobalTransform::from(Transform::from_scale(scale));
            assert!(g.normal_matrix().is_finite(), "scale {scale}: no NaN");
        }
        let flat = GlobalTransform::from(Transform::from_scale(Vec3::new(0.0, 1.0, 1.0)));
        let n = (flat.normal_matrix() * Vec3::X).normalize();
        assert!(
            n.abs_diff_eq(Vec3::X, 1e-6),
            "a squashed axis keeps its face normal"
        );
    }
}
