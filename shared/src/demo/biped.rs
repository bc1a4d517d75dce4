//! The biped: a humanoid about 1.8 m tall with 22 joints, its hips joint
//! 1.02 m up in the straight-legged rest pose and about 0.95 m in the
//! gaits. Legs are thigh–shin–foot–toe with a heel–toe roll; arms swing in
//! counter-phase and the pelvis bobs, sways and turns with the steps.
//!
//! Proportions follow common anthropometric tables (thigh and shank about
//! a quarter of the height each, ankle 8 cm up, foot 26 cm). The gait
//! numbers are ordinary adult values: walking 1.4 m/s at about 110 steps a
//! minute with 62 % stance, running 3.5 m/s at about 170 with 38 %.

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

/// Rest height of the hips joint: straight legs standing flat.
const HIPS_REST: f32 = 1.02;
/// Ankle joint height with the foot flat.
const ANKLE: f32 = 0.08;
/// Heel marker, relative to the ankle joint.
const HEEL: Vec3 = Vec3::new(0.0, -ANKLE, -0.06);
/// Toe (ball) joint, relative to the ankle joint.
const BALL: Vec3 = Vec3::new(0.0, -0.055, 0.13);
/// Toe-tip marker, relative to the toe joint.
const TIP: Vec3 = Vec3::new(0.0, -0.025, 0.07);
const FOOT_WIDTH: f32 = 0.09;
/// Arms hang slightly out from the torso.
const ARM_ABDUCTION: f32 = 0.12;

struct Arm {
    shoulder: JointIndex,
    upper: JointIndex,
    fore: JointIndex,
    hand: JointIndex,
}

/// Joints the upper-body motion drives.
struct Upper {
    hips: JointIndex,
    spine: JointIndex,
    chest: JointIndex,
    neck: JointIndex,
    head: JointIndex,
    arms: [Arm; 2],
}

fn skeleton() -> Result<(Skeleton, Upper, [[JointIndex; 4]; 2]), Error> {
    let mut b = RigBuilder::new("root");
    let hips = b.add("hips", 0, Vec3::new(0.0, HIPS_REST, 0.0));
    let spine = b.add("spine", hips, Vec3::new(0.0, 0.10, 0.0));
    let chest = b.add("chest", spine, Vec3::new(0.0, 0.17, 0.0));
    let neck = b.add("neck", chest, Vec3::new(0.0, 0.21, 0.0));
    let head = b.add("head", neck, Vec3::new(0.0, 0.09, 0.0));
    let arms = Side::BOTH.map(|side| {
        let s = side.suffix();
        let shoulder = b.add(
            format!("shoulder_{s}"),
            chest,
            side.mirror(Vec3::new(0.04, 0.17, 0.0)),
        );
        let upper = b.add(
            format!("upper_arm_{s}"),
            shoulder,
            side.mirror(Vec3::new(0.14, 0.0, 0.0)),
        );
        let fore = b.add(format!("forearm_{s}"), upper, Vec3::new(0.0, -0.28, 0.0));
        let hand = b.add(format!("hand_{s}"), fore, Vec3::new(0.0, -0.25, 0.0));
        Arm {
            shoulder,
            upper,
            fore,
            hand,
        }
    });
    let legs = Side::BOTH.map(|side| {
        let s = side.suffix();
        let thigh = b.add(
            format!("thigh_{s}"),
            hips,
            side.mirror(Vec3::new(0.09, -0.05, 0.0)),
        );
        let shin = b.add(format!("shin_{s}"), thigh, Vec3::new(0.0, -0.45, 0.0));
        let foot = b.add(
            format!("foot_{s}"),
            shin,
            Vec3::new(0.0, -(HIPS_REST - 0.05 - 0.45 - ANKLE), 0.0),
        );
        let toe = b.add(format!("toe_{s}"), foot, BALL);
        [thigh, shin, foot, toe]
    });
    let upper = Upper {
        hips,
        spine,
        chest,
        neck,
        head,
        arms,
    };
    Ok((b.build()?, upper, legs))
}

