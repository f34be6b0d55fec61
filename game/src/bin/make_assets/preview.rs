//! A software preview renderer: z-buffered triangles, perspective-correct attributes and the
//! seed's Phong model per pixel, so the generated assets can be looked at without a GPU.
//!
//! result = c_d·diffuse·sat(n·l) + c_s·specular·sat(r·v)^s + c_a·diffuse + c_g·glow
//! with c_d = 0.5, c_s = 0.4, c_a = 0.1, c_g = 0.5 and s = 20. Diffuse and glow textures are
//! decoded as sRGB, specular as linear, and the result is encoded back to sRGB, as the engine does.

use std::path::Path;

use anyhow::{Context, Result};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4Swizzles};
use image::RgbaImage;

use super::export::LoadedObj;
use super::noise::Rng;

const C_DIFFUSE: f32 = 0.5;
const C_SPECULAR: f32 = 0.4;
const C_AMBIENT: f32 = 0.1;
const C_GLOW: f32 = 0.5;
const SHININESS: f32 = 20.0;

#[derive(Debug)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

impl Texture {
    pub fn load(path: &Path, srgb: bool) -> Result<Self> {
        let image = image::open(path)
            .with_context(|| format!("reading texture {}", path.display()))?
            .to_rgba8();
        let decode = |v: u8| {
            let f = v as f32 / 255.0;
            if srgb { srgb_to_linear(f) } else { f }
        };
        Ok(Self {
            width: image.width(),
            height: image.height(),
            texels: image
                .pixels()
                .map(|p| Vec3::new(decode(p.0[0]), decode(p.0[1]), decode(p.0[2])))
                .collect(),
        })
    }

    /// Bilinear, clamped to the edge; `v` = 0 is the bottom row (OBJ convention).
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let x = (uv.x * self.width as f32 - 0.5).clamp(0.0, self.width as f32 - 1.0);
        let y = ((1.0 - uv.y) * self.height as f32 - 0.5).clamp(0.0, self.height as f32 - 1.0);
        let (x0, y0) = (x.floor() as u32, y.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let t = |x: u32, y: u32| self.texels[(y * self.width + x) as usize];
        let top = t(x0, y0).lerp(t(x1, y0), fx);
        let bottom = t(x0, y1).lerp(t(x1, y1), fx);
        top.lerp(bottom, fy)
    }
}

/// One mesh to draw, with its textures and where it sits in the world.
#[derive(Debug)]
pub struct Item {
    pub obj: LoadedObj,
    pub diffuse: Texture,
    pub specular: Texture,
    pub glow: Texture,
    /// Includes the importer's handedness change (negate Z) as its first step.
    pub world_from_file: Mat4,
}

impl Item {
    pub fn load(obj_path: &Path, world_from_obj_engine: Mat4) -> Result<Self> {
        let obj = super::export::load_obj(obj_path)?;
        Ok(Self {
            diffuse: Texture::load(&obj.diffuse, true)?,
            specular: Texture::load(&obj.specular, false)?,
            glow: Texture::load(&obj.glow, true)?,
            obj,
            world_from_file: world_from_obj_engine * Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0)),
        })
    }
}

#[derive(Debug, Clone, Copy)]
pub struct Camera {
    /// Left-handed view space: +X right, +Y up, +Z forward.
    pub view_from_world: Mat4,
    pub fov_y_radians: f32,
    pub near: f32,
}

#[derive(Debug, Clone, Copy)]
struct ClipVertex {
    view: Vec3,
    world: Vec3,
    normal: Vec3,
    uv: Vec2,
}

impl ClipVertex {
    fn lerp(&self, o: &Self, t: f32) -> Self {
        Self {
            view: self.view.lerp(o.view, t),
            world: self.world.lerp(o.world, t),
            normal: self.normal.lerp(o.normal, t),
            uv: self.uv.lerp(o.uv, t),
        }
    }
}

