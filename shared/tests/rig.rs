//! Leg detection and rig files, on the built-in characters (against the
//! generator's truth), on the real Fox and RobotExpressive files (numbers
//! checked against their meshes, see each test), on mesh-less motion
//! capture, and on synthetic models built to be hard (one leg, eight legs,
//! nothing that stands on the ground).

mod common;

use footfall::import::bvh::{self, BvhOptions};
use footfall::rig::detect::{detect, detect_with, DetectOptions};
use footfall::rig::RigFile;
use footfall::{
    demo, import, model_space, Attachment, Clip, Interpolation, Joint, JointIndex, Leg, Model,
    Property, Rig, Skeleton, Track, Transform,
};
use glam::{Affine3A, Quat, Vec3};
use std::f32::consts::PI;

fn rest_matrices(sk: &Skeleton) -> Vec<Affine3A> {
    let mut m = vec![Affine3A::IDENTITY; sk.len()];
    model_space(sk, sk.rest_pose().locals(), &mut m);
    m
}

fn name(model: &Model, j: JointIndex) -> &str {
    &model.skeleton.joint(j).name
}

fn leg<'a>(rig: &'a Rig, name: &str) -> &'a Leg {
    rig.legs
        .iter()
        .find(|l| l.name == name)
        .unwrap_or_else(|| panic!("no leg named {name} in {:?}", names(rig)))
}

fn names(rig: &Rig) -> Vec<&str> {
    rig.legs.iter().map(|l| l.name.as_str()).collect()
}

/// Heel and toe-tip markers in model space at the rest pose.
fn rest_markers(model: &Model, l: &Leg) -> (Vec3, Vec3) {
    let m = rest_matrices(&model.skeleton);
    (
        m[l.ankle as usize].transform_point3(l.heel_offset),
        m[l.toe as usize].transform_point3(l.toe_tip_offset),
    )
}

fn fox() -> Model {
    import::gltf::import_slice(&common::read_data("Fox.glb")).expect("Fox.glb imports")
}

fn robot() -> Model {
    import::gltf::import_slice(&common::read_data("RobotExpressive.glb"))
        .expect("RobotExpressive.glb imports")
}

// ---------------------------------------------------------------- built-ins

/// The demo generator builds every foot from boxes whose undersides end
/// exactly at its markers, at rest, and nothing else reaches as low (see
/// `demo/mesh.rs`); so detection should recover joints, markers and sizes
/// up to float rounding (observed: under 0.1 mm). 5 % of the foot's length
/// leaves room for rounding only, far below the 15 % that would still be
/// usable.
#[test]
fn builtins_match_their_truth() {
    for character in demo::NAMES {
        let d = demo::build(character, &Default::default()).expect("demo builds");
        let rig = detect(&d.model).unwrap_or_else(|e| panic!("{character}: {e}"));
        assert_eq!(
            rig.legs.len(),
            d.legs.len(),
            "{character}: {:?}",
            names(&rig)
        );
        for truth in &d.legs {
            // Detection names legs by geometry with the generator's scheme.
            let wanted = truth.name.clone();
            let l = leg(&rig, &wanted);
            let what = format!("{character} {wanted}");
            assert_eq!(name(&d.model, l.hip), truth.hip, "{what} hip");
            assert_eq!(name(&d.model, l.ankle), truth.ankle, "{what} ankle");
            assert_eq!(name(&d.model, l.toe), truth.toe, "{what} toe");
            assert_eq!(l.chain_tip, l.ankle, "{what}: no separate foot");
            assert!(!l.separate_foot());
            assert_eq!(l.chain.first(), Some(&l.hip));
            assert_eq!(l.chain.last(), Some(&l.ankle));
            let m = rest_matrices(&d.model.skeleton);
            let heel_truth = m[l.ankle as usize].transform_point3(truth.heel_offset);
            let tip_truth = m[l.toe as usize].transform_point3(truth.toe_tip_offset);
            let (heel, tip) = rest_markers(&d.model, l);
            let tol = 0.05 * truth.foot_length;
            assert!(
                heel.distance(heel_truth) < tol,
                "{what} heel {heel} vs {heel_truth}"
            );
            assert!(
                tip.distance(tip_truth) < tol,
                "{what} tip {tip} vs {tip_truth}"
            );
            assert!(
                (l.foot_length - truth.foot_length).abs() < tol,
                "{what} length {} vs {}",
                l.foot_length,
                truth.foot_length
            );
            assert!(
                (l.foot_width - truth.foot_width).abs() < 0.05 * truth.foot_width,
                "{what} width {} vs {}",
                l.foot_width,
                truth.foot_width
            );
        }
        // The generator stands every foot on y = 0; the floor found from
        // the markers is within 1 mm of it.
        assert!(
            rig.ground_height.abs() < 1e-3,
            "{character} ground {}",
            rig.ground_height
        );
    }
}

/// Legs come front to back, left before right, and "left" is the +X side.
#[test]
fn builtin_legs_are_ordered_and_sided_by_geometry() {
    let expected: [(&str, &[&str]); 3] = [
        ("biped", &["left", "right"]),
        (
            "quadruped",
            &["front_left", "front_right", "hind_left", "hind_right"],
        ),
        (
            "hexapod",
            &[
                "front_left",
                "front_right",
                "mid_left",
                "mid_right",
                "hind_left",
                "hind_right",
            ],
        ),
    ];
    for (character, order) in expected {
        let d = demo::build(character, &Default::default()).expect("demo builds");
        let rig = detect(&d.model).expect("detects");
        assert_eq!(names(&rig), order, "{character}");
        let m = rest_matrices(&d.model.skeleton);
        for l in &rig.legs {
            let x = m[l.ankle as usize].translation.x;
            assert_eq!(
                l.name.ends_with("left"),
                x > 0.0,
                "{character} {} x {x}",
                l.name
            );
        }
    }
}

#[test]
fn detection_is_deterministic() {
    let d = demo::build("quadruped", &Default::default()).expect("demo builds");
    assert_eq!(detect(&d.model).unwrap(), detect(&d.model).unwrap());
    let r = robot();
    assert_eq!(detect(&r).unwrap(), detect(&r).unwrap());
}

/// Root motion (the travel in the root's translation) does not change what
/// is found: contact and markers are measured per sample, not from the
/// clips' drift.
#[test]
fn root_motion_clips_give_the_same_legs() {
    let options = demo::DemoOptions {
        root_motion: true,
        ..Default::default()
    };
    let in_place = detect(&demo::build("biped", &Default::default()).unwrap().model).unwrap();
    let moving = detect(&demo::build("biped", &options).unwrap().model).unwrap();
    for (a, b) in in_place.legs.iter().zip(&moving.legs) {
        assert_eq!((a.hip, a.ankle, a.toe), (b.hip, b.ankle, b.toe));
        assert!((a.foot_length - b.foot_length).abs() < 1e-3);
    }
}

