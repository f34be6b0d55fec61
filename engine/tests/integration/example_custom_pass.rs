//! Runs the `custom_pass` example (its code, included here): a pass defined outside the engine
//! goes into the frame where it is inserted and draws there; the pass list refuses an unknown
//! place and a second pass of the same label.
#![allow(clippy::unwrap_used)]
#[path = "../../examples/custom_pass.rs"]
#[allow(dead_code)]
mod custom_pass;

use custom_pass::{Vignette, render};
use engine::render::{GpuContext, RenderError, Renderer, RendererConfig, passes};

fn gpu(test: &str) -> Option<GpuContext> {
    match GpuContext::headless() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("ENGINE_REQUIRE_GPU=1 but {e}");
            }
            println!("SKIP {test}: {e}");
            None
        }
    }
}

fn luma(p: &image::Rgba<u8>) -> u32 {
    u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])
}

#[test]
fn a_pass_from_outside_the_engine_darkens_the_corners_and_not_the_centre() {
    let Some(ctx) = gpu("a_pass_from_outside_the_engine_darkens_the_corners_and_not_the_centre")
    else {
        return;
    };
    let plain = render(&ctx, 128, 96, false).unwrap();
    let vignetted = render(&ctx, 128, 96, true).unwrap();
    let (w, h) = plain.dimensions();
    for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
        let (before, after) = (luma(plain.get_pixel(x, y)), luma(vignetted.get_pixel(x, y)));
        assert!(
            after * 2 < before,
            "corner ({x}, {y}) darkened to under half: {before} -> {after}"
        );
    }
    assert_eq!(
        plain.get_pixel(w / 2, h / 2),
        vignetted.get_pixel(w / 2, h / 2),
        "the centre (the cube) is untouched"
    );
    let cube = plain
        .pixels()
        .filter(|p| i32::from(p[0]) > i32::from(p[2]) + 40)
        .count();
    assert!(
        cube > 200,
        "the orange cube is in the picture: {cube} pixels"
    );
}

#[test]
fn the_pass_list_takes_a_pass_where_it_is_told_and_refuses_mistakes() {
    let Some(ctx) = gpu("the_pass_list_takes_a_pass_where_it_is_told_and_refuses_mistakes") else {
        return;
    };
    let mut renderer = Renderer::new(&ctx, RendererConfig::default()).unwrap();
    assert_eq!(
        renderer.pass_labels(),
        ["world", "terrain", "skybox", "sprites", "cockpit", "hud"],
        "the engine's frame, in order"
    );
    let nowhere = renderer.insert_pass_after("bloom", Vignette);
    let Err(e @ RenderError::UnknownPass { .. }) = nowhere else {
        panic!("an unknown place is refused: {nowhere:?}");
    };
    assert!(
        e.to_string().contains("bloom") && e.to_string().contains("cockpit"),
        "the error names the label asked for and the passes there are: {e}"
    );
    renderer
        .insert_pass_after(passes::COCKPIT, Vignette)
        .unwrap();
    assert_eq!(
        renderer.pass_labels(),
        [
            "world", "terrain", "skybox", "sprites", "cockpit", "vignette", "hud"
        ]
    );
    assert!(renderer.pass::<Vignette>().is_some(), "found by its type");
    let twice = renderer.insert_pass_after(passes::WORLD, Vignette);
    assert!(
        matches!(twice, Err(RenderError::DuplicatePass { label: "vignette" })),
        "{twice:?}"
    );
}
