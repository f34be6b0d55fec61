//! [`Prefab`]: a model file loaded once, then spawned from any system with `Commands`.
use super::components::MaterialOverrides;
use super::error::SceneError;
use super::spawn::{Part, init_resources, load_model, model_parts};
use crate::{render::Material, transform::Transform};
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use std::path::{Path, PathBuf};

/// A model (`.obj` with its MTL materials, or `.t3d`) imported once, with its materials and
/// textures loaded, ready to be spawned many times from ordinary systems: enemies, pickups,
/// debris. What [`spawn_model`](super::spawn_model) does in one go, split in two so the file is
/// read (and its errors reported) when the game loads, and spawning needs only `Commands`.
///
/// Spawned entities are drawn like [`spawn_model`](super::spawn_model)'s: a model with one
/// submesh is drawn by the root; one with several gets a child per submesh. Every drawn
/// entity carries a [`ModelPart`](super::ModelPart), so hot reload keeps them current.
#[derive(Debug, Clone)]
pub struct Prefab {
    path: PathBuf,
    parts: Vec<Part>,
}

impl Prefab {
    /// Loads the model at `path` (shared with every other user of the file) with `overrides`
    /// on top of its MTL materials. Import warnings are logged.
    pub fn load(
        world: &mut World,
        path: impl AsRef<Path>,
        overrides: &MaterialOverrides,
    ) -> Result<Self, SceneError> {
        init_resources(world);
        let path = path.as_ref();
        let mut warnings = Vec::new();
        let model = load_model(world, path, &mut warnings)?;
        let parts = model_parts(
            world,
            model.mesh,
            &model.materials,
            overrides,
            &mut warnings,
        );
        for w in &warnings {
            log::warn!("{w}");
        }
        super::reload::watch_loaded_files(world);
        Ok(Self {
            path: path.to_path_buf(),
            parts,
        })
    }

    /// The model file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The material of each drawn part, in submesh order.
    pub fn materials(&self) -> impl Iterator<Item = &Material> {
        self.parts.iter().map(|p| &p.material)
    }

    /// Spawns the model with `bundle` (which should hold its [`Transform`]) on the root entity;
    /// returns the root. Despawning the root despawns the parts.
    pub fn spawn(&self, commands: &mut Commands, bundle: impl Bundle) -> Entity {
        let root = commands.spawn(bundle).id();
        match self.parts.as_slice() {
            [only] => {
                commands
                    .entity(root)
                    .insert((only.mesh, only.material, only.model));
            }
            parts => {
                for part in parts {
                    commands.spawn((
                        Transform::IDENTITY,
                        part.mesh,
                        part.material,
                        part.model,
                        ChildOf(root),
                    ));
                }
            }
        }
        root
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Mesh;

    #[test]
    fn a_prefab_loads_once_and_spawns_from_a_system() {
        let dir = std::env::temp_dir().join(format!("prefab-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let obj = dir.join("tri.obj");
        let written = std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert!(written.is_ok(), "{written:?}");
        let mut world = World::new();
        let prefab = Prefab::load(&mut world, &obj, &MaterialOverrides::default());
        let prefab = prefab.map_err(|e| e.to_string());
        let Ok(prefab) = prefab else {
            panic!("{prefab:?}");
        };
        let missing = Prefab::load(
            &mut world,
            dir.join("missing.obj"),
            &MaterialOverrides::default(),
        );
        assert!(
            missing
                .map(|_| ())
                .map_err(|e| e.to_string())
                .is_err_and(|e| e.contains("missing.obj")),
            "a missing file is an error naming it"
        );
        let mut commands_queue = bevy_ecs::world::CommandQueue::default();
        let mut commands = Commands::new(&mut commands_queue, &world);
        for i in 0..3 {
            prefab.spawn(
                &mut commands,
                Transform::from_translation(glam::Vec3::X * i as f32),
            );
        }
        commands_queue.apply(&mut world);
        let meshes: Vec<Mesh> = world.query::<&Mesh>().iter(&world).copied().collect();
        assert_eq!(meshes.len(), 3);
        assert!(meshes.iter().all(|m| *m == meshes[0]), "one shared mesh");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
