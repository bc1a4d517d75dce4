//! A triangle mesh with a [`Bvh`]: levels, stairs, crates.
//!
//! Triangles are stored in BVH leaf order as (vertex, two edges, unit
//! normal), ready for Möller–Trumbore. A mesh is a surface, not a solid
//! (levels are rarely closed), so both sides are hit and the normal is
//! oriented against the ray. The nearest hit is unique even on shared
//! edges: equal distances are broken by triangle slot, the same way in the
//! BVH and in [`TriMesh::raycast_brute`], so the two agree exactly.

use super::bvh::Bvh;
use super::{
    safe_inverse,
    tessellation::{check_request, overlaps},
    Aabb, Ground, Hit, Ray, Tessellation,
};
use crate::Error;
use glam::Vec3;

/// Most triangles one mesh may hold (bounds the BVH depth and memory).
pub const MAX_TRIANGLES: usize = 1 << 24;

/// Barycentric slack: a ray through a shared edge hits one of the two
/// triangles even after rounding.
const BARY_EPS: f32 = 1e-6;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    normal: Vec3,
    /// |e1| |e2|: scale for the parallel-ray test.
    scale: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    tris: Vec<Tri>,
    bvh: Bvh,
    /// Tight bounds (the BVH's are padded).
    bounds: Aabb,
}

impl TriMesh {
    /// From vertex positions and triangle indices (three per triangle).
    /// Indices must be in range and positions finite; degenerate (zero
    /// area) triangles are dropped.
    pub fn new(positions: &[Vec3], indices: &[u32]) -> Result<Self, Error> {
        if indices.len() % 3 != 0 {
            return Err(Error::invalid(format!(
                "triangle mesh needs indices in threes, got {}",
                indices.len()
            )));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(format!(
                "triangle mesh vertex {i} is not finite"
            )));
        }
        if let Some(i) = indices.iter().position(|&k| k as usize >= positions.len()) {
            return Err(Error::invalid(format!(
                "triangle mesh index {i} is {}, but there are {} vertices",
                indices[i],
                positions.len()
            )));
        }
        let tris: Vec<[Vec3; 3]> = indices
            .chunks_exact(3)
            .map(|t| {
                [
                    positions[t[0] as usize],
                    positions[t[1] as usize],
                    positions[t[2] as usize],
                ]
            })
            .collect();
        Self::from_triangles(&tris)
    }

    /// From corner triples. Corners must be finite; degenerate triangles
    /// are dropped.
    pub fn from_triangles(corners: &[[Vec3; 3]]) -> Result<Self, Error> {
        if corners.len() > MAX_TRIANGLES {
            return Err(Error::invalid(format!(
                "triangle mesh of {} triangles exceeds the limit of {MAX_TRIANGLES}",
                corners.len()
            )));
        }
        let mut tris = Vec::with_capacity(corners.len());
        for (i, c) in corners.iter().enumerate() {
            if !c.iter().all(|p| p.is_finite()) {
                return Err(Error::invalid(format!(
                    "triangle {i} has a non-finite corner"
                )));
            }
            let (e1, e2) = (c[1] - c[0], c[2] - c[0]);
            let n = e1.cross(e2);
            let scale = e1.length() * e2.length();
            let len = n.length();
            // Zero area, or so thin that its plane is mostly rounding.
            if !len.is_finite() || !scale.is_finite() || len <= scale * 1e-7 {
                continue;
            }
            tris.push(Tri {
                v0: c[0],
                e1,
                e2,
                normal: n / len,
                scale,
            });
        }
        let boxes: Vec<Aabb> = tris
            .iter()
            .map(|t| {
                let mut b = Aabb::new(t.v0, t.v0);
                b.grow(t.v0 + t.e1);
                b.grow(t.v0 + t.e2);
                // Padded by a few ulps of its coordinates, so the slab
                // test's rounding never culls a box whose triangle
                // Möller–Trumbore (with its edge slack) would hit.
                let size =
                    (b.max - b.min).max_element() + b.min.abs().max(b.max.abs()).max_element();
                let pad = Vec3::splat(size * 4e-6);
                Aabb::new(b.min - pad, b.max + pad)
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let tris: Vec<Tri> = bvh.order().iter().map(|&i| tris[i as usize]).collect();
        let mut bounds = Aabb::EMPTY;
        for t in &tris {
            bounds.grow(t.v0);
            bounds.grow(t.v0 + t.e1);
            bounds.grow(t.v0 + t.e2);
        }
        Ok(Self { tris, bvh, bounds })
    }

    /// Number of (non-degenerate) triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The (non-degenerate) triangles' corners, in storage order, with
    /// their unit normals (the winding's, `(b − a) × (c − a)`).
    pub fn triangles(&self) -> impl Iterator<Item = ([Vec3; 3], Vec3)> + '_ {
        self.tris
            .iter()
            .map(|t| ([t.v0, t.v0 + t.e1, t.v0 + t.e2], t.normal))
    }

    /// Depth of the BVH (for tests and diagnostics).
    pub fn bvh_depth(&self) -> usize {
        self.bvh.depth()
    }

    /// The nearest hit by testing every triangle: the reference the BVH
    /// is checked against, and the benchmark baseline.
    pub fn raycast_brute(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        let mut best: Option<((f32, f32, f32), usize)> = None;
        for (slot, tri) in self.tris.iter().enumerate() {
            let limit = best.map_or(ray.max, |b| b.0 .0);
            if let Some(tuv) = intersect(tri, &ray, limit) {
                best = Some((tuv, slot));
            }
        }
        best.map(|(tuv, s)| self.hit(&ray, tuv, s))
    }

    /// The hit point comes from the barycentrics, not `origin + t·dir`:
    /// far origins would otherwise put it off the surface by rounding.
    fn hit(&self, ray: &Ray, (t, u, v): (f32, f32, f32), slot: usize) -> Hit {
        let tri = &self.tris[slot];
        let n = tri.normal;
        Hit {
            point: tri.v0 + tri.e1 * u + tri.e2 * v,
            normal: if n.dot(ray.dir) > 0.0 { -n } else { n },
            distance: t,
        }
    }
}

