//! Normal maps through scene loading, on the CPU: an MTL's `map_Bump` (with `-bm`) reaches the
//! entity's material as a linear texture, a scene's `normal:` override replaces it (relative to
//! the scene file) and keeps the strength, and a greyscale bump map is converted to a normal map.
#![allow(clippy::unwrap_used)]
use bevy_ecs::prelude::*;
use engine::assets::{Assets, ColorSpace, TextureData};
use engine::render::{Material, Mesh};
use engine::scene::{SceneEntity, load_scene};
use std::path::Path;

const OBJ: &str = "mtllib plate.mtl
v 0 0 0
v 1 0 0
v 0 1 0
vt 0 0
vt 1 0
vt 0 1
usemtl plate
f 1/1 2/2 3/3
";
const MTL: &str = "newmtl plate
Kd 0.5 0.5 0.5
map_Bump -bm 0.5 bumps.png
";
const SCENE: &str = r#"(
    entities: [
        (name: "from-mtl", mesh: "models/plate.obj"),
        (
            name: "overridden",
            mesh: "models/plate.obj",
            transform: (translation: (3, 0, 0)),
            material: (normal: "maps/tilted.png"),
        ),
    ],
)"#;

fn write_png(path: &Path, img: image::DynamicImage) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    img.save_with_format(path, image::ImageFormat::Png).unwrap();
}

fn material_of(world: &mut World, name: &str) -> Material {
    let found: Vec<Material> = world
        .query::<(&SceneEntity, &Mesh, &Material)>()
        .iter(world)
        .filter(|(tag, ..)| tag.name == name)
        .map(|(_, _, m)| *m)
        .collect();
    assert_eq!(found.len(), 1, "one drawn entity for {name}");
    found[0]
}

/// The colour space of `m`'s normal map and its texel (2, 2), away from the wrapping edges.
fn inner_texel(world: &World, m: &Material) -> (ColorSpace, Vec<u8>) {
    let assets = world.resource::<Assets<TextureData>>();
    let t = assets.get(m.normal.unwrap()).unwrap();
    let i = (2 * t.width as usize + 2) * 4;
    (t.color_space, t.mips[0].data[i..i + 4].to_vec())
}

#[test]
fn mtl_bump_and_scene_normal_override_reach_the_material() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    std::fs::create_dir_all(root.join("models")).unwrap();
    std::fs::write(root.join("models/plate.obj"), OBJ).unwrap();
    std::fs::write(root.join("models/plate.mtl"), MTL).unwrap();
    std::fs::write(root.join("scene.ron"), SCENE).unwrap();
    // A greyscale height map that rises towards +u.
    let ramp = image::GrayImage::from_fn(8, 8, |x, _| image::Luma([(x * 30) as u8]));
    write_png(
        &root.join("models/bumps.png"),
        image::DynamicImage::ImageLuma8(ramp),
    );
    let tilted = image::RgbImage::from_pixel(4, 4, image::Rgb([200, 128, 220]));
    write_png(
        &root.join("maps/tilted.png"),
        image::DynamicImage::ImageRgb8(tilted),
    );

    let mut world = World::new();
    let camera = load_scene(&mut world, &root.join("scene.ron"));
    assert!(camera.is_ok(), "the scene loads: {:?}", camera.err());

    let from_mtl = material_of(&mut world, "from-mtl");
    assert_eq!(from_mtl.normal_strength, 0.5, "-bm 0.5");
    let (space, texel) = inner_texel(&world, &from_mtl);
    assert_eq!(space, ColorSpace::Linear, "normal maps are not sRGB");
    assert!(
        texel[0] < 128 && texel[2] > 128,
        "the greyscale bump map became a normal leaning to -u: {texel:?}"
    );

    let overridden = material_of(&mut world, "overridden");
    assert_ne!(overridden.normal, from_mtl.normal);
    assert_eq!(
        overridden.normal_strength, 0.5,
        "the MTL's strength is kept"
    );
    let (space, texel) = inner_texel(&world, &overridden);
    assert_eq!(space, ColorSpace::Linear);
    assert_eq!(
        texel,
        vec![200, 128, 220, 255],
        "a colour map is used as it is"
    );
}
