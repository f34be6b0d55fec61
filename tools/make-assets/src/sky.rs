//! The skybox: a starfield with a faint nebula, as the six faces of a cubemap.
//!
//! Every texel is painted from the direction it shows (`engine::assets::direction_from_face_uv`,
//! the same mapping the GPU samples with), never from its face coordinates: stars are points on
//! the sphere, splatted by their angular distance to each texel's direction onto every face they
//! reach, and the nebula is 3D noise of the direction. So the faces meet without seams.

use engine::assets::{CubeFace, direction_from_face_uv};
use glam::{Vec2, Vec3};
use image::RgbaImage;

use super::noise::{Rng, fbm3};

/// Side of each face, in texels.
pub const FACE_SIZE: u32 = 512;
/// The seed of the committed sky.
pub const SEED: u64 = 2026;
/// Stars on the whole sphere.
const STARS: u32 = 9000;

/// The six faces (in `CubeFace::ALL` order) painted for `seed`, `size`×`size` texels each, as
/// sRGB RGBA images (alpha 255).
pub fn faces(size: u32, seed: u64) -> [RgbaImage; 6] {
    let n = size as usize;
    // Linear RGB, per face.
    let mut light: Vec<Vec<Vec3>> = CubeFace::ALL
        .iter()
        .map(|&face| {
            (0..n * n)
                .map(|k| nebula(texel_direction(face, k % n, k / n, size), seed))
                .collect()
        })
        .collect();
    let mut rng = Rng::new(seed ^ 0x5EED_57A2);
    // Angular size of a texel at a face's centre.
    let texel = 2.0 / size as f32;
    for _ in 0..STARS {
        let star = random_direction(&mut rng);
        // Magnitudes: many faint stars, a few bright ones.
        let u = rng.f32();
        let brightness = 0.05 + 0.3 * u.powi(4) + 2.2 * u.powi(30);
        let color = star_color(rng.f32());
        let sigma = texel * (0.38 + 0.4 * brightness.min(1.0));
        let reach = 3.0 * sigma;
        for (face_index, &face) in CubeFace::ALL.iter().enumerate() {
            let Some(centre) = project(face, star) else {
                continue;
            };
            // Texels whose direction can be within `reach` of the star: a generous box (a
            // texel near a corner spans a third of the angle of one at the centre).
            let radius = (reach / texel * 3.0 + 1.0).ceil() as i32;
            let (ci, cj) = (
                (centre.x * size as f32).floor() as i32,
                (centre.y * size as f32).floor() as i32,
            );
            for j in (cj - radius).max(0)..(cj + radius + 1).min(size as i32) {
                for i in (ci - radius).max(0)..(ci + radius + 1).min(size as i32) {
                    let d = texel_direction(face, i as usize, j as usize, size);
                    // The chord: the angle for these tiny angles, without acos's rounding.
                    let angle = (d - star).length();
                    if angle > reach {
                        continue;
                    }
                    let w = (-(angle * angle) / (2.0 * sigma * sigma)).exp();
                    light[face_index][j as usize * n + i as usize] += color * (brightness * w);
                }
            }
        }
    }
    let images: Vec<RgbaImage> = light
        .iter()
        .map(|texels| {
            let mut img = RgbaImage::new(size, size);
            for (px, l) in img.pixels_mut().zip(texels) {
                px.0 = [encode(l.x), encode(l.y), encode(l.z), 255];
            }
            img
        })
        .collect();
    let [a, b, c, d, e, f] = <[RgbaImage; 6]>::try_from(images).unwrap_or_else(|_| {
        // `light` has one entry per face: six images.
        std::array::from_fn(|_| RgbaImage::new(size, size))
    });
    [a, b, c, d, e, f]
}

/// The direction texel `(i, j)` of `face` shows.
fn texel_direction(face: CubeFace, i: usize, j: usize, size: u32) -> Vec3 {
    let s = size as f32;
    direction_from_face_uv(face, Vec2::new((i as f32 + 0.5) / s, (j as f32 + 0.5) / s))
}

/// Where `direction` meets the plane of `face` (uv, possibly outside `[0, 1]`), when it is in
/// front of that face; the inverse of `direction_from_face_uv` extended past the face's edges.
fn project(face: CubeFace, direction: Vec3) -> Option<Vec2> {
    let axis = face.axis();
    let m = direction.dot(axis);
    if m < 0.3 {
        return None;
    }
    // The face's u and v axes, from the mapping itself: uv = (1, .5) and (.5, 1) lie at
    // 45° from the axis, so axis + U and axis + V have length √2.
    let u_axis =
        direction_from_face_uv(face, Vec2::new(1.0, 0.5)) * std::f32::consts::SQRT_2 - axis;
    let v_axis =
        direction_from_face_uv(face, Vec2::new(0.5, 1.0)) * std::f32::consts::SQRT_2 - axis;
    let p = direction / m;
    let (sc, tc) = (p.dot(u_axis), p.dot(v_axis));
    let uv = Vec2::new(sc + 1.0, tc + 1.0) * 0.5;
    (uv.x > -0.1 && uv.x < 1.1 && uv.y > -0.1 && uv.y < 1.1).then_some(uv)
}

