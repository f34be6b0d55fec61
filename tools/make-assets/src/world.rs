//! World meshes to fly among: noise-displaced asteroids, a ring space station and a terrain tile.
//! All in OBJ file coordinates (right-handed, +Y up), centred on their own origin.

use glam::{Mat4, Vec2, Vec3};

use super::export::AssetSet;
use super::mesh::{Mesh, UvRect};
use super::noise::{self, Rng};
use super::paint::{self, Canvas, Color, mix, rgb, shade};
use super::shapes::{self, AlongPath, Profile, beam, bevel_box, sweep};

/// The shape of one asteroid.
#[derive(Debug, Clone, Copy)]
pub struct AsteroidSpec {
    pub name: &'static str,
    pub seed: u32,
    pub radius: f32,
    pub stretch: Vec3,
    /// How much the noise moves the surface, relative to the radius.
    pub roughness: f32,
    /// Base frequency of the displacement noise.
    pub frequency: f32,
    pub craters: u32,
    pub rock: Color,
    pub vein: Color,
}

pub const ASTEROIDS: [AsteroidSpec; 3] = [
    AsteroidSpec {
        name: "asteroid_a",
        seed: 101,
        radius: 10.0,
        stretch: Vec3::new(1.0, 0.85, 0.92),
        roughness: 0.22,
        frequency: 1.6,
        craters: 9,
        rock: [118, 108, 98, 255],
        vein: [255, 120, 30, 255],
    },
    AsteroidSpec {
        name: "asteroid_b",
        seed: 202,
        radius: 8.0,
        stretch: Vec3::new(1.7, 0.8, 0.9),
        roughness: 0.18,
        frequency: 2.2,
        craters: 6,
        rock: [96, 96, 104, 255],
        vein: [60, 200, 255, 255],
    },
    AsteroidSpec {
        name: "asteroid_c",
        seed: 303,
        radius: 13.0,
        stretch: Vec3::new(1.1, 1.0, 0.7),
        roughness: 0.34,
        frequency: 1.1,
        craters: 14,
        rock: [132, 112, 86, 255],
        vein: [140, 255, 80, 255],
    },
];

const ASTEROID_TEXTURE: u32 = 512;
/// The cube-face projection covers [-FACE_RANGE, FACE_RANGE] in each atlas cell, a little more
/// than the face itself, so triangles that straddle a cube edge stay inside their cell.
const FACE_RANGE: f32 = 1.3;

struct Crater {
    center: Vec3,
    size: f32,
    depth: f32,
}

fn craters(spec: &AsteroidSpec) -> Vec<Crater> {
    let mut rng = Rng::new(spec.seed as u64);
    (0..spec.craters)
        .map(|_| {
            let dir = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            )
            .normalize_or(Vec3::Y);
            Crater {
                center: dir,
                size: rng.range(0.15, 0.45),
                depth: rng.range(0.04, 0.1),
            }
        })
        .collect()
}

/// Relative surface height of the asteroid in direction `d` (unit), and a crater-floor factor.
fn asteroid_height(spec: &AsteroidSpec, craters: &[Crater], d: Vec3) -> (f32, f32) {
    let mut h = spec.roughness * noise::fbm3(d * spec.frequency, 5, spec.seed);
    let mut floor = 0.0f32;
    for c in craters {
        let t = d.dot(c.center).clamp(-1.0, 1.0).acos() / c.size;
        if t < 1.0 {
            h -= c.depth * (1.0 - t * t);
            floor = floor.max(1.0 - t);
        }
        h += c.depth * 0.5 * (-((t - 1.0) / 0.18).powi(2)).exp();
    }
    (1.0 + h, floor)
}

fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    axis * 2 + usize::from(d[axis] > 0.0)
}

fn face_axes(face: usize) -> (usize, f32, usize, usize) {
    let axis = face / 2;
    let sign = if face % 2 == 1 { 1.0 } else { -1.0 };
    (axis, sign, (axis + 1) % 3, (axis + 2) % 3)
}

/// The atlas cell of a cube face: 3 columns × 2 rows, in UV units.
fn face_cell(face: usize) -> UvRect {
    let size = ASTEROID_TEXTURE as f32;
    let (w, h) = (size / 3.0, size / 2.0);
    UvRect::from_px((face % 3) as f32 * w, (face / 3) as f32 * h, w, h, size)
}

