//! GPU tests of the skybox: each of the six directions shows its own face, face edges have no
//! seam, the sky turns with the view but never moves with the camera, geometry covers it, no
//! skybox leaves the clear colour, and changing skyboxes frees the old GPU copy.
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
use anyhow::{Result, ensure};
use engine::app::App;
use engine::assets::{Assets, CubeFace, CubemapData, MeshData};
use engine::camera::Camera;
use engine::render::{
    ClearColor, GpuAssetStats, GpuContext, Material, Mesh, Renderer, Skybox, capture_app_frame,
};
use engine::transform::Transform;
use engine_tests::{app, gpu, quad};
use glam::{Quat, Vec3, Vec4};
use image::RgbaImage;

const W: u32 = 128;
const H: u32 = 96;

fn renderer(ctx: &GpuContext) -> Result<Renderer> {
    Ok(engine_tests::test_renderer(ctx)?)
}

/// Six distinct solid colours, one per face in layer order.
const FACE_COLOURS: [[u8; 4]; 6] = [
    [230, 30, 30, 255],  // +X red
    [30, 230, 230, 255], // -X cyan
    [30, 230, 30, 255],  // +Y green
    [230, 30, 230, 255], // -Y magenta
    [30, 30, 230, 255],  // +Z blue
    [230, 230, 30, 255], // -Z yellow
];

fn solid_faces() -> CubemapData {
    CubemapData::from_fn(8, |face, _| FACE_COLOURS[face.layer() as usize]).expect("8x8 faces")
}

/// A cubemap whose colour is the direction itself, `(d * 0.5 + 0.5)` as sRGB bytes: smooth
/// everywhere, so any jump in an image is a seam.
fn direction_faces(size: u32) -> CubemapData {
    CubemapData::from_fn(size, |_, d| {
        let c = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
        [c(d.x), c(d.y), c(d.z), 255]
    })
    .expect("faces")
}

fn set_sky(app: &mut App, cube: CubemapData) -> engine::assets::Handle<CubemapData> {
    let handle = app
        .world_mut()
        .resource_mut::<Assets<CubemapData>>()
        .add(cube);
    app.world_mut().insert_resource(Skybox { cubemap: handle });
    handle
}

/// A camera at `eye` looking along `forward`.
fn camera_looking(app: &mut App, eye: Vec3, forward: Vec3) -> bevy_ecs::entity::Entity {
    let up = if forward.y.abs() > 0.9 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let mut t = Transform::from_translation(eye);
    t.look_to(forward, up);
    app.world_mut().spawn((Camera::default(), t)).id()
}

fn differs(a: [u8; 4], b: [u8; 4]) -> u8 {
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)
}

#[test]
fn looking_along_each_axis_shows_that_face() -> Result<()> {
    let Some(ctx) = gpu("looking_along_each_axis_shows_that_face") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    for face in CubeFace::ALL {
        let mut app = app();
        set_sky(&mut app, solid_faces());
        camera_looking(&mut app, Vec3::ZERO, face.axis());
        let img = capture_app_frame(&mut r, &mut app, W, H)?;
        let expected = FACE_COLOURS[face.layer() as usize];
        // A 60° view along an axis stays inside that face (corners at ~44°).
        let wrong = img.pixels().filter(|p| differs(p.0, expected) > 2).count();
        ensure!(
            wrong == 0,
            "looking {}: {wrong} pixels are not the face's colour {expected:?} (centre {:?})",
            face.label(),
            img.get_pixel(W / 2, H / 2).0
        );
    }
    Ok(())
}

