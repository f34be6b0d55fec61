//! Asset hot reload through the engine's public API, without a GPU: an edited OBJ, MTL or
//! texture is swapped in (generation bumped, new data); a broken edit keeps the last good asset
//! and is reported with its file and line.
#![allow(clippy::unwrap_used)]
use bevy_ecs::prelude::*;
use engine::app::App;
use engine::assets::{Assets, Handle, MeshData, TextureData};
use engine::render::{Material, Mesh};
use engine::scene::{
    HotReload, SceneInfo, ScenePlugin, load_scene, reload_changed_assets, spawn_model,
};
use engine::transform::Transform;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

const OBJ: &str = "mtllib model.mtl
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
usemtl skin
f 1/1 2/1 3/1
";
const OBJ_TWO_TRIANGLES: &str = "mtllib model.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 1 1 0
vt 0 0
usemtl skin
f 1/1 2/1 3/1
f 2/1 4/1 3/1
";
/// Line 8 refers to a vertex that does not exist.
const OBJ_BROKEN: &str = "mtllib model.mtl
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
usemtl skin
f 1/1 2/1 3/1
f 1/1 2/1 9/1
";
const MTL: &str = "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n";
const MTL_GREY: &str = "newmtl skin\nKd 0.5 0.5 0.5\nmap_Kd skin.png\n";
/// Line 2 is not a colour.
const MTL_BROKEN: &str = "newmtl skin\nKd 0.5 zz\nmap_Kd skin.png\n";

fn png(path: &Path, rgb: [u8; 3]) {
    image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
        .save(path)
        .unwrap();
}

/// Writes `bytes` and moves the modification time forward, so the edit is seen whatever the
/// file system's time resolution.
fn edit(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
    touch(path);
}

fn touch(path: &Path) {
    static BUMP: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    let n = BUMP.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let when = SystemTime::now() + Duration::from_secs(10 * n);
    std::fs::File::options()
        .write(true)
        .open(path)
        .unwrap()
        .set_modified(when)
        .unwrap();
}

fn fixture() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("model.obj"), OBJ).unwrap();
    std::fs::write(dir.path().join("model.mtl"), MTL).unwrap();
    png(&dir.path().join("skin.png"), [255, 0, 0]);
    std::fs::write(
        dir.path().join("scene.ron"),
        r#"(entities: [(name: "m", mesh: "model.obj")])"#,
    )
    .unwrap();
    dir
}

struct Spawned {
    entity: Entity,
    mesh: Handle<MeshData>,
    texture: Handle<TextureData>,
}

fn spawned(world: &mut World, dir: &Path) -> Spawned {
    let entity = spawn_model(world, dir.join("model.obj"), Transform::IDENTITY).unwrap();
    let mesh = world.get::<Mesh>(entity).unwrap().mesh;
    let texture = world.get::<Material>(entity).unwrap().diffuse.unwrap();
    Spawned {
        entity,
        mesh,
        texture,
    }
}

fn triangles(world: &World, h: Handle<MeshData>) -> usize {
    world
        .resource::<Assets<MeshData>>()
        .get(h)
        .unwrap()
        .triangle_count()
}

fn first_pixel(world: &World, h: Handle<TextureData>) -> Vec<u8> {
    world.resource::<Assets<TextureData>>().get(h).unwrap().mips[0].data[..4].to_vec()
}

#[test]
fn an_edited_obj_mtl_and_texture_are_swapped_in() {
    let dir = fixture();
    let mut world = World::new();
    let s = spawned(&mut world, dir.path());
    assert_eq!(triangles(&world, s.mesh), 1);
    assert!(
        reload_changed_assets(&mut world).reloaded.is_empty(),
        "nothing edited, nothing reloaded"
    );

    edit(&dir.path().join("model.obj"), OBJ_TWO_TRIANGLES.as_bytes());
    let report = reload_changed_assets(&mut world);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert_eq!(triangles(&world, s.mesh), 2, "the new mesh, same handle");
    assert_eq!(
        world.resource::<Assets<MeshData>>().generation(s.mesh),
        Some(1),
        "generation bumped so the renderer uploads again"
    );

    png(&dir.path().join("skin.png"), [0, 0, 255]);
    touch(&dir.path().join("skin.png"));
    let report = reload_changed_assets(&mut world);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert_eq!(first_pixel(&world, s.texture), vec![0, 0, 255, 255]);
    assert_eq!(
        world
            .resource::<Assets<TextureData>>()
            .generation(s.texture),
        Some(1)
    );

    edit(&dir.path().join("model.mtl"), MTL_GREY.as_bytes());
    let report = reload_changed_assets(&mut world);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    let material = world.get::<Material>(s.entity).unwrap();
    assert_eq!(
        material.diffuse_color,
        glam::Vec3::splat(0.5),
        "the MTL's new Kd"
    );
    assert_eq!(material.diffuse, Some(s.texture), "same texture handle");
}

