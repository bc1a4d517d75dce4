//! SPEC 2.8–2.11: slide, cycle distance and direction per leg, the
//! normalised step shape, and the analysis of a cycle played backwards.

use super::{ClipAnalysis, LegCycle};
use crate::math::{cyclic, flat};
use glam::Vec3;

/// Sample index at relative cycle time `t` from `stance`.
#[inline]
pub fn index_at(stance: usize, t: f32, n: usize) -> usize {
    (stance + (t * n as f32).round() as usize) % n
}

/// SPEC 2.8: the base's horizontal movement from strike to liftoff, the
/// distance per cycle it implies, and the travel direction (opposite to
/// the planted foot's motion).
pub fn slide(base: &[Vec3], stance: usize, liftoff: f32, strike: f32) -> (Vec3, f32, Vec3) {
    let n = base.len();
    let s = flat(base[index_at(stance, liftoff, n)] - base[index_at(stance, strike, n)]);
    let stance_fraction = cyclic(liftoff - strike).max(1.0 / n as f32);
    (s, s.length() / stance_fraction, -s.normalize_or_zero())
}

/// The ground speed under the planted foot, as distance per cycle and
/// direction of travel: the base's mean velocity over the interval where
/// it moves linearly (C2 → C1, relative times).
///
/// SPEC 2.8 divides the strike→liftoff slide by the stance fraction,
/// which is the same number whenever strike and liftoff lie inside the
/// linear phase (every clean cycle). Real animation often has no flat
/// planted phase at all (the fox's paws rise while they still move back
/// with the ground), so lift and strike fall before or after the linear
/// phase and the slide picks up swing motion; the linear phase itself is
/// what "the ground moving under the foot" means, and it is measured over
/// many samples, which averages capture noise out.
///
/// Where the animator's paws skate, no single leg sees the ground speed
/// and the legs disagree. The fox's Run is the example: while planted,
/// front_right's paw slides back at ~540 units per cycle flat and ~30 on
/// its toes, front_left's ~115 on its wrist and ~530 on its toes, the
/// hind paws ~300 and ~250. Measured over this linear phase the four
/// legs give 118, 446, 278 and 211. Averaging over the whole contact
/// instead (strike → liftoff, or weighted by nearness to the floor)
/// brings the run's legs within ±6–15 % of each other but takes the
/// walk's from ±9 % to ±30 % (hind_right's paw slips forward after
/// touching down and creeps in its band) and RobotExpressive's Walking
/// from 4.85 to ~3 m (its contact band includes the heel strike and the
/// roll, where the base slows), so no per-leg window is right for all:
/// each leg keeps this measure and the clip takes the mean. For the run
/// that mean (263) agrees within 2 % with the ground speed integrated
/// over the cycle from whichever paws are planted at each moment
/// (260–267).
pub fn ground_motion(
    base: &[Vec3],
    stance: usize,
    linear_start: f32,
    linear_end: f32,
) -> (f32, Vec3) {
    let n = base.len();
    let back = ((1.0 - linear_start) * n as f32).round() as usize;
    let fwd = (linear_end * n as f32).round() as usize;
    // The ends of the interval are trimmed by an eighth each: the search
    // that found them notices a change of velocity a few samples late,
    // so the last samples already belong to the swing.
    let span = back + fwd;
    let trim = span / 8;
    let steps = span.saturating_sub(2 * trim).max(1);
    let a = base[(stance + 2 * n - back + trim) % n];
    let b = base[(stance + 2 * n - back + trim + steps) % n];
    let d = flat(b - a);
    (d.length() * n as f32 / steps as f32, -d.normalize_or_zero())
}

/// SPEC 2.10: for every sample from stance, the base relative to a point
/// that moves backwards at cycle velocity, turned so the cycle direction
/// is +Z, with z divided by the cycle distance.
pub fn trajectory(
    base: &[Vec3],
    stance: usize,
    stance_position: Vec3,
    direction: Vec3,
    distance: f32,
) -> Vec<Vec3> {
    let n = base.len();
    let turn = crate::math::rotation_arc(direction.normalize_or(Vec3::Z), Vec3::Z);
    let dist = distance.max(1e-6);
    (0..n)
        .map(|k| {
            let t = k as f32 / n as f32;
            let reference = stance_position - direction * distance * t;
            let b = base[(stance + k) % n];
            let rel = flat(b - reference);
            let mut p = turn * rel;
            p.z /= dist;
            p.y = b.y;
            p
        })
        .collect()
}

/// SPEC 2.11: the analysis of `a`'s clip played in reverse, derived without
/// resampling: times mirrored (lift ↔ land, liftoff ↔ strike, postlift ↔
/// preland), directions negated, the step shape run backwards.
pub fn reversed(a: &ClipAnalysis) -> ClipAnalysis {
    let mirror = |t: f32| cyclic(1.0 - t);
    let legs = a
        .legs
        .iter()
        .map(|l| {
            let n = l.trajectory.len();
            // Backwards, sample k from stance is forward sample n - k; the
            // frame turns 180° about +Y and z counts the other way.
            let trajectory = (0..n)
                .map(|k| {
                    let p = l.trajectory[(n - k) % n];
                    Vec3::new(-p.x, p.y, 1.0 - p.z)
                })
                .collect();
            LegCycle {
                stance_time: mirror(l.stance_time),
                lift_time: 1.0 - l.land_time,
                liftoff_time: 1.0 - l.strike_time,
                strike_time: 1.0 - l.liftoff_time,
                land_time: 1.0 - l.lift_time,
                postlift_time: 1.0 - l.preland_time,
                preland_time: 1.0 - l.postlift_time,
                stance_position: l.stance_position,
                foot_direction: l.foot_direction,
                cycle_distance: l.cycle_distance,
                cycle_direction: -l.cycle_direction,
                slide: -l.slide,
                trajectory,
            }
        })
        .collect();
    let curves = a
        .curves
        .iter()
        .map(|c| {
            let rev = |v: &Vec<Vec3>| {
                let n = v.len();
                (0..n).map(|i| v[(n - i) % n]).collect()
            };
            let n = c.balance.len();
            super::sampling::LegCurves {
                heel: rev(&c.heel),
                toe: rev(&c.toe),
                base: rev(&c.base),
                balance: (0..n).map(|i| c.balance[(n - i) % n]).collect(),
            }
        })
        .collect();
    ClipAnalysis {
        name: format!("{} (backwards)", a.name),
        cycle_direction: -a.cycle_direction,
        root_motion: -a.root_motion,
        reversed: !a.reversed,
        legs,
        curves,
        surge: {
            let n = a.surge.len();
            (0..n).map(|i| a.surge[(n - i) % n]).collect()
        },
        reason: a.reason.clone(),
        ..a.clone()
    }
}