#[test]
fn a_face_edge_shows_no_seam() -> Result<()> {
    let Some(ctx) = gpu("a_face_edge_shows_no_seam") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    // Look at the +Z | +X edge (x = z), and at the +Z | +Y edge, head on.
    for forward in [Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)] {
        let mut app = app();
        set_sky(&mut app, direction_faces(32));
        camera_looking(&mut app, Vec3::ZERO, forward.normalize());
        let img = capture_app_frame(&mut r, &mut app, W, H)?;
        let centre = img.get_pixel(W / 2, H / 2).0;
        let f = forward.normalize();
        let want = [f.x, f.y, f.z].map(|v| ((v * 0.5 + 0.5) * 255.0).round() as u8);
        ensure!(
            differs(centre, [want[0], want[1], want[2], 255]) <= 6,
            "looking {forward}: centre {centre:?}, the direction's colour is {want:?}"
        );
        // Across the middle row and column (both cross the edge), neighbours differ little.
        let mut worst = 0;
        for x in 1..W {
            let (a, b) = (img.get_pixel(x - 1, H / 2).0, img.get_pixel(x, H / 2).0);
            worst = worst.max(differs(a, b));
        }
        for y in 1..H {
            let (a, b) = (img.get_pixel(W / 2, y - 1).0, img.get_pixel(W / 2, y).0);
            worst = worst.max(differs(a, b));
        }
        ensure!(
            worst <= 4,
            "looking {forward}: neighbouring pixels jump by {worst}/255 (a seam)"
        );
        // Every pixel shows the colour of its own ray's direction: the GPU's cube sampling
        // and the engine's direction-per-texel mapping (which painted the faces) agree.
        let cam = app
            .world_mut()
            .query::<(&Camera, &Transform)>()
            .iter(app.world())
            .map(|(c, t)| (*c, t.rotation))
            .next();
        let Some((camera, rotation)) = cam else {
            anyhow::bail!("no camera");
        };
        let tan = (camera.fov_y_radians * 0.5).tan();
        let aspect = camera.aspect;
        let mut off = 0;
        for y in (0..H).step_by(7) {
            for x in (0..W).step_by(7) {
                let ndc_x = (x as f32 + 0.5) / W as f32 * 2.0 - 1.0;
                let ndc_y = 1.0 - (y as f32 + 0.5) / H as f32 * 2.0;
                let d = (rotation * Vec3::new(ndc_x * tan * aspect, ndc_y * tan, 1.0)).normalize();
                let want = [d.x, d.y, d.z, 1.0].map(|v| ((v * 0.5 + 0.5) * 255.0).round() as u8);
                let got = img.get_pixel(x, y).0;
                if differs(got, want) > 6 {
                    off += 1;
                }
            }
        }
        ensure!(
            off == 0,
            "looking {forward}: {off} sampled pixels do not show their ray's direction colour"
        );
    }
    Ok(())
}

#[test]
fn the_sky_turns_with_the_view_but_not_with_the_position() -> Result<()> {
    let Some(ctx) = gpu("the_sky_turns_with_the_view_but_not_with_the_position") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let rotation = Quat::from_rotation_y(0.5) * Quat::from_rotation_x(-0.35);
    let mut shots: Vec<RgbaImage> = Vec::new();
    for (eye, rot) in [
        (Vec3::ZERO, rotation),
        (Vec3::new(900.0, -250.0, 4000.0), rotation),
        (Vec3::ZERO, Quat::from_rotation_y(0.8) * rotation),
    ] {
        let mut app = app();
        set_sky(&mut app, direction_faces(32));
        app.world_mut().spawn((
            Camera::default(),
            Transform::from_translation(eye).with_rotation(rot),
        ));
        shots.push(capture_app_frame(&mut r, &mut app, W, H)?);
    }
    ensure!(
        shots[0] == shots[1],
        "the same view rotation at two positions must give identical images"
    );
    let changed = shots[0]
        .pixels()
        .zip(shots[2].pixels())
        .filter(|(a, b)| differs(a.0, b.0) > 8)
        .count();
    ensure!(
        changed > (W * H / 2) as usize,
        "turning the view must turn the sky ({changed} pixels changed)"
    );
    Ok(())
}

