//! Raising one point of a limb by a small height with the least turn of
//! its joints: the minimum-norm solution of the linearised problem (used
//! to lift a swinging foot out of the clip's floor,
//! `solver::floor_lift`).
//!
//! Turning joint `k` by `ω_k` (axis × angle) moves the end by
//! `ω_k × r_k`, `r_k` from the joint to the end, so its rise along `up` is
//! `ω_k · (r_k × up)`. The turns with the least `Σ |ω_k|²` that give a
//! rise `h` are
//!
//! ```text
//! ω_k = h (r_k × up) / Σ_j |r_j × up|²
//! ```
//!
//! — each joint turns in proportion to its lever, about the axis that
//! lifts the end most, so a long lever (the hip, when the leg slants)
//! does most of the work. The caller applies them and repeats for what
//! the linearisation left, or overshot (a step or two).

use glam::{Quat, Vec3};

/// Writes into `turns[k]` the turn (axis × angle, radians) of the joint at
/// `pivots[k]` that together raise `end` by `height` along unit `up`, to
/// first order, with the least sum of squared angles. Returns false,
/// writing zero turns, when no joint has a lever that raises the end
/// (shorter than `min_lever`: every joint straight above it), when
/// `turns` is shorter than `pivots`, or for non-finite input.
pub fn least_turn_lift(
    pivots: &[Vec3],
    end: Vec3,
    up: Vec3,
    height: f32,
    min_lever: f32,
    turns: &mut [Vec3],
) -> bool {
    let n = pivots.len();
    if turns.len() < n {
        return false;
    }
    turns[..n].fill(Vec3::ZERO);
    if !(end.is_finite() && up.is_finite() && height.is_finite()) {
        return false;
    }
    let levers = pivots.iter().map(|&p| (end - p).cross(up));
    let total: f32 = levers.clone().map(Vec3::length_squared).sum();
    if !(total.is_finite() && total > min_lever * min_lever) {
        return false;
    }
    for (turn, lever) in turns.iter_mut().zip(levers) {
        *turn = lever * (height / total);
    }
    true
}

/// Applies `turns` down a chain of `points` (the joints the turns are
/// for, then any points the last one carries, such as the end): each
/// turn, about its joint as the turns before it have moved it, carries
/// every point after it.
pub fn turn_down_chain(points: &mut [Vec3], turns: &[Vec3]) {
    for (k, turn) in turns.iter().enumerate().take(points.len()) {
        let q = Quat::from_scaled_axis(*turn);
        let pivot = points[k];
        for p in &mut points[k + 1..] {
            *p = pivot + q * (*p - pivot);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raises_the_end_by_the_height_to_first_order() {
        // A slanting leg: hip, knee, ankle, and a toe behind and below.
        let start = [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.55, -0.15),
            Vec3::new(0.0, 0.12, -0.3),
            Vec3::new(0.0, -0.02, -0.38),
        ];
        let mut points = start;
        let mut turns = [Vec3::ZERO; 3];
        let rise = |points: &[Vec3; 4]| points[3].y - start[3].y;
        assert!(least_turn_lift(
            &points[..3],
            points[3],
            Vec3::Y,
            0.01,
            1e-3,
            &mut turns
        ));
        turn_down_chain(&mut points, &turns);
        assert!((rise(&points) - 0.01).abs() < 5e-4, "{}", rise(&points));
        // A second step takes the rest.
        let left = 0.01 - rise(&points);
        assert!(least_turn_lift(
            &points[..3],
            points[3],
            Vec3::Y,
            left,
            1e-3,
            &mut turns
        ));
        turn_down_chain(&mut points, &turns);
        assert!((rise(&points) - 0.01).abs() < 1e-5, "{}", rise(&points));
        // The segments keep their lengths.
        for k in 0..3 {
            let (a, b) = (
                start[k].distance(start[k + 1]),
                points[k].distance(points[k + 1]),
            );
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn no_other_turns_raise_it_as_much_for_less() {
        // Minimum norm: any other turns giving the same first-order rise
        // (the solution plus something with no rise) are larger.
        let pivots = [Vec3::new(0.1, 1.0, 0.2), Vec3::new(0.0, 0.5, 0.0)];
        let end = Vec3::new(-0.1, 0.0, 0.3);
        let mut turns = [Vec3::ZERO; 2];
        assert!(least_turn_lift(
            &pivots,
            end,
            Vec3::Y,
            0.02,
            1e-3,
            &mut turns
        ));
        let norm = |t: &[Vec3]| t.iter().map(|v| v.length_squared()).sum::<f32>();
        let rise = |t: &[Vec3]| {
            t.iter()
                .zip(&pivots)
                .map(|(w, &p)| w.dot((end - p).cross(Vec3::Y)))
                .sum::<f32>()
        };
        assert!((rise(&turns) - 0.02).abs() < 1e-6);
        // Shift rise from one joint to the other, or turn about an axis
        // that does not lift: same rise, larger norm.
        let l0 = (end - pivots[0]).cross(Vec3::Y);
        let l1 = (end - pivots[1]).cross(Vec3::Y);
        for e in [0.05f32, -0.05, 0.2] {
            let shifted = [
                turns[0] + l0 * (e / l0.length_squared()),
                turns[1] - l1 * (e / l1.length_squared()),
            ];
            assert!((rise(&shifted) - 0.02).abs() < 1e-5);
            assert!(norm(&shifted) > norm(&turns));
            let sideways = [turns[0] + Vec3::Y * e, turns[1]];
            assert!((rise(&sideways) - 0.02).abs() < 1e-5);
            assert!(norm(&sideways) > norm(&turns));
        }
    }

    #[test]
    fn a_point_straight_below_every_joint_cannot_be_lifted_by_turning() {
        let pivots = [Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.5, 0.0)];
        let mut turns = [Vec3::ONE; 2];
        assert!(!least_turn_lift(
            &pivots,
            Vec3::ZERO,
            Vec3::Y,
            0.01,
            1e-3,
            &mut turns
        ));
        assert_eq!(turns, [Vec3::ZERO; 2]);
        // Bad input and a short buffer: nothing.
        assert!(!least_turn_lift(
            &pivots,
            Vec3::NAN,
            Vec3::Y,
            0.01,
            1e-3,
            &mut turns
        ));
        assert!(!least_turn_lift(
            &pivots,
            Vec3::X,
            Vec3::Y,
            0.01,
            1e-3,
            &mut turns[..1]
        ));
    }
}
