//! The world's terrain as a drawable mesh: the same ground the solver
//! stands characters on (`TerrainSpec::build`), tessellated over the
//! region they walk in, in the viewer's vertex format.

use crate::vertex;
use footfall::{
    terrain::{Aabb, Ground},
    world::TerrainSpec,
    Attachment, Error, Mesh,
};
use glam::{Mat4, Vec2, Vec3};

/// Half the width of the drawn square around the origin (world units):
/// the demo world's features lie within ±16 m.
pub const HALF_EXTENT: f32 = 24.0;

/// How far the drawn triangles may stray from the true surface: 5 mm,
/// below what a viewer can see at walking distance.
pub const TOLERANCE: f32 = 0.005;

/// The terrain's triangles as one static mesh (uv = world x, z, which the
/// shader draws a metre grid from).
pub fn mesh(spec: &TerrainSpec) -> Result<Mesh, Error> {
    let (ground, _) = spec.build()?;
    mesh_of(ground.as_ref())
}

pub fn mesh_of(ground: &dyn Ground) -> Result<Mesh, Error> {
    let region = Aabb::new(
        Vec3::new(-HALF_EXTENT, -HALF_EXTENT, -HALF_EXTENT),
        Vec3::new(HALF_EXTENT, HALF_EXTENT, HALF_EXTENT),
    );
    let t = ground.tessellate(&region, TOLERANCE)?;
    Ok(Mesh {
        name: Some("terrain".into()),
        attachment: Attachment::Static(Mat4::IDENTITY),
        uvs: t.positions.iter().map(|p| Vec2::new(p.x, p.z)).collect(),
        positions: t.positions,
        normals: t.normals,
        joints: Vec::new(),
        weights: Vec::new(),
        indices: t.indices,
        material: None,
    })
}

/// The mesh interleaved for the GPU.
pub fn vertices(mesh: &Mesh) -> Vec<f32> {
    vertex::interleave(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::terrain::Ray;

    /// The demo terrain's mesh covers the features and lies on the ground
    /// the solver uses (every vertex within the tolerance of a raycast).
    #[test]
    fn demo_terrain_mesh_lies_on_the_ground() {
        let spec = TerrainSpec::Demo { seed: 0 };
        let (ground, _) = spec.build().unwrap();
        let m = mesh(&spec).unwrap();
        assert!(m.indices.len() >= 3 && m.indices.len() % 3 == 0);
        assert!(
            m.positions.len() < 2_000_000,
            "{} vertices",
            m.positions.len()
        );
        let top = m.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
        assert!(top > 0.5, "the stairs and hill are there: top {top}");
        for p in m.positions.iter().step_by(97) {
            let ray = Ray::new(*p + Vec3::Y * 0.002, -Vec3::Y, 1.0);
            let hit = ground
                .raycast(&ray)
                .unwrap_or_else(|| panic!("no ground under the vertex at {p}"));
            assert!(
                (hit.point.y - p.y).abs() <= TOLERANCE + 0.002,
                "{p} vs {}",
                hit.point
            );
        }
        assert_eq!(
            vertices(&m).len(),
            m.positions.len() * vertex::FLOATS_PER_VERTEX
        );
    }
}
