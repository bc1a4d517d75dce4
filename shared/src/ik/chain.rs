//! IK for legs of three or more segments (digitigrade hind legs, insect
//! legs) that keeps the animated proportions between the segments.
//!
//! An iterative solver such as CCD or FABRIK reaches the target but
//! redistributes the bend freely, so a dog's hock ends up bent like a
//! knee. Here every joint keeps its animated bend *scaled by one common
//! factor*: bend the whole chain a little more or a little less, as the
//! animator shaped it, until the hip→ankle distance is right, then swing
//! the chain about the hip onto the target. The reach is monotonic in the
//! factor for the bends legs have until the chain folds over itself, so
//! the search walks a coarse grid of factors from straight (0) towards
//! more bent, stops at the first grid cell whose ends straddle the wanted
//! distance, and solves within that cell by regula falsi.
//!
//! This runs for every multi-segment leg every tick, so the search is
//! made cheap: each joint's bend (axis and angle) is taken apart once per
//! solve, and one evaluation of the reach then costs one `sin_cos`, one
//! quaternion product and one vector rotation per joint. On the coarse
//! grid (most of the evaluations) not even the `sin_cos`: the grid's
//! scales are evenly spaced, so each joint's turn at the next grid scale
//! is its turn at this one times a fixed step rotation (see `Grid`);
//! and within a grid cell, where the refinement evaluates, a turn is the
//! cell end's turn times a rotation by less than a sixteenth of a turn,
//! whose sine and cosine a short polynomial gives (see `small_turn`).

use glam::{Quat, Vec3, Vec4};

/// Where the tip ends up and whether the target was out of reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainSolution {
    pub tip: Vec3,
    pub clamped: bool,
}

/// Largest multiple of the animated bend the search will use.
const MAX_BEND_SCALE: f32 = 4.0;
/// Grid of the bend scale over `0..=MAX_BEND_SCALE` (steps of 1/8 of the
/// animated bend) on which the fold-over is looked for. The reach of a
/// leg-like chain turns far more slowly than that, so the first cell that
/// straddles the wanted distance lies before the fold-over and holds one
/// solution (a chain whose reach turned within one cell could fool this,
/// as it could any coarse scan).
const SCAN: usize = 32;
/// Most regula-falsi steps within the cell. The Illinois variant converges
/// superlinearly (typically 4–6 steps to float precision); the cap only
/// bounds the cost when rounding noise keeps it from meeting `TOLERANCE`.
const REFINE: usize = 24;
/// Stop refining when the reach is this close to the wanted distance,
/// relative to the chain's length: a few float ulps, which is all the
/// forward kinematics can resolve.
const TOLERANCE: f32 = 2.0 * f32::EPSILON;

/// Solves the chain `joints` (hip first, tip last; at least three points,
/// i.e. two segments) for `target`. Writes into `rotations[i]` (one per
/// segment, `joints.len() - 1`) the rotation to pre-multiply onto the
/// global rotation of the joint that starts segment `i`; all segments
/// keep their lengths. Allocation-free.
///
/// # Panics
/// If `rotations` is shorter than the number of segments (a caller bug).
pub fn solve_chain(joints: &[Vec3], target: Vec3, rotations: &mut [Quat]) -> ChainSolution {
    let m = joints.len().saturating_sub(1);
    let rotations = &mut rotations[..m];
    rotations.iter_mut().for_each(|r| *r = Quat::IDENTITY);
    let tip = joints.last().copied().unwrap_or(target);
    let unchanged = ChainSolution { tip, clamped: true };
    if m < 2 || !target.is_finite() || joints.iter().any(|p| !p.is_finite()) {
        return unchanged;
    }
    let hip = joints[0];
    let wanted = (target - hip).length();
    if wanted < 1e-9 {
        return unchanged;
    }
    // Each joint's animated bend (the arc from the previous segment's
    // direction to its own), as axis and angle. Until the final forward
    // kinematics overwrites them, `rotations[1..]` holds these (packed as
    // axis xyz, angle w, *not* rotations) so that the search needs no
    // storage of its own however long the chain.
    let mut length = (joints[1] - joints[0]).length();
    for i in 1..m {
        let prev = (joints[i] - joints[i - 1]).normalize_or_zero();
        let cur = (joints[i + 1] - joints[i]).normalize_or_zero();
        let (axis, angle) = crate::math::rotation_arc(prev, cur).to_axis_angle();
        rotations[i] = pack_bend(axis, angle);
        length += (joints[i + 1] - joints[i]).length();
    }
    let s = search(joints, wanted, length, rotations);
    let end = reach(joints, s.scale, rotations, true);
    // Swing the bent chain about the hip onto the target.
    let swing = crate::math::rotation_arc(
        (end - hip).normalize_or(Vec3::NEG_Y),
        (target - hip) / wanted,
    );
    rotations.iter_mut().for_each(|r| *r = swing * *r);
    ChainSolution {
        tip: hip + swing * (end - hip),
        clamped: s.clamped,
    }
}

