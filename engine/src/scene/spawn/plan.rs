//! Planning a scene: [`prepare_scene`] reads and checks the file and turns each entity and
//! scatter copy into a [`Plan`] (its transform, its parent resolved by name or the camera, its
//! layer and the parts it draws, loaded into the asset stores), without touching any entity.
//! The [`PreparedScene`] it returns is what `apply.rs` spawns.
use super::import::{Part, load_model, load_texture, model_parts};
use crate::ron_file::{RonFileError, line_of_from};
use crate::scene::components::MaterialOverrides;
use crate::scene::error::SceneError;
use crate::scene::format::{
    CameraDesc, EntityDesc, Layer, MaterialDesc, ScatterDesc, SceneFile, TransformDesc, line_of,
};
use crate::scene::{effects, skybox, terrain as scene_terrain};
use crate::{
    assets::{CubemapData, Handle, MeshData, TextureRole},
    render::MeshLods,
    rng::Rng,
    transform::Transform,
};
use bevy_ecs::prelude::*;
use glam::{EulerRot, Quat, Vec3};
use std::{
    collections::HashMap,
    path::{Path, PathBuf},
};

/// Where a planned entity hangs: at the root, on the player camera, or on the entity planned
/// at this index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ParentRef {
    Root,
    Camera,
    Entity(usize),
}

/// One entity to spawn (a file entity or a scatter copy), resolved and with its parts loaded.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    pub(super) name: String,
    pub(super) transform: Transform,
    pub(super) parent: ParentRef,
    pub(super) layer: Layer,
    pub(super) parts: Vec<Part>,
}

/// A scene whose assets are loaded and whose references are resolved, ready to replace the
/// current one with [`apply_scene`](super::apply_scene).
#[derive(Debug)]
pub struct PreparedScene {
    pub(super) path: PathBuf,
    pub(super) file: SceneFile,
    pub(super) plans: Vec<Plan>,
    pub(super) effects: Vec<effects::EffectPlan>,
    pub(super) warnings: Vec<String>,
    /// The `skybox` field's cubemap, loaded (not yet in any store).
    pub(super) skybox: Option<CubemapData>,
    /// The `terrain` field's data, loaded (not yet in any store).
    pub(super) terrain: Option<scene_terrain::LoadedTerrain>,
    /// The `mesh_lods` field: the levels of each listed mesh, by the mesh's handle.
    pub(super) lods: HashMap<Handle<MeshData>, MeshLods>,
}

/// Reads, parses, validates and loads the scene at `path` into `world`'s asset stores, without
/// touching any entity.
pub fn prepare_scene(world: &mut World, path: &Path) -> Result<PreparedScene, SceneError> {
    super::init_resources(world);
    let (file, text) = SceneFile::load(path)?;
    let mut loader = Loader {
        world,
        scene_path: path,
        text: &text,
        dir: path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        warnings: Vec::new(),
    };
    check_camera(&loader, &file.camera)?;
    let skybox = match &file.skybox {
        Some(folder) => Some(skybox::load(
            loader.world,
            path,
            &text,
            &loader.dir.join(folder),
        )?),
        None => None,
    };
    let terrain = match &file.terrain {
        Some(desc) => Some(scene_terrain::load(path, &text, &loader.dir, desc)?),
        None => None,
    };
    let lods = loader.plan_lods(&file.mesh_lods)?;
    let mut plans = Vec::with_capacity(file.entities.len());
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (index, entity) in file.entities.iter().enumerate() {
        if entity.name == "camera" || by_name.insert(&entity.name, index).is_some() {
            return Err(loader.invalid(
                &entity.name,
                format!(
                    "entity name `{}` is used twice (or is `camera`, the player camera's)",
                    entity.name
                ),
            ));
        }
    }
    for entity in &file.entities {
        plans.push(loader.plan_entity(entity, &by_name)?);
    }
    for (entity, plan) in file.entities.iter().zip(plans.iter_mut()) {
        let Some(offset) = entity.on_ground else {
            continue;
        };
        let at = plan.transform.translation;
        let ground = match (&terrain, &plan.parent) {
            (_, ParentRef::Camera | ParentRef::Entity(_)) => Err("it has a parent"),
            (None, _) => Err("the scene has no terrain"),
            (Some(t), ParentRef::Root) => t
                .height_at(at.x, at.z)
                .ok_or("its x and z are outside the terrain"),
        };
        match ground {
            Ok(h) if offset.is_finite() => plan.transform.translation.y = h + offset,
            Ok(_) => {
                return Err(loader.invalid(
                    &entity.name,
                    format!("`{}`: on_ground must be a finite offset", entity.name),
                ));
            }
            Err(why) => {
                return Err(loader.invalid(
                    &entity.name,
                    format!("`{}` cannot stand on the ground: {why}", entity.name),
                ));
            }
        }
    }
    check_cycles(&loader, &plans)?;
    for scatter in &file.scatter {
        loader.plan_scatter(scatter, &mut plans)?;
    }
    let mut warnings = loader.warnings;
    let dir = loader.dir;
    let cx = effects::EffectContext {
        scene_path: path,
        text: &text,
        dir: &dir,
        by_name: &by_name,
    };
    let effects = effects::plan_effects(world, &cx, &file.sprites, &file.emitters, &mut warnings)?;
    Ok(PreparedScene {
        path: path.to_path_buf(),
        file,
        plans,
        effects,
        warnings,
        skybox,
        terrain,
        lods,
    })
}

