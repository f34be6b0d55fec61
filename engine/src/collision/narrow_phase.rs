//! The exact test of one pair: two spheres, each moving in a straight line over the step.
use glam::Vec3;

/// Where and when two swept spheres first touch within a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The point between the two surfaces at first contact: the midpoint of `a`'s surface
    /// point nearest `b` and `b`'s surface point nearest `a` (the contact point when they just
    /// touch, the middle of the overlap when they start the step overlapping).
    pub point: Vec3,
    /// Unit vector from `a`'s centre towards `b`'s centre at first contact. When the centres
    /// coincide it is the direction of `b`'s motion relative to `a`, or +Y if there is none.
    pub normal: Vec3,
    /// First contact as a fraction of the step, in `0.0..=1.0`; `0.0` when the spheres already
    /// overlap (or touch) at the start of the step.
    pub time_of_impact: f32,
}

/// Whether, and when, sphere `a` (radius `radius_a`, centre moving from `a_start` to `a_end`
/// over the step) and sphere `b` touch.
///
/// Both centres move linearly in the step's time `t` in `0..=1`. In `a`'s frame, `b`'s centre
/// moves along the segment `d(t) = (b_start - a_start) + t·v` with `v` the relative motion, and
/// the pair touches when that segment comes within `radius_a + radius_b` of the origin: the test
/// of a capsule (the relative motion segment, swept by the combined radius) against a point.
/// This is continuous, so a fast, small projectile cannot pass through a target between two
/// steps, and it is exact for two movers (it is not the same as testing each sphere's capsule
/// against the other's end position). Touching (distance equal to the sum of the radii) is a
/// contact.
///
/// Inputs are assumed finite with non-negative radii (the broad phase drops other bodies).
pub fn swept_spheres(
    a_start: Vec3,
    a_end: Vec3,
    radius_a: f32,
    b_start: Vec3,
    b_end: Vec3,
    radius_b: f32,
) -> Option<Hit> {
    let reach = radius_a + radius_b;
    let d0 = b_start - a_start;
    let v = (b_end - b_start) - (a_end - a_start);
    // |d(t)|² - R² = a t² + 2 hb t + c.
    let c = d0.length_squared() - reach * reach;
    let t = if c <= 0.0 {
        0.0
    } else {
        let hb = d0.dot(v);
        if hb >= 0.0 {
            // Separated and not closing in.
            return None;
        }
        let a = v.length_squared();
        // hb² - a c, written without cancellation (Lagrange's identity): a R² - |d0 × v|².
        let disc = a * reach * reach - d0.cross(v).length_squared();
        if disc < 0.0 {
            return None;
        }
        // The smaller root, in the form that does not cancel: c / (-hb + √disc).
        let t = c / (-hb + disc.sqrt());
        // NaN only from overflowing coordinates: no contact then either.
        if t.is_nan() || t > 1.0 {
            return None;
        }
        t
    };
    let pa = a_start + (a_end - a_start) * t;
    let pb = b_start + (b_end - b_start) * t;
    let normal = (pb - pa)
        .try_normalize()
        .or_else(|| v.try_normalize())
        .unwrap_or(Vec3::Y);
    let point = ((pa + normal * radius_a) + (pb - normal * radius_b)) * 0.5;
    Some(Hit {
        point,
        normal,
        time_of_impact: t,
    })
}

/// Whether two resting spheres overlap or touch: [`swept_spheres`] with no motion.
pub fn spheres(a: Vec3, radius_a: f32, b: Vec3, radius_b: f32) -> Option<Hit> {
    swept_spheres(a, a, radius_a, b, b, radius_b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_spheres_collide_at_the_touching_point() {
        let hit = spheres(Vec3::ZERO, 1.0, Vec3::new(2.0, 0.0, 0.0), 1.0)
            .expect("spheres whose surfaces touch are in contact");
        assert_eq!(hit.time_of_impact, 0.0);
        assert_eq!(hit.normal, Vec3::X, "normal points from a to b");
        assert_eq!(hit.point, Vec3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn separated_spheres_do_not_collide() {
        assert_eq!(
            spheres(Vec3::ZERO, 1.0, Vec3::new(0.0, 2.01, 0.0), 1.0),
            None,
            "a 0.01 gap is no contact"
        );
        assert_eq!(
            spheres(Vec3::ZERO, 0.5, Vec3::new(0.0, 0.0, -3.0), 2.0),
            None
        );
    }

    #[test]
    fn contained_sphere_collides_at_once() {
        let hit = spheres(Vec3::ZERO, 5.0, Vec3::new(0.0, 0.0, 1.0), 0.5)
            .expect("a sphere inside another overlaps it");
        assert_eq!(hit.time_of_impact, 0.0);
        assert_eq!(hit.normal, Vec3::Z);
        // Midpoint of a's surface point (0,0,5) and b's far side (0,0,0.5).
        assert_eq!(hit.point, Vec3::new(0.0, 0.0, 2.75));
    }

    #[test]
    fn concentric_spheres_get_a_unit_normal() {
        let hit = spheres(Vec3::ONE, 1.0, Vec3::ONE, 0.25).expect("concentric spheres overlap");
        assert!((hit.normal.length() - 1.0).abs() < 1e-6, "{hit:?}");
        assert!(hit.point.is_finite());
    }

    #[test]
    fn sphere_moving_through_another_reports_the_entry_time() {
        // b at x = 10, a flies from x = 0 to x = 20: contact when the centres are 1.5 apart,
        // at x = 8.5, which is 0.425 of the step.
        let hit = swept_spheres(
            Vec3::ZERO,
            Vec3::new(20.0, 0.0, 0.0),
            0.5,
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            1.0,
        )
        .expect("the path crosses the target");
        assert!((hit.time_of_impact - 0.425).abs() < 1e-6, "{hit:?}");
        assert_eq!(hit.normal, Vec3::X);
        assert!(
            (hit.point - Vec3::new(9.0, 0.0, 0.0)).length() < 1e-5,
            "{hit:?}"
        );
    }

    #[test]
    fn both_movers_are_tested_in_relative_motion() {
        // Head-on: a goes +X by 4, b goes -X by 4, starting 10 apart with radii 1: they touch
        // when 2 apart, after 8 of relative motion: t = 1.0.
        let hit = swept_spheres(
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            1.0,
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(6.0, 0.0, 0.0),
            1.0,
        )
        .expect("they meet exactly at the end of the step");
        assert!((hit.time_of_impact - 1.0).abs() < 1e-6);
        // Parallel movers in the same direction never meet, although each one's path crosses
        // the other's start.
        assert_eq!(
            swept_spheres(
                Vec3::ZERO,
                Vec3::new(10.0, 0.0, 0.0),
                0.5,
                Vec3::new(3.0, 0.0, 0.0),
                Vec3::new(13.0, 0.0, 0.0),
                0.5,
            ),
            None
        );
    }

    #[test]
    fn moving_apart_or_falling_short_is_no_contact() {
        let receding = swept_spheres(
            Vec3::ZERO,
            Vec3::new(-5.0, 0.0, 0.0),
            1.0,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            1.0,
        );
        assert_eq!(receding, None);
        let short = swept_spheres(
            Vec3::ZERO,
            Vec3::new(0.9, 0.0, 0.0),
            1.0,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            1.0,
        );
        assert_eq!(short, None, "stops 0.1 short of touching");
    }
}
