//! `footfall bake` (issue 7) through the library: the baked file, read
//! back with our own importer, replays the solver's poses, its feet stand
//! on its own terrain within eval's bars, and the same inputs give the
//! same bytes.
//!
//! "The solver's poses" are recomputed here the way `footfall eval` runs a
//! scenario (eval's runs and driver, a fresh character per run, eval's
//! tick), not taken from the bake, so these tests also show that the bake
//! runs the scenario eval measures.

use footfall::{
    bake::{self, Baked, Options, ROOT_NAME, RUN_CHANGE_SECONDS, TERRAIN_NAME},
    demo,
    eval::{self, build, Bars, Driver, Meter, Metrics, Mode, Scale, ScenarioName},
    import::gltf::import_slice,
    params::Params,
    rig::detect::detect,
    solver::{tick, Character, Locomotion},
    terrain::TriMesh,
    Attachment, Model, ModelSpace, Pose, Transform, Wrap,
};
use glam::{Quat, Vec3};
use std::sync::Arc;

fn setup(name: &str) -> Locomotion {
    let model = demo::build(name, &Default::default()).unwrap().model;
    // The legs as a user's model gets them: detected, as eval's tests do.
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

fn bake_it(loco: &Locomotion, scenario: ScenarioName, fps: u32, seconds: Option<f32>) -> Baked {
    let options = Options::new(scenario.as_str(), fps as f64, seconds.map(f64::from)).unwrap();
    bake::bake(loco, &options).unwrap()
}

/// One frame as the solver produced it.
struct Solved {
    run: usize,
    character: Character,
    /// The orientation the game asked for (what eval's fidelity compares
    /// the body's with).
    asked: Quat,
}

/// The scenario run as `eval::evaluate` runs it (tick, measure, stop once
/// the driver is finished, step), ticking `per_frame` times per frame
/// (tick `dt`) and keeping each frame's character, the first `frames`.
fn solve(
    loco: &Locomotion,
    scenario: ScenarioName,
    (dt, per_frame): (f32, usize),
    frames: usize,
) -> Vec<Solved> {
    let runs = build(scenario, &Scale::of(loco).unwrap()).unwrap();
    let mut out = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        let mut ch = Character::new(loco).unwrap();
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        let mut input = driver.input(dt);
        for k in 0.. {
            tick(loco, &mut ch, &input, run.ground.as_ref());
            if k % per_frame == 0 {
                if out.len() == frames {
                    return out;
                }
                out.push(Solved {
                    run: r,
                    character: ch.clone(),
                    asked: input.orientation,
                });
                if driver.finished() {
                    break;
                }
            }
            input = driver.step(dt);
        }
    }
    out
}

/// The baked file read back: the pose of every original joint at `t`
/// (by name, in the character's order) and the root's transform.
struct Reread {
    model: Model,
    /// Imported joint of each of the character's joints.
    joint_of: Vec<usize>,
    pose: Pose,
}

impl Reread {
    fn new(baked: &Baked, character: &Model) -> Self {
        let model = import_slice(&baked.glb).expect("the baked file imports");
        assert_eq!(model.clips.len(), 1, "one animation");
        assert_eq!(model.skeleton.joint(0).name, ROOT_NAME);
        assert_eq!(model.skeleton.len(), character.skeleton.len() + 1);
        let joint_of = character
            .skeleton
            .joints()
            .iter()
            .map(|j| model.skeleton.find(&j.name).expect("joint kept") as usize)
            .collect();
        let pose = model.skeleton.rest_pose();
        Self {
            model,
            joint_of,
            pose,
        }
    }

    /// Samples the one clip at `t`: (root transform, the character's
    /// local transforms in its own joint order).
    fn at(&mut self, t: f32) -> (Transform, Vec<Transform>) {
        self.model.clips[0].sample(&self.model.skeleton, t, Wrap::Clamp, &mut self.pose);
        let locals = self.pose.locals();
        (
            locals[0],
            self.joint_of.iter().map(|&j| locals[j]).collect(),
        )
    }

