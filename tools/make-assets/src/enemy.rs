//! The enemy drone: a lathed hull with a glowing red eye at the nose, two swept fins with red
//! running lights and an orange engine glow at the back. In OBJ file coordinates (right-handed,
//! +Y up) its nose points along −Z, which the engine's import turns into +Z, the direction an
//! entity flies in. About 4.6 units long and 6 across the fins.

use glam::{Mat4, Vec2, Vec3};

use super::export::AssetSet;
use super::mesh::{Mesh, UvRect};
use super::noise::{self, Rng};
use super::paint::{Canvas, mix, rgb, shade};
use super::shapes::{self, bevel_box};

const TEXTURE: u32 = 256;
const HULL: [f32; 4] = [0.0, 0.0, 256.0, 128.0];
const FIN: [f32; 4] = [0.0, 128.0, 192.0, 64.0];
const EYE: [f32; 4] = [192.0, 128.0, 64.0, 64.0];
const ENGINE: [f32; 4] = [0.0, 192.0, 64.0, 64.0];
const STRIPE: [f32; 4] = [64.0, 192.0, 64.0, 64.0];
const EDGE: [f32; 4] = [128.0, 192.0, 64.0, 64.0];

fn uv(r: [f32; 4]) -> UvRect {
    UvRect::from_px(r[0], r[1], r[2], r[3], TEXTURE as f32)
}

/// A surface of revolution about the Z axis: `profile` is (z, radius) from back to nose; `s`
/// runs around, `t` along the profile.
fn lathe(mesh: &mut Mesh, profile: &[(f32, f32)], segments: usize, uv: UvRect) {
    let base = mesh.vertices.len() as u32;
    let n = profile.len();
    for (i, &(z, r)) in profile.iter().enumerate() {
        // The profile's slope gives the normal's tilt along the axis.
        let (z0, r0) = profile[i.saturating_sub(1)];
        let (z1, r1) = profile[(i + 1).min(n - 1)];
        let tilt = Vec2::new(-(r1 - r0), z1 - z0).normalize_or(Vec2::Y);
        for k in 0..=segments {
            let a = k as f32 / segments as f32 * std::f32::consts::TAU;
            let (c, s) = (a.cos(), a.sin());
            let normal = Vec3::new(c * tilt.y, s * tilt.y, tilt.x);
            mesh.vertex(
                Vec3::new(c * r, s * r, z),
                uv.at(k as f32 / segments as f32, i as f32 / (n - 1) as f32),
                normal,
            );
        }
    }
    let row = segments as u32 + 1;
    for i in 0..n as u32 - 1 {
        for k in 0..segments as u32 {
            let a = base + i * row + k;
            let b = a + row;
            mesh.triangle(a, b, b + 1);
            mesh.triangle(a, b + 1, a + 1);
        }
    }
}

