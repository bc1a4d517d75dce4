//! The quadruped: a medium dog, hips at about 0.5 m, 29 joints. Each leg
//! has three segments down to the paw (thigh–shank–metatarsus behind,
//! upper arm–forearm–metacarpus in front) and a paw with a toe joint;
//! stifles point forward, elbows back. Spine, neck, head and a three-joint
//! tail move with the gait.
//!
//! Gaits: a lateral-sequence walk (left hind, left fore, right hind, right
//! fore, a quarter cycle apart, 65 % stance, 1.0 m/s) and a trot (diagonal
//! pairs, 40 % stance, 2.5 m/s). Paws land flat and peel off heel first.

use super::animate::{self, Character, CycleSpec, LegGait};
use super::gait::{Contact, StepShape};
use super::leg::{LegRig, Markers};
use super::mesh::MeshBuilder;
use super::rig::{self, Parts, RigBuilder, Side};
use super::solve::Poser;
use super::{Demo, DemoOptions};
use crate::{skeleton::JointIndex, Error, Material, Mesh, Skeleton};
use glam::{EulerRot, Quat, Vec2, Vec3};
use std::f32::consts::TAU;

/// Paw joint (the ankle) height with the paw flat.
const PAW: f32 = 0.025;
/// Heel marker (back of the paw pad), relative to the paw joint.
const HEEL: Vec3 = Vec3::new(0.0, -PAW, -0.025);
/// Toe joint, relative to the paw joint.
const TOE: Vec3 = Vec3::new(0.0, -0.012, 0.03);
/// Toe-tip marker (front of the pad), relative to the toe joint.
const TIP: Vec3 = Vec3::new(0.0, -(PAW - 0.012), 0.025);
const PAW_WIDTH: f32 = 0.05;

/// Whether a leg is a hind or a front leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum End {
    Front,
    Hind,
}

impl End {
    /// Where the paw joint stands (z) at mid-stance and when standing:
    /// with the hock (wrist) roughly under the hip (shoulder), where the
    /// leg has the most reach both ways.
    fn stance_z(self) -> f32 {
        match self {
            End::Hind => -0.19,
            End::Front => 0.29,
        }
    }

    /// How far the metatarsus (metacarpus) rotates over the planted paw
    /// during a stance, radians.
    fn lean_sweep(self) -> f32 {
        match self {
            End::Hind => 0.5,
            End::Front => 0.4,
        }
    }
}

/// Joints the body motion drives.
struct Trunk {
    pelvis: JointIndex,
    spine: JointIndex,
    chest: JointIndex,
    neck: JointIndex,
    head: JointIndex,
    tail: [JointIndex; 3],
}

/// A leg: `[hip, knee, hock, ankle (paw), toe]`.
type LegJoints = [JointIndex; 5];

/// Legs in report order: front left, front right, hind left, hind right.
const LEGS: [(End, Side); 4] = [
    (End::Front, Side::Left),
    (End::Front, Side::Right),
    (End::Hind, Side::Left),
    (End::Hind, Side::Right),
];

