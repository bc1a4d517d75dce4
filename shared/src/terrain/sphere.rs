//! An analytic sphere: a small planet, where "down" is towards the centre
//! and every footprint needs a differently oriented ray. Exact
//! intersection, outward normals; the inside is solid, so rays starting
//! inside return `None`.

use super::{
    tessellation::{check_budget, check_request, overlaps},
    Aabb, Ground, Hit, Ray, Tessellation,
};
use crate::Error;
use glam::Vec3;

/// Most cells along one edge of a cube face when tessellating (a planet
/// of 1000 km drawn to the centimetre).
const MAX_FACE_CELLS: usize = 16_384;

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

    /// The cells of a cube sphere (each cube face an n × n grid, spaced
    /// equally in angle so cells are nearly square) whose corners' box
    /// meets the region. Vertices lie on the sphere, so the triangles are
    /// inside it, at most `tolerance` below: a cell edge spans at most
    /// θ = √(tolerance / r) radians, and a triangle whose corners are
    /// within θ of each other is no deeper than r (1 − cos θ) ≈ r θ² / 2.
    ///
    /// Cells are visited in blocks whose boxes (grown by how far the
    /// sphere bulges between their corners) are tested first, so a small
    /// region on a large planet costs what the region needs, not the
    /// whole sphere.
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        check_request(region, tolerance)?;
        let r = self.radius as f64;
        let theta = (tolerance as f64 / r).sqrt();
        let n = (FRAC_PI_2 / theta).ceil().max(1.0);
        // Bounds the block scan below (6 · (n / 16)² boxes).
        if n > MAX_FACE_CELLS as f64 {
            return Err(Error::invalid(format!(
                "a sphere of radius {} needs {n} cells along each cube face for a tolerance of \
                 {tolerance}, more than the limit of {MAX_FACE_CELLS}",
                self.radius
            )));
        }
        let n = n as usize;
        // Grid coordinates on a face: the ends exactly ±1, so the points on
        // an edge two faces share are computed from the same numbers.
        let grid: Vec<f64> = (0..=n)
            .map(|k| match k {
                0 => -1.0,
                k if k == n => 1.0,
                k => (-FRAC_PI_4 + k as f64 * FRAC_PI_2 / n as f64).tan(),
            })
            .collect();
        let c = self.centre.as_dvec3();
        let point = |axis: usize, sign: f64, i: usize, j: usize| {
            let mut p = glam::DVec3::ZERO;
            p[axis] = sign;
            p[(axis + 1) % 3] = grid[i];
            p[(axis + 2) % 3] = grid[j];
            let dir = p.normalize();
            ((c + dir * r).as_vec3(), dir.as_vec3())
        };
        let corners_box = |axis, sign, i0: usize, j0: usize, i1: usize, j1: usize| {
            let mut b = Aabb::EMPTY;
            for (a, b2) in [(i0, j0), (i1, j0), (i1, j1), (i0, j1)] {
                b.grow(point(axis, sign, a, b2).0);
            }
            b
        };
        const BLOCK: usize = 16;
        let blocks = n.div_ceil(BLOCK);
        // A block's cells span at most √2 · BLOCK · θ' (θ' the widest
        // cell): the sphere bulges at most this far out of its corners.
        let spread =
            (2f64.sqrt() * (BLOCK as f64) * FRAC_PI_2 / n as f64).min(std::f64::consts::PI);
        let bulge = Vec3::splat((r * (1.0 - spread.cos()) + r * 1e-6) as f32);
        let mut candidates = Vec::new();
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                for bi in 0..blocks {
                    for bj in 0..blocks {
                        let (i0, j0) = (bi * BLOCK, bj * BLOCK);
                        let (i1, j1) = ((i0 + BLOCK).min(n), (j0 + BLOCK).min(n));
                        let mut b = corners_box(axis, sign, i0, j0, i1, j1);
                        b.grow(point(axis, sign, (i0 + i1) / 2, (j0 + j1) / 2).0);
                        let b = Aabb::new(b.min - bulge, b.max + bulge);
                        if overlaps(&b, region) {
                            candidates.push((axis, sign, i0, j0, i1, j1));
                        }
                    }
                }
            }
        }
        check_budget(candidates.len() * BLOCK * BLOCK * 2)?;
        let mut out = Tessellation::default();
        let mut index: std::collections::HashMap<(usize, usize), u32> = Default::default();
        let mut face = (usize::MAX, 0.0);
        for (axis, sign, i0, j0, i1, j1) in candidates {
            if face != (axis, sign) {
                // Faces do not share vertex indices (their edge vertices
                // coincide exactly anyway, see `grid`).
                index.clear();
                face = (axis, sign);
            }
            for i in i0..i1 {
                for j in j0..j1 {
                    if !overlaps(&corners_box(axis, sign, i, j, i + 1, j + 1), region) {
                        continue;
                    }
                    let mut v = [0u32; 4];
                    for (slot, (a, b)) in
                        v.iter_mut()
                            .zip([(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)])
                    {
                        *slot = *index.entry((a, b)).or_insert_with(|| {
                            let (p, normal) = point(axis, sign, a, b);
                            out.vertex(p, normal)
                        });
                    }
                    // Counter-clockwise seen from outside: the grid's
                    // (i, j) axes follow the face normal on + faces.
                    if sign > 0.0 {
                        out.triangle(v[0], v[1], v[2]);
                        out.triangle(v[0], v[2], v[3]);
                    } else {
                        out.triangle(v[0], v[2], v[1]);
                        out.triangle(v[0], v[3], v[2]);
                    }
                }
            }
        }
        Ok(out)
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
    fn sphere_tessellation_stays_within_tolerance_over_the_region() {
        let s = Sphere::new(Vec3::new(0.0, -20.0, 0.0), 20.0).unwrap();
        let region = Aabb::new(Vec3::new(-8.0, -6.0, -3.0), Vec3::new(9.0, 1.0, 14.0));
        let tol = 2e-3;
        let t = s.tessellate(&region, tol).unwrap();
        assert!(t.triangle_count() > 1000, "{}", t.triangle_count());
        // Only what the region needs: far less than the whole sphere.
        let whole = s.tessellate(&s.bounds(), tol).unwrap();
        assert!(t.triangle_count() * 4 < whole.triangle_count());
        let mut deepest = 0.0f32;
        for tri in t.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| t.positions[tri[k] as usize]);
            let outward = (b - a).cross(c - a).dot(a - s.centre());
            assert!(outward > 0.0, "front faces look outwards");
            for (u, v) in [(1.0 / 3.0, 1.0 / 3.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)] {
                let p = a + (b - a) * u + (c - a) * v;
                let depth = s.radius() - (p - s.centre()).length();
                assert!(depth > -1e-4, "{depth}");
                deepest = deepest.max(depth);
            }
        }
        assert!(deepest <= tol, "{deepest} > {tol}");
        assert!(deepest > tol * 0.05, "no needlessly fine cells: {deepest}");
        for (p, n) in t.positions.iter().zip(&t.normals) {
            assert!(((*p - s.centre()).length() - 20.0).abs() < 1e-4);
            assert!((*n - (*p - s.centre()).normalize()).length() < 1e-5);
        }
        // The top of the planet, where the region lies, is covered.
        let mesh = t.to_trimesh().unwrap();
        let hit = mesh.raycast(&Ray::new(Vec3::new(1.0, 5.0, 6.0), Vec3::NEG_Y, 20.0));
        let exact = s.raycast(&Ray::new(Vec3::new(1.0, 5.0, 6.0), Vec3::NEG_Y, 20.0));
        assert!((hit.unwrap().point - exact.unwrap().point).length() <= tol * 1.01);
        assert!(
            s.tessellate(&region, 1e-9).is_err(),
            "over the triangle budget"
        );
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
