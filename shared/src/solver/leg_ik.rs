//! Step 7 (SPEC 4.4, 4.5): one leg's IK towards its ankle goal, within the
//! displacement cap, keeping the animated knee plane (two segments) or
//! proportions (more), the foot turned to the ground.

use super::{
    locomotion::Locomotion,
    reach::{depth_below_ground, GUARD_MAX, MAX_EXTENSION},
    state::{Character, LegPhase},
};
use crate::{
    ik::{cap_displacement, solve_chain, solve_two_bone_sided, TwoBone},
    terrain::Ground,
};
use glam::{Affine3A, Quat, Vec3};

/// A solved leg tip this far (leg lengths) from its target has failed to
/// reach it (0.2 %: 1.8 mm on a 0.9 m leg).
const REACH_TOLERANCE: f32 = 0.002;
/// Fastest a knee moves (leg lengths per second) turning round to the
/// side the clip bends it (`ik::two_bone::KneeSide`).
pub(super) const KNEE_SWING_SPEED: f32 = 6.0;

/// Where the character stands this tick, for the leg solves.
#[derive(Clone, Copy)]
pub(super) struct Placement<'g> {
    /// World → character space (after hip lowering).
    pub(super) to_char: Affine3A,
    pub(super) up: Vec3,
    /// The orientation the game gave, and the body's (hugged, leaned).
    pub(super) orientation: Quat,
    pub(super) body: Quat,
    /// The ground, and how far above a foot end to probe it from.
    pub(super) ground: &'g dyn Ground,
    pub(super) probe: f32,
    /// How far a knee may move this tick turning round to the side the
    /// clip bends it.
    pub(super) knee_move: f32,
}

