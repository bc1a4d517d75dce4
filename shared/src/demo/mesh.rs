//! Simple skinned meshes so a viewer can draw the demo characters: one box
//! (or tapered box) per body part, every vertex bound rigidly (weight 1) to
//! its part's joint, flat-shaded with per-face normals.
//!
//! Boxes are placed in the rest pose, in model space. Feet matter beyond
//! looks: leg detection finds the heel and toe-tip markers from the lowest
//! skinned vertices, so every foot box reaches down exactly to the marker
//! height (the ground, at rest) and nothing else goes as low.

use crate::{model::Attachment, pose, skeleton::JointIndex, Mesh, Skeleton, Skin};
use glam::{Affine3A, Mat4, Vec2, Vec3};

/// The skin every demo mesh uses: all joints, in skeleton order, with the
/// inverse rest-pose model matrices as inverse bind matrices.
pub(super) fn skin(skeleton: &Skeleton) -> Skin {
    let rest = skeleton.rest_pose();
    let mut model = vec![Affine3A::IDENTITY; skeleton.len()];
    pose::model_space(skeleton, rest.locals(), &mut model);
    Skin {
        name: Some("demo skin".into()),
        joints: (0..skeleton.len() as JointIndex).collect(),
        inverse_bind: model.iter().map(|m| Mat4::from(*m).inverse()).collect(),
    }
}

/// Accumulates boxes into one triangle list.
pub(super) struct MeshBuilder {
    name: String,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    joints: Vec<[u16; 4]>,
    indices: Vec<u32>,
}

/// Corner order shared by every box: a ring of four around the first end,
/// then the matching ring around the second, each ring cyclic.
const FACES: [[usize; 4]; 6] = [
    [0, 1, 2, 3],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

const RING: [(f32, f32); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

impl MeshBuilder {
    pub(super) fn new(name: &str) -> Self {
        Self {
            name: name.into(),
            positions: Vec::new(),
            normals: Vec::new(),
            joints: Vec::new(),
            indices: Vec::new(),
        }
    }

    /// A tapered box around the bone from `a` to `b`, with cross-section
    /// half-sizes `half_a` and `half_b` at its ends. The cross-section's
    /// first axis is the world X axis made perpendicular to the bone (or
    /// world Y for bones that run along X), so limbs keep their width
    /// left–right and their depth front–back.
    pub(super) fn segment(
        &mut self,
        joint: JointIndex,
        a: Vec3,
        b: Vec3,
        half_a: Vec2,
        half_b: Vec2,
    ) {
        let axis = (b - a).normalize_or(Vec3::Y);
        let reference = if axis.x.abs() < 0.7 { Vec3::X } else { Vec3::Y };
        let u = (reference - axis * reference.dot(axis)).normalize();
        let v = axis.cross(u);
        let ring = |c: Vec3, h: Vec2| RING.map(|(s, t)| c + u * (s * h.x) + v * (t * h.y));
        let (ra, rb) = (ring(a, half_a), ring(b, half_b));
        self.hexahedron(
            joint,
            [ra[0], ra[1], ra[2], ra[3], rb[0], rb[1], rb[2], rb[3]],
        );
    }

    /// An axis-aligned box from `min` to `max`.
    pub(super) fn block(&mut self, joint: JointIndex, min: Vec3, max: Vec3) {
        let ring = |z: f32| {
            RING.map(|(s, t)| {
                Vec3::new(
                    if s < 0.0 { min.x } else { max.x },
                    if t < 0.0 { min.y } else { max.y },
                    z,
                )
            })
        };
        let (ra, rb) = (ring(min.z), ring(max.z));
        self.hexahedron(
            joint,
            [ra[0], ra[1], ra[2], ra[3], rb[0], rb[1], rb[2], rb[3]],
        );
    }

    /// Six planar quads, each wound counter-clockwise seen from outside and
    /// given its own normal (flat shading needs unshared vertices).
    fn hexahedron(&mut self, joint: JointIndex, c: [Vec3; 8]) {
        let centre = c.iter().copied().sum::<Vec3>() / 8.0;
        for face in FACES {
            let mut q = face.map(|i| c[i]);
            let mut n = (q[2] - q[0]).cross(q[3] - q[1]).normalize_or_zero();
            let face_centre = q.iter().copied().sum::<Vec3>() / 4.0;
            if n.dot(face_centre - centre) < 0.0 {
                q.reverse();
                n = -n;
            }
            if n == Vec3::ZERO {
                continue; // a collapsed face draws nothing
            }
            let base = self.positions.len() as u32;
            self.positions.extend(q);
            self.normals.extend([n; 4]);
            self.joints.extend([[joint, 0, 0, 0]; 4]);
            self.indices
                .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }

    /// The mesh, skinned with the model's first skin.
    pub(super) fn finish(self, material: usize) -> Mesh {
        let count = self.positions.len();
        Mesh {
            name: Some(self.name),
            attachment: Attachment::Skin(0),
            positions: self.positions,
            normals: self.normals,
            uvs: Vec::new(),
            joints: self.joints,
            weights: vec![[1.0, 0.0, 0.0, 0.0]; count],
            indices: self.indices,
            material: Some(material),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_have_outward_unit_normals_and_ccw_faces() {
        let mut m = MeshBuilder::new("t");
        m.segment(
            3,
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.1, 0.5, 0.2),
            Vec2::splat(0.05),
            Vec2::new(0.03, 0.02),
        );
        m.segment(
            1,
            Vec3::ZERO,
            Vec3::new(0.3, 0.0, 0.0),
            Vec2::splat(0.02),
            Vec2::splat(0.02),
        );
        m.block(2, Vec3::new(-0.1, 0.0, -0.2), Vec3::new(0.1, 0.05, 0.3));
        let mesh = m.finish(0);
        assert_eq!(mesh.positions.len(), 3 * 24);
        assert_eq!(mesh.indices.len(), 3 * 36);
        for (box_index, joint) in [3u16, 1, 2].into_iter().enumerate() {
            let verts = &mesh.positions[box_index * 24..(box_index + 1) * 24];
            let centre = verts.iter().copied().sum::<Vec3>() / 24.0;
            for tri in mesh.indices[box_index * 36..(box_index + 1) * 36].chunks(3) {
                let [a, b, c] = [0, 1, 2].map(|i| mesh.positions[tri[i] as usize]);
                let n = mesh.normals[tri[0] as usize];
                assert!((n.length() - 1.0).abs() < 1e-5);
                // Winding agrees with the normal, which points outwards.
                assert!((b - a).cross(c - a).dot(n) > 0.0);
                assert!(n.dot((a + b + c) / 3.0 - centre) > 0.0);
                assert_eq!(mesh.joints[tri[0] as usize][0], joint);
            }
        }
        assert_eq!(mesh.attachment, Attachment::Skin(0));
        assert!(mesh.weights.iter().all(|w| w.iter().sum::<f32>() == 1.0));
    }
}
