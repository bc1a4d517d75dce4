//! `footfall analyze` through the real binary: the JSON contract, plots,
//! rig files, clip selection and errors.

use footfall_tests::{data_path, footfall, footfall_ok, scratch_dir};
use serde_json::Value;

fn analyze_json(args: &[&str]) -> Value {
    let mut a = vec!["analyze"];
    a.extend_from_slice(args);
    a.push("--json");
    serde_json::from_str(&footfall_ok(&a)).expect("valid JSON")
}

fn clip<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["clips"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("clip {name}"))
}

/// The fields the issue fixes, with their types.
fn assert_contract(v: &Value) {
    assert!(v["units"]["factor"].as_f64().unwrap() > 0.0, "units.factor");
    assert!(v["units"]["reason"].is_string(), "units.reason");
    for l in v["legs"].as_array().expect("legs") {
        assert!(l["leg_length_m"].as_f64().unwrap() > 0.0);
        for k in ["name", "hip", "ankle", "toe"] {
            assert!(l[k].is_string(), "leg.{k}");
        }
        assert!(l["foot_length_m"].as_f64().unwrap() > 0.0);
        assert!(l["foot_width_m"].as_f64().unwrap() > 0.0);
    }
    for c in v["clips"].as_array().expect("clips") {
        assert!(["cycle", "grounded", "other"].contains(&c["kind"].as_str().unwrap()));
        for k in [
            "duration_s",
            "cycle_distance_m",
            "native_speed_mps",
            "native_speed_file_units",
        ] {
            assert!(c[k].as_f64().is_some(), "clip.{k}");
        }
        assert_eq!(c["cycle_direction"].as_array().unwrap().len(), 3);
        if c["kind"] == "other" {
            assert!(c["reason"].is_string(), "other clips say why");
        }
        for l in c["legs"].as_array().unwrap() {
            for k in [
                "stance_time",
                "lift_time",
                "liftoff_time",
                "strike_time",
                "land_time",
                "postlift_time",
                "preland_time",
                "cycle_distance_m",
            ] {
                assert!(l[k].as_f64().is_some(), "leg.{k}");
            }
            assert_eq!(l["stance_position"].as_array().unwrap().len(), 3);
        }
    }
}

#[test]
fn builtin_biped_analyses_to_its_truth() {
    let v = analyze_json(&["biped"]);
    assert_contract(&v);
    assert_eq!(v["legs"].as_array().unwrap().len(), 2);
    assert_eq!(clip(&v, "idle")["kind"], "grounded");
    for (name, speed) in [("walk", 1.4), ("run", 3.5)] {
        let c = clip(&v, name);
        assert_eq!(c["kind"], "cycle");
        let s = c["native_speed_mps"].as_f64().unwrap();
        assert!((s - speed).abs() / speed < 0.02, "{name}: {s}");
    }
}

