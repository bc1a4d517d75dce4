//! meshopt as `gltf-transform optimize` writes it at its higher levels:
//! rotations through the quaternion filter, translations and scales through
//! the exponential filter, normals through the octahedral filter, indices
//! through the triangle codec. The data files use none of the filters, so
//! here a built-in character is exported, re-encoded that way with the
//! `meshoptimizer-rs` encoder (as `EXT_meshopt_compression` with vertex
//! codec 0 and as `KHR_meshopt_compression` with codec 1) and imported
//! against its plain export.

mod common;

use common::{pack, split};
use footfall::{clip::Wrap, demo, export, import::gltf::import_slice, Model};
use meshoptimizer_rs::codec::{self, ExpMode, IndexEncoding, VertexEncoding};
use meshoptimizer_rs::Workspace;
use serde_json::{json, Value};

/// How one accessor is re-encoded.
#[derive(Clone, Copy, PartialEq)]
enum Filter {
    Quaternion,
    Exponential,
    Octahedral,
    None,
    Triangles,
}

fn floats(json: &Value, bin: &[u8], acc: usize) -> (Vec<f32>, usize, usize) {
    let a = &json["accessors"][acc];
    assert_eq!(a["componentType"], 5126, "the exporter writes floats");
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let start =
        (view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0)) as usize;
    let n = a["count"].as_u64().unwrap() as usize;
    let k = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC3" => 3,
        "VEC4" => 4,
        t => panic!("unexpected {t}"),
    };
    let v = bin[start..start + n * k * 4]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    (v, n, k)
}

fn uints(json: &Value, bin: &[u8], acc: usize) -> Vec<u32> {
    let a = &json["accessors"][acc];
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let start =
        (view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0)) as usize;
    let n = a["count"].as_u64().unwrap() as usize;
    let width = match a["componentType"].as_u64().unwrap() {
        5121 => 1,
        5123 => 2,
        5125 => 4,
        t => panic!("index type {t}"),
    };
    bin[start..start + n * width]
        .chunks_exact(width)
        .map(|b| b.iter().rev().fold(0u32, |x, &y| (x << 8) | y as u32))
        .collect()
}

/// The filtered, meshopt-encoded stream of one accessor, with the
/// accessor's new component type, whether normalised, and element stride.
fn encode(
    json: &Value,
    bin: &[u8],
    acc: usize,
    f: Filter,
    v: VertexEncoding,
) -> (Vec<u8>, u32, bool, usize, usize) {
    let ws = &mut Workspace::default();
    if f == Filter::Triangles {
        let idx = uints(json, bin, acc);
        let stream = codec::encode_index_buffer(&idx, IndexEncoding::DEFAULT, ws).unwrap();
        return (stream, 5125, false, 4, idx.len());
    }
    let (data, n, k) = floats(json, bin, acc);
    let pad4 = |d: &[f32], k: usize| {
        d.chunks_exact(k)
            .flat_map(|c| [c[0], c[1], c[2], if k == 4 { c[3] } else { 0.0 }])
            .collect::<Vec<f32>>()
    };
    let (bytes, ct, norm, stride) = match f {
        Filter::Quaternion => (
            codec::encode_filter_quat(n, 8, 16, &data, ws).unwrap(),
            5122,
            true,
            8,
        ),
        Filter::Octahedral => (
            codec::encode_filter_oct(n, 8, 12, &pad4(&data, k), ws).unwrap(),
            5122,
            true,
            8,
        ),
        Filter::Exponential => {
            let stride = 4 * k;
            (
                codec::encode_filter_exp(n, stride, 15, &data, ExpMode::Separate, ws).unwrap(),
                5126,
                false,
                stride,
            )
        }
        _ => (
            data.iter().flat_map(|x| x.to_le_bytes()).collect(),
            5126,
            false,
            4 * k,
        ),
    };
    let stream = codec::encode_vertex_buffer(&bytes, n, stride, v, ws).unwrap();
    (stream, ct, norm, stride, n)
}

