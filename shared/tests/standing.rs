//! A model with walk and run cycles and no idle: the analysis derives a
//! standing pose from its cycles (each leg at its stance time), says so,
//! and the character set up with it meets the eval bars where standing
//! still matters (issue 22, line 5).

use footfall::{
    analysis::{self, standing, AnalysisOptions, ClipKind},
    demo,
    eval::{evaluate, Bars, Mode, ScenarioName},
    params::Params,
    rig::detect::detect,
    solver::Locomotion,
};
use std::sync::Arc;

#[test]
fn built_ins_without_an_idle_stand_on_a_pose_derived_from_their_cycles() {
    for name in demo::NAMES {
        let mut model = demo::build(name, &Default::default()).unwrap().model;
        model.clips.retain(|c| c.name != "idle");
        let clips = model.clips.len();
        let rig = detect(&model).unwrap();
        let mut derived = model.clone();
        let analyses =
            analysis::analyse_model(&mut derived, &rig, &AnalysisOptions::default()).unwrap();
        // The derived pose joins the clips, last, grounded, saying how.
        assert_eq!(derived.clips.len(), clips + 1, "{name}");
        let standing = analyses.last().unwrap();
        assert_eq!(standing.kind, ClipKind::Grounded, "{name}: {standing:?}");
        assert_eq!(
            standing.derived.as_deref(),
            Some(standing::description("walk").as_str()),
            "{name}"
        );
        // Every foot stands about where the walk plants it at its stance
        // (the legs' stances come from different moments of the cycle, so
        // the body between them moved a little), and the body stands over
        // its feet: balanced, as in an idle.
        let walk = analyses.iter().find(|a| a.name == "walk").unwrap();
        let leg_length =
            Locomotion::analyse(Arc::new(model.clone()), rig.clone(), &Params::default())
                .unwrap()
                .leg_length;
        for ((l, stand), walking) in rig.legs.iter().zip(&standing.legs).zip(&walk.legs) {
            let off = (stand.stance_position - walking.stance_position)
                .with_y(0.0)
                .length();
            println!(
                "{name} {}: {:.3} leg lengths from its walk stance",
                l.name,
                off / leg_length
            );
            assert!(
                off < 0.12 * leg_length,
                "{name} {}: foot {off} from its walk stance",
                l.name
            );
        }
        let mut pose = derived.skeleton.rest_pose();
        derived.clips.last().unwrap().sample(
            &derived.skeleton,
            0.0,
            footfall::clip::Wrap::Clamp,
            &mut pose,
        );
        let mut world = vec![glam::Affine3A::IDENTITY; derived.skeleton.len()];
        footfall::pose::model_space(&derived.skeleton, pose.locals(), &mut world);
        let n = rig.legs.len() as f32;
        let hips: glam::Vec3 = rig
            .legs
            .iter()
            .map(|l| glam::Vec3::from(world[l.hip as usize].translation))
            .sum::<glam::Vec3>()
            / n;
        let feet: glam::Vec3 = rig
            .legs
            .iter()
            .map(|l| {
                let heel = world[l.ankle as usize].transform_point3(l.heel_offset);
                let tip = world[l.toe as usize].transform_point3(l.toe_tip_offset);
                (heel + tip) / 2.0
            })
            .sum::<glam::Vec3>()
            / n;
        let lean = (hips - feet).with_y(0.0).length();
        println!(
            "{name}: hips {:.3} leg lengths off the feet's centre",
            lean / leg_length
        );
        assert!(
            lean < 0.15 * leg_length,
            "{name}: hips {lean} off the feet's centre"
        );
        let loco = Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap();
        for s in [ScenarioName::FlatNative, ScenarioName::StopAndGo] {
            let m = evaluate(&loco, s, Mode::Solver, &mut || 0.0).unwrap();
            let v = m.violations(&Bars::default());
            println!(
                "{name} {s}: skate {:.3} penetration {:.3} float {:.3} reach {:.2} %",
                m.skate_mm, m.penetration_mm, m.float_mm, m.reach_fail_pct
            );
            assert!(v.is_empty(), "{name} {s} without an idle: {}", v.join(", "));
        }
    }
}

/// With an idle, nothing is derived.
#[test]
fn a_model_with_a_grounded_clip_gets_nothing_derived() {
    let mut model = demo::build("biped", &Default::default()).unwrap().model;
    let rig = detect(&model).unwrap();
    let n = model.clips.len();
    let analyses = analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default()).unwrap();
    assert_eq!((model.clips.len(), analyses.len()), (n, n));
    assert!(analyses.iter().all(|a| a.derived.is_none()));
}