#[test]
fn plots_rig_files_and_clip_selection() {
    let dir = scratch_dir("analyze");
    let svg = dir.join("svg");
    let rig = dir.join("rig.json");
    let first = analyze_json(&[
        "quadruped",
        "--svg",
        svg.to_str().unwrap(),
        "--write-rig",
        rig.to_str().unwrap(),
    ]);
    for c in ["idle", "walk", "run"] {
        let text = std::fs::read_to_string(svg.join(format!("{c}.svg"))).expect("plot written");
        assert!(text.starts_with("<svg") && text.contains("polyline"), "{c}");
        if c != "idle" {
            assert!(
                text.contains("liftoff") && text.contains("strike"),
                "{c} plot labels key times"
            );
        }
    }
    // The written rig, read back, gives the same analysis.
    let again = analyze_json(&["quadruped", "--rig", rig.to_str().unwrap()]);
    assert_eq!(first, again);
    // One clip only.
    let only = analyze_json(&["quadruped", "--clip", "walk"]);
    assert_eq!(only["clips"].as_array().unwrap().len(), 1);
    // Unknown clip: an error that lists the real ones.
    let out = footfall(&["analyze", "quadruped", "--clip", "gallop"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("gallop") && err.contains("walk"), "{err}");
    // A broken rig file is an error naming the file.
    std::fs::write(
        &rig,
        "{\"legs\": [{\"name\": \"x\", \"hip\": \"nope\", \"ankle\": \"nope\"}]}",
    )
    .unwrap();
    let out = footfall(&["analyze", "quadruped", "--rig", rig.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope"));
}

#[test]
fn real_files_analyse() {
    let fox = analyze_json(&[data_path("Fox.glb").to_str().unwrap()]);
    assert_contract(&fox);
    assert_eq!(fox["legs"].as_array().unwrap().len(), 4);
    for c in ["Walk", "Run"] {
        assert_eq!(
            clip(&fox, c)["kind"],
            "cycle",
            "Fox {c}: {}",
            clip(&fox, c)["reason"]
        );
    }
    let robot = analyze_json(&[data_path("RobotExpressive.glb").to_str().unwrap()]);
    assert_contract(&robot);
    assert_eq!(robot["legs"].as_array().unwrap().len(), 2);
    for c in ["Walking", "Running"] {
        assert_eq!(
            clip(&robot, c)["kind"],
            "cycle",
            "Robot {c}: {}",
            clip(&robot, c)["reason"]
        );
    }
    let text = footfall_ok(&["analyze", data_path("Fox.glb").to_str().unwrap()]);
    assert!(text.contains("liftoff") && text.contains("Walk"), "{text}");
}

/// A take (stand, walk, run, stop in one clip, with root motion) made from
/// the built-in biped: `analyze` lists the loops found in it as cycles
/// named after the take and its time range, and `--extract` writes them,
/// with the standing stretch, as a model of their own.
#[test]
fn takes_are_cut_into_cycles_and_extracted() {
    use footfall::demo::{self, DemoOptions};
    let dir = scratch_dir("analyze-take");
    let options = DemoOptions {
        root_motion: true,
        fps: 60.0,
        ..Default::default()
    };
    let d = demo::build("biped", &options).unwrap();
    let parts = [("idle", 2.0), ("walk", 5.0), ("run", 5.0), ("idle", 2.0)];
    let take = demo::take::take(&d.model, "session", &parts).unwrap();
    let model = footfall::Model {
        clips: vec![take],
        ..d.model.clone()
    };
    let path = dir.join("take.glb");
    std::fs::write(&path, footfall::export::to_glb(&model).unwrap()).unwrap();
    let out = dir.join("extracted.glb");
    let v = analyze_json(&[path.to_str().unwrap(), "--extract", out.to_str().unwrap()]);
    assert_contract(&v);
    let cycles: Vec<&Value> = v["clips"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["kind"] == "cycle")
        .collect();
    for c in &cycles {
        assert!(
            c["name"].as_str().unwrap().starts_with("session "),
            "{}",
            c["name"]
        );
    }
    let truth = |g: &str| d.gaits.iter().find(|t| t.clip == g).unwrap().speed_mps as f64;
    for g in ["walk", "run"] {
        let near = cycles
            .iter()
            .any(|c| (c["native_speed_mps"].as_f64().unwrap() - truth(g)).abs() < 0.05 * truth(g));
        assert!(near, "no cycle at the {g}'s speed: {cycles:?}");
    }
    let extracted = footfall::import::gltf::import_slice(&std::fs::read(&out).unwrap()).unwrap();
    let names: Vec<&str> = extracted.clips.iter().map(|c| c.name.as_str()).collect();
    assert!(
        names.len() >= 3 && names.iter().all(|n| n.starts_with("session ")),
        "{names:?}"
    );
    // The extracted model analyses to the same cycles.
    let again = analyze_json(&[out.to_str().unwrap()]);
    let kinds = |v: &Value| {
        v["clips"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == "cycle")
            .count()
    };
    assert_eq!(kinds(&again), cycles.len());
    // Without takes there is nothing to extract, said in one line.
    let o = footfall(&[
        "analyze",
        "biped",
        "--extract",
        dir.join("none.glb").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to extract"));
}

/// CMU mocap is read in CMU units unless `--bvh-scale` says otherwise; a
/// glTF modelled in centimetres reports metres per second.
#[test]
fn units_are_found_and_a_given_bvh_scale_overrides() {
    let bvh = data_path("cmu_131_02_start_walk_stop.bvh");
    let bvh = bvh.to_str().unwrap();
    let auto = analyze_json(&[bvh]);
    assert_contract(&auto);
    let factor = auto["units"]["factor"].as_f64().unwrap();
    assert!((factor - 0.0254 / 0.45).abs() < 1e-6, "{}", auto["units"]);
    assert!(auto["units"]["reason"].as_str().unwrap().contains("CMU"));
    let leg = |v: &Value| v["legs"][0]["leg_length_m"].as_f64().unwrap();
    assert!((0.75..1.0).contains(&leg(&auto)), "{}", leg(&auto));

    let given = analyze_json(&[bvh, "--bvh-scale", "0.01"]);
    assert_eq!(given["units"]["factor"].as_f64().unwrap(), 0.01);
    let reason = given["units"]["reason"].as_str().unwrap();
    assert!(reason.contains("given by --bvh-scale"), "{reason}");
    let ratio = leg(&given) / leg(&auto);
    assert!((ratio - 0.01 / factor).abs() < 1e-3, "{ratio}");
    let text = footfall_ok(&["analyze", bvh]);
    assert!(text.contains("units: ") && text.contains("CMU"), "{text}");

    let fox = analyze_json(&[data_path("Fox.glb").to_str().unwrap()]);
    assert_eq!(fox["units"]["factor"].as_f64().unwrap() as f32, 0.01);
    let walk = clip(&fox, "Walk");
    let mps = walk["native_speed_mps"].as_f64().unwrap();
    let file = walk["native_speed_file_units"].as_f64().unwrap();
    assert!((0.8..2.0).contains(&mps), "{mps}");
    assert!((file * 0.01 / mps - 1.0).abs() < 1e-4, "{file} vs {mps}");
}
