//! The engine crate's integration tests, in one binary (one link instead of one per file): bad
//! inputs and the corpus of third-party OBJ files, the `.t3d` cache, the command-line tools,
//! the `spin_model` and `custom_pass` examples, hot reload, the one-way module graph, scenes and textures. Fixtures are in `tests/fixtures/`.
mod bad_inputs;
mod cache;
mod cli;
mod example_custom_pass;
mod example_spin_model;
mod hot_reload;
mod module_graph;
mod normal_maps_scene;
mod not_regular_files;
mod objcorpus;
mod scene_layer;
mod textures;