/// The bend scale the chain is solved at, and whether the wanted distance
/// was out of reach (the scale then gives the nearest reachable one).
struct Scale {
    scale: f32,
    clamped: bool,
}

/// Finds the bend scale whose reach (tip to hip distance) is `wanted`,
/// given the bends packed in `bends[1..]`.
///
/// Straightest (scale 0) reaches farthest. Bending more shortens the reach
/// until a zig-zag chain starts to fold over itself, after which it grows
/// again, so the reach is not monotonic over the whole range. Walking the
/// grid from 0 and stopping at the first cell that straddles `wanted`
/// finds the solution on the monotonic branch, before any fold-over; most
/// targets are near the animated pose (scale 1), a third of the way along.
/// If no cell straddles it, the target is nearer the hip than the chain
/// can fold: use the grid scale of the shortest reach, the nearest it gets.
///
/// This gives what searching the whole grid for the shortest reach and
/// bisecting up to it gives (a test checks the two agree), in about a
/// quarter of the evaluations for typical targets; and where the reach
/// has several dips it takes the first solution rather than whichever the
/// bisection happened on.
fn search(joints: &[Vec3], wanted: f32, length: f32, bends: &mut [Quat]) -> Scale {
    let mut grid = Grid::new(bends);
    let far = (grid.reach(joints, bends, 0.0) - joints[0]).length();
    if wanted >= far {
        return Scale {
            scale: 0.0,
            clamped: wanted > far,
        };
    }
    let (mut lo, mut d_lo) = (0.0f32, far);
    let (mut near, mut fold) = (far, 0.0f32);
    for k in 1..=SCAN {
        let hi = MAX_BEND_SCALE * k as f32 / SCAN as f32;
        grid.advance();
        let d_hi = (grid.reach(joints, bends, 0.0) - joints[0]).length();
        if d_hi <= wanted {
            grid.settle(bends);
            return Scale {
                scale: refine(
                    &mut |s| (grid.reach(joints, bends, s - hi) - joints[0]).length(),
                    wanted,
                    length,
                    (lo, d_lo),
                    (hi, d_hi),
                ),
                clamped: false,
            };
        }
        if d_hi < near {
            (near, fold) = (d_hi, hi);
        }
        (lo, d_lo) = (hi, d_hi);
    }
    Scale {
        scale: fold,
        clamped: true,
    }
}

/// Joints (after the first) whose turns [`Grid`] steps by products; any
/// beyond (no leg has that many) are turned by `sin_cos` at each scale.
const GRID_JOINTS: usize = 8;

/// The joints' turns at the current scale of the coarse grid, walked from
/// scale 0 up in steps of `MAX_BEND_SCALE / SCAN`.
///
/// A joint's turn at scale `s` is the rotation about its bend axis by
/// `(s − 1)` times its bend angle; one grid step adds the same angle
/// every time, so the next turn is this one times a fixed step rotation
/// about the same axis: one quaternion product instead of a `sin_cos`.
/// Over the whole grid (32 steps) the products drift from the directly
/// computed turns by a few float ulps, which only ever moves which
/// grid cell a target on a cell boundary is refined in; the refinement
/// starts from turns computed directly ([`Grid::settle`]).
struct Grid {
    /// Scale of the current grid point, as a step count.
    k: usize,
    /// How many of `turn` and `step` are in use (the joints with a bend).
    n: usize,
    turn: [Quat; GRID_JOINTS],
    step: [Quat; GRID_JOINTS],
}

