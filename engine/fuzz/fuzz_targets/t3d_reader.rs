//! The `.t3d` reader on arbitrary bytes: it must return `Ok` or `Err`, never panic or abort,
//! and whatever it accepts must be a valid mesh that writes back to the same bytes.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = engine::assets::read_t3d_bytes(Path::new("fuzz.t3d"), data) {
        assert!(file.mesh.validate().is_ok(), "accepted an invalid mesh");
        let again = engine::assets::write_t3d_bytes(&file).expect("accepted mesh must write");
        let back = engine::assets::read_t3d_bytes(Path::new("fuzz.t3d"), &again)
            .expect("written mesh must read");
        assert_eq!(back, file, "round trip");
    }
});