    /// The terrain mesh, raycastable, in world space.
    fn terrain(&self) -> TriMesh {
        let meshes: Vec<_> = self
            .model
            .meshes
            .iter()
            .filter(|m| m.name.as_deref() == Some(TERRAIN_NAME))
            .collect();
        assert_eq!(meshes.len(), 1, "one terrain mesh");
        let m = meshes[0];
        let Attachment::Static(world) = m.attachment else {
            panic!("the terrain is fixed in the world, not {:?}", m.attachment);
        };
        let positions: Vec<Vec3> = m
            .positions
            .iter()
            .map(|&p| world.transform_point3(p))
            .collect();
        TriMesh::new(&positions, &m.indices).unwrap()
    }
}

fn frame_time(k: usize, fps: u32) -> f32 {
    (k as f64 / fps as f64) as f32
}

/// Same rotation: equal up to sign, to float precision.
fn same_rotation(a: Quat, b: Quat) -> bool {
    let d = (a - b).length().min((a + b).length());
    d <= 2e-7
}

fn assert_replays(loco: &Locomotion, scenario: ScenarioName, fps: u32, tick: (f32, usize)) {
    let baked = bake_it(loco, scenario, fps, None);
    let solved = solve(loco, scenario, tick, baked.frames);
    assert_eq!(solved.len(), baked.frames, "{scenario}: frames");
    let sk = &loco.model.skeleton;
    let mut file = Reread::new(&baked, &loco.model);
    let mut ms = ModelSpace::new(sk);
    let scale = loco.leg_length;
    for (k, s) in solved.iter().enumerate() {
        let t = frame_time(k, fps);
        let (root, locals) = file.at(t);
        let ch = &s.character;
        let at = format!("{scenario} frame {k} (t = {t})");
        assert_eq!(root.translation, ch.root_position, "{at}: root position");
        assert!(
            same_rotation(root.rotation, ch.root_orientation),
            "{at}: root orientation"
        );
        for (j, (got, want)) in locals.iter().zip(ch.pose.locals()).enumerate() {
            assert!(
                same_rotation(got.rotation, want.rotation),
                "{at}: joint {j} rotation"
            );
            assert_eq!(
                got.translation, want.translation,
                "{at}: joint {j} translation"
            );
            assert_eq!(got.scale, want.scale, "{at}: joint {j} scale");
        }
        // And so the posed model: every joint where the solver put it.
        ms.compute(sk, &Pose::from_locals(locals));
        for j in 0..sk.len() {
            let a = root.to_affine() * *ms.get(j);
            let b =
                glam::Affine3A::from_rotation_translation(ch.root_orientation, ch.root_position)
                    * *ch.model_space.get(j);
            let d = (a.translation - b.translation).length();
            assert!(
                d <= 1e-5 * scale.max(1.0) * 10.0,
                "{at}: joint {j} off by {d}"
            );
        }
    }
}

#[test]
fn baked_animation_replays_the_solver_poses() {
    for name in demo::NAMES {
        let loco = setup(name);
        for s in [
            ScenarioName::StairsUp,
            ScenarioName::Planet,
            ScenarioName::FlatNative,
        ] {
            // 60 fps: one frame per eval tick.
            assert_replays(&loco, s, 60, (eval::DT, 1));
        }
    }
    // 24 fps: the solver ticks three times a frame (72 Hz).
    let loco = setup("biped");
    assert_replays(&loco, ScenarioName::StairsDown, 24, (1.0 / 72.0, 3));
}

