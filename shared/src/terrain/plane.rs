//! An infinite plane: the simplest ground, and the exact reference for
//! flat-floor scenarios. The side the normal points to is air, the other
//! side solid, so rays starting below the plane return `None`.

use super::{tessellation::check_request, Aabb, Ground, Hit, Ray, Tessellation};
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

    /// One rectangle in the plane covering the region's projection onto
    /// it: exact, since the plane is flat. Its edges run along the world
    /// axes when the normal does (a floor is an axis-aligned rectangle).
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        check_request(region, tolerance)?;
        let n = self.normal;
        // The axis least along the normal (the first on ties) spans the
        // rectangle with the normal; t1 × t2 = n, so the winding below
        // faces the air side.
        let axis = [Vec3::X, Vec3::Y, Vec3::Z]
            .into_iter()
            .fold((Vec3::X, f32::INFINITY), |best, a| {
                let d = n.dot(a).abs();
                if d < best.1 {
                    (a, d)
                } else {
                    best
                }
            })
            .0;
        let t1 = n.cross(axis).normalize();
        let t2 = n.cross(t1);
        let (mut u, mut v) = (
            (f32::INFINITY, f32::NEG_INFINITY),
            (f32::INFINITY, f32::NEG_INFINITY),
        );
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 {
                    region.min.x
                } else {
                    region.max.x
                },
                if k & 2 == 0 {
                    region.min.y
                } else {
                    region.max.y
                },
                if k & 4 == 0 {
                    region.min.z
                } else {
                    region.max.z
                },
            );
            let d = corner - self.point;
            u = (u.0.min(d.dot(t1)), u.1.max(d.dot(t1)));
            v = (v.0.min(d.dot(t2)), v.1.max(d.dot(t2)));
        }
        let at = |a: f32, b: f32| self.point + t1 * a + t2 * b;
        let mut t = Tessellation::default();
        let c00 = t.vertex(at(u.0, v.0), n);
        let c10 = t.vertex(at(u.1, v.0), n);
        let c11 = t.vertex(at(u.1, v.1), n);
        let c01 = t.vertex(at(u.0, v.1), n);
        t.triangle(c00, c10, c11);
        t.triangle(c00, c11, c01);
        Ok(t)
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
    fn plane_tessellation_covers_the_region_on_the_plane() {
        let region = Aabb::new(Vec3::new(-2.0, -1.0, -3.0), Vec3::new(4.0, 1.0, 5.0));
        let floor = Plane::horizontal(0.5).unwrap();
        let t = floor.tessellate(&region, 1e-3).unwrap();
        assert_eq!(t.triangle_count(), 2);
        let b = t.bounds();
        assert_eq!(
            (b.min, b.max),
            (Vec3::new(-2.0, 0.5, -3.0), Vec3::new(4.0, 0.5, 5.0))
        );
        let mesh = t.to_trimesh().unwrap();
        for &(x, z) in &[(-1.9, -2.9), (3.9, 4.9), (0.0, 0.0)] {
            let ray = Ray::new(Vec3::new(x, 3.0, z), Vec3::NEG_Y, 10.0);
            let (drawn, exact) = (mesh.raycast(&ray).unwrap(), floor.raycast(&ray).unwrap());
            assert!((drawn.point - exact.point).length() < 1e-6);
        }
        // Front faces (counter-clockwise) look along the normal.
        for tri in t.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| t.positions[tri[k] as usize]);
            assert!((b - a).cross(c - a).dot(Vec3::Y) > 0.0);
        }
        // A tilted plane: every vertex on it, the region's centre covered.
        let tilted = Plane::new(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.3, 1.0, -0.2)).unwrap();
        let t = tilted.tessellate(&region, 1e-3).unwrap();
        for p in &t.positions {
            assert!((*p - tilted.point()).dot(tilted.normal()).abs() < 1e-5);
        }
        let ray = Ray::new(Vec3::new(1.0, 10.0, 1.0), Vec3::NEG_Y, 20.0);
        assert!(t.to_trimesh().unwrap().raycast(&ray).is_some());
        assert!(floor.tessellate(&Aabb::INFINITE, 1e-3).is_err());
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
