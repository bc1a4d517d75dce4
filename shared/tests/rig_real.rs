//! Leg detection on every plain model file in `../shared/data` and on the
//! built-in characters: what a person checks by eye. Each model has the
//! right number of legs, leaving the body where a person would say (the
//! thighs, not the arms, of the humanoids); each leg's foot reaches the
//! floor in the clips (so it is no arm, whatever it is called); each
//! leg's name agrees with its bones' own side words and with where it
//! stands; a rig file written from the rig reproduces it.
//!
//! The compressed variants (`*.draco.glb`, `*meshopt*`, `*basisu*`,
//! `*webp*`) are skipped: their extensions do not import yet.

mod common;

use footfall::import::{self, bvh::BvhOptions};
use footfall::rig::side_words::{self, SideWord};
use footfall::rig::{detect::detect, RigFile};
use footfall::{demo, model_space, Leg, Model, Rig, Wrap};
use glam::{Affine3A, Vec3};
use std::path::{Path, PathBuf};

/// Samples per clip for the checks below.
const SAMPLES: usize = 32;

/// A foot is on the floor when its lowest marker is within this fraction
/// of the leg's length of the rig's ground height.
const ON_FLOOR: f32 = 0.05;

/// Least share of all clip samples in which every leg's foot is on the
/// floor: every file's clips are mostly locomotion and standing; an arm's
/// hand, put down in one death or sitting clip, is far below it.
const FLOOR_SHARE: f32 = 0.2;

/// (leg name, hip joint, ankle joint).
type ExpectedLeg = (&'static str, &'static str, &'static str);

/// What a person sees in each file: its legs by name, the joint where each
/// leaves the body and the joint that turns its foot. A file not listed
/// gets the general checks only.
const EXPECTED: &[(&str, &[ExpectedLeg])] = &[
    (
        "Fox.glb",
        &[
            ("front_left", "b_LeftUpperArm_09", "b_LeftHand_011"),
            ("front_right", "b_RightUpperArm_06", "b_RightHand_08"),
            ("hind_left", "b_LeftLeg01_015", "b_LeftFoot02_018"),
            ("hind_right", "b_RightLeg01_019", "b_RightFoot02_022"),
        ],
    ),
    (
        "RobotExpressive.glb",
        &[
            ("left", "UpperLegL", "FootL"),
            ("right", "UpperLegR", "FootR"),
        ],
    ),
    (
        "KnightCharacter.glb",
        &[
            ("left", "UpperLeg.L", "Foot.L"),
            ("right", "UpperLeg.R", "Foot.R"),
        ],
    ),
    (
        "Leela.glb",
        &[
            ("left", "UpperLeg.L", "Foot.L"),
            ("right", "UpperLeg.R", "Foot.R"),
        ],
    ),
    (
        "KayKit_Med_MovementBasic.glb",
        &[
            ("left", "upperleg.l", "foot.l"),
            ("right", "upperleg.r", "foot.r"),
        ],
    ),
    (
        "KayKit_Med_MovementAdvanced.glb",
        &[
            ("left", "upperleg.l", "foot.l"),
            ("right", "upperleg.r", "foot.r"),
        ],
    ),
    (
        "AnimationLibrary_Godot_Standard.gltf",
        &[
            ("left", "DEF-thigh.L", "DEF-foot.L"),
            ("right", "DEF-thigh.R", "DEF-foot.R"),
        ],
    ),
    (
        "cmu_131_02_start_walk_stop.bvh",
        &[
            ("left", "LeftHip", "LeftAnkle"),
            ("right", "RightHip", "RightAnkle"),
        ],
    ),
];

fn data_dir() -> PathBuf {
    common::data_path("Fox.glb")
        .parent()
        .expect("the data folder")
        .to_path_buf()
}

/// Every model file under the data folder, sorted, compressed ones left out.
fn model_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read the data folder")
        .map(|e| e.expect("a folder entry").path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if p.is_dir() {
            model_files(&p, out);
        } else if [".glb", ".gltf", ".bvh"].iter().any(|e| name.ends_with(e))
            && !["draco", "meshopt", "basisu", "webp"]
                .iter()
                .any(|c| name.contains(c))
        {
            out.push(p);
        }
    }
}

fn load(path: &Path) -> Model {
    let bytes = std::fs::read(path).expect("read model");
    if path.extension().is_some_and(|e| e == "bvh") {
        return import::bvh::import(&bytes, &BvhOptions::default()).expect("bvh imports");
    }
    let dir = path.parent().expect("a folder").to_path_buf();
    import::gltf::import(&bytes, &mut |uri| std::fs::read(dir.join(uri)).ok())
        .unwrap_or_else(|e| panic!("{} imports: {e}", path.display()))
}

/// Model-space matrices at every sample of every clip (the rest pose when
/// there are none).
fn sampled(model: &Model) -> Vec<Vec<Affine3A>> {
    let sk = &model.skeleton;
    let mut pose = sk.rest_pose();
    let mut out = Vec::new();
    for clip in &model.clips {
        for k in 0..SAMPLES {
            clip.sample(
                sk,
                clip.duration() * k as f32 / SAMPLES as f32,
                Wrap::Loop,
                &mut pose,
            );
            let mut m = vec![Affine3A::IDENTITY; sk.len()];
            model_space(sk, pose.locals(), &mut m);
            out.push(m);
        }
    }
    if out.is_empty() {
        let mut m = vec![Affine3A::IDENTITY; sk.len()];
        model_space(sk, pose.locals(), &mut m);
        out.push(m);
    }
    out
}

