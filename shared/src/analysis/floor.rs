//! Each clip's own floor: the height its planted feet stand at.
//!
//! SPEC §0 gives one floor for all of a character's clips (the rig's
//! ground height). Clips made apart rarely agree on it: the Fox's Run
//! presses its planted paws 0.048 leg lengths (median) through the floor
//! its Walk stands on. The analysis reads heights over the floor: the
//! contact band that times each foot's lift and strike (`keytimes`: a
//! marker sunk through the floor counts as down until it rises a band
//! over the floor, not over where it stands), and the step shape's
//! heights. Read from a floor its feet do not stand on, the Run's paws
//! stayed "down" long after they had begun to rise.
//!
//! So `classify` measures each clip's floor on a first pass and analyses
//! the markers again read from it, and the solver lowers the pose's root
//! by the blended floor of its clips (`solver::blend_pose`), together
//! with the body's surge, which then stands each planted foot on the
//! floor sample by sample ([`super::surge`]). The floor is the median,
//! over every leg's contact samples (land to lift: the foot down, not
//! rolling on or off), of the lower of its heel and toe-tip heights:
//! where a foot standing on something has its lowest end. The median
//! ignores the few frames of a heel-strike pressed through the floor or a
//! toe dragging over it. A grounded pose counts every sample.

use super::{sampling::LegCurves, ClipKind, LegCycle};

/// The clip's floor above the rig's ground height (metres; the curves'
/// heights are above that ground), or `None` for a clip that is neither
/// a cycle nor a grounded pose, or has no contact samples.
pub fn clip_floor(kind: ClipKind, curves: &[LegCurves], legs: &[LegCycle]) -> Option<f32> {
    if kind == ClipKind::Other || curves.len() != legs.len() {
        return None;
    }
    let mut heights = Vec::new();
    for (c, k) in curves.iter().zip(legs) {
        let n = c.heel.len().min(c.toe.len());
        if n == 0 {
            continue;
        }
        let stance = (k.stance_time * n as f32).round() as usize % n;
        for i in 0..n {
            // Cycle time relative to stance (SPEC §0).
            let t = ((i + n - stance) % n) as f32 / n as f32;
            let down = kind == ClipKind::Grounded || t <= k.lift_time || t >= k.land_time;
            let h = c.heel[i].y.min(c.toe[i].y);
            if down && h.is_finite() {
                heights.push(h);
            }
        }
    }
    if heights.is_empty() {
        return None;
    }
    heights.sort_by(f32::total_cmp);
    let m = heights.len();
    Some(if m % 2 == 1 {
        heights[m / 2]
    } else {
        0.5 * (heights[m / 2 - 1] + heights[m / 2])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// One leg, `n` samples, stance at 0, down from land 0.7 to lift 0.2;
    /// the foot at `down` while down and 0.3 m up otherwise.
    fn leg(n: usize, down: impl Fn(usize) -> f32) -> (LegCurves, LegCycle) {
        let (lift, land) = (0.2, 0.7);
        let y = |i: usize| {
            let t = i as f32 / n as f32;
            if t <= lift || t >= land {
                down(i)
            } else {
                0.3
            }
        };
        let curves = LegCurves {
            heel: (0..n).map(|i| Vec3::new(0.0, y(i), 0.0)).collect(),
            toe: (0..n).map(|i| Vec3::new(0.0, y(i) + 0.02, 0.2)).collect(),
            ..Default::default()
        };
        // Stance at 0; postlift and preland at liftoff and strike.
        let cycle = crate::analysis::surge::tests::times(n, 0, lift, 0.3, 0.6, land);
        (curves, cycle)
    }

    #[test]
    fn a_cycle_sunk_through_the_floor_has_its_floor_there() {
        // Planted 0.05 m under the floor, with one frame pressed deeper:
        // the median is the stance's height, the swing does not count.
        let (c, k) = leg(100, |i| if i == 0 { -0.2 } else { -0.05 });
        let f = clip_floor(ClipKind::Cycle, &[c], &[k]).unwrap();
        assert!((f + 0.05).abs() < 1e-6, "{f}");
    }

    #[test]
    fn the_lower_end_of_each_foot_is_what_stands() {
        // Two legs: one planted on its heel at 0.01 (toe 0.03), one at
        // 0.03 (toe 0.05); as many samples of each, so the median lies
        // between the two heels.
        let (a, ka) = leg(100, |_| 0.01);
        let (b, kb) = leg(100, |_| 0.03);
        let f = clip_floor(ClipKind::Cycle, &[a, b], &[ka, kb]).unwrap();
        assert!((f - 0.02).abs() < 1e-6, "{f}");
    }

    #[test]
    fn a_grounded_pose_counts_every_sample() {
        let (c, mut k) = leg(10, |_| 0.0);
        // As `classify` leaves a grounded leg: no lift, no land.
        k.lift_time = 0.0;
        k.land_time = 1.0;
        let f = clip_floor(ClipKind::Grounded, &[c], &[k]).unwrap();
        // Four of ten samples are 0.3 up (the helper's swing): the
        // median is still the six down.
        assert!(f.abs() < 1e-6, "{f}");
    }

    #[test]
    fn other_clips_and_empty_curves_have_none() {
        let (c, k) = leg(10, |_| 0.0);
        assert_eq!(
            clip_floor(
                ClipKind::Other,
                std::slice::from_ref(&c),
                std::slice::from_ref(&k)
            ),
            None
        );
        assert_eq!(
            clip_floor(ClipKind::Cycle, &[], std::slice::from_ref(&k)),
            None
        );
        let empty = LegCurves::default();
        assert_eq!(clip_floor(ClipKind::Cycle, &[empty], &[k]), None);
    }
}
