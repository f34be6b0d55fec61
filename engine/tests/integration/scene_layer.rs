//! The scene layer through the engine's public API, on the CPU: MTL colours reach the entities'
//! materials, scene files override them, copies share one batch, `spawn_model` keeps error
//! sources, and a scene path that is not a regular file is an error, never a hang.
#![allow(clippy::unwrap_used)]
use bevy_ecs::prelude::*;
use engine::render::{FrameStats, Material, Mesh, RenderBatches, extract_render_batches};
use engine::scene::{SceneEntity, SceneError, load_scene, spawn_model};
use engine::transform::Transform;
use glam::Vec3;
use std::path::Path;

/// Two triangles, one red and one green (`Kd` only, green also glows blue through `Ke`).
const PARTS_OBJ: &str = "mtllib parts.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 1 1 0
usemtl red
f 1 2 3
usemtl green
f 2 4 3
";
const PARTS_MTL: &str = "newmtl red
Kd 0.8 0.1 0.1
newmtl green
Kd 0.1 0.7 0.2
Ke 0 0 0.5
";
/// One triangle, one material.
const CRATE_OBJ: &str = "mtllib crate.mtl
v 0 0 0
v 1 0 0
v 0 1 0
usemtl wood
f 1 2 3
";
const CRATE_MTL: &str = "newmtl wood
Kd 0.5 0.3 0.1
Ks 0.2 0.2 0.2
Ns 12
";

const SCENE: &str = r#"(
    entities: [
        (name: "parts", mesh: "parts.obj"),
        (
            name: "tinted",
            mesh: "parts.obj",
            transform: (translation: (3, 0, 0)),
            material: (diffuse_color: (0.2, 0.2, 0.9), c_d: 0.7),
        ),
        (name: "crate-1", mesh: "crate.obj", transform: (translation: (0, 0, 5))),
        (name: "crate-2", mesh: "crate.obj", transform: (translation: (2, 0, 5))),
        (name: "crate-3", mesh: "crate.obj", transform: (translation: (4, 0, 5))),
    ],
)"#;

fn fixture() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("parts.obj", PARTS_OBJ),
        ("parts.mtl", PARTS_MTL),
        ("crate.obj", CRATE_OBJ),
        ("crate.mtl", CRATE_MTL),
        ("scene.ron", SCENE),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

/// The materials of the drawn entities of the scene entity `name` (itself or its children).
fn materials_of(world: &mut World, name: &str) -> Vec<Material> {
    world
        .query::<(&SceneEntity, &Mesh, &Material)>()
        .iter(world)
        .filter(|(tag, ..)| tag.name == name)
        .map(|(_, _, m)| *m)
        .collect()
}

fn loaded(dir: &Path) -> World {
    let mut world = World::new();
    let camera = load_scene(&mut world, &dir.join("scene.ron"));
    assert!(camera.is_ok(), "the scene loads: {:?}", camera.err());
    world
}

#[test]
fn kd_only_materials_give_each_submesh_its_colour() {
    let dir = fixture();
    let mut world = loaded(dir.path());
    let mut parts = materials_of(&mut world, "parts");
    assert_eq!(parts.len(), 2, "one drawn entity per submesh");
    parts.sort_by(|a, b| b.diffuse_color.x.total_cmp(&a.diffuse_color.x));
    assert_eq!(parts[0].diffuse_color, Vec3::new(0.8, 0.1, 0.1), "red's Kd");
    assert_eq!(
        parts[1].diffuse_color,
        Vec3::new(0.1, 0.7, 0.2),
        "green's Kd"
    );
    assert_eq!(
        parts[1].glow_color,
        Vec3::new(0.0, 0.0, 0.5),
        "Ke without map_Ke"
    );
    assert_eq!(parts[0].glow_color, Vec3::ZERO, "no Ke: no glow");
    assert!(
        parts.iter().all(|m| m.diffuse.is_none()),
        "no map_Kd: no texture, so the colour alone decides"
    );
}

#[test]
fn a_scene_colour_overrides_the_mtl_and_keeps_the_rest() {
    let dir = fixture();
    let mut world = loaded(dir.path());
    let tinted = materials_of(&mut world, "tinted");
    assert_eq!(tinted.len(), 2);
    for m in &tinted {
        assert_eq!(
            m.diffuse_color,
            Vec3::new(0.2, 0.2, 0.9),
            "the override wins"
        );
        assert_eq!(m.c_d, 0.7, "the scene's weight");
    }
    assert!(
        tinted
            .iter()
            .any(|m| m.glow_color == Vec3::new(0.0, 0.0, 0.5)),
        "colours not overridden still come from the MTL"
    );
}

