//! Turning a foot out of the clip's own floor.
//!
//! Real clips push an end of the foot through the floor they were
//! animated on: RobotExpressive's Walking swings its toe up to a tenth of
//! a leg under it early in the swing, the fox's front paws curl their toes
//! under it as they lift. Raising the whole foot until that end clears
//! (what the flight clearance and the ground guard do for whatever is
//! left) moves the ankle, and on a nearly straight leg a small move of the
//! ankle is a large bend of the knee: the fox's elbow turned by up to 45°
//! to lift a paw by 8 % of its leg. The smallest change that takes the
//! end out is to turn the foot about its ankle, the way the animator would
//! have had it not cut the floor: one joint, by the angle that lifts the
//! low end onto the floor.
//!
//! The turn is a pitch, about the foot's own side axis (horizontal, across
//! its heel → toe line), in the direction that raises the lower end. It
//! goes no further than
//! - what puts the low end on the floor,
//! - the foot level (past level the other end would be the low one: what
//!   is still under the floor then is a foot too low, for raising),
//! - the cap (what the caller leaves of the max foot rotation), and
//! - keeping the other end out of the floor, where turning pushes it down
//!   (a heel behind and below the ankle when the toe comes up).
//!
//! Heights are along +Y in the clip's character space; the floor is the
//! clip's floor height there.

use glam::{Quat, Vec3};