fn at(m: &Affine3A) -> Vec3 {
    Vec3::from(m.translation)
}

/// The general checks (see the module docs) on one model; `label` names it
/// in messages.
fn check(label: &str, model: &Model, rig: &Rig) {
    let sk = &model.skeleton;
    let samples = sampled(model);
    let n = samples.len() as f32;
    let ground = rig.ground_height;
    let mean = |j: u16| samples.iter().map(|m| at(&m[j as usize])).sum::<Vec3>() / n;
    assert!(rig.legs.len() >= 2, "{label}: {} legs", rig.legs.len());
    for leg in &rig.legs {
        let what = format!("{label} {} ({})", leg.name, sk.joint(leg.hip).name);
        let length: f32 = leg
            .chain
            .windows(2)
            .map(|w| at(&samples[0][w[0] as usize]).distance(at(&samples[0][w[1] as usize])))
            .sum();
        let on_floor = samples
            .iter()
            .filter(|m| lowest_marker(m, leg) - ground <= ON_FLOOR * length)
            .count() as f32
            / n;
        println!(
            "{what}: on the floor in {:.0} % of samples",
            100.0 * on_floor
        );
        assert!(
            on_floor >= FLOOR_SHARE,
            "{what}: foot on the floor in only {on_floor}"
        );
        assert_eq!(leg.chain.first(), Some(&leg.hip), "{what}");
    }
    check_sides(label, rig, &mean);
    check_words(label, model, rig);
}

/// A leg whose bones name one side only is named for that side.
fn check_words(label: &str, model: &Model, rig: &Rig) {
    for leg in &rig.legs {
        let joints = leg.chain.iter().chain(std::iter::once(&leg.ankle));
        let words: Vec<SideWord> = joints
            .filter_map(|&j| side_words::side(&model.skeleton.joint(j).name))
            .collect();
        let Some(&first) = words.first() else {
            continue;
        };
        if words.iter().all(|&w| w == first) {
            let want = if first == SideWord::Left {
                "left"
            } else {
                "right"
            };
            assert!(
                leg.name.ends_with(want),
                "{label}: {} has bones saying {want}",
                leg.name
            );
        }
    }
}

fn lowest_marker(m: &[Affine3A], leg: &Leg) -> f32 {
    let heel = m[leg.ankle as usize].transform_point3(leg.heel_offset);
    let tip = m[leg.toe as usize].transform_point3(leg.toe_tip_offset);
    heel.y.min(tip.y)
}

/// Every `…left` leg stands on the +X side of its `…right` partner (the
/// character faces +Z in every file here, so its left is +X).
fn check_sides(label: &str, rig: &Rig, mean: &dyn Fn(u16) -> Vec3) {
    for l in rig.legs.iter().filter(|l| l.name.ends_with("left")) {
        let partner = l.name.trim_end_matches("left").to_string() + "right";
        let r = rig
            .legs
            .iter()
            .find(|r| r.name == partner)
            .unwrap_or_else(|| panic!("{label}: {} has no {partner}", l.name));
        let (xl, xr) = (mean(l.ankle).x, mean(r.ankle).x);
        assert!(
            xl > xr,
            "{label}: {} at x {xl}, {partner} at x {xr}",
            l.name
        );
    }
}

#[test]
fn every_plain_model_file_has_its_legs() {
    let mut files = Vec::new();
    model_files(&data_dir(), &mut files);
    assert!(files.len() >= EXPECTED.len(), "{files:?}");
    let mut seen = 0;
    for path in &files {
        let file = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        let model = load(path);
        let rig = detect(&model).unwrap_or_else(|e| panic!("{file}: {e}"));
        check(file, &model, &rig);
        // A rig file written from the detected rig reproduces it exactly.
        let json = RigFile::from_rig(&rig, &model.skeleton).to_json_pretty();
        let back = RigFile::from_json(&json).expect("the written rig file parses");
        assert_eq!(
            back.resolve(&model).expect("it resolves"),
            rig,
            "{file}: {json}"
        );
        let Some((_, legs)) = EXPECTED.iter().find(|(f, _)| *f == file) else {
            continue;
        };
        seen += 1;
        let joint = |j| model.skeleton.joint(j).name.as_str();
        let got: Vec<(&str, &str, &str)> = rig
            .legs
            .iter()
            .map(|l| (l.name.as_str(), joint(l.hip), joint(l.ankle)))
            .collect();
        assert_eq!(got, *legs, "{file}");
    }
    assert_eq!(seen, EXPECTED.len(), "a listed file is missing: {files:?}");
}

#[test]
fn builtins_pass_the_same_checks() {
    for character in demo::NAMES {
        let d = demo::build(character, &Default::default()).expect("demo builds");
        let rig = detect(&d.model).unwrap_or_else(|e| panic!("{character}: {e}"));
        check(character, &d.model, &rig);
    }
}
