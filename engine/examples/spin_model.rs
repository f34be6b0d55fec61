//! A game that is not the cockpit demo, built on the engine's public API only: it spawns a
//! model file with its submeshes and MTL materials, spins it with a system of its own, renders
//! headless and writes the last frame as a PNG.
//!
//! ```text
//! cargo run -p engine --example spin_model -- --out spin.png
//! cargo run -p engine --example spin_model -- --model assets/station/station.obj --frames 90 --out station.png
//! ```
//!
//! Paths are relative to the current folder; the default model is the repository's
//! `assets/asteroids/asteroid_a.obj`. Exit 0 with the PNG written, 1 with an `error:` line.
use anyhow::{Context as _, Result, bail};
use bevy_ecs::prelude::{Component, Entity, Query, Res};
use engine::app::{App, Update};
use engine::camera::{Camera, CameraPlugin};
use engine::input::InputPlugin;
use engine::render::{
    AmbientLight, DirectionalLight, GpuContext, RenderPlugin, Renderer, RendererConfig,
    capture_app_frame,
};
use engine::scene::{ScenePlugin, TextureLimits, spawn_model};
use engine::transform::{Transform, TransformPlugin};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Turns its entity about +Y. Written when the model is spawned; read by [`spin`].
#[derive(Component, Debug, Clone, Copy)]
pub struct Spin {
    /// Turn rate, radians per second.
    pub radians_per_second: f32,
}

/// The example's own system: turns every [`Spin`] entity by its rate times the frame time.
/// Runs in `Update`, before transform propagation.
pub fn spin(time: Res<engine::app::Time>, mut spinning: Query<(&Spin, &mut Transform)>) {
    for (spin, mut transform) in &mut spinning {
        transform.rotate_y(spin.radians_per_second * time.delta_secs());
    }
}

/// What to render.
#[derive(Debug, Clone)]
pub struct Options {
    /// The `.obj` or `.t3d` to spin.
    pub model: PathBuf,
    /// Where the PNG goes.
    pub out: PathBuf,
    /// Frames simulated at 1/60 s; the last one is rendered.
    pub frames: u32,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
}

impl Options {
    /// Parses `--out PATH [--model PATH] [--frames N] [--size WxH]`.
    pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Self> {
        let mut options = Options {
            model: PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../assets/asteroids/asteroid_a.obj"),
            out: PathBuf::new(),
            frames: 30,
            width: 320,
            height: 240,
        };
        let mut args = args.into_iter();
        while let Some(flag) = args.next() {
            let mut value = || args.next().with_context(|| format!("{flag} needs a value"));
            match flag.as_str() {
                "--out" => options.out = PathBuf::from(value()?),
                "--model" => options.model = PathBuf::from(value()?),
                "--frames" => {
                    options.frames = value()?.parse().context("--frames takes a number")?;
                }
                "--size" => {
                    let v = value()?;
                    let (w, h) = v.split_once('x').context("--size takes WxH")?;
                    options.width = w.parse().context("--size takes WxH")?;
                    options.height = h.parse().context("--size takes WxH")?;
                }
                other => bail!(
                    "unknown argument {other:?}; usage: spin_model --out PATH [--model PATH] [--frames N] [--size WxH]"
                ),
            }
        }
        if options.out.as_os_str().is_empty() {
            bail!("usage: spin_model --out PATH [--model PATH] [--frames N] [--size WxH]");
        }
        if options.frames == 0 {
            bail!("--frames must be at least 1");
        }
        Ok(options)
    }
}

/// The app: engine plugins, the model spinning in front of a camera, a sun. `limits` are the
/// device's when a GPU is there (textures are loaded to fit it).
pub fn build_app(model: &Path, limits: Option<TextureLimits>) -> Result<(App, Entity)> {
    let mut app = App::new();
    app.add_plugins((
        InputPlugin,
        TransformPlugin,
        CameraPlugin,
        RenderPlugin,
        ScenePlugin,
    ));
    app.insert_resource(engine::app::Time::fixed(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    if let Some(limits) = limits {
        app.insert_resource(limits);
    }
    app.add_systems(Update, spin);
    let world = app.world_mut();
    let root = spawn_model(world, model, Transform::IDENTITY)?;
    world.entity_mut(root).insert(Spin {
        radians_per_second: 1.5,
    });
    // Frame the model: its bounds decide how far back the camera sits.
    let radius = world
        .get::<engine::render::Mesh>(root)
        .map(|m| m.mesh)
        .or_else(|| {
            let children = world.get::<bevy_ecs::hierarchy::Children>(root)?;
            let first = *children.first()?;
            world.get::<engine::render::Mesh>(first).map(|m| m.mesh)
        })
        .and_then(|h| {
            let bounds = world
                .resource::<engine::assets::Assets<engine::assets::MeshData>>()
                .get(h)?
                .bounds;
            Some((Vec3::from(bounds.max) - Vec3::from(bounds.min)).length() * 0.5)
        })
        .unwrap_or(1.0)
        .max(0.01);
    let mut eye = Transform::from_translation(Vec3::new(0.0, radius * 0.6, -radius * 2.6));
    eye.look_to(-eye.translation, Vec3::Y);
    world.spawn((Camera::default(), eye));
    world.insert_resource(DirectionalLight {
        direction: Vec3::new(0.4, 0.8, -0.5).normalize(),
        color: Vec3::ONE,
    });
    world.insert_resource(AmbientLight {
        color: Vec3::splat(0.5),
    });
    Ok((app, root))
}

/// Simulates `options.frames` frames on `ctx`'s device and writes the last one to `options.out`.
pub fn run(options: &Options, ctx: &GpuContext) -> Result<image::RgbaImage> {
    let (mut app, _) = build_app(&options.model, Some(TextureLimits::from_context(ctx)))?;
    let mut renderer = Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            ..RendererConfig::default()
        },
    )
    .context("cannot start the renderer")?;
    for _ in 1..options.frames {
        app.update();
    }
    let image = capture_app_frame(&mut renderer, &mut app, options.width, options.height)
        .context("rendering the frame failed")?;
    let tmp = options.out.with_extension("png.tmp");
    image
        .save_with_format(&tmp, image::ImageFormat::Png)
        .and_then(|()| std::fs::rename(&tmp, &options.out).map_err(image::ImageError::IoError))
        .with_context(|| format!("{}: cannot write the image", options.out.display()))?;
    Ok(image)
}

fn main() -> std::process::ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let result = Options::parse(std::env::args().skip(1)).and_then(|options| {
        let ctx = GpuContext::headless().context("no GPU adapter")?;
        run(&options, &ctx)?;
        println!("wrote {}", options.out.display());
        Ok(())
    });
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
