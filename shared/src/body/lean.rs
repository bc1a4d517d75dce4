//! Leaning (SPEC 4.7): into acceleration (`accelerate_tilt`) and into
//! climbs (`climb_tilt`), with first-order smoothing whose rate is the
//! sensitivity (0 = the original's default: follow at once).

use glam::{Quat, Vec3};

/// Smoothed inputs of the lean, kept per character.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lean {
    /// Smoothed acceleration in the ground plane, m/s².
    pub acceleration: Vec3,
    /// Smoothed climb slope along the direction of travel (rise / run).
    pub climb: f32,
}

impl Lean {
    /// Advances the smoothing by `dt`. `sensitivity` is a rate in 1/s;
    /// zero or less means no smoothing. Frame-rate independent (exact
    /// exponential).
    pub fn update(
        &mut self,
        acceleration: Vec3,
        climb: f32,
        sensitivity_accel: f32,
        sensitivity_climb: f32,
        dt: f32,
    ) {
        let follow = |rate: f32| {
            if rate <= 0.0 {
                1.0
            } else {
                1.0 - (-rate * dt.max(0.0)).exp()
            }
        };
        if acceleration.is_finite() {
            self.acceleration = self
                .acceleration
                .lerp(acceleration, follow(sensitivity_accel));
        }
        if climb.is_finite() {
            self.climb += (climb - self.climb) * follow(sensitivity_climb);
        }
    }
}

/// The lean rotation (to pre-multiply onto the body's orientation): tilt
/// towards the acceleration by `accelerate_tilt` radians per m/s², and
/// forward into a climb by `climb_tilt` of the slope angle. `hugged_x` /
/// `hugged_z` (the ground hug amounts) take away the lean on axes the
/// ground already sets.
/// Largest lean about either axis, radians (30°).
pub const MAX_LEAN: f32 = 0.52;

pub fn lean_rotation(
    orientation: Quat,
    lean: &Lean,
    accelerate_tilt: f32,
    climb_tilt: f32,
    hugged_x: f32,
    hugged_z: f32,
) -> Quat {
    let up = orientation * Vec3::Y;
    let x = orientation * Vec3::X;
    let z = orientation * Vec3::Z;
    let a = lean.acceleration - up * lean.acceleration.dot(up);
    // Accelerating forward pitches the top forward (about +X by +angle
    // turns +Y towards +Z); sideways acceleration rolls about Z.
    let pitch = a.dot(z) * accelerate_tilt + lean.climb.atan() * climb_tilt;
    let roll = -a.dot(x) * accelerate_tilt;
    // Never more than MAX_LEAN either way: a tight turn's centripetal
    // acceleration must not lay the body on its side.
    let pitch = (pitch * (1.0 - hugged_z.clamp(0.0, 1.0))).clamp(-MAX_LEAN, MAX_LEAN);
    let roll = (roll * (1.0 - hugged_x.clamp(0.0, 1.0))).clamp(-MAX_LEAN, MAX_LEAN);
    if !(pitch.is_finite() && roll.is_finite()) {
        return Quat::IDENTITY;
    }
    (Quat::from_axis_angle(z, roll) * Quat::from_axis_angle(x, pitch)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leans_into_acceleration_and_climbs() {
        let lean = Lean {
            acceleration: Vec3::new(0.0, 0.0, 2.0),
            climb: 0.0,
        };
        let r = lean_rotation(Quat::IDENTITY, &lean, 0.02, 0.5, 0.0, 0.0);
        let up = r * Vec3::Y;
        assert!(
            (up.z - (0.04f32).sin()).abs() < 1e-5,
            "leans forward 0.04 rad: {up}"
        );
        let climb = Lean {
            acceleration: Vec3::ZERO,
            climb: 0.5,
        };
        let r = lean_rotation(Quat::IDENTITY, &climb, 0.02, 0.5, 0.0, 0.0);
        assert!(((r * Vec3::Y).z - (0.5 * 0.5f32.atan()).sin()).abs() < 1e-5);
        // Hugged on Z: no pitch lean.
        let r = lean_rotation(Quat::IDENTITY, &climb, 0.02, 0.5, 0.0, 1.0);
        assert!(r.angle_between(Quat::IDENTITY) < 1e-6);
    }

    #[test]
    fn smoothing_is_frame_rate_independent() {
        let (mut a, mut b) = (Lean::default(), Lean::default());
        a.update(Vec3::Z, 0.3, 4.0, 2.0, 0.1);
        b.update(Vec3::Z, 0.3, 4.0, 2.0, 0.05);
        b.update(Vec3::Z, 0.3, 4.0, 2.0, 0.05);
        assert!((a.acceleration - b.acceleration).length() < 1e-6);
        assert!((a.climb - b.climb).abs() < 1e-6);
        // Sensitivity 0 follows at once.
        let mut c = Lean::default();
        c.update(Vec3::X, 0.2, 0.0, 0.0, 0.016);
        assert_eq!((c.acceleration, c.climb), (Vec3::X, 0.2));
        c.update(Vec3::NAN, f32::NAN, 0.0, 0.0, 0.016);
        assert_eq!((c.acceleration, c.climb), (Vec3::X, 0.2));
    }
}
