//! SPEC 4.2: grounding a predicted footprint. Rays go down (along the
//! character's up, whatever it is) at the predicted heel and toe; the
//! footprint takes the hit heights and turns to the ground's slope.
//! Ground steeper than the max slope is not stood on, nothing higher or
//! lower than the max step height is stepped to, and a foot never
//! straddles an edge: when the heel and toe land on different levels the
//! footprint slides, along the step, onto the level that holds most of
//! the foot, or onto the other if only that one is walkable or within the
//! leg's reach from touch-down to liftoff. Stepping up over a crest (a
//! convex edge: the heel on a slope, the toe on the level top) with its
//! ankle over the slope, the foot instead lies where predicted on the
//! slope, its toe over the top. A foot
//! longer than the level it lands on (a big robot's on narrow treads)
//! fits no level: it rests on the higher of its ends' levels, as far onto
//! it as the level holds (or where predicted, if the leg reaches only
//! that), the rest of it over the lower ground. When nothing valid is
//! found the footprint falls back towards where the foot already stands.

use crate::terrain::{Ground, Hit, Ray};
use glam::{Quat, Vec3};

/// What grounding needs besides the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundingParams {
    /// SPEC 4.8 max step height (scaled with the model).
    pub max_step_height: f32,
    /// Steeper ground is ignored, radians.
    pub max_slope: f32,
    /// Heel and toe heights differing by more than this (× foot length)
    /// mean an edge lies under the foot.
    pub edge_tolerance: f32,
}

impl GroundingParams {
    pub fn new(max_step_height: f32, max_slope_deg: f32) -> Self {
        Self {
            max_step_height,
            max_slope: max_slope_deg.to_radians(),
            edge_tolerance: 0.1,
        }
    }
}

/// The leg that will stand on a footprint: where its hip will be at
/// touch-down and at liftoff, and how long it is. A foot that must slide
/// off an edge has places to go (back onto the level it started on, on
/// past the edge, or resting where predicted on the higher level); the
/// leg may reach only some of them for the whole of its stance (a big
/// robot's foot pulled back most of a leg onto a landing is reached as it
/// lands but not by the time the body has walked on to its liftoff).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegReach {
    pub hip: Vec3,
    pub liftoff_hip: Vec3,
    pub length: f32,
    /// Where along the foot its ankle stands, 0 at the heel, 1 at the toe
    /// ([`Locomotion::ankle_along_foot`](crate::solver::Locomotion::ankle_along_foot)).
    pub ankle: f32,
}

impl LegReach {
    /// How well the leg reaches a foot at `heel`: 2 at touch-down and at
    /// liftoff, 1 at touch-down only, 0 not even then. Reaching is being
    /// no further from the hip across the ground (perpendicular to `up`)
    /// than its length, however far the hips are lowered.
    fn score(&self, heel: Vec3, up: Vec3) -> u8 {
        let reaches = |hip: Vec3| {
            let d = heel - hip;
            (d - up * d.dot(up)).length() <= self.length
        };
        match (reaches(self.hip), reaches(self.liftoff_hip)) {
            (true, true) => 2,
            (true, false) => 1,
            _ => 0,
        }
    }
}

/// A footprint on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// The foot base (heel end) on the ground.
    pub heel: Vec3,
    /// The toe end on the ground.
    pub toe: Vec3,
    /// Ground normal under the foot (unit).
    pub normal: Vec3,
    /// Foot orientation: +Z heel → toe, +Y the ground normal.
    pub orientation: Quat,
}

/// How the footprint was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grounding {
    /// Both ends on one walkable surface where predicted.
    Direct,
    /// Moved along the step off an edge.
    OffEdge,
    /// Nothing walkable there: moved back towards the fallback point.
    FellBack,
    /// Nothing walkable anywhere tried: kept at the predicted height.
    Ungrounded,
}

/// How far ground may rise into a resting foot's overhanging sole, as a
/// fraction of the foot's length (a 26 cm foot: 5 mm).
const SOLE_CLEARANCE: f32 = 0.02;

/// How far above the step height the rays start: a ray that began inside
/// a tall crate would see the floor under it, so the ray starts high
/// enough to see the crate's top, which is then rejected as too high.
const PROBE_ABOVE: f32 = 4.0;

