//! Step 6 (SPEC 4.5): where each ankle must go (its foot base on its
//! target, the foot turned to the ground and kept out of it), and the hips
//! lowered where a leg cannot reach.

use super::{
    foot_base::{animated_base, pitched_base},
    frame::Frame,
    locomotion::Locomotion,
    state::{Character, LegPhase},
    tick::TickContext,
};
use crate::{
    ik::{hip_lowering, Reach},
    terrain::{Ground, Ray},
};
use glam::{Affine3A, Quat, Vec3};

/// Most the ground guard raises a foot, in leg lengths.
pub(super) const GUARD_MAX: f32 = 0.1;
/// Time constant (s) with which lowered hips come back up.
const LOWERING_RELAX: f32 = 0.15;
/// A leg may not straighten beyond this fraction of its length, unless
/// the clip holds it straighter (see `lower_hips`).
pub(super) const MAX_EXTENSION: f32 = 0.999;

/// Step 6: every leg's ankle goal (`Character::ankle_goal`), and the body
/// lowered (`Character::lowering`, the root) so each leg can reach its
/// own, given the body's orientation and root from step 5. Returns the
/// root's transform.
pub(super) fn lower_hips(
    loco: &Locomotion,
    ch: &mut Character,
    cx: &TickContext,
    body: Quat,
    origin: Vec3,
) -> Affine3A {
    let Frame {
        dt,
        orientation,
        up,
        ..
    } = cx.frame;
    let TickContext { ground, gp, .. } = *cx;
    let root = Affine3A::from_rotation_translation(body, origin);
    let mut lowering = 0.0f32;
    let mut reach = [Reach {
        hip: Vec3::ZERO,
        target: Vec3::ZERO,
        length: 0.0,
    }; 1];
    for (l, leg) in loco.rig.legs.iter().enumerate() {
        let ms = &ch.animated_space;
        let foot = ch.foot_ends[l];
        let ankle = foot.ankle;
        // The hip and the chain's tip as animated (character space).
        let hip_ms = ms.get(leg.hip as usize).transform_point3(Vec3::ZERO);
        let tip_ms = ms
            .get(leg.chain[leg.chain.len() - 1] as usize)
            .transform_point3(Vec3::ZERO);
        let hip = root.transform_point3(hip_ms);
        // Where the ankle must go (world): the foot base on its target,
        // the foot turned to the ground about it.
        let turn = ch.foot_turn[l];
        // A rolling foot goes on its footprint as turned out of the floor
        // (the end it rolls on stays put); a swinging one's path is the
        // clip's base, and its turn is in the clearance.
        let pitch = ch.foot_pitch[l];
        let base = if ch.legs[l].phase == LegPhase::Lifting {
            pitched_base(&foot, leg, ch.leg_foot[l], pitch)
        } else {
            animated_base(&foot, leg, ch.leg_foot[l])
        };
        let goal = ch.legs[l].base_target + turn * (orientation * (ankle - base));
        // Last guard: neither end of the foot below the ground. Clips often
        // roll the foot about a point behind the toe tip, pushing the tip
        // through the floor as the heel rises; the foot is raised instead
        // (by no more than a tenth of a leg: a toe touching a riser is not
        // lifted onto the step).
        let ends =
            [foot.heel, foot.toe].map(|end| goal + turn * (orientation * (pitch * (end - ankle))));
        let sink = depth_below_ground(ground, ends, up, gp.max_step_height.max(1e-4));
        let goal = goal + up * sink.clamp(0.0, GUARD_MAX * loco.leg_length);
        ch.ankle_goal[l] = goal;
        let length = ch.chain_length[l];
        // A separate foot effector rides at its animated offset from the
        // chain's tip (see `solve_leg`): the chain must reach the tip.
        let tip_goal = if leg.separate_foot() {
            goal + root.transform_vector3(tip_ms - ankle)
        } else {
            goal
        };
        // A leg reaches as far as the clip stretches it: the reserve that
        // keeps a solved knee off straight is not asked of a leg the
        // animator holds straighter (the Fox's Walk swings its front legs
        // at 0.9999 of their length; held to 0.999, the body was lowered
        // for them through every early swing, and a knee that near
        // straight bends 4° for that tenth of a percent).
        reach[0] = Reach {
            hip,
            target: tip_goal,
            length: (length * MAX_EXTENSION).max(tip_ms.distance(hip_ms)),
        };
        // Any leg that cannot reach pulls the body down (SPEC 4.5).
        let cap = loco.params.max_ik_adjustment;
        lowering = lowering.max(hip_lowering(&reach, up, cap));
    }
    // The whole body goes down at once when a leg needs it, and comes
    // back up smoothly (never a pop upwards when a foot lets go).
    let relax = if dt > 0.0 {
        (-dt / LOWERING_RELAX).exp()
    } else {
        1.0
    };
    let lowering = lowering.max(ch.lowering * relax);
    ch.lowering = lowering;
    // The whole body goes down; the feet stay on their world targets.
    ch.root_position = origin - up * lowering;
    ch.root_orientation = body;
    Affine3A::from_rotation_translation(body, ch.root_position)
}

/// How deep (along `up`, ≥ 0) the deeper of a foot's two ends lies below
/// the ground found within `probe` above or below it: how far the foot
/// must rise to stand on it.
pub(super) fn depth_below_ground(
    ground: &dyn Ground,
    ends: [Vec3; 2],
    up: Vec3,
    probe: f32,
) -> f32 {
    ends.iter()
        .filter_map(|&p| {
            let hit = ground.raycast(&Ray::new(p + up * probe, -up, 2.0 * probe))?;
            Some((hit.point - p).dot(up))
        })
        .fold(0.0, f32::max)
}

/// A leg's length along its chain, hip to ankle (character space).
#[inline]
pub(super) fn chain_length(ms: &crate::ModelSpace, leg: &crate::Leg) -> f32 {
    leg.chain
        .windows(2)
        .map(|w| {
            ms.get(w[0] as usize)
                .translation
                .distance(ms.get(w[1] as usize).translation)
        })
        .sum()
}
