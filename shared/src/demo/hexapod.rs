//! The hexapod: a flat body 0.12 m up with six insect legs (coxa, femur,
//! tibia, tip) reaching about 0.25 m out, splayed forward, sideways and
//! back; 26 joints. Feet are points: a small pad under each tip.
//!
//! Both gaits are alternating tripods, front-left + mid-right + hind-left
//! against the other three: a walk at 0.3 m/s with 60 % stance (a short
//! six-leg support between tripods) and a run at 0.7 m/s with 50 %.

use super::animate::{self, Character, CycleSpec, LegGait};
use super::gait::{Contact, StepShape};
use super::leg::LegRig;
use super::mesh::MeshBuilder;
use super::rig::{self, Parts, RigBuilder, Side};
use super::solve::Poser;
use super::{Demo, DemoOptions};
use crate::{skeleton::JointIndex, Error, Material, Mesh, Skeleton};
use glam::{EulerRot, Quat, Vec2, Vec3};
use std::f32::consts::TAU;

const BODY_HEIGHT: f32 = 0.12;
/// Tip joint height; the foot pad spans from the ground to twice this.
const PAD_HALF: f32 = 0.01;

/// Position along the body of a leg pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pair {
    Front,
    Mid,
    Hind,
}

impl Pair {
    fn word(self) -> &'static str {
        match self {
            Pair::Front => "front",
            Pair::Mid => "mid",
            Pair::Hind => "hind",
        }
    }

    /// Where the coxa sits along the body, and how far the leg is turned
    /// forward from straight out (radians).
    fn mount(self) -> (f32, f32) {
        match self {
            Pair::Front => (0.09, 0.6),
            Pair::Mid => (0.0, 0.0),
            Pair::Hind => (-0.09, -0.6),
        }
    }
}

/// Legs in report order; the tripod each belongs to (0 or 1) alternates
/// along a side and across the body.
const LEGS: [(Pair, Side, u8); 6] = [
    (Pair::Front, Side::Left, 0),
    (Pair::Mid, Side::Left, 1),
    (Pair::Hind, Side::Left, 0),
    (Pair::Front, Side::Right, 1),
    (Pair::Mid, Side::Right, 0),
    (Pair::Hind, Side::Right, 1),
];

fn leg_name(pair: Pair, side: Side) -> String {
    format!("{}_{}", pair.word(), side.word())
}

/// A leg: `[coxa, femur, tibia, tip]`.
type LegJoints = [JointIndex; 4];

fn skeleton() -> Result<(Skeleton, JointIndex, [LegJoints; 6]), Error> {
    let mut b = RigBuilder::new("root");
    let body = b.add("body", 0, Vec3::new(0.0, BODY_HEIGHT, 0.0));
    let legs = LEGS.map(|(pair, side, _)| {
        let (z, turn) = pair.mount();
        let out = side.mirror(Vec3::new(turn.cos(), 0.0, turn.sin()));
        let name = leg_name(pair, side);
        // Coxa out, femur up and out, tibia down to a tip just above the
        // ground: about 0.25 m from the body's centre line.
        let coxa = b.add(
            format!("{name}_coxa"),
            body,
            side.mirror(Vec3::new(0.07, 0.0, z)),
        );
        let femur = b.add(format!("{name}_femur"), coxa, out * 0.04);
        let tibia = b.add(format!("{name}_tibia"), femur, out * 0.07 + Vec3::Y * 0.04);
        let tip = b.add(
            format!("{name}_tip"),
            tibia,
            out * 0.07 - Vec3::Y * (BODY_HEIGHT + 0.04 - PAD_HALF),
        );
        [coxa, femur, tibia, tip]
    });
    Ok((b.build()?, body, legs))
}

/// Body motion: a bob per tripod change, a little roll and turn.
fn gait_body(body: JointIndex, bob: f32, p: &mut Poser, phase: f32) {
    let (s, c) = (TAU * phase).sin_cos();
    // Lowest in the middle of each tripod's support.
    let y = BODY_HEIGHT - bob * (2.0 * TAU * (phase - 0.25)).sin().abs();
    p.set_translation(body, Vec3::new(0.0, y, 0.0));
    p.set_rotation(
        body,
        Quat::from_euler(EulerRot::YXZ, 0.03 * c, 0.0, 0.02 * s),
    );
}

fn idle_body(body: JointIndex, p: &mut Poser, phase: f32) {
    let (s, c) = (TAU * phase).sin_cos();
    p.set_translation(
        body,
        Vec3::new(0.004 * c, BODY_HEIGHT + 0.005 * s, 0.003 * s),
    );
    p.set_rotation(
        body,
        Quat::from_euler(
            EulerRot::YXZ,
            0.05 * s,
            0.02 * c,
            0.015 * (2.0 * TAU * phase).sin(),
        ),
    );
}

