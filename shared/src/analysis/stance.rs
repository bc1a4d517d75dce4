//! SPEC 2.2–2.4: the axis of motion, the stance time and the foot
//! direction of one leg.

use crate::math::flat;
use glam::Vec3;

/// Where the foot sweeps on the ground (SPEC 2.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// Mean of the projected heel–toe midpoints.
    pub centre: Vec3,
    /// Unit direction of the sweep, `normalize(b - a)`.
    pub direction: Vec3,
    /// Length of the sweep `|b - a|` (the cycle scaling).
    pub length: f32,
}

/// `mid(t) = (heel + toe) / 2` on the ground; `c` its mean; `a` the sample
/// farthest from `c`; `b` the sample farthest from `a`.
pub fn axis(heel: &[Vec3], toe: &[Vec3]) -> Axis {
    let mids: Vec<Vec3> = heel
        .iter()
        .zip(toe)
        .map(|(h, t)| flat((*h + *t) * 0.5))
        .collect();
    let centre = mids.iter().copied().sum::<Vec3>() / mids.len().max(1) as f32;
    let farthest = |from: Vec3| {
        mids.iter()
            .copied()
            .max_by(|p, q| {
                p.distance_squared(from)
                    .total_cmp(&q.distance_squared(from))
            })
            .unwrap_or(from)
    };
    let a = farthest(centre);
    let b = farthest(a);
    let length = (b - a).length();
    Axis {
        centre,
        direction: (b - a).normalize_or_zero(),
        length,
    }
}

/// The larger of the heel's and the toe's height extent over the cycle.
pub fn height_range(heel: &[Vec3], toe: &[Vec3]) -> f32 {
    let extent = |v: &[Vec3]| {
        let (lo, hi) = v.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
        (hi - lo).max(0.0)
    };
    extent(heel).max(extent(toe))
}

/// SPEC 2.3: the sample where the foot stands most firmly, minimising
/// `max(heel_y, toe_y) / range + |mid - c| / |b - a|`: lowest and most
/// central.
pub fn stance_sample(heel: &[Vec3], toe: &[Vec3], axis: &Axis, range: f32) -> usize {
    let range = range.max(1e-6);
    let sweep = axis.length.max(1e-6);
    let score = |i: usize| {
        let mid = flat((heel[i] + toe[i]) * 0.5);
        heel[i].y.max(toe[i].y) / range + (mid - axis.centre).length() / sweep
    };
    (0..heel.len())
        .min_by(|&i, &j| score(i).total_cmp(&score(j)))
        .unwrap_or(0)
}

/// SPEC 2.4: heel → toe at stance, on the ground, rescaled to the foot
/// length (projection shortens it). Zero for point feet, whose heel and
/// toe coincide; along `fallback` for a foot standing on its tip, whose
/// projection vanishes.
pub fn foot_direction(heel: Vec3, toe: Vec3, foot_length: f32, fallback: Vec3) -> Vec3 {
    // A point foot (an insect's tip, a hoof): heel and toe are one point,
    // and the foot base is that point itself.
    if (toe - heel).length() <= 1e-3 * foot_length.max(1e-3) {
        return Vec3::ZERO;
    }
    let d = flat(toe - heel);
    if d.length() > 1e-4 * foot_length.max(1e-3) && d.length() > 1e-6 {
        d.normalize() * foot_length
    } else {
        flat(fallback).normalize_or(Vec3::Z) * foot_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_of_a_back_and_forth_sweep() {
        // Mid points along z from -1 to 1: axis along z, length 2.
        let heel: Vec<Vec3> = (0..=20)
            .map(|i| Vec3::new(0.0, 0.0, -1.0 + i as f32 * 0.1))
            .collect();
        let a = axis(&heel, &heel);
        assert!((a.length - 2.0).abs() < 1e-5);
        assert!(a.direction.z.abs() > 0.999);
        assert!(a.centre.length() < 1e-5);
    }

    #[test]
    fn stance_is_lowest_and_central() {
        // Foot on the ground in the middle of the sweep at sample 5.
        let heel: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(0.0, if i == 5 { 0.0 } else { 0.05 }, (i as f32 - 5.0) * 0.1))
            .collect();
        let a = axis(&heel, &heel);
        assert_eq!(
            stance_sample(&heel, &heel, &a, height_range(&heel, &heel)),
            5
        );
    }
}