fn face_uv(face: usize, d: Vec3) -> Vec2 {
    let (axis, sign, j, k) = face_axes(face);
    let den = (d[axis] * sign).max(0.2);
    let (p, q) = (d[j] / den, d[k] / den);
    let s = (p / FACE_RANGE + 1.0) * 0.5;
    let t = (q / FACE_RANGE + 1.0) * 0.5;
    face_cell(face).at(s.clamp(0.0, 1.0), t.clamp(0.0, 1.0))
}

/// The fine relief of an asteroid's surface in the direction `d`, in units of its radius: grain
/// and small bumps below the mesh's resolution (the mesh carries the craters and the shape).
fn asteroid_relief(spec: &AsteroidSpec, d: Vec3) -> f32 {
    0.010 * noise::fbm3(d * 9.0, 3, spec.seed + 7)
        + 0.004 * noise::fbm3(d * 31.0, 2, spec.seed + 17)
}

/// The unit direction a texel of face `face` maps to, at face coordinates `s`, `t` (0..1 over
/// the cell, `t` up).
fn face_direction(face: usize, s: f32, t: f32) -> Vec3 {
    let (axis, sign, j, k) = face_axes(face);
    let mut d = Vec3::ZERO;
    d[axis] = sign;
    d[j] = (s * 2.0 - 1.0) * FACE_RANGE;
    d[k] = (t * 2.0 - 1.0) * FACE_RANGE;
    d.normalize()
}

/// The asteroid's tangent-space normal map: [`asteroid_relief`] differentiated along each
/// cell's u and v directions on the sphere, so there are no seams at the cell borders. On the
/// faces whose (u, v, outward) frame is mirrored (the −X, −Y, −Z cells: u × v points inwards)
/// the v component is negated, because the engine builds the bitangent as tangent × normal.
fn asteroid_normal_map(spec: &AsteroidSpec) -> image::RgbaImage {
    let size = ASTEROID_TEXTURE;
    let (cw, ch) = (size as f32 / 3.0, size as f32 / 2.0);
    image::RgbaImage::from_fn(size, size, |x, y| {
        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
        let (col, row) = ((fx / cw) as usize, (fy / ch) as usize);
        let face = (row * 3 + col.min(2)).min(5);
        let s = (fx - col as f32 * cw) / cw;
        let t = 1.0 - (fy - row as f32 * ch) / ch;
        let (ds, dt) = (1.0 / cw, 1.0 / ch);
        let slope = |a: Vec3, b: Vec3| {
            let run = (b - a).length().max(1e-6);
            (asteroid_relief(spec, b) - asteroid_relief(spec, a)) / run
        };
        let du = slope(
            face_direction(face, s - ds, t),
            face_direction(face, s + ds, t),
        );
        let dv = slope(
            face_direction(face, s, t - dt),
            face_direction(face, s, t + dt),
        );
        let (_, sign, _, _) = face_axes(face);
        let n = Vec3::new(-du, -dv * sign, 1.0);
        image::Rgba(paint::encode_normal(n))
    })
}

/// An asteroid's mesh on an icosphere of `subdivisions`.
fn asteroid_mesh(spec: &AsteroidSpec, craters: &[Crater], subdivisions: u32) -> Mesh {
    let mut shape = shapes::icosphere(subdivisions);
    let dirs: Vec<Vec3> = shape.vertices.iter().map(|v| v.pos).collect();
    for v in &mut shape.vertices {
        let (r, _) = asteroid_height(spec, craters, v.pos);
        v.pos = v.pos * r * spec.radius * spec.stretch;
    }
    shape.smooth_normals();
    // Unshare vertices so each triangle can take the UVs of its own cube face.
    let mut mesh = Mesh::default();
    for t in &shape.triangles {
        let centroid = t.iter().map(|&i| dirs[i as usize]).sum::<Vec3>();
        let face = cube_face(centroid);
        let ids: Vec<u32> = t
            .iter()
            .map(|&i| {
                let v = shape.vertices[i as usize];
                mesh.vertex(v.pos, face_uv(face, dirs[i as usize]), v.normal)
            })
            .collect();
        mesh.triangle(ids[0], ids[1], ids[2]);
    }
    mesh.orient_by_normals();
    mesh
}

