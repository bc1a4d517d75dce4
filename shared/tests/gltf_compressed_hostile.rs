//! Hostile compressed glTF: cut, corrupted or lying meshopt and Draco
//! streams and textures are errors (or harmless), never a panic or an
//! allocation sized by the file; unknown required extensions are refused
//! in one sentence, or cost only the meshes or textures that need them.

mod common;

use common::{edited, read_data};
use footfall::{import::gltf::import_slice, Error, Image};
use serde_json::{json, Value};

const MESHOPT: &str = "quaternius_Mech_Leela.webp_meshopt.glb";
const DRACO: &str = "KayKit_PrototypePete_FloatingCharacter.draco.glb";
const KTX2: &str = "quaternius_Mech_Leela.basisu_quantized.glb";

/// A small deterministic generator for corruption offsets and bytes.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
}

/// The meshopt extension objects of every compressed view.
fn meshopt_streams(json: &mut Value) -> Vec<&mut Value> {
    json["bufferViews"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .filter_map(|v| v.pointer_mut("/extensions/EXT_meshopt_compression"))
        .collect()
}

#[test]
fn cut_meshopt_streams_are_errors() {
    let views = {
        let (mut json, _) = common::split(&read_data(MESHOPT));
        meshopt_streams(&mut json).len()
    };
    assert!(views > 3);
    for v in 0..views {
        for keep in [0u64, 1, 16, 100] {
            let bytes = edited(MESHOPT, |j, _| {
                let s = meshopt_streams(j).swap_remove(v);
                let len = s["byteLength"].as_u64().unwrap();
                s["byteLength"] = json!(keep.min(len - 1));
            });
            match import_slice(&bytes) {
                Err(Error::BufferView { reason, .. }) => {
                    assert!(reason.contains("meshopt"), "{reason}")
                }
                other => panic!("view {v} cut to {keep} bytes: {other:?}"),
            }
        }
    }
}

#[test]
fn lying_meshopt_counts_are_errors_without_allocating_them() {
    for (count, stride) in [
        (1u64 << 28, 16u64),
        (u64::MAX / 16, 16),
        (0, 16),
        (10, 0),
        (10, 1000),
    ] {
        let bytes = edited(MESHOPT, |j, _| {
            let views = j["bufferViews"].as_array_mut().unwrap();
            let v = views
                .iter_mut()
                .find(|v| v.get("extensions").is_some())
                .unwrap();
            v["byteLength"] = json!(count.saturating_mul(stride));
            v["byteStride"] = json!(stride);
            let s = &mut v["extensions"]["EXT_meshopt_compression"];
            s["count"] = json!(count);
            s["byteStride"] = json!(stride);
        });
        assert!(
            import_slice(&bytes).is_err(),
            "count {count} stride {stride}"
        );
    }
    // Unknown mode or filter names.
    for (key, value) in [("mode", "STRIPS"), ("filter", "BLUR")] {
        let bytes = edited(MESHOPT, |j, _| {
            let mut s = meshopt_streams(j);
            s[0][key] = json!(value);
        });
        let err = import_slice(&bytes).unwrap_err().to_string();
        assert!(err.contains(value), "{key} {value}: {err}");
    }
}

/// Byte ranges of the BIN chunk that hold compressed streams.
fn stream_ranges(file: &str) -> Vec<(usize, usize)> {
    let (json, _) = common::split(&read_data(file));
    let mut out = Vec::new();
    for v in json["bufferViews"].as_array().unwrap() {
        let (src, len) = match v.pointer("/extensions/EXT_meshopt_compression") {
            Some(s) => (s, s["byteLength"].as_u64().unwrap()),
            None => (v, v["byteLength"].as_u64().unwrap()),
        };
        out.push((
            src["byteOffset"].as_u64().unwrap_or(0) as usize,
            len as usize,
        ));
    }
    out
}

#[test]
fn corrupted_streams_never_panic() {
    for file in [MESHOPT, DRACO] {
        let ranges = stream_ranges(file);
        let mut rng = Lcg(7);
        for round in 0..300 {
            let bytes = edited(file, |_, bin| {
                let (at, len) = ranges[rng.next() as usize % ranges.len()];
                for _ in 0..1 + round % 8 {
                    let i = at + rng.next() as usize % len.max(1);
                    if i < bin.len() {
                        bin[i] = rng.next() as u8;
                    }
                }
            });
            // Ok (the damage decoded to other values) or an error; no panic.
            let _ = import_slice(&bytes);
        }
    }
}

#[test]
fn cut_or_mislabelled_draco_streams_are_errors() {
    let cut = edited(DRACO, |j, _| {
        let v = j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]
            ["bufferView"]
            .as_u64()
            .unwrap() as usize;
        let len = j["bufferViews"][v]["byteLength"].as_u64().unwrap();
        j["bufferViews"][v]["byteLength"] = json!(len / 2);
    });
    match import_slice(&cut) {
        Err(Error::Mesh { reason, .. }) => assert!(reason.contains("Draco"), "{reason}"),
        other => panic!("{other:?}"),
    }
    let unknown_id = edited(DRACO, |j, _| {
        j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]
            ["POSITION"] = json!(99);
    });
    let err = import_slice(&unknown_id).unwrap_err().to_string();
    assert!(err.contains("no attribute 99"), "{err}");
    let wrong_count = edited(DRACO, |j, _| {
        let acc = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        j["accessors"][acc]["count"] = json!(7);
    });
    let err = import_slice(&wrong_count).unwrap_err().to_string();
    assert!(err.contains("declares 7"), "{err}");
}