fn check_camera(loader: &Loader<'_>, cam: &CameraDesc) -> Result<(), SceneError> {
    let finite = cam.position.iter().all(|v| v.is_finite())
        && [cam.yaw_degrees, cam.pitch_degrees, cam.speed, cam.boost]
            .iter()
            .all(|v| v.is_finite());
    let lens_ok = cam.near.is_finite()
        && cam.near > 0.0
        && cam.far.is_finite()
        && cam.far > cam.near
        && (1.0..179.0).contains(&cam.fov_y_degrees);
    if !finite || !lens_ok {
        return Err(loader.invalid(
            "camera:",
            "camera: numbers must be finite, 0 < near < far, fov_y_degrees within 1..179".into(),
        ));
    }
    Ok(())
}

fn check_cycles(loader: &Loader<'_>, plans: &[Plan]) -> Result<(), SceneError> {
    for (start, plan) in plans.iter().enumerate() {
        let mut at = plan.parent;
        let mut steps = 0;
        while let ParentRef::Entity(i) = at {
            steps += 1;
            if i == start || steps > plans.len() {
                return Err(loader.invalid(
                    &plan.name,
                    format!(
                        "entity `{}` is its own ancestor (a parent cycle)",
                        plan.name
                    ),
                ));
            }
            at = plans.get(i).map_or(ParentRef::Root, |p| p.parent);
        }
    }
    Ok(())
}

/// What planning needs at hand: the world whose asset stores receive the loads, the scene file
/// (its path and text, for errors on their line), its folder and the warnings so far.
pub(super) struct Loader<'a> {
    pub(super) world: &'a mut World,
    pub(super) scene_path: &'a Path,
    pub(super) text: &'a str,
    pub(super) dir: PathBuf,
    pub(super) warnings: Vec<String>,
}

