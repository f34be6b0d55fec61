//! The engine's cross-crate integration tests, in one binary (one link of wgpu instead of one
//! per file). GPU tests share one headless context ([`engine_tests::gpu`]) and skip with one
//! line where there is no adapter, unless `ENGINE_REQUIRE_GPU=1`. Tests that measure resident
//! memory are a binary of their own (`tests/memory/`).
mod batching_scene;
mod cycle_log;
mod device_loss;
mod golden;
mod gpu_validation_log;
mod hud_gpu;
mod instance_upload;
mod render_gpu;
mod render_live;
mod skybox_gpu;
mod sprites_gpu;
mod terrain_gpu;
mod transform_hierarchy;