/// eval's meter fed twice per frame: the solver's character against the
/// scenario's own ground (what `footfall eval` reports), and the same
/// character re-posed from the baked file against the baked terrain.
fn measure(loco: &Locomotion, scenario: ScenarioName) -> (Metrics, Metrics, Baked) {
    let baked = bake_it(loco, scenario, 60, None);
    let solved = solve(loco, scenario, (eval::DT, 1), baked.frames);
    let runs = build(scenario, &Scale::of(loco).unwrap()).unwrap();
    let mut file = Reread::new(&baked, &loco.model);
    let terrain = file.terrain();
    let fidelity = scenario == ScenarioName::FlatNative;
    let (mut solver_meter, mut file_meter) =
        (Meter::new(loco, fidelity), Meter::new(loco, fidelity));
    let sk = &loco.model.skeleton;
    for (k, s) in solved.iter().enumerate() {
        if k == 0 || s.run != solved[k - 1].run {
            solver_meter.restart();
            file_meter.restart();
        }
        let run = &runs[s.run];
        solver_meter.record(
            loco,
            &s.character,
            s.asked,
            run.ground.as_ref(),
            run.up,
            0.0,
        );
        // Heel and toe tips come from the baked joints; which legs are
        // planted and the clip's own foot balance (the file cannot say)
        // from the solver.
        let (root, locals) = file.at(frame_time(k, 60));
        let mut ch = s.character.clone();
        ch.root_position = root.translation;
        ch.root_orientation = root.rotation;
        ch.pose = Pose::from_locals(locals);
        ch.model_space.compute(sk, &ch.pose);
        file_meter.record(loco, &ch, s.asked, &terrain, run.up, 0.0);
    }
    (solver_meter.finish(), file_meter.finish(), baked)
}