#[test]
fn broken_edits_keep_the_last_good_assets_and_name_file_and_line() {
    let dir = fixture();
    let mut world = World::new();
    load_scene(&mut world, &dir.path().join("scene.ron")).unwrap();
    let entity = world
        .query_filtered::<Entity, With<Mesh>>()
        .iter(&world)
        .next()
        .unwrap();
    let mesh = world.get::<Mesh>(entity).unwrap().mesh;
    let texture = world.get::<Material>(entity).unwrap().diffuse.unwrap();

    edit(&dir.path().join("model.obj"), OBJ_BROKEN.as_bytes());
    let report = reload_changed_assets(&mut world);
    let errors: Vec<String> = report.errors.iter().map(|e| e.to_string()).collect();
    assert!(
        errors.iter().any(|e| e.contains("model.obj:8")),
        "names the OBJ and its line: {errors:?}"
    );
    assert_eq!(triangles(&world, mesh), 1, "the last good mesh stays");
    assert_eq!(
        world.resource::<Assets<MeshData>>().generation(mesh),
        Some(0)
    );
    let shown = world
        .resource::<SceneInfo>()
        .error
        .clone()
        .unwrap_or_default();
    assert!(shown.contains("model.obj:8"), "on screen too: {shown:?}");

    std::fs::write(dir.path().join("skin.png"), b"not a png at all").unwrap();
    touch(&dir.path().join("skin.png"));
    let report = reload_changed_assets(&mut world);
    let errors: Vec<String> = report.errors.iter().map(|e| e.to_string()).collect();
    assert!(
        errors.iter().any(|e| e.contains("skin.png")),
        "names the texture: {errors:?}"
    );
    assert_eq!(
        first_pixel(&world, texture),
        vec![255, 0, 0, 255],
        "old texture stays"
    );

    edit(&dir.path().join("model.mtl"), MTL_BROKEN.as_bytes());
    edit(&dir.path().join("model.obj"), OBJ.as_bytes());
    let report = reload_changed_assets(&mut world);
    let errors: Vec<String> = report.errors.iter().map(|e| e.to_string()).collect();
    assert!(
        errors.iter().any(|e| e.contains("model.mtl:2")),
        "names the MTL and its line: {errors:?}"
    );
    let material = world.get::<Material>(entity).unwrap();
    assert_eq!(
        material.diffuse_color,
        glam::Vec3::ONE,
        "old material stays"
    );

    // Fixing everything clears the error; F6 (a scene reload) also picks up edits.
    edit(&dir.path().join("model.mtl"), MTL_GREY.as_bytes());
    png(&dir.path().join("skin.png"), [0, 255, 0]);
    touch(&dir.path().join("skin.png"));
    load_scene(&mut world, &dir.path().join("scene.ron")).unwrap();
    let broken: Vec<_> = world
        .resource::<HotReload>()
        .broken()
        .map(|(p, _)| p.to_path_buf())
        .collect();
    assert!(broken.is_empty(), "{broken:?}");
    assert_eq!(world.resource::<SceneInfo>().error, None);
    assert_eq!(first_pixel(&world, texture), vec![0, 255, 0, 255]);
    let entity = world
        .query_filtered::<Entity, With<Mesh>>()
        .iter(&world)
        .next()
        .unwrap();
    assert_eq!(
        world.get::<Material>(entity).unwrap().diffuse_color,
        glam::Vec3::splat(0.5)
    );
}

#[test]
fn a_running_app_picks_up_an_edit_within_a_second() {
    let dir = fixture();
    let mut app = App::new();
    app.add_plugins(ScenePlugin);
    let s = spawned(app.world_mut(), dir.path());
    app.update();
    edit(&dir.path().join("model.obj"), OBJ_TWO_TRIANGLES.as_bytes());
    let start = Instant::now();
    while triangles(app.world(), s.mesh) == 1 && start.elapsed() < Duration::from_secs(3) {
        app.update();
        std::thread::sleep(Duration::from_millis(10));
    }
    let took = start.elapsed();
    assert_eq!(triangles(app.world(), s.mesh), 2, "the edit arrived");
    assert!(took < Duration::from_secs(1), "within a second: {took:?}");
}