// --------------------------------------------------------------- real files

/// Fox: four legs, the front ones through the "arm" joints. How the numbers
/// were checked: in the rest pose (which stands flat: every paw's lowest
/// vertices are at y = -0.1 ± 0.05 cm) the vertices owned by
/// `b_LeftHand_011` have their sole from z = 17.2 to 25.2 (8.0 cm) and are
/// 3.8 cm wide; those of `b_LeftFoot02_018` span z = -34.4 … -27.8 (6.6 cm)
/// and 4.8 cm across; the right side mirrors the left. The paws are 19 %
/// (front) and 12.5 % (hind) of their legs, so both keep a heel and a toe
/// tip. The rig's floor is -0.19 cm: the median over the clips' samples of
/// the lowest marker (the mesh's own lowest points median -0.13).
#[test]
fn fox_has_four_legs_named_by_side() {
    let model = fox();
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        names(&rig),
        ["front_left", "front_right", "hind_left", "hind_right"]
    );
    let expect = [
        ("front_left", "b_LeftUpperArm_09", "b_LeftHand_011", 3),
        ("front_right", "b_RightUpperArm_06", "b_RightHand_08", 3),
        ("hind_left", "b_LeftLeg01_015", "b_LeftFoot02_018", 4),
        ("hind_right", "b_RightLeg01_019", "b_RightFoot02_022", 4),
    ];
    let m = rest_matrices(&model.skeleton);
    for (leg_name, hip, ankle, joints) in expect {
        let l = leg(&rig, leg_name);
        assert_eq!(name(&model, l.hip), hip, "{leg_name}");
        assert_eq!(name(&model, l.ankle), ankle, "{leg_name}");
        assert_eq!(l.toe, l.ankle, "{leg_name}: the fox has no toe joints");
        assert_eq!(l.chain.len(), joints, "{leg_name}");
        assert!(!l.separate_foot());
        // +X is the character's left, and the file agrees.
        let x = m[l.ankle as usize].translation.x;
        assert_eq!(leg_name.ends_with("left"), x > 0.0, "{leg_name} x {x}");
        let leg_length: f32 = l
            .chain
            .windows(2)
            .map(|w| {
                m[w[0] as usize]
                    .translation
                    .distance(m[w[1] as usize].translation)
            })
            .sum();
        let share = l.foot_length / leg_length;
        assert!((0.1..0.25).contains(&share), "{leg_name} foot/leg {share}");
        let (heel, tip) = rest_markers(&model, l);
        assert!(tip.z > heel.z, "{leg_name}: the toe tip is in front");
        assert!(
            (heel.y - tip.y).abs() < 0.05 * l.foot_length,
            "{leg_name}: flat at rest, heel {heel} tip {tip}"
        );
        assert!(
            heel.y.abs() < 0.5 && tip.y.abs() < 0.5,
            "{leg_name} on the floor"
        );
    }
    let close = |a: f32, b: f32| (a - b).abs() < 0.05 * b;
    for (l, length, width) in [
        ("front_left", 8.05, 3.79),
        ("front_right", 8.05, 3.79),
        ("hind_left", 6.64, 4.84),
        ("hind_right", 6.64, 4.84),
    ] {
        let l = leg(&rig, l);
        assert!(
            close(l.foot_length, length),
            "{} length {}",
            l.name,
            l.foot_length
        );
        assert!(
            close(l.foot_width, width),
            "{} width {}",
            l.name,
            l.foot_width
        );
    }
    let (heel, tip) = rest_markers(&model, leg(&rig, "front_left"));
    assert!(heel.distance(Vec3::new(6.43, -0.06, 17.19)) < 0.4, "{heel}");
    assert!(tip.distance(Vec3::new(7.10, -0.06, 25.21)) < 0.4, "{tip}");
    assert!(
        (rig.ground_height + 0.19).abs() < 0.3,
        "{}",
        rig.ground_height
    );
}

/// RobotExpressive: the feet hang off the armature root (`Bone`), so they
/// are separate effectors carried by the thigh–shin chains, whose tips are
/// the shin mesh nodes `LowerLeg*_1` (the nearest joints to the feet in
/// every clip that moves the legs). Sizes are checked against the rigid
/// foot mesh on `FootL_1` directly below.
#[test]
fn robot_has_two_legs_with_separate_feet() {
    let model = robot();
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(names(&rig), ["left", "right"]);
    let m = rest_matrices(&model.skeleton);
    for (leg_name, side) in [("left", 'L'), ("right", 'R')] {
        let l = leg(&rig, leg_name);
        let chain: Vec<&str> = l.chain.iter().map(|&j| name(&model, j)).collect();
        assert_eq!(
            chain,
            [
                format!("UpperLeg{side}"),
                format!("LowerLeg{side}"),
                format!("LowerLeg{side}_1")
            ]
        );
        assert_eq!(name(&model, l.hip), format!("UpperLeg{side}"));
        assert_eq!(name(&model, l.chain_tip), format!("LowerLeg{side}_1"));
        assert_eq!(name(&model, l.ankle), format!("Foot{side}"));
        assert_eq!(l.toe, l.ankle, "the robot's foot is one rigid piece");
        assert!(l.separate_foot());
        let x = m[l.ankle as usize].translation.x;
        assert_eq!(leg_name == "left", x > 0.0, "{leg_name}: +X is left, x {x}");
    }
    // The left foot mesh at rest: its sole's extent along z and x.
    let foot_mesh = model
        .meshes
        .iter()
        .find(
            |mesh| matches!(mesh.attachment, Attachment::Joint(j) if name(&model, j) == "FootL_1"),
        )
        .expect("the left foot is a rigid mesh on FootL_1");
    let Attachment::Joint(j) = foot_mesh.attachment else {
        unreachable!()
    };
    let verts: Vec<Vec3> = foot_mesh
        .positions
        .iter()
        .map(|p| m[j as usize].transform_point3(*p))
        .collect();
    let bottom = verts.iter().map(|v| v.y).fold(f32::INFINITY, f32::min);
    let sole: Vec<&Vec3> = verts.iter().filter(|v| v.y < bottom + 0.1).collect();
    let extent = |f: fn(&Vec3) -> f32| {
        let (lo, hi) = sole
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(f(v)), hi.max(f(v)))
            });
        hi - lo
    };
    let left = leg(&rig, "left");
    assert!(
        (left.foot_length - extent(|v| v.z)).abs() < 0.05 * left.foot_length,
        "length {} vs mesh {}",
        left.foot_length,
        extent(|v| v.z)
    );
    assert!(
        (left.foot_width - extent(|v| v.x)).abs() < 0.05 * left.foot_width,
        "width {} vs mesh {}",
        left.foot_width,
        extent(|v| v.x)
    );
    // Pinned: 0.95 × 0.51 (the robot's cartoon feet are 60 % of its 1.55
    // leg chain), on the floor the rest pose stands on (y = -0.0203).
    assert!(
        (left.foot_length - 0.95).abs() < 0.03,
        "{}",
        left.foot_length
    );
    assert!((left.foot_width - 0.51).abs() < 0.03, "{}", left.foot_width);
    let (heel, tip) = rest_markers(&model, left);
    assert!((heel.y - bottom).abs() < 0.01 && (tip.y - bottom).abs() < 0.01);
    assert!(tip.z - heel.z > 0.9, "heel {heel} tip {tip}");
    assert!(
        (rig.ground_height - bottom).abs() < 0.01,
        "{}",
        rig.ground_height
    );
}

