//! Ground hugging: the plane through the feet, and the body rotation that
//! follows it on the chosen axes.

use glam::{Quat, Vec3};

/// The normal of the plane that best fits the footprints (least squares),
/// on the side of `up`. Fewer than three feet, or feet in a line, leave
/// the plane undefined in some direction; that direction keeps `up`.
pub fn ground_normal(feet: &[Vec3], up: Vec3) -> Vec3 {
    let up = up.normalize_or(Vec3::Y);
    if feet.len() < 3 || feet.iter().any(|p| !p.is_finite()) {
        return up;
    }
    let c = feet.iter().copied().sum::<Vec3>() / feet.len() as f32;
    // Fit height along `up` as a linear function of the two tangent
    // coordinates: h = a·u + b·v + d. The normal is up − a·U − b·V.
    let (tu, tv) = up.any_orthonormal_pair();
    let (mut suu, mut suv, mut svv, mut suh, mut svh) = (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for p in feet {
        let d = *p - c;
        let (u, v, h) = (d.dot(tu), d.dot(tv), d.dot(up));
        suu += u * u;
        suv += u * v;
        svv += v * v;
        suh += u * h;
        svh += v * h;
    }
    let det = suu * svv - suv * suv;
    let scale = (suu + svv).max(1e-12);
    if det.abs() < 1e-6 * scale * scale {
        return up;
    }
    let a = (suh * svv - svh * suv) / det;
    let b = (svh * suu - suh * suv) / det;
    (up - tu * a - tv * b).normalize_or(up)
}

/// The rotation (to pre-multiply onto the body's orientation) that tilts
/// its up towards `normal`: `hug_z` of the pitch (about the body's X, so
/// its Z follows the slope) and `hug_x` of the roll (about its Z, so its X
/// follows), each 0–1.
pub fn hug_rotation(orientation: Quat, normal: Vec3, hug_x: f32, hug_z: f32) -> Quat {
    if !normal.is_finite() || normal.length_squared() < 1e-12 {
        return Quat::IDENTITY;
    }
    let up = orientation * Vec3::Y;
    let x = orientation * Vec3::X;
    let z = orientation * Vec3::Z;
    let n = normal.normalize();
    // Pitch: the normal seen in the body's Y–Z plane; roll: in its X–Y plane.
    let pitch = (-n.dot(z)).atan2(n.dot(up));
    let roll = n.dot(x).atan2(n.dot(up));
    let pitch_q = Quat::from_axis_angle(x, -pitch * hug_z.clamp(0.0, 1.0));
    let roll_q = Quat::from_axis_angle(z, -roll * hug_x.clamp(0.0, 1.0));
    (roll_q * pitch_q).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_of_four_feet_on_a_slope() {
        // Rising 0.5 per metre along +Z.
        let feet = [
            Vec3::new(-0.1, 0.0, 0.0),
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(-0.1, 0.25, 0.5),
            Vec3::new(0.1, 0.25, 0.5),
        ];
        let n = ground_normal(&feet, Vec3::Y);
        let expect = Vec3::new(0.0, 1.0, -0.5).normalize();
        assert!((n - expect).length() < 1e-5, "{n}");
        // Two feet leave it undefined: up.
        assert_eq!(ground_normal(&feet[..2], Vec3::Y), Vec3::Y);
        // Feet in a line: up.
        let line = [Vec3::ZERO, Vec3::Z, Vec3::Z * 2.0];
        assert_eq!(ground_normal(&line, Vec3::Y), Vec3::Y);
    }

    #[test]
    fn hugging_z_pitches_the_body_along_the_slope() {
        let n = Vec3::new(0.0, 1.0, -0.5).normalize(); // uphill ahead
        let r = hug_rotation(Quat::IDENTITY, n, 0.0, 1.0);
        let up = r * Vec3::Y;
        assert!((up - n).length() < 1e-5, "{up}");
        // Nose up: forward now points uphill.
        assert!((r * Vec3::Z).y > 0.4);
        // Half the hug: half the pitch.
        let half = hug_rotation(Quat::IDENTITY, n, 0.0, 0.5);
        let full_angle = Vec3::Y.angle_between(n);
        assert!(((half * Vec3::Y).angle_between(Vec3::Y) - full_angle / 2.0).abs() < 1e-5);
        // No hug on Z: a pure pitch slope does nothing.
        assert!(hug_rotation(Quat::IDENTITY, n, 1.0, 0.0).angle_between(Quat::IDENTITY) < 1e-5);
    }

    #[test]
    fn hugging_x_rolls_on_a_side_slope() {
        let n = Vec3::new(0.3, 1.0, 0.0).normalize();
        let r = hug_rotation(Quat::IDENTITY, n, 1.0, 0.0);
        assert!(((r * Vec3::Y) - n).length() < 1e-5);
        assert_eq!(
            hug_rotation(Quat::IDENTITY, Vec3::NAN, 1.0, 1.0),
            Quat::IDENTITY
        );
    }
}