/// The first walkable hit straight down through `at`, within the max step
/// height of `at`'s level.
fn cast(ground: &dyn Ground, at: Vec3, up: Vec3, p: &GroundingParams) -> Option<Hit> {
    let h = p.max_step_height.max(1e-4);
    let start = h * PROBE_ABOVE;
    let hit = ground.raycast(&Ray::new(at + up * start, -up, start + h))?;
    let rise = (hit.point - at).dot(up);
    (rise.abs() <= h && hit.normal.dot(up) >= p.max_slope.cos()).then_some(hit)
}

/// Grounds a foot whose base (heel end) is predicted at `heel` and whose
/// heel → toe vector there is `foot` (both at the character's current
/// ground level), `up` being the character's up. `fallback` is where the
/// foot stands now: if the prediction is not walkable the footprint moves
/// back towards it. `reach`, when given, is the leg at touch-down: off an
/// edge the foot goes to the side the leg can reach.
pub fn ground_footprint(
    ground: &dyn Ground,
    heel: Vec3,
    foot: Vec3,
    up: Vec3,
    fallback: Vec3,
    reach: Option<&LegReach>,
    params: &GroundingParams,
) -> (Footprint, Grounding) {
    let up = up.normalize_or(Vec3::Y);
    let length = foot.length();
    // Try the prediction, then points nearer the fallback.
    for (k, f) in [0.0f32, 0.25, 0.5, 0.75, 1.0].into_iter().enumerate() {
        let h = heel.lerp(fallback, f);
        if let Some((fp, edge)) = try_at(ground, h, foot, up, length, reach, params) {
            let how = match (k, edge) {
                (0, false) => Grounding::Direct,
                (0, true) => Grounding::OffEdge,
                _ => Grounding::FellBack,
            };
            return (fp, how);
        }
    }
    let fp = Footprint {
        heel,
        toe: heel + foot,
        normal: up,
        orientation: orientation(foot, up),
    };
    (fp, Grounding::Ungrounded)
}

fn try_at(
    ground: &dyn Ground,
    heel: Vec3,
    foot: Vec3,
    up: Vec3,
    length: f32,
    reach: Option<&LegReach>,
    p: &GroundingParams,
) -> Option<(Footprint, bool)> {
    let hh = cast(ground, heel, up, p);
    let th = cast(ground, heel + foot, up, p);
    let tol = p.edge_tolerance * length.max(1e-3);
    match (hh, th) {
        (Some(a), Some(b)) if coplanar(&a, &b, tol) => Some((footprint(a, b, up), false)),
        (None, None) => None,
        // Different levels, or one end over nothing walkable (a hole, a
        // steep face): an edge under the foot.
        _ => off_edge(ground, heel, foot, up, hh, th, reach, p).map(|f| (f, true)),
    }
}

/// Whether two hits lie on one surface: each lies within `tol` of the
/// other's tangent plane (a slope is one surface; a step edge is not).
fn coplanar(a: &Hit, b: &Hit, tol: f32) -> bool {
    let d = b.point - a.point;
    d.dot(a.normal).abs() <= tol && d.dot(b.normal).abs() <= tol
}