// ---------------------------------------------------------------- rig files

#[test]
fn rig_file_round_trip_reproduces_the_rig() {
    let models = [
        demo::build("biped", &Default::default()).unwrap().model,
        demo::build("hexapod", &Default::default()).unwrap().model,
        robot(),
        fox(),
    ];
    for model in &models {
        let rig = detect(model).unwrap();
        let json = RigFile::from_rig(&rig, &model.skeleton).to_json_pretty();
        let back = RigFile::from_json(&json).unwrap_or_else(|e| panic!("{e}\n{json}"));
        assert_eq!(back.resolve(model).unwrap(), rig, "{json}");
    }
}

#[test]
fn partial_rig_file_derives_what_detection_derives() {
    let model = robot();
    let rig = detect(&model).unwrap();
    let json = r#"{ "legs": [
        { "name": "left", "hip": "UpperLegL", "ankle": "FootL", "chain_tip": "LowerLegL_1" },
        { "name": "right", "hip": "UpperLegR", "ankle": "FootR", "chain_tip": "LowerLegR_1" }
    ] }"#;
    let resolved = RigFile::from_json(json).unwrap().resolve(&model).unwrap();
    assert_eq!(resolved, rig);

    let biped = demo::build("biped", &Default::default()).unwrap().model;
    let rig = detect(&biped).unwrap();
    let json = r#"{ "legs": [
        { "name": "left", "hip": "thigh_l", "ankle": "foot_l" },
        { "name": "right", "hip": "thigh_r", "ankle": "foot_r" }
    ] }"#;
    let resolved = RigFile::from_json(json).unwrap().resolve(&biped).unwrap();
    assert_eq!(
        resolved, rig,
        "the toe, markers, sizes and floor are derived"
    );
}

#[test]
fn rig_file_values_override_detection() {
    let model = demo::build("biped", &Default::default()).unwrap().model;
    let rig = detect(&model).unwrap();
    let json = r#"{ "ground_height": 0.01, "legs": [
        { "name": "L", "hip": "thigh_l", "ankle": "foot_l", "toe": "foot_l",
          "heel_offset": [0.0, -0.1, -0.1], "foot_length": 0.3 },
        { "name": "R", "hip": "thigh_r", "ankle": "foot_r", "foot_width": 0.2 }
    ] }"#;
    let r = RigFile::from_json(json).unwrap().resolve(&model).unwrap();
    assert_eq!(r.ground_height, 0.01);
    let (l, r_leg) = (&r.legs[0], &r.legs[1]);
    assert_eq!((l.name.as_str(), r_leg.name.as_str()), ("L", "R"));
    assert_eq!(l.toe, l.ankle, "the given toe wins over the toe joint");
    assert_eq!(l.heel_offset, Vec3::new(0.0, -0.1, -0.1));
    assert_eq!(l.foot_length, 0.3);
    // Not given: derived for the given toe, so the tip is the front of the
    // whole foot in the ankle's space.
    let m = rest_matrices(&model.skeleton);
    let tip = m[l.toe as usize].transform_point3(l.toe_tip_offset);
    let (_, detected_tip) = rest_markers(&model, &rig.legs[0]);
    assert!(tip.distance(detected_tip) < 1e-4, "{tip} vs {detected_tip}");
    assert_eq!(r_leg.foot_width, 0.2);
    assert_eq!(r_leg.heel_offset, rig.legs[1].heel_offset);
    assert_eq!(r_leg.foot_length, rig.legs[1].foot_length);
    assert_eq!(r_leg.toe, rig.legs[1].toe);
}

#[test]
fn rig_file_with_an_unknown_joint_names_it() {
    let model = demo::build("biped", &Default::default()).unwrap().model;
    let json = r#"{ "legs": [
        { "name": "left", "hip": "thigh_lft", "ankle": "foot_l" },
        { "name": "right", "hip": "thigh_r", "ankle": "foot_r" }
    ] }"#;
    let e = RigFile::from_json(json)
        .unwrap()
        .resolve(&model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("leg 'left'"), "{e}");
    assert!(e.contains("hip joint 'thigh_lft'"), "{e}");
    assert!(e.contains("did you mean 'thigh_l'"), "{e}");
}