/// Icosphere subdivisions of an asteroid's levels: 5,120 triangles up close, then 1,280 and
/// 320 for distant copies (the coarser spheres' vertices are the finer ones' corners, so the
/// displaced shape is the same, sampled more coarsely).
const ASTEROID_SUBDIVISIONS: [u32; 3] = [4, 3, 2];

pub fn asteroid(spec: &AsteroidSpec) -> AssetSet {
    let craters = craters(spec);
    let [finest, coarser @ ..] = ASTEROID_SUBDIVISIONS;
    let mesh = asteroid_mesh(spec, &craters, finest);
    let lods = coarser
        .iter()
        .map(|&n| asteroid_mesh(spec, &craters, n))
        .collect();

    // Paint every texel from the direction it maps to, so the cube seams do not show.
    let size = ASTEROID_TEXTURE;
    let mut diffuse = Canvas::new(size, paint::BLACK);
    let mut specular = Canvas::new(size, paint::BLACK);
    let mut glow = Canvas::new(size, paint::BLACK);
    let (cw, ch) = (size as f32 / 3.0, size as f32 / 2.0);
    for y in 0..size {
        for x in 0..size {
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            let (col, row) = ((fx / cw) as usize, (fy / ch) as usize);
            let face = (row * 3 + col.min(2)).min(5);
            let s = (fx - col as f32 * cw) / cw;
            let t = 1.0 - (fy - row as f32 * ch) / ch;
            let (axis, sign, j, k) = face_axes(face);
            let mut d = Vec3::ZERO;
            d[axis] = sign;
            d[j] = (s * 2.0 - 1.0) * FACE_RANGE;
            d[k] = (t * 2.0 - 1.0) * FACE_RANGE;
            let d = d.normalize();
            let (r, floor) = asteroid_height(spec, &craters, d);
            let grain = noise::fbm3(d * 9.0, 3, spec.seed + 7);
            let tone = 0.75 + 0.5 * (r - 1.0) / spec.roughness.max(0.01) * 0.5 + 0.18 * grain
                - 0.25 * floor;
            let band = noise::fbm3(d * 2.5, 2, spec.seed + 3);
            let rock = mix(spec.rock, shade(spec.rock, 0.6), 0.5 + band);
            let c = shade(rock, tone.clamp(0.3, 1.3));
            diffuse.image.put_pixel(x, y, image::Rgba(c));
            let ice = (noise::fbm3(d * 4.0, 2, spec.seed + 11) - 0.25).max(0.0) * 4.0;
            let sv = (25.0 + 140.0 * ice.min(1.0)) as u8;
            specular.image.put_pixel(x, y, image::Rgba(rgb(sv, sv, sv)));
            let vein = noise::fbm3(d * 3.0, 3, spec.seed + 5).abs();
            let region = noise::value3(d * 1.5, spec.seed + 13);
            if vein < 0.05 && region > 0.1 {
                let g = (1.0 - vein / 0.05) * ((region - 0.1) * 3.0).min(1.0);
                glow.image.put_pixel(x, y, image::Rgba(shade(spec.vein, g)));
                diffuse
                    .image
                    .put_pixel(x, y, image::Rgba(mix(c, spec.vein, g * 0.5)));
            }
        }
    }
    AssetSet {
        name: spec.name.into(),
        mesh,
        diffuse: diffuse.image,
        specular: specular.image,
        glow: glow.image,
        normal: Some(asteroid_normal_map(spec)),
        shininess: 10.0,
        comment: format!(
            "Asteroid {}: noise-displaced icosphere, radius about {} units, centred on the origin.\n\
             UVs: cube-face projection into a 3x2 atlas; the textures are painted from the same noise,\n\
             the normal map from fine relief the mesh is too coarse to carry.",
            spec.name, spec.radius
        ),
        lods,
    }
}

// Station atlas.
const STATION_TEXTURE: f32 = 1024.0;
fn px(x: f32, y: f32, w: f32, h: f32) -> UvRect {
    UvRect::from_px(x, y, w, h, STATION_TEXTURE)
}
const HULL: [f32; 4] = [0.0, 0.0, 512.0, 512.0];
const WINDOWS: [f32; 4] = [512.0, 0.0, 512.0, 256.0];
const SOLAR: [f32; 4] = [512.0, 256.0, 512.0, 256.0];
const TRUSS: [f32; 4] = [0.0, 512.0, 256.0, 256.0];
const RED_LIGHT: [f32; 4] = [256.0, 512.0, 64.0, 64.0];
const GREEN_LIGHT: [f32; 4] = [320.0, 512.0, 64.0, 64.0];
const WHITE_LIGHT: [f32; 4] = [384.0, 512.0, 64.0, 64.0];
const HUB_BAND: [f32; 4] = [0.0, 768.0, 1024.0, 256.0];
fn uv(r: [f32; 4]) -> UvRect {
    px(r[0], r[1], r[2], r[3])
}