/// Finds the edge between the heel's and the toe's surface by bisection
/// and slides the foot fully onto the one that holds more of it, unless
/// only the other side can be stood on or reached (or, stepping up over a
/// crest, it can lie where predicted on the slope under its ankle).
#[allow(clippy::too_many_arguments)]
fn off_edge(
    ground: &dyn Ground,
    heel: Vec3,
    foot: Vec3,
    up: Vec3,
    hh: Option<Hit>,
    th: Option<Hit>,
    reach: Option<&LegReach>,
    p: &GroundingParams,
) -> Option<Footprint> {
    let tol = p.edge_tolerance * foot.length();
    // Is the point a fraction `x` along the foot on the heel's side?
    let like_heel = |x: f32| {
        let h = cast(ground, heel + foot * x, up, p);
        match (&hh, &th) {
            (Some(a), _) => h.is_some_and(|h| coplanar(a, &h, tol)),
            (None, Some(b)) => !h.is_some_and(|h| coplanar(b, &h, tol)),
            (None, None) => false,
        }
    };
    let (mut lo, mut hi) = (0.0f32, 1.0f32); // heel level at lo, other at hi
    for _ in 0..10 {
        let mid = 0.5 * (lo + hi);
        if like_heel(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let edge = 0.5 * (lo + hi);
    // More than half the foot on the heel's level: pull it back so the
    // toe stops short of the edge; else push it forward past the edge.
    // (A foot longer than the leg's stride, like a big robot's, moves by
    // much either way: the side the leg can reach wins.)
    let margin = 0.02;
    let back = -(1.0 - edge + margin);
    let on = edge + margin;
    let sides = if edge >= 0.5 { [back, on] } else { [on, back] };
    // Each place the foot can go, in order of preference:
    // - stepping up across a convex edge (a crest: the heel on a slope,
    //   the toe on the level top past it) with the ankle, where the weight
    //   comes down, over the slope: lying where predicted on the slope,
    //   the toe over the top, which a convex edge keeps clear. A foot
    //   longer than the leg's stride (a big robot's) would otherwise slide
    //   half its length onto the top, out in front of a body still on the
    //   slope, and be dragged back by it. (Not stepping down: resting the
    //   same way on the upper level, toe over the drop, the body follows
    //   the higher feet, and the fox's hind legs then lost reach down
    //   stairs, 0 → 1.2 % of ticks; sliding there costs nothing.)
    // - the side that holds more of it, then the other side;
    // - (a foot longer than the level it lands on, like a big robot's on
    //   stairs whose treads are not half its length, fits neither) resting
    //   on the higher of its two ends' levels with the rest over the lower
    //   ground, as a person stands on the ball of the foot on a narrow
    //   stair: first slid on along that level as far as it holds, then
    //   where predicted.
    // The first the leg reaches for its whole stance wins; else the first
    // it reaches as it lands; else the first.
    let mut best: Option<(u8, Footprint)> = None;
    let rising = matches!((&hh, &th), (Some(a), Some(b)) if (b.point - a.point).dot(up) > 0.0);
    let ankle_on_slope = edge > reach.map_or(0.5, |r| r.ankle);
    let on_slope = std::iter::once_with(|| {
        hh.filter(|_| rising && ankle_on_slope)
            .and_then(|a| rest_on(ground, foot, up, a, 1.0, p))
    })
    .flatten();
    let coplanar_sides = sides.into_iter().filter_map(|shift| {
        let heel2 = heel + foot * shift;
        let (a, b) = (
            cast(ground, heel2, up, p)?,
            cast(ground, heel2 + foot, up, p)?,
        );
        coplanar(&a, &b, tol).then(|| footprint(a, b, up))
    });
    let resting = [Some(margin), None]
        .into_iter()
        .filter_map(|slide| overhang(ground, foot, up, hh, th, slide, p));
    for fp in on_slope.chain(coplanar_sides).chain(resting) {
        let score = reach.map_or(2, |r| r.score(fp.heel, up));
        if best.is_none_or(|(s, _)| score > s) {
            best = Some((score, fp));
        }
        if score == 2 {
            break;
        }
    }
    best.map(|(_, fp)| fp)
}

/// The footprint flat on the higher of the heel's and toe's hits (see
/// [`off_edge`]), if the rest of the foot is clear of the ground. With
/// `slide` (a margin, × foot length), the supported end first goes on
/// along its level, away from the rest of the foot, to that margin short
/// of the level's far edge: as much of the foot on the level as it holds.
/// Going up a stair whose tread is shorter than the foot, the toe goes on
/// towards the next riser and the heel hangs over one step less (a foot
/// one to two treads long); going down, the heel goes back towards the
/// riser behind it. None then if the end is already at that edge.
#[allow(clippy::too_many_arguments)]
fn overhang(
    ground: &dyn Ground,
    foot: Vec3,
    up: Vec3,
    hh: Option<Hit>,
    th: Option<Hit>,
    slide: Option<f32>,
    p: &GroundingParams,
) -> Option<Footprint> {
    // The supported end, and which way the rest of the foot lies from it.
    let (end, toward) = match (hh, th) {
        (Some(a), Some(b)) if (a.point - b.point).dot(up) >= 0.0 => (a, 1.0),
        (Some(_), Some(b)) | (None, Some(b)) => (b, -1.0),
        (Some(a), None) => (a, 1.0),
        (None, None) => return None,
    };
    let end = match slide {
        Some(margin) => along_level(ground, end, foot * -toward, up, margin, p)?,
        None => end,
    };
    rest_on(ground, foot, up, end, toward, p)
}

/// `end` moved along its level in the direction of `away` (its length the
/// foot's), to `margin` of that length short of where the level ends
/// (found by bisection within one length: past that the whole foot would
/// fit, which [`off_edge`] tries first). None if the level runs on for the
/// whole length, or ends within the margin.
fn along_level(
    ground: &dyn Ground,
    end: Hit,
    away: Vec3,
    up: Vec3,
    margin: f32,
    p: &GroundingParams,
) -> Option<Hit> {
    let away = away - up * away.dot(up);
    if !away.is_finite() || away.length_squared() < 1e-12 {
        return None;
    }
    let tol = p.edge_tolerance * away.length();
    let on_level =
        |x: f32| cast(ground, end.point + away * x, up, p).filter(|h| coplanar(&end, h, tol));
    if on_level(1.0).is_some() {
        return None;
    }
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..10 {
        let mid = 0.5 * (lo + hi);
        if on_level(mid).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if lo <= margin {
        return None;
    }
    on_level(lo - margin)
}

/// The footprint flat on the surface at `end` (a hit of the heel's or
/// the toe's ray), the rest of the foot lying from it `toward` the toe
/// (+1) or the heel (-1) at its full length, if that rest is clear of the
/// ground.
fn rest_on(
    ground: &dyn Ground,
    foot: Vec3,
    up: Vec3,
    end: Hit,
    toward: f32,
    p: &GroundingParams,
) -> Option<Footprint> {
    if !foot.is_finite() {
        return None;
    }
    let normal = end.normal.normalize_or(up);
    // The foot along the supported surface, at its own length.
    let along = (foot - normal * foot.dot(normal)).normalize_or_zero() * foot.length();
    if along == Vec3::ZERO {
        return None;
    }
    let other = end.point + along * toward;
    // Clear: straight down through the sole, from the step height above
    // it, the first ground met is below the sole (to within a hair: the
    // edge tolerance is for telling levels apart, far too much to let
    // ground into a foot).
    let h = p.max_step_height.max(1e-4);
    let tol = SOLE_CLEARANCE * foot.length();
    let clear = [0.25f32, 0.5, 0.75, 1.0].into_iter().all(|x| {
        let at = end.point + along * (toward * x);
        ground
            .raycast(&Ray::new(at + up * h, -up, 2.0 * h))
            .is_none_or(|hit| (hit.point - at).dot(up) <= tol)
    });
    if !clear {
        return None;
    }
    let (heel, toe) = if toward > 0.0 {
        (end.point, other)
    } else {
        (other, end.point)
    };
    Some(Footprint {
        heel,
        toe,
        normal,
        orientation: orientation(toe - heel, normal),
    })
}

fn footprint(heel: Hit, toe: Hit, up: Vec3) -> Footprint {
    let normal = (heel.normal + toe.normal).normalize_or(up);
    let foot = toe.point - heel.point;
    Footprint {
        heel: heel.point,
        toe: toe.point,
        normal,
        orientation: orientation(foot, normal),
    }
}

/// +Z along the foot, +Y as close to `normal` as that allows.
fn orientation(foot: Vec3, normal: Vec3) -> Quat {
    let z = foot.normalize_or(Vec3::Z);
    let x = normal.cross(z).normalize_or(Vec3::X);
    let y = z.cross(x);
    Quat::from_mat3(&glam::Mat3::from_cols(x, y, z)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{shapes, Plane};

    fn params() -> GroundingParams {
        GroundingParams::new(0.5, 60.0)
    }

    #[test]
    fn flat_ground_direct() {
        let g = Plane::horizontal(0.1).unwrap();
        let (f, how) = ground_footprint(
            &g,
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, 0.25),
            Vec3::Y,
            Vec3::ZERO,
            None,
            &params(),
        );
        assert_eq!(how, Grounding::Direct);
        assert!((f.heel - Vec3::new(0.0, 0.1, 1.0)).length() < 1e-5);
        assert!((f.toe - Vec3::new(0.0, 0.1, 1.25)).length() < 1e-5);
        assert!((f.orientation * Vec3::Z - Vec3::Z).length() < 1e-5);
    }

    #[test]
    fn a_slope_tilts_the_footprint() {
        let g = shapes::slope(20.0, 4.0, 6.0).unwrap();
        // Find a point on the incline: probe along z for a tilted normal,
        // each prediction at the height the ground has there.
        let up = Vec3::Y;
        let (f, how) = (-100..100)
            .filter_map(|i| {
                let z = i as f32 * 0.1;
                let y = g
                    .raycast(&Ray::new(Vec3::new(0.0, 50.0, z), -up, 100.0))?
                    .point
                    .y;
                let foot = Vec3::new(0.0, 0.0, 0.25);
                Some(ground_footprint(
                    &g,
                    Vec3::new(0.0, y, z),
                    foot,
                    up,
                    Vec3::ZERO,
                    None,
                    &params(),
                ))
            })
            .find(|(f, how)| {
                *how == Grounding::Direct && f.normal.angle_between(up).to_degrees() > 10.0
            })
            .expect("a footprint on the incline");
        assert_eq!(how, Grounding::Direct);
        assert!(
            (f.normal.angle_between(up).to_degrees() - 20.0).abs() < 0.5,
            "{}",
            f.normal
        );
        // The foot follows the incline.
        let pitch = (f.toe - f.heel).normalize().y.asin().to_degrees();
        assert!((pitch - 20.0).abs() < 0.5, "{pitch}");
    }

    /// Where the first riser of `shapes::stairs(0.18, ..)` stands, by
    /// probing along +Z.
    fn first_riser(g: &dyn Ground) -> f32 {
        (0..400)
            .map(|i| i as f32 * 0.01 - 1.0)
            .find(|&z| {
                g.raycast(&Ray::new(Vec3::new(0.0, 2.0, z), Vec3::NEG_Y, 4.0))
                    .is_some_and(|h| h.point.y > 0.09)
            })
            .expect("a riser")
    }

    #[test]
    fn a_foot_never_straddles_a_step_edge() {
        // Stairs: rise 0.18, tread 0.3. A foot 0.25 long whose heel is 0.1
        // before the first riser would put its toe on the step above.
        let g = shapes::stairs(0.18, 0.3, 4, 2.0).unwrap();
        let foot = Vec3::new(0.0, 0.0, 0.25);
        let up = Vec3::Y;
        let riser = first_riser(&g);
        for (heel_z, expect_level) in [(riser - 0.05, 0.18), (riser - 0.2, 0.0)] {
            let (f, how) = ground_footprint(
                &g,
                Vec3::new(0.0, 0.0, heel_z),
                foot,
                up,
                Vec3::ZERO,
                None,
                &params(),
            );
            assert!(
                matches!(how, Grounding::OffEdge | Grounding::Direct),
                "{how:?}"
            );
            assert!(
                (f.heel.y - f.toe.y).abs() < 1e-3,
                "straddles: heel {} toe {}",
                f.heel,
                f.toe
            );
            assert!(
                (f.heel.y - expect_level).abs() < 1e-3,
                "heel at {heel_z}: level {}",
                f.heel.y
            );
        }
    }

    #[test]
    fn off_an_edge_the_foot_goes_where_the_leg_reaches() {
        // The same first riser; a heel 0.05 before it puts most of the
        // foot on the step above, where it goes unless the leg, its hip
        // 0.4 back and 0.3 long, cannot reach that far: then it is pulled
        // back onto the level below.
        let g = shapes::stairs(0.18, 0.3, 4, 2.0).unwrap();
        let foot = Vec3::new(0.0, 0.0, 0.25);
        let up = Vec3::Y;
        let riser = first_riser(&g);
        let heel = Vec3::new(0.0, 0.0, riser - 0.05);
        let short = LegReach {
            hip: Vec3::new(0.0, 0.9, riser - 0.4),
            liftoff_hip: Vec3::new(0.0, 0.9, riser - 0.4),
            length: 0.3,
            ankle: 0.25,
        };
        let long = LegReach {
            length: 1.0,
            ..short
        };
        for (reach, level) in [(None, 0.18), (Some(&long), 0.18), (Some(&short), 0.0)] {
            let (f, how) = ground_footprint(&g, heel, foot, up, Vec3::ZERO, reach, &params());
            assert_eq!(how, Grounding::OffEdge, "{reach:?}");
            assert_flat_at(&f, level, &reach);
        }
    }

    fn assert_flat_at(f: &Footprint, level: f32, what: &dyn std::fmt::Debug) {
        assert!(
            (f.heel.y - level).abs() < 1e-3 && (f.toe.y - level).abs() < 1e-3,
            "{what:?}: heel {} toe {}, not at {level}",
            f.heel,
            f.toe
        );
    }

    #[test]
    fn off_an_edge_the_foot_goes_where_the_leg_reaches_until_liftoff() {
        // A heel 0.2 before the first riser: most of the foot is on the
        // floor, where it goes (pulled back 0.055), unless the body walks
        // on so far by liftoff (hip 0.9 past the riser, leg 1.0) that the
        // leg would no longer reach it there: then it goes on up.
        let g = shapes::stairs(0.18, 0.3, 4, 2.0).unwrap();
        let foot = Vec3::new(0.0, 0.0, 0.25);
        let riser = first_riser(&g);
        let heel = Vec3::new(0.0, 0.0, riser - 0.2);
        let hip = Vec3::new(0.0, 0.9, riser - 0.4);
        let stays = LegReach {
            hip,
            liftoff_hip: hip,
            length: 1.0,
            ankle: 0.25,
        };
        let walks_on = LegReach {
            liftoff_hip: Vec3::new(0.0, 0.9, riser + 0.9),
            ..stays
        };
        for (reach, level) in [(stays, 0.0), (walks_on, 0.18)] {
            let (f, how) =
                ground_footprint(&g, heel, foot, Vec3::Y, Vec3::ZERO, Some(&reach), &params());
            assert_eq!(how, Grounding::OffEdge);
            assert_flat_at(&f, level, &reach);
        }
    }

    #[test]
    fn a_foot_longer_than_a_tread_rests_on_the_higher_level() {
        // Treads 0.2 deep, rise 0.1, a foot 0.5 long: no tread holds it.
        // Going up, its toe rests on the tread it reaches (as far on as
        // it holds: its toe short of the next riser) and its heel hangs
        // over the lower ones; going down, its heel stands on its tread
        // (back against the riser behind it) and its toe hangs over the
        // steps below.
        let g = shapes::stairs(0.1, 0.2, 6, 2.0).unwrap();
        let up = Vec3::Y;
        let case = |heel_z: f32, foot: Vec3| {
            let heel = Vec3::new(0.0, 0.3, heel_z);
            ground_footprint(&g, heel, foot, up, Vec3::ZERO, None, &params())
        };
        let margin = 0.02 * 0.5;
        // Up: heel over tread 2 (top 0.2), toe over tread 4 (top 0.4, z
        // 0.6–0.8).
        let (f, how) = case(0.25, Vec3::new(0.0, 0.0, 0.5));
        assert_eq!(how, Grounding::OffEdge);
        let toe = Vec3::new(0.0, 0.4, 0.8 - margin);
        assert!((f.toe - toe).length() < 2e-3, "{f:?}");
        assert!((f.heel - (toe - Vec3::Z * 0.5)).length() < 2e-3, "{f:?}");
        assert!((f.normal - up).length() < 1e-4);
        // Down: heel over tread 4, toe over tread 2.
        let (f, how) = case(0.75, Vec3::new(0.0, 0.0, -0.5));
        assert_eq!(how, Grounding::OffEdge);
        let heel = Vec3::new(0.0, 0.4, 0.8 - margin);
        assert!((f.heel - heel).length() < 2e-3, "{f:?}");
        assert!((f.toe - (heel - Vec3::Z * 0.5)).length() < 2e-3, "{f:?}");
        // Never into the ground: a ridge between the ends, higher than
        // both, leaves nothing to rest on.
        let ridge = shapes::boxes(
            5.0,
            &[
                crate::terrain::Aabb::new(Vec3::new(-1.0, 0.0, 0.42), Vec3::new(1.0, 0.3, 0.48)),
                crate::terrain::Aabb::new(Vec3::new(-1.0, 0.0, 0.6), Vec3::new(1.0, 0.1, 2.0)),
            ],
        )
        .unwrap();
        let hit = |z: f32| cast(&ridge, Vec3::new(0.0, 0.0, z), up, &params());
        let foot = Vec3::new(0.0, 0.0, 0.5);
        assert!(hit(0.2).is_some() && hit(0.7).is_some());
        assert_eq!(
            overhang(&ridge, foot, up, hit(0.2), hit(0.7), None, &params()),
            None
        );
        // Without the ridge the same ends rest on the step.
        let step = shapes::boxes(
            5.0,
            &[crate::terrain::Aabb::new(
                Vec3::new(-1.0, 0.0, 0.6),
                Vec3::new(1.0, 0.1, 2.0),
            )],
        )
        .unwrap();
        let hit = |z: f32| cast(&step, Vec3::new(0.0, 0.0, z), up, &params());
        let f = overhang(&step, foot, up, hit(0.2), hit(0.7), None, &params()).expect("resting");
        assert!((f.heel - Vec3::new(0.0, 0.1, 0.2)).length() < 1e-3, "{f:?}");
        // Bad input rests nowhere.
        for bad in [Vec3::NAN, Vec3::new(0.0, 0.0, f32::INFINITY), Vec3::ZERO] {
            assert_eq!(
                overhang(&step, bad, up, hit(0.2), hit(0.7), None, &params()),
                None
            );
        }
    }

    #[test]
    fn a_foot_longer_than_a_tread_rests_as_far_onto_it_as_it_holds() {
        // Treads 0.35 deep, rise 0.2 (the eval's stairs, in leg lengths), a
        // foot 0.63 long (1.8 treads): it fits on no tread.
        let g = shapes::stairs(0.2, 0.35, 10, 2.0).unwrap();
        let up = Vec3::Y;
        let foot = Vec3::new(0.0, 0.0, 0.63);
        let margin = 0.02 * 0.63;
        // Up: heel predicted over tread 4 (z 1.05–1.4, top 0.8), toe over
        // tread 6 (z 1.75–2.1, top 1.2). Resting where predicted, its heel
        // would hang two rises over tread 4; slid on, its toe stops short
        // of tread 7's riser and its heel hangs one rise over tread 5.
        let heel = Vec3::new(0.0, 1.0, 1.2);
        let (f, how) = ground_footprint(&g, heel, foot, up, Vec3::ZERO, None, &params());
        assert_eq!(how, Grounding::OffEdge);
        assert!((f.toe.z - (2.1 - margin)).abs() < 2e-3, "{f:?}");
        assert!(
            (f.toe.y - 1.2).abs() < 1e-3 && (f.heel.y - 1.2).abs() < 1e-3,
            "{f:?}"
        );
        let under_heel = cast(&g, f.heel, up, &params()).unwrap().point.y;
        assert!(
            (under_heel - 1.0).abs() < 1e-3,
            "heel over tread 5: {under_heel}"
        );
        // Down: heel predicted over tread 6, toe over tread 4; the heel
        // goes back to the riser behind it (tread 7's, at z 2.1).
        let heel = Vec3::new(0.0, 1.2, 1.95);
        let (f, how) = ground_footprint(&g, heel, -foot, up, Vec3::ZERO, None, &params());
        assert_eq!(how, Grounding::OffEdge);
        assert!((f.heel.z - (2.1 - margin)).abs() < 2e-3, "{f:?}");
        assert!((f.heel.y - 1.2).abs() < 1e-3, "{f:?}");
        // Where the leg reaches only the footprint as predicted, it stays
        // there.
        let heel = Vec3::new(0.0, 1.0, 1.2);
        // (The hip 0.5 behind the predicted heel, the slid one 0.76.)
        let reach = LegReach {
            hip: Vec3::new(0.0, 1.9, 0.7),
            liftoff_hip: Vec3::new(0.0, 1.9, 0.7),
            length: 0.55,
            ankle: 0.3,
        };
        let (f, _) = ground_footprint(&g, heel, foot, up, Vec3::ZERO, Some(&reach), &params());
        assert!((f.heel.z - 1.2).abs() < 2e-3, "{f:?}");
    }

    #[test]
    fn stepping_up_over_a_crest_the_foot_lies_on_the_slope_under_its_ankle() {
        // A 35° incline over z 0..3 up to a flat top at y = 3·tan 35°, and a
        // foot 0.8 long (a big robot's) whose heel lands 0.25 short of the
        // crest: 0.31 of it is over the slope, the rest over the top.
        let g = shapes::slope(35.0, 4.0, 3.0).unwrap();
        let up = Vec3::Y;
        let r35 = 35f32.to_radians();
        let top = 3.0 * r35.tan();
        let ground_at = |z: f32| {
            g.raycast(&Ray::new(Vec3::new(0.0, 10.0, z), -up, 20.0))
                .unwrap()
                .point
                .y
        };
        // A leg that reaches anywhere near, its ankle `ankle` along the foot.
        let leg = |ankle: f32| LegReach {
            hip: Vec3::new(0.0, top, 3.0),
            liftoff_hip: Vec3::new(0.0, top, 3.0),
            length: 10.0,
            ankle,
        };
        let case = |heel_z: f32, dz: f32, reach: Option<&LegReach>| {
            let heel = Vec3::new(0.0, ground_at(heel_z), heel_z);
            let foot = Vec3::new(0.0, 0.0, dz);
            ground_footprint(&g, heel, foot, up, Vec3::ZERO, reach, &params())
        };
        let on_slope = |f: &Footprint| {
            (f.heel - Vec3::new(0.0, 2.75 * r35.tan(), 2.75)).length() < 1e-3
                && (f.normal.angle_between(up) - r35).abs() < 1e-3
        };
        let flat_on_one = |f: &Footprint| {
            let h = |p: Vec3| (p.y - ground_at(p.z)).abs();
            h(f.heel) < 1e-3 && h(f.toe) < 1e-3 && h(f.heel.lerp(f.toe, 0.5)) < 1e-3
        };
        // Its ankle over the slope (0.2 along the foot): where predicted,
        // on the slope, not slid 0.33 of its length onto the top.
        let (f, how) = case(2.75, 0.8, Some(&leg(0.2)));
        assert_eq!(how, Grounding::OffEdge);
        assert!(on_slope(&f), "{f:?}");
        // Flat on the slope at its full length, the toe over the top: clear
        // of it, by the slope's rise over the part past the crest.
        let toe = Vec3::new(
            0.0,
            2.75 * r35.tan() + 0.8 * r35.sin(),
            2.75 + 0.8 * r35.cos(),
        );
        assert!((f.toe - toe).length() < 1e-3, "{f:?}");
        assert!(f.toe.y - top > 0.2, "{f:?}");
        // Its ankle over the top (0.4; or not known, taken as mid-foot):
        // the weight comes down on the top, and the foot slides onto it.
        for reach in [Some(&leg(0.4)), None] {
            let (f, how) = case(2.75, 0.8, reach);
            assert_eq!(how, Grounding::OffEdge);
            assert!(flat_on_one(&f) && (f.heel.y - top).abs() < 1e-3, "{f:?}");
        }
        // Only stepping up a convex edge. Stepping down the crest, the foot
        // slides fully onto one level, as before.
        let (f, how) = case(3.25, -0.8, Some(&leg(0.2)));
        assert_eq!(how, Grounding::OffEdge);
        assert!(flat_on_one(&f) && (f.heel.z - 3.25).abs() > 0.1, "{f:?}");
        // At the foot of the incline (a concave edge) the level under the
        // heel runs into the slope: no lying on it, the foot slides.
        let (f, how) = case(-0.25, 0.8, Some(&leg(0.2)));
        assert_eq!(how, Grounding::OffEdge);
        assert!(flat_on_one(&f), "{f:?}");
    }

    #[test]
    fn too_high_or_too_steep_falls_back() {
        // A wall of 1.2 m (above the 0.5 max step) ahead: no footprint on
        // it; fall back towards where the foot stands.
        let g = shapes::boxes(
            5.0,
            &[crate::terrain::Aabb::new(
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(1.0, 1.2, 3.0),
            )],
        )
        .unwrap();
        let (f, how) = ground_footprint(
            &g,
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(0.0, 0.0, 0.25),
            Vec3::Y,
            Vec3::ZERO,
            None,
            &params(),
        );
        assert_eq!(how, Grounding::FellBack);
        assert!(f.heel.y.abs() < 1e-3 && f.toe.z < 1.0, "{f:?}");
        // Nothing at all: ungrounded, at the prediction.
        struct Nothing;
        impl Ground for Nothing {
            fn raycast(&self, _: &Ray) -> Option<Hit> {
                None
            }
            fn bounds(&self) -> crate::terrain::Aabb {
                crate::terrain::Aabb::new(Vec3::ONE, Vec3::ZERO)
            }
        }
        let (f, how) = ground_footprint(
            &Nothing,
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::Z * 0.25,
            Vec3::Y,
            Vec3::ZERO,
            None,
            &params(),
        );
        assert_eq!(how, Grounding::Ungrounded);
        assert_eq!(f.heel, Vec3::new(0.0, 0.0, 1.0));
    }
}