#[test]
fn rig_file_errors_are_clear() {
    let model = demo::build("biped", &Default::default()).unwrap().model;
    let resolve = |legs: &str| {
        let json = format!(r#"{{ "ground_height": 0.0, "legs": [{legs}] }}"#);
        match RigFile::from_json(&json) {
            Ok(f) => f.resolve(&model).map(|_| ()).map_err(|e| e.to_string()),
            Err(e) => Err(e.to_string()),
        }
    };
    let cases = [
        (
            r#"{"name":"a","hip":"foot_l","ankle":"thigh_l"}"#,
            "is not below the hip 'foot_l'",
        ),
        (
            r#"{"name":"a","hip":"shin_l","ankle":"foot_l"}"#,
            "is 1 segment; a leg needs at least two",
        ),
        (
            r#"{"name":"a","hip":"thigh_l","ankle":"foot_l","toe":"toe_r"}"#,
            "the toe 'toe_r' is not the ankle 'foot_l' or below it",
        ),
        (
            r#"{"name":"a","hip":"thigh_l","ankle":"shin_l","chain_tip":"foot_l"}"#,
            "is on or above the chain",
        ),
        (
            r#"{"name":"a","hip":"thigh_l","ankle":"foot_l"},{"name":"b","hip":"thigh_l","ankle":"foot_l"}"#,
            "legs 'a' and 'b' share the joint 'thigh_l'",
        ),
        (
            r#"{"name":"a","hip":"thigh_l","ankle":"foot_l","foot_length":0}"#,
            "foot_length is 0; it must be a positive number",
        ),
        (
            r#"{"name":"a","hip":"thigh_l","ankle":"foot_l","heel":[0,0,0]}"#,
            "unknown field `heel`",
        ),
        ("", "rig file has no legs"),
    ];
    for (legs, want) in cases {
        let e = resolve(legs).expect_err(legs);
        assert!(e.contains(want), "{legs}: {e}");
    }
    let e = RigFile::from_json("{ \"legs\": [\n  { \"name\": 3 } ] }").unwrap_err();
    assert!(e.to_string().contains("line 2"), "{e}");
}

// ------------------------------------------------------- synthetic models

/// A joint at `offset` from `parent` (identity rest rotation).
fn joint(name: &str, parent: Option<usize>, offset: [f32; 3]) -> Joint {
    Joint {
        name: name.into(),
        parent: parent.map(|p| p as JointIndex),
        rest: Transform::from_translation_rotation(Vec3::from(offset), Quat::IDENTITY),
    }
}

/// A linear rotation track through `rotations` at evenly spaced keys over
/// `duration`.
fn rotation_track(joint: usize, duration: f32, rotations: &[Quat]) -> Track {
    let last = (rotations.len() - 1).max(1) as f32;
    let times = (0..rotations.len())
        .map(|i| duration * i as f32 / last)
        .collect();
    let values = rotations.iter().flat_map(|q| q.to_array()).collect();
    Track::new(
        joint as JointIndex,
        Property::Rotation,
        Interpolation::Linear,
        times,
        values,
    )
    .expect("valid track")
}

fn translation_track(joint: usize, duration: f32, positions: &[Vec3]) -> Track {
    let last = (positions.len() - 1).max(1) as f32;
    let times = (0..positions.len())
        .map(|i| duration * i as f32 / last)
        .collect();
    let values = positions.iter().flat_map(|p| p.to_array()).collect();
    Track::new(
        joint as JointIndex,
        Property::Translation,
        Interpolation::Linear,
        times,
        values,
    )
    .expect("valid track")
}

fn bare_model(joints: Vec<Joint>, clips: impl FnOnce(&Skeleton) -> Vec<Clip>) -> Model {
    let skeleton = Skeleton::new(joints).expect("valid skeleton");
    let clips = clips(&skeleton);
    Model {
        skeleton,
        clips,
        skins: Vec::new(),
        meshes: Vec::new(),
        materials: Vec::new(),
        images: Vec::new(),
        warnings: Vec::new(),
    }
}

/// A spider: a body 0.15 m up with four pairs of legs (coxa, femur, tibia,
/// tip) whose tips stand on the ground; in its walk each leg lifts for a
/// quarter of the cycle (femur rolled up) and its coxa swings.
fn spider() -> Model {
    let mut joints = vec![
        joint("root", None, [0.0; 3]),
        joint("body", Some(0), [0.0, 0.15, 0.0]),
    ];
    let mut legs = Vec::new();
    for (k, z) in [0.12f32, 0.04, -0.04, -0.12].into_iter().enumerate() {
        for (side, sx) in [("l", 1.0f32), ("r", -1.0)] {
            let coxa = joints.len();
            joints.push(joint(
                &format!("coxa{k}{side}"),
                Some(1),
                [0.05 * sx, 0.0, z],
            ));
            joints.push(joint(
                &format!("femur{k}{side}"),
                Some(coxa),
                [0.04 * sx, 0.04, 0.0],
            ));
            joints.push(joint(
                &format!("tibia{k}{side}"),
                Some(coxa + 1),
                [0.08 * sx, 0.03, 0.0],
            ));
            joints.push(joint(
                &format!("tip{k}{side}"),
                Some(coxa + 2),
                [0.03 * sx, -0.22, 0.0],
            ));
            legs.push((
                coxa,
                sx,
                (k as f32 * 0.25 + if sx > 0.0 { 0.0 } else { 0.5 }) % 1.0,
            ));
        }
    }
    bare_model(joints, |sk| {
        let keys = 16;
        let mut tracks = Vec::new();
        for &(coxa, sx, phase) in &legs {
            let at = |i: usize| (i as f32 / keys as f32 - phase).rem_euclid(1.0);
            let swing: Vec<Quat> = (0..=keys)
                .map(|i| Quat::from_rotation_y(0.15 * (std::f32::consts::TAU * at(i)).cos()))
                .collect();
            let lift: Vec<Quat> = (0..=keys)
                .map(|i| {
                    let up = if at(i) < 0.25 { 0.35 } else { 0.0 };
                    Quat::from_rotation_z(sx * up)
                })
                .collect();
            tracks.push(rotation_track(coxa, 1.0, &swing));
            tracks.push(rotation_track(coxa + 1, 1.0, &lift));
        }
        vec![Clip::new("walk", tracks, sk).expect("valid clip")]
    })
}

#[test]
fn eight_legs_are_detected_and_named_front_to_back() {
    let model = spider();
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    let expected: Vec<String> = (1..=4)
        .flat_map(|k| [format!("leg{k}_left"), format!("leg{k}_right")])
        .collect();
    assert_eq!(names(&rig), expected);
    for (i, l) in rig.legs.iter().enumerate() {
        let (k, side) = (i / 2, if i % 2 == 0 { "l" } else { "r" });
        assert_eq!(name(&model, l.hip), format!("coxa{k}{side}"));
        assert_eq!(name(&model, l.ankle), format!("tip{k}{side}"));
        assert_eq!(l.chain.len(), 4);
        assert_eq!(l.toe, l.ankle);
        // No mesh: a point foot of 8 % of the 0.35 m leg, markers under
        // the tip joint.
        assert!(
            (l.foot_length - 0.08 * 0.35).abs() < 0.01,
            "{}",
            l.foot_length
        );
        assert_eq!(l.heel_offset, l.toe_tip_offset);
    }
    assert!(rig.ground_height.abs() < 0.01, "{}", rig.ground_height);
}

/// A biped missing a leg: pelvis with a spine and head, one leg standing.
#[test]
fn one_leg_is_an_error_that_names_it() {
    let model = bare_model(
        vec![
            joint("root", None, [0.0; 3]),
            joint("pelvis", Some(0), [0.0, 0.9, 0.0]),
            joint("spine", Some(1), [0.0, 0.3, 0.0]),
            joint("head", Some(2), [0.0, 0.4, 0.0]),
            joint("thigh", Some(1), [0.1, -0.05, 0.0]),
            joint("shin", Some(4), [0.0, -0.42, 0.0]),
            joint("foot", Some(5), [0.0, -0.4, 0.0]),
            joint("toe", Some(6), [0.0, -0.03, 0.1]),
        ],
        |sk| {
            let bob = [0.9, 0.88, 0.9, 0.88, 0.9].map(|y| Vec3::new(0.0, y, 0.0));
            let tracks = vec![translation_track(1, 2.0, &bob)];
            vec![Clip::new("idle", tracks, sk).unwrap()]
        },
    );
    let e = detect(&model).unwrap_err().to_string();
    assert!(e.contains("found 1 leg;"), "{e}");
    assert!(e.contains("considered 2 chains"), "{e}");
    assert!(e.contains("thigh → toe (a leg, thigh to foot)"), "{e}");
    assert!(e.contains("spine → head (never within"), "{e}");
    // A rig file can still give a one-legged character.
    let file = RigFile::from_json(r#"{"legs":[{"name":"hop","hip":"thigh","ankle":"foot"}]}"#);
    let rig = file.unwrap().resolve(&model).unwrap();
    assert_eq!(rig.legs.len(), 1);
}

/// A wheel of eight spokes spinning about Z: each spoke's end comes down
/// to the lowest point for an eighth of the turn, so nothing stands on the
/// ground long enough to be a foot.
#[test]
fn clips_that_never_stand_on_the_ground_are_an_error_listing_the_chains() {
    let mut joints = vec![
        joint("root", None, [0.0; 3]),
        joint("hub", Some(0), [0.0, 1.0, 0.0]),
    ];
    for k in 0..8 {
        let a = k as f32 * std::f32::consts::TAU / 8.0;
        let dir = Vec3::new(a.cos(), a.sin(), 0.0);
        let spoke = joints.len();
        joints.push(joint(&format!("spoke{k}"), Some(1), (0.4 * dir).to_array()));
        joints.push(joint(
            &format!("rim{k}"),
            Some(spoke),
            (0.4 * dir).to_array(),
        ));
    }
    let model = bare_model(joints, |sk| {
        let turn: Vec<Quat> = (0..=8)
            .map(|i| Quat::from_rotation_z(i as f32 * std::f32::consts::TAU / 8.0))
            .collect();
        vec![Clip::new("spin", vec![rotation_track(1, 2.0, &turn)], sk).unwrap()]
    });
    let e = detect(&model).unwrap_err().to_string();
    assert!(e.contains("found 0 legs"), "{e}");
    assert!(e.contains("considered 8 chains"), "{e}");
    for k in 0..8 {
        assert!(
            e.contains(&format!("spoke{k} → rim{k} (within")),
            "{k}: {e}"
        );
    }
    assert!(e.contains("a foot needs 20 %"), "{e}");
}

/// An IK-style rig without a mesh: the feet are children of the root and
/// their clip keys put them where the shin tips are (`apart` metres to
/// the side of them when they should not be found).
fn ik_rig(apart: f32) -> Model {
    let mut joints = vec![
        joint("root", None, [0.0; 3]),
        joint("pelvis", Some(0), [0.0, 0.95, 0.0]),
        joint("spine", Some(1), [0.0, 0.3, 0.0]),
        joint("head", Some(2), [0.0, 0.4, 0.0]),
    ];
    for (s, x) in [("l", 0.1f32), ("r", -0.1)] {
        let thigh = joints.len();
        joints.push(joint(&format!("thigh_{s}"), Some(1), [x, -0.05, 0.0]));
        joints.push(joint(&format!("shin_{s}"), Some(thigh), [0.0, -0.42, 0.0]));
        joints.push(joint(
            &format!("shin_end_{s}"),
            Some(thigh + 1),
            [0.0, -0.42, 0.0],
        ));
        joints.push(joint(&format!("foot_{s}"), Some(0), [x + apart, 0.06, 0.0]));
        joints.push(joint(
            &format!("toe_{s}"),
            Some(thigh + 3),
            [0.0, -0.04, 0.12],
        ));
    }
    bare_model(joints, |sk| {
        let keys = 12;
        let mut tracks = Vec::new();
        for (side, (thigh, x)) in [(4usize, 0.1f32), (9, -0.1)].into_iter().enumerate() {
            let angle = |i: usize| {
                let phase = i as f32 / keys as f32 + 0.5 * side as f32;
                0.3 * (std::f32::consts::TAU * phase).sin()
            };
            let swing: Vec<Quat> = (0..=keys)
                .map(|i| Quat::from_rotation_x(angle(i)))
                .collect();
            // The shin tip: hip + the straight leg turned by the angle.
            let feet: Vec<Vec3> = (0..=keys)
                .map(|i| {
                    let hip = Vec3::new(x, 0.9, 0.0);
                    hip + Quat::from_rotation_x(angle(i)) * Vec3::new(apart, -0.84, 0.0)
                })
                .collect();
            let pitch: Vec<Quat> = (0..=keys)
                .map(|i| Quat::from_rotation_x(0.5 * angle(i)))
                .collect();
            tracks.push(rotation_track(thigh, 1.0, &swing));
            tracks.push(translation_track(thigh + 3, 1.0, &feet));
            tracks.push(rotation_track(thigh + 3, 1.0, &pitch));
        }
        vec![Clip::new("walk", tracks, sk).unwrap()]
    })
}

#[test]
fn separate_feet_are_carried_by_the_chain_that_follows_them() {
    let model = ik_rig(0.0);
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(names(&rig), ["left", "right"]);
    for (l, s) in rig.legs.iter().zip(["l", "r"]) {
        let chain: Vec<&str> = l.chain.iter().map(|&j| name(&model, j)).collect();
        assert_eq!(
            chain,
            [
                format!("thigh_{s}"),
                format!("shin_{s}"),
                format!("shin_end_{s}")
            ]
        );
        assert_eq!(name(&model, l.ankle), format!("foot_{s}"));
        assert!(l.separate_foot());
    }
    // Feet half a metre away from every shin: nothing carries them, and
    // detection says so rather than guessing.
    let e = detect(&ik_rig(0.5)).unwrap_err().to_string();
    assert!(e.contains("2 foot/feet could not be attached"), "{e}");
    assert!(
        e.contains("foot_l hangs only 1 segment below the body joint root"),
        "{e}"
    );
    assert!(
        e.contains("no chain's tip follows it: the nearest, shin_end_l, stays 0.5"),
        "{e}"
    );
}

/// Knight's kind of IK rig: each leg is a thigh and a shin with no joint
/// at the shin's tip; the feet hang off the root. `carried`: the feet are
/// keyed where the shins end (else they stay where they are at rest while
/// the legs swing).
fn shin_end_rig(carried: bool) -> Model {
    let mut joints = vec![
        joint("root", None, [0.0; 3]),
        joint("pelvis", Some(0), [0.0, 0.95, 0.0]),
        joint("spine", Some(1), [0.0, 0.3, 0.0]),
        joint("head", Some(2), [0.0, 0.4, 0.0]),
    ];
    for (s, x) in [("l", 0.1f32), ("r", -0.1)] {
        let thigh = joints.len();
        joints.push(joint(&format!("thigh_{s}"), Some(1), [x, -0.05, 0.0]));
        joints.push(joint(&format!("shin_{s}"), Some(thigh), [0.0, -0.42, 0.0]));
        joints.push(joint(&format!("foot_{s}"), Some(0), [x, 0.06, 0.0]));
        joints.push(joint(
            &format!("toe_{s}"),
            Some(thigh + 2),
            [0.0, -0.04, 0.12],
        ));
    }
    bare_model(joints, |sk| {
        let keys = 12;
        let mut tracks = Vec::new();
        for (side, (thigh, x)) in [(4usize, 0.1f32), (8, -0.1)].into_iter().enumerate() {
            let angle = |i: usize| {
                let phase = i as f32 / keys as f32 + 0.5 * side as f32;
                0.3 * (std::f32::consts::TAU * phase).sin()
            };
            let swing: Vec<Quat> = (0..=keys)
                .map(|i| Quat::from_rotation_x(angle(i)))
                .collect();
            tracks.push(rotation_track(thigh, 1.0, &swing));
            if carried {
                let feet: Vec<Vec3> = (0..=keys)
                    .map(|i| Vec3::new(x, 0.9, 0.0) + swing[i] * Vec3::new(0.0, -0.84, 0.0))
                    .collect();
                let pitch: Vec<Quat> = (0..=keys)
                    .map(|i| Quat::from_rotation_x(0.5 * angle(i)))
                    .collect();
                tracks.push(translation_track(thigh + 2, 1.0, &feet));
                tracks.push(rotation_track(thigh + 2, 1.0, &pitch));
            }
        }
        vec![Clip::new("walk", tracks, sk).unwrap()]
    })
}

/// The foot rides where the shin ends: the leg is thigh, shin, then the
/// foot itself, and a rig file reproduces it. Feet the shins do not carry
/// are not attached to them.
#[test]
fn a_shin_with_no_joint_at_its_tip_carries_the_foot_that_rides_it() {
    let model = shin_end_rig(true);
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(names(&rig), ["left", "right"]);
    for (l, s) in rig.legs.iter().zip(["l", "r"]) {
        let chain: Vec<&str> = l.chain.iter().map(|&j| name(&model, j)).collect();
        assert_eq!(
            chain,
            [
                format!("thigh_{s}"),
                format!("shin_{s}"),
                format!("foot_{s}")
            ]
        );
        assert_eq!(name(&model, l.chain_tip), format!("shin_{s}"));
        assert_eq!(name(&model, l.ankle), format!("foot_{s}"));
        assert!(l.separate_foot());
    }
    let json = RigFile::from_rig(&rig, &model.skeleton).to_json_pretty();
    let back = RigFile::from_json(&json).unwrap();
    assert_eq!(back.resolve(&model).unwrap(), rig, "{json}");
    let e = detect(&shin_end_rig(false)).unwrap_err().to_string();
    assert!(e.contains("2 foot/feet could not be attached"), "{e}");
}

#[test]
fn degenerate_models_are_errors_not_panics() {
    let flat = bare_model(
        vec![
            joint("a", None, [0.0; 3]),
            joint("b", Some(0), [1.0, 0.0, 0.0]),
        ],
        |_| Vec::new(),
    );
    assert!(detect(&flat).unwrap_err().to_string().contains("no height"));
    let single = bare_model(vec![joint("a", None, [0.0, 1.0, 0.0])], |_| Vec::new());
    assert!(detect(&single).is_err());
    let chain = bare_model(
        vec![
            joint("a", None, [0.0, 1.0, 0.0]),
            joint("b", Some(0), [0.0, -0.5, 0.0]),
            joint("c", Some(1), [0.0, -0.5, 0.0]),
        ],
        |_| Vec::new(),
    );
    let e = detect(&chain).unwrap_err().to_string();
    assert!(e.contains("never branches"), "{e}");
    let bad = DetectOptions {
        samples_per_clip: 0,
        ..Default::default()
    };
    assert!(detect_with(&chain, &bad).is_err());
}

// ----------------------------------------------------------- motion capture

/// A standing CMU-style BVH: hips, spine and head, and per side a fixed
/// `*HipJoint` offset bone, thigh, shin, foot, toe and an End Site; the
/// hips sway and bob, thighs and toes turn a little.
fn standing_bvh() -> String {
    let leg = |s: &str, x: f32| {
        format!(
            "JOINT {s}HipJoint {{ OFFSET 0 0 0 CHANNELS 3 Zrotation Xrotation Yrotation
             JOINT {s}UpLeg {{ OFFSET {x} -0.05 0 CHANNELS 3 Zrotation Xrotation Yrotation
             JOINT {s}Leg {{ OFFSET 0 -0.42 0 CHANNELS 3 Zrotation Xrotation Yrotation
             JOINT {s}Foot {{ OFFSET 0 -0.4 0 CHANNELS 3 Zrotation Xrotation Yrotation
             JOINT {s}ToeBase {{ OFFSET 0 -0.06 0.12 CHANNELS 3 Zrotation Xrotation Yrotation
             End Site {{ OFFSET 0 -0.02 0.06 }} }} }} }} }} }}"
        )
    };
    let mut text = format!(
        "HIERARCHY
         ROOT Hips {{ OFFSET 0 0.95 0
         CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
         JOINT Spine {{ OFFSET 0 0.2 0 CHANNELS 3 Zrotation Xrotation Yrotation
         JOINT Head {{ OFFSET 0 0.45 0 CHANNELS 3 Zrotation Xrotation Yrotation
         End Site {{ OFFSET 0 0.15 0 }} }} }}
         {} {} }}
         MOTION
         Frames: 9
         Frame Time: 0.1\n",
        leg("Left", 0.1),
        leg("Right", -0.1)
    );
    for i in 0..9 {
        let a = i as f32 * std::f32::consts::TAU / 8.0;
        let (s, c) = a.sin_cos();
        let toe = 10.0 * s.max(0.0);
        let mut v = vec![0.02 * s, 0.95 - 0.01 * (1.0 - c), 0.0, 0.0, 0.0, 0.0];
        v.extend([0.0, 2.0 * s, 0.0, 0.0, -2.0 * s, 0.0]); // spine, head
        for sign in [1.0, -1.0] {
            v.extend([0.0; 3]); // the hip joint never turns
            v.extend([0.0, 4.0 * sign * s, 0.0]);
            v.extend([0.0, 0.0, 0.0, 0.0, -4.0 * sign * s, 0.0]);
            v.extend([0.0, sign * toe, 0.0]);
        }
        let line: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        text += &line.join(" ");
        text.push('\n');
    }
    text
}