fn skeleton() -> Result<(Skeleton, Trunk, [LegJoints; 4]), Error> {
    let mut b = RigBuilder::new("root");
    let pelvis = b.add("pelvis", 0, Vec3::new(0.0, 0.5, -0.22));
    let spine = b.add("spine", pelvis, Vec3::new(0.0, 0.01, 0.22));
    let chest = b.add("chest", spine, Vec3::new(0.0, 0.0, 0.22));
    let neck = b.add("neck", chest, Vec3::new(0.0, 0.05, 0.1));
    let head = b.add("head", neck, Vec3::new(0.0, 0.1, 0.08));
    let tail_1 = b.add("tail_1", pelvis, Vec3::new(0.0, 0.03, -0.06));
    let tail_2 = b.add("tail_2", tail_1, Vec3::new(0.0, 0.0, -0.1));
    let tail_3 = b.add("tail_3", tail_2, Vec3::new(0.0, 0.0, -0.1));
    let legs = LEGS.map(|(end, side)| {
        let s = side.suffix();
        let (prefix, body, names, offsets) = match end {
            // Hip 0.48 m up; stifle forward, hock back, metatarsus slanting
            // forward down to the paw.
            End::Hind => (
                "hind",
                pelvis,
                ["thigh", "shank", "hock", "paw", "toe"],
                [
                    Vec3::new(0.08, -0.02, 0.0),
                    Vec3::new(0.0, -0.16, 0.13),
                    Vec3::new(0.0, -0.17, -0.13),
                    Vec3::new(0.0, -0.125, 0.03),
                ],
            ),
            // Shoulder 0.45 m up; elbow back, nearly upright forearm, short
            // metacarpus.
            End::Front => (
                "front",
                chest,
                ["upper_arm", "forearm", "wrist", "paw", "toe"],
                [
                    Vec3::new(0.08, -0.06, 0.03),
                    Vec3::new(0.0, -0.125, -0.17),
                    Vec3::new(0.0, -0.21, 0.02),
                    Vec3::new(0.0, -0.09, 0.045),
                ],
            ),
        };
        let hip = b.add(
            format!("{prefix}_{}_{s}", names[0]),
            body,
            side.mirror(offsets[0]),
        );
        let knee = b.add(format!("{prefix}_{}_{s}", names[1]), hip, offsets[1]);
        let hock = b.add(format!("{prefix}_{}_{s}", names[2]), knee, offsets[2]);
        let paw = b.add(format!("{prefix}_{}_{s}", names[3]), hock, offsets[3]);
        let toe = b.add(format!("{prefix}_{}_{s}", names[4]), paw, TOE);
        [hip, knee, hock, paw, toe]
    });
    let trunk = Trunk {
        pelvis,
        spine,
        chest,
        neck,
        head,
        tail: [tail_1, tail_2, tail_3],
    };
    Ok((b.build()?, trunk, legs))
}

/// Body motion of a gait; angles in radians.
struct Style {
    height: f32,
    /// Two bobs per cycle; phase of the lowest point.
    bob: f32,
    bob_low: f32,
    /// Nose-up/down rocking, two per cycle.
    pitch: f32,
    /// Lateral flexion of the spine, once per cycle.
    flex: f32,
    /// Tail wag amplitude at its base.
    wag: f32,
    head_nod: f32,
}

const WALK: Style = Style {
    height: 0.5,
    bob: 0.006,
    bob_low: 0.1,
    pitch: 0.02,
    flex: 0.05,
    wag: 0.25,
    head_nod: 0.05,
};

const TROT: Style = Style {
    height: 0.49,
    bob: 0.012,
    bob_low: 0.2,
    pitch: 0.015,
    flex: 0.02,
    wag: 0.15,
    head_nod: 0.03,
};

fn gait_body(t: &Trunk, st: &Style, p: &mut Poser, phase: f32) {
    let wave = |k: f32, at: f32| (TAU * k * (phase - at)).cos();
    let rest = p.rest_translation(t.pelvis);
    p.set_translation(
        t.pelvis,
        rest.with_y(st.height - st.bob * wave(2.0, st.bob_low)),
    );
    let flex = st.flex * wave(1.0, 0.0);
    p.set_rotation(
        t.pelvis,
        Quat::from_euler(EulerRot::YXZ, -flex, st.pitch * wave(2.0, 0.0), 0.0),
    );
    p.set_rotation(t.spine, Quat::from_rotation_y(flex));
    p.set_rotation(t.chest, Quat::from_rotation_y(flex));
    // The head keeps looking ahead: it undoes the spine's turn and rocks.
    p.set_rotation(
        t.neck,
        Quat::from_euler(
            EulerRot::YXZ,
            -flex,
            -0.25 + st.head_nod * wave(2.0, 0.1),
            0.0,
        ),
    );
    p.set_rotation(
        t.head,
        Quat::from_euler(EulerRot::YXZ, -0.5 * flex, 0.3, 0.0),
    );
    pose_tail(t, p, st.wag, phase);
}

