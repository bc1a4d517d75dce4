//! What the wire's unit tests share: a small deterministic generator
//! (splitmix64, so they need no crate and draw the same numbers
//! everywhere), a small skeleton and layout, and random states.

use super::{CharacterFrame, FootprintState, LegState};
use crate::{solver::LegPhase, wire::Layout, Joint, Skeleton, Transform};
use glam::{Quat, Vec3};

pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[-r, r)` per axis.
    pub fn vec3(&mut self, r: f32) -> Vec3 {
        Vec3::new(self.unit(), self.unit(), self.unit()) * (2.0 * r) - Vec3::splat(r)
    }

    /// Uniform over rotations (Shoemake's method).
    pub fn quat(&mut self) -> Quat {
        let (u1, u2, u3) = (self.unit(), self.unit(), self.unit());
        let tau = std::f32::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        Quat::from_xyzw(
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
            b * (tau * u3).cos(),
        )
    }
}

/// A small skeleton: an armature scaled by `scale` (0.01 as Blender
/// exports do, or 1), hips, and two legs of two joints each.
pub fn skeleton(scale: f32) -> Skeleton {
    let j = |name: &str, parent: Option<u16>, t: Vec3, s: f32| Joint {
        name: name.into(),
        parent,
        rest: Transform {
            translation: t,
            rotation: Quat::from_rotation_y(0.1),
            scale: Vec3::splat(s),
        },
    };
    Skeleton::new(vec![
        j("armature", None, Vec3::ZERO, scale),
        j("hips", Some(0), Vec3::new(0.0, 1.0, 0.0) / scale, 1.0),
        j("leg.l", Some(1), Vec3::new(0.1, -0.1, 0.0) / scale, 1.0),
        j("shin.l", Some(2), Vec3::new(0.0, -0.45, 0.0) / scale, 1.0),
        j("leg.r", Some(1), Vec3::new(-0.1, -0.1, 0.0) / scale, 1.0),
        j("shin.r", Some(4), Vec3::new(0.0, -0.45, 0.0) / scale, 1.0),
    ])
    .unwrap()
}

/// Two legs, three motions, a 0.9-unit leg: the layout most unit tests use.
pub fn layout() -> Layout {
    Layout::from_parts(&skeleton(0.01), 2, 3, 0.9 / 4096.0).unwrap()
}

fn footprint(rng: &mut Rng, near: Vec3) -> FootprintState {
    let heel = near + rng.vec3(1.0);
    FootprintState {
        heel,
        toe: heel + rng.vec3(0.2),
        normal: (Vec3::Y + rng.vec3(0.3)).normalize(),
    }
}

/// Any state of a `layout` character somewhere within 50 units of the
/// origin: joints turned anyhow, half the translations at rest.
pub fn random_frame(layout: &Layout, rng: &mut Rng) -> CharacterFrame {
    let n = layout.joints as usize;
    let root = rng.vec3(50.0);
    let phases = [
        LegPhase::Planted,
        LegPhase::Lifting,
        LegPhase::Flight,
        LegPhase::Landing,
    ];
    CharacterFrame {
        root_position: root,
        root_orientation: rng.quat(),
        rotations: (0..n).map(|_| rng.quat()).collect(),
        translations: (0..n)
            .map(|j| {
                let rest = layout.rest_translations()[j];
                if rng.next() % 2 == 0 {
                    rest
                } else {
                    rest + rng.vec3(0.1 * layout.translation_quantum(j) / layout.unit)
                }
            })
            .collect(),
        phase: rng.unit(),
        cycle_duration: 0.5 + 1.5 * rng.unit(),
        weights: (0..layout.motions).map(|_| rng.unit()).collect(),
        legs: (0..layout.legs)
            .map(|_| LegState {
                phase: phases[(rng.next() % 4) as usize],
                cycle: rng.unit(),
                footprint: footprint(rng, root),
                next: footprint(rng, root),
            })
            .collect(),
    }
}

/// `f` a tick later, roughly as a walking character changes: the root
/// moves a few centimetres, joints turn by up to `turn` radians, the
/// phase advances, sometimes a leg lands.
pub fn step(f: &CharacterFrame, rng: &mut Rng, turn: f32) -> CharacterFrame {
    let mut g = f.clone();
    g.root_position += rng.vec3(0.03);
    g.root_orientation =
        (Quat::from_rotation_y(turn * 0.1 * rng.unit()) * g.root_orientation).normalize();
    for (k, r) in g.rotations.iter_mut().enumerate() {
        if k % 3 != 2 {
            *r = (Quat::from_axis_angle(rng.vec3(1.0).normalize_or(Vec3::X), turn * rng.unit())
                * *r)
                .normalize();
        }
    }
    // The hips bob (their locals are in the armature's centimetres).
    g.translations[1] += rng.vec3(1.0);
    g.phase = (g.phase + 1.0 / 60.0) % 1.0;
    for l in &mut g.legs {
        l.cycle = (l.cycle + 1.0 / 60.0) % 1.0;
        match rng.next() % 10 {
            0 => l.footprint = l.next,
            1 => l.next = footprint(rng, g.root_position),
            2 => l.phase = LegPhase::Flight,
            _ => l.next.heel += rng.vec3(0.005),
        }
    }
    g
}