/// Without a mesh the markers come from the joints: the heel under the
/// ankle, the toe tip under the toe's End Site, on the floor (the End
/// Sites' level); the width is 0.4 × the length. The fixed `LeftHipJoint`
/// offset bone is not the hip: the chain starts at the thigh.
#[test]
fn bvh_without_a_mesh_gets_markers_from_its_joints() {
    let model = bvh::import(standing_bvh().as_bytes(), &BvhOptions::default()).expect("bvh");
    assert!(model.meshes.is_empty());
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(names(&rig), ["left", "right"]);
    for (l, s, x) in [(&rig.legs[0], "Left", 0.1), (&rig.legs[1], "Right", -0.1)] {
        let chain: Vec<&str> = l.chain.iter().map(|&j| name(&model, j)).collect();
        assert_eq!(
            chain,
            [format!("{s}UpLeg"), format!("{s}Leg"), format!("{s}Foot")]
        );
        assert_eq!(name(&model, l.toe), format!("{s}ToeBase"));
        let (heel, tip) = rest_markers(&model, l);
        assert!(
            heel.distance(Vec3::new(x, 0.0, 0.0)) < 0.015,
            "{s} heel {heel}"
        );
        assert!(
            tip.distance(Vec3::new(x, 0.0, 0.18)) < 0.015,
            "{s} tip {tip}"
        );
        assert!((l.foot_length - 0.18).abs() < 0.01, "{}", l.foot_length);
        assert!((l.foot_width - 0.4 * l.foot_length).abs() < 1e-6);
    }
    assert!(rig.ground_height.abs() < 0.01, "{}", rig.ground_height);
}

