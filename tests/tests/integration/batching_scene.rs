//! The scene of the `batching` benchmark measures what it claims: every frame extracts, batches
//! and uploads all 100,000 instances in 10 batches, with transforms that change every frame.
use anyhow::Result;
use engine::render::{InstanceData, RenderBatches};
use engine_tests::batching::{BatchingScene, INSTANCES, MATERIALS, MESHES};
use engine_tests::gpu;

#[test]
fn batching_bench_scene_uploads_every_instance_in_ten_batches_each_frame() -> Result<()> {
    every_instance_each_frame(false)
}

#[test]
fn batching_bench_scene_uploads_every_instance_through_staging_memory() -> Result<()> {
    every_instance_each_frame(true)
}

fn every_instance_each_frame(staged: bool) -> Result<()> {
    let Some(ctx) = gpu("batching_bench_scene_uploads_every_instance_in_ten_batches_each_frame")
    else {
        return Ok(());
    };
    let mut scene = if staged {
        BatchingScene::new_staged(&ctx)?
    } else {
        BatchingScene::new(&ctx)?
    };
    let bytes = INSTANCES * size_of::<InstanceData>();
    assert_eq!(
        scene.floor_bytes().len(),
        bytes,
        "the floor uploads the bytes of every instance"
    );
    let before = scene.world().resource::<RenderBatches>().instances.clone();
    scene.advance();
    let prepared = scene.frame()?;
    assert_eq!(
        prepared.instances as usize, INSTANCES,
        "prepare uploads every instance: all are in view"
    );
    assert_eq!(
        prepared.batches as usize,
        MESHES * MATERIALS,
        "one batch per (mesh, material) pair"
    );
    assert_eq!(
        prepared.instance_bytes as usize, bytes,
        "the engine uploads as many bytes as the floor"
    );
    let stats = scene.stats();
    assert_eq!(stats.instances as usize, INSTANCES, "all extracted");
    assert_eq!(stats.batches as usize, MESHES * MATERIALS, "all batched");
    assert!(
        scene.renderer().instance_capacity() >= INSTANCES as u64,
        "the instance buffer holds them all"
    );
    // From its second frame on, the renderer has the instances computed straight into its
    // mapped buffer (where the GPU reads host memory) or its buffer's staging memory: nothing
    // is packed on the CPU.
    assert_eq!(
        scene.renderer().instances_written_in_place(),
        !staged && ctx.shares_host_memory(),
        "written in place exactly where the GPU reads host memory, unless staged"
    );
    let batches = scene.world().resource::<RenderBatches>();
    assert!(
        batches.instances.is_empty(),
        "not packed into RenderBatches"
    );
    assert_eq!(batches.instance_count(), INSTANCES);
    let on_gpu = scene.renderer().read_back_instances(INSTANCES)?;
    let moved = before
        .iter()
        .zip(&on_gpu)
        .filter(|(a, b)| a.world_from_local != b.world_from_local)
        .count();
    assert_eq!(moved, INSTANCES, "every transform changes between frames");
    // The same frame packed on the CPU, as without a renderer: the same instances, in the
    // same places.
    let packed = scene.packed_again();
    assert_eq!(packed.len(), INSTANCES);
    let first_wrong = packed.iter().zip(&on_gpu).position(|(a, b)| a != b);
    assert_eq!(
        first_wrong, None,
        "the instance written straight into the GPU buffer that differs from packing"
    );
    scene.floor()?;
    Ok(())
}