impl Grid {
    /// At scale 0 (straight), for the bends packed in `bends[1..]`.
    fn new(bends: &[Quat]) -> Self {
        let mut g = Grid {
            k: 0,
            n: bends.len().min(GRID_JOINTS),
            turn: [Quat::IDENTITY; GRID_JOINTS],
            step: [Quat::IDENTITY; GRID_JOINTS],
        };
        let h = MAX_BEND_SCALE / SCAN as f32;
        for (i, &b) in bends.iter().enumerate().skip(1).take(GRID_JOINTS - 1) {
            let (axis, angle) = unpack_bend(b);
            g.turn[i] = Quat::from_axis_angle(axis, -angle);
            g.step[i] = Quat::from_axis_angle(axis, angle * h);
        }
        g
    }

    /// On to the next grid scale.
    fn advance(&mut self) {
        self.k += 1;
        for (t, s) in self.turn[1..self.n].iter_mut().zip(&self.step[1..]) {
            *t *= *s;
        }
    }

    /// Recomputes the turns at the current grid scale directly, without
    /// the products' drift: the refinement measures from them, and its
    /// solution must be where [`reach`] (which the final pose comes from)
    /// puts the tip.
    fn settle(&mut self, bends: &[Quat]) {
        let s = MAX_BEND_SCALE * self.k as f32 / SCAN as f32;
        for (t, &b) in self.turn[1..self.n].iter_mut().zip(&bends[1..]) {
            let (axis, angle) = unpack_bend(b);
            *t = Quat::from_axis_angle(axis, angle * (s - 1.0));
        }
    }

    /// Where the tip ends up (as [`reach`]) at the current grid scale
    /// plus `ds`, which is 0 on the grid and within one grid step of it
    /// for the refinement in a cell.
    #[inline]
    fn reach(&self, joints: &[Vec3], bends: &[Quat], ds: f32) -> Vec3 {
        let mut acc = Quat::IDENTITY;
        let mut end = joints[1];
        // The grid's joints (all of them, on any leg), with the branch
        // out of the loop: this is the solver's innermost loop.
        let segments = joints[1..=bends.len()].windows(2);
        if ds == 0.0 {
            for (t, w) in self.turn[1..self.n].iter().zip(segments.clone()) {
                acc *= *t;
                end += acc * (w[1] - w[0]);
            }
        } else {
            let turns = self.turn[1..self.n].iter().zip(&bends[1..]);
            for ((t, &b), w) in turns.zip(segments.clone()) {
                let (axis, angle) = unpack_bend(b);
                acc *= *t * small_turn(axis, angle * ds);
                end += acc * (w[1] - w[0]);
            }
        }
        // Any beyond, directly.
        let s = MAX_BEND_SCALE * self.k as f32 / SCAN as f32 + ds;
        for (&b, w) in bends[1..].iter().zip(segments).skip(self.n - 1) {
            let (axis, angle) = unpack_bend(b);
            acc *= Quat::from_axis_angle(axis, angle * (s - 1.0));
            end += acc * (w[1] - w[0]);
        }
        end
    }
}

/// The rotation about unit `axis` by `angle`, as `Quat::from_axis_angle`
/// gives it, for the small angles of one grid step (a bend of at most π
/// times `MAX_BEND_SCALE / SCAN`, an eighth of a half turn): the sine and
/// cosine of the half angle (at most π/16) by their Taylor series to the
/// 7th and 8th power, whose remainders (below 1e-11) are far under a
/// float's rounding. Larger angles (none in a solve) take `sin_cos`.
#[inline]
fn small_turn(axis: Vec3, angle: f32) -> Quat {
    let x = 0.5 * angle;
    if x.abs() > 0.25 {
        return Quat::from_axis_angle(axis, angle);
    }
    let x2 = x * x;
    let sin = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
    let cos = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    let v = axis * sin;
    Quat::from_xyzw(v.x, v.y, v.z, cos)
}