/// How the upper body moves in a gait; angles in radians, phases are
/// fractions of the cycle (0 = left heel strike).
struct Style {
    /// Mean height of the hips joint.
    height: f32,
    /// Vertical bob amplitude (two bobs per cycle) and the phase of the
    /// lowest point.
    bob: f32,
    bob_low: f32,
    /// Phase of the left leg's mid-stance: the pelvis sways towards it.
    stance_mid: f32,
    sway: f32,
    /// Pelvis turn: the leading leg's hip goes forward.
    yaw: f32,
    /// Pelvis list: the swing side drops.
    roll: f32,
    lean: f32,
    arm_swing: f32,
    elbow: f32,
    elbow_swing: f32,
}

const WALK: Style = Style {
    height: 0.955,
    bob: 0.03,
    bob_low: 0.03,
    stance_mid: 0.3,
    sway: 0.02,
    yaw: 0.09,
    roll: 0.05,
    lean: 0.04,
    arm_swing: 0.3,
    elbow: 0.25,
    elbow_swing: 0.2,
};

const RUN: Style = Style {
    height: 0.905,
    bob: 0.02,
    bob_low: 0.19,
    stance_mid: 0.19,
    sway: 0.008,
    yaw: 0.12,
    roll: 0.04,
    lean: 0.14,
    arm_swing: 0.55,
    elbow: 1.4,
    elbow_swing: 0.3,
};

/// Pelvis, spine, head and arms at cycle phase `phase`.
fn gait_body(u: &Upper, st: &Style, p: &mut Poser, phase: f32) {
    let wave = |k: f32, at: f32| (TAU * k * (phase - at)).cos();
    let y = st.height - st.bob * wave(2.0, st.bob_low);
    // Sway and list peak at the left mid-stance: cos(2π(φ − mid)).
    let toward_left = wave(1.0, st.stance_mid);
    p.set_translation(u.hips, Vec3::new(st.sway * toward_left, y, 0.0));
    // At the left heel strike (φ = 0) the left hip (+X) is forward: a
    // negative turn about +Y moves +X towards +Z.
    let yaw = -st.yaw * wave(1.0, 0.0);
    let roll = st.roll * toward_left;
    p.set_rotation(u.hips, Quat::from_euler(EulerRot::YXZ, yaw, st.lean, roll));
    // The shoulders turn against the pelvis; the head undoes both and the
    // lean, so the gaze stays level and forward.
    p.set_rotation(
        u.spine,
        Quat::from_euler(EulerRot::YXZ, -0.6 * yaw, 0.0, -0.6 * roll),
    );
    p.set_rotation(
        u.chest,
        Quat::from_euler(EulerRot::YXZ, -0.8 * yaw, 0.0, -0.3 * roll),
    );
    p.set_rotation(
        u.neck,
        Quat::from_euler(EulerRot::YXZ, 0.2 * yaw, -0.4 * st.lean, 0.0),
    );
    p.set_rotation(
        u.head,
        Quat::from_euler(EulerRot::YXZ, 0.2 * yaw, -0.6 * st.lean, -0.1 * roll),
    );
    for (arm, side) in u.arms.iter().zip(Side::BOTH) {
        // Positive = hand backwards. The left arm is back when the left leg
        // is forward (φ = 0).
        let back = side.sign() * wave(1.0, 0.0);
        pose_arm(
            p,
            arm,
            side,
            st.arm_swing * back,
            st.elbow + st.elbow_swing * 0.5 * (1.0 - back),
        );
    }
}

/// One arm: `swing` about +X (positive = backwards), elbow flexion forward.
fn pose_arm(p: &mut Poser, arm: &Arm, side: Side, swing: f32, elbow: f32) {
    p.set_rotation(
        arm.shoulder,
        Quat::from_rotation_z(side.sign() * 0.02 * swing.abs()),
    );
    p.set_rotation(
        arm.upper,
        Quat::from_rotation_z(side.sign() * ARM_ABDUCTION) * Quat::from_rotation_x(swing),
    );
    p.set_rotation(arm.fore, Quat::from_rotation_x(-elbow));
    p.set_rotation(arm.hand, Quat::from_rotation_x(-0.1 - 0.1 * elbow));
}

