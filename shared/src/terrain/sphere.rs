//! An analytic sphere: a small planet, where "down" is towards the centre
//! and every footprint needs a differently oriented ray. Exact
//! intersection, outward normals; the inside is solid, so rays starting
//! inside return `None`.

use super::{Aabb, Ground, Hit, Ray};
use crate::Error;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    centre: Vec3,
    radius: f32,
}

impl Sphere {
    pub fn new(centre: Vec3, radius: f32) -> Result<Self, Error> {
        if !centre.is_finite() || !radius.is_finite() || radius <= 0.0 {
            return Err(Error::invalid(format!(
                "sphere needs a finite centre and a finite positive radius, got {centre} and {radius}"
            )));
        }
        Ok(Self { centre, radius })
    }

    pub fn centre(&self) -> Vec3 {
        self.centre
    }

    pub fn radius(&self) -> f32 {
        self.radius
    }
}

impl Ground for Sphere {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        // f64: a planet of 1 km radius hit from a metre above must still
        // be exact to well below a millimetre.
        let c = self.centre.as_dvec3();
        let o = ray.origin.as_dvec3() - c;
        let d = ray.dir.as_dvec3();
        let r = self.radius as f64;
        let oo = o.length_squared() - r * r;
        if oo < 0.0 {
            return None; // inside the solid
        }
        let b = o.dot(d);
        if b > 0.0 {
            return None; // outside and moving away
        }
        // Closest approach, computed as the perpendicular distance
        // (stable even far from the sphere).
        let perp = o - d * b;
        let disc = r * r - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        // Near root: -b - sqrt(disc), written as oo / (-b + sqrt(disc))
        // to avoid cancellation when the origin is close to the surface.
        let denom = -b + disc.sqrt();
        let t = if denom > 0.0 { oo / denom } else { 0.0 };
        if t > ray.max as f64 {
            return None;
        }
        let p = o + d * t;
        let normal = p.normalize().as_vec3();
        Some(Hit {
            point: (c + p.normalize() * r).as_vec3(),
            normal,
            distance: t as f32,
        })
    }

    fn bounds(&self) -> Aabb {
        Aabb::new(
            self.centre - Vec3::splat(self.radius),
            self.centre + Vec3::splat(self.radius),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_hits_at_radius_with_outward_normal() {
        let s = Sphere::new(Vec3::new(1.0, 2.0, 3.0), 5.0).unwrap();
        // From the side, along -X.
        let h = s
            .raycast(&Ray::new(Vec3::new(11.0, 2.0, 3.0), Vec3::NEG_X, 100.0))
            .unwrap();
        assert!((h.distance - 5.0).abs() < 1e-5);
        assert!((h.point - Vec3::new(6.0, 2.0, 3.0)).length() < 1e-5);
        assert!((h.normal - Vec3::X).length() < 1e-6);
        // Towards the centre from an arbitrary direction: hit at radius.
        let dir = Vec3::new(0.3, -0.8, 0.52).normalize();
        let origin = s.centre() - dir * 7.5;
        let h = s.raycast(&Ray::new(origin, dir, 100.0)).unwrap();
        assert!((h.distance - 2.5).abs() < 1e-5);
        assert!(((h.point - s.centre()).length() - 5.0).abs() < 1e-5);
        assert!((h.normal + dir).length() < 1e-5);
        // Off-centre chord: hit where the geometry says.
        let h = s
            .raycast(&Ray::new(Vec3::new(4.0, 2.0, 20.0), Vec3::NEG_Z, 100.0))
            .unwrap();
        let z = 3.0 + (25.0f32 - 9.0).sqrt();
        assert!((h.point - Vec3::new(4.0, 2.0, z)).length() < 1e-5);
        assert!((h.normal - Vec3::new(3.0, 0.0, 4.0) / 5.0).length() < 1e-5);
    }

    #[test]
    fn sphere_misses_and_inside() {
        let s = Sphere::new(Vec3::ZERO, 1.0).unwrap();
        assert!(s
            .raycast(&Ray::new(Vec3::new(0.0, 0.5, 0.0), Vec3::NEG_Y, 10.0))
            .is_none());
        assert!(s
            .raycast(&Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::Y, 10.0))
            .is_none());
        assert!(s
            .raycast(&Ray::new(Vec3::new(1.5, 2.0, 0.0), Vec3::NEG_Y, 10.0))
            .is_none());
        assert!(s
            .raycast(&Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y, 0.5))
            .is_none());
        assert!(Sphere::new(Vec3::ZERO, 0.0).is_err());
        assert!(Sphere::new(Vec3::ZERO, f32::NAN).is_err());
    }
}
