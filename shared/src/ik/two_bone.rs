//! Analytic two-segment IK that keeps the animated knee plane.
//!
//! The classic law-of-cosines solution, in the form that turns the leg as
//! a whole instead of re-deriving the knee direction: first open or close
//! the hip and knee angles *within the animated knee plane* until the
//! hip→ankle distance equals the hip→target distance, then swing the
//! whole leg about the hip so the ankle lands on the target. Whatever
//! twist and knee direction the animator gave survive, only rotated by
//! that final swing (Holden, "Simple Two Joint IK"; Johansen 2009 §6).
//!
//! A knee the clip bends backwards past straight has a plane on the far
//! side of the pole; [`solve_two_bone_sided`] follows it there, turning
//! the plane round over a few calls, with the side kept in [`KneeSide`].

use glam::{Quat, Vec3};

/// The three joint positions of a leg in the current (animated) pose, in
/// one common space (model or world).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBone {
    pub hip: Vec3,
    pub knee: Vec3,
    pub ankle: Vec3,
}

/// Rotations to pre-multiply onto the hip's and the knee's global
/// rotations (same space as the positions), and where the ankle ends up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneSolution {
    pub hip: Quat,
    pub knee: Quat,
    /// The ankle after applying the rotations: the target, or the nearest
    /// reachable point on the line from the hip towards it.
    pub ankle: Vec3,
    /// True when the target was out of reach (too far or too near).
    pub clamped: bool,
}

/// Fraction of the full length kept in reserve so the knee never locks
/// straight (a straight knee has no defined bend direction). A leg the
/// clip holds straighter than that may reach as far as it is animated:
/// near straight a knee's angle changes fast with the leg's length, and
/// bending a leg the animator straightened to 0.9999 back to 0.999 bends
/// its knee 4° off the clip's for nothing.
const MAX_EXTENSION: f32 = 0.999;

/// Below this angle between hip→knee and hip→ankle (radians, 2°) the
/// animated leg counts as (nearly) straight.
const STRAIGHT: f32 = 0.035;

/// Which side of its leg a knee bends to, carried from one tick to the
/// next by [`solve_two_bone_sided`]: 0 towards the pole, 1 the other way,
/// as a clip that bends the knee backwards past straight has it
/// (RobotExpressive's Walking does, by up to 26°, through most of its late
/// stance). In between, the knee plane is part way round the leg.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KneeSide {
    pub back: f32,
}

/// A knee the clip bends backwards stays on that side only while the
/// solve folds the leg no more than this much further at the hip than
/// the clip does (radians, 5°): a knee that must fold well past the clip's
/// goes the way the pole says (folded far backwards, no leg looks right).
const FOLD_BACK_MARGIN: f32 = 0.087;

/// Solves the leg for `target`. `pole` (a point) matters only when the
/// animated leg is (nearly) straight, so its knee plane is undefined or
/// noise: the knee then bends towards `pole` (e.g. a point in front of a
/// human knee). A knee the clip bends backwards is solved bent towards
/// the pole (stateless: see [`solve_two_bone_sided`] for one that follows
/// the clip there).
pub fn solve_two_bone(leg: &TwoBone, target: Vec3, pole: Vec3) -> TwoBoneSolution {
    solve_two_bone_sided(leg, target, pole, &mut KneeSide::default(), 0.0)
}

