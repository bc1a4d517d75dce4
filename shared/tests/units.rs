//! Units: the factor from a file's lengths to metres is found from the
//! size of the legs, for BVH in any of the usual mocap units and for glTF
//! written in centimetres, and the report's lengths and speeds are metres.

mod common;

use footfall::{
    analysis::{self, report::Report, AnalysisOptions, ClipKind},
    demo::{self, GaitKind},
    export::to_glb,
    import::gltf::import_slice,
    rig::detect::detect,
    units::{self, Units, BVH_UNITS},
    Attachment, Clip, Model, Property, Skeleton, Track,
};
use glam::Mat4;

const CMU: &str = "cmu_131_02_start_walk_stop.bvh";

/// A BVH file with every OFFSET and position channel multiplied by `k`
/// (angles untouched): the same take written in another unit.
fn rescaled_bvh(text: &str, k: f32) -> String {
    let scale_all = |nums: &[&str]| -> Vec<String> {
        nums.iter()
            .map(|n| (n.parse::<f32>().unwrap() * k).to_string())
            .collect()
    };
    let mut out = Vec::new();
    let mut positional: Vec<bool> = Vec::new();
    let mut in_motion = false;
    let mut frames_started = false;
    for line in text.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if !in_motion {
            match words.first().copied() {
                Some("OFFSET") => {
                    out.push(format!("OFFSET {}", scale_all(&words[1..]).join(" ")));
                    continue;
                }
                Some("CHANNELS") => {
                    positional.extend(words[2..].iter().map(|c| c.ends_with("position")));
                }
                Some("MOTION") => in_motion = true,
                _ => {}
            }
            out.push(line.to_owned());
        } else if !frames_started {
            frames_started = line.trim_start().starts_with("Frame Time");
            out.push(line.to_owned());
        } else if words.is_empty() {
            out.push(String::new());
        } else {
            assert_eq!(words.len(), positional.len(), "one value per channel");
            let values: Vec<String> = words
                .iter()
                .zip(&positional)
                .map(|(w, &p)| {
                    if p {
                        (w.parse::<f32>().unwrap() * k).to_string()
                    } else {
                        (*w).to_owned()
                    }
                })
                .collect();
            out.push(values.join(" "));
        }
    }
    out.join("\n")
}

fn bvh_report(text: &[u8], given: Option<f32>) -> (Report, Units) {
    let (model, units) = units::import_bvh(text, "take", given).unwrap();
    let rig = detect(&model).unwrap();
    let report = Report::new(&model, &rig, &[], &units).unwrap();
    (report, units)
}

#[test]
fn cmu_mocap_is_read_in_cmu_units() {
    let (report, u) = bvh_report(&common::read_data(CMU), None);
    println!("{u:?}");
    assert!((u.factor - 0.0254 / 0.45).abs() < 1e-6, "{u:?}");
    assert!(u.reason.contains("CMU"), "{}", u.reason);
    assert!(
        u.reason.contains(" m"),
        "the reason names the size: {}",
        u.reason
    );
    for l in &report.legs {
        println!(
            "{}: leg {} m, foot {} m",
            l.name, l.leg_length_m, l.foot_length_m
        );
        assert!((0.75..1.0).contains(&l.leg_length_m), "{l:?}");
        assert!((0.15..0.3).contains(&l.foot_length_m), "{l:?}");
    }
    assert_eq!(report.units, u);
}

