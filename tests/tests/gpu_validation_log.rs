//! A wgpu validation error is logged with the label of the object at fault, and nothing panics.
//! Its own test binary, because it installs the process-wide logger.
use engine_tests::{capture_logs, gpu, logged};

#[test]
fn validation_error_is_a_log_line_naming_the_label_not_a_panic() {
    capture_logs(log::LevelFilter::Warn);
    let Some(ctx) = gpu("validation_error_is_a_log_line_naming_the_label_not_a_panic") else {
        return;
    };
    let before = ctx.uncaptured_error_count();
    // A buffer with no usage at all is invalid on every device, whatever its features.
    let _buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("deliberately invalid buffer"),
        size: 256,
        usage: wgpu::BufferUsages::empty(),
        mapped_at_creation: false,
    });
    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
    assert_eq!(
        ctx.uncaptured_error_count(),
        before + 1,
        "the invalid buffer is one uncaptured error"
    );
    let errors = logged(log::Level::Error, "wgpu error");
    let Some(line) = errors.first() else {
        panic!("no wgpu error was logged");
    };
    assert!(
        line.contains("deliberately invalid buffer"),
        "the log line names the object's label: {line}"
    );
}
