//! Seeded heightfield generation: a diamond-square heightfield of (2^n + 1)² samples, and the
//! normal and colour maps made from it, in the terrain file format's sample layout and texture
//! coordinates (sample `(i, j)` at column `i` along +X and row `j` along +Z; a map's texture
//! coordinates span the whole field, `v = 0` at row 0).
//!
//! CPU only, no GPU types: the asset tool writes what this makes, and tests and benches call it
//! directly. Everything is deterministic: the same settings give the same bits on every run (one
//! seeded PRNG drawn in a fixed order, no hashing containers, no threads).
//!
//! ```
//! use engine::terrain::generate::{HeightfieldSettings, diamond_square, normal_map};
//! let field = diamond_square(&HeightfieldSettings { exponent: 5, ..Default::default() })?;
//! assert_eq!(field.side, 33);
//! let normals = normal_map(&field, 4096.0, 400.0, 32);
//! assert_eq!(normals.len(), 32 * 32);
//! # Ok::<(), engine::terrain::generate::GenerateError>(())
//! ```

use crate::rng::{Rng, lattice};

/// The largest exponent `n` [`diamond_square`] accepts: 8193² samples (256 MiB of `f32`).
pub const MAX_EXPONENT: u32 = 13;

/// How [`diamond_square`] builds a heightfield.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightfieldSettings {
    /// `n`: the field has `2^n + 1` samples along each side (10 → 1025²). `1..=13`.
    pub exponent: u32,
    /// Seed of the random displacements; the same seed gives the same field, bit for bit.
    pub seed: u64,
    /// Factor by which the random displacement shrinks from one level to the next (halving of
    /// the step), in `(0, 1]`: about 0.5 gives smooth rolling ground, 0.7 and above jagged ground.
    pub roughness: f32,
    /// Number of 3×3 binomial (Gaussian) smoothing passes after generation; they remove the
    /// sample-scale creases diamond-square leaves along its square edges. 0 for none.
    pub smoothing: u32,
}

impl Default for HeightfieldSettings {
    /// 1025² samples, seed 1, roughness 0.55, two smoothing passes.
    fn default() -> Self {
        Self {
            exponent: 10,
            seed: 1,
            roughness: 0.55,
            smoothing: 2,
        }
    }
}

/// Why a heightfield could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    /// `exponent` outside `1..=MAX_EXPONENT`.
    #[error("heightfield exponent {exponent} is out of range 1..={MAX_EXPONENT}")]
    ExponentOutOfRange {
        /// The exponent asked for.
        exponent: u32,
    },
    /// `roughness` not a finite number in `(0, 1]`.
    #[error("heightfield roughness {roughness} must be a finite number in (0, 1]")]
    RoughnessOutOfRange {
        /// The roughness asked for.
        roughness: f32,
    },
    /// [`color_map`] was given a normal map of another size than the colour map it makes.
    #[error("color map of {side}x{side} texels needs {expected} normals, got {got}")]
    NormalCount {
        /// The colour map's side.
        side: usize,
        /// `side * side`.
        expected: usize,
        /// The normals passed.
        got: usize,
    },
}

/// A square grid of heights. Written by [`diamond_square`] (and by the engine's terrain loader
/// from a height PNG); read by [`normal_map`], [`color_map`] and the terrain mesh.
///
/// Sample `(i, j)`: column `i` along +X, row `j` along +Z; row 0 is the field's minimum-Z edge.
/// [`diamond_square`] normalises the heights to `0..=1` (the height PNG's 0..65535).
#[derive(Debug, Clone, PartialEq)]
pub struct Heightfield {
    /// Samples along each side (`2^n + 1` for a generated field).
    pub side: usize,
    /// `side * side` heights, row-major: `heights[j * side + i]`.
    pub heights: Vec<f32>,
}

impl Heightfield {
    /// A field of `side`² samples all at `height`.
    pub fn flat(side: usize, height: f32) -> Self {
        Self {
            side,
            heights: vec![height; side * side],
        }
    }