/// The built-in biped stripped of its meshes: the same joints are found,
/// markers now sit under the ankle and the toe joint.
#[test]
fn meshless_builtins_find_the_same_joints() {
    for character in demo::NAMES {
        let d = demo::build(character, &Default::default()).unwrap();
        let mut model = d.model.clone();
        model.meshes.clear();
        model.skins.clear();
        let rig = detect(&model).unwrap_or_else(|e| panic!("{character}: {e}"));
        assert_eq!(rig.legs.len(), d.legs.len());
        for truth in &d.legs {
            let l = leg(&rig, &truth.name);
            assert_eq!(name(&model, l.ankle), truth.ankle, "{character}");
            assert_eq!(name(&model, l.toe), truth.toe, "{character}");
            assert_eq!(name(&model, l.hip), truth.hip, "{character}");
        }
    }
}

#[test]
fn a_rig_files_motion_groups_set_up_the_characters_styles() {
    use footfall::{params::Params, solver::Locomotion};
    use std::sync::Arc;
    let model = robot();
    let detected = detect(&model).unwrap();
    let mut file = RigFile::from_rig(&detected, &model.skeleton);
    let text = file
        .to_json_pretty()
        .replacen(
            "{",
            r#"{"groups": [{"name": "walking", "clips": ["Walking", "Idle"]}, {"name": "running", "clips": ["Running", "Idle"]}],"#,
            1,
        );
    file = RigFile::from_json(&text).unwrap();
    let rig = file.resolve(&model).unwrap();
    assert_eq!(rig.groups.len(), 2);
    // Written back, the groups survive.
    assert!(RigFile::from_rig(&rig, &model.skeleton)
        .to_json_pretty()
        .contains("\"running\""));
    let loco =
        Locomotion::analyse(Arc::new(model.clone()), rig.clone(), &Params::default()).unwrap();
    let groups = loco.motions.groups();
    assert_eq!(groups.len(), 2);
    for (g, clip) in groups.iter().zip(["Walking", "Running"]) {
        let names: Vec<&str> = loco.motions.motions()[g.range.clone()]
            .iter()
            .map(|m| model.clips[m.clip].name.as_str())
            .collect();
        // The cycle forwards and backwards, then the idle.
        assert_eq!(names, [clip, clip, "Idle"], "{}", g.name);
    }
    // A clip that is no walk, run or idle is refused with the analysis'
    // reason.
    let mut bad = rig;
    bad.groups[0].clips.push("Punch".into());
    let e = Locomotion::analyse(Arc::new(model), bad, &Params::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("'Punch' is neither"), "{e}");
}

