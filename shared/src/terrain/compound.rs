//! Several grounds as one: a floor plus crates, a heightfield plus a level
//! mesh. The nearest hit wins; on an exact tie the earlier member wins, so
//! the answer never depends on anything but the order given.

use super::{safe_inverse, Aabb, Ground, Hit, Ray, Tessellation};
use crate::Error;

#[derive(Default)]
pub struct Compound {
    parts: Vec<Part>,
}

/// One member and its cached bounds.
struct Part {
    bounds: Aabb,
    /// The bounds are finite, so rays that miss them can be culled.
    /// Infinite boxes (planes) would make the slab test produce
    /// inf - inf: those are never culled. Decided once here rather than
    /// per ray, as every footprint costs several raycasts.
    finite: bool,
    ground: Box<dyn Ground>,
}

impl Compound {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a ground; its bounds are cached for culling.
    pub fn push(&mut self, ground: impl Ground + 'static) -> &mut Self {
        let bounds = ground.bounds();
        self.parts.push(Part {
            bounds,
            finite: bounds.min.is_finite() && bounds.max.is_finite(),
            ground: Box::new(ground),
        });
        self
    }

    /// Builder form of [`Compound::push`].
    pub fn with(mut self, ground: impl Ground + 'static) -> Self {
        self.push(ground);
        self
    }

    pub fn len(&self) -> usize {
        self.parts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }
}

impl Ground for Compound {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        let inv = safe_inverse(ray.dir);
        let mut best: Option<Hit> = None;
        for part in &self.parts {
            let limit = best.map_or(ray.max, |h| h.distance);
            if part.finite && part.bounds.ray_interval(ray.origin, inv, limit).is_none() {
                continue;
            }
            let r = Ray { max: limit, ..ray };
            if let Some(h) = part.ground.raycast(&r) {
                if best.is_none_or(|b| h.distance < b.distance) {
                    best = Some(h);
                }
            }
        }
        best
    }

    fn bounds(&self) -> Aabb {
        self.parts
            .iter()
            .fold(Aabb::EMPTY, |acc, p| acc.union(&p.bounds))
    }

    /// Every member's tessellation, in order (a member that has none makes
    /// the whole fail: a drawing with a hole would mislead).
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        let mut out = Tessellation::default();
        for p in &self.parts {
            out.append(p.ground.tessellate(region, tolerance)?)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{Plane, Sphere};
    use glam::Vec3;

    #[test]
    fn compound_returns_nearest() {
        let c = Compound::new()
            .with(Plane::horizontal(0.0).unwrap())
            .with(Sphere::new(Vec3::new(0.0, 1.0, 0.0), 0.5).unwrap());
        assert_eq!(c.len(), 2);
        let down = |x: f32| Ray::new(Vec3::new(x, 5.0, 0.0), Vec3::NEG_Y, 10.0);
        let h = c.raycast(&down(0.0)).unwrap();
        assert!((h.point.y - 1.5).abs() < 1e-5, "{h:?}");
        let h = c.raycast(&down(2.0)).unwrap();
        assert_eq!(h.point.y, 0.0);
        // Order does not matter.
        let c2 = Compound::new()
            .with(Sphere::new(Vec3::new(0.0, 1.0, 0.0), 0.5).unwrap())
            .with(Plane::horizontal(0.0).unwrap());
        assert_eq!(c2.raycast(&down(0.0)), c.raycast(&down(0.0)));
        assert!(c
            .raycast(&Ray::new(Vec3::Y * 5.0, Vec3::ZERO, 1.0))
            .is_none());
        assert!(Compound::new().raycast(&down(0.0)).is_none());
        assert!(Compound::new().bounds().is_empty());
        let region = crate::terrain::Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0));
        let t = c.tessellate(&region, 1e-2).unwrap();
        let floor = Plane::horizontal(0.0)
            .unwrap()
            .tessellate(&region, 1e-2)
            .unwrap();
        assert!(t.triangle_count() > floor.triangle_count());
        assert_eq!(t.positions[..4], floor.positions[..]);
    }
}
