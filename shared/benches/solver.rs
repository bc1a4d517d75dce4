//! The full solver tick (`solver::tick`, SPEC §4) for one character,
//! single-threaded: blend, footsteps, ground raycasts, body and leg IK,
//! model space. This is the per-character, per-frame cost a game pays, so
//! it decides how many characters fit in a frame.
//!
//! `cargo bench -p footfall --bench solver`. Every benchmark times one
//! tick while the character walks at its walk's native speed on a rough
//! heightfield, turning slightly left (a wide circle around the centre of
//! the field, so it never leaves the ground however many iterations
//! criterion runs, and never teleports). All setup, including 60 warm-up
//! ticks, happens outside the timed closure; dt = 1/60 s.
//!
//! Groups:
//! - `tick/robot_2legs_43joints`: the real RobotExpressive.glb with only
//!   the clips the solver blends (Idle, Walking, Running).
//! - `tick/legs/{2,4,6}`: the built-in biped, quadruped and hexapod (each
//!   with its idle, walk and run): how the cost grows with legs.
//! - `tick/clips/{2,3,14}`: the robot with Idle and Walking; with Idle,
//!   Walking and Running; and with all 14 clips (the other 11 are
//!   classified Other and left out of the blend, so `14` vs `3` is what
//!   unused clips cost).
//! - `sample/robot_43joints`: sampling one robot clip and computing model
//!   space, i.e. plain playback, so a tick can be read as a multiple of it.
//! - `ik/chain/{quadruped,hexapod}`: one `ik::solve_chain` call on the
//!   demo's first leg (its walk's first frame), the target cycling through
//!   nearer, farther and sideways of the animated tip, so the cost of the
//!   chain IK can be read apart from the rest of the tick.
//!
//! "Joints" in the robot's names are the 43 joints its skins bind. Its
//! imported skeleton has 63 nodes (the armature plus the nodes carrying
//! its rigid parts), and sampling, blending and model space run over all
//! 63. The built-ins' joint counts (skeleton nodes) are printed to stderr
//! at setup, as are the robot's.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use footfall::{
    analysis::{self, AnalysisOptions, ClipKind},
    demo,
    import::gltf::import,
    params::Params,
    rig::detect::detect,
    solver::{tick, Character, Input, LegPhase, Locomotion},
    terrain::Heightfield,
    Model, ModelSpace, Rig, Wrap,
};
use glam::{Quat, Vec3};
use std::{f32::consts::TAU, hint::black_box, path::PathBuf, sync::Arc};

const DT: f32 = 1.0 / 60.0;
const WARM_UP_TICKS: usize = 60;

/// Heightfield samples per side, and the field's cell and roughness and
/// the walking circle's radius, all in leg lengths so that every character
/// sees the same terrain relative to its size: 512 samples of 0.1 leg
/// lengths span ~51 leg lengths; the circle (radius 20) stays well inside.
const FIELD_SAMPLES: usize = 512;
const CELL_LEGS: f32 = 0.1;
const AMPLITUDE_LEGS: f32 = 0.08;
const RADIUS_LEGS: f32 = 20.0;

/// The real robot, resolved as `tests/common` does: `FOOTFALL_DATA`, or
/// `../shared/data` beside the checkout.
fn robot() -> Model {
    let dir = std::env::var_os("FOOTFALL_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data"))
        });
    let path = dir.join("RobotExpressive.glb");
    let bytes = std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (set FOOTFALL_DATA to the directory holding it)",
            path.display()
        )
    });
    import(&bytes, &mut |_| None).expect("import RobotExpressive.glb")
}

/// A copy of `model` with only the named clips (in the model's order), or
/// all of them for `None`.
fn with_clips(model: &Model, keep: Option<&[&str]>) -> Model {
    let mut m = model.clone();
    if let Some(keep) = keep {
        m.clips.retain(|c| keep.contains(&c.name.as_str()));
        assert_eq!(m.clips.len(), keep.len(), "missing clips among {keep:?}");
    }
    m
}

/// One character walking a circle on its own rough heightfield.
struct Walker {
    loco: Locomotion,
    ch: Character,
    ground: Heightfield,
    speed: f32,
    radius: f32,
    /// Heading about +Y; 0 is +Z. Kept in [0, 2π) so it never loses
    /// precision.
    heading: f32,
}

impl Walker {
    fn new(model: Model, rig: Rig) -> Self {
        let analyses = analysis::analyse_all(&model, &rig, &AnalysisOptions::default())
            .expect("analyse clips");
        // The walk is the slowest cycle.
        let speed = analyses
            .iter()
            .filter(|a| a.kind == ClipKind::Cycle)
            .map(|a| a.native_speed_mps)
            .fold(f32::INFINITY, f32::min);
        assert!(speed.is_finite() && speed > 0.0, "no walk cycle");
        let loco = Locomotion::new(Arc::new(model), rig, analyses, &Params::default())
            .expect("locomotion setup");
        let leg = loco.leg_length;
        let ground = Heightfield::rough(7, FIELD_SAMPLES, CELL_LEGS * leg, AMPLITUDE_LEGS * leg)
            .expect("heightfield");
        let ch = Character::new(&loco).expect("character");
        let mut w = Self {
            loco,
            ch,
            ground,
            speed,
            radius: RADIUS_LEGS * leg,
            heading: 0.0,
        };
        // Check the legs really step (some leg leaves the ground), or the
        // numbers would be those of a character sliding while standing.
        let mut stepped = false;
        for _ in 0..WARM_UP_TICKS {
            w.step();
            stepped |= w.ch.legs.iter().any(|l| l.phase != LegPhase::Planted);
        }
        assert!(stepped, "no leg left the ground during the warm-up");
        w
    }

    fn joints(&self) -> usize {
        self.loco.model.skeleton.len()
    }

