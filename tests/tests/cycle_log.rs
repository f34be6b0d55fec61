//! A `ChildOf` cycle is reported once, not once a frame. Its own test binary, because it
//! installs the process-wide logger.
use bevy_ecs::hierarchy::ChildOf;
use engine::{
    app::App,
    transform::{Transform, TransformPlugin},
};
use std::sync::Mutex;

static RECORDS: Mutex<Vec<(log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if let Ok(mut records) = RECORDS.lock() {
            records.push((record.level(), record.args().to_string()));
        }
    }
    fn flush(&self) {}
}

#[test]
fn a_cycle_logs_one_error_while_it_lasts() {
    log::set_logger(&Capture).expect("the only logger in this binary");
    log::set_max_level(log::LevelFilter::Trace);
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
    let errors: Vec<String> = RECORDS
        .lock()
        .expect("logger lock")
        .iter()
        .filter(|(level, msg)| *level == log::Level::Error && msg.contains("cycle"))
        .map(|(_, msg)| msg.clone())
        .collect();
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