/// [`solve_two_bone`] for a knee the clip may bend backwards past
/// straight: the knee follows the clip to that side, and back, turning its
/// plane about the hip → ankle line so that the knee moves no more than
/// `max_move` (same units as the positions) per call. A nearly straight
/// solved leg turns over at once (its knee barely moves); a bent one
/// swings round over a few ticks instead of flipping (a knee bent 25°
/// jumping to the other side would move a fifth of a leg in one tick).
/// `knee_side` is the leg's state, updated.
pub fn solve_two_bone_sided(
    leg: &TwoBone,
    target: Vec3,
    pole: Vec3,
    knee_side: &mut KneeSide,
    max_move: f32,
) -> TwoBoneSolution {
    let TwoBone {
        hip: a,
        knee: b,
        ankle: c,
    } = *leg;
    let l1 = (b - a).length();
    let l2 = (c - b).length();
    let identity = TwoBoneSolution {
        hip: Quat::IDENTITY,
        knee: Quat::IDENTITY,
        ankle: c,
        clamped: true,
    };
    if !(l1 > 1e-6
        && l2 > 1e-6
        && target.is_finite()
        && a.is_finite()
        && b.is_finite()
        && c.is_finite())
    {
        return identity;
    }
    let min_reach = (l1 - l2).abs() * 1.001 + 1e-6;
    let max_reach = ((l1 + l2) * MAX_EXTENSION).max((c - a).length());
    let wanted = (target - a).length();
    let d = wanted.clamp(min_reach, max_reach);
    let clamped = (d - wanted).abs() > 1e-6;

    // The knee plane's normal: hip→ankle × hip→knee as animated. A nearly
    // straight animated leg has a plane made of noise (and a knee that
    // passes through straight flips it), so below STRAIGHT it blends
    // towards the plane through the pole, and is that plane when the leg
    // is fully straight.
    let ac = c - a;
    let ab = b - a;
    let dir_ac = ac.normalize_or(ab / l1);
    let anim = ac.cross(ab);
    let full = (ac.length() * l1 * STRAIGHT.sin()).max(1e-12);
    let towards = ac.cross(pole - a).normalize_or_zero();
    // A knee bent to the far side of the pole (a hyper-extended knee) is
    // solved on the pole's side here, as a straight leg is; whether it
    // then turns round to the side the clip bends it is `knee_side`'s
    // business below.
    let backwards = anim.dot(towards) < 0.0;
    let w = if backwards {
        1.0
    } else {
        (1.0 - anim.length() / full).clamp(0.0, 1.0)
    };
    let mut n = if w >= 1.0 {
        towards * full
    } else {
        anim + towards * (full * w)
    };
    n -= dir_ac * n.dot(dir_ac);
    let n = n
        .try_normalize()
        .unwrap_or_else(|| dir_ac.any_orthonormal_vector());

    // The wanted hip angle (between hip→ankle and hip→knee), in the
    // well-conditioned form θ = 2 atan2(√(1−c), √(1+c)) with 1 ± c
    // factored into sums and differences of lengths, so a nearly straight
    // leg (where acos loses half its digits) still lands on the target to
    // float precision.
    let from_factors = |one_minus: f32, one_plus: f32| {
        2.0 * one_minus.max(0.0).sqrt().atan2(one_plus.max(0.0).sqrt())
    };
    let hip_want = from_factors(
        (l2 - l1 + d) * (l2 + l1 - d) / (2.0 * l1 * d),
        (l1 + d - l2) * (l1 + d + l2) / (2.0 * l1 * d),
    );

    // The side: towards where the clip bends the knee, however little
    // (a leg the clip holds a degree past straight and the solve bends a
    // little more goes on bending that way, not through straight to the
    // pole's side: the Fox's Walk swings its front legs 1-2° past
    // straight), by at most `max_move` of knee travel. Turning the plane half way
    // round the hip → ankle line carries the solved knee π·r, r its
    // distance from that line.
    let hip_anim = ab.angle_between(ac);
    let wanted_side = if backwards && hip_want <= hip_anim + FOLD_BACK_MARGIN {
        1.0
    } else {
        0.0
    };
    let sweep = std::f32::consts::PI * l1 * hip_want.sin();
    let step = if sweep <= max_move {
        1.0
    } else {
        max_move.max(0.0) / sweep
    };
    let back = if knee_side.back.is_finite() {
        knee_side.back.clamp(0.0, 1.0)
    } else {
        0.0
    };
    knee_side.back = back + (wanted_side - back).clamp(-step, step);
    let n = if knee_side.back > 0.0 {
        Quat::from_axis_angle(dir_ac, std::f32::consts::PI * knee_side.back) * n
    } else {
        n
    };

    // The solved leg: the plane swung with the hip→ankle line onto the
    // target, the knee in it on the side the plane's normal says.
    let dir_t = (target - a).normalize_or(dir_ac);
    let n_t = crate::math::rotation_arc(dir_ac, dir_t) * n;
    let side = n_t.cross(dir_t);
    let knee_new = a + (dir_t * hip_want.cos() + side * hip_want.sin()) * l1;
    let ankle = a + dir_t * d;
    // Hip: the thigh and the plane as animated onto the new ones (a
    // frame, so the leg's twist about itself is kept). Knee: after the
    // hip's turn, the shin onto the new ankle.
    let hip = frame_rotation(ab, n, knee_new - a, n_t);
    let shin = (hip * (c - b)).normalize_or(dir_t);
    let knee = crate::math::rotation_arc(shin, (ankle - knee_new).normalize_or(shin));
    TwoBoneSolution {
        hip,
        knee,
        ankle,
        clamped,
    }
}

