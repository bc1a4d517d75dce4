//! SPEC 2.5–2.6: balance (which end of the foot is down) and the foot base,
//! the one point that slides along the ground while the foot is planted,
//! whichever part of it touches.

use glam::Vec3;

/// `atan(k (heel_y - toe_y) / foot_length) / π + 0.5`: 0 when the heel is
/// nearer the ground, 1 when the toe is; `k` sharpens the switch.
#[inline]
pub fn balance(heel: Vec3, toe: Vec3, foot_length: f32, k: f32) -> f32 {
    (k * (heel.y - toe.y) / foot_length.max(1e-6)).atan() / std::f32::consts::PI + 0.5
}

/// `heel (1 - balance) + (toe - heel_to_toe) balance`: the heel while the
/// heel is down, the toe shifted back by the stance foot vector while the
/// toe is down, so the base is continuous through the roll.
#[inline]
pub fn base(heel: Vec3, toe: Vec3, heel_to_toe: Vec3, balance: f32) -> Vec3 {
    heel * (1.0 - balance) + (toe - heel_to_toe) * balance
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balance_extremes() {
        let l = 0.25;
        assert!(balance(Vec3::ZERO, Vec3::new(0.0, 0.1, 0.25), l, 20.0) < 0.05);
        assert!(balance(Vec3::new(0.0, 0.1, 0.0), Vec3::new(0.0, 0.0, 0.25), l, 20.0) > 0.95);
        assert!((balance(Vec3::ZERO, Vec3::new(0.0, 0.0, 0.25), l, 20.0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn base_is_the_heel_position_either_way() {
        let h2t = Vec3::new(0.0, 0.0, 0.25);
        let heel = Vec3::new(0.1, 0.0, 0.3);
        // Heel down: base = heel. Toe down with the foot flat: toe - h2t = heel.
        assert_eq!(base(heel, heel + h2t, h2t, 0.0), heel);
        assert!((base(heel, heel + h2t, h2t, 1.0) - heel).length() < 1e-6);
    }
}