/// Step 7 for leg `l`: solves its chain towards `Character::ankle_goal`
/// (capped, or tucked in for a swing out of reach), writes the chain's and
/// the foot's local rotations into `Character::pose`, and records whether
/// the leg reached.
pub(super) fn solve_leg(
    loco: &Locomotion,
    ch: &mut Character,
    l: usize,
    leg: &crate::Leg,
    at: &Placement,
) {
    let Placement {
        to_char,
        up: up_world,
        orientation,
        body,
        ground: terrain,
        probe,
        knee_move,
    } = *at;
    let sk = &loco.model.skeleton;
    let ms = &ch.animated_space;
    let mut view = ch.legs[l];
    let ankle_m = ms.get(leg.ankle as usize);
    let foot = ch.foot_ends[l];
    let ankle = foot.ankle;
    let tilt = (body.inverse() * ch.foot_turn[l] * orientation * ch.foot_pitch[l]).normalize();
    let wanted = to_char.transform_point3(ch.ankle_goal[l]);
    // The cap (SPEC 4.5) limits what the IK adds to the animation, not
    // the terrain under it: measure from the animated ankle carried to
    // the level of the ground the foot is on (or between, in flight), so
    // a foot may follow a flight of stairs but not be wrenched sideways.
    let ground = match view.phase {
        LegPhase::Flight => view.previous.heel.lerp(view.next.heel, view.progress),
        _ => view.footprint.heel,
    };
    let up_c = to_char.transform_vector3(up_world).normalize_or(Vec3::Y);
    let level = to_char.transform_point3(ground).dot(up_c);
    // (Where the body already leans or hugs the ground, the animated
    // ankle itself may be the nearer reference: take the nearer.)
    let carried = ankle + up_c * level;
    let reference = if wanted.distance(ankle) <= wanted.distance(carried) {
        ankle
    } else {
        carried
    };
    // A foot in the air is not capped: it has no ground to be wrenched
    // towards, only the step path, and a capped swing would jump to its
    // footprint at touch-down (out-of-reach swings tuck in below).
    let target = if view.phase == LegPhase::Flight {
        wanted
    } else {
        cap_displacement(reference, wanted, loco.params.max_ik_adjustment)
    };
    // Held back by the displacement cap: the foot is not where the ground
    // wants it.
    let capped = (target - wanted).length() > 1e-4 * (1.0 + wanted.length());
    // A foot rolling off its footprint, or planted behind the body, that
    // the cap would hold back (the body has gone on further than the
    // clip's push-off stretches) lets go now, before it is dragged: its
    // swing starts from the footprint (where the foot is this tick), over
    // the rest of the swing. (One the leg cannot reach for other reasons
    // lets go on the next tick, in `footprints`.)
    let (target, capped) = if capped
        && ch.may_let_go[l]
        && view.phase != LegPhase::Flight
        && ch.cycling[l]
        && !view.parked
        && !ch.released[l]
    {
        ch.released[l] = true;
        ch.step_start[l] = view.cycle;
        view.previous = view.footprint;
        view.phase = LegPhase::Flight;
        view.progress = 0.0;
        ch.legs[l] = view;
        (wanted, false)
    } else {
        (target, capped)
    };
    // Pulled back towards the animation, the foot may be pulled into the
    // ground (the animated ankle carried to the footprint's level is below
    // a foot that rolls up onto its toe): keep both ends out of it, as the
    // goal was kept (the guard in `reach`).
    let target = if capped {
        let from_char = to_char.inverse();
        let ends = [foot.heel, foot.toe]
            .map(|end| from_char.transform_point3(target + tilt * (end - ankle)));
        let sink = depth_below_ground(terrain, ends, up_world, probe);
        target + up_c * sink.clamp(0.0, GUARD_MAX * loco.leg_length)
    } else {
        target
    };

    // Chain IK: deltas D_i (pre-multiplied onto each chain joint's global
    // rotation, totals including the parents' turns).
    let m = leg.chain.len();
    for (i, &j) in leg.chain.iter().enumerate() {
        ch.chain_pos[i] = ms.get(j as usize).transform_point3(Vec3::ZERO);
        ch.chain_ori[i] = crate::math::rotation_of(ms.get(j as usize));
    }
    let tip_target = if leg.separate_foot() {
        // The chain's tip carries the foot as animated: keep its offset.
        let tip = ch.chain_pos[m - 1];
        target + (tip - ankle)
    } else {
        target
    };
    // A foot in the air has no ground to reach: where the straight path
    // between two footprints leaves the leg's reach (a tight turn, a long
    // step), the swing tucks in towards the hip instead of reaching for
    // it. A swing the clip itself holds straighter than that keeps the
    // clip's extension, to straight: near straight a knee's angle changes
    // fast with the leg's length, and tucked to 0.994 of its length,
    // RobotExpressive's Walking swing, reaching forward at 0.998 and
    // more, had its knee bent up to 12° more than the clip's.
    let (tip_target, target) = if view.phase == LegPhase::Flight {
        let hip = ch.chain_pos[0];
        let full: f32 = ch.chain_pos[..m]
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .sum();
        let animated = ch.chain_pos[m - 1].distance(hip);
        let reach = (full * MAX_EXTENSION * 0.995).max(animated.min(full));
        let tucked = hip + (tip_target - hip).clamp_length_max(reach);
        (tucked, target + (tucked - tip_target))
    } else {
        (tip_target, target)
    };
    let clamped = if m == 3 {
        let s = solve_two_bone_sided(
            &TwoBone {
                hip: ch.chain_pos[0],
                knee: ch.chain_pos[1],
                ankle: ch.chain_pos[2],
            },
            tip_target,
            ch.chain_pos[1] + loco.knee_directions[l] * loco.leg_length,
            &mut ch.knee_side[l],
            knee_move,
        );
        ch.chain_rot[0] = s.hip;
        ch.chain_rot[1] = s.knee * s.hip;
        s.clamped
    } else {
        solve_chain(&ch.chain_pos[..m], tip_target, &mut ch.chain_rot[..m - 1]).clamped
    };
    // Write local rotations: local' = parent'⁻¹ · D · global, where a
    // joint's new global is its old one carried by the turn of the chain
    // segment it hangs from. (The parent of a chain joint need not be the
    // previous chain joint: rigs have twist and helper joints between.)
    ch.chain_new[0] = ch.chain_pos[0];
    for i in 1..m {
        let d = ch.chain_rot[(i - 1).min(m - 2)];
        ch.chain_new[i] = ch.chain_new[i - 1] + d * (ch.chain_pos[i] - ch.chain_pos[i - 1]);
    }
    // Capped, or out of reach: the solved tip misses its target by more
    // than a hair (a leg the clip itself holds straight is solved to just
    // short of straight, which is not a miss).
    let miss = ch.chain_new[m - 1].distance(tip_target);
    ch.legs[l].reach_failed = capped || (clamped && miss > REACH_TOLERANCE * loco.leg_length);
    // A joint's new global rotation: its animated one turned by the
    // chain segment that carries it. (The turn is about a point, which
    // moves translations, not rotations, so the rotations need no
    // matrices: the chain joints' animated rotations are taken from their
    // matrices once, in `chain_ori`, and reused as the next joint's
    // parent.)
    let turned = |ch: &Character, j: u16| -> Quat {
        let (k, old) = match leg.chain.iter().position(|&c| c == j) {
            Some(i) => (Some(i), ch.chain_ori[i]),
            None => (
                carrier(sk, &leg.chain, j),
                crate::math::rotation_of(ms.get(j as usize)),
            ),
        };
        match k {
            Some(k) => (ch.chain_rot[k.min(m - 2)] * old).normalize(),
            None => old,
        }
    };
    let parent_turned =
        |ch: &Character, j: u16| sk.parent(j).map_or(Quat::IDENTITY, |p| turned(ch, p));
    for (i, &j) in leg.chain.iter().enumerate().take(m - 1) {
        let new = (ch.chain_rot[i] * ch.chain_ori[i]).normalize();
        let parent = parent_turned(ch, j);
        ch.pose[j as usize].rotation = (parent.inverse() * new).normalize();
    }
    // The foot: its animated orientation turned by the tilt.
    let foot_new = (tilt * crate::math::rotation_of(ankle_m)).normalize();
    let parent = parent_turned(ch, leg.ankle);
    ch.pose[leg.ankle as usize].rotation = (parent.inverse() * foot_new).normalize();
    if leg.separate_foot() {
        // Its position too, through the full matrix of its parent carried
        // by the chain.
        let p = sk.parent(leg.ankle).map_or(Affine3A::IDENTITY, |p| {
            let old = *ms.get(p as usize);
            match carrier(sk, &leg.chain, p) {
                Some(k) => {
                    let d = ch.chain_rot[k.min(m - 2)];
                    Affine3A::from_translation(ch.chain_new[k])
                        * Affine3A::from_quat(d)
                        * Affine3A::from_translation(-ch.chain_pos[k])
                        * old
                }
                None => old,
            }
        });
        ch.pose[leg.ankle as usize].translation = p.inverse().transform_point3(target);
    }
}

/// The index in `chain` of the deepest chain joint among `j` and its
/// ancestors: the segment whose IK turn carries `j` along.
pub(super) fn carrier(sk: &crate::Skeleton, chain: &[u16], j: u16) -> Option<usize> {
    let mut at = Some(j);
    while let Some(x) = at {
        if let Some(i) = chain.iter().position(|&c| c == x) {
            return Some(i);
        }
        at = sk.parent(x);
    }
    None
}
