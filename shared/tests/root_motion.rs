//! Cycles whose root travels through the clip (as motion capture and
//! root-motion exports do): their native velocity comes from that travel,
//! and the solver plays them in place (issue 22, line 4). Clips that
//! travel without a gait are `other`, with their travel reported.

mod common;

use footfall::{
    analysis::ClipKind,
    demo::{self, DemoOptions},
    eval::{evaluate, Bars, Mode, ScenarioName},
    import,
    params::Params,
    rig::detect::detect,
    solver::Locomotion,
};
use std::sync::Arc;

fn setup(name: &str, root_motion: bool) -> Locomotion {
    let options = DemoOptions {
        root_motion,
        ..Default::default()
    };
    let model = demo::build(name, &options).unwrap().model;
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

#[test]
fn root_motion_cycles_play_in_place_like_their_in_place_versions() {
    for name in demo::NAMES {
        let (travelling, in_place) = (setup(name, true), setup(name, false));
        for (a, b) in travelling.played.iter().zip(&in_place.played) {
            assert_eq!(a.kind, b.kind, "{name} {}", a.name);
            if a.kind != ClipKind::Cycle {
                continue;
            }
            // The travel removed is what the clip's root covered.
            assert!(
                a.root_motion.length() > 0.5 * a.cycle_distance_m,
                "{name} {}: {:?}",
                a.name,
                a.root_motion
            );
            assert!(b.root_motion.length() < 1e-3, "{name} {}", b.name);
            let speed = (a.native_speed_mps - b.native_speed_mps).abs() / b.native_speed_mps;
            let turn = a
                .cycle_direction
                .angle_between(b.cycle_direction)
                .to_degrees();
            assert!(
                speed < 0.02 && turn < 2.0,
                "{name} {}: speed {speed}, direction {turn}°",
                a.name
            );
        }
        // Played in place: the solver stands the character where the game
        // puts it, so the feet stay planted as with the in-place clips.
        for s in [ScenarioName::FlatNative, ScenarioName::StopAndGo] {
            let m = evaluate(&travelling, s, Mode::Solver, &mut || 0.0).unwrap();
            let v = m.violations(&Bars::default());
            assert!(
                v.is_empty(),
                "{name} {s} with root motion: {}",
                v.join(", ")
            );
        }
    }
}

#[test]
fn a_roll_with_root_motion_is_other_with_its_travel_reported() {
    let path = common::data_path("UAL1/AnimationLibrary_Godot_Standard.gltf");
    let dir = path.parent().unwrap().to_path_buf();
    let model = import::gltf::import(&std::fs::read(&path).unwrap(), &mut |u| {
        std::fs::read(dir.join(u)).ok()
    })
    .unwrap();
    let rig = detect(&model).unwrap();
    let roll = model
        .clip("Roll_RM")
        .expect("the library's root-motion roll");
    let a = footfall::analysis::analyse(&model, roll, &rig, &Default::default()).unwrap();
    let report = footfall::analysis::report::ClipReport::new(&a, &rig, 1.0);
    println!(
        "Roll_RM: {:?} ({:?}), travel {:?} m",
        a.kind, a.reason, report.root_motion_m
    );
    assert_eq!(a.kind, ClipKind::Other, "{:?}", a.reason);
    assert!(a.reason.is_some());
    let travel = glam::Vec3::from(report.root_motion_m).length();
    assert!(
        travel > 0.5,
        "the roll's travel is not reported: {travel} m"
    );
}

/// A root-motion cycle exported one key short of its seam (as many
/// exporters write it) still plays in place, with no pop at the seam: the
/// closed loop keeps the root travelling through its last frame.
#[test]
fn a_root_motion_cycle_one_key_short_plays_in_place_without_a_pop() {
    let options = DemoOptions {
        root_motion: true,
        fps: 60.0,
        ..Default::default()
    };
    let mut model = demo::build("biped", &options).unwrap().model;
    for clip in model.clips.iter_mut().filter(|c| c.name != "idle") {
        let tracks = clip
            .tracks()
            .iter()
            .map(|t| {
                let (n, c) = (t.times().len(), t.property().components());
                footfall::Track::new(
                    t.joint(),
                    t.property(),
                    t.interpolation(),
                    t.times()[..n - 1].to_vec(),
                    t.values()[..(n - 1) * c].to_vec(),
                )
                .unwrap()
            })
            .collect();
        *clip = footfall::Clip::new(clip.name.clone(), tracks, &model.skeleton).unwrap();
    }
    let rig = detect(&model).unwrap();
    let loco = Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap();
    let walk = loco.played.iter().find(|a| a.name == "walk").unwrap();
    assert!(
        walk.seam.is_some() && walk.root_motion.length() > 0.5,
        "{walk:?}"
    );
    let in_place = setup("biped", false);
    for s in [ScenarioName::FlatNative, ScenarioName::StopAndGo] {
        let m = evaluate(&loco, s, Mode::Solver, &mut || 0.0).unwrap();
        let base = evaluate(&in_place, s, Mode::Solver, &mut || 0.0).unwrap();
        println!(
            "{s}: pop {:.2}° (in place, exact seam: {:.2}°), skate {:.3} mm",
            m.pop_deg, base.pop_deg, m.skate_mm
        );
        let v = m.violations(&Bars::default());
        assert!(v.is_empty(), "{s}: {}", v.join(", "));
        assert!(
            m.pop_deg < base.pop_deg + 2.0,
            "{s}: a pop at the seam ({} vs {})",
            m.pop_deg,
            base.pop_deg
        );
    }
}