    /// The height of sample `(i, j)` (column `i` along +X, row `j` along +Z); indices past the
    /// edge are clamped to it. Panics only on an empty field.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f32 {
        let last = self.side.saturating_sub(1);
        self.heights[j.min(last) * self.side + i.min(last)]
    }

    /// The bilinearly interpolated height at fractional sample coordinates `(x, z)` (in samples,
    /// clamped to the field).
    pub fn sample(&self, x: f32, z: f32) -> f32 {
        let last = self.side.saturating_sub(1) as f32;
        let (x, z) = (x.clamp(0.0, last), z.clamp(0.0, last));
        let (i, j) = (x.floor() as usize, z.floor() as usize);
        let (fx, fz) = (x - i as f32, z - j as f32);
        let h00 = self.get(i, j);
        let h10 = self.get(i + 1, j);
        let h01 = self.get(i, j + 1);
        let h11 = self.get(i + 1, j + 1);
        let a = h00 + (h10 - h00) * fx;
        let b = h01 + (h11 - h01) * fx;
        a + (b - a) * fz
    }
}

/// Checks `settings` and returns the field's side `2^n + 1`.
fn checked_side(settings: &HeightfieldSettings) -> Result<usize, GenerateError> {
    if !(1..=MAX_EXPONENT).contains(&settings.exponent) {
        return Err(GenerateError::ExponentOutOfRange {
            exponent: settings.exponent,
        });
    }
    let r = settings.roughness;
    if !(r.is_finite() && r > 0.0 && r <= 1.0) {
        return Err(GenerateError::RoughnessOutOfRange { roughness: r });
    }
    Ok((1usize << settings.exponent) + 1)
}

/// A diamond-square heightfield for `settings`, smoothed and normalised to `0..=1` (the lowest
/// sample is exactly 0 and the highest exactly 1; a field that came out flat is all 0).
///
/// The four corners start at random heights in `[-1, 1)`; each level then sets the centre of
/// every square (diamond step) and the middle of every edge (square step) to the mean of their
/// 4 (3 on the border) neighbours plus a random displacement in `[-a, a)`, where `a` starts at
/// 1 and is multiplied by `roughness` after each level.
pub fn diamond_square(settings: &HeightfieldSettings) -> Result<Heightfield, GenerateError> {
    let side = checked_side(settings)?;
    let mut rng = Rng::new(settings.seed);
    let mut h = vec![0.0f32; side * side];
    let last = side - 1;
    for (i, j) in [(0, 0), (last, 0), (0, last), (last, last)] {
        h[j * side + i] = rng.range((-1.0, 1.0));
    }
    let mut step = last;
    let mut amplitude = 1.0f32;
    while step > 1 {
        let half = step / 2;
        // Diamond step: centres of the squares.
        for j in (half..side).step_by(step) {
            for i in (half..side).step_by(step) {
                let mean = 0.25
                    * (h[(j - half) * side + i - half]
                        + h[(j - half) * side + i + half]
                        + h[(j + half) * side + i - half]
                        + h[(j + half) * side + i + half]);
                h[j * side + i] = mean + amplitude * rng.range((-1.0, 1.0));
            }
        }
        // Square step: middles of the edges, rows alternating between offset and aligned.
        for j in (0..side).step_by(half) {
            let start = if (j / half) % 2 == 0 { half } else { 0 };
            for i in (start..side).step_by(step) {
                let mut sum = 0.0;
                let mut count = 0.0;
                if i >= half {
                    sum += h[j * side + i - half];
                    count += 1.0;
                }
                if i + half < side {
                    sum += h[j * side + i + half];
                    count += 1.0;
                }
                if j >= half {
                    sum += h[(j - half) * side + i];
                    count += 1.0;
                }
                if j + half < side {
                    sum += h[(j + half) * side + i];
                    count += 1.0;
                }
                h[j * side + i] = sum / count + amplitude * rng.range((-1.0, 1.0));
            }
        }
        amplitude *= settings.roughness;
        step = half;
    }
    let mut field = Heightfield { side, heights: h };
    for _ in 0..settings.smoothing {
        smooth_pass(&mut field);
    }
    normalise(&mut field);
    Ok(field)
}

