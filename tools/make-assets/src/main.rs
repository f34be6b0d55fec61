//! Generates the game's meshes and textures, deterministically, checks every file it writes by
//! reading it back with the engine's importer, and renders previews with the engine's renderer.
//!
//! ```text
//! cargo run --release -p make-assets                      # write assets/
//! cargo run --release -p make-assets -- --preview a.png   # cockpit from the pilot's seat
//! cargo run --release -p make-assets -- --preview-world b.png
//! cargo run --release -p make-assets -- --preview-terrain c.png   # shaded, from above
//! ```
//! `--assets DIR` picks another asset folder (default: the workspace's `assets/`). Previews read
//! the files already written there. See `docs/assets.md`.
//!
//! Modules: `noise` (seeded PRNG and value noise), `mesh` and `shapes` (geometry), `paint`
//! (textures), `cockpit`, `world` and `enemy` (the assets), `sky` (the skybox cubemap), `terrain` (the flight terrain's heightfield and maps), `sprites` (glow and explosion sheet), `export` (OBJ/MTL/PNG writers), `check`
//! (read back with `engine::assets`), `preview` (drawn with `engine::render`).

mod check;
mod cockpit;
mod enemy;
mod export;
mod mesh;
mod noise;
mod paint;
mod preview;
mod shapes;
mod sky;
mod sprites;
mod terrain;
mod world;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::{Mat4, Vec3};

use export::AssetSet;
use preview::{Camera, Item};

const PREVIEW_WIDTH: u32 = 1280;
const PREVIEW_HEIGHT: u32 = 720;

#[derive(Debug, Default)]
struct Args {
    assets: Option<PathBuf>,
    preview: Option<PathBuf>,
    preview_world: Option<PathBuf>,
    preview_terrain: Option<PathBuf>,
}

fn parse_args() -> Result<Args> {
    let mut args = Args::default();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .map(PathBuf::from)
                .with_context(|| format!("{name} needs a path"))
        };
        match a.as_str() {
            "--assets" => args.assets = Some(value("--assets")?),
            "--preview" => args.preview = Some(value("--preview")?),
            "--preview-world" => args.preview_world = Some(value("--preview-world")?),
            "--preview-terrain" => args.preview_terrain = Some(value("--preview-terrain")?),
            "-h" | "--help" => {
                println!(
                    "usage: make-assets [--assets DIR] [--preview OUT.png] [--preview-world OUT.png] [--preview-terrain OUT.png]"
                );
                std::process::exit(0);
            }
            other => bail!("unknown argument {other:?} (try --help)"),
        }
    }
    Ok(args)
}

fn main() -> Result<()> {
    let args = parse_args()?;
    let assets = args.assets.clone().unwrap_or_else(|| {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join("assets")
    });
    if args.preview.is_none() && args.preview_world.is_none() && args.preview_terrain.is_none() {
        return generate(&assets);
    }
    if let Some(out) = &args.preview {
        preview_cockpit(&assets, out)?;
    }
    if let Some(out) = &args.preview_world {
        preview_world(&assets, out)?;
    }
    if let Some(out) = &args.preview_terrain {
        preview_terrain(out)?;
    }
    Ok(())
}

fn generate(assets: &Path) -> Result<()> {
    let mut sets: Vec<(&str, AssetSet)> = vec![("cockpit", cockpit::build())];
    for spec in &world::ASTEROIDS {
        sets.push(("asteroids", world::asteroid(spec)));
    }
    sets.push(("station", world::station()));
    sets.push(("planet", world::terrain()));
    sets.push(("enemies", enemy::drone()));
    let mut total = 0u64;
    for (folder, set) in &sets {
        let (lo, hi) = set.mesh.bounds();
        println!(
            "{folder}/{}: {} triangles, bounds [{:.1} {:.1} {:.1}]..[{:.1} {:.1} {:.1}]",
            set.name,
            set.mesh.triangles.len(),
            lo.x,
            lo.y,
            lo.z,
            hi.x,
            hi.y,
            hi.z
        );
        let written = export::write_set(&assets.join(folder), set)?;
        for path in &written {
            let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            total += size;
            println!("  {:>9} bytes  {}", size, path.display());
        }
        let obj = written.first().context("no OBJ written")?;
        check::written_set(obj, set)?;
        println!("  checked with the engine's importer");
    }
    total += generate_sky(&assets.join("skybox"))?;
    for path in sprites::write(&assets.join("sprites"))? {
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        total += size;
        println!("  {:>9} bytes  {}", size, path.display());
    }
    total += generate_terrain(&assets.join("terrain"))?;
    println!("total {:.2} MB", total as f64 / 1e6);
    Ok(())
}