/// The same take written in each of the usual units is read in that unit
/// and reports the same metres.
#[test]
fn the_same_take_in_any_unit_reports_the_same_metres() {
    let text = String::from_utf8(common::read_data(CMU)).unwrap();
    let (cmu, cmu_units) = bvh_report(text.as_bytes(), None);
    for (factor, name) in BVH_UNITS {
        let written = rescaled_bvh(&text, cmu_units.factor / factor);
        let (report, u) = bvh_report(written.as_bytes(), None);
        println!("{name}: {u:?}");
        assert!(
            (u.factor - factor).abs() < 1e-6 * factor.max(1e-3),
            "{name}: {u:?}"
        );
        assert!(u.reason.contains(name), "{name}: {}", u.reason);
        for (a, b) in report.legs.iter().zip(&cmu.legs) {
            for (x, y) in [
                (a.leg_length_m, b.leg_length_m),
                (a.foot_length_m, b.foot_length_m),
            ] {
                assert!((x / y - 1.0).abs() < 0.02, "{name}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn a_given_bvh_scale_overrides_detection() {
    let (report, u) = bvh_report(&common::read_data(CMU), Some(0.01));
    assert_eq!(u.factor, 0.01);
    assert!(u.reason.contains("given by --bvh-scale"), "{}", u.reason);
    let (auto, _) = bvh_report(&common::read_data(CMU), None);
    let ratio = report.legs[0].leg_length_m / auto.legs[0].leg_length_m;
    assert!((ratio - 0.01 / (0.0254 / 0.45)).abs() < 1e-3, "{ratio}");
}

/// `model` with every length multiplied by `k`: rest and animated
/// translations, mesh positions, bind and static placements.
fn scaled(model: &Model, k: f32) -> Model {
    let s = Mat4::from_scale(glam::Vec3::splat(k));
    let sandwich = |m: Mat4| s * m * s.inverse();
    let mut joints: Vec<_> = model.skeleton.joints().to_vec();
    for j in &mut joints {
        j.rest.translation *= k;
    }
    let skeleton = Skeleton::new(joints).unwrap();
    let clips = model
        .clips
        .iter()
        .map(|c| {
            let tracks = c
                .tracks()
                .iter()
                .map(|t| {
                    let f = if t.property() == Property::Translation {
                        k
                    } else {
                        1.0
                    };
                    let values = t.values().iter().map(|v| v * f).collect();
                    Track::new(
                        t.joint(),
                        t.property(),
                        t.interpolation(),
                        t.times().to_vec(),
                        values,
                    )
                    .unwrap()
                })
                .collect();
            Clip::new(c.name.clone(), tracks, &skeleton).unwrap()
        })
        .collect();
    let mut out = model.clone();
    out.skeleton = skeleton;
    out.clips = clips;
    for skin in &mut out.skins {
        for m in &mut skin.inverse_bind {
            *m = sandwich(*m);
        }
    }
    for mesh in &mut out.meshes {
        for p in &mut mesh.positions {
            *p *= k;
        }
        if let Attachment::Static(m) = &mut mesh.attachment {
            *m = sandwich(*m);
        }
    }
    out
}

fn gltf_report(model: &Model) -> Report {
    let mut model = import_slice(&to_glb(model).unwrap()).unwrap();
    let rig = detect(&model).unwrap();
    let units = units::for_gltf(&model, &rig).unwrap();
    let analyses = analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default()).unwrap();
    Report::new(&model, &rig, &analyses, &units).unwrap()
}

/// A built-in exported in metres reads as metres; exported ×100
/// (centimetres written as metres) it reads as centimetres, and either way
/// the report gives the generator's true speeds and the same legs.
#[test]
fn builtins_in_metres_and_in_centimetres_report_true_speeds() {
    for name in demo::NAMES {
        let d = demo::build(name, &Default::default()).unwrap();
        let metres = gltf_report(&d.model);
        let centimetres = gltf_report(&scaled(&d.model, 100.0));
        println!("{name}: {:?} / {:?}", metres.units, centimetres.units);
        assert_eq!(metres.units.factor, 1.0, "{name}");
        assert!(metres.units.reason.contains("metres"), "{name}");
        assert_eq!(centimetres.units.factor, 0.01, "{name}");
        assert!(
            centimetres.units.reason.contains("centimetres"),
            "{name}: {}",
            centimetres.units.reason
        );
        for (a, b) in metres.legs.iter().zip(&centimetres.legs) {
            assert!(
                (a.leg_length_m / b.leg_length_m - 1.0).abs() < 0.02,
                "{name}"
            );
            assert!(
                (a.foot_length_m / b.foot_length_m - 1.0).abs() < 0.02,
                "{name}"
            );
        }
        for g in d.gaits.iter().filter(|g| g.kind == GaitKind::Cycle) {
            for report in [&metres, &centimetres] {
                let c = report.clips.iter().find(|c| c.name == g.clip).unwrap();
                assert_eq!(c.kind, ClipKind::Cycle, "{name} {}", g.clip);
                let err = (c.native_speed_mps / g.speed_mps - 1.0).abs();
                println!(
                    "{name} {} ×{}: {} m/s (truth {}), file {} units/s",
                    g.clip,
                    report.units.factor,
                    c.native_speed_mps,
                    g.speed_mps,
                    c.native_speed_file_units
                );
                assert!(
                    err < 0.02,
                    "{name} {}: {} vs {}",
                    g.clip,
                    c.native_speed_mps,
                    g.speed_mps
                );
            }
        }
    }
}

/// Every plain glTF in the data folder states its unit and why: the fox is
/// modelled in centimetres written as metres, the others are in metres
/// (the robot's armature scaled by 0.01 is part of its model space).
#[test]
fn real_gltf_files_report_their_unit() {
    let files = [
        ("Fox.glb", 0.01),
        ("RobotExpressive.glb", 1.0),
        ("Leela.glb", 1.0),
        ("quaternius_UAL1_Standard.meshopt.glb", 1.0),
        ("UAL1/AnimationLibrary_Godot_Standard.gltf", 1.0),
        ("KnightCharacter.glb", 1.0),
        ("KayKit_Med_MovementBasic.glb", 1.0),
        ("KayKit_Med_MovementAdvanced.glb", 1.0),
    ];
    for (file, factor) in files {
        let path = common::data_path(file);
        let dir = path.parent().unwrap().to_path_buf();
        let model = footfall::import::gltf::import(&std::fs::read(&path).unwrap(), &mut |u| {
            std::fs::read(dir.join(u)).ok()
        })
        .unwrap();
        let rig = detect(&model).unwrap();
        let u = units::for_gltf(&model, &rig).unwrap();
        println!("{file}: {u:?}");
        assert_eq!(u.factor, factor, "{file}: {}", u.reason);
        assert!(
            u.reason.contains("legs") && u.reason.contains(" m"),
            "{file}: {}",
            u.reason
        );
        assert!(!u.applied, "{file}: glTF stays at file scale");
        let report = Report::new(&model, &rig, &[], &u).unwrap();
        for l in &report.legs {
            assert!((0.1..10.0).contains(&l.leg_length_m), "{file}: {l:?}");
        }
    }
}

/// The fox's walk and run in metres per second are an animal's.
#[test]
fn the_fox_walks_at_a_fox_speed() {
    let model = import_slice(&common::read_data("Fox.glb")).unwrap();
    let rig = detect(&model).unwrap();
    let u = units::for_gltf(&model, &rig).unwrap();
    let options = AnalysisOptions::default();
    let clips: Vec<_> = ["Walk", "Run"]
        .iter()
        .map(|n| analysis::analyse(&model, model.clip(n).unwrap(), &rig, &options).unwrap())
        .collect();
    let report = Report::new(&model, &rig, &clips, &u).unwrap();
    let speed = |n: &str| {
        let c = report.clips.iter().find(|c| c.name == n).unwrap();
        assert!((c.native_speed_mps / c.native_speed_file_units - 0.01).abs() < 1e-6);
        c.native_speed_mps
    };
    let (walk, run) = (speed("Walk"), speed("Run"));
    println!("fox walk {walk} m/s, run {run} m/s");
    assert!((0.8..2.0).contains(&walk), "{walk}");
    assert!((1.5..4.0).contains(&run) && run > walk, "{run}");
    for l in &report.legs {
        assert!((0.2..0.8).contains(&l.leg_length_m), "{l:?}");
        assert!((0.03..0.15).contains(&l.foot_length_m), "{l:?}");
    }
}