/// Renders `items` at `width`×`height` (supersampled `ss`×`ss`), over black space with stars.
/// `light_dir` points towards the light, in world space.
pub fn render(
    items: &[Item],
    camera: Camera,
    light_dir: Vec3,
    width: u32,
    height: u32,
    ss: u32,
) -> RgbaImage {
    let (w, h) = (width * ss, height * ss);
    let mut color = vec![Vec3::ZERO; (w * h) as usize];
    let mut depth = vec![f32::INFINITY; (w * h) as usize];
    // Stars: fixed pseudo-random pixels, a few of them a little bigger and tinted.
    let mut rng = Rng::new(42);
    for _ in 0..(width * height / 900) {
        let (x, y) = ((rng.f32() * w as f32) as u32, (rng.f32() * h as f32) as u32);
        let b = rng.f32().powi(3) * 0.9 + 0.1;
        let tint = Vec3::new(0.8 + 0.2 * rng.f32(), 0.85, 0.8 + 0.2 * rng.f32()) * b;
        let r = if rng.f32() > 0.9 { ss + 1 } else { ss };
        for dy in 0..r {
            for dx in 0..r {
                if x + dx < w && y + dy < h {
                    color[((y + dy) * w + x + dx) as usize] = tint;
                }
            }
        }
    }
    let world_from_view = camera.view_from_world.inverse();
    let eye = world_from_view.w_axis.xyz();
    let l = light_dir.normalize();
    let tan_y = (camera.fov_y_radians * 0.5).tan();
    let tan_x = tan_y * width as f32 / height as f32;
    for item in items {
        let normal_matrix = Mat3::from_mat4(item.world_from_file).inverse().transpose();
        let obj = &item.obj;
        for tri in obj.corners.chunks_exact(3) {
            let file_pos = [0, 1, 2].map(|k| obj.positions[tri[k][0]]);
            let geometric =
                normal_matrix * (file_pos[1] - file_pos[0]).cross(file_pos[2] - file_pos[0]);
            let verts = [0, 1, 2].map(|k| {
                let world = item.world_from_file.transform_point3(file_pos[k]);
                ClipVertex {
                    view: camera.view_from_world.transform_point3(world),
                    world,
                    normal: normal_matrix * obj.normals[tri[k][2]],
                    uv: obj.uvs[tri[k][1]],
                }
            });
            // Back faces (seen against their counter-clockwise winding) are culled.
            if geometric.dot(eye - verts[0].world) <= 0.0 {
                continue;
            }
            // Clip against the near plane.
            let mut poly: Vec<ClipVertex> = Vec::with_capacity(4);
            for k in 0..3 {
                let (a, b) = (verts[k], verts[(k + 1) % 3]);
                let (ina, inb) = (a.view.z > camera.near, b.view.z > camera.near);
                if ina {
                    poly.push(a);
                }
                if ina != inb {
                    let t = (camera.near - a.view.z) / (b.view.z - a.view.z);
                    poly.push(a.lerp(&b, t));
                }
            }
            for k in 1..poly.len().saturating_sub(1) {
                let tri = [poly[0], poly[k], poly[k + 1]];
                let screen = tri.map(|v| {
                    Vec2::new(
                        (v.view.x / (v.view.z * tan_x) + 1.0) * 0.5 * w as f32,
                        (1.0 - v.view.y / (v.view.z * tan_y)) * 0.5 * h as f32,
                    )
                });
                let area = edge(screen[0], screen[1], screen[2]);
                if area.abs() < 1e-9 {
                    continue;
                }
                let min = screen[0].min(screen[1]).min(screen[2]).max(Vec2::ZERO);
                let max = screen[0]
                    .max(screen[1])
                    .max(screen[2])
                    .min(Vec2::new(w as f32 - 1.0, h as f32 - 1.0));
                if min.x > max.x || min.y > max.y {
                    continue;
                }
                let inv_z = tri.map(|v| 1.0 / v.view.z);
                for py in min.y as u32..=max.y as u32 {
                    for px in min.x as u32..=max.x as u32 {
                        let p = Vec2::new(px as f32 + 0.5, py as f32 + 0.5);
                        let b0 = edge(screen[1], screen[2], p) / area;
                        let b1 = edge(screen[2], screen[0], p) / area;
                        let b2 = 1.0 - b0 - b1;
                        if b0 < 0.0 || b1 < 0.0 || b2 < 0.0 {
                            continue;
                        }
                        let wz = [b0 * inv_z[0], b1 * inv_z[1], b2 * inv_z[2]];
                        let z = 1.0 / (wz[0] + wz[1] + wz[2]);
                        let idx = (py * w + px) as usize;
                        if z >= depth[idx] {
                            continue;
                        }
                        depth[idx] = z;
                        let mix3 = |f: &dyn Fn(&ClipVertex) -> Vec3| {
                            (f(&tri[0]) * wz[0] + f(&tri[1]) * wz[1] + f(&tri[2]) * wz[2]) * z
                        };
                        let world = mix3(&|v| v.world);
                        let n = mix3(&|v| v.normal).normalize_or(Vec3::Y);
                        let uv = (tri[0].uv * wz[0] + tri[1].uv * wz[1] + tri[2].uv * wz[2]) * z;
                        let diffuse = item.diffuse.sample(uv);
                        let specular = item.specular.sample(uv);
                        let glow = item.glow.sample(uv);
                        let r = (-l).reflect(n);
                        let v = (eye - world).normalize_or(Vec3::Z);
                        color[idx] = C_DIFFUSE * diffuse * n.dot(l).clamp(0.0, 1.0)
                            + C_SPECULAR * specular * r.dot(v).clamp(0.0, 1.0).powf(SHININESS)
                            + C_AMBIENT * diffuse
                            + C_GLOW * glow;
                    }
                }
            }
        }
    }
    let mut out = RgbaImage::new(width, height);
    for (x, y, p) in out.enumerate_pixels_mut() {
        let mut sum = Vec3::ZERO;
        for dy in 0..ss {
            for dx in 0..ss {
                sum += color[((y * ss + dy) * w + x * ss + dx) as usize].min(Vec3::ONE);
            }
        }
        let c = sum / (ss * ss) as f32;
        let e = |v: f32| (linear_to_srgb(v) * 255.0).round() as u8;
        p.0 = [e(c.x), e(c.y), e(c.z), 255];
    }
    out
}

fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}
