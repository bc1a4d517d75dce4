//! The body's surge: a periodic offset of the whole body over the cycle
//! that keeps the animator's planted feet moving with the ground at one
//! steady speed, and standing on the floor.
//!
//! The method (SPEC §2) reads a cycle as feet that slide back under an
//! in-place body at the ground's speed while planted, and the run-time
//! solver moves the root at a steady velocity. Hand animation and motion
//! capture rarely do that exactly: a real walker's body speeds up and
//! slows down within each stride, so in an in-place clip the planted
//! foot slides back fast in one part of its stance and slowly in
//! another. RobotExpressive's Walking is an example: its planted foot
//! moves back at anything from a seventh of the ground speed to 1.4
//! times it. Played at a steady speed such a clip skates, and
//! grounding it means IK pulling the leg a long way from the animator's
//! pose (and, where the clip's leg is straight, lowering the hips).
//!
//! Moving the body instead keeps the pose: at each sample, the offset
//! that would make every planted foot's base move at exactly the ground
//! velocity, averaged over the feet that are down (weighted by how firmly
//! each is down, so the offset is continuous as feet come and go), joined
//! by straight lines across flights (a body in the air moves at a steady
//! speed), smoothed over the clip's key spacing and centred on zero. The
//! analysis then runs again on the markers carried by the offset, and the
//! solver adds the blended offset to the pose's root (`solver::blend`).
//! Where the feet disagree (both down, sliding at different speeds) the
//! average leaves the rest to the IK, as before. Clips whose feet already
//! move steadily (the built-in characters) get an offset of ~0.
//!
//! The same holds for height. SPEC §0 gives one floor for all of a
//! character's clips, but a clip rarely plants every foot on it: the
//! Fox's Run presses its paws through it by 0.006 to 0.066 leg lengths
//! (median per paw), RobotExpressive's Walking plants its left foot 0.017
//! over it and its right 0.005 under. Left to the IK, each such foot is
//! pushed down or pulled up for the whole of its stance, the leg bent or
//! stretched off the animator's pose by that much. So the offset also
//! lowers or raises the body by the height of the planted feet's lower
//! ends (the one standing: a heel, or a toe as the foot rolls), averaged
//! the same way; unlike the horizontal offset it is not centred, since
//! where the floor is matters. Between two contacts at different heights
//! the body moves from one to the other as the weight passes.

use super::{sampling::LegCurves, LegCycle};
use crate::math::flat;
use glam::Vec3;

/// Shortest ramp of a foot's weight in and out of its contact, cycle
/// fraction, so the offset does not jump where a foot strikes flat.
const MIN_RAMP: f32 = 0.05;

/// The offset per sample (character space; `n` samples, horizontal mean
/// zero), for curves whose bases are filled in and the legs' key times.
/// Heights in `curves` are over the floor.
/// `ground` is the ground's motion under a planted foot per sample (the
/// negated cycle velocity per sample). `smooth` is the smoothing radius in
/// samples. Empty when no foot is ever down.
pub fn surge(curves: &[LegCurves], legs: &[LegCycle], ground: Vec3, smooth: usize) -> Vec<Vec3> {
    let n = curves.first().map_or(0, |c| c.base.len());
    if n == 0 || curves.len() != legs.len() || !ground.is_finite() {
        return Vec::new();
    }
    let ground = flat(ground);
    let mut sum = vec![Vec3::ZERO; n];
    let mut weight = vec![0.0f32; n];
    let mut need = Vec::with_capacity(n);
    for (c, k) in curves.iter().zip(legs) {
        if c.base.len() != n || c.heel.len() != n || c.toe.len() != n {
            continue;
        }
        let stance = (k.stance_time * n as f32).round() as usize % n;
        // The contact from strike (before stance) to liftoff (after), in
        // samples from stance; full weight from land to lift.
        let start = k.strike_time - 1.0;
        let end = k.liftoff_time;
        if end <= start {
            continue;
        }
        let ramp_in = (k.land_time - k.strike_time)
            .max(MIN_RAMP)
            .min(0.5 * (end - start));
        let ramp_out = (k.liftoff_time - k.lift_time)
            .max(MIN_RAMP)
            .min(0.5 * (end - start));
        let first = (start * n as f32).ceil() as isize;
        let last = (end * n as f32).floor() as isize;
        let at = |j: isize| (stance as isize + j).rem_euclid(n as isize) as usize;
        let anchor = flat(c.base[stance]);
        // The offset this foot asks for at each of its samples: where a
        // foot moving with the ground would be, minus where it is.
        need.clear();
        let (mut mean, mut total) = (Vec3::ZERO, 0.0f32);
        for j in first..=last {
            let t = j as f32 / n as f32;
            let w = smoothstep(0.0, ramp_in, t - start) * smoothstep(0.0, ramp_out, end - t);
            // Up: the foot's lower end (the one standing, or touching
            // down or rolling off) onto the floor.
            let (heel, toe) = (c.heel[at(j)], c.toe[at(j)]);
            let r = (anchor + ground * j as f32 - flat(c.base[at(j)])).with_y(-heel.y.min(toe.y));
            need.push((at(j), w, r));
            mean += r * w;
            total += w;
        }
        if total <= 0.0 {
            continue;
        }
        // Only the foot's drift within its contact matters, not where it
        // is: centre its horizontal asks on zero. (Its height does
        // matter: the floor is where the foot must stand.)
        let mean = (mean / total).with_y(0.0);
        for &(i, w, r) in &need {
            sum[i] += (r - mean) * w;
            weight[i] += w;
        }
    }
    let Some(mut out) = bridged(&sum, &weight) else {
        return Vec::new();
    };
    // Smoothed over the key spacing (a triangular filter, cyclic), then
    // centred horizontally so the body's mean position over the ground is
    // the clip's.
    let r = smooth.min(n / 4) as isize;
    if r > 0 {
        let src = out.clone();
        for (i, o) in out.iter_mut().enumerate() {
            let (mut s, mut w) = (Vec3::ZERO, 0.0);
            for d in -r..=r {
                let k = (r + 1 - d.abs()) as f32;
                s += src[(i as isize + d).rem_euclid(n as isize) as usize] * k;
                w += k;
            }
            *o = s / w;
        }
    }
    let mean = (out.iter().sum::<Vec3>() / n as f32).with_y(0.0);
    for o in &mut out {
        *o -= mean;
    }
    out
}