/// Fractions of the profile's perimeter covered by edge `edge` (for painting onto one face).
fn edge_span(profile: &Profile, edge: usize) -> (f32, f32) {
    let n = profile.points.len();
    let len = |j: usize| profile.points[j].distance(profile.points[(j + 1) % n]);
    let total: f32 = (0..n).map(len).sum();
    let start: f32 = (0..edge).map(len).sum();
    (start / total, (start + len(edge)) / total)
}

pub fn station() -> AssetSet {
    let mut m = Mesh::default();
    let hull = uv(HULL);
    let truss = uv(TRUSS);
    // Hub along +Y, with a docking port on top and a mast below.
    let hub_profile = Profile::circle(8.0, 40);
    sweep(
        &mut m,
        &[Vec3::new(0.0, -12.0, 0.0), Vec3::new(0.0, 12.0, 0.0)],
        &hub_profile,
        Vec3::X,
        false,
        uv(HUB_BAND),
        AlongPath::Stretch,
    );
    let neck = [
        Vec3::new(0.0, 12.0, 0.0),
        Vec3::new(0.0, 15.0, 0.0),
        Vec3::new(0.0, 16.0, 0.0),
    ];
    sweep(
        &mut m,
        &neck,
        &Profile::circle(5.0, 32),
        Vec3::X,
        false,
        hull,
        AlongPath::Stretch,
    );
    beam(
        &mut m,
        Vec3::new(0.0, 16.0, 0.0),
        Vec3::new(0.0, 20.0, 0.0),
        &Profile::circle(3.0, 24),
        Vec3::X,
        truss,
    );
    let dock_ring = shapes::ring(Vec3::new(0.0, 20.0, 0.0), Vec3::X, Vec3::Z, 3.0, 24);
    sweep(
        &mut m,
        &dock_ring,
        &Profile::circle(0.35, 8),
        Vec3::Y,
        true,
        uv(WHITE_LIGHT),
        AlongPath::Stretch,
    );
    beam(
        &mut m,
        Vec3::new(0.0, -12.0, 0.0),
        Vec3::new(0.0, -16.0, 0.0),
        &Profile::circle(5.0, 32),
        Vec3::X,
        hull,
    );
    beam(
        &mut m,
        Vec3::new(0.0, -16.0, 0.0),
        Vec3::new(0.0, -64.0, 0.0),
        &Profile::chamfer_rect(2.4, 2.4, 0.5),
        Vec3::X,
        truss,
    );
    beam(
        &mut m,
        Vec3::new(0.0, 20.0, 0.0),
        Vec3::new(0.0, 34.0, 0.0),
        &Profile::circle(0.3, 6),
        Vec3::X,
        truss,
    );
    m.append(
        &bevel_box(Vec3::splat(0.7), 0.2, uv(RED_LIGHT), uv(RED_LIGHT)),
        Mat4::from_translation(Vec3::new(0.0, 34.5, 0.0)),
    );

    // The habitat ring with rows of windows on its inner and outer walls.
    let ring_radius = 44.0;
    let ring_profile = Profile::chamfer_rect(7.0, 6.0, 1.0);
    let ring_path = shapes::ring(Vec3::ZERO, Vec3::X, Vec3::Z, ring_radius, 48);
    sweep(
        &mut m,
        &ring_path,
        &ring_profile,
        Vec3::Y,
        true,
        uv(WINDOWS),
        AlongPath::PerSegment,
    );
    // Spokes, each with a lit tube inside a truss.
    for k in 0..4 {
        let a = k as f32 * std::f32::consts::FRAC_PI_2 + std::f32::consts::FRAC_PI_4;
        let dir = Vec3::new(a.cos(), 0.0, a.sin());
        beam(
            &mut m,
            dir * 7.5,
            dir * (ring_radius - 3.0),
            &Profile::circle(1.6, 16),
            Vec3::Y,
            hull,
        );
        for side in [-1.0f32, 1.0] {
            let off = Vec3::Y * 2.2 * side;
            beam(
                &mut m,
                dir * 7.5 + off,
                dir * (ring_radius - 3.2) + off,
                &Profile::chamfer_rect(0.6, 0.6, 0.1),
                Vec3::Y,
                truss,
            );
        }
    }
    // Navigation lights around the ring.
    for k in 0..16 {
        let a = k as f32 / 16.0 * std::f32::consts::TAU;
        let p = Vec3::new(a.cos(), 0.0, a.sin()) * ring_radius + Vec3::Y * 3.2;
        let light = if k % 4 == 0 {
            uv(RED_LIGHT)
        } else if k % 4 == 2 {
            uv(GREEN_LIGHT)
        } else {
            uv(WHITE_LIGHT)
        };
        m.append(
            &bevel_box(Vec3::splat(0.5), 0.15, light, light),
            Mat4::from_translation(p),
        );
    }
    // Solar panel wings on the mast, four per level.
    for &y in &[-34.0f32, -52.0] {
        for k in 0..4 {
            let a = k as f32 * std::f32::consts::FRAC_PI_2;
            let dir = Vec3::new(a.cos(), 0.0, a.sin());
            beam(
                &mut m,
                Vec3::new(0.0, y, 0.0),
                dir * 5.0 + Vec3::Y * y,
                &Profile::circle(0.5, 8),
                Vec3::Y,
                truss,
            );
            let center = dir * 20.0 + Vec3::Y * y;
            let rot = Mat4::from_rotation_y(-a) * Mat4::from_rotation_x(0.35);
            let panel = bevel_box(Vec3::new(15.0, 0.25, 6.0), 0.1, uv(SOLAR), truss);
            m.append(&panel, Mat4::from_translation(center) * rot);
            beam(
                &mut m,
                dir * 5.0 + Vec3::Y * y,
                dir * 35.0 + Vec3::Y * y,
                &Profile::chamfer_rect(0.5, 0.5, 0.1),
                Vec3::Y,
                truss,
            );
            m.append(
                &bevel_box(Vec3::splat(0.45), 0.1, uv(WHITE_LIGHT), uv(WHITE_LIGHT)),
                Mat4::from_translation(dir * 35.6 + Vec3::Y * y),
            );
        }
    }
    m.remove_degenerate();
    m.orient_by_normals();

    // Paint the atlas.
    let size = STATION_TEXTURE as u32;
    let mut d = Canvas::new(size, rgb(120, 122, 128));
    let mut s = Canvas::new(size, rgb(120, 120, 120));
    let mut g = Canvas::new(size, paint::BLACK);
    let mut rng = Rng::new(77);
    let plates = |d: &mut Canvas, s: &mut Canvas, r: [f32; 4], cell: f32, rng: &mut Rng| {
        let (nx, ny) = ((r[2] / cell) as i32, (r[3] / cell) as i32);
        for j in 0..ny {
            for i in 0..nx {
                let tone = rng.range(0.85, 1.1);
                let (x, y) = (r[0] + i as f32 * cell, r[1] + j as f32 * cell);
                d.rect(x, y, cell, cell, shade(rgb(170, 173, 178), tone));
                d.outline(x, y, cell, cell, 1.0, rgb(80, 82, 88));
                let sv = (150.0 * tone) as u8;
                s.rect(x, y, cell, cell, rgb(sv, sv, sv));
            }
        }
    };
    plates(&mut d, &mut s, HULL, 32.0, &mut rng);
    // Window tile: s runs around the ring's profile, t along the ring; windows on both side walls.
    let [wx, wy, ww, wh] = WINDOWS;
    plates(&mut d, &mut s, WINDOWS, 32.0, &mut rng);
    for edge in [3usize, 7] {
        let (s0, s1) = edge_span(&ring_profile, edge);
        let (x0, x1) = (wx + s0 * ww, wx + s1 * ww);
        d.rect(x0, wy, x1 - x0, wh, rgb(60, 62, 68));
        for row in 0..3 {
            let band_w = (x1 - x0) / 3.0;
            for k in 0..8 {
                let (x, y) = (
                    x0 + row as f32 * band_w + band_w * 0.25,
                    wy + k as f32 * (wh / 8.0) + 8.0,
                );
                let on = rng.f32() > 0.25;
                let c = if on {
                    mix(rgb(255, 220, 150), rgb(200, 230, 255), rng.f32())
                } else {
                    rgb(20, 24, 30)
                };
                d.rect(
                    x,
                    y,
                    band_w * 0.5,
                    wh / 8.0 - 16.0,
                    if on { shade(c, 0.7) } else { c },
                );
                if on {
                    g.rect(x, y, band_w * 0.5, wh / 8.0 - 16.0, c);
                }
                s.rect(x, y, band_w * 0.5, wh / 8.0 - 16.0, rgb(220, 220, 220));
            }
        }
    }
    // Solar cells.
    let [sx, sy, sw, sh] = SOLAR;
    d.rect(sx, sy, sw, sh, rgb(190, 190, 200));
    for j in 0..8 {
        for i in 0..16 {
            let (x, y) = (
                sx + i as f32 * sw / 16.0 + 2.0,
                sy + j as f32 * sh / 8.0 + 2.0,
            );
            let tone = 0.9 + 0.2 * noise::value2(Vec2::new(i as f32, j as f32), 5);
            d.rect(
                x,
                y,
                sw / 16.0 - 4.0,
                sh / 8.0 - 4.0,
                shade(rgb(30, 50, 120), tone),
            );
            s.rect(x, y, sw / 16.0 - 4.0, sh / 8.0 - 4.0, rgb(230, 230, 230));
        }
    }
    // Truss: dark metal with diagonal bracing.
    let [tx, ty, tw, th] = TRUSS;
    d.rect(tx, ty, tw, th, rgb(70, 72, 78));
    s.rect(tx, ty, tw, th, rgb(100, 100, 100));
    for k in 0..4 {
        let x = tx + k as f32 * 64.0;
        d.line(x, ty, x + 64.0, ty + th, 6.0, rgb(110, 112, 118));
        d.line(x + 64.0, ty, x, ty + th, 6.0, rgb(110, 112, 118));
    }
    for (r, c) in [
        (RED_LIGHT, rgb(255, 40, 30)),
        (GREEN_LIGHT, rgb(40, 255, 90)),
        (WHITE_LIGHT, rgb(255, 250, 230)),
    ] {
        d.rect(r[0], r[1], r[2], r[3], shade(c, 0.8));
        g.rect(r[0], r[1], r[2], r[3], c);
        s.rect(r[0], r[1], r[2], r[3], rgb(200, 200, 200));
    }
    // Hub band: s around the hub, t along its axis (bottom to top); three rows of windows.
    let [hx, hy, hw, hh] = HUB_BAND;
    plates(&mut d, &mut s, HUB_BAND, 32.0, &mut rng);
    for row in 0..3 {
        let y = hy + hh * (0.22 + row as f32 * 0.22);
        d.rect(hx, y - 6.0, hw, 26.0, rgb(60, 62, 68));
        for k in 0..40 {
            let x = hx + k as f32 * (hw / 40.0) + 6.0;
            if rng.f32() > 0.2 {
                let c = mix(rgb(255, 215, 140), rgb(210, 235, 255), rng.f32());
                d.rect(x, y, hw / 40.0 - 12.0, 14.0, shade(c, 0.7));
                g.rect(x, y, hw / 40.0 - 12.0, 14.0, c);
            }
        }
    }
    AssetSet {
        name: "station".into(),
        mesh: m,
        diffuse: d.image,
        specular: s.image,
        glow: g.image,
        normal: None,
        shininess: 40.0,
        comment:
            "Ring space station: hub along +Y, habitat ring of radius 44, spokes, a mast with\n\
                  solar panels below. About 130 units across, centred on the hub."
                .into(),
        lods: Vec::new(),
    }
}