    /// Advances one frame along the circle and ticks the solver. The
    /// circle is centred on the field's centre (the origin) and starts at
    /// (-r, 0) heading +Z, turning left (towards +X).
    fn step(&mut self) {
        let omega = self.speed / self.radius;
        self.heading = (self.heading + omega * DT) % TAU;
        let (s, c) = self.heading.sin_cos();
        let (x, z) = (-self.radius * c, self.radius * s);
        let y = self.ground.height(x, z).expect("on the heightfield");
        let orientation = Quat::from_rotation_y(self.heading);
        let input = Input {
            position: Vec3::new(x, y, z),
            orientation,
            velocity: orientation * Vec3::new(0.0, 0.0, self.speed),
            angular_speed: omega,
            dt: DT,
        };
        tick(&self.loco, &mut self.ch, black_box(&input), &self.ground);
        black_box(self.ch.model_space.matrices().last());
    }
}

fn demo_walker(name: &str) -> Walker {
    let d = demo::build(name, &Default::default()).expect("demo character");
    let rig = d.truth_rig().expect("truth rig");
    Walker::new(d.model, rig)
}

fn bench(c: &mut Criterion) {
    let robot = robot();
    // Detected once on the full model, so every clip subset uses the
    // same legs.
    let rig = detect(&robot).expect("robot legs");
    let blended: &[&str] = &["Idle", "Walking", "Running"];

    let mut g = c.benchmark_group("tick");

    let mut w = Walker::new(with_clips(&robot, Some(blended)), rig.clone());
    let skinned = robot.skins.first().map_or(0, |s| s.joints.len());
    eprintln!(
        "robot: {skinned} skinned joints, {} skeleton nodes, {} clips in the file, walks at {:.2} m/s",
        w.joints(),
        robot.clips.len(),
        w.speed
    );
    let id = format!("robot_{}legs_{skinned}joints", w.loco.rig.legs.len());
    g.bench_function(id, |b| b.iter(|| w.step()));

    for name in ["biped", "quadruped", "hexapod"] {
        let mut w = demo_walker(name);
        let legs = w.loco.rig.legs.len();
        eprintln!(
            "tick/legs/{legs}: {name}, {} joints, {} clips",
            w.joints(),
            w.loco.model.clips.len()
        );
        g.bench_with_input(BenchmarkId::new("legs", legs), &(), |b, _| {
            b.iter(|| w.step())
        });
    }

    // Only Idle, Walking and Running are blended; with all 14 clips the
    // other 11 (classified Other) are analysed but never played, so the
    // difference between `clips/3` and `clips/14` is what carrying unused
    // clips costs per tick. The built-in demos have exactly idle, walk and
    // run (`DemoOptions` has no gait count), so there is no larger blend
    // set to measure.
    for keep in [Some(&blended[..2]), Some(blended), None] {
        let mut w = Walker::new(with_clips(&robot, keep), rig.clone());
        let n = w.loco.model.clips.len();
        g.bench_with_input(BenchmarkId::new("clips", n), &(), |b, _| {
            b.iter(|| w.step())
        });
    }
    g.finish();

    // Baseline: plain playback of the robot's walk.
    let sk = &robot.skeleton;
    let clip = robot.clip("Walking").expect("Walking clip");
    let mut pose = sk.rest_pose();
    let mut ms = ModelSpace::new(sk);
    let mut t = 0.0f32;
    let mut g = c.benchmark_group("sample");
    g.bench_function(format!("robot_{skinned}joints"), |b| {
        b.iter(|| {
            t = (t + DT) % clip.duration();
            clip.sample(sk, black_box(t), Wrap::Loop, &mut pose);
            ms.compute(sk, &pose);
            black_box(ms.matrices().last());
        })
    });
    g.finish();
}

/// One leg's chain joints (model space, the walk's first frame) of a
/// built-in demo, and targets around its tip: within reach, nearer the
/// hip, sideways, and out of reach.
fn demo_chain(name: &str) -> (Vec<Vec3>, Vec<Vec3>) {
    let d = demo::build(name, &Default::default()).expect("demo character");
    let rig = d.truth_rig().expect("truth rig");
    let sk = &d.model.skeleton;
    let clip = d
        .model
        .clips
        .iter()
        .find(|c| c.name.contains("walk"))
        .unwrap_or(&d.model.clips[0]);
    let mut pose = sk.rest_pose();
    clip.sample(sk, 0.0, Wrap::Loop, &mut pose);
    let mut ms = ModelSpace::new(sk);
    ms.compute(sk, &pose);
    let leg = &rig.legs[0];
    let joints: Vec<Vec3> = leg
        .chain
        .iter()
        .map(|&j| ms.get(j as usize).transform_point3(Vec3::ZERO))
        .collect();
    let (hip, tip) = (joints[0], *joints.last().unwrap());
    let len: f32 = joints.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    let targets = vec![
        tip + Vec3::new(0.0, 0.05, 0.03) * len,
        hip + (tip - hip) * 0.8,
        tip + Vec3::new(0.08, -0.02, -0.05) * len,
        hip + (tip - hip).normalize() * 2.0 * len,
    ];
    (joints, targets)
}

fn bench_chain(c: &mut Criterion) {
    let mut g = c.benchmark_group("ik/chain");
    for name in ["quadruped", "hexapod"] {
        let (joints, targets) = demo_chain(name);
        eprintln!("ik/chain/{name}: {} segments", joints.len() - 1);
        let mut rotations = vec![Quat::IDENTITY; joints.len() - 1];
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % targets.len();
                black_box(footfall::ik::solve_chain(
                    black_box(&joints),
                    black_box(targets[k]),
                    &mut rotations,
                ))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench, bench_chain);
criterion_main!(benches);
