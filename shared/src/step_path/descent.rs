//! Following the body down a long descent.
//!
//! SPEC 4.3 puts the swinging foot on the line between its two footprints
//! and lifts it by the animator's step shape. Where a step goes down much
//! further than that lift (RobotExpressive strides two leg lengths and
//! goes down ten stairs in one step), the body does not follow that line:
//! it walks ahead of the foot and goes down with the ground under it, so
//! halfway through the swing the line is high above where the animation
//! carries the foot, and the foot rose to the hips: the leg folded shut,
//! and its knee, with no plane left to keep, turned by up to 135° in one
//! tick.
//!
//! So on the way down the foot goes no higher above its animated place
//! (the clip's foot on the body as it stands) than the line puts it, less
//! the descent: it is lowered towards the animation by at most the step's
//! descent and never below the ground straight under it (the flight
//! clearance then raises it over whatever the lowered path would cut).
//! The lowering fades in and out over the swing, `sin(π s)`, so the foot
//! leaves and meets its footprints where the path does. Going up or on the
//! level nothing changes: there the line is what keeps the toe off the
//! risers ahead.

use super::FlightEnds;
use crate::terrain::{Ground, Ray};
use glam::Vec3;

/// How far to lower the flight path's point `on_path` (along `up`) at
/// progress `s` (0..1) of the step between `ends`, with the animated foot
/// base at `animated`; `reach` is how far above and below to look for the
/// ground (the max step height). All world space. Zero for non-finite
/// input.
pub fn descent_drop(
    ground: &dyn Ground,
    ends: &FlightEnds,
    on_path: Vec3,
    animated: Vec3,
    up: Vec3,
    reach: f32,
    s: f32,
) -> f32 {
    let (from, to) = (ends.from, ends.to);
    let finite = on_path.is_finite()
        && animated.is_finite()
        && from.is_finite()
        && to.is_finite()
        && up.is_finite()
        && reach.is_finite()
        && s.is_finite();
    if !finite || reach <= 0.0 {
        return 0.0;
    }
    let descent = (from - to).dot(up).max(0.0);
    let above = (on_path - animated).dot(up).clamp(0.0, descent);
    if above <= 0.0 {
        return 0.0;
    }
    // Never below the ground straight under the point (none found, or
    // the point already in it: no room).
    let room = ground
        .raycast(&Ray::new(on_path + up * reach, -up, 4.0 * reach))
        .map_or(0.0, |hit| (on_path - hit.point).dot(up))
        .max(0.0);
    above.min(room) * (std::f32::consts::PI * s.clamp(0.0, 1.0)).sin()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Plane;

    #[test]
    fn lowered_towards_the_animation_by_at_most_the_descent() {
        let g = Plane::horizontal(0.0).unwrap();
        let up = Vec3::Y;
        let drop = |on_path_y: f32, animated_y: f32, from_y: f32, s: f32| {
            let ends = FlightEnds {
                from: Vec3::new(0.0, from_y, 0.0),
                from_normal: up,
                to: Vec3::new(0.0, 0.0, 2.0),
                to_normal: up,
            };
            descent_drop(
                &g,
                &ends,
                Vec3::new(0.0, on_path_y, 1.0),
                Vec3::new(0.0, animated_y, 1.2),
                up,
                0.5,
                s,
            )
        };
        // Halfway (sin = 1): 0.5 above the animation, a 0.3 descent: 0.3.
        assert!((drop(1.0, 0.5, 0.3, 0.5) - 0.3).abs() < 1e-5);
        // A 0.8 descent: all of the 0.5.
        assert!((drop(1.0, 0.5, 0.8, 0.5) - 0.5).abs() < 1e-5);
        // A quarter of the way: sin(π/4) of it.
        let q = drop(1.0, 0.5, 0.8, 0.25);
        assert!(
            (q - 0.5 * std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5,
            "{q}"
        );
        // At the footprints, level, going up, or below the animation: none.
        assert_eq!(drop(1.0, 0.5, 0.8, 0.0), 0.0);
        assert!(drop(1.0, 0.5, 0.8, 1.0).abs() < 1e-6);
        assert_eq!(drop(1.0, 0.5, 0.0, 0.5), 0.0);
        assert_eq!(drop(1.0, 0.5, -0.4, 0.5), 0.0);
        assert_eq!(drop(0.4, 0.5, 0.8, 0.5), 0.0);
        // Never below the ground: 0.2 over it, the animation under it.
        assert!((drop(0.2, -0.3, 0.8, 0.5) - 0.2).abs() < 1e-5);
        // Already in the ground, or bad input: none.
        assert_eq!(drop(-0.1, -0.5, 0.8, 0.5), 0.0);
        assert_eq!(drop(f32::NAN, 0.5, 0.8, 0.5), 0.0);
        assert_eq!(drop(1.0, 0.5, 0.8, f32::INFINITY), 0.0);
    }
}