/// Writes the skybox's six faces into `dir` and checks them with the engine's cubemap loader.
/// Returns the bytes written.
fn generate_sky(dir: &Path) -> Result<u64> {
    let faces = sky::faces(sky::FACE_SIZE, sky::SEED);
    println!(
        "skybox: six {0}x{0} faces, seed {1}",
        sky::FACE_SIZE,
        sky::SEED
    );
    let mut total = 0;
    for (face, image) in engine::assets::CubeFace::ALL.iter().zip(&faces) {
        let path = dir.join(face.file_name());
        let bytes = export::png_bytes(image, false)?;
        export::atomic_write(&path, &bytes)?;
        total += bytes.len() as u64;
        println!("  {:>9} bytes  {}", bytes.len(), path.display());
    }
    check::written_sky(dir, &faces)?;
    println!("  checked with the engine's cubemap loader");
    Ok(total)
}

/// Writes the flight terrain into `dir` and reads its images back. Returns the bytes written.
fn generate_terrain(dir: &Path) -> Result<u64> {
    let start = std::time::Instant::now();
    let t = terrain::build()?;
    println!(
        "terrain: {0}x{0} heights, {1}x{1} colour and normal maps, {2:.0} ms",
        t.side,
        terrain::MAP_SIDE,
        start.elapsed().as_secs_f64() * 1e3
    );
    let mut total = 0;
    for path in terrain::write(dir, &t)? {
        let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        total += size;
        println!("  {:>9} bytes  {}", size, path.display());
    }
    terrain::check(dir, &t)?;
    println!("  terrain images read back and checked");
    Ok(total)
}

/// The flight terrain from straight above, shaded by a low sun through its normal map:
/// `out` in colour and `out` with `-relief` before the extension as grey relief.
fn preview_terrain(out: &Path) -> Result<()> {
    let t = terrain::build()?;
    save_preview(&terrain::preview(&t, true), out)?;
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    save_preview(
        &terrain::preview(&t, false),
        &out.with_file_name(format!("{stem}-relief.png")),
    )
}

fn save_preview(image: &image::RgbaImage, out: &Path) -> Result<()> {
    export::atomic_write(out, &export::png_bytes(image, false)?)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Light direction (towards the light) in the previews' world space.
fn light() -> Vec3 {
    Vec3::new(-0.3, 0.8, -0.5).normalize()
}

/// The cockpit from the pilot's seat: the camera at the world origin looking along +Z, the mesh
/// placed with the seed's transform (scale 0.05, 180° about Y, offset (0, −0.8, 2.1)).
fn preview_cockpit(assets: &Path, out: &Path) -> Result<()> {
    let camera_from_cockpit = Mat4::from_translation(Vec3::new(0.0, -0.8, 2.1))
        * Mat4::from_rotation_y(std::f32::consts::PI)
        * Mat4::from_scale(Vec3::splat(0.05));
    let item = Item::new(&assets.join("cockpit/cockpit.obj"), camera_from_cockpit);
    let camera = Camera {
        view_from_world: Mat4::IDENTITY,
        fov_y_radians: 60f32.to_radians(),
        near: 0.05,
    };
    let image = preview::render(&[item], camera, light(), PREVIEW_WIDTH, PREVIEW_HEIGHT)?;
    save_preview(&image, out)
}

/// The world meshes arranged in one view: the station in front, asteroids around it, the planet
/// surface far below.
fn preview_world(assets: &Path, out: &Path) -> Result<()> {
    let place = |t: Vec3, rot: Mat4, s: f32| {
        Mat4::from_translation(t) * rot * Mat4::from_scale(Vec3::splat(s))
    };
    let items = vec![
        Item::new(
            &assets.join("station/station.obj"),
            place(
                Vec3::new(10.0, 0.0, 0.0),
                Mat4::from_rotation_x(-0.45) * Mat4::from_rotation_z(0.25),
                1.0,
            ),
        ),
        Item::new(
            &assets.join("asteroids/asteroid_a.obj"),
            place(
                Vec3::new(-95.0, 25.0, -10.0),
                Mat4::from_rotation_y(0.7),
                1.0,
            ),
        ),
        Item::new(
            &assets.join("asteroids/asteroid_b.obj"),
            place(
                Vec3::new(-55.0, -25.0, -75.0),
                Mat4::from_rotation_z(0.5),
                1.0,
            ),
        ),
        Item::new(
            &assets.join("asteroids/asteroid_c.obj"),
            place(Vec3::new(95.0, 35.0, 40.0), Mat4::from_rotation_x(1.1), 1.0),
        ),
        Item::new(
            &assets.join("planet/terrain.obj"),
            place(Vec3::new(0.0, -330.0, 650.0), Mat4::IDENTITY, 1.0),
        ),
    ];
    let eye = Vec3::new(-25.0, 22.0, -150.0);
    let camera = Camera {
        view_from_world: glam::camera::lh::view::look_at_mat4(
            eye,
            Vec3::new(0.0, -20.0, 0.0),
            Vec3::Y,
        ),
        fov_y_radians: 60f32.to_radians(),
        near: 1.0,
    };
    let image = preview::render(&items, camera, light(), PREVIEW_WIDTH, PREVIEW_HEIGHT)?;
    save_preview(&image, out)
}