/// Standing: one breath per loop, a slow sway, the head looking around.
fn idle_body(u: &Upper, p: &mut Poser, phase: f32) {
    let (s, c) = (TAU * phase).sin_cos();
    let breath = (TAU * phase).sin();
    p.set_translation(
        u.hips,
        Vec3::new(
            0.012 * s,
            1.005 + 0.003 * (2.0 * TAU * phase).cos(),
            0.004 * c,
        ),
    );
    p.set_rotation(
        u.hips,
        Quat::from_euler(EulerRot::YXZ, 0.03 * c, 0.01, 0.02 * s),
    );
    p.set_rotation(
        u.spine,
        Quat::from_euler(EulerRot::YXZ, -0.02 * c, 0.01 * breath, -0.015 * s),
    );
    p.set_rotation(u.chest, Quat::from_rotation_x(-0.02 * breath));
    p.set_rotation(
        u.neck,
        Quat::from_rotation_y(0.05 * (TAU * phase + 0.7).sin()),
    );
    p.set_rotation(
        u.head,
        Quat::from_euler(
            EulerRot::YXZ,
            0.12 * (TAU * phase + 0.7).sin(),
            0.03 * (2.0 * TAU * phase).sin(),
            0.0,
        ),
    );
    for (arm, side) in u.arms.iter().zip(Side::BOTH) {
        pose_arm(p, arm, side, -0.04 * side.sign() * s, 0.15 + 0.02 * breath);
    }
}

fn leg_gait(side: Side, contact: Contact, shape: StepShape, x: f32, center_z: f32) -> LegGait {
    LegGait {
        offset: if side == Side::Left { 0.0 } else { 0.5 },
        contact,
        shape,
        x: side.sign() * x,
        center_z,
    }
}

fn walk_spec() -> CycleSpec<'static> {
    let contact = Contact {
        toe_strike: 0.08,
        heel_lift: 0.33,
        toe_lift: 0.62,
    };
    let shape = StepShape {
        strike_pitch: 17f32.to_radians(),
        lift_pitch: 55f32.to_radians(),
        height: 0.06,
        carry: 0.5,
        lean_sweep: 0.0,
        lean_flex: 0.0,
    };
    CycleSpec {
        name: "walk",
        period_s: 1.1,
        speed_mps: 1.4,
        legs: Side::BOTH
            .map(|s| leg_gait(s, contact, shape, 0.085, -0.09))
            .to_vec(),
    }
}

fn run_spec() -> CycleSpec<'static> {
    // A midfoot-ish landing: a short, flat roll.
    let contact = Contact {
        toe_strike: 0.04,
        heel_lift: 0.2,
        toe_lift: 0.38,
    };
    let shape = StepShape {
        strike_pitch: 8f32.to_radians(),
        lift_pitch: 50f32.to_radians(),
        height: 0.16,
        carry: 0.4,
        lean_sweep: 0.0,
        lean_flex: 0.0,
    };
    CycleSpec {
        name: "run",
        period_s: 0.7,
        speed_mps: 3.5,
        legs: Side::BOTH
            .map(|s| leg_gait(s, contact, shape, 0.07, -0.11))
            .to_vec(),
    }
}

pub(super) fn build(options: &DemoOptions) -> Result<Demo, Error> {
    let (skeleton, upper, leg_joints) = skeleton()?;
    let rest = Poser::new(&skeleton);
    let mut legs = Vec::new();
    for (joints, side) in leg_joints.iter().zip(Side::BOTH) {
        let ankle = rest.model(joints[2]).0;
        let markers = Markers {
            heel: ankle + HEEL,
            tip: ankle + BALL + TIP,
        };
        legs.push(LegRig::limb(
            &rest,
            side.word(),
            *joints,
            markers,
            Vec3::Z,
            FOOT_WIDTH,
        )?);
    }
    let ch = Character {
        name: "biped",
        skeleton: &skeleton,
        legs: &legs,
        root: 0,
        body: upper.hips,
        options,
    };
    let stance = Side::BOTH.map(|s| Vec3::new(s.sign() * 0.1, 0.0, HEEL.z));
    let clips = vec![
        animate::idle(&ch, "idle", 3.0, &stance, |p, ph| idle_body(&upper, p, ph))?,
        animate::cycle(&ch, &walk_spec(), |p, ph| gait_body(&upper, &WALK, p, ph))?,
        animate::cycle(&ch, &run_spec(), |p, ph| gait_body(&upper, &RUN, p, ph))?,
    ];
    let (meshes, materials) = meshes(&rest, &upper, &leg_joints);
    Ok(rig::assemble(Parts {
        skeleton: &skeleton,
        legs: &legs,
        clips,
        meshes,
        materials,
    }))
}