// ------------------------------------------------------------------ names

/// The built-in biped without meshes, its joints renamed by `rename`.
fn renamed_biped(rename: impl Fn(&str) -> String) -> Model {
    let mut model = demo::build("biped", &Default::default()).unwrap().model;
    model.meshes.clear();
    model.skins.clear();
    let joints = model
        .skeleton
        .joints()
        .iter()
        .map(|j| Joint {
            name: rename(&j.name),
            ..j.clone()
        })
        .collect();
    model.skeleton = Skeleton::new(joints).unwrap();
    model
}

/// `model` under a new root joint turned half a turn about +Y: it faces
/// -Z, so its left is -X.
fn turned(model: &Model) -> Model {
    let mut joints = vec![Joint {
        name: "turn".into(),
        parent: None,
        rest: Transform::from_translation_rotation(Vec3::ZERO, Quat::from_rotation_y(PI)),
    }];
    joints.extend(model.skeleton.joints().iter().map(|j| Joint {
        parent: Some(j.parent.map_or(0, |p| p + 1)),
        ..j.clone()
    }));
    let skeleton = Skeleton::new(joints).unwrap();
    let clips = model
        .clips
        .iter()
        .map(|c| {
            let tracks = c
                .tracks()
                .iter()
                .map(|t| {
                    let (times, values) = (t.times().to_vec(), t.values().to_vec());
                    Track::new(
                        t.joint() + 1,
                        t.property(),
                        t.interpolation(),
                        times,
                        values,
                    )
                    .unwrap()
                })
                .collect();
            Clip::new(c.name.clone(), tracks, &skeleton).unwrap()
        })
        .collect();
    bare_model(skeleton.joints().to_vec(), |_| clips)
}