pub fn drone() -> AssetSet {
    let mut m = Mesh::default();
    // Nose at −Z (the engine's +Z after import), engine at +Z.
    lathe(
        &mut m,
        &[
            (2.1, 0.05),
            (2.0, 0.55),
            (1.4, 1.0),
            (0.4, 1.25),
            (-0.8, 1.1),
            (-1.7, 0.7),
            (-2.3, 0.25),
            (-2.45, 0.02),
        ],
        24,
        uv(HULL),
    );
    // The eye, at the nose, and the engine glow behind.
    let mut eye = shapes::icosphere(2);
    for v in &mut eye.vertices {
        v.uv = uv(EYE).center();
    }
    m.append(
        &eye,
        Mat4::from_translation(Vec3::new(0.0, 0.0, -2.35)) * Mat4::from_scale(Vec3::splat(0.42)),
    );
    let mut engine = shapes::icosphere(2);
    for v in &mut engine.vertices {
        v.uv = uv(ENGINE).center();
    }
    m.append(
        &engine,
        Mat4::from_translation(Vec3::new(0.0, 0.0, 2.05))
            * Mat4::from_scale(Vec3::new(0.6, 0.6, 0.3)),
    );
    // Fins: thin bevelled plates, swept back and tipped down, with a lit stripe on the tips.
    for side in [-1.0f32, 1.0] {
        let fin = bevel_box(Vec3::new(1.5, 0.07, 0.75), 0.05, uv(FIN), uv(EDGE));
        let place = Mat4::from_translation(Vec3::new(side * 2.2, -0.1, 0.5))
            * Mat4::from_rotation_y(side * 0.35)
            * Mat4::from_rotation_z(side * -0.18);
        m.append(&fin, place);
        let tip = bevel_box(Vec3::new(0.12, 0.14, 0.8), 0.04, uv(STRIPE), uv(STRIPE));
        m.append(
            &tip,
            place * Mat4::from_translation(Vec3::new(side * 1.55, 0.0, 0.0)),
        );
    }
    m.orient_by_normals();

    let mut d = Canvas::new(TEXTURE, rgb(60, 62, 70));
    let mut s = Canvas::new(TEXTURE, rgb(70, 70, 70));
    let mut g = Canvas::new(TEXTURE, rgb(0, 0, 0));
    let mut rng = Rng::new(4242);
    // Hull: gunmetal plates with dark seams and a few red warning marks.
    let [hx, hy, hw, hh] = HULL;
    for j in 0..4 {
        for i in 0..8 {
            let (x, y) = (hx + i as f32 * hw / 8.0, hy + j as f32 * hh / 4.0);
            let tone = 0.85 + 0.3 * noise::value2(Vec2::new(i as f32, j as f32), 77);
            d.rect(
                x + 1.0,
                y + 1.0,
                hw / 8.0 - 2.0,
                hh / 4.0 - 2.0,
                shade(rgb(82, 86, 96), tone),
            );
            s.rect(
                x + 1.0,
                y + 1.0,
                hw / 8.0 - 2.0,
                hh / 4.0 - 2.0,
                rgb(150, 150, 150),
            );
            if rng.f32() > 0.8 {
                d.rect(x + 6.0, y + 6.0, 8.0, 4.0, rgb(150, 30, 24));
            }
        }
    }
    // A ring of small red lights around the widest part of the hull.
    for i in 0..16 {
        let x = hx + i as f32 * hw / 16.0 + 4.0;
        let y = hy + hh * 0.38;
        d.rect(x, y, 6.0, 4.0, rgb(200, 40, 30));
        g.rect(x, y, 6.0, 4.0, rgb(255, 40, 25));
    }
    let [fx, fy, fw, fh] = FIN;
    d.rect(fx, fy, fw, fh, rgb(48, 50, 58));
    s.rect(fx, fy, fw, fh, rgb(110, 110, 110));
    for k in 0..6 {
        let x = fx + k as f32 * fw / 6.0;
        d.line(x, fy, x + 16.0, fy + fh, 3.0, rgb(70, 72, 80));
    }
    for (r, c) in [
        (EYE, rgb(255, 30, 20)),
        (ENGINE, rgb(255, 140, 40)),
        (STRIPE, rgb(255, 50, 30)),
    ] {
        d.rect(r[0], r[1], r[2], r[3], shade(c, 0.8));
        g.rect(r[0], r[1], r[2], r[3], c);
        s.rect(r[0], r[1], r[2], r[3], rgb(230, 230, 230));
    }
    let [ex, ey, ew, eh] = EDGE;
    d.rect(
        ex,
        ey,
        ew,
        eh,
        mix(rgb(82, 86, 96), rgb(200, 200, 210), 0.5),
    );
    s.rect(ex, ey, ew, eh, rgb(220, 220, 220));
    AssetSet {
        name: "drone".into(),
        mesh: m,
        diffuse: d.image,
        specular: s.image,
        glow: g.image,
        normal: None,
        shininess: 48.0,
        comment: "Enemy drone: lathed hull, red eye at the nose (+Z in the engine), two swept\n\
                  fins with red tips, orange engine glow at the back. About 4.6 long, 6 wide."
            .into(),
        lods: Vec::new(),
    }
}