/// Solves `dist(s) = wanted` for `s` in the cell `lo..=hi`, where
/// `dist(lo) > wanted >= dist(hi)`, by regula falsi with the Illinois
/// modification (halve the weight of an end that stays put twice, so
/// neither end sticks and convergence is superlinear). The reach is smooth
/// and monotonic within the cell, so this takes a handful of evaluations
/// where bisection would take thirty.
fn refine(
    dist: &mut impl FnMut(f32) -> f32,
    wanted: f32,
    length: f32,
    (mut a, d_a): (f32, f32),
    (mut b, d_b): (f32, f32),
) -> f32 {
    let (mut fa, mut fb) = (d_a - wanted, d_b - wanted);
    let tolerance = TOLERANCE * length;
    if fb >= -tolerance {
        return b;
    }
    // Which end moved last: +1 for `a`, -1 for `b`.
    let mut last = 0;
    let mut c = b;
    for _ in 0..REFINE {
        c = (a * fb - b * fa) / (fb - fa);
        // Rounding can land on (or past) an end; bisect then instead.
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let fc = dist(c) - wanted;
        if fc.abs() <= tolerance || b - a <= f32::EPSILON * b {
            break;
        }
        if fc > 0.0 {
            (a, fa) = (c, fc);
            if last == 1 {
                fb *= 0.5;
            }
            last = 1;
        } else {
            (b, fb) = (c, fc);
            if last == -1 {
                fa *= 0.5;
            }
            last = -1;
        }
    }
    c
}

/// Forward kinematics at bend scale `s`: where the tip of the chain ends
/// up when every joint's animated bend (packed in `bends[1..]`, see
/// [`solve_chain`]) is scaled by `s`. With `write`, replaces the packed
/// bends by each segment's rotation (the result of the solve, before the
/// swing); the bend of joint `i` is read before segment `i` is written.
///
/// Segment `i` is turned by whatever turned its parent (`acc`), then by
/// its scaled bend instead of the animated one: `acc · B(s) · B⁻¹`, and as
/// `B(s)` and `B` share an axis that is one rotation, by `(s − 1)` times
/// the angle.
fn reach(joints: &[Vec3], s: f32, bends: &mut [Quat], write: bool) -> Vec3 {
    let mut acc = Quat::IDENTITY;
    let mut end = joints[1];
    if write {
        bends[0] = acc;
    }
    for i in 1..bends.len() {
        let (axis, angle) = unpack_bend(bends[i]);
        acc *= Quat::from_axis_angle(axis, angle * (s - 1.0));
        if write {
            bends[i] = acc;
        }
        end += acc * (joints[i + 1] - joints[i]);
    }
    end
}

/// A joint's bend packed into a `Quat` slot of the output (not a rotation).
fn pack_bend(axis: Vec3, angle: f32) -> Quat {
    Quat::from_vec4(axis.extend(angle))
}

