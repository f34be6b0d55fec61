//! The cockpit demo: fly a first-person spaceship among asteroids, a station and a planet.
//!
//! `game [--scene FILE] [--headless] [--frames N] [--size WxH] [--screenshot PATH]
//! [--input FILE] [--debug-view NAME] [--stats]`. Exit 0 on success, 1 with an `error:` line for
//! a bad file or screenshot path, a missing display or GPU, 2 for usage errors (clap).
mod cli;
mod combat;
mod controls;
mod headless;
mod panel;
mod requests;
mod scene;
mod script;
mod stats;
mod windowed;

use anyhow::{Context as _, Result};
use clap::Parser;
use engine::{
    app::{App, Time},
    camera::CameraPlugin,
    flight::FlightPlugin,
    hud::HudPlugin,
    input::InputPlugin,
    render::{DebugView, RenderPlugin},
    transform::TransformPlugin,
};
use std::{path::Path, process::ExitCode, time::Duration};

fn main() -> ExitCode {
    // The game's own notes (screenshot saved, scene reloaded) show by default; the libraries'
    // only from warnings up.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn,game=info"))
        .init();
    let cli = cli::Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: &cli::Cli) -> Result<()> {
    if let Some(path) = &cli.screenshot {
        // Before the first frame, so a typo does not cost a whole run (or a window session).
        check_screenshot_path(path)?;
    }
    let mut app = build_app(cli.debug_view.unwrap_or_default());
    scene::load_world(app.world_mut(), &cli.scene, scene::CameraPlacement::Start)?;
    let script = cli
        .input
        .as_deref()
        .map(script::InputScript::load)
        .transpose()?;
    let stats = if cli.headless {
        app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)));
        headless::run(cli, app, script)?
    } else {
        windowed::run(cli, app, script)?
    };
    if let Some(line) = stats {
        println!("{line}");
    }
    Ok(())
}

/// The engine plugins and the game's, in frame order.
pub fn build_app(debug_view: DebugView) -> App {
    let mut app = App::new();
    app.add_plugins((
        InputPlugin,
        FlightPlugin,
        TransformPlugin,
        CameraPlugin,
        RenderPlugin,
        HudPlugin,
        scene::ScenePlugin,
        engine::terrain::TerrainPlugin,
    ));
    app.add_plugins((controls::ControlsPlugin, combat::CombatPlugin));
    app.insert_resource(debug_view);
    app
}

/// Fails, naming `path`, when a screenshot cannot be written there (missing directory, no
/// permission, a directory in the way), by creating and removing the temporary file that
/// [`save_png`] writes first.
pub fn check_screenshot_path(path: &Path) -> Result<()> {
    if path.is_dir() {
        anyhow::bail!(
            "{}: cannot write the screenshot: it is a directory",
            path.display()
        );
    }
    let tmp = path.with_extension("png.tmp");
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(&tmp)
        .with_context(|| format!("{}: cannot write the screenshot", path.display()))?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

/// Writes `image` as a PNG at `path` through a temporary file, so a failed write never leaves
/// half a file behind.
pub fn save_png(path: &Path, image: &image::RgbaImage) -> Result<()> {
    let tmp = path.with_extension("png.tmp");
    image
        .save_with_format(&tmp, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write the screenshot", path.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("{}: cannot write the screenshot", path.display()))?;
    Ok(())
}
