//! The `mesh_lods` field: each listed mesh's coarser levels, loaded and checked while the scene
//! is planned, then given (as [`MeshLods`]) to every entity that draws the mesh.
use super::import::load_model;
use super::plan::Loader;
use crate::ron_file::RonFileError;
use crate::scene::error::SceneError;
use crate::scene::format::{MeshLodsDesc, line_of};
use crate::{
    assets::{Assets, Handle, MeshData},
    render::{MeshLod, MeshLodError, MeshLods},
};
use std::collections::HashMap;

impl Loader<'_> {
    /// Loads every mesh of the `mesh_lods` field and checks its levels.
    pub(super) fn plan_lods(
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
            let invalid = |this: &Self, file: &str, message: String| -> SceneError {
                RonFileError::Invalid {
                    path: this.scene_path.to_path_buf(),
                    line: this.line_from(entry, file),
                    message: format!("mesh_lods of `{}`: {message}", desc.mesh),
                }
                .into()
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
            let base = load(self, &desc.mesh)?.mesh;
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
                let mesh = load(self, file)?.mesh;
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
                    .map_or(desc.mesh.as_str(), |(file, _)| file.as_str());
                invalid(self, file, e.to_string())
            })?;
            if lods.insert(base, chain).is_some() {
                return Err(invalid(self, &desc.mesh, "listed twice".to_owned()));
            }
        }
        Ok(lods)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{scenes, world};
    use crate::render::Mesh;
    use crate::scene::{ModelCache, load_scene};
    use std::path::Path;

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
}
