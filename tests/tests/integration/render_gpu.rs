//! GPU tests of the renderer: golden images, the Phong formula pixel by pixel, batching draw
//! counts, mirrored culling, the cockpit layer, hot reload.
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`
//! (CI), where it fails. `WGPU_BACKEND` defaults to Vulkan (lavapipe in CI). Golden references
//! live in `tests/golden/`; `UPDATE_GOLDEN=1` rewrites them, a missing one fails.
use crate::golden::{check_golden, golden_dir};
use anyhow::{Context as _, Result, bail};
use bevy_ecs::hierarchy::ChildOf;
use engine::app::App;
use engine::assets::{Assets, ColorSpace, MeshData, TextureData};
use engine::render::{
    CockpitLayer, DebugView, DirectionalLight, FrameStats, GpuContext, Material, Mesh, Renderer,
    RendererConfig, capture_app_frame,
};
use engine::transform::Transform;
use engine_tests::{app, camera_at, cube, gpu, quad, sphere, textured_material};
use glam::{Quat, Vec3, Vec4};
use image::RgbaImage;
use std::path::{Path, PathBuf};

const W: u32 = 256;
const H: u32 = 192;

// ---------------------------------------------------------------- GPU helper

fn renderer(ctx: &GpuContext) -> Renderer {
    Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            ..Default::default()
        },
    )
    .expect("renderer")
}

// ---------------------------------------------------------------- scenes

/// The lit textured cube scene: a cube turned to show three faces, seen from above-front.
fn cube_scene() -> App {
    let mut app = app();
    let world = app.world_mut();
    let (cube, ball) = {
        let mut m = world.resource_mut::<Assets<MeshData>>();
        (m.add(cube()), m.add(sphere()))
    };
    let material = textured_material(world);
    world.spawn((
        Mesh::new(cube),
        material,
        Transform::from_xyz(-0.55, 0.0, 0.0).with_rotation(Quat::from_rotation_y(0.6)),
    ));
    world.spawn((
        Mesh::new(ball),
        Material {
            shininess: 12.0,
            ..material
        },
        Transform::from_xyz(0.65, 0.0, 0.0).with_scale(Vec3::splat(0.9)),
    ));
    world.insert_resource(DirectionalLight {
        direction: Vec3::new(-0.5, 1.0, -0.8),
        color: Vec3::ONE,
    });
    camera_at(&mut app, Vec3::new(0.0, 1.2, -2.2), Vec3::ZERO);
    app
}

fn capture(r: &mut Renderer, app: &mut App) -> RgbaImage {
    capture_app_frame(r, app, W, H).expect("capture")
}

// ---------------------------------------------------------------- tests

#[test]
fn lit_textured_cube_matches_golden() -> Result<()> {
    let Some(ctx) = gpu("lit_textured_cube_matches_golden") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut app = cube_scene();
    let img = capture(&mut r, &mut app);
    let stats = *app.world().resource::<FrameStats>();
    assert_eq!(stats.draw_calls, 2, "a cube and a sphere: two draws");
    check_golden("lit_cube", &img)
}

#[test]
fn each_debug_view_matches_golden() -> Result<()> {
    let Some(ctx) = gpu("each_debug_view_matches_golden") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut app = cube_scene();
    let mut failures = Vec::new();
    let mut images = Vec::new();
    // The cube scene has no normal maps: there the normal-mapped view must show the geometric
    // normal. Its golden comes from the bumpy quad instead.
    let mut geometric = None;
    for view in DebugView::ALL {
        app.insert_resource(view);
        let img = capture(&mut r, &mut app);
        if view == DebugView::NormalMapped {
            assert_eq!(
                Some(&img),
                geometric.as_ref(),
                "without a normal map the normal-mapped view equals the normals view"
            );
            continue;
        }
        if view == DebugView::Normals {
            geometric = Some(img.clone());
        }
        if let Err(e) = check_golden(&format!("view_{}", view.name()), &img) {
            failures.push(e.to_string());
        }
        images.push(img);
    }
    // A fresh renderer: GPU copies are keyed by handle, and every App's handles start at 0.
    let mut r = renderer(&ctx);
    let mut bumpy = bump_quad_scene(Some(bumps_normal_map()));
    bumpy.insert_resource(DebugView::NormalMapped);
    let img = capture(&mut r, &mut bumpy);
    if let Err(e) = check_golden("view_normal-mapped", &img) {
        failures.push(e.to_string());
    }
    bumpy.insert_resource(DebugView::Normals);
    assert_ne!(
        capture(&mut r, &mut bumpy),
        img,
        "with a normal map the normal-mapped view differs from the geometric normals"
    );
    for i in 0..images.len() {
        for j in i + 1..images.len() {
            assert_ne!(
                images[i],
                images[j],
                "{} and {} render the same",
                DebugView::ALL[i],
                DebugView::ALL[j]
            );
        }
    }
    if !failures.is_empty() {
        bail!("{}", failures.join("\n"));
    }
    Ok(())
}

#[test]
fn thousand_instances_of_two_meshes_and_two_materials_take_four_draws() -> Result<()> {
    let Some(ctx) = gpu("thousand_instances") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut app = app();
    let world = app.world_mut();
    let meshes = {
        let mut m = world.resource_mut::<Assets<MeshData>>();
        [m.add(cube()), m.add(quad())]
    };
    let a = textured_material(world);
    let b = Material {
        c_d: 0.9,
        c_s: 0.1,
        ..Material::default()
    };
    for i in 0..1000 {
        let (x, y) = ((i % 40) as f32, (i / 40) as f32);
        world.spawn((
            Mesh::new(meshes[i % 2]),
            if (i / 2) % 2 == 0 { a } else { b },
            Transform::from_xyz(x - 19.5, y - 12.0, 30.0)
                .with_rotation(Quat::from_rotation_y(i as f32 * 0.1))
                .with_scale(Vec3::splat(0.7)),
        ));
    }
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    let img = capture(&mut r, &mut app);
    let stats = *app.world().resource::<FrameStats>();
    assert_eq!(stats.instances, 1000);
    assert_eq!(stats.batches, 4, "2 meshes × 2 materials");
    assert_eq!(
        stats.draw_calls, 4,
        "one instanced draw per (mesh, material)"
    );
    assert_eq!(stats.triangles, 500 * 12 + 500 * 2);
    check_golden("instances_1000", &img)
}

#[test]
fn mirrored_object_is_culled_like_its_mirror_image() -> Result<()> {
    let Some(ctx) = gpu("mirrored_object") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    // Camera and light on the plane x = 0: mirroring the cube in x must mirror the picture.
    let scene = |scale_x: f32| {
        let mut app = app();
        let world = app.world_mut();
        let cube = world.resource_mut::<Assets<MeshData>>().add(cube());
        let material = textured_material(world);
        world.spawn((
            Mesh::new(cube),
            material,
            Transform::from_rotation(Quat::from_rotation_y(0.6))
                .with_scale(Vec3::new(scale_x, 1.0, 1.0)),
        ));
        world.insert_resource(DirectionalLight {
            direction: Vec3::new(0.0, 1.0, -0.8),
            color: Vec3::ONE,
        });
        // Mirror the rotation too, so the mirrored cube is the exact mirror image.
        if scale_x < 0.0 {
            let mut q = world.query::<&mut Transform>();
            for mut t in q.iter_mut(world) {
                t.rotation = Quat::from_rotation_y(-0.6);
            }
        }
        camera_at(&mut app, Vec3::new(0.0, 1.2, -2.2), Vec3::ZERO);
        app
    };
    let normal = capture(&mut r, &mut scene(1.0));
    let mut app = scene(-1.0);
    let mirrored = capture(&mut r, &mut app);
    let flipped = image::imageops::flip_horizontal(&normal);
    let differing = flipped
        .pixels()
        .zip(mirrored.pixels())
        .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 6))
        .count();
    let outside = W * H / 100;
    if differing as u32 > outside {
        mirrored.save(golden_dir().join("mirrored-actual.png"))?;
        bail!(
            "mirrored cube differs from the flipped picture in {differing} pixels (inside faces drawn?)"
        );
    }
    check_golden("mirrored", &mirrored)
}

#[test]
fn cockpit_layer_is_drawn_in_front_of_a_wall_it_intersects() -> Result<()> {
    let Some(ctx) = gpu("cockpit_layer") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut app = app();
    let world = app.world_mut();
    let (cube_h, quad_h) = {
        let mut m = world.resource_mut::<Assets<MeshData>>();
        (m.add(cube()), m.add(quad()))
    };
    let wall = Material {
        c_d: 0.0,
        c_s: 0.0,
        c_a: 0.0,
        c_g: 1.0,
        ..Material::default()
    };
    let wall_glow = world
        .resource_mut::<Assets<TextureData>>()
        .add(TextureData::solid([40, 200, 40, 255], ColorSpace::Srgb));
    let wall = Material {
        glow: Some(wall_glow),
        glow_color: Vec3::ONE,
        ..wall
    };
    // The wall at z = 2 cuts the cube (centre z = 2.35, nearest edge 1.67): as world geometry
    // only its nearest edge pokes through.
    world.spawn((
        Mesh::new(quad_h),
        wall,
        Transform::from_xyz(0.0, 0.0, 2.0).with_scale(Vec3::splat(4.0)),
    ));
    let cam = camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    let material = textured_material(app.world_mut());
    let cockpit = app
        .world_mut()
        .spawn((
            Mesh::new(cube_h),
            material,
            Transform::from_xyz(0.0, 0.0, 2.35).with_rotation(Quat::from_rotation_y(0.5)),
            CockpitLayer,
            ChildOf(cam),
        ))
        .id();
    let img = capture(&mut r, &mut app);
    assert_eq!(app.world().resource::<FrameStats>().draw_calls, 2);
    // Without the layer, the wall hides the cube's far half; with it, none of it.
    app.world_mut().entity_mut(cockpit).remove::<CockpitLayer>();
    let clipped = capture(&mut r, &mut app);
    if std::env::var("RENDER_TEST_DUMP").is_ok() {
        img.save("/tmp/cockpit_in_front.png")?;
        clipped.save("/tmp/cockpit_clipped.png")?;
    }
    let is_wall = |p: &image::Rgba<u8>| p[1] > 150 && p[0] < 120;
    let wall_in_front = img.pixels().filter(|p| is_wall(p)).count();
    let wall_clipped = clipped.pixels().filter(|p| is_wall(p)).count();
    assert!(
        wall_clipped > wall_in_front + 1500,
        "the world-layer cube must be cut by the wall ({wall_clipped} wall pixels) and the cockpit one not ({wall_in_front})"
    );
    check_golden("cockpit_layer", &img)
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(l: f32) -> f32 {
    let l = l.clamp(0.0, 1.0);
    255.0
        * if l <= 0.003_130_8 {
            l * 12.92
        } else {
            1.055 * l.powf(1.0 / 2.4) - 0.055
        }
}

/// The Phong formula with the colour factors, `mat_d = Kd·map_Kd`, `mat_s = Ks·map_Ks`,
/// `mat_glow = Ke·map_Ke`, checked at the centre pixel for the lit result and each term: once
/// with textures and non-white factors, once with no textures (a missing map samples white,
/// so the factors alone decide).
#[test]
fn centre_pixel_equals_the_phong_formula_for_lit_and_each_term() -> Result<()> {
    let Some(ctx) = gpu("phong_pixel_check") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let (d, s, g) = (
        [200u8, 120, 80, 255],
        [180u8, 150, 120, 255],
        [30u8, 60, 20, 255],
    );
    let lin = |c: [u8; 4]| {
        Vec3::new(
            srgb_to_linear(c[0]),
            srgb_to_linear(c[1]),
            srgb_to_linear(c[2]),
        )
    };
    let kd = Vec3::new(0.9, 0.6, 0.8);
    let ks = Vec3::new(0.7, 1.0, 0.5);
    let ke = Vec3::new(0.6, 0.3, 0.5);
    let mut report = Vec::new();
    for textured in [true, false] {
        let mut app = app();
        let world = app.world_mut();
        let quad_h = world.resource_mut::<Assets<MeshData>>().add(quad());
        let material = {
            let mut t = world.resource_mut::<Assets<TextureData>>();
            let mut add = |c, cs| textured.then(|| t.add(TextureData::solid(c, cs)));
            Material {
                diffuse: add(d, ColorSpace::Srgb),
                specular: add(s, ColorSpace::Linear),
                glow: add(g, ColorSpace::Srgb),
                normal: None,
                normal_strength: 1.0,
                c_d: 0.5,
                c_s: 0.4,
                c_a: 0.1,
                c_g: 0.5,
                shininess: 20.0,
                diffuse_color: kd,
                specular_color: ks,
                glow_color: ke,
            }
        };
        let (map_d, map_s, map_g) = if textured {
            (
                lin(d),
                Vec3::new(f32::from(s[0]), f32::from(s[1]), f32::from(s[2])) / 255.0,
                lin(g),
            )
        } else {
            (Vec3::ONE, Vec3::ONE, Vec3::ONE)
        };
        let light = Vec3::new(0.0, 0.5, -1.0).normalize();
        let light_color = Vec3::new(1.0, 0.9, 0.8);
        let ambient = Vec3::new(0.3, 0.3, 0.4);
        world.insert_resource(DirectionalLight {
            direction: light,
            color: light_color,
        });
        world.insert_resource(engine::render::AmbientLight { color: ambient });
        world.spawn((
            Mesh::new(quad_h),
            material,
            Transform::from_xyz(0.0, 0.0, 2.0),
        ));
        let cam = camera_at(&mut app, Vec3::ZERO, Vec3::Z);

        let (px, py) = (W / 2, H / 2);
        app.insert_resource(DebugView::Lit);
        let _ = capture(&mut r, &mut app);
        let view = *app
            .world()
            .get::<engine::camera::CameraView>(cam)
            .context("camera view")?;
        // The world point under the pixel centre, on the quad's plane z = 2.
        let ndc = Vec4::new(
            (px as f32 + 0.5) / W as f32 * 2.0 - 1.0,
            1.0 - (py as f32 + 0.5) / H as f32 * 2.0,
            0.5,
            1.0,
        );
        let far = view.clip_from_world.inverse() * ndc;
        let dir = (far.truncate() / far.w - view.eye).normalize();
        let p = view.eye + dir * ((2.0 - view.eye.z) / dir.z);

        let mat_d = kd * map_d;
        let mat_s = ks * map_s;
        let mat_g = ke * map_g;
        let n = -Vec3::Z;
        let l = light;
        let refl = -l - 2.0 * n.dot(-l) * n;
        let v = (view.eye - p).normalize();
        let diffuse = material.c_d * mat_d * n.dot(l).clamp(0.0, 1.0) * light_color;
        let specular = material.c_s
            * mat_s
            * refl.dot(v).clamp(0.0, 1.0).powf(material.shininess)
            * light_color;
        let ambient_term = material.c_a * mat_d * ambient;
        let glow = material.c_g * mat_g;
        assert!(
            specular.x > 0.02,
            "the setup must show a specular highlight, got {specular}"
        );
        let lit = diffuse + specular + ambient_term + glow;
        assert!(
            lit.max_element() < 1.0,
            "the setup must not saturate, got {lit}"
        );

        for (view_kind, expected) in [
            (DebugView::Lit, lit),
            (DebugView::Diffuse, diffuse),
            (DebugView::Specular, specular),
            (DebugView::Ambient, ambient_term),
            (DebugView::Glow, glow),
            (DebugView::Normals, n * 0.5 + 0.5),
        ] {
            app.insert_resource(view_kind);
            let img = capture(&mut r, &mut app);
            let got = img.get_pixel(px, py);
            for c in 0..3 {
                let want = linear_to_srgb(expected[c]);
                let diff = (f32::from(got[c]) - want).abs();
                if diff > 2.0 {
                    report.push(format!(
                        "{} {view_kind}: channel {c} is {} but the formula gives {want:.2}",
                        if textured { "textured" } else { "untextured" },
                        got[c]
                    ));
                }
            }
        }
    }
    if !report.is_empty() {
        bail!("{}", report.join("\n"));
    }
    Ok(())
}

/// Where a world point lands in a `W × H` capture seen by `view`.
fn pixel_of(view: &engine::camera::CameraView, p: Vec3) -> (u32, u32) {
    let clip = view.clip_from_world * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x + 1.0) * 0.5 * W as f32) as u32;
    let y = ((1.0 - ndc.y) * 0.5 * H as f32) as u32;
    (x.min(W - 1), y.min(H - 1))
}

/// A multi-material OBJ with `Kd`-only materials and one `Ke` without `map_Ke`, imported with
/// `engine::assets` and drawn with `Material::from_imported`: each submesh shows its colour and
/// the `Ke` one glows. Golden image `tests/golden/four_colors.png`.
#[test]
fn kd_only_materials_show_their_colours_and_ke_glows() -> Result<()> {
    use engine::assets::{ImportOptions, import_obj};
    let Some(ctx) = gpu("kd_only_materials") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/colors/four_colors.obj");
    let model = import_obj(&obj, &ImportOptions::default())?;
    assert_eq!(model.mesh.submeshes.len(), 4, "one submesh per material");
    let mut app = app();
    let world = app.world_mut();
    let mesh = world
        .resource_mut::<Assets<MeshData>>()
        .add(model.mesh.clone());
    let mut names = Vec::new();
    for (i, sub) in model.mesh.submeshes.iter().enumerate() {
        let imported = model
            .materials
            .get(sub.material)
            .context("submesh material")?;
        names.push(imported.name.clone());
        world.spawn((
            Mesh::with_submesh(mesh, i as u32),
            Material::from_imported(imported, None, None, None),
            Transform::IDENTITY,
        ));
    }
    world.insert_resource(DirectionalLight {
        direction: Vec3::new(0.3, 0.8, -1.0),
        color: Vec3::ONE,
    });
    world.insert_resource(engine::render::AmbientLight {
        color: Vec3::splat(0.3),
    });
    let cam = camera_at(&mut app, Vec3::new(0.0, 2.5, -7.0), Vec3::ZERO);
    let img = capture(&mut r, &mut app);
    if std::env::var("RENDER_TEST_DUMP").is_ok() {
        img.save("/tmp/four_colors.png")?;
    }
    assert_eq!(
        app.world().resource::<FrameStats>().draw_calls,
        4,
        "one draw per submesh"
    );
    let view = *app
        .world()
        .get::<engine::camera::CameraView>(cam)
        .context("camera view")?;
    // The OBJ's cubes sit at x = -3.3, -1.1, 1.1, 3.3 (the importer keeps x); sample the front
    // face of each, facing the camera at z = -0.5 in engine space.
    let centres = [-3.3f32, -1.1, 1.1, 3.3].map(|x| pixel_of(&view, Vec3::new(x, 0.0, -0.5)));
    let px = |i: usize, img: &RgbaImage| {
        let (x, y) = centres[i];
        let p = img.get_pixel(x, y);
        [p[0], p[1], p[2]]
    };
    let by_name = |n: &str| names.iter().position(|m| m == n);
    let red = by_name("red").context("red")?;
    let green = by_name("green").context("green")?;
    let blue = by_name("blue").context("blue")?;
    let lamp = by_name("lamp").context("lamp")?;
    // Submeshes are in order of first use in the OBJ: red, green, blue, lamp, left to right.
    assert_eq!([red, green, blue, lamp], [0, 1, 2, 3], "{names:?}");
    let [r0, g0, b0] = px(red, &img);
    assert!(
        r0 > 100 && r0 > 3 * g0 && r0 > 3 * b0,
        "red cube: {:?}",
        px(red, &img)
    );
    let [r1, g1, b1] = px(green, &img);
    assert!(
        g1 > 100 && g1 > 3 * r1 && g1 > 3 * b1,
        "green cube: {:?}",
        px(green, &img)
    );
    let [r2, g2, b2] = px(blue, &img);
    assert!(
        b2 > 100 && b2 > 2 * r2 && b2 > g2,
        "blue cube: {:?}",
        px(blue, &img)
    );
    let [r3, g3, b3] = px(lamp, &img);
    assert!(
        r3 > 150 && g3 > 80 && r3 > g3 && g3 > b3,
        "glowing lamp: {:?}",
        px(lamp, &img)
    );
    app.insert_resource(DebugView::Glow);
    let glow = capture(&mut r, &mut app);
    for i in [red, green, blue] {
        assert_eq!(px(i, &glow), [0, 0, 0], "no Ke, no glow: cube {}", names[i]);
    }
    assert!(
        px(lamp, &glow)[0] > 150,
        "Ke alone glows: {:?}",
        px(lamp, &glow)
    );
    check_golden("four_colors", &img)
}

#[test]
fn broken_shader_edit_keeps_the_last_good_pipeline_and_reports_line_and_column() -> Result<()> {
    let Some(ctx) = gpu("hot_reload") else {
        return Ok(());
    };
    let dir = tempfile::tempdir()?;
    let good = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders/phong.wgsl"),
    )?;
    std::fs::write(dir.path().join("phong.wgsl"), &good)?;
    let mut r = Renderer::new(
        &ctx,
        RendererConfig {
            shader_dir: Some(dir.path().to_path_buf()),
            no_hot_reload: true,
            ..Default::default()
        },
    )?;
    let mut app = cube_scene();
    let before = capture(&mut r, &mut app);

    let broken = good.replace("let r = reflect(-l, n);", "let r = reflect(-l, n) +;");
    std::fs::write(dir.path().join("phong.wgsl"), &broken)?;
    assert!(!r.reload_shaders(), "a broken shader must not be taken");
    let errors = r.shader_errors().to_vec();
    let expected_line = broken
        .lines()
        .position(|l| l.contains("reflect(-l, n) +;"))
        .context("edited line")? as u32
        + 1;
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].file.ends_with("phong.wgsl"), "{}", errors[0]);
    assert!(
        (errors[0].line == expected_line || errors[0].line == expected_line + 1)
            && errors[0].column > 0,
        "error at line {expected_line}, got {}",
        errors[0]
    );
    let during = capture(&mut r, &mut app);
    assert_eq!(before, during, "the last good pipeline keeps drawing");
    let status = app
        .world()
        .resource::<engine::render::ShaderStatus>()
        .clone();
    assert_eq!(status.errors, errors, "the game sees the error");

    let red = good.replace(
        "return vec4<f32>(color, 1.0);",
        "return vec4<f32>(1.0, 0.0, 0.0, 1.0);",
    );
    std::fs::write(dir.path().join("phong.wgsl"), red)?;
    assert!(
        r.reload_shaders(),
        "a fixed shader is taken: {:?}",
        r.shader_errors()
    );
    let after = capture(&mut r, &mut app);
    assert_eq!(
        after.get_pixel(W / 2, H / 2)[0],
        255,
        "the new shader draws"
    );
    assert!(
        app.world()
            .resource::<engine::render::ShaderStatus>()
            .errors
            .is_empty()
    );
    Ok(())
}

#[test]
fn zero_and_oversized_targets_are_errors_not_panics() {
    let Some(ctx) = gpu("bad_target_size") else {
        return;
    };
    let mut r = renderer(&ctx);
    let mut app = cube_scene();
    app.update();
    for (w, h) in [(0, 10), (10, 0), (100_000, 10)] {
        assert!(
            engine::render::capture_world(&mut r, app.world_mut(), w, h).is_err(),
            "{w}x{h} must be refused"
        );
    }
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
}

/// Spawns every submesh of an OBJ as children of `parent` (one entity per material slot).
fn spawn_model(
    app: &mut App,
    obj: &Path,
    parent: bevy_ecs::entity::Entity,
    local: Transform,
) -> Result<()> {
    use engine::assets::{ImportOptions, TextureRole, import_obj};
    let model = import_obj(obj, &ImportOptions::default())?;
    let world = app.world_mut();
    let mesh = world
        .resource_mut::<Assets<MeshData>>()
        .add(model.mesh.clone());
    let root = world.spawn((local, ChildOf(parent))).id();
    for (i, sub) in model.mesh.submeshes.iter().enumerate() {
        let source = model
            .materials
            .get(sub.material)
            .cloned()
            .unwrap_or_default();
        let mut textures = world.resource_mut::<Assets<TextureData>>();
        let mut load =
            |p: &Option<PathBuf>, role| p.as_ref().map(|p| textures.load_texture(p, role, 4096).0);
        let material = Material {
            shininess: source.shininess,
            ..Material::from_textures(
                load(&source.diffuse_texture, TextureRole::Diffuse),
                load(&source.specular_texture, TextureRole::Specular),
                load(&source.glow_texture, TextureRole::Glow),
            )
        };
        world.spawn((
            Mesh::with_submesh(mesh, i as u32),
            material,
            Transform::IDENTITY,
            CockpitLayer,
            ChildOf(root),
        ));
    }
    Ok(())
}

/// The real cockpit from the pilot's seat, placed as the seed says (child of the camera,
/// scale 0.05, 180° about Y, at (0, -0.8, 2.1)). `WRITE_COCKPIT_RENDER=1` saves it as
/// `docs/images/cockpit-render.png`.
#[test]
fn real_cockpit_renders_from_the_pilot_seat() -> Result<()> {
    let Some(ctx) = gpu("real_cockpit") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut app = app();
    let cam = camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    spawn_model(
        &mut app,
        &root.join("assets/cockpit/cockpit.obj"),
        cam,
        Transform::from_xyz(0.0, -0.8, 2.1)
            .with_rotation(Quat::from_rotation_y(std::f32::consts::PI))
            .with_scale(Vec3::splat(0.05)),
    )?;
    let (w, h) = if std::env::var("WRITE_COCKPIT_RENDER").is_ok() {
        (1280, 720)
    } else {
        (W, H)
    };
    let img = capture_app_frame(&mut r, &mut app, w, h)?;
    if std::env::var("WRITE_COCKPIT_RENDER").is_ok() {
        img.save(root.join("docs/images/cockpit-render.png"))?;
    }
    let clear = img.get_pixel(0, 0);
    let covered = img.pixels().filter(|p| *p != clear).count();
    let stats = *app.world().resource::<FrameStats>();
    assert!(stats.draw_calls >= 1 && stats.triangles > 100, "{stats:?}");
    assert!(
        covered > (w * h / 4) as usize,
        "the cockpit must fill much of the view, covers {covered} pixels"
    );
    Ok(())
}

// ---------------------------------------------------------------- normal maps

/// Encodes a tangent-space normal as the engine's normal-map texel (`n × 127 + 128`).
fn encode_normal(n: Vec3) -> [u8; 4] {
    let n = n.normalize();
    let e = |c: f32| (c * 127.0 + 128.0).round().clamp(0.0, 255.0) as u8;
    [e(n.x), e(n.y), e(n.z), 255]
}

/// Cells of [`bumps_normal_map`] per side.
const BUMP_CELLS: u32 = 4;

/// Where `(u, v)` (v growing down the image) lies in its bump cell: x along +u, y towards the
/// top of the image, both -1..1.
fn bump_cell_position(u: f32, v: f32) -> (f32, f32) {
    let local = |t: f32| (t * BUMP_CELLS as f32).fract() * 2.0 - 1.0;
    (local(u), -local(v))
}

/// 4×4 round bumps (height `0.8·(1 − r²)` in each cell), as an analytic 64×64 normal map.
fn bumps_normal_map() -> TextureData {
    let size = 64u32;
    let mut data = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let (u, v) = (
                (x as f32 + 0.5) / size as f32,
                (y as f32 + 0.5) / size as f32,
            );
            let (cx, cy) = bump_cell_position(u, v);
            let inside = cx * cx + cy * cy < 1.0;
            // n = normalize(-∂h/∂x, -∂h/∂y, 1) with ∂h/∂x = -1.6·x.
            let n = if inside {
                Vec3::new(1.6 * cx, 1.6 * cy, 1.0)
            } else {
                Vec3::Z
            };
            data.extend(encode_normal(n));
        }
    }
    TextureData::from_rgba8(size, size, data, ColorSpace::Linear).expect("64x64")
}

/// A matte white quad facing the camera, lit from +u (+X) and the front, with `normal` as its
/// normal map (and optionally explicit vertex normals instead of the quad's own).
fn normal_quad_scene_with(normal: Option<TextureData>, vertex_normal: Option<Vec3>) -> App {
    let mut app = app();
    let world = app.world_mut();
    let mut mesh = quad();
    if let Some(n) = vertex_normal {
        for v in &mut mesh.vertices {
            v.normal = n.normalize().to_array();
        }
    }
    let mesh = world.resource_mut::<Assets<MeshData>>().add(mesh);
    let normal = normal.map(|t| world.resource_mut::<Assets<TextureData>>().add(t));
    world.spawn((
        Mesh::new(mesh),
        Material {
            normal,
            c_d: 0.8,
            c_a: 0.1,
            ..Material::default()
        },
        Transform::IDENTITY,
    ));
    world.insert_resource(DirectionalLight {
        direction: Vec3::new(1.0, 0.35, -0.8),
        color: Vec3::ONE,
    });
    camera_at(&mut app, Vec3::new(0.0, 0.0, -2.6), Vec3::ZERO);
    app
}

fn bump_quad_scene(normal: Option<TextureData>) -> App {
    normal_quad_scene_with(normal, None)
}

#[test]
fn normal_mapped_bumps_are_lit_on_the_side_facing_the_light() -> Result<()> {
    let Some(ctx) = gpu("normal_mapped_bumps_are_lit_on_the_side_facing_the_light") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let mut bumpy = bump_quad_scene(Some(bumps_normal_map()));
    let lit = capture(&mut r, &mut bumpy);
    bumpy.insert_resource(DebugView::Texcoords);
    let uv = capture(&mut r, &mut bumpy);
    let mut flat = bump_quad_scene(None);
    let flat_img = capture(&mut renderer(&ctx), &mut flat);
    // Mean red of the bumps' +u-facing and -u-facing sides, and of the flat quad there.
    let (mut toward, mut away, mut flat_sum, mut n_toward, mut n_away) = (0.0, 0.0, 0.0, 0, 0);
    for (x, y, p) in uv.enumerate_pixels() {
        if p[2] != 0 || (p[0] == 0 && p[1] == 0) {
            continue; // not the quad (the clear colour or an edge)
        }
        let (cx, cy) = bump_cell_position(srgb_to_linear(p[0]), srgb_to_linear(p[1]));
        if cy.abs() > 0.3 {
            continue;
        }
        let red = f32::from(lit.get_pixel(x, y)[0]);
        if (0.3..0.7).contains(&cx) {
            toward += red;
            n_toward += 1;
            flat_sum += f32::from(flat_img.get_pixel(x, y)[0]);
        } else if (-0.7..-0.3).contains(&cx) {
            away += red;
            n_away += 1;
        }
    }
    assert!(
        n_toward > 100 && n_away > 100,
        "{n_toward} / {n_away} samples"
    );
    let (toward, away, flat_mean) = (
        toward / n_toward as f32,
        away / n_away as f32,
        flat_sum / n_toward as f32,
    );
    assert!(
        toward > flat_mean + 10.0 && flat_mean > away + 10.0,
        "light from +u: +u sides {toward:.1} > flat {flat_mean:.1} > -u sides {away:.1}"
    );
    check_golden("normal_mapped", &lit)
}

#[test]
fn a_normal_map_slope_lights_like_geometry_with_that_slope() -> Result<()> {
    let Some(ctx) = gpu("a_normal_map_slope_lights_like_geometry_with_that_slope") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    // Rising towards +u and towards the top of the image: leaning to -u and down.
    let slope = Vec3::new(-0.5, -0.3, 1.0);
    let map = TextureData::solid(encode_normal(slope), ColorSpace::Linear);
    let mut mapped = bump_quad_scene(Some(map));
    let mapped_img = capture(&mut r, &mut mapped);
    // The quad's frame: T = +X (u), B = +Y (top of the image), N = -Z.
    let world_normal = Vec3::X * slope.x + Vec3::Y * slope.y - Vec3::Z * slope.z;
    // Fresh renderers: GPU copies are keyed by handle, and every App's handles start at 0.
    let mut geometry = normal_quad_scene_with(None, Some(world_normal));
    let geometry_img = capture(&mut renderer(&ctx), &mut geometry);
    let mut flat = bump_quad_scene(None);
    let flat_img = capture(&mut renderer(&ctx), &mut flat);
    let centre = (W / 2, H / 2);
    let (a, b, f) = (
        *mapped_img.get_pixel(centre.0, centre.1),
        *geometry_img.get_pixel(centre.0, centre.1),
        *flat_img.get_pixel(centre.0, centre.1),
    );
    for c in 0..3 {
        assert!(
            a[c].abs_diff(b[c]) <= 2,
            "normal map {a:?} vs tilted geometry {b:?}"
        );
    }
    assert!(
        a[0].abs_diff(f[0]) > 10,
        "the slope changes the shading: {a:?} vs {f:?}"
    );
    Ok(())
}

#[test]
fn a_flat_normal_map_renders_like_none() -> Result<()> {
    let Some(ctx) = gpu("a_flat_normal_map_renders_like_none") else {
        return Ok(());
    };
    let mut r = renderer(&ctx);
    let flat_map = TextureData::solid(engine::assets::FLAT_NORMAL_RGBA, ColorSpace::Linear);
    let mut with = bump_quad_scene(Some(flat_map));
    let with_img = capture(&mut r, &mut with);
    let mut without = bump_quad_scene(None);
    let without_img = capture(&mut renderer(&ctx), &mut without);
    let worst = with_img
        .pixels()
        .zip(without_img.pixels())
        .flat_map(|(a, b)| (0..4).map(move |c| a[c].abs_diff(b[c])))
        .max()
        .unwrap_or(0);
    assert!(
        worst <= 1,
        "a flat normal map changes a channel by {worst}/255"
    );
    Ok(())
}
