//! A ground as triangles, for drawing it and for writing it into a file
//! ([`Ground::tessellate`](super::Ground::tessellate)).
//!
//! Raycasts stay exact on the analytic grounds (plane, sphere, bilinear
//! heightfield); a triangle mesh of them is an approximation, so each
//! ground is asked for one over a finite region (a plane is infinite, a
//! planet is mostly out of sight) and within a tolerance (how far the
//! triangles may stray from the true surface). A foot that the solver
//! planted on the true surface then stands on the triangles to within that
//! tolerance, which is what makes a baked file checkable with other tools.

use super::{Aabb, TriMesh, MAX_TRIANGLES};
use crate::Error;
use glam::Vec3;

/// An indexed triangle list with per-vertex unit normals.
///
/// Triangles wind counter-clockwise seen from the side the normals face
/// (glTF's front face); on grounds with an inside (plane, sphere,
/// heightfield) that is the air side.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tessellation {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Three per triangle.
    pub indices: Vec<u32>,
}

impl Tessellation {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Adds a vertex and returns its index.
    pub fn vertex(&mut self, position: Vec3, normal: Vec3) -> u32 {
        self.positions.push(position);
        self.normals.push(normal);
        (self.positions.len() - 1) as u32
    }

    pub fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// Appends `other`'s triangles (its indices shifted past ours).
    pub fn append(&mut self, other: Tessellation) -> Result<(), Error> {
        check_budget(self.triangle_count() + other.triangle_count())?;
        let base = self.positions.len() as u32;
        self.positions.extend(other.positions);
        self.normals.extend(other.normals);
        self.indices.extend(other.indices.iter().map(|i| i + base));
        Ok(())
    }

    /// The bounding box of the vertices.
    pub fn bounds(&self) -> Aabb {
        self.positions.iter().fold(Aabb::EMPTY, |mut b, &p| {
            b.grow(p);
            b
        })
    }

    /// The triangles as a raycastable mesh (to measure against what was
    /// drawn rather than against the analytic ground).
    pub fn to_trimesh(&self) -> Result<TriMesh, Error> {
        TriMesh::new(&self.positions, &self.indices)
    }
}

/// Fails when a tessellation would exceed [`MAX_TRIANGLES`]: checked
/// before allocating, so a tiny tolerance or a huge region cannot exhaust
/// memory.
pub(super) fn check_budget(triangles: usize) -> Result<(), Error> {
    if triangles > MAX_TRIANGLES {
        return Err(Error::invalid(format!(
            "the ground would need {triangles} triangles, more than the limit of {MAX_TRIANGLES} \
             (a larger tolerance or a smaller region)"
        )));
    }
    Ok(())
}

/// The region and tolerance every tessellation needs: a finite, non-empty
/// box and a finite positive tolerance.
pub(super) fn check_request(region: &Aabb, tolerance: f32) -> Result<(), Error> {
    if !(region.min.is_finite() && region.max.is_finite()) || region.is_empty() {
        return Err(Error::invalid(format!(
            "a ground is tessellated over a finite, non-empty region, got {region:?}"
        )));
    }
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(Error::invalid(format!(
            "tessellation tolerance must be finite and positive, got {tolerance}"
        )));
    }
    Ok(())
}

/// Whether two boxes overlap (touching counts).
pub(super) fn overlaps(a: &Aabb, b: &Aabb) -> bool {
    a.min.cmple(b.max).all() && b.min.cmple(a.max).all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn append_shifts_indices_and_requests_are_checked() {
        let mut a = Tessellation::default();
        let (p, q, r) = (
            a.vertex(Vec3::ZERO, Vec3::Y),
            a.vertex(Vec3::X, Vec3::Y),
            a.vertex(Vec3::Z, Vec3::Y),
        );
        a.triangle(p, r, q);
        let b = a.clone();
        a.append(b).unwrap();
        assert_eq!(a.indices, vec![0, 2, 1, 3, 5, 4]);
        assert_eq!(a.triangle_count(), 2);
        assert_eq!(a.to_trimesh().unwrap().len(), 2);
        let unit = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert!(check_request(&unit, 0.1).is_ok());
        assert!(check_request(&unit, 0.0).is_err());
        assert!(check_request(&unit, f32::NAN).is_err());
        assert!(check_request(&Aabb::INFINITE, 0.1).is_err());
        assert!(check_request(&Aabb::EMPTY, 0.1).is_err());
        assert!(check_budget(MAX_TRIANGLES + 1).is_err());
    }
}
