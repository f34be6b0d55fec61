//! Turning a [`SceneFile`] into entities: load every mesh and texture first, then (only if all of
//! that worked) replace the previous scene's entities. A broken scene therefore never removes the
//! one that is showing.
use super::format::{
    CameraDesc, EntityDesc, Layer, MaterialDesc, ScatterDesc, SceneError, SceneFile, SunDesc,
    TransformDesc, line_of,
};
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use engine::{
    assets::{self, Assets, Handle, ImportOptions, MeshData, TextureData, TextureRole},
    camera::Camera,
    flight::{FlightSettings, FlightState},
    render::{AmbientLight, ClearColor, CockpitLayer, DirectionalLight, Material, Mesh},
    transform::Transform,
};
use glam::{EulerRot, Quat, Vec3, Vec4};
use std::{
    collections::HashMap,
    path::{Path, PathBuf},
};

/// The player camera. Spawned by the first scene load and kept across reloads.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PlayerCamera;

/// An entity that belongs to the loaded scene; despawned when the scene is reloaded.
#[derive(Component, Debug, Clone, PartialEq, Eq)]
pub struct SceneEntity {
    /// The name from the scene file (the scatter's name for scattered copies).
    pub name: String,
}

/// What the loaded scene is, for the panel and for reloading.
#[derive(Resource, Debug, Clone, Default)]
pub struct SceneInfo {
    /// The scene file.
    pub path: PathBuf,
    /// The named entities, in file order.
    pub names: Vec<String>,
    /// Entities spawned (named, their submesh children and scattered copies).
    pub entity_count: usize,
    /// Warnings of the last load (missing textures and the like).
    pub warnings: Vec<String>,
    /// The last failed reload, shown on screen until the next good one.
    pub error: Option<String>,
    /// The sun as the panel edits it.
    pub sun: SunDesc,
}

/// Meshes already imported, with the MTL materials of their slots.
#[derive(Resource, Debug, Default)]
pub struct ModelCache {
    models: HashMap<PathBuf, (Handle<MeshData>, Vec<assets::Material>)>,
}

/// One drawable part of an entity: a submesh (or the whole mesh) and its material.
#[derive(Debug, Clone)]
struct Part {
    mesh: Mesh,
    material: Material,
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
    warnings: Vec<String>,
}

/// Reads, parses, validates and loads the scene at `path` into `world`'s asset stores, without
/// touching any entity.
pub fn prepare_scene(world: &mut World, path: &Path) -> Result<PreparedScene, SceneError> {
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
    check_cycles(&loader, &plans)?;
    for scatter in &file.scatter {
        loader.plan_scatter(scatter, &mut plans)?;
    }
    let warnings = loader.warnings;
    Ok(PreparedScene {
        path: path.to_path_buf(),
        file,
        plans,
        warnings,
    })
}