/// Raised tail wagging side to side, each joint lagging the one above.
fn pose_tail(t: &Trunk, p: &mut Poser, wag: f32, phase: f32) {
    for (i, &joint) in t.tail.iter().enumerate() {
        let lag = 0.08 * i as f32;
        let side = wag * (1.0 + 0.3 * i as f32) * (TAU * (phase - lag)).sin();
        let lift = if i == 0 { 0.5 } else { -0.1 };
        p.set_rotation(joint, Quat::from_euler(EulerRot::YXZ, side, lift, 0.0));
    }
}

/// Standing: breathing, the head looking around, a slow double wag.
fn idle_body(t: &Trunk, p: &mut Poser, phase: f32) {
    let breath = (TAU * phase).sin();
    let rest = p.rest_translation(t.pelvis);
    p.set_translation(t.pelvis, rest.with_y(0.495 + 0.003 * breath));
    p.set_rotation(t.spine, Quat::from_rotation_x(0.01 * breath));
    p.set_rotation(t.chest, Quat::from_rotation_x(-0.01 * breath));
    let look = (TAU * phase + 0.5).sin();
    p.set_rotation(
        t.neck,
        Quat::from_euler(EulerRot::YXZ, 0.2 * look, -0.25, 0.0),
    );
    p.set_rotation(
        t.head,
        Quat::from_euler(
            EulerRot::YXZ,
            0.2 * look,
            0.3 + 0.05 * (2.0 * TAU * phase).sin(),
            0.1 * look,
        ),
    );
    pose_tail(t, p, 0.3, 2.0 * phase);
}

/// One cycle: `offsets` are the heel-strike phases in [`LEGS`] order.
fn cycle_spec(
    name: &'static str,
    period_s: f32,
    speed_mps: f32,
    duty: f32,
    offsets: [f32; 4],
) -> CycleSpec<'static> {
    let contact = Contact {
        toe_strike: 0.0,
        heel_lift: duty - 0.1,
        toe_lift: duty,
    };
    let legs = LEGS
        .iter()
        .zip(offsets)
        .map(|(&(end, side), offset)| LegGait {
            offset,
            contact,
            shape: StepShape {
                strike_pitch: 0.0,
                lift_pitch: 30f32.to_radians(),
                height: 0.05 + 0.01 * speed_mps,
                carry: 0.4,
                lean_sweep: end.lean_sweep(),
                lean_flex: 0.5,
            },
            x: side.sign() * 0.08,
            center_z: end.stance_z(),
        })
        .collect();
    CycleSpec {
        name,
        period_s,
        speed_mps,
        legs,
    }
}

pub(super) fn build(options: &DemoOptions) -> Result<Demo, Error> {
    let (skeleton, trunk, leg_joints) = skeleton()?;
    let rest = Poser::new(&skeleton);
    let mut legs = Vec::new();
    for (joints, (end, side)) in leg_joints.iter().zip(LEGS) {
        let paw = rest.model(joints[3]).0;
        let markers = Markers {
            heel: paw + HEEL,
            tip: paw + TOE + TIP,
        };
        let (name, pole) = match end {
            End::Hind => (format!("hind_{}", side.word()), Vec3::Z),
            End::Front => (format!("front_{}", side.word()), -Vec3::Z),
        };
        legs.push(LegRig::digitigrade(
            &rest, &name, *joints, markers, pole, PAW_WIDTH,
        )?);
    }
    let ch = Character {
        name: "quadruped",
        skeleton: &skeleton,
        legs: &legs,
        root: 0,
        body: trunk.pelvis,
        options,
    };
    let stance: Vec<Vec3> = leg_joints
        .iter()
        .zip(LEGS)
        .map(|(j, (end, _))| {
            let paw = rest.model(j[3]).0;
            Vec3::new(paw.x, 0.0, end.stance_z() + HEEL.z)
        })
        .collect();
    // Lateral sequence: LH 0, LF 1/4, RH 1/2, RF 3/4. Trot: LH+RF, RH+LF.
    let walk = cycle_spec("walk", 0.56, 1.0, 0.65, [0.25, 0.75, 0.0, 0.5]);
    let trot = cycle_spec("run", 0.42, 2.5, 0.4, [0.5, 0.0, 0.0, 0.5]);
    let clips = vec![
        animate::idle(&ch, "idle", 2.5, &stance, |p, ph| idle_body(&trunk, p, ph))?,
        animate::cycle(&ch, &walk, |p, ph| gait_body(&trunk, &WALK, p, ph))?,
        animate::cycle(&ch, &trot, |p, ph| gait_body(&trunk, &TROT, p, ph))?,
    ];
    let (meshes, materials) = meshes(&rest, &trunk, &leg_joints);
    Ok(rig::assemble(Parts {
        skeleton: &skeleton,
        legs: &legs,
        clips,
        meshes,
        materials,
    }))
}

