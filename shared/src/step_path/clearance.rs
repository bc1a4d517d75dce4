//! "Better: sample the terrain under the path" (SPEC 4.3). The arc over
//! the two footprints' ground planes clears a step edge only when the
//! edge lies between them on those planes; a crate in the middle of a
//! long step, or a riser right in front of the toe at liftoff, is not
//! on either plane. So each tick of a flight the ground is probed under
//! the foot and a little ahead of it, and the foot base is raised until
//! the foot's lowest point clears the highest ground there, with the
//! ground ahead of the toe allowed to be higher by as much as it is far
//! away (a 45° approach), so the foot rises before it reaches a face
//! instead of at it.

use super::arc::FlightEnds;
use crate::terrain::{Ground, Ray};
use glam::Vec3;

/// Where the foot is this tick of its flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootInFlight {
    /// The foot base on the step path (world).
    pub base: Vec3,
    /// Heel → toe, world (its length is the foot's): level, or tilted as
    /// the foot will be (to a slope), when the points along it are probed
    /// at their own heights.
    pub foot: Vec3,
    /// Unit direction of travel of the step, along the ground plane.
    pub ahead: Vec3,
    /// How far the foot's lowest point (heel or toe) hangs below the base
    /// along up (negative when both ends are above it: the base is a
    /// reference point of the animated foot, and a foot turned about its
    /// ankle carries its ends away from it).
    pub hang: f32,
    /// The least distance the probes ahead of the toe look (a point foot
    /// has no length to measure by; the caller passes a fraction of the
    /// leg length).
    pub min_reach_ahead: f32,
    /// How much the ground ahead of the toe counts, 0..1: the caller fades
    /// it out as the foot comes in to land, where it stops short of what
    /// lies ahead and must meet its footprint exactly.
    pub look_ahead: f32,
}

/// The step shape's forward fraction `f` (0 at the footprint the foot
/// left, 1 at the one it lands on), with the animator's flourish past
/// either end — a paw that reaches beyond its landing spot before settling
/// back, or starts behind its liftoff spot — kept only where the ground
/// there continues that footprint's surface. Where it does not (a riser
/// just beyond a toe planted short of it, the one behind a heel that left
/// a stair's back edge) the flourish would put the foot into the step, so
/// `f` is held at the footprint. `foot` is heel → toe along the ground;
/// `tol` how far off the footprint's plane still counts as the same
/// surface; `reach` bounds the probes (the max step height).
pub fn bounded_reach(
    ground: &dyn Ground,
    ends: &FlightEnds,
    foot: Vec3,
    up: Vec3,
    f: f32,
    tol: f32,
    reach: f32,
) -> f32 {
    if (0.0..=1.0).contains(&f) || !f.is_finite() || reach <= 0.0 {
        return f;
    }
    let (end, normal) = if f > 1.0 {
        (ends.to, ends.to_normal)
    } else {
        (ends.from, ends.from_normal)
    };
    let heel = ends.from.lerp(ends.to, f);
    for p in [heel, heel + foot] {
        let ray = Ray::new(p + up * reach, -up, 2.0 * reach);
        if let Some(hit) = ground.raycast(&ray) {
            if (hit.point - end).dot(normal) > tol {
                return f.clamp(0.0, 1.0);
            }
        }
    }
    f
}

/// Fractions of the foot length at which the ground is probed, from the
/// heel: under the foot, just beyond the toe tip, and ahead of it.
const PROBES: [f32; 5] = [0.0, 0.5, 1.1, 1.6, 2.1];

