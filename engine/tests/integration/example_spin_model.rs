//! Runs the `spin_model` example (its code, included here): the model spins on the CPU, and
//! on a GPU it renders and writes a PNG that shows the model.
#![allow(clippy::unwrap_used)]
#[path = "../../examples/spin_model.rs"]
#[allow(dead_code)]
mod spin_model;

use engine::render::GpuContext;
use engine::transform::Transform;
use spin_model::{Options, build_app, run};

#[test]
fn the_model_spins_at_its_rate() {
    let options = Options::parse(["--out".to_owned(), "x.png".to_owned()]).unwrap();
    let (mut app, root) = build_app(&options.model, None).unwrap();
    for _ in 0..10 {
        app.update();
    }
    let rotation = app.world().get::<Transform>(root).unwrap().rotation;
    let (axis, angle) = rotation.to_axis_angle();
    // Ten fixed steps of 1/60 s at 1.5 rad/s.
    let want = 10.0 * 1.5 / 60.0;
    assert!(
        (angle - want).abs() < 1e-3 && axis.y > 0.99,
        "turned {angle} rad about {axis}, expected {want} about +Y"
    );
}

#[test]
fn the_example_writes_a_png_of_the_model() {
    let ctx = match GpuContext::headless() {
        Ok(ctx) => ctx,
        Err(e) => {
            if std::env::var("ENGINE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("ENGINE_REQUIRE_GPU=1 but {e}");
            }
            println!("SKIP the_example_writes_a_png_of_the_model: {e}");
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spin.png");
    let args = [
        "--out",
        out.to_str().unwrap(),
        "--frames",
        "5",
        "--size",
        "128x96",
    ];
    let options = Options::parse(args.map(str::to_owned)).unwrap();
    run(&options, &ctx).unwrap();
    let image = image::open(&out).unwrap().to_rgba8();
    assert_eq!(image.dimensions(), (128, 96));
    let background = *image.get_pixel(0, 0);
    let model = image.pixels().filter(|p| **p != background).count();
    assert!(
        model > 128 * 96 / 50,
        "the model covers part of the frame: {model} pixels differ from the background"
    );
}