/// One separable 3×3 binomial pass ([1 2 1]/4 along X, then along Z), the border clamped.
fn smooth_pass(field: &mut Heightfield) {
    let n = field.side;
    if n < 2 {
        return;
    }
    let mut tmp = vec![0.0f32; n * n];
    for j in 0..n {
        let row = &field.heights[j * n..(j + 1) * n];
        let out = &mut tmp[j * n..(j + 1) * n];
        for i in 0..n {
            let l = row[i.saturating_sub(1)];
            let r = row[(i + 1).min(n - 1)];
            out[i] = 0.25 * (l + 2.0 * row[i] + r);
        }
    }
    for j in 0..n {
        let up = j.saturating_sub(1) * n;
        let down = (j + 1).min(n - 1) * n;
        let mid = j * n;
        for i in 0..n {
            field.heights[mid + i] = 0.25 * (tmp[up + i] + 2.0 * tmp[mid + i] + tmp[down + i]);
        }
    }
}

/// Maps the heights linearly onto `0..=1` (all 0 when the field is flat).
fn normalise(field: &mut Heightfield) {
    let (lo, hi) = field
        .heights
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let range = hi - lo;
    if !(range > 0.0 && range.is_finite()) {
        field.heights.fill(0.0);
        return;
    }
    let scale = 1.0 / range;
    for v in &mut field.heights {
        // The highest sample exactly 1 whatever the rounding of (hi - lo) * scale.
        *v = if *v == hi {
            1.0
        } else {
            ((*v - lo) * scale).clamp(0.0, 1.0)
        };
    }
}

/// Texel centre `p` of a map `out_side` texels wide, in fractional samples of a field of `side`
/// samples (texture coordinate `(p + 0.5) / out_side` across the field's full extent).
#[inline]
fn texel_to_sample(p: usize, out_side: usize, side: usize) -> f32 {
    (p as f32 + 0.5) / out_side as f32 * (side.saturating_sub(1)) as f32
}

/// The terrain-space normal map (x east, y up, z north; unit length) of `field` laid out over a
/// square of `size`×`size` world units with heights `value * height_scale`, `out_side`² texels,
/// row-major, row 0 at the minimum-Z edge; texel `(p, q)` shows texture coordinate
/// `((p + 0.5) / out_side, (q + 0.5) / out_side)`.
///
/// The slope is the central difference of the bilinear height over one sample spacing each way
/// (one-sided at the border), in world units. A flat field gives exactly `(0, 1, 0)`; a plane
/// gives its analytic normal. A field of fewer than 2 samples, or a non-positive size, is flat.
pub fn normal_map(
    field: &Heightfield,
    size: f32,
    height_scale: f32,
    out_side: usize,
) -> Vec<[f32; 3]> {
    let n = field.side;
    let mut out = Vec::with_capacity(out_side * out_side);
    if n < 2 || !(size > 0.0 && size.is_finite()) || !height_scale.is_finite() {
        out.resize(out_side * out_side, [0.0, 1.0, 0.0]);
        return out;
    }
    let spacing = size / (n - 1) as f32;
    let last = (n - 1) as f32;
    for q in 0..out_side {
        let z = texel_to_sample(q, out_side, n);
        let (z0, z1) = ((z - 1.0).max(0.0), (z + 1.0).min(last));
        for p in 0..out_side {
            let x = texel_to_sample(p, out_side, n);
            let (x0, x1) = ((x - 1.0).max(0.0), (x + 1.0).min(last));
            let dx =
                (field.sample(x1, z) - field.sample(x0, z)) * height_scale / ((x1 - x0) * spacing);
            let dz =
                (field.sample(x, z1) - field.sample(x, z0)) * height_scale / ((z1 - z0) * spacing);
            out.push(unit_normal(dx, dz));
        }
    }
    out
}

/// The unit normal of a surface `y(x, z)` with slopes `dy/dx = dx`, `dy/dz = dz`.
#[inline]
fn unit_normal(dx: f32, dz: f32) -> [f32; 3] {
    if dx == 0.0 && dz == 0.0 {
        return [0.0, 1.0, 0.0];
    }
    let len = (dx * dx + 1.0 + dz * dz).sqrt();
    if !len.is_finite() {
        return [0.0, 1.0, 0.0];
    }
    [-dx / len, 1.0 / len, -dz / len]
}