/// The built-in biped, exported and re-encoded with meshopt under `name`.
fn meshopt_biped(name: &str, vertex: VertexEncoding) -> (Vec<u8>, Vec<u8>) {
    let model = demo::build("biped", &Default::default()).unwrap().model;
    let plain = export::to_glb(&model).unwrap();
    let (mut json, mut bin) = split(&plain);
    let mut jobs: Vec<(usize, Filter)> = Vec::new();
    for anim in json["animations"].as_array().unwrap() {
        for ch in anim["channels"].as_array().unwrap() {
            let s = &anim["samplers"][ch["sampler"].as_u64().unwrap() as usize];
            let f = match ch["target"]["path"].as_str().unwrap() {
                "rotation" => Filter::Quaternion,
                _ => Filter::Exponential,
            };
            jobs.push((s["output"].as_u64().unwrap() as usize, f));
        }
    }
    for mesh in json["meshes"].as_array().unwrap() {
        for p in mesh["primitives"].as_array().unwrap() {
            jobs.push((
                p["attributes"]["NORMAL"].as_u64().unwrap() as usize,
                Filter::Octahedral,
            ));
            jobs.push((
                p["attributes"]["POSITION"].as_u64().unwrap() as usize,
                Filter::None,
            ));
            jobs.push((p["indices"].as_u64().unwrap() as usize, Filter::Triangles));
        }
    }
    jobs.sort_by_key(|j| j.0);
    jobs.dedup_by_key(|j| j.0);
    let mut fallback = 0u64;
    for (acc, f) in jobs {
        let (stream, ct, norm, stride, n) = encode(&json, &bin, acc, f, vertex);
        let at = bin.len();
        bin.extend_from_slice(&stream);
        bin.resize(bin.len().div_ceil(4) * 4, 0);
        let mode = if f == Filter::Triangles {
            "TRIANGLES"
        } else {
            "ATTRIBUTES"
        };
        let filter = match f {
            Filter::Quaternion => "QUATERNION",
            Filter::Exponential => "EXPONENTIAL",
            Filter::Octahedral => "OCTAHEDRAL",
            _ => "NONE",
        };
        let size = (n * stride) as u64;
        let mut view = json!({
            "buffer": 1, "byteOffset": fallback, "byteLength": size,
            "extensions": { name: {
                "buffer": 0, "byteOffset": at, "byteLength": stream.len(),
                "byteStride": stride, "count": n, "mode": mode, "filter": filter } }
        });
        if mode == "ATTRIBUTES" {
            view["byteStride"] = json!(stride);
        }
        fallback += size.div_ceil(4) * 4;
        let views = json["bufferViews"].as_array_mut().unwrap();
        views.push(view);
        let index = views.len() - 1;
        let a = &mut json["accessors"][acc];
        a["bufferView"] = json!(index);
        a["byteOffset"] = json!(0);
        a["componentType"] = json!(ct);
        a["normalized"] = json!(norm);
    }
    json["buffers"][0]["byteLength"] = json!(bin.len());
    json["buffers"].as_array_mut().unwrap().push(json!({
        "byteLength": fallback, "extensions": { name: { "fallback": true } } }));
    json["extensionsUsed"] = json!([name, "KHR_mesh_quantization"]);
    json["extensionsRequired"] = json!([name, "KHR_mesh_quantization"]);
    (pack(&json, &bin), plain)
}

fn worst_gaps(a: &Model, b: &Model) -> (f32, f32, f32) {
    let (mut pa, mut pb) = (a.skeleton.rest_pose(), b.skeleton.rest_pose());
    let (mut deg, mut moved) = (0.0f32, 0.0f32);
    for (ca, cb) in a.clips.iter().zip(&b.clips) {
        for f in 0..=(cb.duration() * 60.0) as usize {
            let t = f as f32 / 60.0;
            ca.sample(&a.skeleton, t, Wrap::Loop, &mut pa);
            cb.sample(&b.skeleton, t, Wrap::Loop, &mut pb);
            for (x, y) in pa.locals().iter().zip(pb.locals()) {
                deg = deg.max(common::rotation_gap_deg(x.rotation, y.rotation));
                moved = moved.max((x.translation - y.translation).length());
            }
        }
    }
    let mut normal_deg = 0.0f32;
    for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(ma.positions, mb.positions, "positions are not filtered");
        assert_eq!(ma.indices, mb.indices, "indices decode exactly");
        for (x, y) in ma.normals.iter().zip(&mb.normals) {
            normal_deg = normal_deg.max(x.angle_between(*y).to_degrees());
        }
    }
    (deg, moved, normal_deg)
}

#[test]
fn filtered_meshopt_streams_decode_to_the_plain_export() {
    let cases = [
        (
            "EXT_meshopt_compression",
            VertexEncoding::new(0, 0).unwrap(),
        ),
        ("KHR_meshopt_compression", VertexEncoding::DEFAULT),
    ];
    for (name, vertex) in cases {
        let (packed, plain) = meshopt_biped(name, vertex);
        let a = import_slice(&packed).unwrap_or_else(|e| panic!("{name}: {e}"));
        let b = import_slice(&plain).unwrap();
        assert_eq!(a.skeleton, b.skeleton, "{name}");
        assert_eq!(a.clips.len(), b.clips.len(), "{name}");
        let (deg, moved, normal_deg) = worst_gaps(&a, &b);
        eprintln!("{name}: rotation {deg:.5}°, translation {moved:.7} m, normal {normal_deg:.4}°");
        // 16-bit quaternion components, 15-bit mantissas, 12-bit octahedral.
        assert!(deg < 0.02, "{name}: rotations off by {deg}°");
        assert!(moved < 1e-4, "{name}: translations off by {moved} m");
        assert!(normal_deg < 0.1, "{name}: normals off by {normal_deg}°");
    }
}

#[test]
fn the_ext_form_refuses_codec_version_1() {
    let (packed, _) = meshopt_biped("EXT_meshopt_compression", VertexEncoding::DEFAULT);
    let err = import_slice(&packed).unwrap_err().to_string();
    assert!(err.contains("meshopt stream does not decode"), "{err}");
}
