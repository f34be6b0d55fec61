//! The scene file's `sprites:` and `emitters:`: their serde types, their checks (finite
//! numbers, positive sizes and lifetimes, bounded particle counts, with the file and line of
//! the offending entry) and their spawning as [`SceneEntity`]s (despawned on reload like the
//! scene's other entities).
use super::components::SceneEntity;
use super::error::SceneError;
use super::format::{TransformDesc, line_of};
use crate::assets::{Handle, TextureData, TextureRole};
use crate::particles::{ParticleBurst, ParticleEmitter, SheetFrames};
use crate::ron_file::RonFileError;
use crate::sprite::{Sprite, SpriteAnimation, SpriteBlend, UvRect};
use crate::transform::Transform;
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use glam::{EulerRot, Quat, Vec2, Vec3, Vec4};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

/// The most particles one emitter of a scene file may hold.
pub const MAX_SCENE_PARTICLES: u32 = 100_000;

/// How a sprite or particle blends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum BlendDesc {
    /// Alpha blending, sorted back to front.
    #[default]
    Alpha,
    /// Additive (glows, fire).
    Additive,
}

impl From<BlendDesc> for SpriteBlend {
    fn from(b: BlendDesc) -> Self {
        match b {
            BlendDesc::Alpha => SpriteBlend::Alpha,
            BlendDesc::Additive => SpriteBlend::Additive,
        }
    }
}

/// Cells of a sprite sheet: `count` cells of `columns × rows` from cell `first` (row by row
/// from the top-left); `count` 0 means every cell from `first` on.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetDesc {
    /// Cells across.
    pub columns: u32,
    /// Cells down.
    pub rows: u32,
    /// First cell.
    #[serde(default)]
    pub first: u32,
    /// Cells played.
    #[serde(default)]
    pub count: u32,
    /// Seconds per frame (sprites only; particles play their cells over their life).
    #[serde(default = "default_frame_secs")]
    pub frame_secs: f32,
    /// Loop (sprites only); `false` plays once and stays on the last frame.
    #[serde(default = "yes")]
    pub looped: bool,
}

fn default_frame_secs() -> f32 {
    0.1
}

fn yes() -> bool {
    true
}

/// A camera-facing sprite.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpriteDesc {
    /// A name for errors and the panel.
    pub name: String,
    /// Image (sRGB with alpha), relative to the scene file; none: a plain quad.
    #[serde(default)]
    pub texture: Option<String>,
    /// Width and height, world units.
    #[serde(default = "unit_size")]
    pub size: (f32, f32),
    /// Linear RGBA.
    #[serde(default = "white")]
    pub color: [f32; 4],
    /// Blend mode.
    #[serde(default)]
    pub blend: BlendDesc,
    /// Sheet animation; none shows the whole texture.
    #[serde(default)]
    pub sheet: Option<SheetDesc>,
    /// Placement (only the translation matters to the quad; children inherit the rest).
    #[serde(default)]
    pub transform: TransformDesc,
    /// An entity's name, or `"camera"`.
    #[serde(default)]
    pub parent: Option<String>,
}

fn unit_size() -> (f32, f32) {
    (1.0, 1.0)
}

fn white() -> [f32; 4] {
    [1.0; 4]
}

fn transparent_white() -> [f32; 4] {
    [1.0, 1.0, 1.0, 0.0]
}

/// A particle emitter (see [`ParticleEmitter`] for what each field does).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmitterDesc {
    /// A name for errors and the panel.
    pub name: String,
    /// Particle image, relative to the scene file; none: plain quads.
    pub texture: Option<String>,
    /// Particles per second.
    pub rate: f32,
    /// `(at_secs, count)` bursts.
    pub bursts: Vec<(f32, u32)>,
    /// Seconds the rate emits; none: for ever.
    pub duration: Option<f32>,
    /// Lifetime range, seconds.
    pub lifetime: (f32, f32),
    /// Initial speed range, units per second.
    pub speed: (f32, f32),
    /// Particles are born inside a ball of this radius around the emitter.
    pub radius: f32,
    /// Cone axis in the emitter's space.
    pub axis: [f32; 3],
    /// Cone half angle, degrees.
    pub cone_degrees: f32,
    /// World acceleration.
    pub gravity: [f32; 3],
    /// Velocity decay per second.
    pub drag: f32,
    /// Size at birth and at death.
    pub size: (f32, f32),
    /// Linear RGBA at birth.
    pub color_start: [f32; 4],
    /// Linear RGBA at death.
    pub color_end: [f32; 4],
    /// Sheet cells over life.
    pub frames: Option<SheetDesc>,
    /// Blend mode.
    pub blend: BlendDesc,
    /// Most particles alive (at most [`MAX_SCENE_PARTICLES`]).
    pub max_particles: u32,
    /// Random seed.
    pub seed: u64,
    /// Placement.
    pub transform: TransformDesc,
    /// An entity's name, or `"camera"`.
    pub parent: Option<String>,
}

