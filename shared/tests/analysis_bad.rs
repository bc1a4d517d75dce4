//! Degenerate clips and rigs get clear results or clear errors, never NaN.

use footfall::{
    analysis::{self, report::Report, AnalysisOptions, ClipAnalysis, ClipKind},
    demo::{self, Demo},
    rig::{Leg, Rig},
    Clip, Interpolation, Property, Track,
};
use glam::Vec3;

/// The rig as the generator built it, so these tests measure the
/// analysis alone (detection has its own tests).
fn truth_rig(d: &Demo) -> Rig {
    d.truth_rig().expect("truth rig")
}

/// Every number a user can see is finite.
fn assert_finite(a: &ClipAnalysis, rig: &Rig, d: &Demo) {
    let units = footfall::units::for_gltf(&d.model, rig).unwrap();
    let report = Report::new(&d.model, rig, std::slice::from_ref(a), &units).unwrap();
    let json = serde_json::to_value(report).unwrap();
    fn walk(v: &serde_json::Value, path: &str) {
        match v {
            serde_json::Value::Null => panic!("null (NaN?) at {path}"),
            serde_json::Value::Number(n) => assert!(n.as_f64().unwrap().is_finite(), "{path}"),
            serde_json::Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| walk(x, &format!("{path}[{i}]"))),
            serde_json::Value::Object(o) => {
                o.iter().for_each(|(k, x)| walk(x, &format!("{path}.{k}")))
            }
            _ => {}
        }
    }
    walk(&json, "report");
    for l in &a.legs {
        assert!(l.trajectory.iter().all(|p| p.is_finite()));
    }
}

fn analyse(d: &Demo, rig: &Rig, clip: &Clip) -> ClipAnalysis {
    analysis::analyse(&d.model, clip, rig, &AnalysisOptions::default()).expect("analysis runs")
}

/// A clip holding one pose of `clip` at time `t` (one key per track, so
/// its duration is 0).
fn single_pose(d: &Demo, clip: &str, t: f32, interpolation: Interpolation) -> Clip {
    let source = d.model.clip(clip).unwrap();
    let tracks = source
        .tracks()
        .iter()
        .map(|tr| {
            let v = tr.sample(t);
            let values = if tr.property() == Property::Rotation {
                v.to_array().to_vec()
            } else {
                v.truncate().to_array().to_vec()
            };
            Track::new(tr.joint(), tr.property(), interpolation, vec![0.0], values).unwrap()
        })
        .collect();
    Clip::new("single pose", tracks, &d.model.skeleton).unwrap()
}

#[test]
fn a_single_frame_is_a_pose_not_a_cycle() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = truth_rig(&d);
    // Mid-stride: one foot in the air.
    let a = analyse(
        &d,
        &rig,
        &single_pose(&d, "walk", 0.3, Interpolation::Linear),
    );
    assert_eq!(a.duration_s, 0.0);
    assert_ne!(a.kind, ClipKind::Cycle);
    assert_eq!(a.native_speed_mps, 0.0);
    assert_finite(&a, &rig, &d);
}

#[test]
fn a_clip_without_keys_after_zero_is_zero_length() {
    let d = demo::build("hexapod", &Default::default()).unwrap();
    let rig = truth_rig(&d);
    let clip = single_pose(&d, "idle", 0.0, Interpolation::Step);
    let a = analyse(&d, &rig, &clip);
    assert_eq!(a.kind, ClipKind::Grounded, "{:?}", a.reason);
    assert_finite(&a, &rig, &d);
}

#[test]
fn a_foot_that_never_touches_the_ground_is_reported() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let mut rig = truth_rig(&d);
    // Move that leg's markers 30 cm up (model space, at rest): the foot
    // then never comes down to the floor.
    let sk = &d.model.skeleton;
    let mut ms = footfall::ModelSpace::new(sk);
    ms.compute(sk, &sk.rest_pose());
    let up = |j: u16| {
        ms.get(j as usize)
            .inverse()
            .transform_vector3(Vec3::Y * 0.3)
    };
    let (ankle, toe) = (rig.legs[1].ankle, rig.legs[1].toe);
    rig.legs[1].heel_offset += up(ankle);
    rig.legs[1].toe_tip_offset += up(toe);
    let a = analyse(&d, &rig, d.model.clip("walk").unwrap());
    assert_eq!(a.kind, ClipKind::Other);
    let reason = a.reason.clone().unwrap();
    assert!(
        reason.contains("right") && reason.contains("never touches"),
        "{reason}"
    );
    assert_finite(&a, &rig, &d);
}

#[test]
fn one_leg_still_analyses() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let mut rig = truth_rig(&d);
    rig.legs.truncate(1);
    let a = analyse(&d, &rig, d.model.clip("walk").unwrap());
    assert_eq!(a.kind, ClipKind::Cycle, "{:?}", a.reason);
    assert!(
        (a.native_speed_mps - 1.4).abs() / 1.4 < 0.02,
        "{}",
        a.native_speed_mps
    );
    assert_finite(&a, &rig, &d);
}

#[test]
fn eight_legs_analyse() {
    // The hexapod's six legs plus its front pair again: eight legs.
    let d = demo::build("hexapod", &Default::default()).unwrap();
    let mut rig = truth_rig(&d);
    let extra: Vec<Leg> = rig.legs[..2]
        .iter()
        .cloned()
        .map(|mut l| {
            l.name = format!("{}_again", l.name);
            l
        })
        .collect();
    rig.legs.extend(extra);
    assert_eq!(rig.legs.len(), 8);
    let a = analyse(&d, &rig, d.model.clip("walk").unwrap());
    assert_eq!(a.kind, ClipKind::Cycle, "{:?}", a.reason);
    assert_eq!(a.legs.len(), 8);
    assert_finite(&a, &rig, &d);
}

#[test]
fn an_empty_rig_is_an_error() {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = Rig {
        legs: vec![],
        ground_height: 0.0,
        groups: vec![],
    };
    let e = analysis::analyse(
        &d.model,
        d.model.clip("walk").unwrap(),
        &rig,
        &AnalysisOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no legs"));
}

#[test]
fn idles_are_grounded_and_finite() {
    for name in demo::NAMES {
        let d = demo::build(name, &Default::default()).unwrap();
        let rig = truth_rig(&d);
        let a = analyse(&d, &rig, d.model.clip("idle").unwrap());
        assert_eq!(a.kind, ClipKind::Grounded, "{name}: {:?}", a.reason);
        assert_eq!(a.cycle_direction, Vec3::ZERO);
        assert_finite(&a, &rig, &d);
    }
}
