//! The step trajectory between two footprints (SPEC 4.3, after Johansen
//! 2009 §6.5–6.6).
//!
//! Position along the step comes from the analysed step shape itself: its
//! forward coordinate runs 0 → 1 between liftoff and strike with the
//! animator's acceleration profile, so a step of any length keeps the
//! clip's timing. Its height is added along the character's up. Then, so
//! that a foot stepping up a stair does not drag its toe through the
//! riser, an arc `(2 h / π) sin(π s)` lifts the path by the height
//! difference the two footprints' ground planes imply.

use glam::Vec3;

/// The two ends of a flight: where the foot base leaves and lands, with the
/// ground normals there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightEnds {
    pub from: Vec3,
    pub from_normal: Vec3,
    pub to: Vec3,
    pub to_normal: Vec3,
}

/// The analysed step shape at relative cycle time `t` (fraction from
/// stance), linearly interpolated between samples, cyclic. An empty shape
/// gives the origin.
pub fn sample_trajectory(shape: &[Vec3], t: f32) -> Vec3 {
    let Some((i, j, u)) = crate::math::cyclic_samples(shape.len(), t) else {
        return Vec3::ZERO;
    };
    let a = shape[i];
    let b = shape[j];
    // The shape's z runs 0 → 1 over the flight and then repeats at 1 until
    // the next stance, where it wraps to 0: never interpolate across that
    // wrap.
    let b = if b.z < a.z - 0.5 {
        Vec3::new(b.x, b.y, b.z + 1.0)
    } else {
        b
    };
    a.lerp(b, u)
}

/// SPEC 4.3's lift for obstacles: with `mid` the middle of the flight,
/// each end's ground plane is `h = ((end − mid) · n) / (n · up)` above
/// `mid` along up; the larger is how much the path must rise mid-flight.
pub fn obstacle_lift(ends: &FlightEnds, up: Vec3) -> f32 {
    let mid = (ends.from + ends.to) * 0.5;
    let h = |end: Vec3, n: Vec3| {
        let d = n.dot(up);
        if d.abs() < 1e-3 {
            0.0
        } else {
            (end - mid).dot(n) / d
        }
    };
    h(ends.from, ends.from_normal)
        .max(h(ends.to, ends.to_normal))
        .max(0.0)
}

