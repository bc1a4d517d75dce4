//! SPEC 4.5, first step: lower the hips when a leg cannot reach its
//! target. Each leg can reach anything within its length of its hip, a
//! sphere round the target as seen from the hip; moving the pelvis along
//! the character's down axis is a line. Their intersection tells how far
//! down the pelvis must go for that leg; the body goes down as far as the
//! neediest leg asks, within a cap.

use glam::Vec3;

/// One leg's view: where its hip is, where its ankle must go, and how far
/// it reaches (segment lengths × the extension the IK allows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    pub hip: Vec3,
    pub target: Vec3,
    pub length: f32,
}

/// How far (≥ 0) to move the hip along `-up` so it is within `length` of
/// `target`: the nearer intersection of the line with the sphere; where
/// the line misses the sphere, the point of closest approach.
pub fn lowering_for(leg: &Reach, up: Vec3) -> f32 {
    let rel = leg.hip - leg.target;
    let b = up.dot(rel);
    let c = rel.length_squared() - leg.length * leg.length;
    if c <= 0.0 {
        return 0.0; // already within reach
    }
    let disc = b * b - c;
    let d = if disc >= 0.0 { b - disc.sqrt() } else { b };
    d.max(0.0)
}

/// The pelvis offset along `-up` that lets every leg reach, capped at
/// `max` (the max IK adjustment distance). Non-finite input asks for no
/// lowering.
pub fn hip_lowering(legs: &[Reach], up: Vec3, max: f32) -> f32 {
    let up = up.normalize_or(Vec3::Y);
    legs.iter()
        .filter(|l| l.hip.is_finite() && l.target.is_finite() && l.length.is_finite())
        .map(|l| lowering_for(l, up))
        .fold(0.0, f32::max)
        .min(max.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reachable_legs_need_no_lowering() {
        let l = Reach {
            hip: Vec3::new(0.0, 0.9, 0.0),
            target: Vec3::new(0.0, 0.1, 0.2),
            length: 0.9,
        };
        assert_eq!(hip_lowering(&[l], Vec3::Y, 0.5), 0.0);
    }

    #[test]
    fn a_foot_in_a_hole_lowers_the_hips_just_enough() {
        // Hip at 0.9, target straight below at -0.2 (a hole), leg 0.9:
        // the hip must come down to 0.7.
        let l = Reach {
            hip: Vec3::new(0.0, 0.9, 0.0),
            target: Vec3::new(0.0, -0.2, 0.0),
            length: 0.9,
        };
        assert!((hip_lowering(&[l], Vec3::Y, 0.5) - 0.2).abs() < 1e-5);
        // Off to the side: sphere-line intersection. Target 0.3 forward,
        // 1.0 below: need |(0, 0.9 - d - (-0.1), -0.3)| = 0.9.
        let l = Reach {
            hip: Vec3::new(0.0, 0.9, 0.0),
            target: Vec3::new(0.0, -0.1, 0.3),
            length: 0.9,
        };
        let d = hip_lowering(&[l], Vec3::Y, 0.5);
        let after = Vec3::new(0.0, 0.9 - d, 0.0);
        assert!(((after - l.target).length() - 0.9).abs() < 1e-5, "{d}");
    }

    #[test]
    fn the_neediest_leg_decides_and_the_cap_holds() {
        let a = Reach {
            hip: Vec3::new(0.1, 0.9, 0.0),
            target: Vec3::new(0.1, 0.0, 0.0),
            length: 0.9,
        };
        let b = Reach {
            hip: Vec3::new(-0.1, 0.9, 0.0),
            target: Vec3::new(-0.1, -0.3, 0.0),
            length: 0.9,
        };
        assert!((hip_lowering(&[a, b], Vec3::Y, 0.5) - 0.3).abs() < 1e-5);
        assert!((hip_lowering(&[a, b], Vec3::Y, 0.1) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn any_up_axis_and_bad_input() {
        // On a planet's side, up = +X.
        let l = Reach {
            hip: Vec3::new(0.9, 0.0, 0.0),
            target: Vec3::new(-0.2, 0.0, 0.0),
            length: 0.9,
        };
        assert!((hip_lowering(&[l], Vec3::X, 0.5) - 0.2).abs() < 1e-5);
        let bad = Reach {
            target: Vec3::NAN,
            ..l
        };
        assert_eq!(hip_lowering(&[bad], Vec3::X, 0.5), 0.0);
        // A target far to the side: the line misses the sphere; lower to
        // the closest approach, not beyond.
        let side = Reach {
            hip: Vec3::new(0.0, 0.9, 0.0),
            target: Vec3::new(2.0, 0.0, 0.0),
            length: 0.9,
        };
        assert!((hip_lowering(&[side], Vec3::Y, 5.0) - 0.9).abs() < 1e-5);
    }
}