/// Each sample's weighted mean (`sum / weight`) where any foot asks, and
/// across the gaps (a flight: no foot down) a straight line between the
/// offsets either side, cyclically. `None` when no sample has a weight.
fn bridged(sum: &[Vec3], weight: &[f32]) -> Option<Vec<Vec3>> {
    let n = sum.len();
    let known: Vec<usize> = (0..n).filter(|&i| weight[i] > 1e-3).collect();
    if known.is_empty() {
        return None;
    }
    let mut out: Vec<Vec3> = (0..n)
        .map(|i| {
            if weight[i] > 1e-3 {
                sum[i] / weight[i]
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    for (a, &i) in known.iter().enumerate() {
        let j = known[(a + 1) % known.len()];
        let gap = (j + n - i) % n;
        let gap = if gap == 0 { n } else { gap };
        for s in 1..gap {
            let u = s as f32 / gap as f32;
            out[(i + s) % n] = out[i].lerp(out[j], u);
        }
    }
    Some(out)
}

/// The offset at clip fraction `u` (cyclic, linear between samples); zero
/// when there is none.
pub fn at(surge: &[Vec3], u: f32) -> Vec3 {
    match crate::math::cyclic_samples(surge.len(), u) {
        Some((i, j, f)) => surge[i].lerp(surge[j], f),
        None => Vec3::ZERO,
    }
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    if b <= a {
        return if x >= a { 1.0 } else { 0.0 };
    }
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A leg whose stance is at `stance` of `n` samples, with these key
    /// times (relative to stance). (Also the `floor` tests' leg.)
    pub(crate) fn times(
        n: usize,
        stance: usize,
        lift: f32,
        liftoff: f32,
        strike: f32,
        land: f32,
    ) -> LegCycle {
        LegCycle {
            stance_time: stance as f32 / n as f32,
            lift_time: lift,
            liftoff_time: liftoff,
            strike_time: strike,
            land_time: land,
            postlift_time: liftoff,
            preland_time: strike,
            stance_position: Vec3::ZERO,
            foot_direction: Vec3::Z,
            cycle_distance: 1.0,
            cycle_direction: Vec3::Z,
            slide: Vec3::ZERO,
            trajectory: Vec::new(),
        }
    }

    /// A foot planted from 0.7 to 0.3 of the cycle (stance at 0), sliding
    /// back along -Z by `slide(t)` and swinging forward in between, on the
    /// floor.
    fn leg(n: usize, stance: usize, slide: impl Fn(f32) -> f32) -> LegCurves {
        standing_at(n, stance, slide, |_| 0.0)
    }

    /// [`leg`] with the foot's heel at `height(t)` (its toe a centimetre
    /// higher), t from stance in -0.5..0.5.
    fn standing_at(
        n: usize,
        stance: usize,
        slide: impl Fn(f32) -> f32,
        height: impl Fn(f32) -> f32,
    ) -> LegCurves {
        let t = |i: usize| {
            let t = ((i + n - stance) % n) as f32 / n as f32;
            if t > 0.5 {
                t - 1.0
            } else {
                t
            }
        };
        let base: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.0, height(t(i)), slide(t(i))))
            .collect();
        LegCurves {
            heel: base.iter().map(|b| *b - Vec3::Z * 0.05).collect(),
            toe: base
                .iter()
                .map(|b| *b + Vec3::new(0.0, 0.01, 0.1))
                .collect(),
            base,
            ..Default::default()
        }
    }

    #[test]
    fn steady_feet_need_no_surge() {
        let n = 200;
        let g = -0.01; // per sample
        let a = leg(n, 0, |t| g * t * n as f32);
        let b = leg(n, 100, |t| g * t * n as f32);
        let s = surge(
            &[a, b],
            &[
                times(n, 0, 0.3, 0.32, 0.68, 0.7),
                times(n, 100, 0.3, 0.32, 0.68, 0.7),
            ],
            Vec3::Z * g,
            3,
        );
        assert_eq!(s.len(), n);
        let max = s.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(max < 1e-4, "{max}");
    }

    #[test]
    fn a_foot_that_slows_in_its_stance_is_carried_by_the_body() {
        // The foot slides back at the ground's speed plus a wobble
        // 0.05 sin(2πt/0.6): the surge must cancel the wobble where the
        // foot is down, so base + surge moves steadily.
        let n = 400;
        let g = -0.005;
        let wobble = |t: f32| 0.05 * (std::f32::consts::TAU * t / 0.6).sin();
        let a = leg(n, 0, |t| g * t * n as f32 + wobble(t));
        let s = surge(
            std::slice::from_ref(&a),
            &[times(n, 0, 0.3, 0.3, 0.7, 0.7)],
            Vec3::Z * g,
            0,
        );
        // Inside the full-weight part of the contact the corrected base
        // moves at exactly g per sample.
        let lo = -(0.3 - MIN_RAMP) * n as f32;
        let hi = (0.3 - MIN_RAMP) * n as f32;
        for j in (lo as isize + 1)..(hi as isize - 1) {
            let i = j.rem_euclid(n as isize) as usize;
            let i1 = (i + 1) % n;
            let step = (a.base[i1] + s[i1]) - (a.base[i] + s[i]);
            assert!((step.z - g).abs() < 1e-4, "at {j}: {step}");
            assert!(step.x.abs() < 1e-6);
        }
        // Centred and periodic.
        let mean = s.iter().sum::<Vec3>() / n as f32;
        assert!(mean.length() < 1e-5);
        assert!(s.iter().all(|v| v.y == 0.0 && v.is_finite()));
    }

    #[test]
    fn feet_that_stand_off_the_floor_are_put_on_it_by_the_body() {
        // A walk whose left foot stands 0.02 over the floor and right 0.01
        // under it (each down 0.3 either side of its stance, half a cycle
        // apart), sliding steadily: the body comes down 0.02 while only
        // the left is down, up 0.01 while only the right is, and passes
        // between the two while both are; not centred on zero.
        let n = 200;
        let g = -0.01;
        let steady = |t: f32| g * t * n as f32;
        let left = standing_at(n, 0, steady, |_| 0.02);
        let right = standing_at(n, 100, steady, |_| -0.01);
        let s = surge(
            &[left.clone(), right.clone()],
            &[
                times(n, 0, 0.3, 0.32, 0.68, 0.7),
                times(n, 100, 0.3, 0.32, 0.68, 0.7),
            ],
            Vec3::Z * g,
            0,
        );
        assert_eq!(s.len(), n);
        // The left is in contact from -0.32 to 0.32 of the cycle, the
        // right from 0.18 to 0.82: only the left from -0.18 to 0.18.
        for j in -15..=15isize {
            let i = j.rem_euclid(n as isize) as usize;
            let standing = left.heel[i].y + s[i].y;
            assert!(standing.abs() < 1e-5, "left at {j}: {standing}");
            assert!(s[i].x.abs() < 1e-6 && s[i].z.abs() < 1e-4, "{:?}", s[i]);
        }
        for (j, (heel, offset)) in right.heel.iter().zip(&s).enumerate().take(116).skip(85) {
            let standing = heel.y + offset.y;
            assert!(standing.abs() < 1e-5, "right at {j}: {standing}");
        }
        // Both down (0.18 to 0.32): in between, moving from the one
        // height to the other.
        for j in 41..=59 {
            assert!(s[j].y > -0.02 && s[j].y < 0.01, "{j}: {}", s[j].y);
            assert!(
                s[j + 1].y >= s[j].y - 1e-6,
                "{j}: {} {}",
                s[j].y,
                s[j + 1].y
            );
        }
    }

    #[test]
    fn flights_are_bridged_and_sampling_is_cyclic() {
        let s = vec![Vec3::X, Vec3::Z, -Vec3::X, -Vec3::Z];
        assert!((at(&s, 0.125) - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-6);
        assert!((at(&s, 0.875) - Vec3::new(0.5, 0.0, -0.5)).length() < 1e-6);
        assert_eq!(at(&s, 1.0), Vec3::X);
        assert_eq!(at(&[], 0.3), Vec3::ZERO);
        assert_eq!(at(&s, f32::NAN), Vec3::ZERO);
        // No foot ever down: nothing.
        let a = leg(50, 0, |_| 0.0);
        assert!(surge(&[a], &[times(50, 0, 0.0, 0.0, 1.0, 1.0)], Vec3::Z, 1).is_empty());
    }
}
