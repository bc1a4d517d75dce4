//! An infinite plane: the simplest ground, and the exact reference for
//! flat-floor scenarios. The side the normal points to is air, the other
//! side solid, so rays starting below the plane return `None`.

use super::{Aabb, Ground, Hit, Ray};
use crate::Error;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    point: Vec3,
    normal: Vec3,
}

impl Plane {
    /// A plane through `point` with outward `normal` (normalised here).
    pub fn new(point: Vec3, normal: Vec3) -> Result<Self, Error> {
        if !point.is_finite() || !normal.is_finite() || normal.length_squared() < 1e-20 {
            return Err(Error::invalid(format!(
                "plane needs a finite point and a finite non-zero normal, got point {point} normal {normal}"
            )));
        }
        Ok(Self {
            point,
            normal: normal.normalize(),
        })
    }

    /// The ground plane y = `height`, normal +Y.
    pub fn horizontal(height: f32) -> Result<Self, Error> {
        Self::new(Vec3::new(0.0, height, 0.0), Vec3::Y)
    }

    pub fn point(&self) -> Vec3 {
        self.point
    }

    pub fn normal(&self) -> Vec3 {
        self.normal
    }
}

impl Ground for Plane {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        // Signed height of the origin above the plane.
        let h = (ray.origin - self.point).dot(self.normal);
        if h < 0.0 {
            return None; // starts in the solid half-space
        }
        let closing = -ray.dir.dot(self.normal);
        if closing <= 0.0 {
            return None; // parallel or moving away
        }
        let t = h / closing;
        if t > ray.max {
            return None;
        }
        // Project the point exactly onto the plane so that callers see a
        // height of exactly the plane's, not a rounding error above it.
        let p = ray.at(t);
        let point = p - self.normal * (p - self.point).dot(self.normal);
        Some(Hit {
            point,
            normal: self.normal,
            distance: t,
        })
    }

    fn bounds(&self) -> Aabb {
        // Finite only along an axis-aligned normal.
        let mut b = Aabb::INFINITE;
        for axis in 0..3 {
            let mut other = self.normal;
            other[axis] = 0.0;
            if other == Vec3::ZERO {
                b.min[axis] = self.point[axis];
                b.max[axis] = self.point[axis];
            }
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_hit_exact() {
        let p = Plane::horizontal(0.25).unwrap();
        let h = p
            .raycast(&Ray::new(Vec3::new(3.0, 2.25, -1.0), Vec3::NEG_Y, 10.0))
            .unwrap();
        assert_eq!(h.point, Vec3::new(3.0, 0.25, -1.0));
        assert_eq!(h.distance, 2.0);
        assert_eq!(h.normal, Vec3::Y);
        // Oblique: 45° down, 1 m above → √2 m away, 1 m forward.
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let h = p
            .raycast(&Ray::new(Vec3::new(0.0, 1.25, 0.0), d, 10.0))
            .unwrap();
        assert!((h.distance - 2f32.sqrt()).abs() < 1e-6);
        assert!((h.point - Vec3::new(1.0, 0.25, 0.0)).length() < 1e-6);
        assert_eq!(h.point.y, 0.25);
    }

    #[test]
    fn plane_misses() {
        let p = Plane::new(Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0)).unwrap();
        let up = Ray::new(Vec3::Y, Vec3::Y, 10.0);
        assert!(p.raycast(&up).is_none());
        let short = Ray::new(Vec3::Y * 5.0, Vec3::NEG_Y, 4.9);
        assert!(p.raycast(&short).is_none());
        let inside = Ray::new(Vec3::NEG_Y, Vec3::NEG_Y, 10.0);
        assert!(p.raycast(&inside).is_none());
        let parallel = Ray::new(Vec3::Y, Vec3::X, 10.0);
        assert!(p.raycast(&parallel).is_none());
        assert!(Plane::new(Vec3::ZERO, Vec3::ZERO).is_err());
        assert!(Plane::new(Vec3::NAN, Vec3::Y).is_err());
        assert_eq!(p.bounds().min.y, 0.0);
        assert_eq!(p.bounds().max.x, f32::INFINITY);
    }

    #[test]
    fn tilted_plane_any_down() {
        // A planet-side plane facing +X: "down" is -X.
        let p = Plane::new(Vec3::new(10.0, 0.0, 0.0), Vec3::X).unwrap();
        let h = p
            .raycast(&Ray::new(Vec3::new(12.0, 5.0, 1.0), Vec3::NEG_X, 3.0))
            .unwrap();
        assert_eq!(h.point, Vec3::new(10.0, 5.0, 1.0));
        assert_eq!(h.normal, Vec3::X);
    }
}