/// Adds `ext` as a required extension used by the object at `pointer`.
fn require(file: &str, pointer: &str, ext: &str) -> Vec<u8> {
    edited(file, |j, _| {
        let target = j.pointer_mut(pointer).unwrap();
        target["extensions"] = json!({ ext: {} });
        for list in ["extensionsUsed", "extensionsRequired"] {
            let l = j[list]
                .as_array_mut()
                .map(std::mem::take)
                .unwrap_or_default();
            j[list] = Value::Array(l.into_iter().chain([json!(ext)]).collect());
        }
    })
}

#[test]
fn unknown_required_extensions_are_refused_or_cost_only_what_needs_them() {
    let on_mesh = import_slice(&require(
        "Leela.glb",
        "/meshes/0/primitives/0",
        "EXT_future_mesh",
    ))
    .unwrap();
    assert!(on_mesh.meshes.is_empty());
    assert_eq!(on_mesh.clips.len(), 18);
    assert!(on_mesh
        .warnings
        .iter()
        .any(|w| w.contains("EXT_future_mesh") && w.contains("meshes")));

    let on_texture =
        import_slice(&require("Leela.glb", "/textures/0", "EXT_future_image")).unwrap();
    assert!(on_texture.images.is_empty() && !on_texture.meshes.is_empty());
    assert!(on_texture
        .materials
        .iter()
        .all(|m| m.base_color_texture.is_none()));
    assert!(on_texture
        .warnings
        .iter()
        .any(|w| w.contains("EXT_future_image") && w.contains("untextured")));

    for pointer in ["/nodes/0", "/animations/0", "/accessors/0", "/skins/0"] {
        let err = import_slice(&require("Leela.glb", pointer, "EXT_future_core")).unwrap_err();
        assert!(
            matches!(&err, Error::UnsupportedExtension(n) if n == "EXT_future_core"),
            "{pointer}: {err}"
        );
        assert_eq!(
            err.to_string(),
            "the file requires the glTF extension EXT_future_core, which Footfall does not support"
        );
    }
    // Required and used nowhere: what it changes cannot be known.
    let nowhere = edited("Leela.glb", |j, _| {
        j["extensionsRequired"] = json!(["EXT_somewhere"])
    });
    assert!(matches!(
        import_slice(&nowhere),
        Err(Error::UnsupportedExtension(_))
    ));
    // A plain file imports with no warning.
    assert!(import_slice(&read_data("Leela.glb"))
        .unwrap()
        .warnings
        .is_empty());
}

#[test]
fn texture_transform_is_applied_to_the_uvs() {
    let plain = import_slice(&read_data("Leela.glb")).unwrap();
    let moved = import_slice(&edited("Leela.glb", |j, _| {
        j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = json!({
            "KHR_texture_transform": { "offset": [0.5, 0.25], "rotation": 0.3, "scale": [2.0, 0.5] } });
        j["extensionsRequired"] = json!(["KHR_texture_transform"]);
    }))
    .unwrap();
    let (s, c) = 0.3f32.sin_cos();
    for (a, b) in plain.meshes[0].uvs.iter().zip(&moved.meshes[0].uvs) {
        let (x, y) = (a.x * 2.0, a.y * 0.5);
        let want = glam::Vec2::new(0.5 + c * x + s * y, 0.25 - s * x + c * y);
        assert!((want - *b).length() < 1e-5, "{a} → {b}, want {want}");
    }
    let nan = edited("Leela.glb", |j, _| {
        j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
            json!({ "KHR_texture_transform": { "rotation": 1e39 } });
    });
    assert!(import_slice(&nan).is_err());
}

#[test]
fn bad_textures_are_errors() {
    let model = import_slice(&read_data(KTX2)).unwrap();
    let ktx2 = &model.images[0];
    let webp = &import_slice(&read_data(MESHOPT)).unwrap().images[0];
    let png = &import_slice(&read_data("Leela.glb")).unwrap().images[0];
    for img in [ktx2, webp, png] {
        for cut in [
            0,
            4,
            12,
            30,
            100,
            img.bytes.len() / 2,
            img.bytes.len() * 9 / 10,
        ] {
            let bad = Image {
                bytes: img.bytes[..cut].to_vec(),
                ..img.clone()
            };
            assert!(
                matches!(
                    footfall::image::decode(3, &bad),
                    Err(Error::Image { index: 3, .. })
                ),
                "{} cut at {cut}",
                img.mime_type
            );
        }
    }
    // A PNG header claiming a texture larger than any GPU takes.
    let mut huge = png.bytes.clone();
    huge[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    let err = footfall::image::decode(
        0,
        &Image {
            bytes: huge,
            ..png.clone()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("image 0"), "{err}");
}