/// How much (≥ 0, along `up`) the foot base must rise so the foot clears
/// the ground under and ahead of it by `margin`. `reach` bounds the probes
/// vertically (the max step height): ground higher than that above the
/// base is a wall the step is not going over, and is ignored.
pub fn clearance(
    ground: &dyn Ground,
    foot: &FootInFlight,
    up: Vec3,
    margin: f32,
    reach: f32,
) -> f32 {
    let length = foot.foot.length();
    if !(length.max(foot.min_reach_ahead) > 0.0
        && reach > 0.0
        && foot.base.is_finite()
        && up.is_finite())
    {
        return 0.0;
    }
    let along = foot.foot.normalize_or(foot.ahead);
    let hang = if foot.hang.is_finite() {
        foot.hang
    } else {
        0.0
    };
    let mut need = 0.0f32;
    for x in PROBES {
        let unit = length.max(foot.min_reach_ahead);
        let at = if x <= 1.0 {
            foot.base + along * (x * length)
        } else {
            foot.base + foot.foot + foot.ahead * ((x - 1.0) * unit)
        };
        let ray = Ray::new(at + up * reach, -up, 2.0 * reach);
        let Some(hit) = ground.raycast(&ray) else {
            continue;
        };
        // Ahead of the toe the ground may be higher by its distance.
        let slack = (x - 1.1).max(0.0) * unit;
        // Measured from that point of the foot (a foot tilted to a slope
        // has its toe higher than its heel), less what hangs below it.
        let rise = hit.point.dot(up) + margin - slack - (at.dot(up) - hang);
        let weight = if x > 1.0 {
            foot.look_ahead.clamp(0.0, 1.0)
        } else {
            1.0
        };
        need = need.max(rise * weight);
    }
    need
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{shapes, Aabb, Plane};

    fn foot_at(z: f32, y: f32) -> FootInFlight {
        FootInFlight {
            base: Vec3::new(0.0, y, z),
            foot: Vec3::new(0.0, 0.0, 0.25),
            ahead: Vec3::Z,
            hang: 0.0,
            min_reach_ahead: 0.0,
            look_ahead: 1.0,
        }
    }

    #[test]
    fn a_paw_reaching_past_its_landing_spot_stops_short_of_a_riser() {
        // Step 1 is a block over z in 0..0.35 with its top at 0.2; the
        // foot lands on the floor just short of it (heel 0.25 before, toe
        // 0.02 before), coming from further back.
        let g = shapes::stairs(0.2, 0.35, 3, 2.0).unwrap();
        let foot = Vec3::new(0.0, 0.0, 0.23);
        let ends = FlightEnds {
            from: Vec3::new(0.0, 0.0, -0.6),
            from_normal: Vec3::Y,
            to: Vec3::new(0.0, 0.0, -0.25),
            to_normal: Vec3::Y,
        };
        let f = |x| bounded_reach(&g, &ends, foot, Vec3::Y, x, 0.02, 1.0);
        // Inside the step: as the animator made it.
        assert_eq!(f(0.4), 0.4);
        // 1.2 would put the toe 0.05 into the riser: held at the footprint.
        assert_eq!(f(1.2), 1.0);
        // 1.02 keeps the toe just short of it: the flourish stays.
        assert_eq!(f(1.02), 1.02);
        // Behind the liftoff spot on open floor: kept.
        assert_eq!(f(-0.1), -0.1);
        // On one slope the flourish runs on along the same surface.
        let ramp = shapes::slope(20.0, 2.0, 4.0).unwrap();
        let t = 20f32.to_radians().tan();
        let n = Vec3::new(0.0, 1.0, -t).normalize();
        let on = |z: f32| Vec3::new(0.0, z * t, z);
        let up_ramp = FlightEnds {
            from: on(0.5),
            from_normal: n,
            to: on(1.0),
            to_normal: n,
        };
        assert_eq!(
            bounded_reach(
                &ramp,
                &up_ramp,
                Vec3::new(0.0, 0.23 * t, 0.23),
                Vec3::Y,
                1.2,
                0.02,
                1.0
            ),
            1.2
        );
        // Nothing to ask of a bad fraction.
        assert!(f(f32::NAN).is_nan());
    }

    #[test]
    fn flat_ground_below_needs_nothing() {
        let floor = Plane::horizontal(0.0).unwrap();
        assert_eq!(
            clearance(&floor, &foot_at(0.0, 0.1), Vec3::Y, 0.02, 1.0),
            0.0
        );
        // Just above the floor: rise to the margin.
        let need = clearance(&floor, &foot_at(0.0, 0.005), Vec3::Y, 0.02, 1.0);
        assert!((need - 0.015).abs() < 1e-5, "{need}");
    }

    #[test]
    fn a_foot_tilted_to_a_slope_is_probed_at_its_own_heights() {
        // A 20° ramp, the foot on it tilted with it, its heel (the base)
        // 1 cm above it: what is missing is the margin (1 cm) and the
        // ramp's rise over the probe just beyond the toe tip (0.1 foot
        // lengths ahead). (Measured from the base's height, the toe would
        // have been taken for 0.25 tan 20° = 9 cm under the ramp.)
        let ramp = shapes::slope(20.0, 2.0, 4.0).unwrap();
        let t = 20f32.to_radians().tan();
        let base = Vec3::new(0.0, 1.0 * t + 0.01, 1.0);
        let tilted = FootInFlight {
            base,
            foot: Vec3::new(0.0, t, 1.0).normalize() * 0.25,
            ahead: Vec3::Z,
            hang: 0.0,
            min_reach_ahead: 0.0,
            look_ahead: 1.0,
        };
        let need = clearance(&ramp, &tilted, Vec3::Y, 0.02, 1.0);
        assert!((need - (0.01 + 0.025 * t)).abs() < 1e-3, "{need}");
        // The same foot held level has its toe in the ramp: it must rise.
        let level = FootInFlight {
            foot: Vec3::new(0.0, 0.0, 0.25),
            ..tilted
        };
        let need = clearance(&ramp, &level, Vec3::Y, 0.02, 1.0);
        assert!((need - (0.275 * t + 0.01)).abs() < 2e-3, "{need}");
    }

    #[test]
    fn a_crate_under_the_toe_lifts_the_foot_over_it_and_one_ahead_less() {
        let crate_ = Aabb::new(Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.3, 2.0));
        let g = shapes::boxes(5.0, &[crate_]).unwrap();
        // Toe tip (1.1 × 0.25 ahead of the heel) over the crate's edge.
        let need = clearance(&g, &foot_at(0.75, 0.05), Vec3::Y, 0.02, 1.0);
        assert!((need - 0.27).abs() < 1e-4, "{need}");
        // Toe at 0.9: the probe 0.6 foot lengths beyond the heel's toe
        // end (1.05) is over the crate, with (1.6 − 1.1) × 0.25 = 0.125
        // of slack: 0.3 + 0.02 − 0.125 − 0.05.
        let need = clearance(&g, &foot_at(0.65, 0.05), Vec3::Y, 0.02, 1.0);
        assert!((need - 0.145).abs() < 1e-4, "{need}");
        // Coming in to land, what lies ahead no longer counts.
        let mut landing = foot_at(0.65, 0.05);
        landing.look_ahead = 0.0;
        assert_eq!(clearance(&g, &landing, Vec3::Y, 0.02, 1.0), 0.0);
        // Far away: nothing.
        let need = clearance(&g, &foot_at(-1.0, 0.05), Vec3::Y, 0.02, 1.0);
        assert_eq!(need, 0.0);
    }

    #[test]
    fn a_hanging_toe_counts_and_bad_input_asks_nothing() {
        let floor = Plane::horizontal(0.0).unwrap();
        let mut f = foot_at(0.0, 0.05);
        f.hang = 0.06;
        let need = clearance(&floor, &f, Vec3::Y, 0.02, 1.0);
        assert!((need - 0.03).abs() < 1e-5, "{need}");
        f.base = Vec3::NAN;
        assert_eq!(clearance(&floor, &f, Vec3::Y, 0.02, 1.0), 0.0);
    }
}
