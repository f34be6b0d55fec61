//! A `ChildOf` cycle is reported once, not once a frame. It checks what its own thread
//! logged.
use bevy_ecs::hierarchy::ChildOf;
use engine::{
    app::App,
    transform::{Transform, TransformPlugin},
};
use engine_tests::{capture_logs, logged};

#[test]
fn a_cycle_logs_one_error_while_it_lasts() {
    capture_logs(log::LevelFilter::Trace);
    let mut app = App::new();
    app.add_plugins(TransformPlugin);
    let a = app.world_mut().spawn(Transform::IDENTITY).id();
    let b = app
        .world_mut()
        .spawn((Transform::IDENTITY, ChildOf(a)))
        .id();
    app.update();
    app.world_mut().entity_mut(a).insert(ChildOf(b));
    for _ in 0..10 {
        // Keep the cycle dirty so it is looked at every frame.
        app.world_mut()
            .get_mut::<Transform>(a)
            .expect("a exists")
            .translation
            .x += 1.0;
        app.update();
    }
    let errors = logged(log::Level::Error, "cycle");
    assert_eq!(
        errors.len(),
        1,
        "one error for one cycle over ten frames: {errors:#?}"
    );
    assert!(
        errors[0].contains(&a.to_string()),
        "the error names an entity of the cycle: {}",
        errors[0]
    );
}
