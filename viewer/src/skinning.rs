//! The skinning palette: for each skin slot, `model[joint] * inverse_bind`,
//! the matrix a vertex bound to that slot is transformed by.

use footfall::{Attachment, Mesh, ModelSpace, Skin};
use glam::Mat4;

/// Fills `out` (one matrix per skin slot; resized, so allocation-free once
/// sized) from the current model-space joint matrices.
pub fn palette(skin: &Skin, model: &ModelSpace, out: &mut Vec<Mat4>) {
    out.clear();
    out.extend(
        skin.joints
            .iter()
            .zip(&skin.inverse_bind)
            .map(|(&j, ibm)| Mat4::from(*model.get(j as usize)) * *ibm),
    );
}

/// The one-entry palette of a mesh that is not skinned: its joint's model
/// matrix, or its fixed placement.
pub fn rigid_matrix(mesh: &Mesh, model: &ModelSpace) -> Option<Mat4> {
    match mesh.attachment {
        Attachment::Joint(j) => Some(Mat4::from(*model.get(j as usize))),
        Attachment::Static(m) => Some(m),
        Attachment::Skin(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::demo;

    /// At the bind pose a correctly bound skin's palette is the identity:
    /// the mesh is drawn exactly as authored. This checks every built-in
    /// character's inverse bind matrices.
    #[test]
    fn demo_palettes_are_identity_at_rest() {
        for name in demo::NAMES {
            let d = demo::build(name, &Default::default()).unwrap();
            let sk = &d.model.skeleton;
            let mut ms = ModelSpace::new(sk);
            ms.compute(sk, &sk.rest_pose());
            let mut pal = Vec::new();
            for skin in &d.model.skins {
                palette(skin, &ms, &mut pal);
                assert_eq!(pal.len(), skin.joints.len());
                for m in &pal {
                    assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-4), "{name}: {m}");
                }
            }
        }
    }
}
