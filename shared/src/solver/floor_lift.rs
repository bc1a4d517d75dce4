//! Step 4b, first: a swinging foot the clip dips under its own floor is
//! lifted out of it by turning every joint of its leg a little
//! ([`crate::ik::least_turn_lift`]), in the animated pose itself, so the
//! stages after it (the foot's turn out of the floor, the clearance, the
//! ankle goal, the leg solve) work from a clip whose foot clears its
//! floor.
//!
//! Why not turn the foot alone about its ankle, or raise the ankle: the
//! Fox's Walk curls its front paws' toes 0.04 leg lengths under its floor
//! early in the swing, the paw hanging nearly straight down; turned about
//! its wrist the paw went 27–37° off the clip, raised it bent the nearly
//! straight foreleg at the elbow by 30°. Every joint from the hip down
//! can help, each in proportion to its lever, and the hip's is long when
//! the leg slants back.

use super::{
    foot_base::{animated_base, FootEnds},
    locomotion::Locomotion,
    state::Character,
};
use glam::{Affine3A, Quat, Vec3};

/// Most linearised steps of the lift (each takes what the one before
/// left; two are enough for a slanting leg).
pub(super) const STEPS: usize = 4;
/// Share of the lift the steps may miss by and still count.
const TOLERANCE: f32 = 0.05;
/// Least lever (leg lengths) the leg's joints must have on the foot's
/// end, together, for turning them to lift it.
const MIN_LEVER: f32 = 0.01;

/// Lifts leg `l`'s animated foot so its lower end rises by `share` of its
/// depth under the clip's floor, turning the joints of its chain (hip to
/// ankle) in `Character::animated_space`, and takes its foot ends again.
/// Returns how far its foot base moved (character space; `foot` is the
/// stance heel → toe vector its base is measured by), or `None`, leaving
/// the pose as it was, where the turns cannot get there, and the caller
/// turns the foot about its ankle instead: no lever (the leg straight
/// above the end), or a lift the linearisation does not reach within
/// [`STEPS`] (a leg folded with its foot hanging straight down), or that
/// pushes the other end under.
/// Also `None` for a foot the chain does not carry (a separate joint the
/// leg solve places itself, as RobotExpressive's): tried there, with the
/// foot carried by the chain's tip, its flat_native fidelity went from
/// 0.965° to 1.037° (not traced further).
pub(super) fn lift_out_of_floor(
    loco: &Locomotion,
    ch: &mut Character,
    l: usize,
    share: f32,
    foot: Vec3,
) -> Option<Vec3> {
    let leg = &loco.rig.legs[l];
    let floor = loco.rig.ground_height;
    let ends = ch.foot_ends[l];
    let depth = floor - ends.heel.y.min(ends.toe.y);
    let want = share * depth;
    if want.is_nan() || want <= 0.0 {
        return Some(Vec3::ZERO);
    }
    if leg.separate_foot() {
        return None;
    }
    let m = leg.chain.len();
    // The chain's joints (the last is the ankle), then the heel and toe.
    let (heel, toe) = (m, m + 1);
    let low = if ends.heel.y < ends.toe.y { heel } else { toe };
    let high = heel + toe - low;
    let points = &mut ch.lift_points[..m + 2];
    for (p, &j) in points.iter_mut().zip(&leg.chain) {
        *p = ch.animated_space.get(j as usize).translation.into();
    }
    points[heel] = ends.heel;
    points[toe] = ends.toe;
    let (start, other) = (points[low].y, points[high].y);
    let mut steps = 0;
    while steps < STEPS {
        // (What is left may be negative: a step overshoots where the
        // lever grows as it turns, and the next takes it back.)
        let left = start + want - points[low].y;
        if left.abs() <= TOLERANCE * want {
            break;
        }
        let turns = &mut ch.lift_turns[steps * m..(steps + 1) * m];
        if !crate::ik::least_turn_lift(
            &points[..m],
            points[low],
            Vec3::Y,
            left,
            MIN_LEVER * loco.leg_length,
            turns,
        ) {
            return None;
        }
        crate::ik::lift::turn_down_chain(points, turns);
        steps += 1;
    }
    let rise = points[low].y - start;
    let kept_out = points[high].y >= other.min(floor) - TOLERANCE * want;
    if (rise - want).abs() > TOLERANCE * want || !kept_out {
        return None;
    }

    // The same turns on the pose: each turns every joint its chain joint
    // carries.
    for step in ch.lift_turns[..steps * m].chunks_exact(m) {
        for (k, turn) in step.iter().enumerate() {
            let pivot = Vec3::from(ch.animated_space.get(leg.chain[k] as usize).translation);
            let about = Affine3A::from_translation(pivot)
                * Affine3A::from_quat(Quat::from_scaled_axis(*turn))
                * Affine3A::from_translation(-pivot);
            for &(j, c) in &loco.carried[l] {
                if c as usize >= k {
                    let moved = about * *ch.animated_space.get(j as usize);
                    *ch.animated_space.get_mut(j as usize) = moved;
                }
            }
        }
    }
    let before = animated_base(&ends, leg, foot);
    ch.foot_ends[l] = FootEnds::of(&ch.animated_space, leg);
    Some(animated_base(&ch.foot_ends[l], leg, foot) - before)
}