/// Mixamo's names for the biped's joints.
fn mixamo(name: &str) -> String {
    let side = |s: &str| if s == "l" { "Left" } else { "Right" };
    let (part, s) = name.rsplit_once('_').unwrap_or((name, ""));
    let bone = match part {
        "thigh" => "UpLeg",
        "shin" => "Leg",
        "foot" => "Foot",
        "toe" => "ToeBase",
        "shoulder" => "Shoulder",
        "upper_arm" => "Arm",
        "forearm" => "ForeArm",
        "hand" => "Hand",
        _ => return format!("mixamorig:{}", name.to_uppercase()),
    };
    format!("mixamorig:{}{bone}", side(s))
}

/// Names without any side word.
fn neutral(name: &str) -> String {
    name.replace("_l", "_a").replace("_r", "_b")
}

fn hip_names(model: &Model, rig: &Rig) -> Vec<(String, String)> {
    rig.legs
        .iter()
        .map(|l| (l.name.clone(), name(model, l.hip).to_string()))
        .collect()
}

/// A character exported facing -Z: with no side words its left leg is
/// still found from where its feet point (the thigh that was `thigh_l`,
/// now on -X); with Mixamo's words, the words say the same.
#[test]
fn a_character_facing_the_other_way_is_sided_in_its_own_frame() {
    let model = turned(&renamed_biped(neutral));
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        hip_names(&model, &rig),
        [
            ("left".to_string(), "thigh_a".to_string()),
            ("right".to_string(), "thigh_b".to_string())
        ]
    );
    let m = rest_matrices(&model.skeleton);
    assert!(m[leg(&rig, "left").ankle as usize].translation.x < 0.0);
    let model = turned(&renamed_biped(mixamo));
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        hip_names(&model, &rig),
        [
            ("left".to_string(), "mixamorig:LeftUpLeg".to_string()),
            ("right".to_string(), "mixamorig:RightUpLeg".to_string())
        ]
    );
}

/// Where the bones' words and the geometry disagree, the words win: the
/// rig says which leg is its left (issue 22: a Mixamo `RightUpLeg` was
/// named `left`). Here the +X leg's bones all say "Right".
#[test]
fn legs_are_named_from_their_bones_side_words_first() {
    let swapped = |n: &str| {
        let m = mixamo(n);
        if m.contains("Left") {
            m.replace("Left", "Right")
        } else {
            m.replace("Right", "Left")
        }
    };
    let model = renamed_biped(swapped);
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(names(&rig), ["left", "right"]);
    let m = rest_matrices(&model.skeleton);
    for l in &rig.legs {
        let x = m[l.ankle as usize].translation.x;
        assert_eq!(l.name == "left", x < 0.0, "{} at x {x}", l.name);
        assert!(name(&model, l.hip).contains(if l.name == "left" { "Left" } else { "Right" }));
    }
}

/// Arms named as legs (a dinosaur's `FrontLeg*`) that never reach the
/// ground are not legs; the legs keep their row-less names.
#[test]
fn arms_named_legs_are_not_legs() {
    let dino = |n: &str| {
        let (part, s) = n.rsplit_once('_').unwrap_or((n, ""));
        let s = s.to_uppercase();
        match part {
            "upper_arm" => format!("FrontLeg.{s}"),
            "forearm" => format!("FrontLeg2.{s}"),
            "hand" => format!("FrontFoot.{s}"),
            "thigh" => format!("BackLeg.{s}"),
            "shin" => format!("BackLeg2.{s}"),
            "foot" => format!("BackFoot.{s}"),
            _ => n.to_string(),
        }
    };
    let model = renamed_biped(dino);
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        hip_names(&model, &rig),
        [
            ("left".to_string(), "BackLeg.L".to_string()),
            ("right".to_string(), "BackLeg.R".to_string())
        ]
    );
}

/// Hips with row words name the rows, whatever way the body faces: the
/// built-in quadruped turned to face -Z, its legs renamed `FrontLeg.L`,
/// `HindLeg.R`, …
#[test]
fn row_words_on_the_hips_name_the_rows() {
    let mut model = demo::build("quadruped", &Default::default()).unwrap().model;
    model.meshes.clear();
    model.skins.clear();
    let rename = |n: &str| {
        n.replace("front_", "Front_")
            .replace("hind_", "Hind_")
            .replace("_l", ".L")
            .replace("_r", ".R")
    };
    let joints = model
        .skeleton
        .joints()
        .iter()
        .map(|j| Joint {
            name: rename(&j.name),
            ..j.clone()
        })
        .collect();
    model.skeleton = Skeleton::new(joints).unwrap();
    let model = turned(&model);
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    let got = hip_names(&model, &rig);
    let want = [
        ("front_left", "Front_upper_arm.L"),
        ("front_right", "Front_upper_arm.R"),
        ("hind_left", "Hind_thigh.L"),
        ("hind_right", "Hind_thigh.R"),
    ];
    let got: Vec<(&str, &str)> = got.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
    assert_eq!(got, want);
}

/// The built-in biped with a knee pole target (a helper node with no
/// geometry, well in front of the knee) hanging from each thigh.
fn biped_with_poles() -> Model {
    let mut model = demo::build("biped", &Default::default()).unwrap().model;
    let mut joints = model.skeleton.joints().to_vec();
    for s in ["l", "r"] {
        let thigh = model.skeleton.find(&format!("thigh_{s}")).unwrap();
        joints.push(Joint {
            name: format!("knee_pole_{s}"),
            parent: Some(thigh),
            rest: Transform::from_translation_rotation(Vec3::new(0.0, -0.45, 0.6), Quat::IDENTITY),
        });
    }
    model.skeleton = Skeleton::new(joints).unwrap();
    model
}

/// Helper nodes on the limb (pole targets) neither start nor end a leg.
#[test]
fn pole_targets_on_the_thighs_do_not_change_the_legs() {
    let plain = detect(&demo::build("biped", &Default::default()).unwrap().model).unwrap();
    let model = biped_with_poles();
    let rig = detect(&model).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rig, plain);
}