impl Default for EmitterDesc {
    fn default() -> Self {
        let e = ParticleEmitter::default();
        Self {
            name: String::new(),
            texture: None,
            rate: e.rate_per_second,
            bursts: Vec::new(),
            duration: None,
            lifetime: e.lifetime_secs,
            speed: e.speed,
            radius: 0.0,
            axis: [0.0, 0.0, 1.0],
            cone_degrees: e.cone_half_angle_radians.to_degrees(),
            gravity: [0.0; 3],
            drag: 0.0,
            size: e.size,
            color_start: white(),
            color_end: transparent_white(),
            frames: None,
            blend: BlendDesc::Alpha,
            max_particles: e.max_particles,
            seed: 0,
            transform: TransformDesc::default(),
            parent: None,
        }
    }
}

/// Where an effect hangs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EffectParent {
    Root,
    Camera,
    /// Index into the scene's `entities`.
    Entity(usize),
}

#[derive(Debug, Clone)]
pub(crate) enum EffectKind {
    Sprite(Sprite, Option<SpriteAnimation>),
    Emitter(Box<ParticleEmitter>),
}

/// A checked sprite or emitter with its textures loaded.
#[derive(Debug, Clone)]
pub(crate) struct EffectPlan {
    name: String,
    transform: Transform,
    parent: EffectParent,
    kind: EffectKind,
}

/// What checking needs: the file (for lines), its folder and the entity names.
pub(crate) struct EffectContext<'a> {
    pub scene_path: &'a Path,
    pub text: &'a str,
    pub dir: &'a Path,
    pub by_name: &'a HashMap<&'a str, usize>,
}

impl EffectContext<'_> {
    fn invalid(&self, name: &str, message: String) -> SceneError {
        let quoted = format!("\"{name}\"");
        let needle = if self.text.contains(&quoted) {
            quoted.as_str()
        } else {
            name
        };
        RonFileError::Invalid {
            path: self.scene_path.to_path_buf(),
            line: line_of(self.text, needle),
            message,
        }
        .into()
    }

    fn parent(&self, name: &str, parent: Option<&str>) -> Result<EffectParent, SceneError> {
        match parent {
            None => Ok(EffectParent::Root),
            Some("camera") => Ok(EffectParent::Camera),
            Some(p) => {
                self.by_name
                    .get(p)
                    .map(|&i| EffectParent::Entity(i))
                    .ok_or_else(|| {
                        self.invalid(
                    name,
                    format!("`{name}`: parent `{p}` is not an entity of this scene (nor `camera`)"),
                )
                    })
            }
        }
    }

    fn transform(&self, name: &str, t: &TransformDesc) -> Result<Transform, SceneError> {
        let all = t.translation.iter().chain(&t.rotation).chain(&t.scale);
        if !all.clone().all(|v| v.is_finite()) || t.scale.contains(&0.0) {
            return Err(self.invalid(
                name,
                format!("`{name}`: transform numbers must be finite and scales non-zero"),
            ));
        }
        let [x, y, z] = t.rotation.map(f32::to_radians);
        Ok(Transform::from_translation(Vec3::from(t.translation))
            .with_rotation(Quat::from_euler(EulerRot::YXZ, y, x, z))
            .with_scale(Vec3::from(t.scale)))
    }

    fn texture(
        &self,
        world: &mut World,
        file: Option<&str>,
        warnings: &mut Vec<String>,
    ) -> Option<Handle<TextureData>> {
        let file = file?;
        Some(super::spawn::load_texture(
            world,
            &self.dir.join(file),
            TextureRole::Diffuse,
            warnings,
        ))
    }

    fn sheet(&self, name: &str, s: &SheetDesc) -> Result<SheetFrames, SceneError> {
        let cells = s.columns.saturating_mul(s.rows);
        if s.columns == 0 || s.rows == 0 || cells > 4096 || s.first >= cells {
            return Err(self.invalid(
                name,
                format!(
                    "`{name}`: a sheet needs 1..=4096 cells and `first` inside it (got {}×{}, first {})",
                    s.columns, s.rows, s.first
                ),
            ));
        }
        if !(s.frame_secs.is_finite() && s.frame_secs > 0.0) {
            return Err(self.invalid(name, format!("`{name}`: frame_secs must be positive")));
        }
        let count = if s.count == 0 {
            cells - s.first
        } else {
            s.count
        };
        Ok(SheetFrames {
            columns: s.columns,
            rows: s.rows,
            first: s.first,
            count,
        })
    }
}