const TERRAIN_SIZE: f32 = 2000.0;
const TERRAIN_QUADS: usize = 100;
const TERRAIN_HEIGHT: f32 = 160.0;
const TERRAIN_TEXTURE: u32 = 1024;

/// Terrain height in `[0, 1]` at a point of the tile (x, z in file units).
fn terrain_height(x: f32, z: f32) -> f32 {
    let p = Vec2::new(x, z) / TERRAIN_SIZE * 4.0;
    let warp = Vec2::new(
        noise::fbm2(p + Vec2::new(3.1, 1.7), 3, 901),
        noise::fbm2(p + Vec2::new(-2.3, 5.2), 3, 902),
    );
    let q = p + warp * 0.6;
    let ridged = 1.0 - noise::fbm2(q * 1.3, 5, 903).abs();
    let base = 0.5 + 0.5 * noise::fbm2(q * 0.7, 4, 904);
    (0.55 * base + 0.45 * ridged * ridged * base).clamp(0.0, 1.0)
}

fn terrain_normal(x: f32, z: f32) -> Vec3 {
    let e = TERRAIN_SIZE / TERRAIN_QUADS as f32 * 0.5;
    let hx = (terrain_height(x + e, z) - terrain_height(x - e, z)) * TERRAIN_HEIGHT;
    let hz = (terrain_height(x, z + e) - terrain_height(x, z - e)) * TERRAIN_HEIGHT;
    Vec3::new(-hx, 2.0 * e, -hz).normalize()
}

