//! IK for legs of three or more segments (digitigrade hind legs, insect
//! legs) that keeps the animated proportions between the segments.
//!
//! An iterative solver such as CCD or FABRIK reaches the target but
//! redistributes the bend freely, so a dog's hock ends up bent like a
//! knee. Here every joint keeps its animated bend *scaled by one common
//! factor*: bend the whole chain a little more or a little less, as the
//! animator shaped it, until the hip→ankle distance is right, then swing
//! the chain about the hip onto the target. The reach is monotonic in the
//! factor for the bends legs have, so a bisection finds it exactly.

use glam::{Quat, Vec3};

/// Where the tip ends up and whether the target was out of reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainSolution {
    pub tip: Vec3,
    pub clamped: bool,
}

/// Largest multiple of the animated bend the search will use.
const MAX_BEND_SCALE: f32 = 4.0;
/// Bisection steps: 2^-30 of the scale range, far below float precision
/// on the distance.
const STEPS: usize = 30;
/// Coarse scan of the bend scale for where the chain is shortest.
const SCAN: usize = 32;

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
}
