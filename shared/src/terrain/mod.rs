//! Terrain: the ground that footprints are planted on (SPEC §4).
//!
//! At run time every footprint is grounded with raycasts. Characters may
//! walk on a small planet, so "down" is any direction: a [`Ray`] is an
//! arbitrary origin, direction and maximum distance, and every [`Ground`]
//! answers with the nearest [`Hit`] (point, unit normal, distance).
//!
//! Implementations, one per file: [`Plane`], [`Heightfield`] (bilinear,
//! exact), [`TriMesh`] (with a [`bvh`] and glTF levels in [`level`]),
//! analytic [`Sphere`] and builders for test scenes in [`shapes`], and a
//! [`Compound`] that combines several grounds. Each can also turn itself
//! into triangles over a region ([`Ground::tessellate`], [`Tessellation`])
//! for drawing and export.
//!
//! Everything is deterministic (no randomness except seeded, no hash-map
//! order) and never panics: degenerate rays (zero or NaN direction, NaN
//! origin, non-positive or NaN `max`) and rays that start inside solid
//! geometry return `None`.

pub mod bvh;
mod compound;
mod heightfield;
pub mod level;
mod mesh;
mod plane;
pub mod shapes;
mod sphere;
mod tessellation;

pub use compound::Compound;
pub use heightfield::{Heightfield, MAX_SIDE};
pub use mesh::{TriMesh, MAX_TRIANGLES};
pub use plane::Plane;
pub use sphere::Sphere;
pub use tessellation::Tessellation;

use crate::Error;
use glam::Vec3;

/// A ray: `origin + t * dir` for `t` in `0..=max`.
///
/// `dir` should be unit; grounds normalise it anyway (see
/// [`Ray::normalized`]) so that `Hit::distance` is always in world units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
    /// Largest distance along `dir` that counts as a hit (may be infinite).
    pub max: f32,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3, max: f32) -> Self {
        Self { origin, dir, max }
    }

    /// The same ray with a unit direction, or `None` if it is degenerate:
    /// non-finite origin, zero or non-finite direction, `max` NaN or not
    /// positive. Every ground calls this first, so none has to think about
    /// NaN again.
    pub fn normalized(&self) -> Option<Ray> {
        if !self.origin.is_finite() || !self.dir.is_finite() || self.max.is_nan() || self.max <= 0.0
        {
            return None;
        }
        let len = self.dir.length();
        if !len.is_finite() || len <= 1e-20 {
            return None;
        }
        Some(Ray {
            origin: self.origin,
            dir: self.dir / len,
            max: self.max,
        })
    }

    /// The point at distance `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Where a ray meets the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub point: Vec3,
    /// Unit normal, outward for solids (plane, heightfield, sphere), and
    /// facing the ray's origin for surfaces without an inside (meshes).
    pub normal: Vec3,
    /// Distance from the ray's origin along its (unit) direction.
    pub distance: f32,
}

/// Anything feet can stand on.
///
/// `Send + Sync` so a server can share one level among many characters.
pub trait Ground: Send + Sync {
    /// The nearest hit within `ray.max`, or `None` (also for degenerate
    /// rays and rays that start inside solid geometry).
    fn raycast(&self, ray: &Ray) -> Option<Hit>;
    /// A box containing all of the ground (infinite for a plane).
    fn bounds(&self) -> Aabb;
    /// This ground as triangles: at least its part inside `region` (a
    /// finite box), nowhere farther than `tolerance` from the surface that
    /// [`Ground::raycast`] hits. For drawing the ground and writing it into
    /// a file; the solver itself never needs triangles.
    ///
    /// The default fails: a ground of the game's own (the user's raycast)
    /// may have no triangle form we could know of.
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        let _ = (region, tolerance);
        Err(Error::invalid(
            "this ground cannot be turned into triangles (it has no tessellation)",
        ))
    }
}

impl<G: Ground + ?Sized> Ground for Box<G> {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        (**self).raycast(ray)
    }
    fn bounds(&self) -> Aabb {
        (**self).bounds()
    }
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        (**self).tessellate(region, tolerance)
    }
}

/// An axis-aligned bounding box. `min > max` on any axis means empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };
    /// The whole space.
    pub const INFINITE: Aabb = Aabb {
        min: Vec3::NEG_INFINITY,
        max: Vec3::INFINITY,
    };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    pub fn centre(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Surface area (for SAH-style costs and tests); 0 when empty.
    pub fn area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.max - self.min;
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Slab test: the parameter interval `[t0, t1]` (clipped to
    /// `0..=tmax`) in which the ray is inside the box, or `None`.
    /// `inv_dir` comes from [`safe_inverse`], so no component is infinite
    /// and `0 * inf = NaN` cannot occur.
    #[inline]
    pub fn ray_interval(&self, origin: Vec3, inv_dir: Vec3, tmax: f32) -> Option<(f32, f32)> {
        let a = (self.min - origin) * inv_dir;
        let b = (self.max - origin) * inv_dir;
        let t0 = a.min(b).max_element().max(0.0);
        let t1 = a.max(b).min_element().min(tmax);
        (t0 <= t1).then_some((t0, t1))
    }
}

/// `1 / d` per component, with components of magnitude below 1e-30 treated
/// as ±1e-30 so the result is large but finite (keeps slab tests free of
/// NaN for rays parallel to an axis).
#[inline]
pub fn safe_inverse(d: Vec3) -> Vec3 {
    // One vector division (every ray of every footprint comes here).
    let d = glam::Vec3A::from(d);
    let tiny = glam::Vec3A::splat(1e-30);
    let d = glam::Vec3A::select(d.abs().cmplt(tiny), tiny.copysign(d), d);
    (glam::Vec3A::ONE / d).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_rays_are_rejected() {
        let o = Vec3::ZERO;
        assert!(Ray::new(o, Vec3::ZERO, 1.0).normalized().is_none());
        assert!(Ray::new(o, Vec3::new(f32::NAN, 1.0, 0.0), 1.0)
            .normalized()
            .is_none());
        assert!(Ray::new(Vec3::splat(f32::NAN), Vec3::Y, 1.0)
            .normalized()
            .is_none());
        assert!(Ray::new(o, Vec3::Y, 0.0).normalized().is_none());
        assert!(Ray::new(o, Vec3::Y, -1.0).normalized().is_none());
        assert!(Ray::new(o, Vec3::Y, f32::NAN).normalized().is_none());
        let r = Ray::new(o, Vec3::new(0.0, -3.0, 0.0), f32::INFINITY)
            .normalized()
            .unwrap();
        assert_eq!(r.dir, Vec3::NEG_Y);
    }

    #[test]
    fn slab_test_axis_parallel_ray() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let inv = safe_inverse(Vec3::X);
        // Ray along x through the box, lying exactly in its min-y face.
        let (t0, t1) = b
            .ray_interval(Vec3::new(-1.0, 0.0, 0.5), inv, 10.0)
            .unwrap();
        assert!((t0 - 1.0).abs() < 1e-6 && (t1 - 2.0).abs() < 1e-6);
        assert!(b
            .ray_interval(Vec3::new(-1.0, 1.5, 0.5), inv, 10.0)
            .is_none());
        assert!(b
            .ray_interval(Vec3::new(-1.0, 0.5, 0.5), inv, 0.5)
            .is_none());
    }
}