/// Where the foot base is at flight progress `s` (0 at liftoff, 1 at
/// strike): the step shape's forward fraction `shape.z` places it between
/// the ends, its height `shape.y` and sideways sway `shape.x` are added in
/// the frame of the step, and the obstacle arc on top.
///
/// The shape is in the clip's frame turned so the cycle runs along +Z
/// with +Y up (SPEC 2.10), so its +X is up × forward; the step's frame is
/// that frame turned to the step's forward and up, and the sway goes along
/// up × forward too.
pub fn flight_point(ends: &FlightEnds, up: Vec3, shape: Vec3, s: f32) -> Vec3 {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let along = ends.to - ends.from;
    let forward = (along - up * along.dot(up)).normalize_or_zero();
    let side = up.cross(forward).normalize_or_zero();
    let f = shape.z.clamp(-0.5, 1.5);
    let base = ends.from.lerp(ends.to, f);
    let arc =
        2.0 * obstacle_lift(ends, up) / std::f32::consts::PI * (std::f32::consts::PI * s).sin();
    base + up * (shape.y + arc) + side * shape.x
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn flat(from: Vec3, to: Vec3) -> FlightEnds {
        FlightEnds {
            from,
            from_normal: Vec3::Y,
            to,
            to_normal: Vec3::Y,
        }
    }

    #[test]
    fn the_ends_are_the_footprints() {
        let e = flat(Vec3::ZERO, Vec3::new(0.0, 0.0, 0.8));
        assert_eq!(
            flight_point(&e, Vec3::Y, Vec3::new(0.0, 0.0, 0.0), 0.0),
            e.from
        );
        assert!((flight_point(&e, Vec3::Y, Vec3::new(0.0, 0.0, 1.0), 1.0) - e.to).length() < 1e-6);
    }

    #[test]
    fn the_shape_keeps_the_animators_timing_for_any_step_length() {
        // Half-way along the shape's forward fraction is half-way along
        // the step, whatever its length; its height is added along up.
        for len in [0.3, 0.8, 1.6] {
            let e = flat(Vec3::ZERO, Vec3::new(0.0, 0.0, len));
            let p = flight_point(&e, Vec3::Y, Vec3::new(0.0, 0.12, 0.5), 0.5);
            assert!((p - Vec3::new(0.0, 0.12, len * 0.5)).length() < 1e-6, "{p}");
        }
    }

    #[test]
    fn stepping_up_a_stair_arcs_over_its_edge() {
        // From the floor onto a 0.2 m step 0.6 m ahead: the far end's plane
        // is 0.1 m above the middle, so mid-flight the path rises by
        // 2·0.1/π above the straight line.
        let e = flat(Vec3::ZERO, Vec3::new(0.0, 0.2, 0.6));
        assert!((obstacle_lift(&e, Vec3::Y) - 0.1).abs() < 1e-6);
        let p = flight_point(&e, Vec3::Y, Vec3::new(0.0, 0.0, 0.5), 0.5);
        let straight = Vec3::new(0.0, 0.1, 0.3);
        assert!(((p - straight).y - 0.2 / std::f32::consts::PI).abs() < 1e-5);
        // Same going down.
        let down = flat(Vec3::new(0.0, 0.2, 0.0), Vec3::new(0.0, 0.0, 0.6));
        assert!((obstacle_lift(&down, Vec3::Y) - 0.1).abs() < 1e-6);
        // Flat ground: no arc.
        assert_eq!(obstacle_lift(&flat(Vec3::ZERO, Vec3::Z), Vec3::Y), 0.0);
    }

    #[test]
    fn sideways_sway_is_the_clips_turned_to_the_step() {
        // The shape's frame is the clip's with the cycle along +Z: a step
        // along +Z keeps the clip's sideways offset as it is.
        let along_z = flat(Vec3::ZERO, Vec3::new(0.0, 0.0, 1.0));
        let p = flight_point(&along_z, Vec3::Y, Vec3::new(0.05, 0.0, 0.5), 0.5);
        assert!((p - Vec3::new(0.05, 0.0, 0.5)).length() < 1e-6, "{p}");
        // A step along +X is that frame turned a quarter turn about +Y,
        // which carries +X to −Z.
        let turn = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let along_x = flat(Vec3::ZERO, turn * Vec3::Z);
        let p = flight_point(&along_x, Vec3::Y, Vec3::new(0.05, 0.0, 0.5), 0.5);
        let expected = turn * Vec3::new(0.05, 0.0, 0.5);
        assert!((p - expected).length() < 1e-6, "{p} vs {expected}");
        assert!((p - Vec3::new(0.5, 0.0, -0.05)).length() < 1e-6, "{p}");
        // And any heading, and up along −Y (walking on a ceiling, or
        // under a planet's south pole): the shape turned as a whole.
        let upside = Quat::from_rotation_x(std::f32::consts::PI) * Quat::from_rotation_y(0.7);
        let e = FlightEnds {
            from: Vec3::ZERO,
            from_normal: upside * Vec3::Y,
            to: upside * Vec3::Z,
            to_normal: upside * Vec3::Y,
        };
        let shape = Vec3::new(-0.03, 0.1, 0.25);
        let p = flight_point(&e, upside * Vec3::Y, shape, 0.5);
        assert!(
            (p - upside * shape).length() < 1e-5,
            "{p} vs {}",
            upside * shape
        );
    }

    #[test]
    fn trajectory_sampling_interpolates_and_never_across_the_wrap() {
        let shape = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.1, 0.5),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        assert!((sample_trajectory(&shape, 0.125) - Vec3::new(0.0, 0.05, 0.25)).length() < 1e-6);
        // Between the last sample (z = 1) and the first (z = 0 of the
        // next cycle): stays at 1.
        assert!((sample_trajectory(&shape, 0.875).z - 1.0).abs() < 1e-6);
        assert_eq!(sample_trajectory(&[], 0.3), Vec3::ZERO);
        assert_eq!(sample_trajectory(&shape, f32::NAN), Vec3::ZERO);
    }
}