fn cycle_spec(
    name: &'static str,
    period_s: f32,
    speed_mps: f32,
    duty: f32,
    height: f32,
    rest: &Poser,
    legs: &[LegJoints; 6],
) -> CycleSpec<'static> {
    let contact = Contact {
        toe_strike: 0.0,
        heel_lift: duty,
        toe_lift: duty,
    };
    let shape = StepShape {
        strike_pitch: 0.0,
        lift_pitch: 0.0,
        height,
        carry: 0.5,
        lean_sweep: 0.0,
        lean_flex: 0.0,
    };
    let legs = LEGS
        .iter()
        .zip(legs)
        .map(|(&(_, _, tripod), joints)| {
            let tip = rest.model(joints[3]).0;
            LegGait {
                offset: 0.5 * f32::from(tripod),
                contact,
                shape,
                x: tip.x,
                // Splayed legs step a little nearer the middle, where
                // they have the most reach along the body.
                center_z: 0.75 * tip.z,
            }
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
    let (skeleton, body, leg_joints) = skeleton()?;
    let rest = Poser::new(&skeleton);
    let mut legs = Vec::new();
    for (joints, &(pair, side, _)) in leg_joints.iter().zip(&LEGS) {
        legs.push(LegRig::insect(
            &rest,
            &leg_name(pair, side),
            *joints,
            2.0 * PAD_HALF,
        )?);
    }
    let ch = Character {
        name: "hexapod",
        skeleton: &skeleton,
        legs: &legs,
        root: 0,
        body,
        options,
    };
    let stance: Vec<Vec3> = leg_joints
        .iter()
        .map(|j| rest.model(j[3]).0.with_y(0.0))
        .collect();
    let walk = cycle_spec("walk", 1.0, 0.3, 0.6, 0.035, &rest, &leg_joints);
    let run = cycle_spec("run", 0.55, 0.7, 0.5, 0.045, &rest, &leg_joints);
    let clips = vec![
        animate::idle(&ch, "idle", 2.0, &stance, |p, ph| idle_body(body, p, ph))?,
        animate::cycle(&ch, &walk, |p, ph| gait_body(body, 0.004, p, ph))?,
        animate::cycle(&ch, &run, |p, ph| gait_body(body, 0.006, p, ph))?,
    ];
    let (meshes, materials) = meshes(&rest, body, &leg_joints);
    Ok(rig::assemble(Parts {
        skeleton: &skeleton,
        legs: &legs,
        clips,
        meshes,
        materials,
    }))
}

/// Green body and legs; darker pads (second material).
fn meshes(rest: &Poser, body: JointIndex, legs: &[LegJoints; 6]) -> (Vec<Mesh>, Vec<Material>) {
    let at = |j: JointIndex| rest.model(j).0;
    let mut shell = MeshBuilder::new("hexapod body");
    let mut pads = MeshBuilder::new("hexapod pads");
    let b = at(body);
    shell.block(
        body,
        b + Vec3::new(-0.085, -0.025, -0.15),
        b + Vec3::new(0.085, 0.03, 0.15),
    );
    shell.block(
        body,
        b + Vec3::new(-0.05, -0.015, 0.15),
        b + Vec3::new(0.05, 0.025, 0.21),
    );
    for &[coxa, femur, tibia, tip] in legs {
        shell.segment(
            coxa,
            at(coxa),
            at(femur),
            Vec2::splat(0.014),
            Vec2::splat(0.012),
        );
        shell.segment(
            femur,
            at(femur),
            at(tibia),
            Vec2::splat(0.011),
            Vec2::splat(0.009),
        );
        shell.segment(
            tibia,
            at(tibia),
            at(tip),
            Vec2::splat(0.009),
            Vec2::splat(0.004),
        );
        let t = at(tip);
        pads.block(
            tip,
            Vec3::new(t.x - PAD_HALF, 0.0, t.z - PAD_HALF),
            t + Vec3::splat(PAD_HALF),
        );
    }
    let materials = vec![
        Material {
            name: Some("hexapod green".into()),
            base_color: [0.28, 0.68, 0.3, 1.0],
            base_color_texture: None,
        },
        Material {
            name: Some("hexapod pads".into()),
            base_color: [0.1, 0.3, 0.12, 1.0],
            base_color_texture: None,
        },
    ];
    (vec![shell.finish(0), pads.finish(1)], materials)
}