#[test]
fn three_copies_of_one_mesh_are_equal_materials_and_one_batch() {
    let dir = fixture();
    let mut world = loaded(dir.path());
    let crates: Vec<Material> = ["crate-1", "crate-2", "crate-3"]
        .iter()
        .flat_map(|n| materials_of(&mut world, n))
        .collect();
    assert_eq!(crates.len(), 3);
    assert!(
        crates.iter().all(|m| *m == crates[0]),
        "equal materials: {crates:?}"
    );
    assert_eq!(crates[0].diffuse_color, Vec3::new(0.5, 0.3, 0.1));
    assert_eq!(crates[0].specular_color, Vec3::new(0.2, 0.2, 0.2));
    assert_eq!(crates[0].shininess, 12.0, "Ns");
    world.init_resource::<RenderBatches>();
    world.init_resource::<FrameStats>();
    world.run_system_cached(extract_render_batches).unwrap();
    let batches = world.resource::<RenderBatches>();
    let with_crate: Vec<_> = batches
        .batches
        .iter()
        .filter(|b| b.material == crates[0])
        .collect();
    assert_eq!(with_crate.len(), 1, "one batch for the three crates");
    assert_eq!(with_crate[0].instances.len(), 3, "of three instances");
    assert_eq!(
        batches.batches.len(),
        5,
        "2 parts + 2 tinted parts + 1 crate batch"
    );
}

#[test]
fn spawn_model_returns_a_root_with_a_child_per_submesh() {
    let dir = fixture();
    let mut world = World::new();
    let at = Transform::from_xyz(1.0, 2.0, 3.0);
    let root = spawn_model(&mut world, dir.path().join("parts.obj"), at).unwrap();
    assert_eq!(world.get::<Transform>(root), Some(&at));
    let children: Vec<Entity> = world
        .get::<bevy_ecs::hierarchy::Children>(root)
        .map(|c| c.iter().collect())
        .unwrap_or_default();
    assert_eq!(children.len(), 2, "two submeshes, two children");
    let colours: Vec<Vec3> = children
        .iter()
        .filter_map(|&c| world.get::<Material>(c).map(|m| m.diffuse_color))
        .collect();
    assert!(colours.contains(&Vec3::new(0.8, 0.1, 0.1)), "{colours:?}");
    assert!(colours.contains(&Vec3::new(0.1, 0.7, 0.2)), "{colours:?}");
    let one = spawn_model(
        &mut world,
        dir.path().join("crate.obj"),
        Transform::IDENTITY,
    )
    .unwrap();
    assert!(
        world.get::<Mesh>(one).is_some(),
        "a one-material model is drawn by its root"
    );
}

#[test]
fn a_broken_model_keeps_the_obj_error_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("bad.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    let err = spawn_model(&mut World::new(), &obj, Transform::IDENTITY).unwrap_err();
    assert!(matches!(err, SceneError::Model(_)), "{err:?}");
    let source = std::error::Error::source(&err).map(|s| s.to_string());
    assert!(
        source.as_deref().is_some_and(|s| s.contains("bad.obj:3")),
        "the source is the OBJ error with its line: {source:?}"
    );
    // In a scene, the error names the scene line and keeps the same source.
    let scene = dir.path().join("s.ron");
    std::fs::write(
        &scene,
        "(entities: [\n\n(name: \"x\", mesh: \"bad.obj\"),\n])",
    )
    .unwrap();
    let err = load_scene(&mut World::new(), &scene).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("s.ron:3") && text.contains("bad.obj:3"),
        "{text}"
    );
    assert!(matches!(err, SceneError::Mesh { .. }), "{err:?}");
}

#[cfg(unix)]
#[test]
fn a_fifo_or_endless_device_as_a_scene_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.ron");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        println!("SKIP a_fifo_or_endless_device_as_a_scene_is_an_error_naming_it: no mkfifo");
        return;
    }
    let zero = dir.path().join("zero.ron");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    for path in [fifo, zero] {
        let start = std::time::Instant::now();
        let err = load_scene(&mut World::new(), &path).unwrap_err();
        assert!(matches!(err, SceneError::Read { .. }), "{err:?}");
        assert!(
            err.to_string()
                .contains(&*path.file_name().unwrap().to_string_lossy()),
            "names the file: {err}"
        );
        assert!(
            start.elapsed() < std::time::Duration::from_secs(5),
            "refused at once"
        );
    }
}
