//! A wgpu validation error is logged with the label of the object at fault, and nothing panics.
//! It checks what its own thread logged.
use engine::render::GpuContext;
use engine_tests::{capture_logs, gpu, logged};

#[test]
fn validation_error_is_a_log_line_naming_the_label_not_a_panic() {
    capture_logs(log::LevelFilter::Warn);
    if gpu("validation_error_is_a_log_line_naming_the_label_not_a_panic").is_none() {
        return;
    }
    // A context of its own: the shared one's error count also sees the other tests' devices.
    let ctx = GpuContext::headless_with_backends(wgpu::Backends::VULKAN)
        .expect("a second context where the first one was made");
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
