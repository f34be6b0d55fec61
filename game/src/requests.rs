//! The game's one-shot requests (F5 reload shaders, F6 reload the scene, F12 screenshot, F9
//! lose the GPU device),
//! handled the same way after each frame by the headless loop and by the window, so an
//! `--input` script tests exactly what a player's key press does.
use crate::{
    controls::Requests,
    scene::{self, SceneInfo},
};
use anyhow::{Context as _, Result};
use bevy_ecs::world::World;
use engine::{
    app::App,
    render::{Renderer, ShaderError, ShaderStatus},
};
use std::path::{Path, PathBuf};

/// Takes this frame's requests out of the world, leaving none pending.
pub fn take(app: &mut App) -> Requests {
    app.world_mut()
        .get_resource_mut::<Requests>()
        .map(|mut r| std::mem::take(&mut *r))
        .unwrap_or_default()
}

/// F5: reloads the shaders from disk. On error the last good pipelines keep drawing and
/// [`ShaderStatus`] shows the new errors from the next frame on.
pub fn reload_shaders(app: &mut App, renderer: &mut Renderer) {
    if renderer.reload_shaders() {
        log::info!("shaders reloaded");
    } else {
        for e in renderer.shader_errors() {
            log::error!("shader: {e}");
        }
    }
    sync_shader_status(app.world_mut(), renderer.shader_errors());
}

/// F9: destroys the renderer's GPU device, as a driver reset or a removed GPU would lose it.
/// The next frame finds it lost and the renderer replaces it
/// ([`Renderer::recover`]): a way to see that the game goes on.
pub fn lose_device(renderer: &Renderer) {
    log::warn!("F9: destroying the GPU device on purpose");
    let device = &renderer.context().device;
    device.destroy();
    // The device-lost callback runs when the device is next maintained: now, so the next
    // frame knows before it draws.
    let _ = device.poll(engine::render::wgpu::PollType::Poll);
}

/// F6: reloads the scene file in place (the camera stays). A broken file keeps the current
/// scene and its error shows in [`SceneInfo::error`].
pub fn reload_scene(app: &mut App, path: &Path) {
    match scene::load_world(app.world_mut(), path, scene::CameraPlacement::Keep) {
        Ok(_) => log::info!("{}: reloaded", path.display()),
        Err(e) => {
            let e = format!("{e:#}");
            log::error!("{e}");
            if let Some(mut info) = app.world_mut().get_resource_mut::<SceneInfo>() {
                info.error = Some(e);
            }
        }
    }
}

/// Makes [`ShaderStatus`] show the renderer's latest errors. Call after every frame and
/// every reload: the renderer reports a change of the error count, but a second, different
/// error with the same count must replace the first one on screen too.
pub fn sync_shader_status(world: &mut World, latest: &[ShaderError]) {
    if let Some(status) = refreshed_status(world.get_resource::<ShaderStatus>(), latest) {
        world.insert_resource(status);
    }
}

/// The status to show when `latest` differs from what `current` shows; `None` when it is
/// already up to date (so change detection stays quiet).
fn refreshed_status(
    current: Option<&ShaderStatus>,
    latest: &[ShaderError],
) -> Option<ShaderStatus> {
    match current {
        Some(status) if status.errors == latest => None,
        Some(status) => Some(ShaderStatus {
            errors: latest.to_vec(),
            generation: status.generation,
        }),
        None => Some(ShaderStatus {
            errors: latest.to_vec(),
            generation: 0,
        }),
    }
}

/// Where F12 shots go: the working directory, absolute so the log says exactly where.
pub fn screenshot_dir() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

/// F12: writes `image` as the first `screenshot-N.png` (N = 1, 2, ...) in `dir` that does not
/// exist yet and returns its path. Never overwrites: the file is written under a temporary
/// name and then hard-linked to its final name, which fails if that name was taken meanwhile
/// (then the next N is tried).
pub fn save_next_screenshot(dir: &Path, image: &image::RgbaImage) -> Result<PathBuf> {
    let tmp = dir.join(format!(".screenshot-{}.png.tmp", std::process::id()));
    image
        .save_with_format(&tmp, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write the screenshot", tmp.display()))?;
    let result = link_to_next_free(dir, &tmp);
    let _ = std::fs::remove_file(&tmp);
    result
}

fn link_to_next_free(dir: &Path, tmp: &Path) -> Result<PathBuf> {
    for n in 1..=u32::MAX {
        let path = dir.join(format!("screenshot-{n}.png"));
        if path.exists() {
            continue;
        }
        match std::fs::hard_link(tmp, &path) {
            Ok(()) => return Ok(path),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("{}: cannot write the screenshot", path.display()));
            }
        }
    }
    anyhow::bail!("{}: no free screenshot-N.png name left", dir.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(line: u32, message: &str) -> ShaderError {
        ShaderError {
            file: "shaders/phong.wgsl".to_owned(),
            line,
            column: 3,
            message: message.to_owned(),
        }
    }

    #[test]
    fn a_second_different_error_replaces_the_first() {
        let first = ShaderStatus {
            errors: vec![error(10, "expected `;`")],
            generation: 2,
        };
        let second = [error(42, "unknown identifier `colr`")];
        let next = refreshed_status(Some(&first), &second);
        assert_eq!(
            next,
            Some(ShaderStatus {
                errors: second.to_vec(),
                generation: 2
            }),
            "same count of errors, different error: the latest one shows"
        );
        assert_eq!(
            refreshed_status(Some(&first), &first.errors),
            None,
            "unchanged errors leave the resource alone"
        );
        let fixed = refreshed_status(Some(&first), &[]);
        assert_eq!(fixed.map(|s| s.errors.len()), Some(0), "a fix clears it");
    }

    #[test]
    fn screenshots_take_the_next_free_number_and_never_overwrite() {
        let dir = std::env::temp_dir().join(format!("game-shots-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_default();
        std::fs::write(dir.join("screenshot-1.png"), b"an earlier shot").unwrap_or_default();
        std::fs::write(dir.join("screenshot-3.png"), b"another one").unwrap_or_default();
        let image = image::RgbaImage::from_pixel(4, 2, image::Rgba([10, 20, 30, 255]));
        let names: Vec<String> = (0..3)
            .map(|_| {
                save_next_screenshot(&dir, &image)
                    .map(|p| {
                        p.file_name()
                            .unwrap_or_default()
                            .to_string_lossy()
                            .into_owned()
                    })
                    .unwrap_or_else(|e| format!("{e:#}"))
            })
            .collect();
        assert_eq!(
            names,
            ["screenshot-2.png", "screenshot-4.png", "screenshot-5.png"]
        );
        assert_eq!(
            std::fs::read(dir.join("screenshot-1.png")).unwrap_or_default(),
            b"an earlier shot",
            "earlier shots are kept"
        );
        let saved = image::open(dir.join("screenshot-4.png")).map(|i| i.to_rgba8());
        assert_eq!(saved.ok().as_ref(), Some(&image));
        let left: Vec<_> = std::fs::read_dir(&dir)
            .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name()).collect())
            .unwrap_or_default();
        assert_eq!(left.len(), 5, "no temporary file left behind: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unwritable_directory_is_an_error_naming_it() {
        let image = image::RgbaImage::new(1, 1);
        let dir = Path::new("/nonexistent/game-shots");
        let err = save_next_screenshot(dir, &image).map_err(|e| format!("{e:#}"));
        assert!(
            err.as_ref()
                .is_err_and(|e| e.contains("/nonexistent/game-shots")),
            "{err:?}"
        );
    }
}