fn unpack_bend(q: Quat) -> (Vec3, f32) {
    let v = Vec4::from(q);
    (v.truncate(), v.w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dog's hind leg: thigh forward-down, shank back-down, metatarsus
    /// forward-down to the paw (a zig-zag).
    fn hind_leg() -> [Vec3; 4] {
        [
            Vec3::new(0.0, 0.48, 0.0),
            Vec3::new(0.0, 0.32, 0.13),
            Vec3::new(0.0, 0.15, 0.0),
            Vec3::new(0.0, 0.025, 0.03),
        ]
    }

    /// Applies the rotations as a pose would: segment i is turned by
    /// rotations[i] about its start, which the previous segments moved.
    fn apply(j: &[Vec3], r: &[Quat]) -> Vec<Vec3> {
        let mut out = vec![j[0]];
        for i in 0..j.len() - 1 {
            let p = *out.last().unwrap() + r[i] * (j[i + 1] - j[i]);
            out.push(p);
        }
        out
    }

    fn bend_angles(j: &[Vec3]) -> Vec<f32> {
        (1..j.len() - 1)
            .map(|i| (j[i] - j[i - 1]).angle_between(j[i + 1] - j[i]))
            .collect()
    }

    #[test]
    fn reaches_and_keeps_lengths_and_proportions() {
        let leg = hind_leg();
        let before = bend_angles(&leg);
        let mut r = [Quat::IDENTITY; 3];
        for target in [
            Vec3::new(0.0, 0.08, 0.05),
            Vec3::new(0.05, 0.0, -0.05),
            Vec3::new(0.0, 0.15, 0.1),
        ] {
            let s = solve_chain(&leg, target, &mut r);
            assert!(!s.clamped, "{target}");
            let p = apply(&leg, &r);
            assert!((p[3] - target).length() < 1e-4, "{target}: {}", p[3]);
            for i in 0..3 {
                let (a, b) = ((leg[i + 1] - leg[i]).length(), (p[i + 1] - p[i]).length());
                assert!((a - b).abs() < 1e-5);
            }
            // Every bend scaled by the same factor.
            let after = bend_angles(&p);
            let k0 = after[0] / before[0];
            for (a, b) in after.iter().zip(&before) {
                assert!((a / b - k0).abs() < 1e-3, "bends {after:?} vs {before:?}");
            }
        }
    }

    #[test]
    fn zig_zag_chains_that_fold_over_still_reach() {
        // An insect leg: coxa out, femur up and out, tibia steeply down.
        // Bending it much more than animated folds it over itself, so its
        // reach is not monotonic in the bend scale over the whole range.
        let leg = [
            Vec3::new(0.07, 0.12, 0.0),
            Vec3::new(0.11, 0.12, 0.0),
            Vec3::new(0.18, 0.16, 0.0),
            Vec3::new(0.25, 0.01, 0.0),
        ];
        let mut r = [Quat::IDENTITY; 3];
        for target in [
            Vec3::new(0.22, 0.0, 0.05),
            Vec3::new(0.2, 0.0, -0.06),
            Vec3::new(0.16, 0.02, 0.0),
        ] {
            let s = solve_chain(&leg, target, &mut r);
            assert!(!s.clamped, "{target}");
            assert!((apply(&leg, &r)[3] - target).length() < 1e-4, "{target}");
        }
    }

    #[test]
    fn small_turns_agree_with_from_axis_angle() {
        let axis = Vec3::new(0.3, -0.8, 0.52).normalize();
        for k in -40..=40 {
            let angle = k as f32 * 0.5 / 40.0 * std::f32::consts::PI / 4.0;
            let (a, b) = (small_turn(axis, angle), Quat::from_axis_angle(axis, angle));
            assert!(
                (Vec4::from(a) - Vec4::from(b)).abs().max_element() < 2e-7,
                "{angle}"
            );
        }
        assert_eq!(small_turn(axis, 2.0), Quat::from_axis_angle(axis, 2.0));
    }

    #[test]
    fn target_at_the_tip_changes_nothing() {
        let leg = hind_leg();
        let mut r = [Quat::IDENTITY; 3];
        let s = solve_chain(&leg, leg[3], &mut r);
        assert!(!s.clamped);
        for q in r {
            assert!(q.angle_between(Quat::IDENTITY) < 1e-3);
        }
    }

    #[test]
    fn out_of_reach_points_at_the_target() {
        let leg = hind_leg();
        let mut r = [Quat::IDENTITY; 3];
        let far = Vec3::new(0.0, -1.0, 0.3);
        let s = solve_chain(&leg, far, &mut r);
        assert!(s.clamped);
        let p = apply(&leg, &r);
        assert!((p[3] - leg[0]).normalize().dot((far - leg[0]).normalize()) > 0.9999);
        assert!((s.tip - p[3]).length() < 1e-5);
    }

    #[test]
    fn two_segments_agree_with_the_analytic_solver() {
        let leg = [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.55, 0.12),
            Vec3::new(0.0, 0.1, 0.0),
        ];
        let mut r = [Quat::IDENTITY; 2];
        let target = Vec3::new(0.05, 0.3, 0.2);
        solve_chain(&leg, target, &mut r);
        let p = apply(&leg, &r);
        assert!((p[2] - target).length() < 1e-4);
        let a = super::super::two_bone::solve_two_bone(
            &super::super::TwoBone {
                hip: leg[0],
                knee: leg[1],
                ankle: leg[2],
            },
            target,
            Vec3::Z,
        );
        // Both keep the knee in (nearly) the animated plane; they differ
        // only in how the final swing distributes, by well under 1 % of
        // the leg.
        let knee = leg[0] + a.hip * (leg[1] - leg[0]);
        assert!((knee - p[1]).length() < 0.01 * 0.93, "{knee} vs {}", p[1]);
    }

    #[test]
    fn bad_input_leaves_the_pose_alone() {
        let leg = hind_leg();
        let mut r = [Quat::IDENTITY; 3];
        for t in [Vec3::NAN, Vec3::INFINITY, leg[0]] {
            let s = solve_chain(&leg, t, &mut r);
            assert!(s.clamped);
            assert!(r.iter().all(|q| *q == Quat::IDENTITY));
        }
        let mut r1 = [Quat::IDENTITY; 1];
        assert!(
            solve_chain(&leg[..2], Vec3::ZERO, &mut r1).clamped,
            "one segment is not a leg"
        );
    }

    /// The plain form of the method, as first written: recomputes every
    /// bend for each evaluation, finds the fold-over on the whole grid and
    /// bisects. The fast solver must agree with it.
    fn reference(joints: &[Vec3], target: Vec3, rotations: &mut [Quat]) -> ChainSolution {
        const STEPS: usize = 30;
        let m = joints.len().saturating_sub(1);
        let rotations = &mut rotations[..m];
        rotations.iter_mut().for_each(|r| *r = Quat::IDENTITY);
        let tip = joints.last().copied().unwrap_or(target);
        let unchanged = ChainSolution { tip, clamped: true };
        if m < 2 || !target.is_finite() || joints.iter().any(|p| !p.is_finite()) {
            return unchanged;
        }
        let hip = joints[0];
        let wanted = (target - hip).length();
        if wanted < 1e-9 {
            return unchanged;
        }
        // Reach for a bend scale: forward kinematics of segment directions,
        // each joint's animated bend (the arc from the previous segment's
        // direction to its own) scaled by `s`.
        let reach = |s: f32, rotations: &mut [Quat]| -> Vec3 {
            let mut acc = Quat::IDENTITY;
            let mut end = hip;
            for i in 0..m {
                let seg = joints[i + 1] - joints[i];
                if i > 0 {
                    let prev = (joints[i] - joints[i - 1]).normalize_or_zero();
                    let cur = seg.normalize_or_zero();
                    let bend = crate::math::rotation_arc(prev, cur);
                    let (axis, angle) = bend.to_axis_angle();
                    // acc · B(s) · B⁻¹ keeps the frames consistent: segment i
                    // is turned by whatever turned its parent, then by the
                    // scaled bend instead of the animated one.
                    acc = acc * Quat::from_axis_angle(axis, angle * s) * bend.inverse();
                }
                rotations[i] = acc;
                end += acc * seg;
            }
            end
        };
        let dist = |s: f32, r: &mut [Quat]| (reach(s, r) - hip).length();
        // Straightest (s = 0) reaches farthest. Bending more shortens the
        // reach until a zig-zag chain starts to fold over itself, so find
        // where it is shortest on a coarse scan and search only up to there,
        // where the reach is monotonic.
        let mut fold = (dist(0.0, rotations), 0.0f32);
        for k in 1..=SCAN {
            let s = MAX_BEND_SCALE * k as f32 / SCAN as f32;
            let d = dist(s, rotations);
            if d < fold.0 {
                fold = (d, s);
            }
        }
        let (near, fold) = fold;
        let far = dist(0.0, rotations);
        let clamped = wanted > far || wanted < near;
        let s = if wanted >= far {
            0.0
        } else if wanted <= near {
            fold
        } else {
            let (mut lo, mut hi) = (0.0f32, fold);
            for _ in 0..STEPS {
                let mid = 0.5 * (lo + hi);
                if dist(mid, rotations) > wanted {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let end = reach(s, rotations);
        // Swing the bent chain about the hip onto the target.
        let swing = crate::math::rotation_arc(
            (end - hip).normalize_or(Vec3::NEG_Y),
            (target - hip) / wanted,
        );
        rotations.iter_mut().for_each(|r| *r = swing * *r);
        ChainSolution {
            tip: hip + swing * (end - hip),
            clamped,
        }
    }

    /// A tiny deterministic generator (xorshift), uniform in [-1, 1).
    fn rng(state: &mut u32) -> f32 {
        *state ^= *state << 13;
        *state ^= *state >> 17;
        *state ^= *state << 5;
        (*state >> 8) as f32 / (1u32 << 23) as f32 - 1.0
    }

    #[test]
    fn chains_longer_than_the_grid_agree_with_the_plain_search() {
        // Eleven segments zig-zagging down: the joints past GRID_JOINTS
        // are turned directly.
        let leg: Vec<Vec3> = (0..12)
            .map(|i| {
                let side = if i % 2 == 0 { 0.0 } else { 0.03 };
                Vec3::new(0.0, 1.0 - 0.08 * i as f32, side)
            })
            .collect();
        for target in [Vec3::new(0.05, 0.25, 0.1), Vec3::new(0.0, 0.4, -0.05)] {
            let (mut a, mut b) = ([Quat::IDENTITY; 11], [Quat::IDENTITY; 11]);
            let fast = solve_chain(&leg, target, &mut a);
            let plain = reference(&leg, target, &mut b);
            assert_eq!(fast.clamped, plain.clamped, "{target}");
            assert!((fast.tip - plain.tip).length() < 1e-5, "{target}");
            assert!((apply(&leg, &a)[11] - target).length() < 1e-4, "{target}");
        }
    }

    #[test]
    fn agrees_with_the_plain_scan_and_bisection() {
        let mut state = 0x9e37_79b9;
        let (mut differ, mut total) = (0, 0);
        for _ in 0..400 {
            // Zig-zag legs of 2–5 segments hanging down, bent either way.
            let n = 3 + (rng(&mut state).abs() * 4.0) as usize;
            let mut leg = [Vec3::ZERO; 6];
            leg[0] = Vec3::new(rng(&mut state), 1.0, rng(&mut state)) * 0.1;
            for i in 1..n {
                let side = if i % 2 == 0 { 1.0 } else { -1.0 };
                let d = Vec3::new(
                    0.3 * rng(&mut state),
                    -1.0,
                    side * (0.2 + 0.5 * rng(&mut state).abs()),
                );
                leg[i] = leg[i - 1] + d.normalize() * (0.1 + 0.1 * rng(&mut state).abs());
            }
            let leg = &leg[..n];
            let len: f32 = leg.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            for _ in 0..10 {
                let target = leg[0]
                    + Vec3::new(rng(&mut state), rng(&mut state) - 0.5, rng(&mut state)) * len;
                let (mut a, mut b) = ([Quat::IDENTITY; 5], [Quat::IDENTITY; 5]);
                let fast = solve_chain(leg, target, &mut a[..n - 1]);
                let plain = reference(leg, target, &mut b[..n - 1]);
                total += 1;
                let same = fast.clamped == plain.clamped
                    && (fast.tip - plain.tip).length() < 1e-5 * len
                    && a.iter().zip(&b).all(|(p, q)| {
                        // Compared by what they do to the axes
                        // (`angle_between` is acos-limited near 0), to
                        // 1e-4 rad: near full stretch the reach hardly
                        // changes with the bend, so float noise on the
                        // distance moves the bend by more than that.
                        [Vec3::X, Vec3::Y, Vec3::Z]
                            .iter()
                            .all(|&e| (*p * e - *q * e).length() < 1e-4)
                    });
                if !same {
                    differ += 1;
                    eprintln!("{leg:?} {target}: {fast:?} {a:?} vs {plain:?} {b:?}");
                }
            }
        }
        eprintln!("{differ} of {total} differ");
        assert_eq!(differ, 0);
    }
}
