//! `footfall inspect` and `footfall export-demo` through the real binary.

use footfall_tests::{data_path, footfall, footfall_ok, scratch_dir};
use serde_json::Value;

fn inspect_json(target: &str) -> Value {
    serde_json::from_str(&footfall_ok(&["inspect", target, "--json"])).expect("valid JSON")
}

/// The JSON shape every source shares.
fn assert_shape(v: &Value) {
    for j in v["joints"].as_array().expect("joints array") {
        assert!(j["name"].is_string());
        assert!(j["parent"].is_string() || j["parent"].is_null());
    }
    for c in v["clips"].as_array().expect("clips array") {
        assert!(c["name"].is_string());
        assert!(c["duration_s"].as_f64().is_some());
        assert!(c["channels"].as_u64().is_some());
    }
    assert!(v["skins"].is_array());
    assert!(v["meshes"].is_array());
}

#[test]
fn inspects_the_fox() {
    let v = inspect_json(data_path("Fox.glb").to_str().unwrap());
    assert_shape(&v);
    assert_eq!(v["skins"][0]["joints"], 24);
    let clips: Vec<(String, f64)> = v["clips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().to_owned(),
                c["duration_s"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(clips.len(), 3);
    assert_eq!(clips[1].0, "Walk");
    assert!((clips[1].1 - 0.71).abs() < 0.01);
    let text = footfall_ok(&["inspect", data_path("Fox.glb").to_str().unwrap()]);
    assert!(
        text.contains("b_LeftLeg01_015") && text.contains("Survey"),
        "{text}"
    );
}

#[test]
fn inspects_the_robot() {
    let v = inspect_json(data_path("RobotExpressive.glb").to_str().unwrap());
    assert_shape(&v);
    let skins = v["skins"].as_array().unwrap();
    assert_eq!(skins.len(), 4);
    assert!(skins.iter().all(|s| s["joints"] == 43));
    assert_eq!(v["clips"].as_array().unwrap().len(), 14);
}

#[test]
fn exported_builtins_inspect_like_the_builtins() {
    let dir = scratch_dir("export-demo");
    for name in footfall::demo::NAMES {
        let out = dir.join(format!("{name}.glb"));
        footfall_ok(&["export-demo", name, out.to_str().unwrap()]);
        let from_file = inspect_json(out.to_str().unwrap());
        let builtin = inspect_json(name);
        assert_shape(&from_file);
        assert_eq!(from_file["joints"], builtin["joints"], "{name}");
        assert_eq!(from_file["clips"], builtin["clips"], "{name}");
        let clips: Vec<&str> = from_file["clips"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap())
            .collect();
        for c in ["idle", "walk", "run"] {
            assert!(clips.contains(&c), "{name} lacks {c}: {clips:?}");
        }
        assert!(
            !from_file["meshes"].as_array().unwrap().is_empty(),
            "{name} has meshes"
        );
    }
}

#[test]
fn inspects_bvh_with_the_same_shape() {
    let dir = scratch_dir("inspect-bvh");
    let path = dir.join("walk.bvh");
    std::fs::write(
        &path,
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT LeftUpLeg\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -45 0\n    }\n  }\n}\nMOTION\nFrames: 3\nFrame Time: 0.0333333\n0 90 0 0 0 0 0 0 0\n0 90 1 0 10 0 5 0 0\n0 90 2 0 20 0 10 0 0\n",
    )
    .unwrap();
    let v: Value = serde_json::from_str(&footfall_ok(&[
        "inspect",
        path.to_str().unwrap(),
        "--json",
        "--bvh-scale",
        "0.01",
    ]))
    .unwrap();
    assert_shape(&v);
    let names: Vec<&str> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Hips", "LeftUpLeg", "LeftUpLeg_End"]);
    assert_eq!(v["joints"][1]["parent"], "Hips");
    assert_eq!(v["clips"][0]["name"], "walk");
    assert!((v["clips"][0]["duration_s"].as_f64().unwrap() - 0.0666666).abs() < 1e-4);
    // Scaled to metres.
    assert!((v["joints"][0]["rest_position"][1].as_f64().unwrap() - 0.9).abs() < 1e-5);
}

#[test]
fn bad_input_fails_cleanly() {
    let dir = scratch_dir("inspect-bad");
    let junk = dir.join("junk.glb");
    std::fs::write(&junk, b"glTF\x02\0\0\0garbage").unwrap();
    let out = footfall(&["inspect", junk.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("junk.glb") && err.contains("GLB"), "{err}");
    let out = footfall(&["inspect", "no-such-thing"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("biped"),
        "lists the built-ins"
    );
    let out = footfall(&[
        "export-demo",
        "octopus",
        dir.join("x.glb").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
}