/// Replaces the current scene's entities with `scene`'s, sets the lights and clear colour, and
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
        match plan.parts.as_slice() {
            [only] => {
                e.insert((only.mesh, only.material));
            }
            parts => {
                for part in parts {
                    let mut child = world.spawn((
                        tag.clone(),
                        Transform::IDENTITY,
                        part.mesh,
                        part.material,
                        ChildOf(id),
                    ));
                    if plan.layer == Layer::Cockpit {
                        child.insert(CockpitLayer);
                    }
                    count += 1;
                }
            }
        }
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
    apply_lights(world, &scene.file);
    world.insert_resource(SceneInfo {
        path: scene.path.clone(),
        names: scene.file.entities.iter().map(|e| e.name.clone()).collect(),
        entity_count: count,
        warnings: scene.warnings.clone(),
        error: None,
        sun: scene.file.sun.clone(),
    });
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
    let mut t = Transform::from_translation(Vec3::from(cam.position));
    t.set_yaw_pitch(cam.yaw_degrees.to_radians(), cam.pitch_degrees.to_radians());
    world
        .spawn((PlayerCamera, lens, settings, FlightState::default(), t))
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
        let quoted = format!("\"{name}\"");
        let needle = if self.text.contains(&quoted) {
            quoted.as_str()
        } else {
            name
        };
        SceneError::Invalid {
            path: self.scene_path.to_path_buf(),
            line: line_of(self.text, needle),
            message,
        }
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
        if !c.iter().chain(material.s.as_slice()).all(|v| v.is_finite()) {
            return Err(self.invalid(
                name,
                format!("entity `{name}`: material numbers must be finite"),
            ));
        }
        let path = self.dir.join(mesh);
        let (handle, mtl) = self.model(name, &path)?;
        let submeshes = self
            .world
            .resource::<Assets<MeshData>>()
            .get(handle)
            .map(|m| m.submeshes.iter().map(|s| s.material).collect::<Vec<_>>())
            .unwrap_or_default();
        let whole = submeshes.len() <= 1;
        let mut parts = Vec::with_capacity(submeshes.len().max(1));
        for (index, slot) in submeshes.iter().copied().enumerate().chain(
            // A mesh always has a submesh; this only guards an empty list.
            whole.then_some((0, 0)).filter(|_| submeshes.is_empty()),
        ) {
            let from_mtl = mtl.get(slot).cloned().unwrap_or_default();
            let texture =
                |this: &mut Self, given: &Option<String>, mtl_path: &Option<PathBuf>, role| {
                    let path = match given {
                        Some(p) => Some(this.dir.join(p)),
                        None => mtl_path.clone(),
                    };
                    path.map(|p| this.texture(&p, role))
                };
            let diffuse = texture(
                self,
                &material.diffuse,
                &from_mtl.diffuse_texture,
                TextureRole::Diffuse,
            );
            let specular = texture(
                self,
                &material.specular,
                &from_mtl.specular_texture,
                TextureRole::Specular,
            );
            let glow = texture(
                self,
                &material.glow,
                &from_mtl.glow_texture,
                TextureRole::Glow,
            );
            parts.push(Part {
                mesh: if whole {
                    Mesh::new(handle)
                } else {
                    Mesh::with_submesh(handle, index as u32)
                },
                material: Material {
                    diffuse,
                    specular,
                    glow,
                    c_d: material.c_d,
                    c_s: material.c_s,
                    c_a: material.c_a,
                    c_g: material.c_g,
                    shininess: material.s.unwrap_or(from_mtl.shininess),
                    diffuse_color: glam::Vec3::from(from_mtl.diffuse_factor),
                    specular_color: glam::Vec3::from(from_mtl.specular_factor),
                    glow_color: glam::Vec3::from(from_mtl.glow_factor),
                },
            });
        }
        Ok(parts)
    }

    fn texture(&mut self, path: &Path, role: TextureRole) -> Handle<TextureData> {
        let (handle, error) = self
            .world
            .resource_mut::<Assets<TextureData>>()
            .load_texture(path, role, 8192);
        if let Some(e) = error {
            self.warnings
                .push(format!("{e}; using the fallback texture"));
        }
        handle
    }

    fn model(
        &mut self,
        name: &str,
        path: &Path,
    ) -> Result<(Handle<MeshData>, Vec<assets::Material>), SceneError> {
        if let Some(hit) = self.world.resource::<ModelCache>().models.get(path) {
            return Ok(hit.clone());
        }
        let loaded = match path.extension().and_then(|e| e.to_str()) {
            Some(ext) if ext.eq_ignore_ascii_case("obj") => {
                assets::load_obj_cached(path, &ImportOptions::default())
                    .map(|m| {
                        self.warnings.extend(m.report.messages());
                        (m.mesh, m.materials)
                    })
                    .map_err(|e| e.to_string())
            }
            Some(ext) if ext.eq_ignore_ascii_case("t3d") => assets::read_t3d(path)
                .map(|f| {
                    let slots = f.mesh.material_names.len();
                    (f.mesh, vec![assets::Material::default(); slots])
                })
                .map_err(|e| e.to_string()),
            _ => Err(format!(
                "{}: a mesh must be an .obj or .t3d file",
                path.display()
            )),
        };
        let (mesh, materials) = loaded.map_err(|e| {
            self.invalid(name, format!("entity `{name}`: cannot load its mesh: {e}"))
        })?;
        let handle = self.world.resource_mut::<Assets<MeshData>>().add(mesh);
        let entry = (handle, materials);
        self.world
            .resource_mut::<ModelCache>()
            .models
            .insert(path.to_path_buf(), entry.clone());
        Ok(entry)
    }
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
