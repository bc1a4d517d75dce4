//! Any bytes into the glTF/GLB importer: it must return Ok or Err, never
//! panic, hang or allocate without bound.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = footfall::import::gltf::import_slice(data);
});