#[test]
fn geometry_covers_the_sky_and_no_skybox_leaves_the_clear_colour() -> Result<()> {
    let Some(ctx) = gpu("geometry_covers_the_sky_and_no_skybox_leaves_the_clear_colour") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut app = app();
    let clear = Vec4::new(0.0, 0.0, 0.0, 1.0);
    app.world_mut().insert_resource(ClearColor(clear));
    let q = app
        .world_mut()
        .resource_mut::<Assets<MeshData>>()
        .add(quad());
    // A black, unlit quad in front of the camera, covering the centre of the view.
    let dark = Material {
        c_d: 0.0,
        c_s: 0.0,
        c_a: 0.0,
        c_g: 0.0,
        ..Material::default()
    };
    app.world_mut().spawn((
        Mesh::new(q),
        dark,
        Transform::from_xyz(0.0, 0.0, 3.0).with_scale(Vec3::splat(0.5)),
    ));
    camera_looking(&mut app, Vec3::ZERO, Vec3::Z);
    let without = capture_app_frame(&mut r, &mut app, W, H)?;
    let corner = without.get_pixel(2, 2).0;
    ensure!(
        corner == [0, 0, 0, 255],
        "without a skybox the clear colour shows: {corner:?}"
    );
    set_sky(&mut app, solid_faces());
    let with = capture_app_frame(&mut r, &mut app, W, H)?;
    let blue = FACE_COLOURS[CubeFace::PosZ.layer() as usize];
    ensure!(
        differs(with.get_pixel(2, 2).0, blue) <= 2,
        "the sky fills what no geometry covers: {:?}",
        with.get_pixel(2, 2).0
    );
    let centre = with.get_pixel(W / 2, H / 2).0;
    ensure!(
        differs(centre, [0, 0, 0, 255]) <= 2,
        "the quad in front hides the sky: centre {centre:?}"
    );
    app.world_mut().remove_resource::<Skybox>();
    let removed = capture_app_frame(&mut r, &mut app, W, H)?;
    ensure!(
        removed.get_pixel(2, 2).0 == [0, 0, 0, 255],
        "a removed skybox leaves the clear colour again"
    );
    ensure!(
        app.world().resource::<GpuAssetStats>().skybox_bytes == 0,
        "a removed skybox frees its GPU copy"
    );
    Ok(())
}

#[test]
fn changing_the_skybox_frees_the_previous_gpu_copy() -> Result<()> {
    let Some(ctx) = gpu("changing_the_skybox_frees_the_previous_gpu_copy") else {
        return Ok(());
    };
    let mut r = renderer(&ctx)?;
    let mut app = app();
    camera_looking(&mut app, Vec3::ZERO, Vec3::Z);
    let mut previous = None;
    for round in 0..6 {
        // Alternate the two kinds of sky, each a new asset; the old one leaves its store.
        let cube = if round % 2 == 0 {
            solid_faces()
        } else {
            direction_faces(8)
        };
        let handle = set_sky(&mut app, cube);
        if let Some(old) = previous.replace(handle) {
            app.world_mut()
                .resource_mut::<Assets<CubemapData>>()
                .remove(old);
        }
        let img = capture_app_frame(&mut r, &mut app, W, H)?;
        let centre = img.get_pixel(W / 2, H / 2).0;
        if round % 2 == 0 {
            ensure!(
                differs(centre, FACE_COLOURS[4]) <= 2,
                "round {round}: the new sky is drawn: {centre:?}"
            );
        } else {
            ensure!(
                differs(centre, FACE_COLOURS[4]) > 50,
                "round {round}: the new sky is drawn: {centre:?}"
            );
        }
        let bytes = app.world().resource::<GpuAssetStats>().skybox_bytes;
        // 8x8 faces with mips 8, 4, 2, 1: 85 texels of 4 bytes, six faces.
        ensure!(
            bytes == 6 * 85 * 4,
            "round {round}: one cubemap resident ({bytes} bytes)"
        );
        ensure!(
            app.world().resource::<Assets<CubemapData>>().len() == 1,
            "one cubemap in the store"
        );
    }
    Ok(())
}
