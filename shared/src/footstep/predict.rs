//! SPEC 4.1: footprint prediction. While a foot is in the air its next
//! footprint is re-predicted every tick from where the character will be
//! when the foot arrives: straight ahead when it goes straight, along the
//! turning circle when it turns, with the leg's stance offset carried into
//! the predicted frame.
//!
//! "Up" is whatever the character's up is (a character may walk round a
//! small planet), so everything here is in world space with an explicit
//! up axis; nothing assumes +Y.

use glam::{Quat, Vec3};

/// The character's motion at the moment of prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Root position, world space.
    pub position: Vec3,
    /// Root orientation: character space (+Y up, +Z forward) → world.
    pub orientation: Quat,
    /// World velocity, m/s.
    pub velocity: Vec3,
    /// Turning rate about the character's up axis, rad/s (positive turns
    /// left, i.e. counter-clockwise seen from above).
    pub angular_speed: f32,
}

/// A predicted footprint: where the leg's stance point will be and how
/// the character will be turned then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// The leg's stance point, world space (before grounding).
    pub position: Vec3,
    /// The character's orientation at arrival.
    pub orientation: Quat,
    /// The root's position at arrival.
    pub root: Vec3,
}

/// Below this turning rate (rad/s) the circle is indistinguishable from a
/// line and the closed form would divide by ~0.
const STRAIGHT: f32 = 1e-4;

/// Predicts the footprint of a leg whose stance point sits at
/// `stance_offset` (character space, from the analysis) when the foot
/// lands `dt` seconds from now.
pub fn predict_footprint(motion: &Motion, stance_offset: Vec3, dt: f32) -> Prediction {
    let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
    let up = (motion.orientation * Vec3::Y).normalize_or(Vec3::Y);
    let w = if motion.angular_speed.is_finite() {
        motion.angular_speed
    } else {
        0.0
    };
    let v = if motion.velocity.is_finite() {
        motion.velocity
    } else {
        Vec3::ZERO
    };
    // Split the velocity into its part along up (climbing, kept linear) and
    // the part in the ground plane, which turns with the character.
    let v_up = up * v.dot(up);
    let v_flat = v - v_up;
    let angle = w * dt;
    let displacement = if w.abs() < STRAIGHT {
        v * dt
    } else {
        // ∫₀^dt R(w t) v dt for a rotation about `up`:
        // v sin(w dt)/w + (up × v)(1 − cos(w dt))/w.
        v_flat * (angle.sin() / w) + up.cross(v_flat) * ((1.0 - angle.cos()) / w) + v_up * dt
    };
    let root = motion.position + displacement;
    let orientation = (Quat::from_axis_angle(up, angle) * motion.orientation).normalize();
    Prediction {
        position: root + orientation * stance_offset,
        orientation,
        root,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion(velocity: Vec3, angular_speed: f32) -> Motion {
        Motion {
            position: Vec3::ZERO,
            orientation: Quat::IDENTITY,
            velocity,
            angular_speed,
        }
    }

    #[test]
    fn straight_ahead() {
        let p = predict_footprint(
            &motion(Vec3::new(0.0, 0.0, 1.4), 0.0),
            Vec3::new(0.1, 0.0, 0.0),
            0.5,
        );
        assert!((p.root - Vec3::new(0.0, 0.0, 0.7)).length() < 1e-6);
        assert!((p.position - Vec3::new(0.1, 0.0, 0.7)).length() < 1e-6);
        assert_eq!(p.orientation, Quat::IDENTITY);
    }

    #[test]
    fn along_the_turning_circle() {
        // 1 m/s forward turning left at 0.5 rad/s: a circle of radius 2 m
        // centred 2 m to the left (+X) of the start.
        let speed = 1.0;
        let w = 0.5;
        let r = speed / w;
        let centre = Vec3::new(r, 0.0, 0.0);
        for dt in [0.1, 0.5, 1.0, 3.0, 6.0] {
            let p = predict_footprint(&motion(Vec3::new(0.0, 0.0, speed), w), Vec3::ZERO, dt);
            assert!(
                ((p.root - centre).length() - r).abs() < 1e-4,
                "dt {dt}: {} off the circle",
                p.root
            );
            // The arc length travelled equals speed × dt: the angle swept
            // about the centre is w dt.
            let a0 = (Vec3::ZERO - centre).normalize();
            let a1 = (p.root - centre).normalize();
            let swept = a0.angle_between(a1);
            let expect = (w * dt) % std::f32::consts::TAU;
            let expect = expect.min(std::f32::consts::TAU - expect);
            assert!(
                (swept - expect).abs() < 1e-3,
                "dt {dt}: swept {swept}, expected {expect}"
            );
            // Facing along the circle: forward is the tangent.
            let forward = p.orientation * Vec3::Z;
            assert!(forward.dot(p.root - centre).abs() < 1e-3);
        }
    }

    #[test]
    fn the_circle_becomes_the_line_as_turning_stops() {
        let v = Vec3::new(0.3, 0.0, 1.2);
        let line = predict_footprint(&motion(v, 0.0), Vec3::new(0.1, 0.0, 0.2), 0.8);
        let almost = predict_footprint(&motion(v, 2e-3), Vec3::new(0.1, 0.0, 0.2), 0.8);
        assert!((line.position - almost.position).length() < 2e-3);
    }

    #[test]
    fn stance_offset_turns_with_the_character() {
        // A quarter turn to the left on the spot: the left foot's offset
        // (+X) turns with the body to behind it (−Z).
        let m = motion(Vec3::ZERO, std::f32::consts::FRAC_PI_2);
        let p = predict_footprint(&m, Vec3::new(0.1, 0.0, 0.0), 1.0);
        assert!(
            (p.position - Vec3::new(0.0, 0.0, -0.1)).length() < 1e-5,
            "{}",
            p.position
        );
    }

    #[test]
    fn up_need_not_be_y() {
        // A character on the side of a planet, up = +X, moving along +Z.
        let m = Motion {
            position: Vec3::new(10.0, 0.0, 0.0),
            orientation: Quat::from_rotation_z(-std::f32::consts::FRAC_PI_2),
            velocity: Vec3::new(0.0, 0.0, 1.0),
            angular_speed: 0.0,
        };
        assert!((m.orientation * Vec3::Y - Vec3::X).length() < 1e-6);
        let p = predict_footprint(&m, Vec3::new(0.0, 0.0, 0.0), 1.0);
        assert!((p.root - Vec3::new(10.0, 0.0, 1.0)).length() < 1e-5);
        // Turning about +X (the local up), not about world Y.
        let turning = Motion {
            angular_speed: 0.3,
            ..m
        };
        let q = predict_footprint(&turning, Vec3::ZERO, 1.0);
        assert!(
            (q.root.x - 10.0).abs() < 1e-5,
            "stays on its tangent plane: {}",
            q.root
        );
    }

    #[test]
    fn nonsense_input_predicts_standing_still() {
        let m = Motion {
            velocity: Vec3::NAN,
            angular_speed: f32::INFINITY,
            ..motion(Vec3::ZERO, 0.0)
        };
        let p = predict_footprint(&m, Vec3::X, f32::NAN);
        assert!(p.position.is_finite() && p.orientation.is_finite());
    }
}
