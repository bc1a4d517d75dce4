//! Interleaved vertex buffers, laid out for one `glVertexAttribPointer`
//! call per attribute.

use footfall::Mesh;

/// Floats per vertex: position 3, normal 3, uv 2, joints 4 (as floats:
/// exact for any joint slot below 2^24), weights 4.
pub const FLOATS_PER_VERTEX: usize = 16;

/// Byte offsets of each attribute within one vertex.
pub mod offset {
    pub const POSITION: usize = 0;
    pub const NORMAL: usize = 12;
    pub const UV: usize = 24;
    pub const JOINTS: usize = 32;
    pub const WEIGHTS: usize = 48;
}

/// One mesh's vertices interleaved. Missing UVs become 0; unskinned meshes
/// get joint slot 0 with weight 1 so one shader draws both (the palette
/// entry for a rigid mesh is its joint's matrix).
pub fn interleave(mesh: &Mesh) -> Vec<f32> {
    let n = mesh.positions.len();
    let mut out = Vec::with_capacity(n * FLOATS_PER_VERTEX);
    for i in 0..n {
        out.extend_from_slice(&mesh.positions[i].to_array());
        out.extend_from_slice(
            &mesh
                .normals
                .get(i)
                .map_or([0.0, 1.0, 0.0], |v| v.to_array()),
        );
        out.extend_from_slice(&mesh.uvs.get(i).map_or([0.0, 0.0], |v| v.to_array()));
        match (mesh.joints.get(i), mesh.weights.get(i)) {
            (Some(j), Some(w)) => {
                out.extend(j.iter().map(|&x| x as f32));
                out.extend_from_slice(w);
            }
            _ => {
                out.extend_from_slice(&[0.0; 4]);
                out.extend_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::Attachment;
    use glam::{Vec2, Vec3};

    #[test]
    fn layout_matches_offsets() {
        let m = Mesh {
            name: None,
            attachment: Attachment::Skin(0),
            positions: vec![Vec3::new(1.0, 2.0, 3.0)],
            normals: vec![Vec3::Z],
            uvs: vec![Vec2::new(0.25, 0.75)],
            joints: vec![[5, 6, 7, 8]],
            weights: vec![[0.5, 0.25, 0.125, 0.125]],
            indices: vec![],
            material: None,
        };
        let v = interleave(&m);
        assert_eq!(v.len(), FLOATS_PER_VERTEX);
        assert_eq!(&v[offset::POSITION / 4..][..3], &[1.0, 2.0, 3.0]);
        assert_eq!(&v[offset::NORMAL / 4..][..3], &[0.0, 0.0, 1.0]);
        assert_eq!(&v[offset::UV / 4..][..2], &[0.25, 0.75]);
        assert_eq!(&v[offset::JOINTS / 4..][..4], &[5.0, 6.0, 7.0, 8.0]);
        assert_eq!(&v[offset::WEIGHTS / 4..][..4], &[0.5, 0.25, 0.125, 0.125]);
    }

    #[test]
    fn rigid_meshes_get_full_weight_on_slot_zero() {
        let m = Mesh {
            name: None,
            attachment: Attachment::Joint(3),
            positions: vec![Vec3::ZERO; 2],
            normals: vec![],
            uvs: vec![],
            joints: vec![],
            weights: vec![],
            indices: vec![0, 1, 0],
            material: None,
        };
        let v = interleave(&m);
        assert_eq!(v.len(), 2 * FLOATS_PER_VERTEX);
        assert_eq!(
            &v[FLOATS_PER_VERTEX + offset::WEIGHTS / 4..][..4],
            &[1.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(&v[offset::NORMAL / 4..][..3], &[0.0, 1.0, 0.0]);
    }
}