pub fn terrain() -> AssetSet {
    let n = TERRAIN_QUADS;
    let mut m = Mesh::default();
    let half = TERRAIN_SIZE * 0.5;
    let to_world = |i: usize| i as f32 / n as f32 * TERRAIN_SIZE - half;
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (to_world(i), to_world(j));
            let uv = Vec2::new(i as f32 / n as f32, j as f32 / n as f32);
            m.vertex(
                Vec3::new(x, terrain_height(x, z) * TERRAIN_HEIGHT, z),
                uv,
                terrain_normal(x, z),
            );
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            m.quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
        }
    }
    m.orient_by_normals();

    let size = TERRAIN_TEXTURE;
    let mut d = Canvas::new(size, paint::BLACK);
    let mut s = Canvas::new(size, paint::BLACK);
    let mut g = Canvas::new(size, paint::BLACK);
    for py in 0..size {
        for px in 0..size {
            let u = (px as f32 + 0.5) / size as f32;
            let v = 1.0 - (py as f32 + 0.5) / size as f32;
            let (x, z) = (u * TERRAIN_SIZE - half, v * TERRAIN_SIZE - half);
            let h = terrain_height(x, z);
            let slope = 1.0 - terrain_normal(x, z).y;
            let detail = noise::fbm2(Vec2::new(x, z) / 40.0, 3, 905);
            let lowland = rgb(58, 48, 46);
            let dust = rgb(156, 104, 70);
            let rock = rgb(150, 146, 140);
            let ice = rgb(228, 234, 240);
            let mut c = if h < 0.34 {
                mix(lowland, dust, (h - 0.2) / 0.14)
            } else if h < 0.58 {
                mix(dust, rock, (h - 0.34) / 0.24)
            } else {
                mix(rock, ice, (h - 0.62) / 0.08)
            };
            c = shade(mix(c, rgb(90, 84, 80), slope * 2.5), 0.92 + 0.16 * detail);
            let spec = if h > 0.62 {
                12.0 + 150.0 * ((h - 0.62) / 0.08).min(1.0)
            } else {
                12.0
            };
            let sv = spec as u8;
            s.image.put_pixel(px, py, image::Rgba(rgb(sv, sv, sv)));
            // Glowing lava channels in the lowest valleys.
            if h < 0.3 {
                let crack = noise::fbm2(Vec2::new(x, z) / 90.0, 3, 906).abs();
                if crack < 0.06 {
                    let k = (1.0 - crack / 0.06) * ((0.3 - h) / 0.06).min(1.0);
                    let lava = mix(rgb(255, 60, 10), rgb(255, 200, 60), k);
                    g.image.put_pixel(px, py, image::Rgba(shade(lava, k)));
                    c = mix(c, lava, k * 0.6);
                }
            }
            d.image.put_pixel(px, py, image::Rgba(c));
        }
    }
    AssetSet {
        name: "terrain".into(),
        mesh: m,
        diffuse: d.image,
        specular: s.image,
        glow: g.image,
        normal: None,
        shininess: 8.0,
        comment: format!(
            "Planet surface tile: {TERRAIN_QUADS}x{TERRAIN_QUADS} heightfield, {TERRAIN_SIZE} units square,\n\
             heights 0..{TERRAIN_HEIGHT} in +Y, centred on the origin; planar UVs, u along +X, v along +Z."
        ),
        lods: Vec::new(),
    }
}
