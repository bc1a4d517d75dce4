//! The blend-graph debug view: a character's motions as points in
//! velocity space (their native velocities, character space: x sideways,
//! z forward), each sized by its current blend weight, and the velocity
//! the weights blend to. Laid out here in a box of canvas pixels; the
//! page draws it on a 2D canvas.

use footfall::{analysis::ClipKind, solver::Locomotion};
use glam::{Vec2, Vec3};

/// Smallest and largest dot radius, pixels (weight 0 and 1).
pub const MIN_RADIUS: f32 = 3.0;
pub const MAX_RADIUS: f32 = 12.0;

/// One motion's dot.
#[derive(Clone, Debug, PartialEq)]
pub struct Dot {
    pub name: String,
    /// Its native velocity (character space, m/s): x sideways, z forward.
    pub velocity: Vec2,
    /// Pixel position in the box (y down: forward is up).
    pub at: Vec2,
    pub radius: f32,
    pub weight: f32,
    pub kind: ClipKind,
}

/// The laid out graph.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Graph {
    pub dots: Vec<Dot>,
    /// The blended velocity (Σ weight × native velocity) and its pixel.
    pub velocity: Vec2,
    pub current: Vec2,
    /// Metres per second from the centre to the box's edge.
    pub extent: f32,
}

/// Lays out `motions` (name, kind, native velocity) with `weights` in a
/// `size` × `size` pixel box.
pub fn layout(motions: &[(String, ClipKind, Vec3)], weights: &[f32], size: f32) -> Graph {
    let flat = |v: Vec3| Vec2::new(v.x, v.z);
    let extent = motions
        .iter()
        .map(|m| flat(m.2).abs().max_element())
        .fold(0.5f32, f32::max)
        * 1.15;
    let half = size * 0.5;
    let pixel = |v: Vec2| Vec2::new(half + v.x / extent * half, half - v.y / extent * half);
    let mut velocity = Vec2::ZERO;
    let dots = motions
        .iter()
        .enumerate()
        .map(|(i, (name, kind, v))| {
            let w = weights
                .get(i)
                .copied()
                .filter(|w| w.is_finite())
                .unwrap_or(0.0);
            let w = w.clamp(0.0, 1.0);
            velocity += flat(*v) * w;
            Dot {
                name: name.clone(),
                velocity: flat(*v),
                at: pixel(flat(*v)),
                radius: MIN_RADIUS + (MAX_RADIUS - MIN_RADIUS) * w.sqrt(),
                weight: w,
                kind: *kind,
            }
        })
        .collect();
    Graph {
        dots,
        velocity,
        current: pixel(velocity),
        extent,
    }
}

/// A model's motions as [`layout`] takes them (backwards copies named
/// with a trailing "◂").
pub fn motions(loco: &Locomotion) -> Vec<(String, ClipKind, Vec3)> {
    loco.motions
        .motions()
        .iter()
        .map(|m| {
            let clip = loco
                .model
                .clips
                .get(m.clip)
                .map_or("?", |c| c.name.as_str());
            let name = if m.reversed {
                format!("{clip} ◂")
            } else {
                clip.to_owned()
            };
            (name, m.kind, m.velocity)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dots_sit_at_their_velocities_sized_by_weight() {
        let motions = vec![
            ("idle".to_owned(), ClipKind::Grounded, Vec3::ZERO),
            ("walk".to_owned(), ClipKind::Cycle, Vec3::new(0.0, 0.0, 1.4)),
            (
                "back".to_owned(),
                ClipKind::Cycle,
                Vec3::new(0.0, 0.0, -1.4),
            ),
            ("run".to_owned(), ClipKind::Cycle, Vec3::new(0.2, 0.0, 3.0)),
        ];
        let g = layout(&motions, &[0.25, 0.75, 0.0, 0.0], 200.0);
        assert_eq!(g.dots.len(), 4);
        // Idle at the centre, forward up, backwards down, all inside.
        assert_eq!(g.dots[0].at, Vec2::new(100.0, 100.0));
        assert!(g.dots[1].at.y < 100.0 && g.dots[2].at.y > 100.0);
        for d in &g.dots {
            assert!(
                d.at.min_element() >= 0.0 && d.at.max_element() <= 200.0,
                "{d:?}"
            );
        }
        assert!(g.dots[3].at.x > 100.0, "sideways right is right");
        // The heavier dot is the larger, an unweighted one the smallest.
        assert!(g.dots[1].radius > g.dots[0].radius);
        assert_eq!(g.dots[2].radius, MIN_RADIUS);
        // The blended velocity: ¾ of the walk.
        assert!((g.velocity - Vec2::new(0.0, 1.05)).length() < 1e-5);
        assert!(g.current.y < 100.0 && g.current.y > g.dots[1].at.y);
        // Wholly one motion: the current point is on its dot.
        let g = layout(&motions, &[0.0, 0.0, 0.0, 1.0], 200.0);
        assert!((g.current - g.dots[3].at).length() < 1e-4);
        assert_eq!(g.dots[3].radius, MAX_RADIUS);
        // Missing or bad weights count as zero.
        let g = layout(&motions, &[f32::NAN], 100.0);
        assert_eq!(g.velocity, Vec2::ZERO);
    }

    #[test]
    fn the_bipeds_motions_include_backwards_copies() {
        let a = crate::assets::Asset::builtin("biped").unwrap();
        let m = motions(&a.loco);
        assert_eq!(m.len(), a.loco.motions.len());
        assert!(m.iter().any(|(n, _, _)| n.ends_with('◂')));
        assert!(m.iter().any(|(_, k, _)| *k == ClipKind::Grounded));
    }
}