fn finite(values: &[f32]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Checks every sprite and emitter of the file and loads their textures.
pub(crate) fn plan_effects(
    world: &mut World,
    cx: &EffectContext<'_>,
    sprites: &[SpriteDesc],
    emitters: &[EmitterDesc],
    warnings: &mut Vec<String>,
) -> Result<Vec<EffectPlan>, SceneError> {
    let mut plans = Vec::with_capacity(sprites.len() + emitters.len());
    for s in sprites {
        let name = s.name.as_str();
        if !finite(&[s.size.0, s.size.1]) || s.size.0 <= 0.0 || s.size.1 <= 0.0 || !finite(&s.color)
        {
            return Err(cx.invalid(
                name,
                format!("sprite `{name}`: size must be positive and colour finite"),
            ));
        }
        let animation = match &s.sheet {
            None => None,
            Some(sheet) => {
                let f = cx.sheet(name, sheet)?;
                let a = SpriteAnimation::new(f.columns, f.rows, f.first, f.count, sheet.frame_secs);
                Some(if sheet.looped { a } else { a.once() })
            }
        };
        let sprite = Sprite {
            size: Vec2::new(s.size.0, s.size.1),
            color: Vec4::from_array(s.color),
            texture: cx.texture(world, s.texture.as_deref(), warnings),
            uv_rect: animation.map_or(UvRect::FULL, |a| a.current_uv()),
            blend: s.blend.into(),
            rotation_radians: 0.0,
        };
        plans.push(EffectPlan {
            name: s.name.clone(),
            transform: cx.transform(name, &s.transform)?,
            parent: cx.parent(name, s.parent.as_deref())?,
            kind: EffectKind::Sprite(sprite, animation),
        });
    }
    for e in emitters {
        let name = e.name.as_str();
        let numbers = [
            e.rate,
            e.lifetime.0,
            e.lifetime.1,
            e.speed.0,
            e.speed.1,
            e.cone_degrees,
            e.drag,
            e.size.0,
            e.size.1,
            e.duration.unwrap_or(0.0),
            e.radius,
        ];
        let vectors = e
            .axis
            .iter()
            .chain(&e.gravity)
            .chain(&e.color_start)
            .chain(&e.color_end);
        let ok = finite(&numbers)
            && vectors.copied().all(f32::is_finite)
            && e.bursts.iter().all(|b| b.0.is_finite() && b.0 >= 0.0)
            && e.rate >= 0.0
            && e.lifetime.0 > 0.0
            && e.lifetime.1 >= e.lifetime.0
            && e.speed.1 >= e.speed.0
            && e.drag >= 0.0
            && e.radius >= 0.0
            && e.size.0 >= 0.0
            && e.size.1 >= 0.0
            && Vec3::from(e.axis).length_squared() > 0.0;
        if !ok {
            return Err(cx.invalid(
                name,
                format!(
                    "emitter `{name}`: numbers must be finite, rate, drag and sizes not negative, \
                     lifetime positive, ranges (low, high) and the axis non-zero"
                ),
            ));
        }
        if e.max_particles > MAX_SCENE_PARTICLES {
            return Err(cx.invalid(
                name,
                format!(
                    "emitter `{name}`: max_particles {} is more than {MAX_SCENE_PARTICLES}",
                    e.max_particles
                ),
            ));
        }
        let frames = match &e.frames {
            None => None,
            Some(s) => Some(cx.sheet(name, s)?),
        };
        let emitter = ParticleEmitter {
            rate_per_second: e.rate,
            bursts: e
                .bursts
                .iter()
                .map(|&(at_secs, count)| ParticleBurst { at_secs, count })
                .collect(),
            duration_secs: e.duration,
            lifetime_secs: e.lifetime,
            speed: e.speed,
            spawn_radius: e.radius,
            axis: Vec3::from(e.axis),
            cone_half_angle_radians: e.cone_degrees.to_radians(),
            gravity: Vec3::from(e.gravity),
            drag: e.drag,
            size: e.size,
            color: (
                Vec4::from_array(e.color_start),
                Vec4::from_array(e.color_end),
            ),
            texture: cx.texture(world, e.texture.as_deref(), warnings),
            frames,
            blend: e.blend.into(),
            max_particles: e.max_particles,
            seed: e.seed,
            despawn_when_finished: false,
        };
        plans.push(EffectPlan {
            name: e.name.clone(),
            transform: cx.transform(name, &e.transform)?,
            parent: cx.parent(name, e.parent.as_deref())?,
            kind: EffectKind::Emitter(Box::new(emitter)),
        });
    }
    Ok(plans)
}

/// Spawns the planned effects as [`SceneEntity`]s; `entity(i)` is the scene's `i`th entity.
/// Returns how many were spawned.
pub(crate) fn spawn_effects(
    world: &mut World,
    plans: &[EffectPlan],
    camera: Entity,
    entity: impl Fn(usize) -> Option<Entity>,
) -> usize {
    for plan in plans {
        let tag = SceneEntity {
            name: plan.name.clone(),
        };
        let mut e = world.spawn((tag, plan.transform));
        match &plan.kind {
            EffectKind::Sprite(sprite, animation) => {
                e.insert(*sprite);
                if let Some(a) = animation {
                    e.insert(*a);
                }
            }
            EffectKind::Emitter(emitter) => {
                e.insert((**emitter).clone());
            }
        }
        let parent = match plan.parent {
            EffectParent::Root => None,
            EffectParent::Camera => Some(camera),
            EffectParent::Entity(i) => entity(i),
        };
        if let Some(p) = parent {
            e.insert(ChildOf(p));
        }
    }
    plans.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load_scene;

    fn scene_file(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("scene-effects-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join(name);
        let _ = std::fs::write(&path, text);
        path
    }

    fn world() -> World {
        let mut world = World::new();
        super::super::spawn::init_resources(&mut world);
        world
    }

    #[test]
    fn sprites_and_emitters_spawn_as_scene_entities_and_reload_replaces_them() {
        let path = scene_file(
            "fx.ron",
            r#"(
                sprites: [
                    (name: "hud-dot", parent: Some("camera"), transform: (translation: (0, 0, 5)), size: (0.5, 0.25), blend: Additive),
                    (name: "blast", size: (4, 4), sheet: (columns: 4, rows: 4, frame_secs: 0.05, looped: false)),
                ],
                emitters: [
                    (name: "sparks", rate: 30, lifetime: (0.5, 1.0), cone_degrees: 20, max_particles: 64, seed: 9),
                ],
            )"#,
        );
        let mut w = world();
        let camera = load_scene(&mut w, &path).map_err(|e| e.to_string());
        assert!(camera.is_ok(), "{camera:?}");
        let count = |w: &mut World| {
            (
                w.query::<(&Sprite, &SceneEntity)>().iter(w).count(),
                w.query::<(&ParticleEmitter, &SceneEntity)>()
                    .iter(w)
                    .count(),
            )
        };
        assert_eq!(count(&mut w), (2, 1));
        let dot = w
            .query::<(&Sprite, &SceneEntity, &ChildOf)>()
            .iter(&w)
            .find(|(_, tag, _)| tag.name == "hud-dot")
            .map(|(s, _, parent)| (s.size, s.blend, Ok(parent.parent())));
        assert_eq!(
            dot,
            Some((Vec2::new(0.5, 0.25), SpriteBlend::Additive, camera.clone())),
            "a sprite parented to the camera"
        );
        let blast = w.query::<&SpriteAnimation>().iter(&w).next().copied();
        assert_eq!(blast.map(|a| (a.count, a.is_finished())), Some((16, false)));
        let sparks = w.query::<&ParticleEmitter>().iter(&w).next().cloned();
        assert_eq!(sparks.map(|e| (e.max_particles, e.seed)), Some((64, 9)));
        assert!(load_scene(&mut w, &path).is_ok());
        assert_eq!(count(&mut w), (2, 1), "a reload replaces, never duplicates");
    }

    #[test]
    fn bad_effects_are_errors_naming_file_and_line() {
        for (text, needle) in [
            (
                "(\n  emitters: [\n    (name: \"e\", lifetime: (-1, 2)),\n  ],\n)",
                ":3: emitter `e`",
            ),
            (
                "(\n  emitters: [\n\n    (name: \"big\", max_particles: 100000000),\n  ],\n)",
                ":4: emitter `big`: max_particles",
            ),
            (
                "(\n  sprites: [\n    (name: \"s\", size: (0, 1)),\n  ],\n)",
                ":3: sprite `s`",
            ),
            (
                "(\n  sprites: [\n    (name: \"s\", parent: Some(\"nobody\")),\n  ],\n)",
                ":3: `s`: parent `nobody`",
            ),
            (
                "(\n  sprites: [\n    (name: \"s\", sheet: (columns: 0, rows: 4)),\n  ],\n)",
                ":3: `s`: a sheet",
            ),
        ] {
            let path = scene_file("bad-fx.ron", text);
            let err = load_scene(&mut world(), &path)
                .map(|_| ())
                .map_err(|e| e.to_string());
            assert!(
                err.as_ref()
                    .is_err_and(|e| e.contains(needle) && e.contains("bad-fx.ron")),
                "expected `{needle}`: {err:?}"
            );
        }
    }
}
