//! The OBJ importer on arbitrary bytes: `Ok` with a valid mesh or `Err`, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let options = engine::assets::ImportOptions::default();
    if let Ok(model) = engine::assets::import_obj_bytes(Path::new("/nonexistent/fuzz.obj"), data, &options) {
        assert!(model.mesh.validate().is_ok(), "accepted an invalid mesh");
    }
});
