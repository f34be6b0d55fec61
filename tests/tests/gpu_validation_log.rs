//! A wgpu validation error is logged with the label of the object at fault, and nothing panics.
//! Its own test binary, because it installs the process-wide logger.
use engine_tests::gpu;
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
fn validation_error_is_a_log_line_naming_the_label_not_a_panic() {
    log::set_logger(&Capture).expect("the only logger in this binary");
    log::set_max_level(log::LevelFilter::Warn);
    let Some(ctx) = gpu("validation_error_is_a_log_line_naming_the_label_not_a_panic") else {
        return;
    };
    let before = ctx.uncaptured_error_count();
    // Mappable for writing *and* usable as a vertex buffer needs a feature nobody asked for.
    let _buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("deliberately invalid buffer"),
        size: 256,
        usage: wgpu::BufferUsages::MAP_WRITE | wgpu::BufferUsages::VERTEX,
        mapped_at_creation: false,
    });
    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
    assert_eq!(
        ctx.uncaptured_error_count(),
        before + 1,
        "the invalid buffer is one uncaptured error"
    );
    let records = RECORDS.lock().expect("logger lock");
    let line = records
        .iter()
        .find(|(level, msg)| *level == log::Level::Error && msg.contains("wgpu error"));
    let Some((_, line)) = line else {
        panic!("no wgpu error was logged: {records:#?}");
    };
    assert!(
        line.contains("deliberately invalid buffer"),
        "the log line names the object's label: {line}"
    );
}
