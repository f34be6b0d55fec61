//! Terrains for the GPU tests: rolling hills with colour and normal maps, added to an app,
//! and a camera to look at them.
use bevy_ecs::entity::Entity;
use engine::app::App;
use engine::assets::{Assets, ColorSpace, TextureData};
use engine::camera::Camera;
use engine::terrain::{Terrain, TerrainData};
use engine::transform::Transform;
use glam::Vec3;

/// Rolling hills, several octaves, 0..1.
pub fn hills(side: u32, size: f32, height_scale: f32) -> TerrainData {
    TerrainData::from_fn(side, size, height_scale, |x, z| {
        let u = x / size * std::f32::consts::TAU;
        let v = z / size * std::f32::consts::TAU;
        (0.45
            + 0.25 * (1.3 * u).sin() * (1.1 * v).cos()
            + 0.12 * (3.7 * u + 0.4).sin() * (2.9 * v + 1.0).sin()
            + 0.06 * (9.1 * u).cos() * (7.3 * v + 0.3).sin()
            + 0.02 * (31.0 * u + v).sin())
        .clamp(0.0, 1.0)
    })
    .expect("field")
}

/// Hills with a colour map by height (green valleys, brown slopes, no magenta anywhere) and
/// the normal map computed from the heights.
pub fn coloured_hills(side: u32, size: f32) -> TerrainData {
    let scale = 300.0;
    let mut t = hills(side, size, scale);
    let n = 256u32;
    let (mut color, mut normal) = (Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..n {
            let x = size * (i as f32 / (n - 1) as f32 - 0.5);
            let z = size * (j as f32 / (n - 1) as f32 - 0.5);
            let h = t.height_at(x, z).unwrap_or(0.0) / scale;
            let c = Vec3::new(60.0, 140.0, 50.0).lerp(Vec3::new(150.0, 110.0, 60.0), h);
            color.extend([c.x as u8, c.y as u8, c.z as u8, 255]);
            let nn = t.normal_at(x, z).unwrap_or(Vec3::Y) * 0.5 + Vec3::splat(0.5);
            normal.extend([
                (nn.x * 255.0) as u8,
                (nn.y * 255.0) as u8,
                (nn.z * 255.0) as u8,
                255,
            ]);
        }
    }
    t.color = TextureData::from_rgba8(n, n, color, ColorSpace::Srgb);
    t.normal = TextureData::from_rgba8(n, n, normal, ColorSpace::Linear);
    t
}

pub fn add_terrain(app: &mut App, data: TerrainData) {
    app.world_mut().init_resource::<Assets<TerrainData>>();
    let handle = app
        .world_mut()
        .resource_mut::<Assets<TerrainData>>()
        .add(data);
    app.world_mut().spawn((
        Terrain::new(handle),
        Transform::from_translation(Vec3::new(0.0, -100.0, 0.0)),
    ));
}

pub fn camera(app: &mut App, eye: Vec3, forward: Vec3) -> Entity {
    let mut t = Transform::from_translation(eye);
    t.look_to(forward, Vec3::Y);
    let cam = Camera {
        far: 20_000.0,
        ..Camera::default()
    };
    app.world_mut().spawn((cam, t)).id()
}