/// Möller–Trumbore. `None` for rays (nearly) parallel to the plane, outside
/// the triangle, behind the origin or not nearer than `limit` (equal
/// distances lose, so the earliest slot wins ties).
#[inline]
fn intersect(tri: &Tri, ray: &Ray, limit: f32) -> Option<(f32, f32, f32)> {
    let p = ray.dir.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det.abs() <= tri.scale * 1e-9 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - tri.v0;
    let u = s.dot(p) * inv;
    if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = ray.dir.dot(q) * inv;
    if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    (t >= 0.0 && t <= ray.max && t < limit).then_some((t, u, v))
}

impl Ground for TriMesh {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        let inv = safe_inverse(ray.dir);
        // Ties: the first slot reaching a distance keeps it (`t < limit`
        // in `intersect`); BVH order visits slots differently, so compare
        // slots explicitly to match the brute-force loop.
        let mut best: Option<((f32, f32, f32), usize)> = None;
        self.bvh.nearest(ray.origin, inv, ray.max, |slot, _| {
            let limit = best.map_or(f32::INFINITY, |b| b.0 .0);
            let tuv = intersect(&self.tris[slot], &ray, f32::INFINITY)?;
            let t = tuv.0;
            let better = t < limit || (t == limit && best.is_some_and(|b| slot < b.1));
            if better {
                best = Some((tuv, slot));
                Some(t)
            } else {
                None
            }
        })?;
        best.map(|(tuv, s)| self.hit(&ray, tuv, s))
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The triangles themselves (exact), those whose box meets the region,
    /// three vertices each with the face normal: stair edges and crate
    /// corners stay sharp when drawn.
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        check_request(region, tolerance)?;
        let mut out = Tessellation::default();
        for (corners, normal) in self.triangles() {
            let mut b = Aabb::EMPTY;
            corners.iter().for_each(|&p| b.grow(p));
            if overlaps(&b, region) {
                let [a, b, c] = corners.map(|p| out.vertex(p, normal));
                out.triangle(a, b, c);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(y: f32) -> [[Vec3; 3]; 2] {
        let (a, b, c, d) = (
            Vec3::new(-1.0, y, -1.0),
            Vec3::new(1.0, y, -1.0),
            Vec3::new(1.0, y, 1.0),
            Vec3::new(-1.0, y, 1.0),
        );
        [[a, b, c], [a, c, d]]
    }

    #[test]
    fn mesh_hits_nearest_with_normal_against_ray() {
        let mut tris = quad(0.0).to_vec();
        tris.extend(quad(1.0));
        let m = TriMesh::from_triangles(&tris).unwrap();
        assert_eq!(m.len(), 4);
        let h = m
            .raycast(&Ray::new(Vec3::new(0.3, 5.0, 0.2), Vec3::NEG_Y, 10.0))
            .unwrap();
        assert!((h.point.y - 1.0).abs() < 1e-6);
        assert_eq!(h.normal, Vec3::Y);
        assert!((h.distance - 4.0).abs() < 1e-6);
        // From below: the lower quad, normal facing down towards the ray.
        let h = m
            .raycast(&Ray::new(Vec3::new(0.3, -5.0, 0.2), Vec3::Y, 10.0))
            .unwrap();
        assert!(h.point.y.abs() < 1e-6);
        assert_eq!(h.normal, Vec3::NEG_Y);
        // Through the shared diagonal edge: still a hit.
        let h = m.raycast(&Ray::new(Vec3::new(0.5, 5.0, 0.5), Vec3::NEG_Y, 10.0));
        assert!(h.is_some());
        assert_eq!(
            h,
            m.raycast_brute(&Ray::new(Vec3::new(0.5, 5.0, 0.5), Vec3::NEG_Y, 10.0))
        );
        // Too short, parallel, outside.
        assert!(m
            .raycast(&Ray::new(Vec3::new(0.3, 5.0, 0.2), Vec3::NEG_Y, 3.9))
            .is_none());
        assert!(m
            .raycast(&Ray::new(Vec3::new(-5.0, 0.5, 0.0), Vec3::X, 10.0))
            .is_none());
        assert!(m
            .raycast(&Ray::new(Vec3::new(3.0, 5.0, 0.0), Vec3::NEG_Y, 10.0))
            .is_none());
    }

    #[test]
    fn mesh_tessellation_is_its_triangles_in_the_region() {
        let mut tris = quad(0.0).to_vec();
        tris.extend(quad(1.0).map(|t| t.map(|p| p + Vec3::X * 5.0)));
        let m = TriMesh::from_triangles(&tris).unwrap();
        let near = Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0));
        let t = m.tessellate(&near, 1e-3).unwrap();
        assert_eq!(t.triangle_count(), 2);
        // The normals follow the winding (this quad's faces down).
        for tri in t.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| t.positions[tri[k] as usize]);
            let n = (b - a).cross(c - a).normalize();
            assert!(tri.iter().all(|&k| t.normals[k as usize] == n));
        }
        let everything = Aabb::new(Vec3::splat(-10.0), Vec3::splat(10.0));
        let t = m.tessellate(&everything, 1e-3).unwrap();
        assert_eq!(t.triangle_count(), 4);
        let again = t.to_trimesh().unwrap();
        let ray = Ray::new(Vec3::new(5.3, 5.0, 0.2), Vec3::NEG_Y, 10.0);
        assert_eq!(again.raycast(&ray), m.raycast(&ray));
    }

    #[test]
    fn mesh_validation() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Z];
        assert!(TriMesh::new(&p, &[0, 1, 2]).is_ok());
        assert!(TriMesh::new(&p, &[0, 1, 3]).is_err());
        assert!(TriMesh::new(&p, &[0, 1]).is_err());
        assert!(TriMesh::new(&[Vec3::ZERO, Vec3::NAN, Vec3::Z], &[0, 1, 2]).is_err());
        // Degenerate triangles are skipped, not errors.
        let m = TriMesh::new(&p, &[0, 1, 1, 0, 0, 0, 0, 1, 2]).unwrap();
        assert_eq!(m.len(), 1);
        let empty = TriMesh::new(&p, &[0, 0, 0]).unwrap();
        assert!(empty.is_empty());
        assert!(empty
            .raycast(&Ray::new(Vec3::Y, Vec3::NEG_Y, 5.0))
            .is_none());
        assert!(empty.bounds().is_empty());
    }
}
