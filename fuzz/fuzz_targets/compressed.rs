//! The compressed-glTF decoders behind the importer, each fed arbitrary
//! stream bytes inside a well-formed file (random bytes rarely get past
//! the JSON to reach them): the first byte picks a meshopt view (mode,
//! filter, EXT or KHR), a Draco primitive, or a texture (PNG, WebP, KTX2);
//! the next ones size it. Ok or Err, never a panic, a hang or an
//! allocation beyond the importer's budget.

#![no_main]

use footfall::{import::gltf::import_slice, Image};
use libfuzzer_sys::fuzz_target;
use serde_json::{json, Value};

fuzz_target!(|data: &[u8]| {
    let [pick, a, b, c, stream @ ..] = data else {
        return;
    };
    match pick % 3 {
        0 => meshopt(*pick, [*a, *b, *c], stream),
        1 => draco(u32::from(*a) | u32::from(*b) << 8, stream),
        _ => texture(*pick, stream),
    }
});

fn meshopt(pick: u8, size: [u8; 3], stream: &[u8]) {
    let name = ["EXT_meshopt_compression", "KHR_meshopt_compression"][(pick >> 2) as usize % 2];
    let mode = ["ATTRIBUTES", "TRIANGLES", "INDICES"][(pick >> 3) as usize % 3];
    let filter = ["NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL", "COLOR"][(pick >> 5) as usize % 5];
    let count = u64::from(size[0]) | u64::from(size[1]) << 8;
    let stride = u64::from(size[2] % 64) * 4;
    let bytes = count * stride;
    let view = json!({
        "buffer": 1, "byteLength": bytes, "byteStride": stride,
        "extensions": { name: {
            "buffer": 0, "byteLength": stream.len(), "byteStride": stride,
            "count": count, "mode": mode, "filter": filter } } });
    let file = json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": stream.len() },
                    { "byteLength": bytes, "extensions": { name: { "fallback": true } } }],
        "bufferViews": [view],
        "extensionsUsed": [name], "extensionsRequired": [name] });
    let _ = import_slice(&glb(&file, stream));
}

fn draco(points: u32, stream: &[u8]) {
    let name = "KHR_draco_mesh_compression";
    let acc = |ct: u32, ty: &str, norm: bool| {
        json!({ "componentType": ct, "type": ty, "count": points, "normalized": norm })
    };
    let file = json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": stream.len() }],
        "bufferViews": [{ "buffer": 0, "byteLength": stream.len() }],
        "accessors": [acc(5126, "VEC3", false), acc(5126, "VEC3", false), acc(5123, "VEC2", true),
                      acc(5121, "VEC4", false), acc(5126, "VEC4", false),
                      json!({ "componentType": 5125, "type": "SCALAR", "count": points * 3 })],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "JOINTS_0": 3, "WEIGHTS_0": 4 },
            "indices": 5,
            "extensions": { name: { "bufferView": 0, "attributes":
                { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "JOINTS_0": 3, "WEIGHTS_0": 4 } } } }] }],
        "extensionsUsed": [name], "extensionsRequired": [name] });
    let _ = import_slice(&glb(&file, stream));
}

fn texture(pick: u8, bytes: &[u8]) {
    let mime = ["image/png", "image/webp", "image/ktx2"][(pick >> 2) as usize % 3];
    let image = Image {
        name: None,
        mime_type: mime.into(),
        bytes: bytes.to_vec(),
    };
    let _ = footfall::image::decode(0, &image);
}

/// A GLB of `json` with `bin` as its binary chunk.
fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).expect("JSON");
    j.resize(j.len().div_ceil(4) * 4, b' ');
    let mut b = bin.to_vec();
    b.resize(b.len().div_ceil(4) * 4, 0);
    let total = 28 + j.len() + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}