/// Blue body; darker hands and feet (the second material) so foot contact
/// is easy to see.
fn meshes(rest: &Poser, u: &Upper, legs: &[[JointIndex; 4]; 2]) -> (Vec<Mesh>, Vec<Material>) {
    let at = |j: JointIndex| rest.model(j).0;
    let mut body = MeshBuilder::new("biped body");
    let mut ends = MeshBuilder::new("biped hands and feet");
    let h = at(u.hips);
    body.block(
        u.hips,
        h + Vec3::new(-0.15, -0.1, -0.1),
        h + Vec3::new(0.15, 0.08, 0.1),
    );
    body.segment(
        u.spine,
        at(u.spine),
        at(u.chest),
        Vec2::new(0.14, 0.09),
        Vec2::new(0.15, 0.1),
    );
    body.segment(
        u.chest,
        at(u.chest),
        at(u.neck),
        Vec2::new(0.15, 0.1),
        Vec2::new(0.18, 0.1),
    );
    body.segment(
        u.neck,
        at(u.neck),
        at(u.head),
        Vec2::splat(0.045),
        Vec2::splat(0.045),
    );
    let head = at(u.head);
    body.block(
        u.head,
        head + Vec3::new(-0.08, 0.0, -0.1),
        head + Vec3::new(0.08, 0.22, 0.1),
    );
    for arm in &u.arms {
        body.segment(
            arm.shoulder,
            at(arm.shoulder),
            at(arm.upper),
            Vec2::splat(0.04),
            Vec2::splat(0.045),
        );
        body.segment(
            arm.upper,
            at(arm.upper),
            at(arm.fore),
            Vec2::splat(0.045),
            Vec2::splat(0.04),
        );
        body.segment(
            arm.fore,
            at(arm.fore),
            at(arm.hand),
            Vec2::splat(0.04),
            Vec2::splat(0.032),
        );
        let hand = at(arm.hand);
        ends.block(
            arm.hand,
            hand + Vec3::new(-0.02, -0.17, -0.045),
            hand + Vec3::new(0.02, 0.0, 0.045),
        );
    }
    for &[thigh, shin, foot, toe] in legs {
        body.segment(
            thigh,
            at(thigh),
            at(shin),
            Vec2::splat(0.075),
            Vec2::splat(0.055),
        );
        body.segment(
            shin,
            at(shin),
            at(foot),
            Vec2::splat(0.055),
            Vec2::splat(0.04),
        );
        // Heel marker to ball, skinned to the foot; ball to toe tip, to the
        // toe: their undersides are at the marker height.
        let (a, t) = (at(foot), at(toe));
        let w = FOOT_WIDTH / 2.0;
        ends.block(
            foot,
            Vec3::new(a.x - w, 0.0, a.z + HEEL.z),
            Vec3::new(a.x + w, ANKLE + 0.02, t.z),
        );
        ends.block(
            toe,
            Vec3::new(t.x - w, 0.0, t.z),
            Vec3::new(t.x + w, t.y + 0.015, t.z + TIP.z),
        );
    }
    let materials = vec![
        Material {
            name: Some("biped blue".into()),
            base_color: [0.22, 0.42, 0.85, 1.0],
            base_color_texture: None,
        },
        Material {
            name: Some("biped dark blue".into()),
            base_color: [0.1, 0.16, 0.38, 1.0],
            base_color_texture: None,
        },
    ];
    (vec![body.finish(0), ends.finish(1)], materials)
}