/// The rotation (character space, about the ankle) that turns the foot
/// with ends `heel` and `toe` hanging from `ankle` out of the floor at
/// height `floor`, by at most `max_angle` radians (see the module docs).
/// Identity when neither end is under the floor, or for non-finite input.
pub fn pitch_out_of_floor(ankle: Vec3, heel: Vec3, toe: Vec3, floor: f32, max_angle: f32) -> Quat {
    let finite = ankle.is_finite() && heel.is_finite() && toe.is_finite() && floor.is_finite();
    if !finite || max_angle.is_nan() || max_angle <= 0.0 || heel.y.min(toe.y) >= floor {
        return Quat::IDENTITY;
    }
    let f = toe - heel;
    let Some(forward) = Vec3::new(f.x, 0.0, f.z).try_normalize() else {
        // A foot pointing straight down or up has no pitch to speak of.
        return Quat::IDENTITY;
    };
    // Side axis: a positive turn about it takes forward towards up.
    let side = Vec3::new(-forward.z, 0.0, forward.x);
    // Lift the lower end: the toe by turning forward up, the heel by
    // turning it down (the same as forward up in the mirrored frame).
    let (sign, low, high) = if toe.y < heel.y {
        (1.0, toe, heel)
    } else {
        (-1.0, heel, toe)
    };
    let along = forward * sign;
    // Elevation of a vector in the turning plane, from `along` towards up.
    let elevation = |v: Vec3| v.y.atan2(v.dot(along));
    let radius = |v: Vec3| (v.dot(along).powi(2) + v.y * v.y).sqrt();
    let height = |v: Vec3, a: f32| ankle.y + radius(v) * (elevation(v) + a).sin();
    let to_low = low - ankle;
    let to_high = high - ankle;
    // The angle that puts the low end on the floor (none reaches it when
    // the ankle is more than the end's distance below the floor).
    let k = (floor - ankle.y) / radius(to_low).max(1e-9);
    let onto = if k > 1.0 {
        f32::INFINITY
    } else {
        k.max(-1.0).asin() - elevation(to_low)
    };
    let level = -elevation(f * sign);
    let mut angle = onto.min(level).min(max_angle).max(0.0);
    // Turning may push the other end down: keep it out of the floor (or
    // no deeper than it was), by halving into the largest angle that does.
    let keep = high.y.min(floor);
    if angle > 0.0 && height(to_high, angle) < keep {
        let (mut ok, mut bad) = (0.0f32, angle);
        for _ in 0..16 {
            let mid = 0.5 * (ok + bad);
            if height(to_high, mid) >= keep {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        angle = ok;
    }
    if angle <= 0.0 {
        return Quat::IDENTITY;
    }
    Quat::from_axis_angle(side * sign, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f32 = std::f32::consts::PI / 180.0;

    fn ends(q: Quat, ankle: Vec3, heel: Vec3, toe: Vec3) -> (Vec3, Vec3) {
        (ankle + q * (heel - ankle), ankle + q * (toe - ankle))
    }

    #[test]
    fn a_toe_under_the_floor_is_turned_up_onto_it() {
        // Ankle 0.1 over the floor, heel right under it at 0.05, toe 0.2
        // ahead and 0.05 under the floor.
        let ankle = Vec3::new(0.0, 0.1, 0.0);
        let heel = Vec3::new(0.0, 0.05, 0.0);
        let toe = Vec3::new(0.0, -0.05, 0.2);
        let q = pitch_out_of_floor(ankle, heel, toe, 0.0, 45.0 * DEG);
        let (h, t) = ends(q, ankle, heel, toe);
        assert!(t.y.abs() < 1e-5, "toe on the floor: {t}");
        assert!(h.y >= 0.0, "heel still out of it: {h}");
        // By hand: the toe is at elevation atan(-0.15 / 0.2) = -36.87°
        // and 0.25 from the ankle; on the floor at asin(-0.1 / 0.25) =
        // -23.58°: a turn of 13.29°, about -X (toe up along +Z).
        let angle = q.to_axis_angle();
        assert!((angle.1 - 13.29 * DEG).abs() < 0.01 * DEG, "{angle:?}");
        assert!((angle.0 - Vec3::NEG_X).length() < 1e-5, "{angle:?}");
    }

    #[test]
    fn a_foot_out_of_the_floor_or_bad_input_is_left_alone() {
        let ankle = Vec3::new(0.0, 0.1, 0.0);
        let heel = Vec3::new(0.0, 0.02, 0.0);
        let toe = Vec3::new(0.0, 0.0, 0.2);
        assert_eq!(
            pitch_out_of_floor(ankle, heel, toe, 0.0, 0.5),
            Quat::IDENTITY
        );
        let deep = Vec3::new(0.0, -0.1, 0.2);
        assert_eq!(
            pitch_out_of_floor(ankle, heel, deep, 0.0, 0.0),
            Quat::IDENTITY
        );
        assert_eq!(
            pitch_out_of_floor(Vec3::NAN, heel, deep, 0.0, 0.5),
            Quat::IDENTITY
        );
        assert_eq!(
            pitch_out_of_floor(ankle, heel, deep, f32::NAN, 0.5),
            Quat::IDENTITY
        );
        // Straight down: no side axis.
        let down = Vec3::new(0.0, -0.2, 0.0);
        assert_eq!(
            pitch_out_of_floor(ankle, ankle, down, 0.0, 0.5),
            Quat::IDENTITY
        );
    }

    #[test]
    fn the_turn_stops_at_level_and_at_the_cap() {
        // A level foot entirely under the floor: nothing a pitch can do.
        let ankle = Vec3::new(0.0, 0.0, 0.0);
        let heel = Vec3::new(0.0, -0.05, 0.0);
        let toe = Vec3::new(0.0, -0.05, 0.2);
        assert_eq!(
            pitch_out_of_floor(ankle, heel, toe, 0.0, 0.5),
            Quat::IDENTITY
        );
        // Toe down 30° with the ankle at the floor: the turn levels the
        // foot (30°) and goes no further, though the ends stay under.
        let toe = heel + 0.2 * Vec3::new(0.0, -(30.0 * DEG).sin(), (30.0 * DEG).cos());
        let q = pitch_out_of_floor(ankle, heel, toe, 0.0, 1.0);
        let (h, t) = ends(q, ankle, heel, toe);
        assert!((h.y - t.y).abs() < 1e-5, "level: {h} {t}");
        assert!((q.to_axis_angle().1 - 30.0 * DEG).abs() < 1e-3);
        // Capped at 10°.
        let q = pitch_out_of_floor(ankle, heel, toe, 0.0, 10.0 * DEG);
        assert!((q.to_axis_angle().1 - 10.0 * DEG).abs() < 1e-4);
    }

    #[test]
    fn a_low_heel_is_turned_up_and_the_other_end_kept_out() {
        // Heel strike: toe up, heel 0.02 under the floor, 0.06 behind the
        // ankle. Turning the heel up brings the toe down, not under.
        let ankle = Vec3::new(0.0, 0.08, 0.0);
        let heel = Vec3::new(0.0, -0.02, -0.06);
        let toe = Vec3::new(0.0, 0.06, 0.2);
        let q = pitch_out_of_floor(ankle, heel, toe, 0.0, 45.0 * DEG);
        let (h, t) = ends(q, ankle, heel, toe);
        assert!(h.y.abs() < 1e-5, "heel on the floor: {h}");
        assert!(t.y > 0.0 && t.y < toe.y, "toe lower, still out: {t}");
        // A foot turned toe-down whose heel, behind and below the ankle,
        // would go under as the toe comes up: the turn stops there.
        let ankle = Vec3::new(0.0, 0.03, 0.0);
        let heel = Vec3::new(0.0, 0.001, -0.1);
        let toe = Vec3::new(0.0, -0.1, 0.2);
        let q = pitch_out_of_floor(ankle, heel, toe, 0.0, 45.0 * DEG);
        let (h, t) = ends(q, ankle, heel, toe);
        assert!(q != Quat::IDENTITY);
        assert!(h.y > -1e-4, "heel kept out: {h}");
        assert!(t.y > toe.y, "toe raised: {t}");
    }
}