impl Loader<'_> {
    /// An error about the entity or field called `name`, on the line where it first appears.
    fn invalid(&self, name: &str, message: String) -> SceneError {
        RonFileError::Invalid {
            path: self.scene_path.to_path_buf(),
            line: self.line_of(name),
            message,
        }
        .into()
    }

    /// The line where the entity or field called `name` first appears (quoted if it is).
    fn line_of(&self, name: &str) -> usize {
        let quoted = format!("\"{name}\"");
        let needle = if self.text.contains(&quoted) {
            quoted.as_str()
        } else {
            name
        };
        line_of(self.text, needle)
    }

    /// The line of `file`, quoted, at or after line `from` (1-based), or `from`.
    pub(super) fn line_from(&self, from: usize, file: &str) -> usize {
        line_of_from(self.text, from, &format!("\"{file}\""))
    }

    fn plan_entity(
        &mut self,
        entity: &EntityDesc,
        by_name: &HashMap<&str, usize>,
    ) -> Result<Plan, SceneError> {
        let parent = match entity.parent.as_deref() {
            None => ParentRef::Root,
            Some("camera") => ParentRef::Camera,
            Some(name) => match by_name.get(name) {
                Some(&i) => ParentRef::Entity(i),
                None => {
                    return Err(self.invalid(
                        &entity.name,
                        format!(
                            "entity `{}`: parent `{name}` is not an entity of this scene (nor `camera`)",
                            entity.name
                        ),
                    ));
                }
            },
        };
        let transform = self.transform(&entity.name, &entity.transform)?;
        let parts = self.parts(&entity.name, &entity.mesh, &entity.material)?;
        Ok(Plan {
            name: entity.name.clone(),
            transform,
            parent,
            layer: entity.layer,
            parts,
        })
    }

    fn plan_scatter(&mut self, s: &ScatterDesc, plans: &mut Vec<Plan>) -> Result<(), SceneError> {
        let ((radius_min, radius_max), (scale_min, scale_max)) = (s.radius, s.scale);
        let numbers = [radius_min, radius_max, scale_min, scale_max, s.flatten_y];
        if !numbers.iter().all(|v| v.is_finite())
            || radius_min < 0.0
            || radius_max < radius_min
            || scale_min <= 0.0
            || scale_max < scale_min
            || s.center.iter().any(|v| !v.is_finite())
        {
            return Err(self.invalid(
                &s.name,
                format!(
                    "scatter `{}`: radius and scale must be finite with 0 <= min <= max (scale > 0)",
                    s.name
                ),
            ));
        }
        if s.meshes.is_empty() || s.count > 1_000_000 {
            return Err(self.invalid(
                &s.name,
                format!(
                    "scatter `{}`: needs at least one mesh and at most 1000000 copies",
                    s.name
                ),
            ));
        }
        let mut kinds = Vec::with_capacity(s.meshes.len());
        for mesh in &s.meshes {
            kinds.push(self.parts(&s.name, mesh, &s.material)?);
        }
        let mut rng = scatter_rng(s.seed);
        let center = Vec3::from(s.center);
        for i in 0..s.count as usize {
            let dir = loop {
                let v = Vec3::new(rng.signed(), rng.signed(), rng.signed());
                let l = v.length_squared();
                if l > 1e-4 && l <= 1.0 {
                    break v / l.sqrt();
                }
            };
            let r = radius_min + (radius_max - radius_min) * rng.unit().sqrt();
            let mut offset = dir * r;
            offset.y *= s.flatten_y;
            let rotation = Quat::from_euler(
                EulerRot::YXZ,
                rng.unit() * std::f32::consts::TAU,
                rng.unit() * std::f32::consts::TAU,
                rng.unit() * std::f32::consts::TAU,
            );
            let scale = scale_min + (scale_max - scale_min) * rng.unit();
            plans.push(Plan {
                name: s.name.clone(),
                transform: Transform::from_translation(center + offset)
                    .with_rotation(rotation)
                    .with_scale(Vec3::splat(scale)),
                parent: ParentRef::Root,
                layer: Layer::World,
                parts: kinds[i % kinds.len()].clone(),
            });
        }
        Ok(())
    }

    fn transform(&self, name: &str, t: &TransformDesc) -> Result<Transform, SceneError> {
        let all = t.translation.iter().chain(&t.rotation).chain(&t.scale);
        if !all.clone().all(|v| v.is_finite()) || t.scale.contains(&0.0) {
            return Err(self.invalid(
                name,
                format!("entity `{name}`: transform numbers must be finite and scales non-zero"),
            ));
        }
        let [x, y, z] = t.rotation.map(f32::to_radians);
        Ok(Transform::from_translation(Vec3::from(t.translation))
            .with_rotation(Quat::from_euler(EulerRot::YXZ, y, x, z))
            .with_scale(Vec3::from(t.scale)))
    }

    /// The drawable parts of `mesh` (relative to the scene) with `material`.
    fn parts(
        &mut self,
        name: &str,
        mesh: &str,
        material: &MaterialDesc,
    ) -> Result<Vec<Part>, SceneError> {
        let c = [material.c_d, material.c_s, material.c_a, material.c_g];
        let colours = [
            material.diffuse_color,
            material.specular_color,
            material.glow_color,
        ];
        let finite = c
            .iter()
            .chain(material.s.as_slice())
            .chain(colours.iter().flatten().flatten())
            .all(|v| v.is_finite());
        if !finite {
            return Err(self.invalid(
                name,
                format!("entity `{name}`: material numbers must be finite"),
            ));
        }
        let path = self.dir.join(mesh);
        let model = load_model(self.world, &path, &mut self.warnings).map_err(|source| {
            SceneError::Mesh {
                path: self.scene_path.to_path_buf(),
                line: self.line_of(name),
                entity: name.to_owned(),
                source: Box::new(source),
            }
        })?;
        let texture = |this: &mut Self, given: &Option<String>, role| {
            given.as_ref().map(|p| {
                let path = this.dir.join(p);
                load_texture(this.world, &path, role, &mut this.warnings)
            })
        };
        let overrides = MaterialOverrides {
            diffuse: texture(self, &material.diffuse, TextureRole::Diffuse),
            specular: texture(self, &material.specular, TextureRole::Specular),
            glow: texture(self, &material.glow, TextureRole::Glow),
            normal: texture(self, &material.normal, TextureRole::Normal),
            diffuse_color: material.diffuse_color.map(Vec3::from),
            specular_color: material.specular_color.map(Vec3::from),
            glow_color: material.glow_color.map(Vec3::from),
            c_d: material.c_d,
            c_s: material.c_s,
            c_a: material.c_a,
            c_g: material.c_g,
            shininess: material.s,
        };
        Ok(model_parts(
            self.world,
            model.mesh,
            &model.materials,
            &overrides,
            &mut self.warnings,
        ))
    }
}

