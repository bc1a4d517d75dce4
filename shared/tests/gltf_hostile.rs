//! Truncated, corrupted and hostile glTF/GLB: every case is an error (or,
//! for harmless corruption, a valid model), never a panic, a hang or an
//! allocation sized by the file.

mod common;

use common::edited;
use footfall::{import::gltf::import_slice, Error};
use serde_json::Value;

fn err_of(bytes: &[u8]) -> Error {
    match import_slice(bytes) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn packing_helpers_round_trip() {
    // Guards the helpers themselves: an unedited repack imports fine.
    assert!(import_slice(&edited("Fox.glb", |_, _| {})).is_ok());
}

#[test]
fn truncated_files_are_errors() {
    for file in ["Fox.glb", "RobotExpressive.glb"] {
        let bytes = common::read_data(file);
        let jlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        // Every offset through the headers and JSON, then ~1500 spread
        // over the binary chunk.
        let mut cuts: Vec<usize> = (0..(20 + jlen + 16).min(bytes.len())).collect();
        let step = (bytes.len() / 1500).max(1);
        cuts.extend((20 + jlen..bytes.len()).step_by(step));
        for cut in cuts {
            assert!(
                import_slice(&bytes[..cut]).is_err(),
                "{file} cut at {cut} of {} imported",
                bytes.len()
            );
        }
    }
}

#[test]
fn flipped_bytes_never_panic() {
    let mut state = 0x243F6A8885A308D3u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for file in ["Fox.glb", "RobotExpressive.glb"] {
        let orig = common::read_data(file);
        let jlen = u32::from_le_bytes(orig[12..16].try_into().unwrap()) as usize;
        let (mut errors, mut oks) = (0, 0);
        for case in 0..1500 {
            let mut b = orig.clone();
            let flips = 1 + (rnd() % 4) as usize;
            for _ in 0..flips {
                // Two thirds of the flips land in the headers and JSON,
                // where the structure is.
                let at = if case % 3 == 0 {
                    (rnd() as usize) % b.len()
                } else {
                    (rnd() as usize) % (20 + jlen)
                };
                b[at] ^= 1 << (rnd() % 8);
            }
            match import_slice(&b) {
                Ok(m) => {
                    oks += 1;
                    // Whatever imported must be usable: finite data.
                    assert!(m.skeleton.joints().iter().all(|j| j.rest.is_finite()));
                }
                Err(e) => {
                    errors += 1;
                    assert!(!e.to_string().is_empty());
                }
            }
        }
        assert!(
            errors > 100,
            "{file}: only {errors} of the corruptions were caught ({oks} imported)"
        );
    }
}

#[test]
fn random_bytes_are_errors() {
    let mut x = 7u32;
    for len in [0usize, 1, 3, 4, 11, 12, 19, 20, 21, 64, 1000, 100_000] {
        let mut b: Vec<u8> = (0..len)
            .map(|_| {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                (x >> 24) as u8
            })
            .collect();
        assert!(import_slice(&b).is_err());
        if b.len() >= 4 {
            b[..4].copy_from_slice(b"glTF");
            assert!(import_slice(&b).is_err());
        }
    }
    // A GLB header that declares fewer bytes than the header itself.
    let mut tiny = b"glTF\x02\0\0\0\x04\0\0\0".to_vec();
    tiny.extend_from_slice(&[0; 16]);
    assert!(matches!(err_of(&tiny), Error::GltfFormat(_)));
}

#[test]
fn huge_declared_count_is_rejected_without_allocating() {
    // An accessor with no buffer view is all zeros of any declared count.
    let b = edited("Fox.glb", |j, _| {
        // glTF allows a missing buffer view only with sparse data.
        let acc = &mut j["accessors"][0];
        acc.as_object_mut().unwrap().remove("bufferView");
        acc["count"] = Value::from(4_000_000_000u64);
        acc["sparse"] = serde_json::json!({
            "count": 1,
            "indices": {"bufferView": 0, "componentType": 5125},
            "values": {"bufferView": 0}
        });
    });
    let e = err_of(&b);
    assert!(
        matches!(&e, Error::Accessor { index: 0, reason, .. } if reason.contains("limit")),
        "{e}"
    );
    // A count larger than its buffer view can hold.
    let b = edited("Fox.glb", |j, _| {
        j["accessors"][0]["count"] = Value::from(2_000_000_000u64)
    });
    let e = err_of(&b);
    assert!(matches!(e, Error::Accessor { index: 0, .. }), "{e}");
}

#[test]
fn buffer_view_outside_buffer_names_the_accessor() {
    let b = edited("Fox.glb", |j, _| {
        j["bufferViews"][2]["byteOffset"] = Value::from(150_000);
    });
    let e = err_of(&b);
    assert!(e.to_string().contains("buffer view 2"), "{e}");
    // Declared buffer longer than the binary chunk.
    let b = edited("Fox.glb", |j, _| {
        j["buffers"][0]["byteLength"] = Value::from(10_000_000)
    });
    assert!(matches!(err_of(&b), Error::Buffer { index: 0, .. }));
}

#[test]
fn out_of_range_indices_are_errors() {
    let b = edited("Fox.glb", |j, _| {
        j["nodes"][0]["children"] = Value::from(vec![999])
    });
    assert!(matches!(err_of(&b), Error::GltfFormat(_)));
    let b = edited("Fox.glb", |j, _| {
        j["skins"][0]["joints"][3] = Value::from(12345)
    });
    assert!(matches!(err_of(&b), Error::GltfFormat(_)));
    let b = edited("Fox.glb", |j, _| {
        j["animations"][0]["channels"][0]["sampler"] = Value::from(500)
    });
    assert!(matches!(err_of(&b), Error::GltfFormat(_)));
}

#[test]
fn vertex_joint_slot_out_of_range_is_a_mesh_error() {
    // JOINTS_0 of the fox is accessor 2 (unsigned bytes or shorts); set
    // its first value past the skin's 24 joints.
    let b = edited("Fox.glb", |j, bin| {
        let acc = &j["accessors"][2];
        let view = &j["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let at = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[at] = 200;
    });
    let e = err_of(&b);
    assert!(
        matches!(&e, Error::Mesh { reason, .. } if reason.contains("joint slot 200")),
        "{e}"
    );
}

#[test]
fn cycles_and_double_parents_are_node_errors() {
    let b = edited("Fox.glb", |j, _| {
        j["nodes"][4]["children"] = Value::from(vec![3])
    });
    assert!(matches!(
        err_of(&b),
        Error::Node { .. } | Error::GltfFormat(_)
    ));
    let b = edited("Fox.glb", |j, _| {
        j["nodes"][0]["children"] = Value::from(vec![2, 3])
    });
    let e = err_of(&b);
    assert!(
        e.to_string().contains("two parents") || matches!(e, Error::GltfFormat(_)),
        "{e}"
    );
}

#[test]
fn nan_in_animation_data_names_the_accessor() {
    let b = edited("Fox.glb", |j, bin| {
        let out = j["animations"][0]["samplers"][0]["output"]
            .as_u64()
            .unwrap() as usize;
        let acc = &j["accessors"][out];
        let view = &j["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let at = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    });
    let e = err_of(&b);
    assert!(
        matches!(&e, Error::Accessor { reason, .. } if reason.contains("non-finite")),
        "{e}"
    );
}

#[test]
fn no_skin_and_no_animation_are_typed_errors() {
    let b = edited("Fox.glb", |j, _| {
        j.as_object_mut().unwrap().remove("skins");
        j["nodes"][1].as_object_mut().unwrap().remove("skin");
    });
    assert_eq!(err_of(&b), Error::NoSkin);
    let b = edited("Fox.glb", |j, _| {
        j.as_object_mut().unwrap().remove("animations");
    });
    assert_eq!(err_of(&b), Error::NoAnimation);
}