#[test]
fn baked_feet_stand_on_the_baked_terrain() {
    // The drawn terrain is within TERRAIN_TOLERANCE leg lengths of the real
    // one: in eval's millimetres at a 0.9 m leg.
    let tolerance_mm = bake::TERRAIN_TOLERANCE * 900.0;
    let bars = Bars::default();
    let mut failures = Vec::new();
    for name in demo::NAMES {
        let loco = setup(name);
        for s in ScenarioName::ALL {
            let (solver, file, baked) = measure(&loco, s);
            // The meter on the solver's own run is eval's result exactly.
            let eval = eval::evaluate(&loco, s, Mode::Solver, &mut || 0.0).unwrap();
            assert_eq!(solver.skate_mm, eval.skate_mm, "{name} {s}: not eval's run");
            assert_eq!(solver.penetration_mm, eval.penetration_mm, "{name} {s}");
            assert!(
                file.planted_phases > 4 && file.ticks == baked.frames,
                "{name} {s}: {file:?}"
            );
            let v = file.violations(&bars);
            if !v.is_empty() {
                failures.push(format!("{name} {s} on the baked terrain: {}", v.join(", ")));
            }
            // Skating is measured on the joints alone: the file's equal the
            // solver's. Depths move by at most the drawing's tolerance.
            assert!(
                (file.skate_mm - solver.skate_mm).abs() < 1e-3,
                "{name} {s}: {file:?} vs {solver:?}"
            );
            assert!(
                (file.penetration_mm - solver.penetration_mm).abs() <= tolerance_mm + 1e-3,
                "{name} {s}: penetration {} on the file, {} on the ground",
                file.penetration_mm,
                solver.penetration_mm
            );
            assert!(
                (file.float_mm - solver.float_mm).abs() <= tolerance_mm + 1e-3,
                "{name} {s}: float {} on the file, {} on the ground",
                file.float_mm,
                solver.float_mm
            );
            eprintln!(
                "{name:<10} {s:<14} file: skate {:.3} penetration {:.3} float {:.3} | ground: {:.3} {:.3} {:.3} | {} frames, {} terrain triangles, {} bytes",
                file.skate_mm,
                file.penetration_mm,
                file.float_mm,
                solver.skate_mm,
                solver.penetration_mm,
                solver.float_mm,
                baked.frames,
                baked.terrain_triangles,
                baked.glb.len()
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_bake_is_deterministic() {
    let a = bake_it(&setup("quadruped"), ScenarioName::Rough, 60, Some(3.0));
    // A character set up afresh: nothing carried over between bakes.
    let b = bake_it(&setup("quadruped"), ScenarioName::Rough, 60, Some(3.0));
    assert!(a.glb == b.glb, "same inputs, different bytes");
    let c = bake_it(&setup("quadruped"), ScenarioName::Rough, 30, Some(3.0));
    assert!(a.glb != c.glb);
    // The planet's terrain (a cube sphere near the path) as well.
    let p = bake_it(&setup("hexapod"), ScenarioName::Planet, 60, Some(2.0));
    let q = bake_it(&setup("hexapod"), ScenarioName::Planet, 60, Some(2.0));
    assert!(p.glb == q.glb, "planet: same inputs, different bytes");
}

#[test]
fn what_the_file_holds() {
    let loco = setup("biped");
    let baked = bake_it(&loco, ScenarioName::StairsUp, 30, Some(2.5));
    assert_eq!(baked.frames, 76);
    assert_eq!(baked.seconds, 2.5);
    assert!(baked.scenario_seconds > 5.0, "{}", baked.scenario_seconds);
    let file = Reread::new(&baked, &loco.model);
    let clip = &file.model.clips[0];
    assert_eq!(clip.name, "stairs_up");
    assert_eq!(clip.duration(), 2.5);
    let n = loco.model.skeleton.len();
    // Root translation and rotation, a rotation per joint, and
    // translations only where the solver (or the clips) move a joint.
    let count = |p: footfall::Property| clip.tracks().iter().filter(|t| t.property() == p).count();
    assert_eq!(count(footfall::Property::Rotation), n + 1);
    let moved = count(footfall::Property::Translation);
    assert!((2..n + 1).contains(&moved), "{moved} translation tracks");
    for t in clip.tracks() {
        assert_eq!(t.key_count(), 76);
        assert_eq!(t.times()[1], 1.0 / 30.0);
    }
    // The character's meshes, and the terrain under the whole path.
    let skinned = file
        .model
        .meshes
        .iter()
        .filter(|m| matches!(m.attachment, Attachment::Skin(_)))
        .count();
    assert_eq!(skinned, loco.model.meshes.len());
    let terrain = file.terrain();
    let mut reread = file;
    for k in 0..baked.frames {
        let (root, _) = reread.at(frame_time(k, 30));
        let ray = footfall::terrain::Ray::new(
            root.translation + Vec3::Y * loco.leg_length,
            Vec3::NEG_Y,
            3.0 * loco.leg_length,
        );
        use footfall::terrain::Ground;
        assert!(
            terrain.raycast(&ray).is_some(),
            "frame {k}: no terrain under the root"
        );
    }
    // The terrain's material is drawn from both sides (the file says so;
    // our importer has no use for it), the character's are not.
    let json = gltf::Gltf::from_slice(&baked.glb)
        .unwrap()
        .document
        .into_json();
    for m in &json.materials {
        let terrain = m.name.as_deref() == Some(TERRAIN_NAME);
        assert_eq!(m.double_sided, terrain, "{:?}", m.name);
    }
    let bad = footfall::export::Options {
        double_sided: vec![baked.model.materials.len()],
    };
    assert!(footfall::export::to_glb_with(&baked.model, &bad).is_err());
    // Too long for the scenario: refused, with its length.
    let options = Options::new("stairs_up", 30.0, Some(1e6)).unwrap();
    let e = bake::bake(&loco, &options).err().unwrap().to_string();
    assert!(
        e.contains("stairs_up lasts") && e.contains("1000000"),
        "{e}"
    );
}

#[test]
fn runs_follow_each_other_with_a_jump_between() {
    // flat_native: one run per cycle (walk, run), each from the start.
    let loco = setup("hexapod");
    let baked = bake_it(&loco, ScenarioName::FlatNative, 60, None);
    let file = Reread::new(&baked, &loco.model);
    let root_track = file.model.clips[0]
        .tracks()
        .iter()
        .find(|t| t.joint() == 0 && t.property() == footfall::Property::Translation)
        .unwrap();
    let times = root_track.times();
    assert_eq!(
        times.len(),
        baked.frames + 1,
        "one hold key at the run change"
    );
    let hold = times
        .windows(2)
        .position(|w| (w[1] - w[0] - RUN_CHANGE_SECONDS).abs() < 1e-5)
        .expect("a hold key just before the second run");
    let v = root_track.values();
    let z = |k: usize| v[k * 3 + 2];
    // The hold repeats the first run's last position; then the second run
    // starts back at the beginning.
    assert_eq!(z(hold), z(hold - 1));
    assert!(
        z(hold) > 1.0 && z(hold + 1).abs() < 0.1,
        "{} → {}",
        z(hold),
        z(hold + 1)
    );
}