/// The generator of the scatter with `seed`: xorshift64* from the seed's own state (not mixed
/// through SplitMix64), so a seed always gives the scatter it has always given.
fn scatter_rng(seed: u64) -> Rng {
    Rng::from_state((seed ^ 0x9E37_79B9_7F4A_7C15) | 1)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{scenes, world};
    use crate::render::Mesh;
    use crate::scene::load_scene;

    #[test]
    fn stress_scene_has_ten_thousand_entities() {
        let mut world = world();
        let loaded =
            load_scene(&mut world, &scenes().join("stress.ron")).map_err(|e| e.to_string());
        assert!(loaded.is_ok(), "{loaded:?}");
        let drawn = world.query::<&Mesh>().iter(&world).count();
        assert!(drawn >= 10_000, "10,000 asteroids and the cockpit: {drawn}");
    }

    #[test]
    fn unknown_parents_and_cycles_are_errors_on_their_line() {
        let dir = std::env::temp_dir().join(format!("scene-parents-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let rock = scenes().join("../asteroids/asteroid_a.obj");
        let rock = rock.to_string_lossy();
        let cases = [
            (
                format!(
                    "(entities: [\n(name: \"a\", mesh: \"{rock}\", parent: \"b\"),\n(name: \"b\", mesh: \"{rock}\", parent: \"a\"),\n])"
                ),
                ":2: entity `a` is its own ancestor",
            ),
            (
                format!("(entities: [\n\n(name: \"a\", mesh: \"{rock}\", parent: \"zz\"),\n])"),
                ":3: entity `a`: parent `zz`",
            ),
        ];
        for (i, (text, want)) in cases.iter().enumerate() {
            let path = dir.join(format!("case{i}.ron"));
            std::fs::write(&path, text).ok();
            let err = load_scene(&mut world(), &path)
                .map(|_| ())
                .map_err(|e| e.to_string());
            assert!(
                err.as_ref().is_err_and(|e| e.contains(want)),
                "expected {want:?}, got {err:?}"
            );
        }
    }
}