/// Linear RGB colours of the palette, from sRGB bytes.
fn srgb(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| {
        let v = v as f32 / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    })
}

fn encode_srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let e = if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5) as u8
}

fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0);
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// 2D value noise in `[-1, 1]` with a lattice spacing of 1.
fn value_noise(x: f32, z: f32, seed: u32) -> f32 {
    let (fx, fz) = (x.floor(), z.floor());
    let (ix, iz) = (fx as i32, fz as i32);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (tx, tz) = (s(x - fx), s(z - fz));
    let a = lattice(ix, iz, seed);
    let b = lattice(ix + 1, iz, seed);
    let c = lattice(ix, iz + 1, seed);
    let d = lattice(ix + 1, iz + 1, seed);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    (top + (bottom - top) * tz) * 2.0 - 1.0
}

/// Three octaves of value noise, roughly in `[-1, 1]`.
fn fbm(x: f32, z: f32, seed: u32) -> f32 {
    0.57 * value_noise(x, z, seed)
        + 0.29 * value_noise(x * 2.03, z * 2.03, seed.wrapping_add(1))
        + 0.14 * value_noise(x * 4.01, z * 4.01, seed.wrapping_add(2))
}

/// The sRGB colour map of `field`, `out_side`² texels laid out like [`normal_map`]'s, from the
/// height (0..1) and the slope of `normals` (the field's normal map of the same `out_side`,
/// `normals[q * out_side + p]`): dark wet silt and sand at the bottom, grass and moss up the
/// lower slopes, dry scrub and brown rock higher up, snow on the highest ground where it is not
/// too steep, and bare grey rock on every steep slope. Seeded value noise (`seed`) breaks up
/// the bands at several scales, so the same inputs give the same bytes.
pub fn color_map(
    field: &Heightfield,
    normals: &[[f32; 3]],
    out_side: usize,
    seed: u64,
) -> Result<Vec<[u8; 3]>, GenerateError> {
    let expected = out_side * out_side;
    if normals.len() != expected {
        return Err(GenerateError::NormalCount {
            side: out_side,
            expected,
            got: normals.len(),
        });
    }
    let seed = (seed ^ (seed >> 32)) as u32;
    let silt = srgb([74, 66, 52]);
    let sand = srgb([168, 150, 112]);
    let grass = srgb([78, 112, 48]);
    let moss = srgb([52, 82, 40]);
    let scrub = srgb([120, 112, 70]);
    let brown = srgb([112, 94, 72]);
    let rock = srgb([118, 112, 106]);
    let dark_rock = srgb([70, 66, 62]);
    let snow = srgb([236, 238, 242]);
    let mut out = Vec::with_capacity(expected);
    let n = field.side;
    for q in 0..out_side {
        for p in 0..out_side {
            let (u, v) = (
                (p as f32 + 0.5) / out_side as f32,
                (q as f32 + 0.5) / out_side as f32,
            );
            let h = if n == 0 {
                0.0
            } else {
                field.sample(
                    texel_to_sample(p, out_side, n),
                    texel_to_sample(q, out_side, n),
                )
            };
            let up = normals[q * out_side + p][1].clamp(0.0, 1.0);
            // 0 on flat ground, 1 at about 45°.
            let slope = smoothstep(0.93, 0.72, up);
            // Noise in texture space: broad patches, mid-scale mottling and fine grain.
            let broad = fbm(u * 9.0, v * 9.0, seed);
            let mottle = fbm(u * 60.0, v * 60.0, seed.wrapping_add(17));
            let grain = value_noise(u * 400.0, v * 400.0, seed.wrapping_add(31));
            // Band edges wander with the broad noise.
            let hb = h + 0.05 * broad + 0.015 * mottle;
            let low = mix(silt, sand, smoothstep(0.0, 0.04, hb));
            let green = mix(grass, moss, 0.5 + 0.5 * mottle);
            let mut c = mix(low, green, smoothstep(0.045, 0.10, hb));
            c = mix(c, scrub, smoothstep(0.38, 0.50, hb) * (0.6 + 0.4 * broad));
            c = mix(c, brown, smoothstep(0.50, 0.62, hb));
            c = mix(c, rock, smoothstep(0.62, 0.74, hb));
            // Steep ground is bare rock, darker in the low lands.
            let cliff = mix(dark_rock, rock, smoothstep(0.2, 0.7, hb) + 0.3 * mottle);
            c = mix(c, cliff, slope);
            // Snow above a wandering line, sliding off steep slopes.
            let snow_line = 0.78 + 0.05 * broad;
            let snow_cover =
                smoothstep(snow_line, snow_line + 0.06, h + 0.01 * grain) * (1.0 - slope * 0.85);
            c = mix(c, snow, snow_cover);
            let shade = 1.0 + 0.10 * mottle + 0.06 * grain;
            out.push(c.map(|x| encode_srgb(x * shade)));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(exponent: u32, seed: u64) -> HeightfieldSettings {
        HeightfieldSettings {
            exponent,
            seed,
            ..Default::default()
        }
    }

    fn field(exponent: u32, seed: u64) -> Heightfield {
        match diamond_square(&settings(exponent, seed)) {
            Ok(f) => f,
            Err(e) => panic!("valid settings must generate: {e}"),
        }
    }

    #[test]
    fn heights_are_normalised_and_finite() {
        for seed in [0, 1, 99] {
            let f = field(7, seed);
            assert!(f.heights.iter().all(|h| h.is_finite()), "all finite");
            let lo = f.heights.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = f.heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(lo, 0.0, "seed {seed}: lowest sample is 0");
            assert_eq!(hi, 1.0, "seed {seed}: highest sample is 1");
        }
    }

    #[test]
    fn same_seed_same_bits_other_seed_other_field() {
        let a = field(8, 42);
        let b = field(8, 42);
        let bits = |f: &Heightfield| f.heights.iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "same seed must give identical bits");
        let c = field(8, 43);
        let differing = a
            .heights
            .iter()
            .zip(&c.heights)
            .filter(|(x, y)| x != y)
            .count();
        assert!(
            differing > a.heights.len() / 2,
            "another seed must give another field ({differing} samples differ)"
        );
    }

    #[test]
    fn field_is_not_flat_and_spatially_correlated() {
        let f = field(8, 7);
        let n = f.side;
        let count = f.heights.len() as f32;
        let mean = f.heights.iter().sum::<f32>() / count;
        let var = f.heights.iter().map(|h| (h - mean).powi(2)).sum::<f32>() / count;
        assert!(var.sqrt() > 0.05, "std dev {} too small", var.sqrt());
        let (mut near, mut far, mut pairs) = (0.0, 0.0, 0.0);
        for j in 0..n {
            for i in 0..n - 1 {
                near += (f.get(i + 1, j) - f.get(i, j)).abs();
                far += (f.get((i + n / 2) % n, j) - f.get(i, j)).abs();
                pairs += 1.0;
            }
        }
        let (near, far) = (near / pairs, far / pairs);
        assert!(
            near * 10.0 < far,
            "neighbours must differ much less ({near}) than samples half a field apart ({far})"
        );
    }

    #[test]
    fn side_is_two_to_the_n_plus_one() {
        for n in 1..=5 {
            let f = field(n, 3);
            assert_eq!(f.side, (1 << n) + 1, "n = {n}");
            assert_eq!(f.heights.len(), f.side * f.side, "n = {n}");
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        for exponent in [0, MAX_EXPONENT + 1, 40] {
            assert_eq!(
                diamond_square(&settings(exponent, 1)),
                Err(GenerateError::ExponentOutOfRange { exponent })
            );
        }
        for roughness in [0.0, -0.5, 1.0001, f32::NAN, f32::INFINITY] {
            let s = HeightfieldSettings {
                roughness,
                exponent: 3,
                ..Default::default()
            };
            match diamond_square(&s) {
                Err(GenerateError::RoughnessOutOfRange { roughness: r }) => {
                    assert_eq!(r.to_bits(), roughness.to_bits())
                }
                other => panic!("roughness {roughness} must be refused, got {other:?}"),
            }
        }
        let s = HeightfieldSettings {
            roughness: 1.0,
            exponent: 3,
            ..Default::default()
        };
        assert!(diamond_square(&s).is_ok(), "roughness 1 is allowed");
    }

    #[test]
    fn smoothing_reduces_neighbour_differences() {
        let rough = |smoothing| {
            let f = diamond_square(&HeightfieldSettings {
                smoothing,
                ..settings(7, 5)
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let n = f.side;
            let mut sum = 0.0;
            for j in 0..n {
                for i in 0..n - 1 {
                    sum += (f.get(i + 1, j) - f.get(i, j)).abs();
                }
            }
            sum
        };
        assert!(rough(3) < rough(0), "smoothing must smooth");
    }

    #[test]
    fn flat_field_has_straight_up_normals() {
        let f = Heightfield::flat(17, 0.3);
        let normals = normal_map(&f, 1000.0, 200.0, 10);
        assert_eq!(normals.len(), 100);
        assert!(normals.iter().all(|n| *n == [0.0, 1.0, 0.0]), "{normals:?}");
    }

    #[test]
    fn tilted_plane_gives_the_analytic_normal() {
        // y = a·x + b·z in world units over a 512-unit field with height scale 100.
        let (side, size, scale) = (33usize, 512.0f32, 100.0f32);
        let spacing = size / (side - 1) as f32;
        let (a, b) = (0.3f32, -0.15f32);
        let mut f = Heightfield::flat(side, 0.0);
        for j in 0..side {
            for i in 0..side {
                let (x, z) = (i as f32 * spacing, j as f32 * spacing);
                // Offset so every height is positive; the slope is what matters.
                f.heights[j * side + i] = (a * x + b * z + 100.0) / scale;
            }
        }
        let len = (a * a + 1.0 + b * b).sqrt();
        let want = [-a / len, 1.0 / len, -b / len];
        for (k, n) in normal_map(&f, size, scale, 24).iter().enumerate() {
            for c in 0..3 {
                assert!(
                    (n[c] - want[c]).abs() < 1e-4,
                    "texel {k}: {n:?}, analytic {want:?}"
                );
            }
        }
    }

    #[test]
    fn generated_normals_are_unit_and_point_up() {
        let f = field(6, 11);
        let normals = normal_map(&f, 4096.0, 400.0, 50);
        assert_eq!(normals.len(), 2500);
        for n in &normals {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-5, "{n:?} has length {len}");
            assert!(n[1] > 0.0, "{n:?} points down");
        }
        let steep = normals.iter().filter(|n| n[1] < 0.999).count();
        assert!(steep > 0, "a generated field is not flat");
    }

    #[test]
    fn color_map_follows_height_and_slope() {
        let side = 64;
        let up = vec![[0.0, 1.0, 0.0]; side * side];
        let low = color_map(&Heightfield::flat(9, 0.0), &up, side, 1).unwrap_or_default();
        let high = color_map(&Heightfield::flat(9, 1.0), &up, side, 1).unwrap_or_default();
        let mean = |c: &[[u8; 3]]| {
            c.iter()
                .map(|p| p.iter().map(|&v| v as f32).sum::<f32>())
                .sum::<f32>()
                / c.len() as f32
        };
        assert_eq!(low.len(), side * side);
        assert!(
            mean(&high) > mean(&low) + 200.0,
            "snow is brighter than silt"
        );
        let tilt = (45f32).to_radians();
        let steep = vec![[tilt.sin(), tilt.cos(), 0.0]; side * side];
        let mid = Heightfield::flat(9, 0.3);
        let grass = color_map(&mid, &up, side, 1).unwrap_or_default();
        let cliff = color_map(&mid, &steep, side, 1).unwrap_or_default();
        let greenness = |c: &[[u8; 3]]| {
            c.iter()
                .map(|p| p[1] as f32 - 0.5 * (p[0] as f32 + p[2] as f32))
                .sum::<f32>()
                / c.len() as f32
        };
        assert!(
            greenness(&grass) > greenness(&cliff) + 10.0,
            "flat mid ground is greener than a cliff"
        );
        assert!(
            low.windows(2).any(|w| w[0] != w[1]),
            "noise breaks up a flat colour"
        );
        assert_eq!(
            color_map(&mid, &up[1..], side, 1),
            Err(GenerateError::NormalCount {
                side,
                expected: side * side,
                got: side * side - 1
            })
        );
    }
}