/// Orange body; dark paws (second material).
fn meshes(rest: &Poser, t: &Trunk, legs: &[LegJoints; 4]) -> (Vec<Mesh>, Vec<Material>) {
    let at = |j: JointIndex| rest.model(j).0;
    let mut body = MeshBuilder::new("quadruped body");
    let mut paws = MeshBuilder::new("quadruped paws");
    body.segment(
        t.pelvis,
        at(t.pelvis) - Vec3::new(0.0, 0.0, 0.06),
        at(t.spine),
        Vec2::new(0.1, 0.1),
        Vec2::new(0.11, 0.11),
    );
    body.segment(
        t.spine,
        at(t.spine),
        at(t.chest),
        Vec2::new(0.11, 0.11),
        Vec2::new(0.12, 0.13),
    );
    body.segment(
        t.chest,
        at(t.chest),
        at(t.neck),
        Vec2::new(0.12, 0.13),
        Vec2::new(0.07, 0.07),
    );
    body.segment(
        t.neck,
        at(t.neck),
        at(t.head),
        Vec2::splat(0.06),
        Vec2::splat(0.055),
    );
    let head = at(t.head);
    body.block(
        t.head,
        head + Vec3::new(-0.065, -0.06, -0.06),
        head + Vec3::new(0.065, 0.07, 0.08),
    );
    body.block(
        t.head,
        head + Vec3::new(-0.035, -0.06, 0.08),
        head + Vec3::new(0.035, 0.01, 0.18),
    );
    let tail_end = at(t.tail[2]) + Vec3::new(0.0, 0.0, -0.1);
    for (i, &j) in t.tail.iter().enumerate() {
        let next = t.tail.get(i + 1).map_or(tail_end, |&n| at(n));
        body.segment(
            j,
            at(j),
            next,
            Vec2::splat(0.025 - 0.005 * i as f32),
            Vec2::splat(0.02 - 0.005 * i as f32),
        );
    }
    for &[hip, knee, hock, paw, toe] in legs {
        body.segment(
            hip,
            at(hip),
            at(knee),
            Vec2::splat(0.045),
            Vec2::splat(0.035),
        );
        body.segment(
            knee,
            at(knee),
            at(hock),
            Vec2::splat(0.03),
            Vec2::splat(0.022),
        );
        body.segment(
            hock,
            at(hock),
            at(paw),
            Vec2::splat(0.02),
            Vec2::splat(0.018),
        );
        // Back of the pad to the toe joint on the paw, front of the pad on
        // the toe: their undersides are at the marker height.
        let (a, b) = (at(paw), at(toe));
        let w = PAW_WIDTH / 2.0;
        paws.block(
            paw,
            Vec3::new(a.x - w, 0.0, a.z + HEEL.z),
            Vec3::new(a.x + w, a.y + 0.015, b.z),
        );
        paws.block(
            toe,
            Vec3::new(b.x - w, 0.0, b.z),
            Vec3::new(b.x + w, b.y + 0.012, b.z + TIP.z),
        );
    }
    let materials = vec![
        Material {
            name: Some("quadruped orange".into()),
            base_color: [0.9, 0.48, 0.15, 1.0],
            base_color_texture: None,
        },
        Material {
            name: Some("quadruped paws".into()),
            base_color: [0.3, 0.16, 0.07, 1.0],
            base_color_texture: None,
        },
    ];
    (vec![body.finish(0), paws.finish(1)], materials)
}
