//! SPEC 4.4–4.5 caps: the IK may move an ankle only so far from where the
//! animation put it (max IK adjustment distance) and turn a foot only so
//! far from its animated orientation (max foot rotation angle, 45°), so a
//! bad raycast or an impossible footprint bends the pose a little instead
//! of wrecking it.

use glam::{Quat, Vec3};

/// `target`, pulled back towards `animated` so it lies at most `max` away.
pub fn cap_displacement(animated: Vec3, target: Vec3, max: f32) -> Vec3 {
    if !target.is_finite() {
        return animated;
    }
    animated + (target - animated).clamp_length_max(max.max(0.0))
}

/// `target`, turned back towards `animated` so the two differ by at most
/// `max_angle` radians (along the shortest arc).
pub fn cap_rotation(animated: Quat, target: Quat, max_angle: f32) -> Quat {
    if !target.is_finite() || target.length_squared() < 1e-12 {
        return animated;
    }
    let target = target.normalize();
    let angle = animated.angle_between(target);
    let max_angle = max_angle.max(0.0);
    if angle <= max_angle {
        return target;
    }
    animated.slerp(target, max_angle / angle).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_is_capped_along_its_direction() {
        let a = Vec3::new(0.0, 0.1, 0.0);
        assert_eq!(
            cap_displacement(a, Vec3::new(0.0, 0.2, 0.0), 0.5),
            Vec3::new(0.0, 0.2, 0.0)
        );
        let c = cap_displacement(a, Vec3::new(0.0, 0.1, 2.0), 0.5);
        assert!((c - Vec3::new(0.0, 0.1, 0.5)).length() < 1e-6);
        assert_eq!(cap_displacement(a, Vec3::NAN, 0.5), a);
    }

    #[test]
    fn rotation_is_capped_at_the_angle() {
        let a = Quat::IDENTITY;
        let small = Quat::from_rotation_x(0.3);
        assert!(cap_rotation(a, small, 45f32.to_radians()).angle_between(small) < 1e-5);
        let big = Quat::from_rotation_x(100f32.to_radians());
        let c = cap_rotation(a, big, 45f32.to_radians());
        assert!((c.angle_between(a).to_degrees() - 45.0).abs() < 1e-3);
        // Still towards the target, about the same axis.
        assert!(c.angle_between(big) < big.angle_between(a));
        // q and -q are the same rotation: no detour the long way round.
        let c2 = cap_rotation(a, -small, 45f32.to_radians());
        assert!(c2.angle_between(small) < 1e-5);
        assert_eq!(cap_rotation(a, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), 1.0), a);
    }
}
