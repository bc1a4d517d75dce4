//! Import of the real glTF files in ../shared/data.

mod common;

use footfall::{import::gltf::import_slice, Attachment, Clip, ModelSpace, Pose, Wrap};

#[test]
fn fox_has_24_joints_and_three_clips() {
    let m = import_slice(&common::read_data("Fox.glb")).expect("Fox imports");
    assert_eq!(m.skins.len(), 1);
    assert_eq!(m.skins[0].joints.len(), 24);
    let names: Vec<&str> = m.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    let dur = |n: &str| m.clip(n).unwrap().duration();
    assert!(
        (dur("Survey") - 3.42).abs() < 0.01,
        "Survey {}",
        dur("Survey")
    );
    assert!((dur("Walk") - 0.71).abs() < 0.01, "Walk {}", dur("Walk"));
    assert!((dur("Run") - 1.16).abs() < 0.01, "Run {}", dur("Run"));
    // The skeleton holds the skin's joints plus their ancestors ("root").
    assert!(m.skeleton.find("b_Hip_01").is_some());
    assert!(m.skeleton.find("b_LeftLeg01_015").is_some());
    assert!(m.skeleton.find("root").is_some());
    // One textured skinned mesh.
    assert_eq!(m.meshes.len(), 1);
    let mesh = &m.meshes[0];
    assert_eq!(mesh.attachment, Attachment::Skin(0));
    assert_eq!(mesh.joints.len(), mesh.positions.len());
    assert_eq!(mesh.uvs.len(), mesh.positions.len());
    assert_eq!(
        mesh.normals.len(),
        mesh.positions.len(),
        "normals computed when absent"
    );
    let mat = &m.materials[mesh.material.unwrap()];
    let img = &m.images[mat.base_color_texture.unwrap()];
    assert_eq!(img.mime_type, "image/png");
    assert!(img.bytes.starts_with(b"\x89PNG"));
}

#[test]
fn robot_has_four_skins_sharing_one_43_joint_armature() {
    let m = import_slice(&common::read_data("RobotExpressive.glb")).expect("Robot imports");
    assert_eq!(m.skins.len(), 4);
    for s in &m.skins {
        assert_eq!(s.joints.len(), 43);
        assert_eq!(
            s.joints, m.skins[0].joints,
            "all skins bind the same joints"
        );
    }
    assert_eq!(m.clips.len(), 14);
    for n in ["Idle", "Walking", "Running", "WalkJump", "Jump", "Dance"] {
        assert!(m.clip(n).is_some(), "clip {n}");
    }
    assert!((m.clip("Walking").unwrap().duration() - 0.96).abs() < 0.02);
    // The feet are children of the armature root, not of the lower legs.
    let foot = m.skeleton.find("FootL").unwrap();
    let lower = m.skeleton.find("LowerLegL").unwrap();
    assert!(m.skeleton.chain(lower, foot).is_none());
    // The rigid parts (the robot is mostly rigid meshes on bones) come
    // along as joint attachments.
    assert!(m
        .meshes
        .iter()
        .any(|x| matches!(x.attachment, Attachment::Joint(_))));
    assert!(m
        .meshes
        .iter()
        .any(|x| matches!(x.attachment, Attachment::Skin(_))));
}

/// Model space is scene space: +Y up and metres, whatever scale and
/// rotation the nodes above the armature carry.
#[test]
fn hierarchy_above_the_skeleton_is_folded_in() {
    for (file, clip) in [("RobotExpressive.glb", "Idle"), ("Fox.glb", "Survey")] {
        let m = import_slice(&common::read_data(file)).unwrap();
        let c: &Clip = m.clip(clip).unwrap();
        let mut pose = Pose::from_locals(vec![]);
        c.sample(&m.skeleton, 0.0, Wrap::Loop, &mut pose);
        let mut ms = ModelSpace::new(&m.skeleton);
        ms.compute(&m.skeleton, &pose);
        let ys: Vec<f32> = ms.matrices().iter().map(|x| x.translation.y).collect();
        let (lo, hi) = ys
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &y| (a.min(y), b.max(y)));
        // Standing characters: joints span a height range, feet near 0.
        assert!(hi - lo > 0.3, "{file}: height span {}", hi - lo);
        assert!(
            lo > -0.2 * (hi - lo) && lo < 0.2 * (hi - lo),
            "{file}: lowest joint {lo}"
        );
    }
}