/// The rotation taking the frame (`u`, `n` made perpendicular to it) to
/// (`u2`, `n2` likewise).
fn frame_rotation(u: Vec3, n: Vec3, u2: Vec3, n2: Vec3) -> Quat {
    let frame = |u: Vec3, n: Vec3| {
        let x = u.normalize_or(Vec3::X);
        let z = (n - x * n.dot(x)).normalize_or(x.any_orthonormal_vector());
        glam::Mat3::from_cols(x, z.cross(x), z)
    };
    let r = frame(u2, n2) * frame(u, n).transpose();
    Quat::from_mat3(&r).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> TwoBone {
        // Hip at 1 m, knee bent forward, ankle under the hip.
        TwoBone {
            hip: Vec3::new(0.0, 1.0, 0.0),
            knee: Vec3::new(0.0, 0.55, 0.12),
            ankle: Vec3::new(0.0, 0.1, 0.0),
        }
    }

    /// Applies a solution the way a pose would: the hip rotation turns the
    /// whole leg about the hip, the knee rotation the shin about the knee
    /// (after the hip's turn).
    fn apply(l: &TwoBone, s: &TwoBoneSolution) -> TwoBone {
        let knee = l.hip + s.hip * (l.knee - l.hip);
        let ankle = knee + s.knee * (s.hip * (l.ankle - l.knee));
        TwoBone {
            hip: l.hip,
            knee,
            ankle,
        }
    }

    #[test]
    fn reaches_targets_exactly_and_keeps_segment_lengths() {
        let l = leg();
        let (l1, l2) = ((l.knee - l.hip).length(), (l.ankle - l.knee).length());
        for target in [
            Vec3::new(0.0, 0.2, 0.3),
            Vec3::new(0.1, 0.4, -0.2),
            Vec3::new(-0.15, 0.2, 0.1),
            Vec3::new(0.0, 0.9, 0.2),
        ] {
            let s = solve_two_bone(&l, target, Vec3::Z);
            assert!(!s.clamped, "{target}");
            let r = apply(&l, &s);
            assert!(
                (r.ankle - target).length() < 1e-4,
                "{target}: reached {}",
                r.ankle
            );
            assert!((s.ankle - target).length() < 1e-4);
            assert!(((r.knee - r.hip).length() - l1).abs() < 1e-5);
            assert!(((r.ankle - r.knee).length() - l2).abs() < 1e-5);
        }
    }

    #[test]
    fn random_legs_reach_random_targets() {
        let mut x = 0x853c49e6748fea9bu64;
        let mut rnd = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let mut v = || Vec3::new(rnd(), rnd(), rnd());
            let hip = v();
            let knee = hip + v() * 0.5;
            let ankle = knee + v() * 0.5;
            let dir = v().normalize_or(Vec3::X);
            let u = rnd() * 0.5 + 0.5;
            let l = TwoBone { hip, knee, ankle };
            let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
            // Strictly inside the reachable shell.
            let (lo, hi) = ((l1 - l2).abs(), l1 + l2);
            let target = hip + dir * (lo + (hi - lo) * (0.05 + 0.9 * u));
            let s = solve_two_bone(&l, target, Vec3::Z);
            let r = apply(&l, &s);
            if !s.clamped {
                assert!(
                    (r.ankle - target).length() < 1e-3 * hi.max(0.1),
                    "{l:?} -> {target}: {}",
                    r.ankle
                );
            }
            assert!(((r.knee - r.hip).length() - l1).abs() < 1e-4);
            assert!(((r.ankle - r.knee).length() - l2).abs() < 1e-4);
        }
    }

    #[test]
    fn keeps_the_animated_knee_plane() {
        let l = leg();
        // Target straight below but nearer: the knee must bend further in
        // its own plane (x = 0), forwards, not sideways.
        let s = solve_two_bone(&l, Vec3::new(0.0, 0.3, 0.0), Vec3::Z);
        let r = apply(&l, &s);
        assert!(r.knee.x.abs() < 1e-5, "knee left its plane: {}", r.knee);
        assert!(
            r.knee.z > l.knee.z,
            "knee bends further forward: {}",
            r.knee
        );
    }

    #[test]
    fn target_where_the_ankle_already_is_changes_nothing() {
        let l = leg();
        let s = solve_two_bone(&l, l.ankle, Vec3::Z);
        assert!(s.hip.angle_between(Quat::IDENTITY) < 1e-3);
        assert!(s.knee.angle_between(Quat::IDENTITY) < 1e-3);
    }

    #[test]
    fn out_of_reach_is_clamped_towards_the_target() {
        let l = leg();
        let far = Vec3::new(0.0, -2.0, 0.5);
        let s = solve_two_bone(&l, far, Vec3::Z);
        assert!(s.clamped);
        let r = apply(&l, &s);
        let dir = (far - l.hip).normalize();
        assert!(
            (r.ankle - l.hip).normalize().dot(dir) > 0.9999,
            "points at the target"
        );
        // Nearer than the difference of the segments: folded as far as
        // they allow, still pointing at the target.
        let uneven = TwoBone {
            ankle: l.knee + (l.ankle - l.knee) * 0.5,
            ..l
        };
        let near = l.hip + Vec3::new(0.0, -0.05, 0.0);
        let s = solve_two_bone(&uneven, near, Vec3::Z);
        assert!(s.clamped);
        let r = apply(&uneven, &s);
        assert!(
            (r.ankle - l.hip).normalize().dot(Vec3::NEG_Y) > 0.999,
            "{}",
            r.ankle
        );
    }

    #[test]
    fn a_leg_the_clip_holds_straighter_than_the_reserve_may_reach_as_far() {
        // Knee bent 1° forwards: the ankle at 0.99996 of the leg's length,
        // past the 0.999 kept in reserve.
        let (l1, half) = (0.45f32, 0.5f32.to_radians());
        let l = TwoBone {
            hip: Vec3::new(0.0, 1.0, 0.0),
            knee: Vec3::new(0.0, 1.0 - l1 * half.cos(), l1 * half.sin()),
            ankle: Vec3::new(0.0, 1.0 - 2.0 * l1 * half.cos(), 0.0),
        };
        let pole = l.knee + Vec3::Z;
        let animated = (l.ankle - l.hip).length();
        assert!(animated > 0.9999 * 2.0 * l1);
        // Its own ankle: reached as animated, the knee left as it is.
        let s = solve_two_bone(&l, l.ankle, pole);
        assert!(!s.clamped);
        assert!(s.hip.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.hip);
        assert!(s.knee.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.knee);
        // Farther out: no straighter than the clip holds it, and no less.
        let far = l.hip + (l.ankle - l.hip) * 1.01 + Vec3::new(0.0, 0.0, 0.02);
        let s = solve_two_bone(&l, far, pole);
        assert!(s.clamped);
        let r = apply(&l, &s);
        let reach = (r.ankle - r.hip).length();
        assert!((reach - animated).abs() < 1e-5, "{reach} vs {animated}");
        assert!((r.ankle - r.hip).normalize().dot((far - l.hip).normalize()) > 0.9999);
        // A bent leg keeps its reserve.
        let bent = leg();
        let s = solve_two_bone(&bent, bent.hip + Vec3::new(0.0, -2.0, 0.0), Vec3::Z);
        let r = apply(&bent, &s);
        let full = (bent.knee - bent.hip).length() + (bent.ankle - bent.knee).length();
        let reach = (r.ankle - r.hip).length();
        assert!((reach - 0.999 * full).abs() < 1e-5, "{reach} vs {full}");
    }

    #[test]
    fn a_straight_leg_bends_towards_the_pole() {
        let l = TwoBone {
            hip: Vec3::new(0.0, 1.0, 0.0),
            knee: Vec3::new(0.0, 0.5, 0.0),
            ankle: Vec3::new(0.0, 0.0, 0.0),
        };
        let s = solve_two_bone(&l, Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.0, 0.5, 1.0));
        let r = apply(&l, &s);
        assert!((r.ankle - Vec3::new(0.0, 0.3, 0.0)).length() < 1e-4);
        assert!(
            r.knee.z > 0.1 && r.knee.x.abs() < 1e-5,
            "knee bends forward: {}",
            r.knee
        );
    }

    /// A leg whose knee the clip bends 20° backwards past straight (the
    /// pole is in front, +Z).
    fn hyper_extended() -> TwoBone {
        let (l1, half) = (0.45f32, 10f32.to_radians());
        TwoBone {
            hip: Vec3::new(0.0, 1.0, 0.0),
            knee: Vec3::new(0.0, 1.0 - l1 * half.cos(), -l1 * half.sin()),
            ankle: Vec3::new(0.0, 1.0 - 2.0 * l1 * half.cos(), 0.0),
        }
    }

    #[test]
    fn a_knee_the_clip_bends_backwards_is_followed_there() {
        let l = hyper_extended();
        let pole = l.knee + Vec3::Z;
        // Stateless: solved on the pole's side, though the ankle is
        // already where it is wanted.
        let r = apply(&l, &solve_two_bone(&l, l.ankle, pole));
        assert!(r.knee.z > 0.05, "bent forwards: {}", r.knee);
        // With a side that may turn at once: the clip's pose, untouched.
        let mut side = KneeSide::default();
        let s = solve_two_bone_sided(&l, l.ankle, pole, &mut side, f32::INFINITY);
        assert_eq!(side.back, 1.0);
        assert!(s.hip.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.hip);
        assert!(s.knee.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.knee);
        // A little nearer (the hip folds 3.3° further): still bent
        // backwards, in the clip's plane.
        let target = l.ankle + Vec3::new(0.0, 0.01, 0.0);
        let r = apply(
            &l,
            &solve_two_bone_sided(&l, target, pole, &mut side, f32::INFINITY),
        );
        assert!((r.ankle - target).length() < 1e-4);
        assert!(r.knee.z < l.knee.z && r.knee.x.abs() < 1e-5, "{}", r.knee);
        // Back the other way, the knee is bent forwards again (a
        // straight leg's noise is not a reason to bend backwards).
        let forwards = TwoBone {
            knee: Vec3::new(0.0, l.knee.y, -l.knee.z),
            ..l
        };
        solve_two_bone_sided(&forwards, l.ankle, pole, &mut side, f32::INFINITY);
        assert_eq!(side.back, 0.0);
    }

    #[test]
    fn a_bent_knee_turns_over_no_faster_than_allowed() {
        let l = hyper_extended();
        let pole = l.knee + Vec3::Z;
        let mut side = KneeSide::default();
        let step = 0.02;
        let mut knee = apply(&l, &solve_two_bone(&l, l.ankle, pole)).knee;
        let mut calls = 0;
        while side.back < 1.0 {
            let s = solve_two_bone_sided(&l, l.ankle, pole, &mut side, step);
            let r = apply(&l, &s);
            assert!(
                (r.ankle - l.ankle).length() < 1e-4,
                "off target: {}",
                r.ankle
            );
            let moved = r.knee.distance(knee);
            assert!(moved <= step * 1.001, "knee moved {moved} in one call");
            knee = r.knee;
            calls += 1;
            assert!(calls < 100, "never got there: {side:?}");
        }
        // Half way round a circle of radius 0.45 sin 10° takes
        // π · 0.078 / 0.02 ≈ 12.3 calls.
        assert_eq!(calls, 13);
        assert!(knee.distance(l.knee) < 1e-4, "{knee} vs {}", l.knee);
    }

    #[test]
    fn a_knee_a_hair_past_straight_is_followed_while_it_folds_a_little() {
        // Bent 1.3° backwards, the ankle as animated: the clip's pose,
        // not swung through straight to the pole's side (2.6° off).
        let l = hyper_extended();
        let hair = TwoBone {
            knee: Vec3::new(0.0, l.knee.y, -0.005),
            ..l
        };
        let pole = hair.knee + Vec3::Z;
        let mut side = KneeSide::default();
        let s = solve_two_bone_sided(&hair, hair.ankle, pole, &mut side, f32::INFINITY);
        assert_eq!(side.back, 1.0);
        assert!(s.hip.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.hip);
        assert!(s.knee.angle_between(Quat::IDENTITY) < 1e-3, "{:?}", s.knee);
        // A little nearer (the hip folds 3.3° further): bent on backwards.
        let target = hair.ankle + Vec3::new(0.0, 0.002, 0.0);
        let r = apply(
            &hair,
            &solve_two_bone_sided(&hair, target, pole, &mut side, f32::INFINITY),
        );
        assert!((r.ankle - target).length() < 1e-4);
        assert!(
            r.knee.z < hair.knee.z && r.knee.x.abs() < 1e-5,
            "{}",
            r.knee
        );
    }

    #[test]
    fn a_knee_folding_well_past_the_clips_bends_towards_the_pole() {
        let l = hyper_extended();
        let pole = l.knee + Vec3::Z;
        let mut side = KneeSide { back: 1.0 };
        // The ankle raised a fifth of the leg: the hip folds ~30° more.
        let target = l.ankle + Vec3::new(0.0, 0.2, 0.0);
        let r = apply(
            &l,
            &solve_two_bone_sided(&l, target, pole, &mut side, f32::INFINITY),
        );
        assert_eq!(side.back, 0.0);
        assert!((r.ankle - target).length() < 1e-4);
        assert!(r.knee.z > 0.1, "bent forwards: {}", r.knee);
        // Nor does a knee only a hair past straight, folded as far.
        let hair = TwoBone {
            knee: Vec3::new(0.0, l.knee.y, -0.005),
            ..l
        };
        let mut side = KneeSide { back: 1.0 };
        solve_two_bone_sided(&hair, target, pole, &mut side, f32::INFINITY);
        assert_eq!(side.back, 0.0);
        // A state that is not a number is read as the pole's side.
        let mut side = KneeSide { back: f32::NAN };
        solve_two_bone_sided(&l, l.ankle, pole, &mut side, 0.0);
        assert_eq!(side.back, 0.0);
    }

    #[test]
    fn bad_input_is_left_alone() {
        let l = leg();
        for t in [Vec3::NAN, Vec3::INFINITY] {
            let s = solve_two_bone(&l, t, Vec3::Z);
            assert_eq!(s.hip, Quat::IDENTITY);
            assert_eq!(s.ankle, l.ankle);
        }
        let zero = TwoBone {
            hip: Vec3::ZERO,
            knee: Vec3::ZERO,
            ankle: Vec3::ZERO,
        };
        assert!(solve_two_bone(&zero, Vec3::ONE, Vec3::Z).ankle.is_finite());
    }
}