/// A uniformly random unit vector.
fn random_direction(rng: &mut Rng) -> Vec3 {
    loop {
        let v = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let l = v.length_squared();
        if l > 1e-4 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

/// Star colours from hot blue-white through white and yellow to orange (linear RGB).
fn star_color(t: f32) -> Vec3 {
    let stops = [
        Vec3::new(0.62, 0.72, 1.0),
        Vec3::new(0.9, 0.93, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, 0.9, 0.72),
        Vec3::new(1.0, 0.72, 0.45),
    ];
    let x = t.clamp(0.0, 0.999) * (stops.len() - 1) as f32;
    let i = x.floor() as usize;
    stops[i].lerp(stops[(i + 1).min(stops.len() - 1)], x - i as f32)
}

/// The nebula's linear colour in `direction`: warped 3D noise of the direction, denser along a
/// tilted band (a galactic plane), dark elsewhere.
fn nebula(d: Vec3, seed: u64) -> Vec3 {
    let s = seed as u32;
    let warp = Vec3::new(
        fbm3(d * 1.6 + Vec3::splat(3.1), 3, s.wrapping_add(11)),
        fbm3(d * 1.6 + Vec3::splat(7.7), 3, s.wrapping_add(23)),
        fbm3(d * 1.6 + Vec3::splat(1.3), 3, s.wrapping_add(37)),
    );
    let density = fbm3(d * 2.4 + warp * 0.8, 5, s) * 0.5 + 0.5;
    let plane = Vec3::new(0.35, 1.0, -0.2).normalize();
    let h = d.dot(plane);
    let band = 0.25 + 0.75 * (-(h * h) / 0.08).exp();
    let cloud = ((density - 0.47) / 0.4).clamp(0.0, 1.0);
    let amount = cloud * cloud * band;
    if amount <= 0.0 {
        return Vec3::ZERO;
    }
    let hue = fbm3(d * 1.2 + Vec3::splat(5.0), 3, s.wrapping_add(51)) * 0.5 + 0.5;
    let violet = Vec3::new(0.30, 0.10, 0.45);
    let teal = Vec3::new(0.05, 0.22, 0.32);
    let rose = Vec3::new(0.40, 0.09, 0.14);
    let tint = if hue < 0.5 {
        violet.lerp(teal, hue * 2.0)
    } else {
        violet.lerp(rose, (hue - 0.5) * 2.0)
    };
    tint * (0.09 * amount)
}

/// Linear light to an sRGB byte.
fn encode(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let s = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_inverts_the_engine_mapping() {
        for face in CubeFace::ALL {
            let uv = Vec2::new(0.3, 0.8);
            let d = direction_from_face_uv(face, uv);
            let back = project(face, d).expect("in front of its own face");
            assert!((back - uv).abs().max_element() < 1e-4, "{face:?}: {back}");
        }
    }

    /// The nebula is a function of the direction: neighbouring texels across every face edge
    /// differ about as little as neighbours inside a face.
    #[test]
    fn the_faces_meet_without_seams() {
        let size = 64;
        let faces = faces(size, SEED);
        let px = |face: CubeFace, u: f32, v: f32| {
            let d = direction_from_face_uv(face, Vec2::new(u, v));
            nebula(d, SEED)
        };
        let h = 0.5 / size as f32;
        let mut worst: f32 = 0.0;
        for k in 1..size {
            let t = k as f32 / size as f32;
            // +Z | +X, +Z | +Y, -X | +Z: the texel centres on both sides of each edge.
            worst = worst.max(
                (px(CubeFace::PosZ, 1.0 - h, t) - px(CubeFace::PosX, h, t))
                    .abs()
                    .max_element(),
            );
            worst = worst.max(
                (px(CubeFace::PosZ, t, h) - px(CubeFace::PosY, t, 1.0 - h))
                    .abs()
                    .max_element(),
            );
            worst = worst.max(
                (px(CubeFace::NegX, 1.0 - h, t) - px(CubeFace::PosZ, h, t))
                    .abs()
                    .max_element(),
            );
        }
        assert!(worst < 0.01, "nebula jumps by {worst} across an edge");
        assert_eq!(faces.len(), 6);
        assert!(faces.iter().all(|f| f.dimensions() == (size, size)));
    }

    #[test]
    fn there_are_stars_and_mostly_black_sky() {
        let faces = faces(FACE_SIZE, SEED);
        let texels: Vec<&image::Rgba<u8>> = faces.iter().flat_map(|f| f.pixels()).collect();
        let bright = texels.iter().filter(|p| p.0[0] > 200).count();
        let dark = texels
            .iter()
            .filter(|p| p.0[..3].iter().all(|&c| c < 64))
            .count();
        assert!(bright > 200, "only {bright} bright star texels");
        assert!(
            dark * 10 > texels.len() * 9,
            "only {dark} of {} texels are dark",
            texels.len()
        );
    }

    #[test]
    fn the_same_seed_paints_the_same_sky() {
        assert!(faces(32, 7) == faces(32, 7));
        assert!(faces(32, 7) != faces(32, 8));
    }
}
