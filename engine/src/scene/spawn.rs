//! Turning a [`SceneFile`] into entities: load every mesh and texture first, then (only if all of
//! that worked) replace the previous scene's entities. A broken scene therefore never removes the
//! one that is showing. Also [`spawn_model`], the same model-to-entities step for Rust code.
use super::components::{
    CachedModel, MaterialOverrides, ModelCache, ModelPart, PlayerCamera, SceneEntity, SceneInfo,
    TextureLimits,
};
use super::error::{ModelError, SceneError};
use super::format::{
    CameraDesc, EntityDesc, Layer, MaterialDesc, MeshLodsDesc, ScatterDesc, SceneFile, SunDesc,
    TransformDesc, line_of,
};
use crate::{
    assets::{
        self, Assets, CubemapData, Handle, ImportOptions, MeshData, TextureData, TextureRole,
    },
    camera::Camera,
    flight::{FlightSettings, FlightState},
    render::{
        AmbientLight, ClearColor, CockpitLayer, DirectionalLight, Material, Mesh, MeshLod,
        MeshLodError, MeshLods,
    },
    transform::Transform,
};
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use glam::{EulerRot, Quat, Vec3, Vec4};
use std::{
    collections::HashMap,
    path::{Path, PathBuf},
};

/// One drawable part of an entity: a submesh (or the whole mesh) and its material.
#[derive(Debug, Clone, Copy)]
pub(super) struct Part {
    pub(super) mesh: Mesh,
    pub(super) material: Material,
    pub(super) model: ModelPart,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ParentRef {
    Root,
    Camera,
    Entity(usize),
}

#[derive(Debug, Clone)]
struct Plan {
    name: String,
    transform: Transform,
    parent: ParentRef,
    layer: Layer,
    parts: Vec<Part>,
}

/// A scene whose assets are loaded and whose references are resolved, ready to replace the
/// current one with [`apply_scene`].
#[derive(Debug)]
pub struct PreparedScene {
    path: PathBuf,
    file: SceneFile,
    plans: Vec<Plan>,
    effects: Vec<super::effects::EffectPlan>,
    warnings: Vec<String>,
    /// The `skybox` field's cubemap, loaded (not yet in any store).
    skybox: Option<CubemapData>,
    /// The `terrain` field's data, loaded (not yet in any store).
    terrain: Option<super::terrain::LoadedTerrain>,
    /// The `mesh_lods` field: the levels of each listed mesh, by the mesh's handle.
    lods: HashMap<Handle<MeshData>, MeshLods>,
}

/// Reads, parses, validates and loads the scene at `path` into `world`'s asset stores, without
/// touching any entity.
pub fn prepare_scene(world: &mut World, path: &Path) -> Result<PreparedScene, SceneError> {
    init_resources(world);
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
        Some(folder) => Some(super::skybox::load(
            loader.world,
            path,
            &text,
            &loader.dir.join(folder),
        )?),
        None => None,
    };
    let terrain = match &file.terrain {
        Some(desc) => Some(super::terrain::load(path, &text, &loader.dir, desc)?),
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
    let cx = super::effects::EffectContext {
        scene_path: path,
        text: &text,
        dir: &dir,
        by_name: &by_name,
    };
    let effects =
        super::effects::plan_effects(world, &cx, &file.sprites, &file.emitters, &mut warnings)?;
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

/// Replaces the current scene's entities with `scene`'s, sets the lights, clear colour and
/// [`Skybox`](crate::render::Skybox) (see [`super::skybox::apply`]), and
/// spawns the player camera if there is none yet. An existing camera keeps its place (reload);
/// only its flight settings and lens follow the file. Returns the camera entity.
pub fn apply_scene(world: &mut World, scene: PreparedScene) -> Entity {
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<SceneEntity>>()
        .iter(world)
        .collect();
    for entity in old {
        if let Ok(e) = world.get_entity_mut(entity) {
            e.despawn();
        }
    }
    let camera_entity = place_camera(world, &scene.file.camera);
    let mut ids: Vec<Entity> = Vec::with_capacity(scene.plans.len());
    let mut count = 0;
    for plan in &scene.plans {
        let tag = SceneEntity {
            name: plan.name.clone(),
        };
        let mut e = world.spawn((tag.clone(), plan.transform));
        if plan.layer == Layer::Cockpit {
            e.insert(CockpitLayer);
        }
        let id = e.id();
        count += 1;
        count += spawn_parts(world, id, &plan.parts, |child, part| {
            child.insert(tag.clone());
            if let Some(lods) = scene.lods.get(&part.mesh.mesh) {
                child.insert(lods.clone());
            }
            if plan.layer == Layer::Cockpit {
                child.insert(CockpitLayer);
            }
        });
        ids.push(id);
    }
    for (plan, &id) in scene.plans.iter().zip(&ids) {
        let parent = match plan.parent {
            ParentRef::Root => continue,
            ParentRef::Camera => camera_entity,
            ParentRef::Entity(i) => match ids.get(i) {
                Some(&p) => p,
                None => continue,
            },
        };
        if let Ok(mut e) = world.get_entity_mut(id) {
            e.insert(ChildOf(parent));
        }
    }
    count += super::effects::spawn_effects(world, &scene.effects, camera_entity, |i| {
        ids.get(i).copied()
    });
    apply_lights(world, &scene.file);
    super::skybox::apply(world, scene.skybox);
    super::terrain::apply(world, scene.terrain);
    world.insert_resource(SceneInfo {
        path: scene.path.clone(),
        names: scene.file.entities.iter().map(|e| e.name.clone()).collect(),
        entity_count: count,
        warnings: scene.warnings.clone(),
        error: super::reload::outstanding_error(world),
        sun: scene.file.sun.clone(),
    });
    super::reload::watch_loaded_files(world);
    camera_entity
}

/// Spawns the player camera at the file's start, or updates an existing one's lens and speeds.
fn place_camera(world: &mut World, cam: &CameraDesc) -> Entity {
    let settings = FlightSettings {
        speed: cam.speed,
        boost: cam.boost,
        ..FlightSettings::default()
    };
    let lens = Camera {
        fov_y_radians: cam.fov_y_degrees.to_radians(),
        near: cam.near,
        far: cam.far,
        ..Camera::default()
    };
    let existing = world
        .query_filtered::<Entity, With<PlayerCamera>>()
        .iter(world)
        .next();
    if let Some(id) = existing
        && let Ok(mut e) = world.get_entity_mut(id)
    {
        e.insert(settings);
        if let Some(mut c) = e.get_mut::<Camera>() {
            c.fov_y_radians = lens.fov_y_radians;
            c.near = lens.near;
            c.far = lens.far;
        }
        return id;
    }
    world
        .spawn((
            PlayerCamera,
            lens,
            settings,
            FlightState::default(),
            cam.start_transform(),
        ))
        .id()
}

/// The unit vector towards a sun at `azimuth` (0 = +Z, 90 = +X) and `elevation` degrees.
pub fn sun_direction(sun: &SunDesc) -> Vec3 {
    let (az, el) = (
        sun.azimuth_degrees.to_radians(),
        sun.elevation_degrees.to_radians(),
    );
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

fn apply_lights(world: &mut World, file: &SceneFile) {
    world.insert_resource(DirectionalLight {
        direction: sun_direction(&file.sun),
        color: Vec3::from(file.sun.color),
    });
    world.insert_resource(AmbientLight {
        color: Vec3::from(file.ambient),
    });
    world.insert_resource(ClearColor(Vec4::from((Vec3::from(file.clear_color), 1.0))));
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

struct Loader<'a> {
    world: &'a mut World,
    scene_path: &'a Path,
    text: &'a str,
    dir: PathBuf,
    warnings: Vec<String>,
}

impl Loader<'_> {
    /// An error about the entity or field called `name`, on the line where it first appears.
    fn invalid(&self, name: &str, message: String) -> SceneError {
        SceneError::Invalid {
            path: self.scene_path.to_path_buf(),
            line: self.line_of(name),
            message,
        }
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
    fn line_from(&self, from: usize, file: &str) -> usize {
        let quoted = format!("\"{file}\"");
        self.text
            .lines()
            .enumerate()
            .skip(from.saturating_sub(1))
            .find(|(_, line)| {
                let code = line.find("//").map_or(*line, |at| &line[..at]);
                code.contains(&quoted)
            })
            .map_or(from, |(i, _)| i + 1)
    }

    /// Loads every mesh of the `mesh_lods` field and checks its levels.
    fn plan_lods(
        &mut self,
        descs: &[MeshLodsDesc],
    ) -> Result<HashMap<Handle<MeshData>, MeshLods>, SceneError> {
        let mut lods = HashMap::new();
        // Each entry is looked for after the previous one, and its levels after its mesh, so
        // an error points at this entry even when a file is named elsewhere too.
        let mut cursor = line_of(self.text, "mesh_lods");
        for desc in descs {
            let entry = self.line_from(cursor, &desc.mesh);
            cursor = entry + 1;
            let invalid = |this: &Self, file: &str, message: String| SceneError::Invalid {
                path: this.scene_path.to_path_buf(),
                line: this.line_from(entry, file),
                message: format!("mesh_lods of `{}`: {message}", desc.mesh),
            };
            let load = |this: &mut Self, file: &str| {
                let path = this.dir.join(file);
                load_model(this.world, &path, &mut this.warnings).map_err(|source| {
                    SceneError::Mesh {
                        path: this.scene_path.to_path_buf(),
                        line: this.line_from(entry, file),
                        entity: format!("mesh_lods of {}", desc.mesh),
                        source: Box::new(source),
                    }
                })
            };
            let (base, _) = load(self, &desc.mesh)?;
            // The material name of each submesh, in order: what a level must repeat.
            let materials = |this: &Self, h| {
                this.world
                    .resource::<Assets<MeshData>>()
                    .get(h)
                    .map(|m: &MeshData| {
                        m.submeshes
                            .iter()
                            .map(|s| {
                                m.material_names
                                    .get(s.material)
                                    .cloned()
                                    .unwrap_or_default()
                            })
                            .collect::<Vec<_>>()
                    })
                    .unwrap_or_default()
            };
            let want = materials(self, base);
            let mut levels = Vec::with_capacity(desc.levels.len());
            for (file, distance) in &desc.levels {
                let (mesh, _) = load(self, file)?;
                let got = materials(self, mesh);
                if want != got {
                    return Err(invalid(
                        self,
                        file,
                        format!(
                            "level `{file}` has the materials {got:?}, the mesh {want:?}; a level \
                             is drawn with the mesh's materials, so it needs the same ones in \
                             the same order"
                        ),
                    ));
                }
                levels.push(MeshLod {
                    mesh,
                    distance: *distance,
                });
            }
            let chain = MeshLods::new(base, levels).map_err(|e| {
                let level = match e {
                    MeshLodError::BadDistance { level, .. }
                    | MeshLodError::NotIncreasing { level, .. } => level,
                };
                let file = desc
                    .levels
                    .get(level.saturating_sub(1))
                    .map_or(desc.mesh.as_str(), |l| l.0.as_str());
                invalid(self, file, e.to_string())
            })?;
            if lods.insert(base, chain).is_some() {
                return Err(invalid(self, &desc.mesh, "listed twice".to_owned()));
            }
        }
        Ok(lods)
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
        let numbers = [s.radius.0, s.radius.1, s.scale.0, s.scale.1, s.flatten_y];
        if !numbers.iter().all(|v| v.is_finite())
            || s.radius.0 < 0.0
            || s.radius.1 < s.radius.0
            || s.scale.0 <= 0.0
            || s.scale.1 < s.scale.0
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
        let mut rng = XorShift::new(s.seed);
        let center = Vec3::from(s.center);
        for i in 0..s.count as usize {
            let dir = loop {
                let v = Vec3::new(rng.signed(), rng.signed(), rng.signed());
                let l = v.length_squared();
                if l > 1e-4 && l <= 1.0 {
                    break v / l.sqrt();
                }
            };
            let r = s.radius.0 + (s.radius.1 - s.radius.0) * rng.unit().sqrt();
            let mut offset = dir * r;
            offset.y *= s.flatten_y;
            let rotation = Quat::from_euler(
                EulerRot::YXZ,
                rng.unit() * std::f32::consts::TAU,
                rng.unit() * std::f32::consts::TAU,
                rng.unit() * std::f32::consts::TAU,
            );
            let scale = s.scale.0 + (s.scale.1 - s.scale.0) * rng.unit();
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
        let (handle, mtl) =
            load_model(self.world, &path, &mut self.warnings).map_err(|source| {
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
            handle,
            &mtl,
            &overrides,
            &mut self.warnings,
        ))
    }
}

/// Adds the resources scene loading writes, where they are missing.
pub(crate) fn init_resources(world: &mut World) {
    world.init_resource::<Assets<MeshData>>();
    world.init_resource::<Assets<TextureData>>();
    world.init_resource::<ModelCache>();
}

/// Spawns a model file (`.obj` with its submeshes and MTL materials, or `.t3d`) at `transform`
/// and returns the root entity. A model with one submesh is drawn by the root itself; one with
/// several gets a child per submesh, each with its own [`Material`]. Every drawn entity carries
/// a [`ModelPart`], so hot reload keeps its mesh and material current. The file is imported once
/// (later calls share its mesh); its warnings are logged.
///
/// The world needs nothing beforehand: the asset stores are added if missing. The entities are
/// not [`SceneEntity`]s, so loading a scene leaves them alone.
pub fn spawn_model(
    world: &mut World,
    path: impl AsRef<Path>,
    transform: Transform,
) -> Result<Entity, SceneError> {
    init_resources(world);
    let mut warnings = Vec::new();
    let (handle, materials) = load_model(world, path.as_ref(), &mut warnings)?;
    let parts = model_parts(
        world,
        handle,
        &materials,
        &MaterialOverrides::default(),
        &mut warnings,
    );
    for w in &warnings {
        log::warn!("{w}");
    }
    let root = world.spawn(transform).id();
    spawn_parts(world, root, &parts, |_, _| {});
    super::reload::watch_loaded_files(world);
    Ok(root)
}

/// Puts `parts` on `root` (one part) or on new children of it (several), calling `extra` on
/// each entity that draws. Returns how many children were spawned.
fn spawn_parts(
    world: &mut World,
    root: Entity,
    parts: &[Part],
    mut extra: impl FnMut(&mut EntityWorldMut<'_>, &Part),
) -> usize {
    match parts {
        [only] => {
            if let Ok(mut e) = world.get_entity_mut(root) {
                e.insert((only.mesh, only.material, only.model));
                extra(&mut e, only);
            }
            0
        }
        parts => {
            for part in parts {
                let mut child = world.spawn((
                    Transform::IDENTITY,
                    part.mesh,
                    part.material,
                    part.model,
                    ChildOf(root),
                ));
                extra(&mut child, part);
            }
            parts.len()
        }
    }
}

/// The material of one part: the MTL material with its textures loaded, then what `overrides`
/// says. A texture given in the overrides for a role the MTL has no map for gets a white
/// colour (the texture decides) unless a colour is given too.
pub(crate) fn part_material(
    world: &mut World,
    imported: &assets::Material,
    overrides: &MaterialOverrides,
    warnings: &mut Vec<String>,
) -> Material {
    let mut load =
        |given: Option<Handle<TextureData>>, mtl: &Option<PathBuf>, role: TextureRole| {
            given.or_else(|| mtl.as_ref().map(|p| load_texture(world, p, role, warnings)))
        };
    let diffuse = load(
        overrides.diffuse,
        &imported.diffuse_texture,
        TextureRole::Diffuse,
    );
    let specular = load(
        overrides.specular,
        &imported.specular_texture,
        TextureRole::Specular,
    );
    let glow = load(overrides.glow, &imported.glow_texture, TextureRole::Glow);
    let normal = load(
        overrides.normal,
        &imported.normal_texture,
        TextureRole::Normal,
    );
    let mut m = Material::from_imported(imported, diffuse, specular, glow);
    m.normal = normal;
    let colour = |given: Option<Vec3>,
                  scene_texture: Option<Handle<TextureData>>,
                  mtl_texture: &Option<PathBuf>,
                  factor: Vec3| {
        given.unwrap_or(if scene_texture.is_some() && mtl_texture.is_none() {
            Vec3::ONE
        } else {
            factor
        })
    };
    m.diffuse_color = colour(
        overrides.diffuse_color,
        overrides.diffuse,
        &imported.diffuse_texture,
        m.diffuse_color,
    );
    m.specular_color = colour(
        overrides.specular_color,
        overrides.specular,
        &imported.specular_texture,
        m.specular_color,
    );
    m.glow_color = colour(
        overrides.glow_color,
        overrides.glow,
        &imported.glow_texture,
        m.glow_color,
    );
    m.c_d = overrides.c_d;
    m.c_s = overrides.c_s;
    m.c_a = overrides.c_a;
    m.c_g = overrides.c_g;
    if let Some(s) = overrides.shininess {
        m.shininess = s;
    }
    m
}

/// The drawable parts of the loaded mesh `handle` whose slots have the MTL materials `mtl`.
pub(super) fn model_parts(
    world: &mut World,
    handle: Handle<MeshData>,
    mtl: &[assets::Material],
    overrides: &MaterialOverrides,
    warnings: &mut Vec<String>,
) -> Vec<Part> {
    let mut slots = world
        .resource::<Assets<MeshData>>()
        .get(handle)
        .map(|m| m.submeshes.iter().map(|s| s.material).collect::<Vec<_>>())
        .unwrap_or_default();
    let whole = slots.len() <= 1;
    if slots.is_empty() {
        // A mesh always has a submesh; this only guards an empty list.
        slots.push(0);
    }
    slots
        .iter()
        .enumerate()
        .map(|(index, &slot)| {
            let imported = mtl.get(slot).cloned().unwrap_or_default();
            Part {
                mesh: if whole {
                    Mesh::new(handle)
                } else {
                    Mesh::with_submesh(handle, index as u32)
                },
                material: part_material(world, &imported, overrides, warnings),
                model: ModelPart {
                    mesh: handle,
                    submesh: index,
                    overrides: *overrides,
                },
            }
        })
        .collect()
}

/// The handle of the texture at `path` for `role`, loaded once at the device's size limit; a
/// broken file gets the role's fallback and a warning.
pub(crate) fn load_texture(
    world: &mut World,
    path: &Path,
    role: TextureRole,
    warnings: &mut Vec<String>,
) -> Handle<TextureData> {
    let limit = TextureLimits::max_dimension_in(world);
    let (handle, error) = world
        .resource_mut::<Assets<TextureData>>()
        .load_texture(path, role, limit);
    if let Some(e) = error {
        warnings.push(format!("{e}; using the fallback texture"));
    }
    handle
}

/// A model file read from disk, not yet in any store.
pub(crate) struct ImportedModel {
    pub mesh: MeshData,
    /// One per submesh slot.
    pub materials: Vec<assets::Material>,
    /// The files it was made from, model first, then its MTL files.
    pub sources: Vec<PathBuf>,
    /// Its import warnings.
    pub warnings: Vec<String>,
}

/// Imports a model file without touching any store.
pub(crate) fn import_model(path: &Path) -> Result<ImportedModel, ModelError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(ext) if ext.eq_ignore_ascii_case("obj") => {
            let options = ImportOptions::default();
            let model =
                assets::load_obj_cached(path, &options).map_err(|source| ModelError::Obj {
                    path: path.to_path_buf(),
                    source,
                })?;
            let dir = path.parent().unwrap_or(Path::new(""));
            let root = options.root_for(path);
            let mut sources = vec![path.to_path_buf()];
            sources.extend(
                model
                    .material_libraries
                    .iter()
                    .filter_map(|lib| assets::resolve_texture_path(dir, lib, &root).ok()),
            );
            let warnings = model.report.messages();
            Ok(ImportedModel {
                mesh: model.mesh,
                materials: model.materials,
                sources,
                warnings,
            })
        }
        Some(ext) if ext.eq_ignore_ascii_case("t3d") => {
            let file = assets::read_t3d(path).map_err(|source| ModelError::T3d {
                path: path.to_path_buf(),
                source,
            })?;
            let slots = file.mesh.material_names.len();
            Ok(ImportedModel {
                mesh: file.mesh,
                materials: vec![assets::Material::default(); slots],
                sources: vec![path.to_path_buf()],
                warnings: Vec::new(),
            })
        }
        _ => Err(ModelError::UnsupportedExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// The mesh and MTL materials of the model at `path`, imported the first time only (then shared
/// through the [`ModelCache`]). Import warnings go to `warnings`.
pub(crate) fn load_model(
    world: &mut World,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<(Handle<MeshData>, Vec<assets::Material>), ModelError> {
    let key = ModelCache::key(path);
    if let Some(hit) = world.resource::<ModelCache>().models.get(&key) {
        return Ok((hit.mesh, hit.materials.clone()));
    }
    let ImportedModel {
        mesh,
        materials,
        sources,
        warnings: import_warnings,
    } = import_model(path)?;
    warnings.extend(import_warnings.iter().cloned());
    let handle = world.resource_mut::<Assets<MeshData>>().add(mesh);
    world.resource_mut::<ModelCache>().models.insert(
        key,
        CachedModel {
            mesh: handle,
            materials: materials.clone(),
            sources,
            warnings: import_warnings,
        },
    );
    Ok((handle, materials))
}

/// xorshift64*: a small deterministic generator, so a seed always gives the same scatter.
struct XorShift(u64);

impl XorShift {
    fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15 | 1)
    }

    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [-1, 1).
    fn signed(&mut self) -> f32 {
        self.unit() * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load_scene;
    use crate::{
        assets::{Assets, MeshData, TextureData},
        render::{CockpitLayer, Mesh},
        transform::Transform,
    };
    use bevy_ecs::hierarchy::ChildOf;
    use glam::{Quat, Vec3};
    use std::path::PathBuf;

    fn world() -> World {
        let mut world = World::new();
        world.init_resource::<Assets<MeshData>>();
        world.init_resource::<Assets<TextureData>>();
        world
    }

    fn scenes() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes")
    }

    #[test]
    fn default_scene_puts_the_cockpit_on_the_camera_with_the_seed_transform() {
        let mut world = world();
        let camera = load_scene(&mut world, &scenes().join("cockpit.ron"));
        let camera = camera.map_err(|e| e.to_string());
        assert!(camera.is_ok(), "the default scene loads: {camera:?}");
        let mut q = world.query::<(
            &SceneEntity,
            &Transform,
            &ChildOf,
            Option<&CockpitLayer>,
            Option<&Mesh>,
        )>();
        let cockpit = q.iter(&world).find(|(e, ..)| e.name == "cockpit");
        let Some((_, t, parent, layer, mesh)) = cockpit else {
            panic!("a `cockpit` entity with a parent");
        };
        assert_eq!(
            Ok(parent.parent()),
            camera,
            "the cockpit is a child of the player camera"
        );
        assert!(
            layer.is_some() && mesh.is_some(),
            "drawn, in the cockpit layer"
        );
        assert!((t.translation - Vec3::new(0.0, -0.8, 2.1)).length() < 1e-6);
        assert!((t.scale - Vec3::splat(0.05)).length() < 1e-6);
        assert!(
            t.rotation
                .angle_between(Quat::from_rotation_y(std::f32::consts::PI))
                < 1e-4,
            "180° about Y"
        );
    }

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
    fn a_broken_reload_keeps_the_current_scene_and_the_camera() {
        let mut world = world();
        let camera = load_scene(&mut world, &scenes().join("cockpit.ron")).ok();
        let before = world.query::<&SceneEntity>().iter(&world).count();
        if let Some(c) = camera
            && let Some(mut t) = world.get_mut::<Transform>(c)
        {
            t.translation = Vec3::new(1.0, 2.0, 3.0);
        }
        let dir = std::env::temp_dir().join(format!("scene-reload-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let broken = dir.join("broken.ron");
        std::fs::write(&broken, "(entities: [(name: \"a\", mesh: \"nope.obj\")])").ok();
        let err = load_scene(&mut world, &broken)
            .map(|_| ())
            .map_err(|e| e.to_string());
        assert!(
            err.as_ref()
                .is_err_and(|e| e.contains("broken.ron:1") && e.contains("nope.obj")),
            "{err:?}"
        );
        assert_eq!(
            world.query::<&SceneEntity>().iter(&world).count(),
            before,
            "nothing was removed"
        );
        let again = load_scene(&mut world, &scenes().join("cockpit.ron")).ok();
        assert_eq!(again, camera, "a reload keeps the camera entity");
        let t = again
            .and_then(|c| world.get::<Transform>(c))
            .map(|t| t.translation);
        assert_eq!(t, Some(Vec3::new(1.0, 2.0, 3.0)), "… and where it is");
        assert_eq!(
            world.query::<&SceneEntity>().iter(&world).count(),
            before,
            "old entities replaced, not added to"
        );
    }

    #[test]
    fn mesh_lods_go_to_every_entity_drawing_the_mesh_and_bad_levels_are_errors_on_their_line() {
        use crate::render::MeshLods;
        let dir = std::env::temp_dir().join(format!("scene-lods-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let path = |f: &str| scenes().join(f).to_string_lossy().into_owned();
        let (a, b) = (
            path("../asteroids/asteroid_a.obj"),
            path("../asteroids/asteroid_b.obj"),
        );
        // asteroid_a's own coarser meshes: the same material.
        let (l1, l2) = (
            path("../asteroids/asteroid_a_lod1.obj"),
            path("../asteroids/asteroid_a_lod2.obj"),
        );
        // Two materials (no MTL: the importer's defaults), for the mismatch case.
        let two = dir.join("two.obj");
        std::fs::write(
            &two,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 2 4 3\n",
        )
        .ok();
        let two = two.to_string_lossy().into_owned();
        let scene = |lods: &str| {
            format!(
                "(\nentities: [\n(name: \"near\", mesh: \"{a}\"),\n(name: \"other\", mesh: \"{b}\"),\n],\n\
                 scatter: [(name: \"belt\", meshes: [\"{a}\"], count: 5, radius: (10, 20))],\n\
                 mesh_lods: [\n{lods}\n],\n)"
            )
        };
        let file = dir.join("good.ron");
        std::fs::write(
            &file,
            scene(&format!(
                "(mesh: \"{a}\", levels: [(\"{l1}\", 150), (\"{l2}\", 500)]),"
            )),
        )
        .ok();
        let mut w = world();
        load_scene(&mut w, &file).unwrap();
        let cache = w.resource::<ModelCache>();
        let handle = |p: &str| cache.mesh(Path::new(p)).unwrap();
        let (ha, hb, hc) = (handle(&a), handle(&l1), handle(&l2));
        let mut q = w.query::<(&Mesh, Option<&MeshLods>)>();
        let drawn: Vec<_> = q.iter(&w).map(|(m, l)| (m.mesh, l.cloned())).collect();
        let with = drawn.iter().filter(|(m, _)| *m == ha).count();
        assert_eq!(
            with, 6,
            "the entity and the five scatter copies draw asteroid_a"
        );
        for (mesh, lods) in &drawn {
            if *mesh == ha {
                let lods = lods.as_ref().expect("asteroid_a's drawers have its levels");
                assert_eq!(lods.base(), ha);
                let levels: Vec<_> = lods.levels().iter().map(|l| (l.mesh, l.distance)).collect();
                assert_eq!(levels, vec![(hb, 150.0), (hc, 500.0)]);
            } else {
                assert!(lods.is_none(), "other meshes get no levels");
            }
        }
        let cases = [
            (
                format!("(mesh: \"{a}\", levels: [\n(\"{l1}\", 500), (\"{l2}\", 150)]),"),
                ":9: mesh_lods of",
                "level 2: distance 150 must be beyond the previous level's (500)",
            ),
            (
                format!("(mesh: \"{a}\", levels: [\n(\"{l1}\", 0)]),"),
                ":9: mesh_lods of",
                "level 1: distance 0 must be a finite number above 0",
            ),
            (
                format!("(mesh: \"{a}\", levels: [\n(\"{two}\", 100)]),"),
                ":9: mesh_lods of",
                "so it needs the same ones in the same order",
            ),
            (
                // One material, but another one: asteroid_b's.
                format!("(mesh: \"{a}\", levels: [\n(\"{b}\", 100)]),"),
                ":9: mesh_lods of",
                "has the materials [\"asteroid_b\"], the mesh [\"asteroid_a\"]",
            ),
            (
                // Listed twice: the error is on the second entry.
                format!(
                    "(mesh: \"{a}\", levels: [(\"{l1}\", 100)]),\n(mesh: \"{a}\", levels: [(\"{l1}\", 100)]),"
                ),
                ":9: mesh_lods of",
                "listed twice",
            ),
            (
                format!("(mesh: \"{a}\", levels: [\n(\"{a}.missing.obj\", 100)]),"),
                ":9:",
                "missing.obj",
            ),
        ];
        for (i, (lods, at, want)) in cases.iter().enumerate() {
            let file = dir.join(format!("bad{i}.ron"));
            std::fs::write(&file, scene(lods)).ok();
            let mut w = world();
            let err = load_scene(&mut w, &file)
                .map(|_| ())
                .map_err(|e| format!("{e:#}"));
            assert!(
                err.as_ref()
                    .is_err_and(|e| e.contains(at) && e.contains(want)),
                "case {i}: expected {at:?} and {want:?}, got {err:?}"
            );
        }
        std::fs::remove_dir_all(&dir).ok();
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
